"""Continuations: a map point run on from its final state, for longer than the settle rule let it
run, to see what its label becomes on the time scale of the published reference states (Bizon et
al. 1998 took theirs at cycles 212-2700; a map point stops at cycle 40-120). Each is a paperlib
Run whose initial state is the point's final checkpoint (`start_from`, stored in results/ as the
paper's chained runs are), executed as

    oscillon run maps/runs/[quick-]continue-<map>.toml -o OUT/continue/<point>-continued \\
        --set system.initial_state=<the point's checkpoint> --set drive.Gamma=G \\
        --set drive.fstar=F --set stage.1.cycles=CYCLES

The run file holds the map's layer, materials and output (strobed every cycle) and one stage
without the settle rule; tests/unit/test_maps_figures.py checks it against the map's sweep file.
Its digest holds every strobed frame's label, wavelength, coherence, signal-to-noise ratio and
response, the verdict (`verdict`: the frames of the last VERDICT_CYCLES cycles of the parity
that shows the pattern better) and the last such frame's column density (MapPipeline)."""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

import numpy as np

from oscillon_io import PATTERN_LABELS
from paperlib.runs import Run

from .maps import MapPoint

# The cycles at the end of a continuation that its verdict describes (Bizon et al. 1998's
# reference states are single frames after hundreds of cycles; 100 cycles = 50 frames of one
# parity say how steady the final label is).
VERDICT_CYCLES = 100
# The frames strobed at the end of a continuation (both parities) that pick its parity.
PARITY_WINDOW = 20
# A continuation ends in its final label where that label has held for the last HOLD_CYCLES
# cycles (10 frames of one parity: the settle rule's window) or carries MAJORITY of the verdict's
# frames; else in a "mixed" state (labels that come and go).
HOLD_CYCLES = 20
MAJORITY = 2.0 / 3.0

# (point, cycles, why): the continuations of each mode. Full: the three points of the first
# comparison (docs/phase-diagrams.md) where the 40-120-cycle label left the published pattern
# open, two frictionless points at the conditions of panels a and c/d, where the paper's claim
# (only stripes without friction) is put to the test, and the one frictionless map point whose
# label is a lattice other than stripes (squares at (4.5, 0.3)); quick: one short continuation, so
# that the chain runs in the pipeline's e2e test.
CONTINUATIONS = {
    "full": [
        ("frictional-0070", 300, "Bizon et al. 1998 Fig. 1 panel g: f/4 stripes at (6.0, 0.84), λ 20σ"),
        ("frictional-0018", 200, "Bizon et al. 1998 Fig. 1 panel b: f/2 stripes at (3.0, 0.44), λ 20σ"),
        ("frictional-0085", 240, "Bizon et al. 1998 Fig. 1 panel h: f/4 hexagons at (7.0, 0.75), λ 25σ"),
        ("frictionless-0034", 300, "Moon et al. 2004: without friction only stripes; with friction "
                                   "hexagons here (panel c/d, (4.0, 0.38))"),
        ("frictionless-0017", 200, "Moon et al. 2004: without friction only stripes; with friction "
                                   "squares here (panel a, (3.0, 0.27))"),
        ("frictionless-0041", 300, "Moon et al. 2004: without friction only stripes; the map "
                                   "point ended in f/2 squares, λ 33.5σ (4.5, 0.3)"),
    ],
    "quick": [
        ("frictional-0000", 4, "the chain of a continuation (a map point's final state run on)"),
    ],
}


@dataclass
class Continuation(Run):
    map: str = ""
    point: str = ""        # the map point's name (frictional-0070): also start_from
    Gamma: float = 0.0
    fstar: float = 0.0
    cycles: int = 0
    why: str = ""


def run_file(mode: str, map_name: str) -> str:
    return f"maps/runs/{'quick-' if mode == 'quick' else ''}continue-{map_name}.toml"


def continuations(mode: str, points: Sequence[MapPoint]) -> List[Continuation]:
    """The mode's continuations, each of a point of `points` (a ValueError names one that is not)."""
    by_name = {p.name: p for p in points}
    out = []
    for name, cycles, why in CONTINUATIONS.get(mode, []):
        if name not in by_name:
            raise ValueError(f"continuation of {name}: no such map point")
        p = by_name[name]
        out.append(Continuation(
            name=f"{name}-continued", file=run_file(mode, p.map),
            sets=(f"drive.Gamma={p.Gamma:g}", f"drive.fstar={p.fstar:g}", f"stage.1.cycles={cycles}"),
            role="continuation", variant=p.map, start_from=name,
            what=f"{p.name} (Gamma = {p.Gamma:g}, f* = {p.fstar:g}) run on {cycles} cycles: {why}",
            map=p.map, point=name, Gamma=p.Gamma, fstar=p.fstar, cycles=cycles, why=why))
    return out


# --- the verdict ---------------------------------------------------------------------------
def verdict(frames: Dict[str, Sequence[float]], last_cycles: int = VERDICT_CYCLES,
            window: int = PARITY_WINDOW) -> Optional[dict]:
    """What the end of a continuation shows. frames: per strobed frame (in order) its "cycle"
    (the point's own count: the map point's cycles, then the continuation's), "pattern" (code),
    "pattern_wavelength", "coherence", "snr", "response" (2, 4, 0).

    The parity (cycle mod 2) is the one whose frames among the last `window` have the larger
    median snr (the settle rule's choice, settle.parity = "best": an f/4 pattern is near its node
    every other cycle); on a tie, the last frame's. Over that parity's frames of the last
    `last_cycles` cycles: the label counts, the wavelength and coherence ranges, the responses,
    the last label and the cycle since which every frame of the parity has carried it. None
    without frames."""
    cyc = np.asarray(frames.get("cycle", []), dtype=float)
    if not len(cyc):
        return None
    col = {k: np.asarray(frames[k], dtype=float) for k in
           ("pattern", "pattern_wavelength", "coherence", "snr", "response")}
    par = cyc.astype(int) % 2
    tail = slice(max(0, len(cyc) - window), len(cyc))
    med = {q: float(np.median(col["snr"][tail][par[tail] == q])) if np.any(par[tail] == q) else -np.inf
           for q in (0, 1)}
    parity = int(par[-1]) if med[0] == med[1] else max((0, 1), key=lambda q: med[q])
    mine = np.flatnonzero(par == parity)
    end = cyc[-1]
    last = mine[cyc[mine] > end - last_cycles]
    label = lambda code: PATTERN_LABELS.get(int(code), "?")  # noqa: E731
    final = int(col["pattern"][mine[-1]])
    since = cyc[mine[-1]]
    for i in mine[::-1]:
        if int(col["pattern"][i]) != final:
            break
        since = cyc[i]
    lam = col["pattern_wavelength"][last]
    lam = lam[np.isfinite(lam) & (lam > 0)]
    coh = col["coherence"][last]
    coh = coh[np.isfinite(coh)]
    resp = Counter({2: "f/2", 4: "f/4"}.get(int(r), "undetermined") for r in col["response"][last])
    return {"parity": parity, "frames": int(len(last)), "from_cycle": int(cyc[last[0]]),
            "to_cycle": int(cyc[last[-1]]),
            "labels": dict(Counter(label(c) for c in col["pattern"][last]).most_common()),
            "responses": dict(resp.most_common()),
            "wavelength": [float(lam.min()), float(np.median(lam)), float(lam.max())] if len(lam) else None,
            "coherence": [float(coh.min()), float(np.median(coh)), float(coh.max())] if len(coh) else None,
            "final": label(final), "final_since": int(since), "last_frame": int(mine[-1])}


def outcome(v: dict) -> str:
    """The label a continuation ends in, from its verdict: the final label where it has held for
    the last HOLD_CYCLES cycles or carries MAJORITY of the verdict's frames, else "mixed"."""
    held = v["to_cycle"] - v["final_since"] >= HOLD_CYCLES
    share = v["labels"].get(v["final"], 0) / max(v["frames"], 1)
    return v["final"] if held or share >= MAJORITY else "mixed"
