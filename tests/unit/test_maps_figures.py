#!/usr/bin/python3
"""Unit tests of python/mapslib (python/maps.py, `make maps`) on synthetic digests with known
answers (ctest unit_test_maps_figures): the boundaries between regions of a map drawn from its
labels, the label grid and the edge of the flat layer in MAPS.md, the dispersion relation as
written in docs/phase-diagrams.md, the points of the map files (88 each, named as the sweep
names them) and the cost model's numbers quoted in the docs, and that every picture is drawn
from digests alone (also for a map with points not run yet); the continuations (mapslib/
continuations.py): their verdict on synthetic frames, their runs, their run files against the
map files, and their place in the planner.

    /usr/bin/python3 tests/unit/test_maps_figures.py    (exit status 77: numpy/h5py missing)
"""
import os
import tempfile
import unittest

import paper_module  # noqa: F401  (exits 77 without numpy/h5py; python/ on the path)
import mapslib  # noqa: E402,F401
from mapslib import continuations, figures, maps  # noqa: E402
import numpy as np  # noqa: E402
import matplotlib.colors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import plot_sweep  # noqa: E402


def point(m, i, g, f, pattern, response="f/2", settle="settled", state="finished", wavelength=3.0, amplitude=None):
    p = maps.MapPoint(name=f"{m}-{i:04d}", file="x.toml", map=m, point=f"{i:04d}", index=i, Gamma=g, fstar=f)
    doc = {"state": state, "N": 100, "Lx": 10.0, "Ly": 10.0, "H": 2.0, "wall_s": 10.0, "collisions": 1e6,
           "summary": {"pattern": pattern, "response": response, "settle": settle, "pattern_wavelength": wavelength,
                       "amplitude": amplitude, "H": 2.0, "settled_cycle": 30.0}}
    return figures.Point(p, doc, {"column_density": np.full((10, 10), 5, np.uint8)})


def grid(labels, m="frictional"):
    """labels[row][col]: rows Gamma 2, 3, ... (bottom first), columns f* 0.2, 0.3, ..."""
    out, i = [], 0
    for r, row in enumerate(labels):
        for c, lab in enumerate(row):
            pattern, _, resp = lab.partition("/")
            out.append(point(m, i, 2.0 + r, round(0.2 + 0.1 * c, 6), pattern,
                             "f/4" if resp == "4" else ("" if pattern == "flat" else "f/2")))
            i += 1
    return out


class Boundaries(unittest.TestCase):
    """Reference: the segments between grid neighbours of different (pattern, response)."""

    def test_onset_line_of_a_flat_row(self):
        pts = grid([["flat", "flat", "flat"], ["squares", "squares", "stripes"]])
        segs = figures.boundaries(pts)
        horiz = sorted(s for s in segs if s[0][1] == s[1][1])
        vert = [s for s in segs if s[0][0] == s[1][0]]
        # the flat row against the patterned row: 3 horizontal segments at Gamma 2.5, all onset
        self.assertEqual(len(horiz), 3)
        for (x0, y0), (x1, y1), onset in horiz:
            self.assertAlmostEqual(y0, 2.5)
            self.assertTrue(onset)
        # squares | stripes between f* 0.3 and 0.4 in the top row: one vertical, not onset
        self.assertEqual(len(vert), 1)
        (x0, y0), (x1, y1), onset = vert[0]
        self.assertAlmostEqual(x0, 0.35)
        self.assertEqual((y0, y1), (2.5, 3.5))
        self.assertFalse(onset)

    def test_response_separates_regions_and_unfinished_points_draw_nothing(self):
        pts = grid([["squares", "squares/4"]])
        self.assertEqual(len(figures.boundaries(pts)), 1)
        pts[1] = point("frictional", 1, 2.0, 0.3, "squares", state="running")
        self.assertEqual(figures.boundaries(pts), [])


class Tables(unittest.TestCase):
    def test_label_grid_and_onsets(self):
        pts = grid([["flat", "flat"], ["flat", "stripes"], ["squares/4", "stripes"]])
        pts[5] = point("frictional", 5, 4.0, 0.3, "stripes", settle="unsettled")
        lines = figures.label_grid(pts)
        self.assertEqual(lines[0], "| Γ \\ f* | 0.2 | 0.3 |")
        self.assertEqual(lines[2], "| 4 | Sq/4 | St? |")   # top row first; ? unsettled
        self.assertEqual(lines[4], "| 2 | F | F |")
        onsets = figures.onsets(pts)
        self.assertIn("| 0.2 | 3 | 4 (squares, f/4; λ 3σ) | 3.5 | none |", onsets)
        self.assertIn("| 0.3 | 2 | 3 (stripes, f/2; λ 3σ) | 2.5 | none |", onsets)

    def test_onsets_from_a_column_with_points_not_finished(self):
        """Reference, by hand: the edge is bounded by the finished points, and every unfinished
        point below the first patterned one is listed (a pattern there would lower the edge)."""
        pts = grid([["flat", "flat", "flat", "flat"], ["flat", "flat", "flat", "flat"],
                    ["flat", "squares", "flat", "flat"], ["stripes", "stripes", "flat", "flat"]])
        for i in (0, 4, 1, 5, 6, 3, 7, 11):   # not finished (index = 4 row + column), see below
            q = pts[i]
            pts[i] = point("frictional", i, q.p.Gamma, q.p.fstar, "flat", state="running")
        onsets = figures.onsets(pts)
        # f* 0.2: 2, 3 running; 4 flat; 5 stripes -> the neighbours 4 | 5
        self.assertIn("| 0.2 | 4 | 5 (stripes, f/2; λ 3σ) | 4.5 | 2, 3 |", onsets)
        # f* 0.3: 2, 3 running; 4 squares -> at most 4
        self.assertIn("| 0.3 | – | 4 (squares, f/2; λ 3σ) | ≤ 4 | 2, 3 |", onsets)
        # f* 0.4: 2 flat, 3 running, 4 flat, 5 flat -> no pattern; the flat layer reaches 5
        self.assertIn("| 0.4 | 5 | – | > 5 | 3 |", onsets)
        # f* 0.5: 2, 3, 4 running, 5 flat
        self.assertIn("| 0.5 | 5 | – | > 5 | 2, 3, 4 |", onsets)
        pts[6] = point("frictional", 6, 3.0, 0.4, "flat")
        pts[10] = point("frictional", 10, 4.0, 0.4, "flat", state="running")
        pts[14] = point("frictional", 14, 5.0, 0.4, "stripes")
        # f* 0.4: 2, 3 flat, 4 running, 5 stripes -> between 3 and 5
        self.assertIn("| 0.4 | 3 | 5 (stripes, f/2; λ 3σ) | 3–5 | 4 |", figures.onsets(pts))

    def test_the_first_patterned_point_says_how_strong_and_how_long(self):
        """Reference, by hand: a box-scale mode (lambda 9.7 in a 10-sigma box: 1.06 spots < 7,
        box-limited) of envelope amplitude 0.24 sigma is labelled with its dagger, wavelength and
        amplitude, so that it reads differently from a standing wave at the onset."""
        pts = [point("frictional", 0, 2.0, 0.3, "stripes", wavelength=9.7, amplitude=0.2437),
               point("frictional", 1, 2.5, 0.3, "disordered", wavelength=2.8, amplitude=1.12)]
        self.assertIn("| 0.3 | – | 2 (stripes†, f/2; λ 10σ; amplitude 0.24σ) | ≤ 2 | none |", figures.onsets(pts))
        self.assertEqual(figures.flat_amplitudes(pts), "")
        pts += [point("frictional", 2, 2.0, 0.4, "flat", response="", amplitude=0.131),
                point("frictional", 3, 2.5, 0.4, "flat", response="", amplitude=0.486),
                point("frictional", 4, 3.0, 0.4, "flat", response="", amplitude=9.0, state="running")]
        self.assertEqual(figures.flat_amplitudes(pts), "; the flat points' own: 0.13–0.49σ")


class BoxLimited(unittest.TestCase):
    """Reference: a lattice label needs 7 peaks or holes (kLatticePoints, src/analysis/pattern.cpp);
    a 10-sigma box holds (10 / lambda)^2 spots: 6.25 at lambda 4 (box-limited), 7.1 at lambda 3.75
    (not); a flat point never is."""

    def test_the_flag_and_its_mark_in_the_table(self):
        pts = [point("frictional", 0, 2.0, 0.2, "disordered", wavelength=4.0),
               point("frictional", 1, 2.0, 0.3, "squares", wavelength=3.75),
               point("frictional", 2, 2.0, 0.4, "flat", response="", wavelength=9.0),
               point("frictional", 3, 2.0, 0.5, "disordered", state="running", wavelength=9.0)]
        self.assertEqual([q.box_limited for q in pts], [True, False, False, False])
        self.assertEqual(figures.label_grid(pts)[2], "| 2 | D† | Sq | F | · |")


class Symbols(unittest.TestCase):
    """Reference: the legend of phase-diagrams.png and of the sweep's phase-diagram.png (one rule,
    plot_sweep.symbol_fill): f/2 filled and outlined in black, f/4 hollow in the pattern's colour,
    an undetermined response pale (the colour 60% of the way to white: #444444 -> #b4b4b4) without
    an outline; flat is filled whatever its response field says. The three must differ, or the
    legend cannot tell them apart; and the maps and the sweep plot must draw a point alike."""

    def test_the_three_responses_look_different(self):
        grey = "#444444"
        self.assertEqual(plot_sweep.symbol_fill("disordered", "f/2", grey), (grey, "k", 0.6))
        self.assertEqual(plot_sweep.symbol_fill("disordered", "f/4", grey), ("none", grey, 1.4))
        self.assertEqual(plot_sweep.symbol_fill("disordered", "", grey), ("#b4b4b4", "#b4b4b4", 0.6))
        self.assertEqual(plot_sweep.symbol_fill("flat", "", grey), (grey, "k", 0.6))

    def faces(self, draw):
        fig, ax = plt.subplots()
        draw(ax)
        out = [tuple(np.round(c.get_facecolor()[0], 3)) if len(c.get_facecolor()) else None
               for c in ax.collections]
        plt.close(fig)
        return out

    def test_the_maps_and_the_sweep_plot_draw_a_point_alike(self):
        pale = tuple(np.round(matplotlib.colors.to_rgba("#b4b4b4"), 3))
        q = point("frictional", 0, 3.0, 0.2, "disordered", response="", settle="unsettled")
        from_map = self.faces(lambda ax: figures._draw_point(ax, q))
        self.assertEqual(from_map[0], pale)
        self.assertEqual(len(from_map), 2)              # the symbol and its dashed unsettled ring
        rows = [{"fstar": "0.2", "Gamma": "3", "pattern": "disordered", "response": "", "state": "finished",
                 "settle": "unsettled"}]
        with tempfile.TemporaryDirectory() as d:
            drawn = []
            real = plot_sweep.draw_symbol
            plot_sweep.draw_symbol = lambda *a: drawn.append(a) or real(*a)
            try:
                plot_sweep.phase_diagram(["Gamma", "fstar"], rows, os.path.join(d, "p.png"), "t")
            finally:
                plot_sweep.draw_symbol = real
            self.assertTrue(os.path.getsize(os.path.join(d, "p.png")) > 0)
        self.assertEqual([a[1:] for a in drawn], [(0.2, 3.0, "disordered", "", True)])
        self.assertEqual(self.faces(lambda ax: plot_sweep.draw_symbol(ax, *drawn[0][1:])), from_map)
        self.assertEqual(plot_sweep.legend_symbol("disordered", "").get_label(),
                         "disordered (response undetermined)")


class MeasuredCost(unittest.TestCase):
    """Reference, by hand: collisions / (N cycles_done) per point; what is left = rate x N x
    cycles left (least: warm-up + frames x strobe_every; most: the cap), a point not run taking
    the model's rate times the median measured/model ratio of its Gamma row."""

    def make(self, i, g, f, state, cycles_done, collisions):
        p = maps.MapPoint(name=f"frictional-{i:04d}", file="x.toml", map="frictional", point=f"{i:04d}",
                          index=i, Gamma=g, fstar=f,
                          settings={"N": 100, "cycles": 120, "warm_up": 20, "frames": 10, "strobe_every": 2})
        doc = {"state": state, "N": 100, "cycles_done": cycles_done, "collisions": collisions,
               "wall_s": 1.0} if state != "not run" else None
        return figures.Point(p, doc, {})

    def test_rates_grid_and_what_is_left(self):
        m = maps.MAPS["full"][0]
        model = maps.collisions_per_grain_cycle(m.mu, 0.3)
        pts = [self.make(0, 2.0, 0.2, "finished", 40, 100 * 40 * 500.0),     # 500 per grain per cycle
               self.make(1, 2.0, 0.3, "not run", 0, 0.0),
               self.make(2, 2.5, 0.2, "stopped", 10, 100 * 10 * 300.0),      # 300, 10 cycles done
               self.make(3, 2.5, 0.3, "not run", 0, 0.0)]
        self.assertAlmostEqual(pts[0].collisions_per_grain_cycle, 500.0)
        self.assertIsNone(pts[1].collisions_per_grain_cycle)
        lines = figures.cost_grid(pts)
        self.assertEqual(lines[2], "| 2.5 | 300* | · |")
        self.assertEqual(lines[3], "| 2 | 500 | · |")
        lo, hi = figures.cost_left(m, pts, rate=1000.0)
        r2 = 500.0 / maps.collisions_per_grain_cycle(m.mu, 0.2)      # the Gamma = 2 row's ratio
        r25 = 300.0 / maps.collisions_per_grain_cycle(m.mu, 0.2)
        want_lo = 100 * (300.0 * 30 + model * r2 * 40 + model * r25 * 40) / 1000.0 / 3600
        want_hi = 100 * (300.0 * 110 + model * r2 * 120 + model * r25 * 120) / 1000.0 / 3600
        self.assertAlmostEqual(lo, want_lo)
        self.assertAlmostEqual(hi, want_hi)


class PlannerEstimate(unittest.TestCase):
    """MapPipeline.estimated_wall_s (--budget): a point's collisions per grain per cycle are its
    own measured ones, else the f* model times its Gamma row's measured/model ratio (a frictional
    row not run yet: session 12's, PRIOR_RATIOS); times N and the cap (120 cycles), at RATE_FAST."""

    def test_the_gamma_row_corrects_the_model(self):
        from mapslib.pipeline import MapPipeline
        from paperlib.results import write_json_atomic
        m = maps.MAPS["full"][0]
        pts = maps.map_points(m)
        with tempfile.TemporaryDirectory() as tmp:
            results = os.path.join(tmp, "results")
            model0 = maps.collisions_per_grain_cycle(m.mu, pts[0].fstar)
            doc = {"state": "stopped", "N": 60000, "cycles_done": 3,
                   "collisions": 60000 * 3 * 20 * model0}  # point 0 (Gamma 2): 20 x the model
            os.makedirs(os.path.join(results, pts[0].name))
            write_json_atomic(os.path.join(results, pts[0].name, "digest.json"), doc)
            pipe = MapPipeline("full", pts, os.path.join(tmp, "out"), results, "/nonexistent", 1)
            at_cap = lambda c: c * 60000 * 120 / maps.RATE_FAST  # noqa: E731
            self.assertAlmostEqual(pipe.estimated_wall_s(pts[0]), at_cap(20 * model0))  # its own
            model1 = maps.collisions_per_grain_cycle(m.mu, pts[1].fstar)
            self.assertAlmostEqual(pipe.estimated_wall_s(pts[1]), at_cap(20 * model1))  # its row's
            model9 = maps.collisions_per_grain_cycle(m.mu, pts[9].fstar)     # Gamma 2.5: no data
            self.assertAlmostEqual(pipe.estimated_wall_s(pts[9]), at_cap(model9))
            model41 = maps.collisions_per_grain_cycle(m.mu, pts[41].fstar)   # Gamma 4.5: session 12's
            self.assertAlmostEqual(pipe.estimated_wall_s(pts[41]), at_cap(32.3 * model41))
            fl = maps.map_points(maps.MAPS["full"][1])                       # frictionless: no prior
            self.assertAlmostEqual(maps.expected_rate(fl[41], 0.0, None, {}),
                                   maps.collisions_per_grain_cycle(0.0, fl[41].fstar))


class Dispersion(unittest.TestCase):
    def test_the_relation_of_the_docs(self):
        # lambda / H = 1.0 + 1.1 f*^-1.32 (docs/phase-diagrams.md quotes 7.2 at 0.27, 2.3 at 0.9)
        self.assertAlmostEqual(float(figures.dispersion(1.0)), 2.1)
        self.assertAlmostEqual(float(figures.dispersion(0.27)), 7.19, places=2)
        self.assertAlmostEqual(float(figures.dispersion(0.9)), 2.26, places=2)


class MapFiles(unittest.TestCase):
    """Reference: examples/phase-diagram*.toml (Gamma 2..7 by 0.5 x f* 0.2..0.9; oscillon's
    sweep numbers them with the first axis slowest), and the cost table of the docs."""

    def test_points(self):
        for m in maps.MAPS["full"]:
            pts = maps.map_points(m)
            self.assertEqual(len(pts), 88)
            self.assertEqual(pts[0].sets, ("drive.Gamma=2", "drive.fstar=0.2"))
            self.assertEqual(pts[9].sets, ("drive.Gamma=2.5", "drive.fstar=0.3"))
            self.assertEqual(pts[87].name, f"{m.name}-0087")
            self.assertEqual(pts[0].settings["cycles"], 120)
            self.assertEqual(pts[0].settings["frames"], 10)
            # 20 warm-up cycles + 10 frames of one parity out of 20 strobed every cycle
            self.assertEqual(pts[0].settings["parity"], "best")
            self.assertEqual(maps.least_cycles(pts[0].settings), 40)

    def test_cost_quoted_in_the_docs(self):
        fr, fl = (maps.map_cost(m) for m in maps.MAPS["full"])
        self.assertEqual([round(x) for x in fr["core_hours_fast"]], [14, 42])
        self.assertEqual([round(x) for x in fl["core_hours_fast"]], [6, 19])
        self.assertEqual([round(x) for x in fr["core_hours_slow"]], [46, 138])


class ContinuationVerdict(unittest.TestCase):
    """Reference, by hand, on synthetic frames: the parity whose last PARITY_WINDOW frames have the
    larger median snr; over its frames of the last VERDICT_CYCLES cycles the label counts, the
    wavelength (min, median, max), the responses, the final label and the cycle since which it
    holds."""

    @staticmethod
    def frames(n, start=40):
        # odd cycles: stripes (code 1) at snr 6, lambda 20 + (cycle % 3); even: flat (0) at snr 1.8
        cyc = list(range(start, start + n))
        return {"cycle": cyc, "pattern": [1 if c % 2 else 0 for c in cyc],
                "pattern_wavelength": [20.0 + c % 3 for c in cyc], "coherence": [0.7] * n,
                "snr": [6.0 if c % 2 else 1.8 for c in cyc], "response": [4] * n}

    def test_the_parity_that_shows_the_pattern(self):
        v = continuations.verdict(self.frames(300))
        self.assertEqual(v["parity"], 1)
        # cycles 40..339: the last 100 are 240..339, odd ones 241..339: 50 frames
        self.assertEqual((v["frames"], v["from_cycle"], v["to_cycle"]), (50, 241, 339))
        self.assertEqual(v["labels"], {"stripes": 50})
        self.assertEqual(v["responses"], {"f/4": 50})
        self.assertEqual(v["wavelength"], [20.0, 21.0, 22.0])
        self.assertEqual((v["final"], v["final_since"]), ("stripes", 41))
        self.assertEqual(v["last_frame"], 299)

    def test_the_final_label_since_and_counts(self):
        f = self.frames(300)
        for i, c in enumerate(f["cycle"]):   # odd frames disordered (4) until cycle 277
            if c % 2 and c < 277:
                f["pattern"][i] = 4
        v = continuations.verdict(f)
        self.assertEqual(v["labels"], {"stripes": 32, "disordered": 18})   # 277..339 odd: 32
        self.assertEqual((v["final"], v["final_since"]), ("stripes", 277))

    def test_what_it_ends_in(self):
        # held 20 cycles (or more) -> the final label; else a 2/3 majority; else mixed
        v = {"final": "stripes", "final_since": 300, "to_cycle": 320, "frames": 50,
             "labels": {"stripes": 11, "disordered": 39}}
        self.assertEqual(continuations.outcome(v), "stripes")
        v.update(final_since=306, labels={"stripes": 34, "disordered": 16})   # 14 cycles, 68%
        self.assertEqual(continuations.outcome(v), "stripes")
        v.update(labels={"stripes": 33, "disordered": 17})                    # 14 cycles, 66%
        self.assertEqual(continuations.outcome(v), "mixed")

    def test_the_grid_marks_continued_points(self):
        pts = grid([["squares", "disordered"]])
        cont = [continuations.Continuation(name="frictional-0001-continued", file="x.toml",
                                           start_from="frictional-0001", point="frictional-0001")]
        docs = {"frictional-0001-continued": {"state": "finished", "verdict": {
            "final": "stripes", "final_since": 100, "to_cycle": 200, "frames": 50,
            "labels": {"stripes": 50}, "responses": {"f/4": 40, "undetermined": 10}}}}
        labels = figures.continued_labels(cont, docs)
        self.assertEqual(labels, {"frictional-0001": "St/4"})
        self.assertEqual(figures.label_grid(pts, labels)[2], "| 2 | Sq | D →St/4 |")
        docs["frictional-0001-continued"]["state"] = "stopped"                # unfinished: no mark
        self.assertEqual(figures.continued_labels(cont, docs), {})

    def test_a_tie_takes_the_last_frames_parity_and_no_frames_no_verdict(self):
        f = self.frames(10)
        f["snr"] = [3.0] * 10
        self.assertEqual(continuations.verdict(f)["parity"], 49 % 2)
        self.assertIsNone(continuations.verdict({"cycle": []}))


class Continuations(unittest.TestCase):
    """Reference: CONTINUATIONS and the map files; each continuation's run file holds its map's
    layer, materials and output (the sweep file's base), one stage, no settle rule."""

    def test_runs_of_each_mode(self):
        for mode in ("full", "quick"):
            pts = maps.mode_points(mode)
            runs = continuations.continuations(mode, pts)
            self.assertEqual(len(runs), len(continuations.CONTINUATIONS[mode]))
            for r, (name, cycles, _) in zip(runs, continuations.CONTINUATIONS[mode]):
                p = next(q for q in pts if q.name == name)
                self.assertEqual((r.name, r.start_from, r.point), (f"{name}-continued", name, name))
                self.assertEqual(r.sets, (f"drive.Gamma={p.Gamma:g}", f"drive.fstar={p.fstar:g}",
                                          f"stage.1.cycles={cycles}"))
                self.assertEqual(r.definition()["initial_state"], name)
        self.assertEqual(continuations.continuations("full", maps.mode_points("full"))[0].sets,
                         ("drive.Gamma=6", "drive.fstar=0.8", "stage.1.cycles=300"))
        with self.assertRaises(ValueError):
            continuations.continuations("full", maps.mode_points("quick"))

    def test_run_files_agree_with_the_map_files(self):
        import tomllib
        for mode in ("full", "quick"):
            for m in maps.MAPS[mode]:
                path = os.path.join(paper_module.ROOT, continuations.run_file(mode, m.name))
                if not os.path.exists(path):
                    self.assertFalse(any(r.map == m.name for r in continuations.continuations(
                        mode, maps.mode_points(mode))), f"{path} is missing")
                    continue
                with open(os.path.join(paper_module.ROOT, m.file), "rb") as fh:
                    base = tomllib.load(fh)["base"]
                with open(path, "rb") as fh:
                    run = tomllib.load(fh)
                for table in ("system", "grains", "plate", "sidewalls"):
                    self.assertEqual(run.get(table, {}), base.get(table, {}), f"{path} [{table}]")
                self.assertEqual(run["output"], base["output"], f"{path} [output]")
                self.assertEqual(run["output"]["strobe_every"], 1, path)
                self.assertNotIn("settle", run, path)
                self.assertEqual(len(run["stage"]), 1, path)
                self.assertEqual(set(run["stage"][0]), {"name", "cycles"}, path)

    def test_the_planner_costs_a_continuation_at_its_points_rate(self):
        from mapslib.pipeline import MapPipeline
        from paperlib.results import write_json_atomic
        pts = maps.mode_points("full")
        runs = pts + continuations.continuations("full", pts)
        r = next(c for c in runs if c.name == "frictional-0070-continued")     # 300 cycles
        with tempfile.TemporaryDirectory() as tmp:
            results = os.path.join(tmp, "results")
            os.makedirs(os.path.join(results, r.point))
            write_json_atomic(os.path.join(results, r.point, "digest.json"),
                              {"state": "finished", "N": 60000, "cycles_done": 40, "collisions": 60000 * 40 * 72.0})
            pipe = MapPipeline("full", runs, os.path.join(tmp, "out"), results, "/nonexistent", 1)
            self.assertAlmostEqual(pipe.estimated_wall_s(r), 72.0 * 60000 * 300 / maps.RATE_FAST)
            self.assertEqual(pipe.dir(r), os.path.join(tmp, "out", "continue", r.name))
            self.assertIn(r.point, pipe.dependents)


class Drawing(unittest.TestCase):
    def test_every_figure_from_digests_even_when_points_are_missing(self):
        with tempfile.TemporaryDirectory() as d:
            fig_dir = os.path.join(d, "figures")
            files = figures.draw_all("quick", os.path.join(d, "results"), fig_dir, os.path.join(d, "MAPS.md"))
            for f in ("phase-diagrams.png", "thumbnails-frictional.png", "thumbnails-frictionless.png",
                      "wavelength.png", "continuations.png", "frictional.csv", "frictionless.csv"):
                self.assertGreater(os.path.getsize(os.path.join(fig_dir, f)), 0, f)
            with open(files["report"]) as fh:
                text = fh.read()
            self.assertIn("0 of 4 points finished", text)
            self.assertIn("| frictional-0000-continued | the chain of a continuation", text)


if __name__ == "__main__":
    unittest.main()
