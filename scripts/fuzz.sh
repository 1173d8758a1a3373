#!/usr/bin/env bash
# Runs each libFuzzer harness of tests/fuzz for a bounded time (FUZZ_SECONDS, default 25) from the seed
# corpus tests/fuzz/corpus/NAME/. New inputs go to BUILD/fuzz-corpus/NAME (not the repository); a crash
# leaves BUILD/fuzz-artifacts/NAME-crash-* and fails the script: add that file to
# tests/fuzz/corpus/NAME/ (tests/robot/fuzz_corpus_test.cpp then replays it in every build) and fix.
# Usage: scripts/fuzz.sh BUILD_DIR   (a -DSELFLOC_FUZZ=ON build)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build-clang}
SECONDS_EACH=${FUZZ_SECONDS:-25}
status=0
for name in ${FUZZ_TARGETS:-carmen map_server segment_map tum configuration floorcam_files image omni_files service_frame}; do
  mkdir -p "$BUILD/fuzz-corpus/$name" "$BUILD/fuzz-artifacts"
  echo "== fuzz $name for ${SECONDS_EACH}s"
  # rss_limit 2 GB: the cell cap bounds every grid well below it; timeout 10 s flags a hang.
  if ! ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      "$BUILD/fuzz/fuzz_$name" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -timeout=10 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$BUILD/fuzz-artifacts/$name-" \
      "$BUILD/fuzz-corpus/$name" "tests/fuzz/corpus/$name" > "$BUILD/fuzz-artifacts/$name.log" 2>&1; then
    echo "fuzz $name FAILED: see $BUILD/fuzz-artifacts/$name.log"; tail -40 "$BUILD/fuzz-artifacts/$name.log"
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$BUILD/fuzz-artifacts/$name.log" | tr '\n' ' '; echo
done
exit $status
