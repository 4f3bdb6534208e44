#!/usr/bin/env bash
# The whole test suite: set-up, Release build + all tests, then the ASan+UBSan build + its tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
jobs=$(nproc)

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSMLC_WERROR=ON
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"

# Warnings are errors here too (CI's rule); the oracles, bench and examples are not built here.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSMLC_SANITIZE=ON -DSMLC_WERROR=ON \
  -DSMLC_BUILD_BENCH=OFF -DSMLC_BUILD_EXAMPLES=OFF -DSMLC_BUILD_ORACLE_TESTS=OFF
cmake --build build-asan -j"$jobs"
# The sanitizer build runs everything but the long runs (label slow); the oracles, whose numbers
# the Release build already checked, are not built there.
ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE slow
bash scripts/fuzz.sh  # issue 7: fuzz corpus replay + fixed-seed iterations (libFuzzer, ASan+UBSan)
