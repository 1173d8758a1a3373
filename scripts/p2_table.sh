#!/usr/bin/env bash
# Protocol P2 (relocalize, ../shared/BENCHMARK.md) on the shared Radish logs: runs
#   build/bin/selfloc relocalize LOG --scans 1|3 [--map segments|grid] --json out/p2/NAME-S.json
# for every dataset and prints a markdown table from the reports.
# Environment: DATASETS (default: the six logs), MAP (segments), THREADS (1), SELFLOC (build/bin/selfloc).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
DATASETS=${DATASETS:-"intel aces csail freiburg-101 orebro fhw"}
MAP=${MAP:-segments}
THREADS=${THREADS:-1}
SELFLOC=${SELFLOC:-build/bin/selfloc}
[[ -x "$SELFLOC" ]] || { echo "p2_table.sh: error: $SELFLOC is missing (bash scripts/build.sh)" >&2; exit 1; }
mkdir -p out/p2
echo "# P2 relocalize"
echo
echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'); machine: $(grep -m1 '^model name' /proc/cpuinfo | sed 's/^[^:]*: *//'), nproc $(nproc); --threads $THREADS; map $MAP"
echo
for name in $DATASETS; do
  log=${SELFLOC_DATASETS:-../shared/datasets}/$name-corrected.log.gz
  [[ -f "$log" ]] || { echo "p2_table.sh: error: dataset not found: $log" >&2; exit 1; }
  for s in 1 3; do
    "$SELFLOC" relocalize "$log" --scans "$s" --map "$MAP" --threads "$THREADS" --json "out/p2/$name-$MAP-$s.json" >&2
  done
done
python3 - "$DATASETS" "$MAP" <<'PY'
import json, sys
names, m = sys.argv[1].split(), sys.argv[2]
print("| log | scans/query | queries | correct % | median err cm / deg | mean ms | median ms | map segments | map corners | map cells |")
print("|---|---|---|---|---|---|---|---|---|---|")
for n in names:
    for s in (1, 3):
        r = json.load(open(f"out/p2/{n}-{m}-{s}.json"))
        print(f"| {n} | {s} | {r['queries']} | {100 * r['correct_rate']:.1f} | {100 * r['median_trans_err_m']:.1f} / "
              f"{r['median_rot_err_deg']:.2f} | {r['mean_ms']:.1f} | {r['median_ms']:.1f} | {r['map_segments']} | "
              f"{r['map_corners']} | {r['map_cells']} |")
PY
