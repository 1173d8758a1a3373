#!/usr/bin/env python3
"""Streams a CARMEN laser log into a running `selfloc serve` from Python (Debian python3-grpcio +
python3-protobuf) and prints each robot pose the server answers.

    selfloc serve --map out/map.yaml --listen 127.0.0.1:50051 &
    python3 bindings/python/examples/replay_client.py data/office.log --to 127.0.0.1:50051 --frames 50

The stubs come from robot/service/selfloc.proto, the same file the C++ server is built from: from
--stubs DIR (the build writes them to build/python), else generated now into a temporary folder
with protoc and Debian's grpc_python_plugin (or grpc_tools, where it is installed).
"""
import argparse
import gzip
import importlib
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PROTO_DIR = os.path.normpath(os.path.join(HERE, "..", "..", "..", "robot", "service"))


def load_stubs(stubs_dir):
    """Returns the selfloc_pb2 and selfloc_pb2_grpc modules."""
    if stubs_dir is None:
        stubs_dir = tempfile.mkdtemp(prefix="selfloc_stubs_")
        proto = os.path.join(PROTO_DIR, "selfloc.proto")
        try:
            from grpc_tools import protoc  # not in Debian 12; used where it is installed

            rc = protoc.main(["protoc", "-I", PROTO_DIR, "--python_out=" + stubs_dir,
                              "--grpc_python_out=" + stubs_dir, proto])
        except ImportError:
            plugin = shutil.which("grpc_python_plugin")
            if not shutil.which("protoc") or not plugin:
                sys.exit("replay_client: need protoc and grpc_python_plugin (Debian protobuf-compiler-grpc), "
                         "or pass --stubs build/python")
            rc = subprocess.call(["protoc", "-I", PROTO_DIR, "--python_out=" + stubs_dir,
                                  "--grpc_python_out=" + stubs_dir,
                                  "--plugin=protoc-gen-grpc_python=" + plugin, proto])
        if rc != 0:
            sys.exit("replay_client: protoc failed on " + proto)
    sys.path.insert(0, stubs_dir)
    return importlib.import_module("selfloc_pb2"), importlib.import_module("selfloc_pb2_grpc")


def read_carmen(path):
    """FLASER lines: (stamp, ranges, reference pose, odometry pose). BENCHMARK.md's layout:
    FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_ts host logger_ts"""
    opener = gzip.open if open(path, "rb").read(2) == b"\x1f\x8b" else open
    scans = []
    with opener(path, "rt") as f:
        for line in f:
            t = line.split()
            if not t or t[0] != "FLASER":
                continue
            n = int(t[1])
            ranges = [float(v) for v in t[2:2 + n]]
            x, y, th, ox, oy, oth, stamp = (float(v) for v in t[2 + n:9 + n])
            scans.append((stamp, ranges, (x, y, th), (ox, oy, oth)))
    return scans


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("--to", default="127.0.0.1:50051", help="the server, HOST:PORT")
    ap.add_argument("--frames", type=int, default=0, help="at most N frames (0: all)")
    ap.add_argument("--hz", type=float, default=10.0, help="frames per second (0: as fast as possible)")
    ap.add_argument("--stubs", default=None, help="folder holding selfloc_pb2.py and selfloc_pb2_grpc.py")
    args = ap.parse_args()

    import grpc  # Debian python3-grpcio

    pb, pb_grpc = load_stubs(args.stubs)
    scans = read_carmen(args.log)
    if args.frames > 0:
        scans = scans[:args.frames]
    largest = max(max(s[1]) for s in scans)

    sent = {}
    start = time.monotonic()

    def frames():
        for k, (stamp, ranges, _, odom) in enumerate(scans):
            f = pb.Frame(stamp=stamp, sequence=k,
                         odometry=pb.Pose2(x=odom[0], y=odom[1], theta=odom[2]))
            # The CARMEN fan is implied by the ray count (angle_min = angle_increment = 0); the range
            # limit drops the log's max-range sentinels, as BENCHMARK.md says.
            f.scan.ranges.extend(ranges)
            f.scan.ray_count = len(ranges)
            f.scan.range_max = min(40.0, 0.99 * largest)
            if args.hz > 0:
                time.sleep(max(0.0, start + k / args.hz - time.monotonic()))
            sent[k] = time.monotonic()
            yield f

    channel = grpc.insecure_channel(args.to)
    grpc.channel_ready_future(channel).result(timeout=10)
    stub = pb_grpc.LocalizationStub(channel)
    latencies, kinds = [], {}
    for e in stub.Localize(frames()):
        latencies.append(1000 * (time.monotonic() - sent[e.sequence]))
        kind = pb.EstimateKind.Name(e.kind)
        kinds[kind] = kinds.get(kind, 0) + 1
        if e.kind == pb.ERROR:
            print(f"frame {e.sequence}: error {e.error.code}: {e.error.message}")
        elif not e.HasField("pose"):
            print(f"frame {e.sequence}: {kind:11s} (no pose yet)  server {e.server_ms:.2f} ms")
        else:
            print(f"frame {e.sequence}: {kind:11s} x={e.pose.x:8.3f} y={e.pose.y:8.3f} "
                  f"theta={math.degrees(e.pose.theta):7.2f} deg  inliers {e.inlier_fraction:.2f}  "
                  f"server {e.server_ms:.2f} ms")
    metrics = stub.GetMetrics(pb.MetricsRequest())
    print(f"{len(latencies)} answers of {len(scans)} frames: {kinds}; latency median "
          f"{statistics.median(latencies):.2f} ms, max {max(latencies):.2f} ms; server p99 {metrics.p99_ms:.2f} ms")


if __name__ == "__main__":
    main()
