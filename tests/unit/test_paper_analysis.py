#!/usr/bin/python3
"""Unit tests of python/paper.py's analysis functions on synthetic data with known answers
(ctest unit_test_paper_analysis): the period of Fig. 4(b)'s oscillating stripes, the local
square order of Fig. 3 (and no verdict on a run not finished yet), the pattern wavelength of
Fig. 1, the peaks' wander of Fig. 2.

    /usr/bin/python3 tests/unit/test_paper_analysis.py    (exit status 77: numpy/h5py missing)
"""
import math
import unittest

from paper_module import analysis, common, digest, report  # exits 77 without numpy/h5py
import numpy as np  # noqa: E402


def stripes(t, x0, L=100.0, n=50, wavelength=20.0, angle=0.0, noise=0.0, seed=1):
    """Column-density frames of stripes of the given wavelength whose crests sit at x0(t) along
    their wave vector (at `angle` to x), on an n x n grid of an L x L box."""
    rng = np.random.default_rng(seed)
    c = (np.arange(n) + 0.5) * L / n
    X, Y = np.meshgrid(c, c)  # [iy, ix]
    u = X * math.cos(angle) + Y * math.sin(angle)
    k = 2 * math.pi / wavelength
    frames = [5 + 2 * np.cos(k * (u - x)) + noise * rng.standard_normal(u.shape) for x in x0]
    return np.array(frames)


class OscillationPeriod(unittest.TestCase):
    """Reference: a sinusoid of known period about a quadratic drift (the estimator's model)."""

    def test_pure_sinusoid_about_a_drift(self):
        t = np.arange(0, 200, 2.0)
        x = 1.5 * np.sin(2 * math.pi * t / 40 + 0.3) + 0.01 * t + 2e-5 * t ** 2
        res = digest.oscillation_period(t, x)
        self.assertAlmostEqual(res["period_T"], 40, delta=1.0)
        self.assertGreater(res["explained"], 0.99)
        self.assertAlmostEqual(res["rms_displacement"], 1.5 / math.sqrt(2), delta=0.05)

    def test_noise_explains_little(self):
        rng = np.random.default_rng(3)
        t = np.arange(0, 200, 2.0)
        res = digest.oscillation_period(t, rng.standard_normal(len(t)))
        self.assertLess(res["explained"], 0.3)

    def test_too_few_frames(self):
        self.assertEqual(digest.oscillation_period(np.arange(10.0), np.zeros(10)), {})


class DominantModeTrack(unittest.TestCase):
    """Reference: synthetic stripes whose crest position is known at every frame."""

    def test_position_follows_the_crests(self):
        t = np.arange(0, 160, 2.0)
        x0 = 2.0 * np.sin(2 * math.pi * t / 40) + 0.02 * t  # within lambda/2 per frame
        for angle in (0.0, math.atan2(1, 5)):  # along x, and the mode (5, 1) of a 100 box
            wl = 20.0 if angle == 0 else 100 / math.hypot(5, 1)
            cd = stripes(t, x0, wavelength=wl, angle=angle, noise=0.3)
            tr = digest.dominant_mode_track(cd, 100.0, 100.0)
            self.assertAlmostEqual(2 * math.pi / tr["k"], wl, places=6)
            dx = tr["x"] - x0
            self.assertLess(np.std(dx), 0.05, angle)  # the same track up to a constant
            res = digest.oscillation_period(t, tr["x"])
            self.assertAlmostEqual(res["period_T"], 40, delta=1.5)


def lattice_field(points, L=200.0, n=200, width=2.5):
    """A column-density frame with a Gaussian bump of the given width at each point (periodic)."""
    c = (np.arange(n) + 0.5) * L / n
    X, Y = np.meshgrid(c, c)
    f = np.ones((n, n))
    for px, py in points:
        ddx = (X - px + L / 2) % L - L / 2
        ddy = (Y - py + L / 2) % L - L / 2
        f += 3 * np.exp(-(ddx ** 2 + ddy ** 2) / (2 * width ** 2))
    return f


class LocalBondOrder(unittest.TestCase):
    """Reference: perfect lattices (bond order 1 by construction: each point's m nearest bonds
    are m-fold symmetric) and uncorrelated points (|mean of m random unit phasors| ~ 1/sqrt(m)
    on average: Rayleigh, sqrt(pi/(4m)) = 0.44 for m = 4)."""

    def square(self, a=20.0, L=200.0, angle=0.0, shift=(3.0, 7.0)):
        # A square lattice commensurate with the periodic box (angle 0), or a rotated patch of one
        # (the box edges then break a few bonds).
        pts = [(i * a + shift[0], j * a + shift[1]) for i in range(int(L / a)) for j in range(int(L / a))]
        if angle:
            c, s = math.cos(angle), math.sin(angle)
            pts = [((x - L / 2) * c - (y - L / 2) * s + L / 2, (x - L / 2) * s + (y - L / 2) * c + L / 2)
                   for x, y in pts]
            pts = [(x, y) for x, y in pts if 0 <= x < L and 0 <= y < L]
        return np.array(pts)

    def test_square_lattice(self):
        pts = self.square()
        self.assertAlmostEqual(digest.bond_order(pts, 200, 200, 4), 1.0, places=9)
        self.assertLess(digest.bond_order(pts, 200, 200, 6), 0.5)

    def test_triangular_lattice(self):
        a, L = 20.0, 200.0
        h = a * math.sqrt(3) / 2
        rows = 2 * int(L / h / 2)  # even: the alternating rows are periodic in y
        pts = np.array([((i + 0.5 * (j % 2)) * a, j * h) for i in range(10) for j in range(rows)])
        order6 = digest.bond_order(pts, L, rows * h, 6)
        self.assertGreater(order6, 0.99)

    def test_random_points(self):
        pts = np.random.default_rng(5).uniform(0, 200, size=(400, 2))
        self.assertAlmostEqual(digest.bond_order(pts, 200, 200, 4), math.sqrt(math.pi / 16), delta=0.06)

    def test_walled_box(self):
        # A square lattice that does not fit the box periodically (spacing 23 in 200): with
        # sidewalls (no images, the points within a spacing of a wall left out) it is perfect;
        # taken as periodic, the bonds across the box's edges break it.
        pts = np.array([(5.0 + 23 * i, 5.0 + 23 * j) for i in range(9) for j in range(9)])  # to 189
        self.assertAlmostEqual(digest.bond_order(pts, 200, 200, 4, "xy", 23.0), 1.0, places=9)
        self.assertLess(digest.bond_order(pts, 200, 200, 4), 0.99)
        self.assertLess(digest.bond_order(pts, 200, 200, 4, "none", 23.0), 0.99)  # no walls, no margin
        # walls along x only: images along y. The corner points' 4th neighbour is then the
        # image across y, one spacing along x (at 28.0, not the 32.5 of the diagonal): broken
        # unless the margin drops the points near the x walls only, which leaves those near the
        # y edges in (their bonds across y are images straight down or up: still square)
        self.assertLess(digest.bond_order(pts, 200, 200, 4, "x", 0.0), 0.99)
        self.assertAlmostEqual(digest.bond_order(pts, 200, 200, 4, "x", 23.0), 1.0, places=9)
        with self.assertRaises(ValueError):  # a config's text is not a truth value
            digest.bond_order(pts, 200, 200, 4, "true")

    def test_run_config_walls_name_the_box(self):
        # system.walls = "none" (every periodic run's config) is a periodic box, not a walled one
        frame = np.zeros((200, 200))
        for i in range(8):
            for j in range(8):
                frame[12 + 25 * j, 12 + 25 * i] = 10.0
        none = digest.local_square_order(frame[None], 200, 200, np.array([25.0]), walls="none")
        walled = digest.local_square_order(frame[None], 200, 200, np.array([25.0]), walls="xy")
        self.assertAlmostEqual(none["psi4_local"][0], 1.0, places=6)
        self.assertEqual(none["peaks"][0], 64)
        self.assertAlmostEqual(walled["psi4_local"][0], 1.0, places=6)  # fits both ways

    def test_peaks_found_in_a_field(self):
        pts = self.square(angle=0.0)
        found = digest.pattern_peaks(lattice_field(pts), 200, 200, 20.0)
        self.assertEqual(len(found), len(pts))
        d = np.hypot(*(found[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
        self.assertLess(d.min(axis=1).max(), 1.0)  # every peak within a cell of a bump

    def test_domains_keep_local_order(self):
        # Two square domains at 0 and 30 degrees: the local order stays high (the global psi4
        # of the spectrum would not).
        left = self.square()
        left = left[left[:, 0] < 100]
        right = self.square(angle=math.radians(30))
        right = right[right[:, 0] >= 110]
        frame = lattice_field(np.vstack([left, right]))
        res = digest.local_square_order(frame[None], 200, 200, np.array([20.0]))
        self.assertGreater(res["psi4_local"][0], 0.7)  # random points: 0.44; the domain walls and
        # the rotated patch's cut edges break some bonds
        self.assertEqual(res["peaks"][0], len(left) + len(right))


class OrderKept(unittest.TestCase):
    """Reference: the rule of analysis.order_kept worked by hand on made-up order series."""

    def test_lost_and_kept(self):
        prep = {"order": {"psi4_local": [0.5, 0.6, 0.84, 0.84, 0.84, 0.84, 0.84], "t": list(range(2, 16, 2))}}
        R = analysis.RANDOM_PSI4
        # halfway between random (0.443) and ref (0.84): 0.642; lost at t = 6 (6, 8, 10 below)
        lost = {"order": {"psi4_local": [0.8, 0.7, 0.6, 0.5, 0.45, 0.66, 0.44], "t": [2, 4, 6, 8, 10, 12, 14]},
                "psi4_local": 0.5}
        k = analysis.order_kept(prep, lost)
        self.assertAlmostEqual(k["ref"], 0.84)
        self.assertAlmostEqual(k["kept"], (0.5 - R) / (0.84 - R))
        self.assertEqual((k["ordered"], k["t_lost"]), (False, 6.0))
        # a tenth of the way down: 0.84 - 0.0397 = 0.8003, so 0.8 at t = 2 is below already
        self.assertEqual(k["t_decline"], 2.0)
        falling = {"order": {"psi4_local": [0.84, 0.83, 0.78, 0.79, 0.7, 0.6, 0.5], "t": [2, 4, 6, 8, 10, 12, 14]},
                   "psi4_local": 0.6}
        k = analysis.order_kept(prep, falling)
        self.assertEqual(k["t_decline"], 6.0)
        self.assertFalse(common.finite(k["t_lost"]))  # below halfway only in the last 2 frames
        kept = {"order": {"psi4_local": [0.8] * 7, "t": [2, 4, 6, 8, 10, 12, 14]}, "psi4_local": 0.8}
        k = analysis.order_kept(prep, kept)
        self.assertTrue(k["ordered"])
        self.assertFalse(common.finite(k["t_lost"]))

    def test_no_order_to_keep(self):
        prep = {"order": {"psi4_local": [0.45] * 5, "t": [2, 4, 6, 8, 10]}}
        self.assertIsNone(analysis.order_kept(prep, {"psi4_local": 0.45})["ordered"])


class PartialRuns(unittest.TestCase):
    """A run not finished yet (a digest "stopped" or "running") is shown, marked, and given no
    verdict: its order may still fall in the cycles it has not run."""

    def test_marked_and_no_verdict(self):
        prep = {"order": {"psi4_local": [0.84] * 5, "t": [2, 4, 6, 8, 10]}, "psi4_local": 0.84}
        kept = {"order": {"psi4_local": [0.84] * 5, "t": [2, 4, 6, 8, 10]}, "psi4_local": 0.84}
        digests = {"squares": {"state": "finished", "analysis": prep},
                   "walls-squares": {"state": "finished", "analysis": prep},
                   "a": {"state": "finished", "analysis": kept},
                   "walls-b": {"state": "stopped", "cycles_done": 11, "cycles": 60, "analysis": kept}}
        f = analysis.report_patterns(digests)
        self.assertNotIn("partial", f["a"])
        self.assertEqual(f["walls-b"]["partial"], "11/60 cycles, stopped")
        R = report.Report()
        sec = report.fig3_order_section(f, {"a": "squares persist", "walls-b": "disordered"}, R)
        whats = [c["what"] for c in R.comparisons]
        self.assertIn("fig3 (a): the local square order is kept", whats)
        self.assertFalse(any("walls-b" in w for w in whats), whats)  # ordered so far: no "no"
        row = next(line for line in sec if line.startswith("| walls-b"))
        self.assertIn("so far ordered (partial run: 11/60 cycles, stopped; no verdict)", row)


class PatternWavelength(unittest.TestCase):
    """Reference: hand-counted medians of Fig. 1-like stage tables (λ per stage, patterned?)."""

    def test_long_wave_stages_do_not_drag_the_estimate(self):
        # 8 stages at 20-25 sigma, 3 in which an m = 1 or 2 deformation won some frames
        stages = [(20.0, True)] * 4 + [(22.2, True)] * 2 + [(25.0, True)] * 2 + \
                 [(129.2, True), (44.0, True), (44.6, True)] + [(60.0, False)] * 5
        res = digest.pattern_wavelength(stages)
        self.assertEqual(res["n"], 11)
        self.assertAlmostEqual(res["median"], 22.2)
        self.assertEqual(res["n_long"], 3)
        self.assertEqual((res["low"], res["high"]), (20.0, 25.0))
        self.assertGreater(res["mean"], 30.0)  # what the plain mean would have reported

    def test_no_patterned_stage(self):
        self.assertIsNone(digest.pattern_wavelength([(30.0, False), (float("nan"), True)]))


def peaks_1d(n_frames, jitter, drift=0.0, static=0.0, L=200.0, nx=200, wavelength=20.0, seed=4):
    """Frames of a 1D profile of Gaussian peaks (width 3 sigma) at j * wavelength + static_j +
    drift * t + jitter_j(t): static_j a fixed distortion, jitter_j(t) independent normal draws."""
    rng = np.random.default_rng(seed)
    npk = int(round(L / wavelength))
    x = (np.arange(nx) + 0.5) * L / nx
    base = np.arange(npk) * wavelength + static * rng.standard_normal(npk)
    xi = rng.standard_normal((n_frames, npk))
    frames = []
    for t in range(n_frames):
        pos = base + drift * t + jitter * xi[t]
        d = (x[None, :] - pos[:, None] + L / 2) % L - L / 2
        frames.append(2 + np.exp(-0.5 * (d / 3.0) ** 2).sum(axis=0))
    return np.array(frames)


class LocalWander(unittest.TestCase):
    """Reference: peaks with a known, hand-set jitter about their own places (Fig. 2's measure):
    none gives zero whatever the pattern's distortion and steady drift; the measure scales with
    the jitter and does not see the drift."""

    def test_static_distortion_and_drift_are_not_wander(self):
        res = digest.local_wander(peaks_1d(50, jitter=0.0, drift=0.45, static=1.5), 200.0, 10)
        self.assertEqual(len(res["rms"]), 2)
        self.assertLess(res["mean"], 0.03)

    def test_scales_with_the_jitter_and_ignores_the_drift(self):
        small = digest.local_wander(peaks_1d(50, jitter=0.4), 200.0, 10)["mean"]
        large = digest.local_wander(peaks_1d(50, jitter=0.8), 200.0, 10)["mean"]
        moving = digest.local_wander(peaks_1d(50, jitter=0.4, drift=0.45), 200.0, 10)["mean"]
        # a band of +-m/2 averages a peak's displacement with its neighbours': below the jitter
        self.assertTrue(0.6 * 0.4 < small < 0.4, small)
        self.assertAlmostEqual(large / small, 2.0, delta=0.15)
        self.assertAlmostEqual(moving / small, 1.0, delta=0.05)

    def test_too_few_frames(self):
        self.assertEqual(digest.local_wander(peaks_1d(10, jitter=0.4), 200.0, 10), {})


class Fig1Amplitudes(unittest.TestCase):
    """Reference: a profile a + b cos(2 pi m x / n + p) has the relative mode amplitude b / a
    (hand-derived); the amplitude at reduced Gamma interpolates linearly within one branch."""

    def test_relative_mode_amplitude_of_a_cosine(self):
        n, x = 200, np.arange(200)
        prof = np.array([4.0 + 1.2 * np.cos(2 * math.pi * 9 * x / n + 0.7),
                         2.0 + 0.3 * np.cos(2 * math.pi * 1 * x / n) + 0.1 * np.cos(2 * math.pi * 30 * x / n),
                         3.0 + 0.6 * np.cos(math.pi * x)])  # the Nyquist mode
        np.testing.assert_allclose(digest.relative_mode_amplitude(prof), [0.3, 0.15, 0.2], atol=1e-12)
        self.assertTrue(math.isnan(digest.relative_mode_amplitude(np.zeros((1, n)))[0]))

    def test_amplitude_at_reduced_per_branch_and_key(self):
        rows = [{"Gamma": g, "dir": d, "complete": True, "amp": a, "amp_mass": m}
                for g, d, a, m in ((2.0, 1, 1.0, 0.1), (2.2, 1, 2.0, 0.3), (2.2, -1, 5.0, 0.5),
                                   (2.0, -1, 3.0, 0.4))]
        self.assertAlmostEqual(analysis.amplitude_at_reduced(rows, 2.0, 0.05), 1.5)
        self.assertAlmostEqual(analysis.amplitude_at_reduced(rows, 2.0, 0.05, -1), 4.0)
        self.assertAlmostEqual(analysis.amplitude_at_reduced(rows, 2.0, 0.05, 1, "amp_mass"), 0.2)
        self.assertTrue(math.isnan(analysis.amplitude_at_reduced(rows, 2.0, 0.2)))  # off the branch
        del rows[0]["amp_mass"]  # a digest made before the key existed
        self.assertTrue(math.isnan(analysis.amplitude_at_reduced(rows, 2.0, 0.05, 1, "amp_mass")))


class StripesFigure(unittest.TestCase):
    """The Fig. 4(b) track figure is drawn from a digest's arrays, and skipped without them."""

    def test_drawn_and_skipped(self):
        import os
        import tempfile
        t = np.arange(2, 200, 2)
        arrays = {"stripes/t": t.astype(np.int32), "stripes/amplitude": np.minimum(1.0, t / 100.0),
                  "stripes/x": 0.1 * np.sin(2 * math.pi * t / 40)}
        osc = {"wavelength": 22.4, "rms_displacement": 0.07, "formed_t": 50}
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "stripes.png")
            self.assertTrue(analysis.plot_stripes(osc, arrays, path))
            self.assertGreater(os.path.getsize(path), 1000)
            self.assertFalse(analysis.plot_stripes(osc, {}, os.path.join(d, "none.png")))
            self.assertFalse(os.path.exists(os.path.join(d, "none.png")))


if __name__ == "__main__":
    unittest.main(verbosity=2)
