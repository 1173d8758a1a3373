#!/usr/bin/env bash
# The test command (README, and what CI runs): installs what is needed, builds Release and runs the
# whole suite with ctest (unit tests and the real-data tests on ../shared/datasets), then builds the
# unit tests again with -fsanitize=address,undefined and runs them; then a clang build (warnings as
# errors, ASan/UBSan) of the unit tests and the libFuzzer harnesses, which runs the tests and fuzzes
# each reader for FUZZ_SECONDS (25 s); then ThreadSanitizer over the parallel kernels' tests.
# The Release, clang and TSan builds have warnings as errors (SELFLOC_WERROR). Each stage prints its time.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
stage() { echo "== $1 ($(date -u +%T))"; STAGE_START=$(date +%s); }
done_stage() { echo "== took $(( $(date +%s) - STAGE_START )) s"; }
bash scripts/setup.sh
stage "Release build and the whole suite"
bash scripts/build.sh -DSELFLOC_WERROR=ON
(cd build && ctest --output-on-failure -j "$JOBS")
done_stage

stage "unit tests under AddressSanitizer + UndefinedBehaviorSanitizer"
# Not -Werror here: GCC's sanitizer instrumentation makes its flow warnings (-Wmaybe-uninitialized and
# the like) report false positives; the Release and clang builds hold the warnings at zero.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSELFLOC_SANITIZE=ON \
  -DSELFLOC_UNIT_TESTS_ONLY=ON
cmake --build build-asan -j "$JOBS"
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -L unit -j "$JOBS")
done_stage

# clang 14 with -Werror, ASan/UBSan and libFuzzer instrumentation in one build: the unit tests run
# again (the clang-compiled code), then each harness of tests/fuzz for a bounded time.
stage "clang build (unit tests + fuzz harnesses), warnings as errors"
cmake -S . -B build-clang -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSELFLOC_UNIT_TESTS_ONLY=ON -DSELFLOC_WERROR=ON -DSELFLOC_SANITIZE=ON \
  -DSELFLOC_FUZZ=ON -DSELFLOC_WITH_PCL=OFF
cmake --build build-clang -j "$JOBS"
(cd build-clang && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -L unit -j "$JOBS")
done_stage
stage "fuzzing each reader for ${FUZZ_SECONDS:-25} s"
bash scripts/fuzz.sh build-clang
done_stage

# ThreadSanitizer over the tests that run the parallel kernels at several thread counts.
stage "ThreadSanitizer: the parallel kernels' tests"
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSELFLOC_TSAN=ON \
  -DSELFLOC_UNIT_TESTS_ONLY=ON -DSELFLOC_WERROR=ON -DSELFLOC_WITH_PCL=OFF
cmake --build build-tsan -j "$JOBS" --target engine_tests
TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
  build-tsan/tests/engine_tests --gtest_filter='*Thread*:*Parallel*:*Serial*'
done_stage
