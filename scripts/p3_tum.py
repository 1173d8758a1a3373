#!/usr/bin/env python3
"""TUM trajectories for scripts/p3_table.sh.

  p3_tum.py reference LOG OUT.tum            the FLASER pose fields of a CARMEN log (plain or .gz)
  p3_tum.py icp PATH.txt LOG OUT.tum         MRPT icp-slam's log_estimated_path.txt ("step x y phi",
                                             one row per (action, sensory frame) pair = per scan)

Stamps follow selfloc's rule (robot/io/trajectory.h, scanStamps): the FLASER ipc stamps when they are
all finite and strictly increasing, else the scan indices; so `selfloc evaluate TUM LOG` and
`--scanmap` find the poses the way they find selfloc's own.
"""
import gzip
import math
import sys


def read_scans(path):
    """(stamp, x, y, theta) of each FLASER line."""
    with open(path, "rb") as f:
        gz = f.read(2) == b"\x1f\x8b"
    opener = gzip.open if gz else open
    out = []
    with opener(path, "rt") as f:
        for number, line in enumerate(f, 1):
            p = line.split()
            if not p or p[0] != "FLASER":
                continue
            n = int(p[1])
            try:
                x, y, th = (float(v) for v in p[2 + n:5 + n])
                stamp = float(p[8 + n])
            except (ValueError, IndexError):
                sys.exit(f"p3_tum.py: error: {path}:{number}: truncated FLASER line")
            out.append((stamp, x, y, th))
    if not out:
        sys.exit(f"p3_tum.py: error: {path}:0: no FLASER line")
    return out


def stamps_of(scans):
    s = [t for t, *_ in scans]
    if all(math.isfinite(t) for t in s) and all(b > a for a, b in zip(s, s[1:])):
        return s
    return [float(k) for k in range(len(s))]


def write_tum(path, stamps, poses):
    with open(path + ".tmp", "w") as f:
        f.write("# timestamp x y z qx qy qz qw\n")
        for t, (x, y, th) in zip(stamps, poses):
            f.write(f"{t:.9f} {x:.6f} {y:.6f} 0.000000 0.000000 0.000000 {math.sin(th / 2):.6f} {math.cos(th / 2):.6f}\n")
    import os
    os.replace(path + ".tmp", path)


def main(argv):
    if len(argv) == 4 and argv[1] == "reference":
        scans = read_scans(argv[2])
        write_tum(argv[3], stamps_of(scans), [s[1:] for s in scans])
    elif len(argv) == 5 and argv[1] == "icp":
        scans = read_scans(argv[3])
        rows = {}
        with open(argv[2]) as f:
            for number, line in enumerate(f, 1):
                p = line.split()
                if not p:
                    continue
                if len(p) != 4:
                    sys.exit(f"p3_tum.py: error: {argv[2]}:{number}: expected 'step x y phi'")
                rows[int(p[0])] = tuple(float(v) for v in p[1:])
        if sorted(rows) != list(range(len(scans))):
            sys.exit(f"p3_tum.py: error: {argv[2]}: {len(rows)} steps for the {len(scans)} scans of {argv[3]}")
        write_tum(argv[4], stamps_of(scans), [rows[k] for k in range(len(scans))])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
