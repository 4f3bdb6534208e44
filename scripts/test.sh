#!/usr/bin/env bash
# The whole test suite: set-up, Release build + all tests, then the ASan+UBSan build + its tests,
# then the fuzz replay. Prints the wall time of every phase (CI's budget is about 50 minutes on
# 2 cores; the last measured run is in docs/performance.md, "The test command's time").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
jobs=$(nproc)
start=$(date +%s)
phase_start=$start
phase() {  # phase NAME: the time since the previous phase
  local now
  now=$(date +%s)
  echo "== test.sh: $1 took $((now - phase_start)) s (total $((now - start)) s)"
  phase_start=$now
}

# ccache (installed by setup.sh), its cache inside this build tree: a fresh clone compiles
# everything once; the Python package's fresh-venv install test (label slow, below) rebuilds the
# library through setup.py with the same command lines in another folder and takes the cached
# objects. No CCACHE_BASEDIR: it rewrites the absolute paths relative to each build folder, so
# the two builds' hashes would differ (seen: 0 hits, the test took 377 s).
launcher=()
if command -v ccache >/dev/null; then
  export CCACHE_DIR="$PWD/build/ccache" CCACHE_NOHASHDIR=1
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSMLC_WERROR=ON -DSMLC_TEST_PYTHON_INSTALL=ON \
  "${launcher[@]}"
cmake --build build -j"$jobs"
phase "Release build"
ctest --test-dir build --output-on-failure -j"$jobs"
phase "Release tests"

# Warnings are errors here too (CI's rule); the oracles, bench and examples are not built here.
# -O1 -g1 (AddressSanitizer's recommended level, line tables for its reports): the instrumented
# code at -O2 -g took 2.2x the compile time (src/scenario/load.cpp: 159 s against 71 s).
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSMLC_SANITIZE=ON -DSMLC_WERROR=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DSMLC_BUILD_BENCH=OFF -DSMLC_BUILD_EXAMPLES=OFF -DSMLC_BUILD_ORACLE_TESTS=OFF
cmake --build build-asan -j"$jobs"
phase "ASan+UBSan build"
# The sanitizer build runs everything but the long runs (label slow); the oracles, whose numbers
# the Release build already checked, are not built there.
ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE slow
phase "ASan+UBSan tests"
bash scripts/fuzz.sh  # issue 7: fuzz corpus replay + fixed-seed iterations (libFuzzer, ASan+UBSan)
phase "fuzz build and runs"
