#!/usr/bin/env bash
# Before/after check of a change that must not move results (a refactor): runs P1 (both priors), P2 (1
# and 3 scans) and P3 (loop closure on and off) of one selfloc binary on the shared logs into OUT, one
# thread. Run it with the old and the new binary, then compare the two folders:
#   bash scripts/compare_runs.sh old/build/bin/selfloc /tmp/before
#   bash scripts/compare_runs.sh build/bin/selfloc /tmp/after
#   python3 scripts/compare_runs.py /tmp/before /tmp/after   # every per-pair/query figure, trajectory bytes
# Environment: DATASETS (default "intel aces csail freiburg-101 orebro fhw acapulco"), SELFLOC_DATASETS.
set -euo pipefail
BIN=$1
OUT=$2
DIR=${SELFLOC_DATASETS:-"$(dirname "$0")/../../shared/datasets"}
mkdir -p "$OUT"
for n in ${DATASETS:-intel aces csail freiburg-101 orebro fhw acapulco}; do
  L=$DIR/$n-corrected.log.gz
  for p in none noisy; do "$BIN" pairs "$L" --prior $p --threads 1 --json "$OUT/p1-$n-$p.json" > /dev/null 2>&1; done
  for s in 1 3; do "$BIN" relocalize "$L" --scans $s --threads 1 --json "$OUT/p2-$n-$s.json" > /dev/null 2>&1; done
  "$BIN" integrate "$L" --out "$OUT/p3-$n" --threads 1 > /dev/null 2>&1
  "$BIN" integrate "$L" --out "$OUT/p3off-$n" --no-loop-closure --threads 1 > /dev/null 2>&1
  echo "$n done $(date +%T)"
done
