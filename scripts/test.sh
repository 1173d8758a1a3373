#!/usr/bin/env bash
# The test command (README, and what CI runs). Stages, each printing its time:
#  1. GCC Release with warnings as errors: the whole suite with ctest (unit tests, the Python tests and
#     the real-data tests on ../shared/datasets).
#  2. clang 14 with warnings as errors, ASan/UBSan and libFuzzer instrumentation: the unit tests again
#     (the other compiler's code under the sanitizers), then each libFuzzer harness of tests/fuzz for
#     FUZZ_SECONDS (20 s) from its corpus.
# No ThreadSanitizer stage: Debian's libtbb is not instrumented, so TSan cannot see oneTBB's task
# hand-off and reports every access of a parallel kernel as a race (626 reports in the 13 kernel tests,
# docs/hardening.md). The kernels' race check is their bit-identity at 1, 2, 3 and 8 threads.
# The sanitizer pass is clang's: a GCC ASan build of the same tests would add 15 minutes and find the
# same things (stage 1 already holds GCC to zero warnings).
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
stage() { echo "== $1 ($(date -u +%T))"; STAGE_START=$(date +%s); }
done_stage() { echo "== took $(( $(date +%s) - STAGE_START )) s"; }
bash scripts/setup.sh

stage "GCC Release, warnings as errors: build and the whole suite"
bash scripts/build.sh -DSELFLOC_WERROR=ON
(cd build && ctest --output-on-failure -j "$JOBS")
done_stage

stage "clang, warnings as errors, ASan/UBSan: build the unit tests and the fuzz harnesses"
cmake -S . -B build-clang -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSELFLOC_UNIT_TESTS_ONLY=ON -DSELFLOC_WERROR=ON -DSELFLOC_SANITIZE=ON \
  -DSELFLOC_FUZZ=ON -DSELFLOC_WITH_PCL=OFF
cmake --build build-clang -j "$JOBS"
(cd build-clang && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -L unit -j "$JOBS")
done_stage

stage "fuzzing each reader for ${FUZZ_SECONDS:-20} s"
FUZZ_SECONDS=${FUZZ_SECONDS:-20} bash scripts/fuzz.sh build-clang
done_stage
