#!/usr/bin/env python3
"""Makes a CARMEN log N times longer: the log followed by N-1 copies of itself, each copy's stamps
shifted past the end of the one before, for measuring how the integration's time per scan grows with
the log's length (issue 14: within 1.5x from the first thousand scans to the last).

    python3 scripts/long_log.py IN.log[.gz] N OUT.log[.gz]

Stamps are the ipc and logger timestamps at the end of every line that carries them (FLASER, ODOM,
RLASER, ...: `... ipc_ts host logger_ts`); PARAM lines and comments are kept from the first copy only.
The reference poses and odometry stay as they are: every copy revisits the same places, so loop
closure finds the earlier copies (the time per scan then includes loops, not just the open path).
"""
import gzip
import sys


def opener(path, mode):
    return gzip.open(path, mode + "t") if path.endswith(".gz") else open(path, mode)


def is_number(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


def stamped(tokens):
    # `... ipc_ts host logger_ts`: a number, a host name, a number.
    return len(tokens) >= 4 and is_number(tokens[-1]) and is_number(tokens[-3]) and not is_number(tokens[-2])


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, copies, dst = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    if copies < 1:
        sys.exit("N must be >= 1")
    with opener(src, "r") as f:
        lines = f.read().splitlines()
    stamps = [float(t[-3]) for t in (l.split() for l in lines) if stamped(t)]
    if not stamps:
        sys.exit(f"{src}: no stamped line")
    period = max(stamps) - min(stamps) + 1.0  # one second between the end of a copy and the next
    with opener(dst, "w") as out:
        for c in range(copies):
            shift = c * period
            for line in lines:
                tokens = line.split()
                if not tokens:
                    continue
                if tokens[0].startswith("#") or tokens[0] == "PARAM":
                    if c == 0:
                        out.write(line + "\n")
                    continue
                if stamped(tokens) and shift:
                    tokens[-3] = f"{float(tokens[-3]) + shift:.6f}"
                    tokens[-1] = f"{float(tokens[-1]) + shift:.6f}"
                    line = " ".join(tokens)
                out.write(line + "\n")


if __name__ == "__main__":
    main()
