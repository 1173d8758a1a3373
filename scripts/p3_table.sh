#!/usr/bin/env bash
# Protocol P3 (integrate, ../shared/BENCHMARK.md) on the shared Radish logs: runs
#   build/bin/selfloc integrate LOG --out out/p3/NAME[-open] [--no-loop-closure]
# for every dataset, with and without loop closure, and prints a markdown table from the reports.
# Environment: DATASETS (default: the six logs), SELFLOC (default build/bin/selfloc).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
DATASETS=${DATASETS:-"intel aces csail freiburg-101 orebro fhw"}
SELFLOC=${SELFLOC:-build/bin/selfloc}
[[ -x "$SELFLOC" ]] || { echo "p3_table.sh: error: $SELFLOC is missing (bash scripts/build.sh)" >&2; exit 1; }
echo "# P3 integrate"
echo
echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'); machine: $(grep -m1 '^model name' /proc/cpuinfo | sed 's/^[^:]*: *//'), nproc $(nproc); --threads 1"
echo
for name in $DATASETS; do
  log=${SELFLOC_DATASETS:-../shared/datasets}/$name-corrected.log.gz
  [[ -f "$log" ]] || { echo "p3_table.sh: error: dataset not found: $log" >&2; exit 1; }
  "$SELFLOC" integrate "$log" --out "out/p3/$name" >&2
  "$SELFLOC" integrate "$log" --out "out/p3/$name-open" --no-loop-closure >&2
done
python3 - "$DATASETS" <<'PY'
import json, sys
names = sys.argv[1].split()
print("| log | scans | loop closure | ATE m | RPE(1 m) m / deg | map free IoU | loop edges | fallbacks | scans/s |")
print("|---|---|---|---|---|---|---|---|---|")
for n in names:
    for suffix, lc in (("", "on"), ("-open", "off")):
        r = json.load(open(f"out/p3/{n}{suffix}/report.json"))
        print(f"| {n} | {r['scans']} | {lc} | {r['ate_rmse_m']:.3f} | {r['rpe_trans_m']:.3f} / {r['rpe_rot_deg']:.2f} | "
              f"{r['map_free_iou']:.3f} | {r['loop_edges']} | {r['fallbacks']} | {r['scans_per_s']:.0f} |")
PY
