#!/usr/bin/env bash
# Fuzz the scenario parser and the learned-state loader (issue 7) with libFuzzer + ASan + UBSan.
#
#   scripts/fuzz.sh [TARGET...]                 the test step: replay every input of the committed
#                                               corpus fuzz/corpus/<target>/, then a fixed number
#                                               of iterations with a fixed seed (-runs=N -seed=1,
#                                               about a minute per target); new inputs go to a
#                                               temporary folder (given FIRST), the committed
#                                               corpus is read only (given SECOND): the clone
#                                               stays clean.
#   scripts/fuzz.sh --campaign SECONDS [TARGET...]
#                                               a longer timed campaign (random seed), new inputs
#                                               kept in a temporary folder whose path is printed;
#                                               merge the interesting ones with
#                                               build-fuzz/fuzz_<target> -merge=1 fuzz/corpus/<target> DIR
#
# TARGET: scenario, learned_state (default: both). Any crash, hang (-timeout), leak, sanitizer
# report or uncaught exception fails; the input that caused it is left in the temporary folder
# (printed): copy it into fuzz/corpus/<target>/ as a regression case once fixed.
# Environment: SMLC_FUZZ_BUILD (build folder, default build-fuzz), SMLC_FUZZ_RUNS_<target>
# (iterations of the test step).
set -euo pipefail
cd "$(dirname "$0")/.."

campaign=0
if [[ "${1:-}" == "--campaign" ]]; then
  campaign=${2:?--campaign needs a number of seconds}
  shift 2
fi
targets=("$@")
[[ ${#targets[@]} -eq 0 ]] && targets=(scenario learned_state)

build=${SMLC_FUZZ_BUILD:-build-fuzz}
command -v clang++-14 >/dev/null || { echo "fuzz.sh: clang++-14 not found (Debian: clang-14 libclang-rt-14-dev)" >&2; exit 2; }
# -O1 with line tables (the sanitizers' recommended level): the fixed iteration counts below
# still run in about a minute per target, and the instrumented build compiles in half the time.
cmake -S fuzz -B "$build" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" >/dev/null
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

# Iterations of the test step, chosen for about a minute per target on a 2-core machine.
declare -A default_runs=([scenario]=150000 [learned_state]=500000)
declare -A max_len=([scenario]=4096 [learned_state]=8192)
status=0
for t in "${targets[@]}"; do
  bin="$build/fuzz_$t"
  corpus="fuzz/corpus/$t"
  [[ -x "$bin" && -d "$corpus" ]] || { echo "fuzz.sh: unknown target '$t'" >&2; exit 2; }
  work=$(mktemp -d "${TMPDIR:-/tmp}/smlc-fuzz-$t.XXXXXX")
  opts=(-max_len="${max_len[$t]}" -timeout=20 -rss_limit_mb=2048 -artifact_prefix="$work/"
        -print_final_stats=1)
  echo "== fuzz $t: replaying $(ls "$corpus" | wc -l) corpus inputs"
  if ! "$bin" "${opts[@]}" "$corpus"/* >"$work/replay.log" 2>&1; then
    tail -40 "$work/replay.log"; echo "fuzz.sh: $t: a corpus input fails (log and input in $work)" >&2
    status=1; continue
  fi
  if [[ $campaign -gt 0 ]]; then
    echo "== fuzz $t: campaign of $campaign s, new inputs in $work/new"
    mkdir -p "$work/new"
    if ! "$bin" "${opts[@]}" -max_total_time="$campaign" "$work/new" "$corpus" >"$work/fuzz.log" 2>&1; then
      tail -40 "$work/fuzz.log"; echo "fuzz.sh: $t: finding (log and input in $work)" >&2; status=1
    else
      grep -E "^(stat::|Done)" "$work/fuzz.log" || true
      echo "   new inputs: $work/new ($(ls "$work/new" | wc -l) files)"
    fi
    continue
  fi
  var="SMLC_FUZZ_RUNS_$t"
  runs=${!var:-${default_runs[$t]}}
  echo "== fuzz $t: $runs iterations, seed 1"
  mkdir -p "$work/new"
  # -max_total_time caps a slow machine; the count and the seed fix the inputs tried.
  if ! "$bin" "${opts[@]}" -runs="$runs" -seed=1 -max_total_time=300 "$work/new" "$corpus" \
      >"$work/fuzz.log" 2>&1; then
    tail -40 "$work/fuzz.log"; echo "fuzz.sh: $t: finding (log and input in $work)" >&2; status=1
    continue
  fi
  grep -E "^(stat::number_of_executed_units|stat::new_units_added|Done)" "$work/fuzz.log" || true
  rm -rf "$work"
done
exit $status
