"""The Python module against the engine it wraps: the same numbers as the command line and the truth
of the simulated office log, errors as Python exceptions with the same messages, and thread safety."""
import math
import os
import threading
import unittest

import numpy as np

import selfloc

DATA = os.environ.get("SELFLOC_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "data"))
OFFICE = os.path.join(DATA, "office.log")


def relative(a, b):
    """Pose of b in a's frame (a, b: x, y, theta)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    c, s = math.cos(a[2]), math.sin(a[2])
    return (c * dx + s * dy, -s * dx + c * dy, math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2])))


class ReadLog(unittest.TestCase):
    def test_office_log(self):
        log = selfloc.read_log(OFFICE)
        self.assertEqual(len(log), 534)
        self.assertEqual(log.poses.shape, (534, 3))
        self.assertEqual(log.odometry.shape, (534, 3))
        self.assertEqual(len(log.scans[0]), 361)
        self.assertAlmostEqual(log.scans[0].angle_min, -math.pi / 2)

    def test_errors_are_python_exceptions_with_the_message(self):
        with self.assertRaises(selfloc.IoError):
            selfloc.read_log("/nonexistent/file.log")
        bad = os.path.join(os.environ.get("TMPDIR", "/tmp"), "selfloc_py_bad_%d.log" % os.getpid())
        with open(bad, "w") as f:
            f.write("FLASER 3 1.0 1.0\n")
        try:
            with self.assertRaises(selfloc.ParseError) as e:
                selfloc.read_log(bad)
            self.assertIn(bad + ":1:", str(e.exception))
            self.assertTrue(issubclass(selfloc.ParseError, selfloc.Error))
        finally:
            os.remove(bad)


class Segments(unittest.TestCase):
    def test_segments_lie_on_the_scan(self):
        log = selfloc.read_log(OFFICE)
        scan = log.scans[20]
        seg = selfloc.segments(scan)
        self.assertEqual(seg.shape[1], 4)
        self.assertGreater(seg.shape[0], 3)
        pts = scan.points()
        # Every segment end is within a few cm of some return (the segments are fitted to them).
        for ax, ay, bx, by in seg:
            for x, y in ((ax, ay), (bx, by)):
                self.assertLess(np.min(np.hypot(pts[:, 0] - x, pts[:, 1] - y)), 0.1)

    def test_a_plain_array_of_ranges_is_a_scan(self):
        log = selfloc.read_log(OFFICE)
        np.testing.assert_array_equal(selfloc.segments(log.scans[5].ranges), selfloc.segments(log.scans[5]))

    def test_unknown_option_names_the_key(self):
        log = selfloc.read_log(OFFICE)
        with self.assertRaises(selfloc.ParseError) as e:
            selfloc.segments(log.scans[0], min_lenght=0.2)
        self.assertIn("unknown key 'extraction.min_lenght'", str(e.exception))
        fewer = selfloc.segments(log.scans[0], min_length=2.0)
        self.assertLess(len(fewer), len(selfloc.segments(log.scans[0])))


class Match(unittest.TestCase):
    def test_recovers_the_relative_pose_without_a_prior(self):
        log = selfloc.read_log(OFFICE)
        ok = 0
        pairs = [(i, i + 4) for i in range(10, 200, 19)]
        for i, j in pairs:
            r = selfloc.match(log.scans[i], log.scans[j], threads=1)
            t = relative(log.poses[i], log.poses[j])
            err = math.hypot(r["pose"][0] - t[0], r["pose"][1] - t[1])
            if err < 0.15 and abs(r["pose"][2] - t[2]) < math.radians(3):
                ok += 1
            self.assertGreater(r["candidates"], 0)
        self.assertGreaterEqual(ok, len(pairs) - 1)

    def test_threads_from_python_are_safe_and_equal_serial(self):
        log = selfloc.read_log(OFFICE)
        pairs = [(i, i + 3) for i in range(30, 130, 10)]
        serial = [selfloc.match(log.scans[i], log.scans[j], threads=1)["pose"] for i, j in pairs]
        results = [None] * len(pairs)

        def work(k):
            i, j = pairs[k]
            results[k] = selfloc.match(log.scans[i], log.scans[j], threads=2)["pose"]

        threads = [threading.Thread(target=work, args=(k,)) for k in range(len(pairs))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(results, serial)


class Integrate(unittest.TestCase):
    def test_office_log_without_loop_closure(self):
        out = selfloc.integrate(OFFICE, loop_closure=False, threads=1)
        traj, grid, report = out["trajectory"], out["grid"], out["report"]
        self.assertEqual(traj.shape, (534, 3))
        self.assertEqual(report["scans"], 534)
        self.assertLess(report["ate_rmse_m"], 0.10)
        self.assertEqual(grid.dtype, np.int8)
        self.assertGreater(np.count_nonzero(grid == 0), 1000)
        self.assertGreater(np.count_nonzero(grid == 100), 100)
        self.assertAlmostEqual(out["grid_resolution"], 0.05)


if __name__ == "__main__":
    unittest.main()
