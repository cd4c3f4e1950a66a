"""The runs of each mode (name, run file, --set overrides, what it is for), and what each full-mode
run costs (the --budget planner's estimates)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Tuple


FRICTIONLESS = ("grains.beta0=-1", "grains.mu=0", "plate.beta0=-1", "plate.mu=0")
NO_MU = ("grains.mu=0", "plate.mu=0")
E05 = ("grains.e0=0.5", "plate.e0=0.5")


@dataclass
class Run:
    name: str
    file: str                       # relative to the repository root
    sets: Tuple[str, ...] = ()      # --set key=value
    role: str = ""                  # fig1 | fig2 | sec4c | fig5 | fig3 | fig4
    variant: str = ""               # role-specific label
    start_from: Optional[str] = None  # run whose final checkpoint is system.initial_state
    what: str = ""                  # one line for the report

    def definition(self) -> dict:
        """What the run is, as its digest records it: the run file, the --set overrides and the
        run whose final state is its initial state, by name (its path differs per machine)."""
        return {"file": self.file, "sets": list(self.sets), "initial_state": self.start_from}

    def all_sets(self, initial_state: Optional[str]) -> Tuple[str, ...]:
        """The --set overrides, with system.initial_state = the path of the state to start from."""
        if initial_state:
            return (f"system.initial_state={initial_state}",) + self.sets
        return self.sets


def sec4c_runs(file: str) -> List[Run]:
    runs = []
    for cond, extra, label in (("a", (), "Gamma = 3.0, f* = 0.27 (Fig. 4a)"),
                               ("b", ("drive.fstar=0.44",), "Gamma = 3.0, f* = 0.44 (Fig. 4b)")):
        runs += [
            Run(f"sec4c-{cond}-frictional", file, extra, "sec4c", f"{cond}:frictional",
                what=f"Sec. IV C, {label}: frictional, e0 = 0.7"),
            Run(f"sec4c-{cond}-frictionless", file, extra + NO_MU, "sec4c", f"{cond}:frictionless",
                what=f"Sec. IV C, {label}: mu = 0, e0 = 0.7"),
            Run(f"sec4c-{cond}-frictionless-e05", file, extra + NO_MU + E05, "sec4c",
                f"{cond}:frictionless-e05", what=f"Sec. IV C, {label}: mu = 0, e0 = 0.5"),
        ]
    return runs


def quick_runs() -> List[Run]:
    q = "paper/runs/"
    # The most expensive first, so that the two cores stay busy until the end (measured on the
    # 2-core machine, one core each: fig1-* ~55 s, fig5-frictional ~65 s, fig2 ~30 s, the
    # sec4c-* 5-20 s, fig5-frictionless ~15 s).
    return [
        Run("fig1-frictionless", q + "quick-fig1-frictionless.toml", (), "fig1", "frictionless",
            what="Fig. 1 frictionless branch: 60x10, 2,670 grains, Gamma 2.7->1.8->2.7 step 0.3, 20 cycles each"),
        Run("fig1-frictional", q + "quick-fig1-frictional.toml", (), "fig1", "frictional",
            what="Fig. 1 frictional branch: 60x10, 2,670 grains, Gamma 3.3->2.4->3.3 step 0.3, 20 cycles each"),
        Run("fig5-frictional", q + "quick-fig5.toml", (), "fig5", "frictional",
            what="Fig. 5(b): 20x20, 3,938 grains, H = 10, e0 = 0.9, frictional, 10 + 20 cycles"),
        Run("fig2", q + "quick-fig2.toml", (), "fig2",
            what="Fig. 2: 60x10, 2,670 grains, Gamma 3, 30 cycles frictional + 60 frictionless"),
        *sec4c_runs(q + "quick-sec4c.toml"),
        Run("fig5-frictionless", q + "quick-fig5.toml", FRICTIONLESS, "fig5", "frictionless",
            what="Fig. 5(a): 20x20, 3,938 grains, H = 10, e0 = 0.9, frictionless, 10 + 20 cycles"),
        # Figs. 3 and 4 reduced: their chain (a stored final state and a continuation) and their
        # analyses run, not their physics (the boxes are too small and the runs too short).
        Run("fig3-squares", q + "quick-fig3-squares.toml", (), "fig3", "squares",
            what="Fig. 3, t < 0: 40x40, 7,256 frictional grains, Gamma 3, f* 0.27, 20 cycles"),
        Run("fig3-b", q + "quick-fig3-continue.toml", ("plate.mu=0",), "fig3", "b",
            start_from="fig3-squares", what="Fig. 3(b): plate friction removed, 10 cycles"),
        Run("fig4-b", q + "quick-fig4.toml", (), "fig4", "b",
            what="Fig. 4(b): 30x30, 5,895 frictionless grains, flat 4 cycles -> Gamma 3, f* 0.44, 36 cycles"),
    ]


def full_runs() -> List[Run]:
    e = "examples/"
    # Cheapest first: the report has Figs. 5, 2, 1 and Sec. IV C before the big 3D layers.
    runs = [
        Run("fig5-frictional", e + "fig5-shock.toml", (), "fig5", "frictional",
            what="Fig. 5(b): 20x20, 3,938 grains, H = 10, e0 = 0.9, frictional"),
        Run("fig5-frictionless", e + "fig5-shock.toml", FRICTIONLESS, "fig5", "frictionless",
            what="Fig. 5(a): 20x20, 3,938 grains, H = 10, e0 = 0.9, frictionless"),
        Run("fig2", e + "fig2-friction-removed.toml", (), "fig2",
            what="Fig. 2: 200x10, 8,900 grains, Gamma 3, 100 cycles frictional + 300 frictionless"),
        Run("fig1-frictional", e + "fig1-quasi2d-ramp.toml", (), "fig1", "frictional",
            what="Fig. 1 frictional: 200x10.05 (rigid rings in 200x10), 8,900 grains, Gamma 3.5->2.1->3.5 step 0.1, 60 cycles each"),
        Run("fig1-frictionless", e + "fig1-quasi2d-ramp-frictionless.toml", (), "fig1",
            "frictionless",
            what="Fig. 1 frictionless: 200x10.05 (rigid rings in 200x10), 8,900 grains, Gamma 2.8->1.5->2.8 step 0.1, 60 cycles each"),
        *sec4c_runs(e + "sec4c-collision-rates.toml"),
        Run("fig4-a", e + "fig4-frictionless-squares.toml", (), "fig4", "a",
            what="Fig. 4(a): 100x100, 65,500 frictionless grains, flat (Gamma 2) -> Gamma 3, f* 0.27"),
        Run("fig4-b", e + "fig4-frictionless-squares.toml", ("stage.2.drive.fstar=0.44",), "fig4",
            "b", what="Fig. 4(b): as (a), switched to Gamma 3.0, f* = 0.44"),
        Run("fig4-c", e + "fig4-frictionless-squares.toml",
            ("stage.2.drive.Gamma=4.0", "stage.2.drive.fstar=0.38"), "fig4", "c",
            what="Fig. 4(c): as (a), switched to Gamma 4.0, f* = 0.38"),
        Run("fig3-squares", "paper/runs/fig3-squares.toml", (), "fig3", "squares",
            what="Fig. 3, t < 0: 200x200, 181,390 frictional grains, Gamma 3, f* 0.27, 100 cycles"),
        Run("fig3-a", "paper/runs/fig3-continue.toml", (), "fig3", "a", start_from="fig3-squares",
            what="Fig. 3(a): the square pattern continued, 60 cycles"),
        Run("fig3-b", "paper/runs/fig3-continue.toml", ("plate.mu=0",), "fig3", "b",
            start_from="fig3-squares", what="Fig. 3(b): plate friction removed (mu_w = 0)"),
        Run("fig3-c", "paper/runs/fig3-continue.toml", ("plate.mu=0", "plate.e0=0.5"), "fig3",
            "c", start_from="fig3-squares", what="Fig. 3(c): mu_w = 0 and e0_w = 0.5"),
        *fig3_threshold_runs(),
        *fig4_e03_runs(),
        *fig3_sidewall_runs(),
    ]
    return runs


# Fig. 3 text: "the square pattern is stable only for mu_w > 0.3"; "even reducing e0_w to 0.1 did
# not stabilize the pattern"; "we observed the same qualitative behavior when also the
# grain-grain friction was removed". Continuations of fig3-squares with the plate's friction set
# to each value (0 is case b, 0.5 case a), with e0_w = 0.1, and with mu_g = mu_w = 0.
FIG3_MU_W = (0.1, 0.2, 0.3, 0.4)


def fig3_threshold_runs() -> List[Run]:
    runs = [Run(f"fig3-mu{mu}", "paper/runs/fig3-continue.toml", (f"plate.mu={mu}",), "fig3",
                f"mu{mu}", start_from="fig3-squares", what=f"Fig. 3 text: mu_w = {mu}")
            for mu in FIG3_MU_W]
    runs.append(Run("fig3-e01", "paper/runs/fig3-continue.toml", ("plate.mu=0", "plate.e0=0.1"),
                    "fig3", "e0w0.1", start_from="fig3-squares",
                    what="Fig. 3 text: mu_w = 0 and e0_w = 0.1"))
    runs.append(Run("fig3-nofriction", "paper/runs/fig3-continue.toml", ("grains.mu=0", "plate.mu=0"),
                    "fig3", "nofriction", start_from="fig3-squares",
                    what="Fig. 3 text: grain-grain friction removed too (mu_g = mu_w = 0)"))
    return runs


# Fig. 3 text: "We repeated the above numerical experiments by imposing both frictional
# (e0 = 0.7, beta0 = 0.35, mu = 0.5) and frictionless (e0 = 0.5, mu = 0) rigid sidewalls": the
# square pattern grown in the walled box, then the plate's friction removed (as case b).
FIG3_WALLS = {
    "walls": ("system.walls=xy", "sidewalls.e0=0.7", "sidewalls.beta0=0.35", "sidewalls.mu=0.5"),
    "smoothwalls": ("system.walls=xy", "sidewalls.e0=0.5", "sidewalls.beta0=-1", "sidewalls.mu=0"),
}


def fig3_sidewall_runs() -> List[Run]:
    runs = []
    for kind, walls in FIG3_WALLS.items():
        label = "frictional" if kind == "walls" else "frictionless"
        runs += [
            Run(f"fig3-{kind}-squares", "paper/runs/fig3-squares.toml", walls, "fig3",
                f"{kind}-squares", what=f"Fig. 3 text: squares grown with {label} sidewalls"),
            Run(f"fig3-{kind}-b", "paper/runs/fig3-continue.toml", walls + ("plate.mu=0",), "fig3",
                f"{kind}-b", start_from=f"fig3-{kind}-squares",
                what=f"Fig. 3 text: {label} sidewalls, plate friction removed (mu_w = 0)"),
        ]
    return runs


# Sec. IV B: "we reduced the values for e0_g and e0_w down to 0.3, but this did not yield stable
# patterns": Fig. 4's three cases again with e0 = 0.3 for grains and plate. At e0 = 0.3 the flat
# layer alone costs ~144 s of one core per cycle, so it is run once (fig4-flat-e03) and the three
# cases continue from its final state for 60 cycles (paper/runs/fig4-switch.toml says why 60).
def fig4_e03_runs() -> List[Run]:
    q = "paper/runs/"
    e03 = ("grains.e0=0.3", "plate.e0=0.3")
    return [
        Run("fig4-flat-e03", q + "fig4-flat.toml", e03, "fig4", "flat-e03",
            what="Fig. 4's flat start (Gamma 2, f* 0.27) with e0 = 0.3, 20 cycles"),
        Run("fig4-a-e03", q + "fig4-switch.toml", e03, "fig4", "a-e03", start_from="fig4-flat-e03",
            what="Fig. 4(a) with e0 = 0.3: switched to Gamma 3.0, f* = 0.27, 60 cycles"),
        Run("fig4-b-e03", q + "fig4-switch.toml", e03 + ("drive.fstar=0.44",), "fig4", "b-e03",
            start_from="fig4-flat-e03",
            what="Fig. 4(b) with e0 = 0.3: switched to Gamma 3.0, f* = 0.44, 60 cycles"),
        Run("fig4-c-e03", q + "fig4-switch.toml", e03 + ("drive.Gamma=4.0", "drive.fstar=0.38"),
            "fig4", "c-e03", start_from="fig4-flat-e03",
            what="Fig. 4(c) with e0 = 0.3: switched to Gamma 4.0, f* = 0.38, 60 cycles"),
    ]


# What each full-mode run costs: seconds of wall time on this 2-core machine with two runs at a
# time, the --budget planner's input. A finished run's own digest, where there is one, replaces the
# estimate (Pipeline.estimate). Where session 6 made the run, its wall time; the 181,390-grain
# preparations from its fig3-squares and fig3-walls-squares, 6,947 s and 6,734 s for 100 cycles
# (70 s per cycle; fig3-smoothwalls-squares took 4,708 s in session 7), the 60-cycle
# continuations from session 7's fig3-a, 3,763 s (63 s per cycle, beside another 181,390-grain
# run most of the time). The runs last made in sessions
# 3-5 (paper/history/REPORT-2026-12-15.md), on older binaries, at OLD_BINARY of their wall time:
# the seven runs made on both took 0.33-0.83 of their old wall time in session 6 (fig3-squares
# 0.83, sec4c-b-frictional 0.78, the others 0.33-0.63), and fig4-a 0.63 in session 7 (4,402 s
# against 6,962 s, the same 1.94e9 collisions): 0.65 for the 65,500-grain runs. The e0 = 0.3
# chain from fig4-a-e03's old partial run: 2,584 s for 18 flat cycles (144 s per cycle; after the
# switch assumed 120 s per cycle).
OLD_BINARY = 0.65
FIG3_PREPARATION_CYCLE_S, FIG3_CONTINUATION_CYCLE_S = 70.0, 63.0
E03_FLAT_CYCLE_S, E03_SWITCHED_CYCLE_S = OLD_BINARY * 144.0, OLD_BINARY * 120.0
ESTIMATED_WALL_S = {
    "fig5-frictional": 61, "fig5-frictionless": 31, "fig2": 264,
    "fig1-frictional": 1179, "fig1-frictionless": 998,
    "sec4c-a-frictionless": 444, "sec4c-a-frictionless-e05": 732,
    "sec4c-b-frictional": 543, "sec4c-b-frictionless": 272, "sec4c-b-frictionless-e05": 392,
    **{n: OLD_BINARY * s for n, s in (("sec4c-a-frictional", 3000), ("fig4-a", 6962),
                                      ("fig4-b", 2910), ("fig4-c", 3414))},
    **{n: 100 * FIG3_PREPARATION_CYCLE_S for n in ("fig3-squares", "fig3-walls-squares",
                                                   "fig3-smoothwalls-squares")},
    **{n: 60 * FIG3_CONTINUATION_CYCLE_S for n in ("fig3-a", "fig3-b", "fig3-c", "fig3-e01",
                                                   "fig3-nofriction", "fig3-walls-b",
                                      "fig3-smoothwalls-b", *(f"fig3-mu{mu}" for mu in FIG3_MU_W))},
    "fig4-flat-e03": 20 * E03_FLAT_CYCLE_S,
    **{f"fig4-{v}-e03": 60 * E03_SWITCHED_CYCLE_S for v in "abc"},
}


MODES = {"full": full_runs, "quick": quick_runs}

# Analysis settings per mode: strobed frames averaged per Gamma in Fig. 1 (the paper: 10).
FIG1_FRAMES = {"full": 10, "quick": 5}
