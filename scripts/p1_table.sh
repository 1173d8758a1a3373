#!/usr/bin/env bash
# Protocol P1 (pairs-1m, ../shared/BENCHMARK.md) on the shared Radish logs: runs
#   build/bin/selfloc pairs LOG --prior P --method M --threads 1 --json out/p1/NAME-P-M.json
# for every dataset x prior (none, noisy) x method, then prints two markdown tables assembled from the
# JSON files: "correct % / median ms" and "median translation (cm) / rotation (deg) error of the correct
# pairs"; rows = method (prior), columns = datasets.
#
# Environment:
#   METHODS   methods to run (default "default pcl-icp"; any `selfloc pairs --method` value)
#   DATASETS  datasets to run (default "intel aces csail freiburg-101 orebro fhw"; files
#             ../shared/datasets/NAME-corrected.log.gz)
#   PRIORS    priors to run (default "none noisy")
#   SELFLOC   the selfloc binary (default build/bin/selfloc, relative to the repository root)
#   OUT_DIR   where the JSON goes (default out/p1, relative to the repository root)
# Works from any directory. Times are one thread each; compare them only within one run.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

METHODS=${METHODS:-"default pcl-icp"}
DATASETS=${DATASETS:-"intel aces csail freiburg-101 orebro fhw"}
PRIORS=${PRIORS:-"none noisy"}
SELFLOC=${SELFLOC:-build/bin/selfloc}
OUT_DIR=${OUT_DIR:-out/p1}
DATA_DIR=${SELFLOC_DATASETS:-../shared/datasets}

if [[ ! -x "$SELFLOC" ]]; then
  echo "p1_table.sh: error: $SELFLOC is missing or not executable (build it first: bash scripts/build.sh)" >&2
  exit 1
fi
for name in $DATASETS; do
  if [[ ! -f "$DATA_DIR/$name-corrected.log.gz" ]]; then
    echo "p1_table.sh: error: dataset not found: $DATA_DIR/$name-corrected.log.gz" >&2
    exit 1
  fi
done
command -v python3 >/dev/null || { echo "p1_table.sh: error: python3 is needed for the tables" >&2; exit 1; }
mkdir -p "$OUT_DIR"

cpu=$(grep -m1 '^model name' /proc/cpuinfo | sed 's/^[^:]*: *//' || true)
echo "# P1 pairs-1m"
echo
echo "- date: $(date '+%Y-%m-%d %H:%M:%S %Z')"
echo "- machine: ${cpu:-unknown CPU}, nproc $(nproc)"
echo "- selfloc: $SELFLOC, --threads 1"
echo "- methods: $METHODS; priors: $PRIORS"
echo

files=()
for name in $DATASETS; do
  for prior in $PRIORS; do
    for method in $METHODS; do
      json="$OUT_DIR/$name-$prior-$method.json"
      echo "running: $SELFLOC pairs $DATA_DIR/$name-corrected.log.gz --prior $prior --method $method --threads 1 --json $json" >&2
      # The command's own table and progress go to stderr; the markdown tables are the stdout.
      if ! "$SELFLOC" pairs "$DATA_DIR/$name-corrected.log.gz" --prior "$prior" --method "$method" \
           --threads 1 --json "$json" >&2; then
        echo "p1_table.sh: error: selfloc pairs failed on $name (prior $prior, method $method)" >&2
        exit 1
      fi
      files+=("$name|$prior|$method|$json")
    done
  done
done

python3 - "$DATASETS" "$PRIORS" "$METHODS" "${files[@]}" <<'PY'
import json, sys

datasets, priors, methods = (a.split() for a in sys.argv[1:4])
runs = {}
for entry in sys.argv[4:]:
    name, prior, method, path = entry.split("|", 3)
    with open(path) as f:
        runs[(name, prior, method)] = json.load(f)

def table(title, cell):
    print(f"## {title}")
    print()
    print("| method (prior) | " + " | ".join(datasets) + " |")
    print("|---|" + "---|" * len(datasets))
    for method in methods:
        for prior in priors:
            row = [cell(runs[(d, prior, method)]) if (d, prior, method) in runs else "-" for d in datasets]
            print(f"| {method} ({prior}) | " + " | ".join(row) + " |")
    print()

table("correct % / median ms per pair",
      lambda r: f"{100 * r['correct_rate']:.1f}% / {r['median_ms']:.2f}")
table("median error of the correct pairs: translation cm / rotation deg",
      lambda r: (f"{100 * r['median_trans_err_correct_m']:.1f} / {r['median_rot_err_correct_deg']:.2f}"
                 if r["correct_rate"] > 0 else "no correct pair"))

print("Pairs per dataset: " + ", ".join(
    f"{d} {next(r['pairs'] for k, r in runs.items() if k[0] == d)}" for d in datasets))
resolved = sorted({(m, r["method"]) for (_, _, m), r in runs.items() if r["method"] != m})
if resolved:
    print("Methods as resolved by selfloc: " + ", ".join(f"{m} = {n}" for m, n in resolved))
PY
echo
echo "JSON: $OUT_DIR/"
