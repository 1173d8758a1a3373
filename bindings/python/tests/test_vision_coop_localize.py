"""moment_image, the cooperative filters and prior-free localization against independent computations
written here in numpy (and the distributed fleet against the centralized filter), bit-identical results
at every thread count, errors as Python exceptions, and calls from several Python threads."""
import json
import math
import os
import subprocess
import threading
import unittest

import numpy as np

import selfloc

DATA = os.environ.get("SELFLOC_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "data"))
OFFICE = os.path.join(DATA, "office.log")


def moments_reference(image, window):
    """Eq. 9 by brute force in float64: window mean and 4th central moment, windows clipped at the border."""
    img = image.astype(np.float64)
    if img.ndim == 2:
        img = img[:, :, None]
    h, w, _ = img.shape
    r = window // 2
    mean = np.zeros_like(img)
    m4 = np.zeros_like(img)
    for v in range(h):
        for u in range(w):
            win = img[max(0, v - r):min(h, v + r + 1), max(0, u - r):min(w, u + r + 1)].reshape(-1, img.shape[2])
            mu = win.mean(axis=0)
            mean[v, u] = mu
            m4[v, u] = ((win - mu) ** 4).mean(axis=0)
    return mean.reshape(image.shape), m4.reshape(image.shape)


class MomentImage(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(4)
        self.rgb = rng.integers(0, 256, size=(23, 31, 3), dtype=np.uint8)
        self.rgb[5:12, 8:20] = (40, 200, 90)  # a uniform patch: m4 exactly 0 inside

    def test_agrees_with_the_brute_force_formula(self):
        mean, m4 = selfloc.moment_image(self.rgb, window=5, threads=1)
        self.assertEqual(mean.shape, self.rgb.shape)
        self.assertEqual(mean.dtype, np.float32)
        ref_mean, ref_m4 = moments_reference(self.rgb, 5)
        np.testing.assert_allclose(mean, ref_mean, rtol=1e-6, atol=1e-4)
        np.testing.assert_allclose(m4, ref_m4, rtol=1e-5, atol=1e-2)
        self.assertEqual(m4[8, 14, 0], 0.0)

    def test_grey_image_keeps_its_shape(self):
        grey = self.rgb[:, :, 1].copy()
        mean, m4 = selfloc.moment_image(grey, window=3)
        self.assertEqual(mean.shape, grey.shape)
        ref_mean, ref_m4 = moments_reference(grey, 3)
        np.testing.assert_allclose(m4, ref_m4, rtol=1e-5, atol=1e-2)
        # A non-contiguous view is read as the same pixels.
        np.testing.assert_array_equal(selfloc.moment_image(self.rgb[:, :, 1], window=3)[1], m4)

    def test_identical_at_every_thread_count_and_sparse_exact_on_its_grid(self):
        big = np.random.default_rng(9).integers(0, 256, size=(150, 97, 3), dtype=np.uint8)
        one = selfloc.moment_image(big, window=7, threads=1)
        for t in (2, 3, 8):
            got = selfloc.moment_image(big, window=7, threads=t)
            np.testing.assert_array_equal(got[0], one[0])
            np.testing.assert_array_equal(got[1], one[1])
        mean, m4 = selfloc.moment_image(big, window=7, grid_step=4)
        rows, cols = list(range(0, 150, 4)) + [149], list(range(0, 97, 4)) + [96]
        np.testing.assert_array_equal(m4[np.ix_(rows, cols)], one[1][np.ix_(rows, cols)])

    def test_python_threads_get_the_serial_result(self):
        frames = [np.random.default_rng(k).integers(0, 256, size=(60, 80, 3), dtype=np.uint8) for k in range(6)]
        serial = [selfloc.moment_image(f, threads=1)[1] for f in frames]
        out = [None] * len(frames)

        def work(k):
            out[k] = selfloc.moment_image(frames[k], threads=2)[1]

        threads = [threading.Thread(target=work, args=(k,)) for k in range(len(frames))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        for a, b in zip(out, serial):
            np.testing.assert_array_equal(a, b)

    def test_bad_input_is_invalid_argument(self):
        with self.assertRaises(selfloc.InvalidArgument) as e:
            selfloc.moment_image(self.rgb, window=4)
        self.assertIn("window_px", str(e.exception))
        with self.assertRaises(selfloc.InvalidArgument):
            selfloc.moment_image(self.rgb.astype(np.float64))
        with self.assertRaises(selfloc.InvalidArgument):
            selfloc.moment_image(np.zeros((4, 4, 5), dtype=np.uint8))


def compose(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]])


def wrap(t):
    return math.atan2(math.sin(t), math.cos(t))


def relative(a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap(b[2] - a[2])])


class CooperativeFilter(unittest.TestCase):
    def fleet(self):
        poses = np.array([[0.0, 0.0, 0.1], [3.0, 1.0, -0.5], [1.0, 4.0, 2.0], [-2.0, 2.5, 3.0]])
        cov = np.stack([np.diag([0.04, 0.09, 0.01]) * (1 + k) for k in range(4)])
        return poses, cov

    def test_distributed_equals_centralized(self):
        poses, cov = self.fleet()
        d, c = selfloc.CooperativeFleet(poses, cov, threads=2), selfloc.CentralizedFilter(poses, cov)
        rng = np.random.default_rng(1)
        Q = np.diag([1e-3, 1e-3, 1e-4])
        for step in range(30):
            k = step % 4
            u = (0.2, 0.05 * rng.standard_normal(), 0.1 * rng.standard_normal())
            d.predict(k, u, Q)
            c.predict(k, u, Q)
            i, j = rng.choice(4, size=2, replace=False)
            T = relative(poses[i], poses[j]) + 0.01 * rng.standard_normal(3)
            for f in (d, c):
                f.update("relative_pose", i=int(i), j=int(j), T_ij=T, covariance=np.diag([0.01, 0.01, 0.002]))
                f.update("landmark", i=k, landmark=(5.0, 5.0), range=6.0, bearing=0.3, sigma_range=0.1,
                         sigma_bearing=0.05)
        np.testing.assert_allclose(d.poses, c.poses, rtol=0, atol=1e-9)
        np.testing.assert_allclose(d.covariance(), c.covariance(), rtol=1e-9, atol=1e-12)

    def test_relative_pose_update_equals_an_ekf_written_in_numpy(self):
        poses, cov = self.fleet()
        poses, cov = poses[:2], cov[:2]
        z, R = np.array([3.2, 0.3, -0.55]), np.diag([0.02, 0.03, 0.004])
        x = poses.reshape(-1).copy()
        P = np.zeros((6, 6))
        P[:3, :3], P[3:, 3:] = cov[0], cov[1]

        def h(x):
            return relative(x[:3], x[3:])

        H = np.zeros((3, 6))
        eps = 1e-6
        for k in range(6):
            d = np.zeros(6)
            d[k] = eps
            H[:, k] = (h(x + d) - h(x - d)) / (2 * eps)
        nu = z - h(x)
        nu[2] = wrap(nu[2])
        S = H @ P @ H.T + R
        K = P @ H.T @ np.linalg.inv(S)
        x_new = x + K @ nu
        P_new = P - K @ S @ K.T
        f = selfloc.CooperativeFleet(poses, cov)
        f.update("relative_pose", i=0, j=1, T_ij=z, covariance=R)
        np.testing.assert_allclose(f.poses.reshape(-1), x_new, atol=1e-7)
        np.testing.assert_allclose(f.covariance(), P_new, atol=1e-8)

    def test_bad_measurements_are_invalid_argument(self):
        poses, cov = self.fleet()
        f = selfloc.CooperativeFleet(poses, cov)
        with self.assertRaises(selfloc.InvalidArgument):
            f.update("relative_pose", i=0, j=0, T_ij=(1, 0, 0), covariance=np.eye(3))
        with self.assertRaises(selfloc.InvalidArgument) as e:
            f.update("sonar", i=0)
        self.assertIn("sonar", str(e.exception))
        with self.assertRaises(selfloc.InvalidArgument):
            selfloc.CooperativeFleet(poses, cov[:3])
        before = f.poses
        with self.assertRaises(selfloc.InvalidArgument):
            f.update("relative_pose", i=0, j=9, T_ij=(1, 0, 0), covariance=np.eye(3))
        np.testing.assert_array_equal(f.poses, before)


def transformed(segments, pose):
    c, s = math.cos(pose[2]), math.sin(pose[2])
    out = segments.copy()
    for k in (0, 2):
        out[:, k] = pose[0] + c * segments[:, k] - s * segments[:, k + 1]
        out[:, k + 1] = pose[1] + s * segments[:, k] + c * segments[:, k + 1]
    return out


class Localize(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.log = selfloc.read_log(OFFICE)
        cls.queries = list(range(21, 534, 50))  # P2's queries (i mod 10 = 1), a sample

    def test_finds_odd_scans_in_the_map_of_the_even_ones_without_a_prior(self):
        # The map built here in numpy: every even scan's segments at its reference pose, unmerged.
        raw = np.vstack([transformed(selfloc.segments(self.log.scans[i]), self.log.poses[i])
                         for i in range(0, len(self.log), 2)])
        loc = selfloc.Localizer(raw, threads=2)
        ok = 0
        for i in self.queries:
            r = loc.localize(self.log.scans[i])
            truth = self.log.poses[i]
            if r["found"] and math.hypot(r["pose"][0] - truth[0], r["pose"][1] - truth[1]) < 0.2 and \
                    abs(wrap(r["pose"][2] - truth[2])) < math.radians(3):
                ok += 1
        # The office is symmetric: `selfloc relocalize data/office.log` finds 68.5 % of its queries.
        self.assertGreaterEqual(ok, len(self.queries) // 2)

    def test_equals_the_relocalize_command_query_for_query(self):
        exe = os.path.join(os.path.dirname(selfloc.__file__), "..", "bin", "selfloc")
        if not os.path.exists(exe):
            self.skipTest(exe + " not built")
        out = os.path.join(os.environ.get("TMPDIR", "/tmp"), "selfloc_py_p2_%d.json" % os.getpid())
        try:
            subprocess.run([exe, "relocalize", OFFICE, "--threads", "1", "--json", out], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            with open(out) as f:
                p2 = {q["scan"]: q for q in json.load(f)["per_query"]}
        finally:
            for name in (out, out[:-5] + ".config.yaml"):
                if os.path.exists(name):
                    os.remove(name)
        loc = selfloc.Localizer(selfloc.complete_map(self.log), threads=2)
        for i in self.queries:
            r = loc.localize(self.log.scans[i])
            self.assertEqual(r["found"], p2[i]["found"], i)
            self.assertAlmostEqual(r["score"], p2[i]["score"], places=8, msg=i)
            self.assertEqual(r["hypotheses"], p2[i]["hypotheses"], i)

    def test_the_function_equals_the_class_at_any_thread_count(self):
        m = selfloc.complete_map(self.log)
        part = selfloc.segments(self.log.scans[101])
        a = selfloc.localize(m, part, threads=1)
        b = selfloc.Localizer(m, threads=3).localize(part)
        self.assertEqual(a["pose"], b["pose"])
        self.assertEqual(a["score"], b["score"])

    def test_bad_maps_are_invalid_argument(self):
        with self.assertRaises(selfloc.InvalidArgument):
            selfloc.Localizer(np.zeros((3, 3)))
        with self.assertRaises(selfloc.InvalidArgument):
            selfloc.localize(np.ones((5, 4)), np.zeros((0, 4)))


if __name__ == "__main__":
    unittest.main()
