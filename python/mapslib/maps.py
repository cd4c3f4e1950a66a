"""The maps of each mode and their points. A map is a sweep file (Gamma x f* axes, the settle
rule in its base); each point is a paperlib Run, executed by `oscillon sweep FILE -o DIR --point I`
(MapPipeline), so that `make maps`, `oscillon sweep` by hand, MPI and Slurm all make the same
run directories DIR/points/NNNN."""
from __future__ import annotations

import math
import os
import statistics
import tomllib
from dataclasses import dataclass, field
from typing import Dict, Iterable, List, Optional, Tuple

from paperlib.common import ROOT
from paperlib.runs import Run


@dataclass
class Map:
    name: str        # "frictional", "frictionless": the run-directory and digest prefix
    file: str        # the sweep file, relative to the repository root
    material: str    # one line for the figures and the report
    mu: float        # grain friction (the cost model's material)


MAPS = {
    "full": [Map("frictional", "examples/phase-diagram.toml",
                 "frictional (e0 = 0.7, beta0 = 0.35, mu = 0.5)", 0.5),
             Map("frictionless", "examples/phase-diagram-frictionless.toml",
                 "frictionless (e0 = 0.7, beta0 = -1, mu = 0)", 0.0)],
    "quick": [Map("frictional", "maps/runs/quick-frictional.toml",
                  "frictional (e0 = 0.7, beta0 = 0.35, mu = 0.5)", 0.5),
              Map("frictionless", "maps/runs/quick-frictionless.toml",
                  "frictionless (e0 = 0.7, beta0 = -1, mu = 0)", 0.0)],
}


@dataclass
class MapPoint(Run):
    map: str = ""
    point: str = ""      # "0007": the sweep's point name
    index: int = 0       # the sweep's point number (--point)
    Gamma: float = 0.0
    fstar: float = 0.0
    settings: Dict[str, float] = field(default_factory=dict)  # N, cycles cap, frames, ...

    def definition(self) -> dict:
        """What the point is, as its digest records it: the sweep file and the point (its axis
        values). The sweep itself refuses a point directory whose config.toml is not the
        point's (a changed sweep file), on any machine."""
        return {"file": self.file, "point": self.point, "sets": list(self.sets)}


def _axis_values(spec) -> List[float]:
    """An axis as the sweep file writes it: a list, or "start:step:stop" (stop included, within
    1e-9 step; snapped to 1e-6 step: src/sweep/sweep_file.hpp, whose rule this mirrors; the
    binary checks the points anyway: it refuses a --point outside the file)."""
    if isinstance(spec, list):
        return [float(v) for v in spec]
    a, s, b = (float(x) for x in str(spec).split(":"))
    n = int(math.floor((b - a) / s + 1e-9)) + 1
    return [round((a + k * s) / (1e-6 * s)) * 1e-6 * s for k in range(n)]


def _label(v: float) -> str:
    return f"{v:g}"


def map_points(m: Map) -> List[MapPoint]:
    """The points of map m in the sweep's order (the first axis varying slowest), named as the
    sweep names them (max(4, digits) digits)."""
    with open(os.path.join(ROOT, m.file), "rb") as fh:
        doc = tomllib.load(fh)
    axes = list(doc["axes"].items())
    if [k for k, _ in axes] != ["drive.Gamma", "drive.fstar"]:
        raise ValueError(f"{m.file}: a map's axes are drive.Gamma, then drive.fstar")
    gammas, fstars = (_axis_values(v) for _, v in axes)
    base = doc["base"]
    stages = base.get("stage", [])
    settle = base.get("settle", {})
    system = base.get("system", {})
    every = base.get("output", {}).get("strobe_every", 2)
    settings = {"N": system.get("N", 8900), "Lx": system.get("Lx", 200.0), "Ly": system.get("Ly", 10.0),
                "cycles": sum(s["cycles"] for s in stages),
                "warm_up": sum(s["cycles"] for s in stages[:-1]),
                "frames": settle.get("frames", 0), "strobe_every": every,
                "parity": settle.get("parity", "strobed")}
    n = len(gammas) * len(fstars)
    width = max(4, len(str(n - 1)))
    out = []
    for i, (g, f) in enumerate((g, f) for g in gammas for f in fstars):
        name = str(i).zfill(width)
        out.append(MapPoint(name=f"{m.name}-{name}", file=m.file,
                            sets=(f"drive.Gamma={_label(g)}", f"drive.fstar={_label(f)}"),
                            role="map", variant=m.name, what=f"{m.name} map, Gamma = {g:g}, f* = {f:g}",
                            map=m.name, point=name, index=i, Gamma=g, fstar=f, settings=settings))
    return out


def mode_points(mode: str) -> List[MapPoint]:
    return [p for m in MAPS[mode] for p in map_points(m)]


# --- cost ------------------------------------------------------------------------------------
# Collisions (grain-grain pairs once, plate and wall collisions) per grain per cycle, measured on
# the 65,500-grain, 100 sigma x 100 sigma, H = 5.9 sigma layers of paper/results (Gamma = 3):
# frictional 280 at f* = 0.27 (sec4c-a-frictional) and 147 at 0.44 (sec4c-b-frictional): as
# f*^-1.32; frictionless 123 / 135 at 0.27 (sec4c-a-frictionless, fig4-a) and 60 / 73 at 0.44
# (sec4c-b-frictionless, fig4-b): 129 and 66.5, as f*^-1.36. The Gamma dependence is not
# measured (67 per grain per cycle for fig4-c, frictionless at Gamma = 4, f* = 0.38, against 81
# from the f* law): the model leaves it out.
COLLISIONS_AT_027 = {0.5: 280.0, 0.0: 129.0}
FSTAR_EXPONENT = {0.5: 1.32, 0.0: 1.36}
# Collisions per second of one oscillon process: 6.6e5 (docs/performance.md, layer-3d on a
# quiet machine; the 65,500-grain paper runs made 4.4-9.5e5 per process, two at a time on the
# 2-core machine); 2e5 on a loaded one (README, the tour).
RATE_FAST, RATE_SLOW = 6.6e5, 2.0e5


def collisions_per_grain_cycle(mu: float, fstar: float) -> float:
    key = 0.5 if mu > 0 else 0.0
    return COLLISIONS_AT_027[key] * (fstar / 0.27) ** (-FSTAR_EXPONENT[key])


def measured_rate(doc: Optional[dict]) -> Optional[float]:
    """Collisions per grain per cycle that a point's digest measured over its cycles done (the
    first cycles, the random gas settling, count too: an upper side); None before a cycle."""
    if not doc:
        return None
    n, done, coll = doc.get("N"), doc.get("cycles_done"), doc.get("collisions")
    return coll / (n * done) if n and done and coll else None


def gamma_ratios(mu: float, measured: Iterable[Tuple[MapPoint, float]]) -> Dict[float, float]:
    """Per Gamma: the median over the points run of measured / model collisions per grain per
    cycle (the model, collisions_per_grain_cycle, knows f* alone; measured: ~1 at Gamma 3-4, ~4
    at Gamma 5 and 10-40 at Gamma 2, where the layer rests on the plate for part of the cycle)."""
    rows: Dict[float, List[float]] = {}
    for p, c in measured:
        rows.setdefault(p.Gamma, []).append(c / collisions_per_grain_cycle(mu, p.fstar))
    return {g: float(statistics.median(v)) for g, v in rows.items()}


# Measured / model for the Gamma rows where no point of the restarted maps (session 13) has run
# yet, measured in session 12 on the frictional map (the same dynamics, strobed every 2 cycles;
# docs/phase-diagrams.md, "Cost, measured"): Gamma 2, point (2, 0.2) over its first 3 cycles
# (5,149 collisions per grain per cycle, still rising); Gamma 4.5, point (4.5, 0.3) over 11 cycles
# (7,867: period-doubled flight, every other cycle resting on the plate). A row's own ratio
# replaces it once one of its points has run.
PRIOR_RATIOS = {0.5: {2.0: 12.4, 4.5: 32.3}, 0.0: {}}


def expected_rate(p: MapPoint, mu: float, own: Optional[float], ratios: Dict[float, float]) -> float:
    """The collisions per grain per cycle to plan point p with: its own measured rate, else the
    model's times its Gamma row's ratio (PRIOR_RATIOS where no point of the row has run, else 1)."""
    if own is not None:
        return own
    prior = PRIOR_RATIOS[0.5 if mu > 0 else 0.0].get(p.Gamma, 1.0)
    return collisions_per_grain_cycle(mu, p.fstar) * ratios.get(p.Gamma, prior)


def least_cycles(settings: Dict[str, float]) -> float:
    """The fewest cycles the settle rule lets a point run: the warm-up, then its window (frames x
    strobe_every, twice that with settle.parity = "best": frames of one parity out of 2 x frames);
    the cap without the rule."""
    s = settings
    if not s["frames"]:
        return s["cycles"]
    return s["warm_up"] + s["frames"] * s["strobe_every"] * (2 if s.get("parity") == "best" else 1)


def point_cost(p: MapPoint, mu: float) -> Tuple[float, float]:
    """Collisions of point p at the fewest cycles the settle rule allows (least_cycles) and at
    the cap."""
    s = p.settings
    c = collisions_per_grain_cycle(mu, p.fstar) * s["N"]
    return c * least_cycles(s), c * s["cycles"]


def map_cost(m: Map) -> dict:
    """The map's collisions and core-hours, least (every point settles at once) and most (every
    point at the cap), at RATE_FAST and RATE_SLOW."""
    lo = hi = 0.0
    for p in map_points(m):
        a, b = point_cost(p, m.mu)
        lo, hi = lo + a, hi + b
    return {"collisions": (lo, hi), "core_hours_fast": (lo / RATE_FAST / 3600, hi / RATE_FAST / 3600),
            "core_hours_slow": (lo / RATE_SLOW / 3600, hi / RATE_SLOW / 3600)}
