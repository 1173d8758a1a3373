#!/usr/bin/env bash
# The test command (README, and what CI runs): installs what is needed, builds Release and runs the
# whole suite with ctest (unit tests and the real-data tests on ../shared/datasets), then builds the
# unit tests again with -fsanitize=address,undefined and runs them.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
bash scripts/setup.sh
bash scripts/build.sh
(cd build && ctest --output-on-failure -j "$JOBS")

echo "== unit tests under AddressSanitizer + UndefinedBehaviorSanitizer"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSELFLOC_SANITIZE=ON \
  -DSELFLOC_UNIT_TESTS_ONLY=ON
cmake --build build-asan -j "$JOBS"
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -L unit -j "$JOBS")
