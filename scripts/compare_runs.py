#!/usr/bin/env python3
"""Compares two folders of scripts/compare_runs.sh: every JSON figure except times, thread counts and
method labels, and the bytes of each P3 trajectory, grid and segment map. Exits 1 on any difference."""
import filecmp
import json
import os
import sys

SKIP = ("ms", "seconds", "scans_per_s", "threads", "method")


def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not any(t in k for t in SKIP)}
    if isinstance(o, list):
        return [strip(x) for x in o]
    return o


def main(a, b):
    bad = 0
    for f in sorted(os.listdir(a)):
        pa, pb = os.path.join(a, f), os.path.join(b, f)
        if f.endswith(".config.yaml"):
            continue
        if not os.path.exists(pb):
            print("missing", f)
            bad += 1
        elif f.endswith(".json"):
            if strip(json.load(open(pa))) != strip(json.load(open(pb))):
                print("DIFF", f)
                bad += 1
        elif os.path.isdir(pa):
            for g in ("trajectory.tum", "map.pgm", "segments.txt"):
                if not filecmp.cmp(os.path.join(pa, g), os.path.join(pb, g), shallow=False):
                    print("DIFF", f, g)
                    bad += 1
    print("differences:", bad)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
