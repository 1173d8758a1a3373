#!/usr/bin/env bash
# Protocol P3 and P3b (integrate, ../shared/BENCHMARK.md) with a peer measured in the same run:
#   - every corrected log: `selfloc integrate` and MRPT's `icp-slam` (its shipped LM config, fed the same
#     ODOM increments by scripts/carmen_to_rawlog.cpp), both scored by `selfloc evaluate` against the
#     log's reference poses (ATE, RPE) and, for intel, aces and csail, against the verified relations
#     through the scan map; the reference poses themselves (a GMapping result) scored on the relations;
#   - every relation-scan log (raw scans with raw odometry, no reference): both programs scored on the
#     relations, beside Cartographer's published figures (Hess et al. 2016).
# Prints one markdown table. A benchmark, not a test: it installs mrpt-apps and libmrpt-obs-dev
# (apt-get, when icp-slam is missing and PEER=1) and runs for a while.
# Environment: DATASETS (corrected logs, default the seven shared), RELSCANS (default "intel aces
# mit-csail"), SELFLOC (default build/bin/selfloc), THREADS (selfloc --threads, default 1), PEER (1:
# run icp-slam, 0: selfloc only), OUT (default out/p3), SELFLOC_DATASETS (default ../shared/datasets).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
DATASETS=${DATASETS-"intel aces csail freiburg-101 orebro fhw acapulco"}
RELSCANS=${RELSCANS-"intel aces mit-csail"}
SELFLOC=${SELFLOC:-build/bin/selfloc}
THREADS=${THREADS:-1}
PEER=${PEER:-1}
OUT=${OUT:-out/p3}
DATA=${SELFLOC_DATASETS:-../shared/datasets}
REL=$DATA/relations
die() { echo "p3_table.sh: error: $*" >&2; exit 1; }
[[ -x "$SELFLOC" ]] || die "$SELFLOC is missing (bash scripts/build.sh)"
mkdir -p "$OUT"

# ---- the peer: MRPT icp-slam and the converter ----
CONVERTER=$OUT/carmen_to_rawlog
if [[ $PEER == 1 ]]; then
  if ! command -v icp-slam >/dev/null || [[ ! -d /usr/include/mrpt/obs ]]; then
    echo "p3_table.sh: installing mrpt-apps libmrpt-obs-dev (the peer)" >&2
    apt-get install -y mrpt-apps libmrpt-obs-dev >&2 || die "apt-get install mrpt-apps libmrpt-obs-dev failed (no network or not root?); PEER=0 runs selfloc alone"
  fi
  LM_INI=/usr/share/mrpt/config_files/icp-slam/icp-slam_demo_LM.ini
  [[ -f $LM_INI ]] || die "$LM_INI (icp-slam's shipped config) is missing"
  if [[ ! -x $CONVERTER || scripts/carmen_to_rawlog.cpp -nt $CONVERTER ]]; then
    # Debian's MRPT ships no pkg-config files: one include folder per module.
    inc=(); for d in /usr/include/mrpt/*/include; do inc+=("-I$d"); done
    g++ -O2 -std=c++17 "${inc[@]}" -I/usr/include/mrpt -I/usr/include/eigen3 scripts/carmen_to_rawlog.cpp -o "$CONVERTER" \
      -lmrpt-obs -lmrpt-poses -lmrpt-io -lmrpt-serialization -lmrpt-system -lmrpt-math -lmrpt-core -lmrpt-rtti \
      -lmrpt-random -lmrpt-containers -lmrpt-config -lmrpt-img -lmrpt-opengl -lmrpt-tfest -lmrpt-bayes \
      || die "building scripts/carmen_to_rawlog.cpp failed"
  fi
fi

# Runs a command (stdin closed: icp-slam waits for a key after an error), its wall and CPU seconds into FILE.time ("wall user sys"), its output into FILE.txt.
timed() {
  local file=$1; shift
  /usr/bin/time -f "%e %U %S" -o "$file.time" "$@" >"$file.txt" 2>&1 </dev/null || die "failed: $* (see $file.txt)"
}

# icp-slam on LOG -> DIR/trajectory.tum (the shipped LM config; only the files and the display changed).
run_icp() {
  local log=$1 dir=$2
  rm -rf "$dir"; mkdir -p "$dir"
  local abs; abs=$(realpath "$dir")
  zcat -f "$log" | "$CONVERTER" "$dir/log.rawlog" 2>"$dir/convert.txt" || die "converting $log failed (see $dir/convert.txt)"
  sed -e "s|^rawlog_file\s*=.*|rawlog_file=$abs/log.rawlog|" -e "s|^logOutput_dir\s*=.*|logOutput_dir=$abs/icp|" \
      -e "s|^SHOW_PROGRESS_3D_REAL_TIME\s*=.*|SHOW_PROGRESS_3D_REAL_TIME=false|" -e "s|^SAVE_3D_SCENE\s*=.*|SAVE_3D_SCENE=0|" \
      -e "s|^SHOW_LASER_SCANS_3D\s*=.*|SHOW_LASER_SCANS_3D=false|" "$LM_INI" >"$dir/icp-slam.ini"
  timed "$dir/icp-slam" icp-slam "$dir/icp-slam.ini"
  python3 scripts/p3_tum.py icp "$dir/icp/log_estimated_path.txt" "$log" "$dir/trajectory.tum"
}

run_selfloc() {
  local log=$1 dir=$2
  mkdir -p "$(dirname "$dir")"
  timed "$dir.integrate" "$SELFLOC" integrate "$log" --out "$dir" --threads "$THREADS"
}

relations_of() {  # corrected-log name -> relations name (empty when none)
  case $1 in intel) echo intel ;; aces) echo aces ;; csail) echo mit-csail ;; *) echo "" ;; esac
}

# ---- corrected logs: ATE against the reference, relations through the scan map ----
for name in $DATASETS; do
  log=$DATA/$name-corrected.log.gz
  [[ -f "$log" ]] || die "dataset not found: $log"
  rel=$(relations_of "$name")
  extra=(); [[ -n $rel ]] && extra=(--relations "$REL/$rel.relations" --scanmap "$REL/$rel.scanmap")
  run_selfloc "$log" "$OUT/$name/selfloc"
  "$SELFLOC" evaluate "$OUT/$name/selfloc/trajectory.tum" "$log" "${extra[@]}" --json "$OUT/$name/selfloc.eval.json" >&2
  if [[ $PEER == 1 ]]; then
    run_icp "$log" "$OUT/$name/icp-slam"
    "$SELFLOC" evaluate "$OUT/$name/icp-slam/trajectory.tum" "$log" "${extra[@]}" --json "$OUT/$name/icp-slam.eval.json" >&2
  fi
  if [[ -n $rel ]]; then
    python3 scripts/p3_tum.py reference "$log" "$OUT/$name/reference.tum"
    "$SELFLOC" evaluate "$OUT/$name/reference.tum" "$log" "${extra[@]}" --json "$OUT/$name/reference.eval.json" >&2
  fi
done

# ---- relation-scan logs: relations only (their pose fields are raw odometry, not a reference) ----
for name in $RELSCANS; do
  log=$REL/$name-relscans.log.gz
  [[ -f "$log" ]] || die "relation-scan log not found: $log"
  run_selfloc "$log" "$OUT/$name-relscans/selfloc"
  "$SELFLOC" evaluate "$OUT/$name-relscans/selfloc/trajectory.tum" --relations "$REL/$name.relations" \
    --json "$OUT/$name-relscans/selfloc.eval.json" >&2
  if [[ $PEER == 1 ]]; then
    run_icp "$log" "$OUT/$name-relscans/icp-slam"
    "$SELFLOC" evaluate "$OUT/$name-relscans/icp-slam/trajectory.tum" --relations "$REL/$name.relations" \
      --json "$OUT/$name-relscans/icp-slam.eval.json" >&2
  fi
done

echo "# P3 / P3b integrate, with the peer in the same run"
echo
echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'); machine: $(grep -m1 '^model name' /proc/cpuinfo | sed 's/^[^:]*: *//'), nproc $(nproc), load $(cut -d' ' -f1-3 /proc/loadavg); selfloc --threads $THREADS; icp-slam: $( [[ $PEER == 1 ]] && dpkg-query -W -f='mrpt-apps ${Version}' mrpt-apps 2>/dev/null || echo 'not run'), icp-slam_demo_LM.ini"
echo "- relations: mean +- sample std over the relations used; trans = |t(Delta) - t(D)| (the benchmark's), carto = |t(Delta D^-1)| (Cartographer's evaluator)"
echo
python3 - "$OUT" "$DATASETS" "$RELSCANS" "$PEER" <<'PY'
import json, os, sys
out, datasets, relscans, peer = sys.argv[1], sys.argv[2].split(), sys.argv[3].split(), sys.argv[4] == "1"
# Hess et al. 2016, their runs on the full raw logs; translational in Cartographer's convention (P3b).
CARTO = {"intel": (0.0229, 0.453), "aces": (0.0375, 0.373), "mit-csail": (0.0319, 0.369)}

def load(p):
    return json.load(open(p)) if os.path.exists(p) else None

def f(v, fmt):
    return "-" if v is None else format(v, fmt)

def times(prefix):
    try:
        wall, user, sys_ = (float(x) for x in open(prefix + ".time").read().split()[-3:])
        return wall, user + sys_
    except (OSError, ValueError):
        return None, None

def rel_cells(e):
    if e is None or "used" not in e:
        return ["-"] * 4
    return [f"{e['used']} / {e['relations']}",
            f"{f(e['trans_mean_m'], '.4f')} +- {f(e['trans_std_m'], '.4f')}",
            f"{f(e['trans_cartographer_mean_m'], '.4f')} +- {f(e['trans_cartographer_std_m'], '.4f')}",
            f"{f(e['rot_mean_deg'], '.3f')} +- {f(e['rot_std_deg'], '.3f')}"]

print("| log | input | program | ATE m | RPE(1 m) m / deg | relations used | trans m | carto m | rot deg | fallbacks | wall s | CPU s |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
def row(log, inp, prog, e, prefix, report=None):
    wall, cpu = times(prefix) if prefix else (None, None)
    r = load(report) if report else None
    fb = str(r["fallbacks"]) if r and "fallbacks" in r else "-"
    ate = f(e.get("ate_rmse_m"), ".3f") if e else "-"
    rpe = f"{f(e.get('rpe_trans_m'), '.3f')} / {f(e.get('rpe_rot_deg'), '.2f')}" if e and "rpe_trans_m" in e else "-"
    print(f"| {log} | {inp} | {prog} | {ate} | {rpe} | " + " | ".join(rel_cells(e)) + f" | {fb} | {f(wall, '.1f')} | {f(cpu, '.1f')} |")

for n in datasets:
    row(n, "corrected", "selfloc integrate", load(f"{out}/{n}/selfloc.eval.json"), f"{out}/{n}/selfloc.integrate",
        f"{out}/{n}/selfloc/report.json")
    if peer:
        row(n, "corrected", "MRPT icp-slam", load(f"{out}/{n}/icp-slam.eval.json"), f"{out}/{n}/icp-slam/icp-slam")
    ref = load(f"{out}/{n}/reference.eval.json")
    if ref:
        row(n, "corrected", "its reference poses (GMapping)", ref, None)
for n in relscans:
    row(n, "relscans", "selfloc integrate", load(f"{out}/{n}-relscans/selfloc.eval.json"),
        f"{out}/{n}-relscans/selfloc.integrate", f"{out}/{n}-relscans/selfloc/report.json")
    if peer:
        row(n, "relscans", "MRPT icp-slam", load(f"{out}/{n}-relscans/icp-slam.eval.json"), f"{out}/{n}-relscans/icp-slam/icp-slam")
    if n in CARTO:
        t, r = CARTO[n]
        print(f"| {n} | full raw log | Cartographer (Hess et al. 2016, published) | - | - | - | - | {t:.4f} | {r:.3f} | - | - | - |")
PY
