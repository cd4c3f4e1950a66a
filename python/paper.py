#!/usr/bin/python3
"""Reproduce the figures and numbers of Moon, Swift & Swinney, "Role of friction in pattern
formation in oscillated granular layers", Phys. Rev. E 69, 031301 (2004).

    /usr/bin/python3 python/paper.py full  [-j 2] [--out DIR] [--results DIR] [--binary build/oscillon]
                                           [--no-run] [--only NAME,...] [--redo NAME,...]
                                           [--budget MINUTES [--fill]]
    /usr/bin/python3 python/paper.py quick [same options]

(`make paper` / `make paper-quick`.) Each mode is a list of runs (name, run file under paper/runs/
or examples/, --set overrides), executed as separate `oscillon` processes, at most -j at a time,
into run directories (paper/out/<mode>/<name>/, or DIR/<name>/ with --out DIR; git-ignored).

What lasts is the results directory (paper/results/ in full mode without --out, committed;
otherwise <out>/results/; --results DIR overrides): per run a digest.json (the run's definition,
state, size, wall time and its per-run analysis) and, where the figures need arrays, a digest.h5;
for a run that others start from also its final checkpoint, final_state.bin.xz. A digest is
written whenever an oscillon process of the run ends, every ~10 minutes while it runs (from its
checkpointed results), and at start for every run directory whose digest is missing or older
than its status.json. The report (paper/REPORT.md or paper/REPORT-quick.md), its PNG figures
(paper/figures/ or paper/figures-quick/) and summary.json (in the output directory) are made
from the digests alone, so a checkout holding only the results directory regenerates them
(--no-run).

A mode is resumable, also on another machine: a run whose digest says "finished" with the
current definition is skipped (with a different definition: a note, and skipped; --redo NAME
deletes its directory and digest and runs it again); a run directory whose status.json says
"stopped" or "running" is continued with `oscillon resume`; a "failed" run is reported and not
retried (a resumed run is bit-identical, it would fail again; --redo starts it afresh); a run
without a run directory (a stopped or running digest on a new machine, or none) is started. A run
that starts from another run's final state waits for it, and takes its checkpoint.bin, or the
unpacked and verified final_state.bin.xz when its directory is gone. --only NAME,... runs only
those (the report is about every run, as always). SIGINT/SIGTERM stop the pipeline cleanly:
every running oscillon gets one SIGTERM, writes a checkpoint at its next cycle boundary and exits
(status 3); the next invocation continues. Per run, the wall time of every oscillon process is
kept in <out>/timings.json; its log (stdout + stderr) in <out>/logs/.

--budget MINUTES plans for a session that ends: the runs begun on this machine go first, then the
longest first, and a run is started only if its estimated wall time (ESTIMATED_WALL_S, or the
wall time of its own finished digest; Pipeline.estimate) plus 15% ends within MINUTES of the
start; the others are "deferred" to the next invocation.
With --fill, a core that no fitting run can use runs a deferred one anyway (one begun on this
machine first, then the longest) and stops it, resumable, at its next cycle boundary when the
budget ends or when a fitting run needs the core: where the machine (and paper/out/) is kept
until the next invocation, nothing of a core's time is lost.

Exit status: 0 all runs finished (and, in quick mode, every asserted fact holds); 1 a run failed
or could not start, or an error; 3 interrupted (resumable); 4 quick mode: a fact failed.

Only numpy, h5py, matplotlib (Agg) and tomllib are needed: Debian's /usr/bin/python3.
"""
from __future__ import annotations

import argparse
import ctypes
import datetime
import fcntl
import hashlib
import json
import lzma
import math
import os
import shlex
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import traceback
from collections import Counter
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.dont_write_bytecode = True  # keep python/ free of __pycache__
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from oscillon_io import PATTERN_LABELS, RunDir  # noqa: E402

DPI = 120
PAPER = "Moon, Swift & Swinney, Phys. Rev. E 69, 031301 (2004)"


def log(msg: str) -> None:
    print(f"[paper {datetime.datetime.now().strftime('%H:%M:%S')}] {msg}", flush=True)


# =============================================================================================
# The runs
# =============================================================================================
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
# not stabilize the pattern". Continuations of fig3-squares with the plate's friction set to
# each value (0 is case b, 0.5 case a).
FIG3_MU_W = (0.1, 0.2, 0.3, 0.4)


def fig3_threshold_runs() -> List[Run]:
    runs = [Run(f"fig3-mu{mu}", "paper/runs/fig3-continue.toml", (f"plate.mu={mu}",), "fig3",
                f"mu{mu}", start_from="fig3-squares", what=f"Fig. 3 text: mu_w = {mu}")
            for mu in FIG3_MU_W]
    runs.append(Run("fig3-e01", "paper/runs/fig3-continue.toml", ("plate.mu=0", "plate.e0=0.1"),
                    "fig3", "e0w0.1", start_from="fig3-squares",
                    what="Fig. 3 text: mu_w = 0 and e0_w = 0.1"))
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


# The planner's estimate for a run begun on this machine: at its own pace once this fraction of its
# cycles is done (Pipeline.estimate).
PACE_AFTER = 0.2

# --fill: no filler is started in the last minutes of the budget (a 181,390-grain run needs about
# one to load its state and a cycle, 70 s, before it can stop at a cycle boundary).
FILL_MIN_S = 300.0

# What each full-mode run costs: seconds of wall time on this 2-core machine with two runs at a
# time, the --budget planner's input. A finished run's own digest, where there is one, replaces the
# estimate (Pipeline.estimate). Where session 6 made the run, its wall time; the 181,390-grain
# runs from its fig3-squares and fig3-walls-squares, 6,947 s and 6,734 s for 100 cycles (70 s per
# cycle; the 60-cycle continuations and the walled boxes alike). The runs last made in sessions
# 3-5 (paper/history/REPORT-2026-12-15.md), on older binaries, at OLD_BINARY of their wall time:
# the seven runs made on both took 0.33-0.83 of their old wall time in session 6 (fig3-squares
# 0.83, sec4c-b-frictional 0.78, the others 0.33-0.63), so 0.8 errs on the long side. The e0 = 0.3
# chain from fig4-a-e03's old partial run: 2,584 s for 18 flat cycles (144 s per cycle; after the
# switch assumed 120 s per cycle).
OLD_BINARY = 0.8
FIG3_CYCLE_S = 70.0
E03_FLAT_CYCLE_S, E03_SWITCHED_CYCLE_S = OLD_BINARY * 144.0, OLD_BINARY * 120.0
ESTIMATED_WALL_S = {
    "fig5-frictional": 61, "fig5-frictionless": 31, "fig2": 264,
    "fig1-frictional": 1179, "fig1-frictionless": 998,
    "sec4c-a-frictionless": 444, "sec4c-a-frictionless-e05": 732,
    "sec4c-b-frictional": 543, "sec4c-b-frictionless": 272, "sec4c-b-frictionless-e05": 392,
    **{n: OLD_BINARY * s for n, s in (("sec4c-a-frictional", 3000), ("fig4-a", 6962),
                                      ("fig4-b", 2910), ("fig4-c", 3414))},
    **{n: 100 * FIG3_CYCLE_S for n in ("fig3-squares", "fig3-walls-squares", "fig3-smoothwalls-squares")},
    **{n: 60 * FIG3_CYCLE_S for n in ("fig3-a", "fig3-b", "fig3-c", "fig3-e01", "fig3-walls-b",
                                      "fig3-smoothwalls-b", *(f"fig3-mu{mu}" for mu in FIG3_MU_W))},
    "fig4-flat-e03": 20 * E03_FLAT_CYCLE_S,
    **{f"fig4-{v}-e03": 60 * E03_SWITCHED_CYCLE_S for v in "abc"},
}


MODES = {"full": full_runs, "quick": quick_runs}

# Analysis settings per mode: strobed frames averaged per Gamma in Fig. 1 (the paper: 10).
FIG1_FRAMES = {"full": 10, "quick": 5}


# =============================================================================================
# What lasts: the results directory (per run: digest.json, digest.h5, final_state.bin.xz)
# =============================================================================================
DIGEST_JSON, DIGEST_H5, FINAL_STATE_XZ = "digest.json", "digest.h5", "final_state.bin.xz"
FINAL_STATE_SUFFIX = ".final_state.bin"  # <out>/<run>.final_state.bin: an unpacked final state
DIGEST_REFRESH_S = 600  # a running run's digest is rewritten at most this often


def read_json(path: str) -> dict:
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return {}


def _tmp(path: str) -> str:
    """A temporary name beside path, this process's own (a --no-run beside a pipeline may write
    the same digest)."""
    return f"{path}.{os.getpid()}.tmp"


def _fsync_replace(tmp: str, path: str) -> None:
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def write_json_atomic(path: str, data) -> None:
    """Stable JSON (sorted keys, indent 1: readable git diffs), written to a temporary file and
    renamed into place."""
    tmp = _tmp(path)
    with open(tmp, "w") as fh:
        json.dump(data, fh, indent=1, sort_keys=True)
        fh.write("\n")
    _fsync_replace(tmp, path)


def write_h5_atomic(path: str, arrays: Dict[str, np.ndarray]) -> None:
    """Datasets named like "hydro/nu", gzip-compressed (shuffled), without time stamps (an
    unchanged array rewrites the same bytes)."""
    import h5py
    tmp = _tmp(path)
    with h5py.File(tmp, "w") as f:
        for name, a in sorted(arrays.items()):
            a = np.asarray(a)
            packed = dict(compression="gzip", compression_opts=9, shuffle=True) if a.size > 1 else {}
            f.create_dataset(name, data=a, track_times=False, **packed)
    _fsync_replace(tmp, path)


def for_display(a: np.ndarray) -> np.ndarray:
    """An array the figures only draw: whole numbers (column densities count grains) as uint8
    or uint16, losslessly; other values as float16 (3 significant digits)."""
    a = np.asarray(a)
    if a.size and np.all(np.isfinite(a)) and np.all(a == np.round(a)) and a.min() >= 0:
        return a.astype(np.uint8 if a.max() < 256 else np.uint16)
    return a.astype(np.float16)


def as_f32(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float32)


def sha256_of(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def store_final_state(checkpoint: str, dest_xz: str) -> dict:
    """Compresses a run's final checkpoint (lzma) to dest_xz; returns its record for the run's
    digest.json: file, sha256 and size of the checkpoint itself, size compressed."""
    os.makedirs(os.path.dirname(dest_xz), exist_ok=True)
    tmp = _tmp(dest_xz)
    with open(checkpoint, "rb") as src, lzma.open(tmp, "wb") as dst:
        shutil.copyfileobj(src, dst, 1 << 20)
    _fsync_replace(tmp, dest_xz)
    return {"file": FINAL_STATE_XZ, "sha256": sha256_of(checkpoint),
            "bytes": os.path.getsize(checkpoint), "xz_bytes": os.path.getsize(dest_xz)}


def unpack_final_state(src_xz: str, dest: str, sha256: str) -> str:
    """The final state src_xz unpacked to dest and checked against sha256 (a dest that already
    matches is kept); returns dest. ValueError when the content does not match (a damaged or
    replaced file: the dependent run must not start from it)."""
    if os.path.exists(dest) and sha256_of(dest) == sha256:
        return dest
    tmp = _tmp(dest)
    try:
        with lzma.open(src_xz, "rb") as src, open(tmp, "wb") as dst:
            shutil.copyfileobj(src, dst, 1 << 20)
    except (lzma.LZMAError, EOFError) as exc:  # damaged or truncated
        os.remove(tmp)
        raise ValueError(f"{src_xz} is damaged: {exc}") from exc
    got = sha256_of(tmp)
    if got != sha256:
        os.remove(tmp)
        raise ValueError(f"{src_xz} unpacks to sha256 {got[:12]}…, its digest says {sha256[:12]}…")
    _fsync_replace(tmp, dest)
    return dest


def initial_state_run(path: str) -> str:
    """The run named by an initial-state path as the pipeline passes it: <out>/<run> (a run
    directory), <out>/<run>/checkpoint.bin or <out>/<run>.final_state.bin."""
    p = os.path.normpath(path)
    base = os.path.basename(p)
    if base == "checkpoint.bin":
        return os.path.basename(os.path.dirname(p))
    if base.endswith(FINAL_STATE_SUFFIX):
        return base[:-len(FINAL_STATE_SUFFIX)]
    return base


def recorded_definition(meta: dict) -> dict:
    """The definition (Run.definition) of the run a directory holds, from what oscillon recorded
    in its metadata.json: the run file (relative to the repository when it lies in it) and the
    --set overrides, the initial state by run name."""
    f = meta.get("run_file", "")
    if os.path.isabs(f) and os.path.commonpath([f, ROOT]) == ROOT:
        f = os.path.relpath(f, ROOT)
    sets, init = [], None
    for s in meta.get("overrides", []):
        key, _, value = s.partition("=")
        if key == "system.initial_state":
            init = initial_state_run(value)
        else:
            sets.append(s)
    return {"file": f, "sets": sets, "initial_state": init}


def read_digest(results: str, name: str) -> Optional[dict]:
    doc = read_json(os.path.join(results, name, DIGEST_JSON))
    return doc or None


def write_digest_files(results: str, name: str, doc: dict, arrays: Dict[str, np.ndarray]) -> None:
    """digest.h5 first, then digest.json (which names its arrays): a reader never finds a JSON
    that promises arrays not yet there. A digest without arrays removes a stale digest.h5."""
    d = os.path.join(results, name)
    os.makedirs(d, exist_ok=True)
    h5 = os.path.join(d, DIGEST_H5)
    if arrays:
        write_h5_atomic(h5, arrays)
    elif os.path.exists(h5):
        os.remove(h5)
    doc["arrays"] = sorted(arrays)
    write_json_atomic(os.path.join(d, DIGEST_JSON), jsonable(doc))


def read_digest_arrays(results: str, name: str) -> Dict[str, np.ndarray]:
    path = os.path.join(results, name, DIGEST_H5)
    if not os.path.exists(path):
        return {}
    import h5py
    out: Dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out


def nan_for_null(o):
    """A digest's analysis as it was computed: JSON has no NaN (jsonable writes null)."""
    if isinstance(o, dict):
        return {k: nan_for_null(v) for k, v in o.items()}
    if isinstance(o, list):
        return [nan_for_null(v) for v in o]
    return nan() if o is None else o


def jsonable(o):
    if isinstance(o, dict):
        return {str(k): jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, (np.floating, float)):
        return float(o) if math.isfinite(float(o)) else None
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    return o


# =============================================================================================
# Executing the runs
# =============================================================================================
def _pdeathsig() -> None:
    """In the child: SIGTERM when the pipeline dies (even by SIGKILL), so that no oscillon is
    left running unattended in a run directory that the next pipeline would resume."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def run_state(d: str) -> str:
    """absent | fresh (a directory to start with --force) | running | stopped | finished |
    failed."""
    if not os.path.isdir(d) or not os.path.exists(os.path.join(d, "config.toml")):
        return "absent"
    st = read_json(os.path.join(d, "status.json")).get("state", "")
    if st in ("finished", "failed"):
        return st
    if not os.path.exists(os.path.join(d, "checkpoint.bin")):
        return "fresh"  # killed before its first checkpoint: nothing to resume
    return st if st in ("running", "stopped") else "stopped"


def decide(r: Run, digest: Optional[dict], dir_state: str) -> Tuple[str, str]:
    """What to do with run r, from its digest and the state of its run directory (run_state):
    ("resume", "")      a run directory to continue;
    ("finished", note)  skip it; the note (logged) when its definition has changed since;
    ("failed", error)   skip it and report it (a failed run would fail again);
    ("run", "")         start it: no run directory (a stopped or running digest from another
                        machine is replaced by the new run's own), or ("run-force", "") over a
                        directory killed before its first checkpoint."""
    if dir_state in ("running", "stopped"):
        return "resume", ""
    state = dir_state if dir_state in ("finished", "failed") else (digest or {}).get("state")
    if state == "finished":
        if digest and digest.get("definition") != r.definition():
            return "finished", (f"finished, but its definition changed since (was "
                                f"{json.dumps(digest.get('definition'))}, now "
                                f"{json.dumps(r.definition())}; --redo {r.name} runs it again)")
        return "finished", ""
    if state == "failed":
        return "failed", (digest or {}).get("error", "")
    return ("run-force" if dir_state == "fresh" else "run"), ""


def last_error_line(path: str) -> str:
    try:
        with open(path, errors="replace") as fh:
            lines = [ln.strip() for ln in fh if ln.strip()]
    except OSError:
        return ""
    for ln in reversed(lines):
        if "error" in ln.lower():
            return ln[:400]
    return lines[-1][:400] if lines else ""


class Pipeline:
    def __init__(self, mode: str, runs: List[Run], out: str, results: str, binary: str, jobs: int,
                 budget_s: Optional[float] = None, fill: bool = False):
        self.mode, self.runs, self.out, self.binary, self.jobs = mode, runs, out, binary, jobs
        # --budget: no run is started that would not end before this instant (time.monotonic)
        self.deadline = None if budget_s is None else time.monotonic() + budget_s
        # --fill: a core that nothing fitting the budget can use runs one of the runs that do
        # not fit ("fillers"), stopped (resumable) at the deadline or when a fitting run needs
        # its core: on a machine that is kept, the next invocation continues it.
        self.fill = fill and self.deadline is not None
        self.fillers: Dict[str, bool] = {}  # running fillers -> signalled to stop
        self.results = results
        self.by_name = {r.name: r for r in runs}
        self.dependents = {r.start_from for r in runs if r.start_from}  # runs others start from
        self.timings_path = os.path.join(out, "timings.json")
        self.timings = read_json(self.timings_path)
        self.outcome: Dict[str, str] = {}   # name -> finished | failed | blocked | error | stopped
        self.messages: Dict[str, str] = {}
        self.stop = 0                       # signals received
        self.running: Dict[str, Tuple[subprocess.Popen, float, str, object]] = {}
        self.started = 0                    # oscillon processes started by this invocation
        self.digest_at: Dict[str, float] = {}  # when a running run's digest was last written

    def dir(self, r: Run) -> str:
        return os.path.join(self.out, r.name)

    # --- the budget planner ---------------------------------------------------------------------
    def estimate(self, r: Run) -> float:
        """Seconds of wall time r still needs: its finished digest's own wall time where an
        earlier run of the same definition left one, else ESTIMATED_WALL_S (0 if unknown: the
        quick mode's runs). A run directory to resume needs the fraction of cycles not done; once
        PACE_AFTER of them are, at the run's own pace so far (wall_s per cycle of its status),
        but not below half the table's share (a layer's first cycles can be the cheap ones)."""
        dg = self.digest(r.name) or {}
        full = ESTIMATED_WALL_S.get(r.name, 0.0) if self.mode == "full" else 0.0
        if dg.get("state") == "finished" and finite(dg.get("wall_s")) and \
                dg.get("definition") == r.definition():
            full = float(dg["wall_s"])
        st = read_json(os.path.join(self.dir(r), "status.json"))
        total = dg.get("cycles") or 0
        if run_state(self.dir(r)) in ("running", "stopped") and total > 0:
            done = min(float(st.get("cycle", 0)), total)
            left = full * (1.0 - done / total)
            if done >= PACE_AFTER * total and finite(st.get("wall_s")) and st["wall_s"] > 0:
                left = max(float(st["wall_s"]) / done * (total - done), 0.5 * left)
            return left
        return full

    def fits(self, r: Run) -> Tuple[bool, str]:
        """Whether r, started now, ends within the budget (with a 15% margin for a noisy host)."""
        if self.deadline is None:
            return True, ""
        need, left = 1.15 * self.estimate(r), self.deadline - time.monotonic()
        return need <= left, f"needs ~{need / 60:.0f} min, {max(left, 0) / 60:.0f} min of the budget left"

    def digest(self, name: str) -> Optional[dict]:
        return read_digest(self.results, name)

    # --- digests and final states -------------------------------------------------------------
    def write_digest(self, r: Run, error: str = "") -> Optional[dict]:
        """(Re)writes r's digest from its run directory; for a finished run that others start
        from, also stores its final state. Returns the digest (None if it could not be made)."""
        d = self.dir(r)
        try:
            doc, arrays = make_digest(r, d, self.mode)
            if doc["wall_s"] is None:  # no wall time in status.json: the pipeline's timings
                tim = self.timings.get(r.name, {}).get("sessions", [])
                doc["wall_s"] = sum(s["wall_s"] for s in tim) if tim else None
            if doc["state"] == "failed" or error:
                doc["error"] = (error or last_error_line(os.path.join(self.out, "logs", r.name + ".log"))
                                or last_error_line(os.path.join(d, "log.txt")))
            if r.name in self.dependents and doc["state"] == "finished":
                doc["final_state"] = self.keep_final_state(r)
            write_digest_files(self.results, r.name, doc, arrays)
        except Exception as exc:  # a damaged run directory must not stop the pipeline: report
            traceback.print_exc()
            log(f"note   {r.name}: cannot write its digest ({exc})")
            return None
        return doc

    def keep_final_state(self, r: Run) -> dict:
        """The record of r's final state in results/ (digest.json "final_state"), compressed from
        its checkpoint.bin unless the stored one already is that checkpoint."""
        ck = os.path.join(self.dir(r), "checkpoint.bin")
        xz = os.path.join(self.results, r.name, FINAL_STATE_XZ)
        old = (self.digest(r.name) or {}).get("final_state")
        if old and os.path.exists(xz) and old.get("sha256") == sha256_of(ck):
            return old
        rec = store_final_state(ck, xz)
        log(f"store  {r.name}: final state ({rec['bytes'] / 1e6:.1f} MB) -> {xz} "
            f"({rec['xz_bytes'] / 1e6:.1f} MB)")
        return rec

    def refresh_digests(self) -> None:
        """At start: a digest for every run directory whose digest is missing or older than its
        status.json, or whose final state others start from is not stored yet."""
        for r in self.runs:
            d = self.dir(r)
            status = os.path.join(d, "status.json")
            if not (os.path.exists(status) and os.path.exists(os.path.join(d, "config.json"))):
                continue
            dj = os.path.join(self.results, r.name, DIGEST_JSON)
            stale = not os.path.exists(dj) or os.path.getmtime(dj) < os.path.getmtime(status)
            state = run_state(d)
            unstored = (r.name in self.dependents and state == "finished"
                        and not os.path.exists(os.path.join(self.results, r.name, FINAL_STATE_XZ)))
            if stale or unstored:
                log(f"digest {r.name}: from its run directory ({state})")
                self.write_digest(r)

    def refresh_running(self) -> None:
        """The digest of a running run from its checkpointed results: at most every
        DIGEST_REFRESH_S, and only when a checkpoint came since the last one."""
        now = time.monotonic()
        for name in self.running:
            if now - self.digest_at.get(name, now) < DIGEST_REFRESH_S:
                continue
            self.digest_at[name] = now
            status = os.path.join(self.out, name, "status.json")
            dj = os.path.join(self.results, name, DIGEST_JSON)
            if os.path.exists(status) and (not os.path.exists(dj)
                                           or os.path.getmtime(dj) < os.path.getmtime(status)):
                self.write_digest(self.by_name[name])

    def initial_state(self, r: Run, waiting: set) -> Tuple[Optional[str], str]:
        """The path of the state r starts from, and "": the checkpoint of its run directory, or
        else the final state stored in results/, unpacked and verified. (None, "wait") while that
        run is still to run in this invocation; (None, why) when r cannot start."""
        dep = r.start_from
        if dep in waiting:
            return None, "wait"
        dep_dir = os.path.join(self.out, dep)
        ck = os.path.join(dep_dir, "checkpoint.bin")
        if run_state(dep_dir) == "finished" and os.path.exists(ck):
            return ck, ""
        dd = self.digest(dep) or {}
        if dd.get("state") != "finished":
            return None, f"its initial state {dep} did not finish ({dd.get('state', 'not run')})"
        rec = dd.get("final_state") or {}
        xz = os.path.join(self.results, dep, FINAL_STATE_XZ)
        if not rec.get("sha256") or not os.path.exists(xz):
            return None, f"its initial state {dep} finished, but neither {dep_dir} nor {xz} is here"
        try:
            path = unpack_final_state(xz, os.path.join(self.out, dep + FINAL_STATE_SUFFIX),
                                      rec["sha256"])
        except ValueError as exc:
            return None, f"its initial state {dep}: {exc}"
        log(f"state  {r.name}: starts from {path} (unpacked from {xz}, sha256 checked)")
        return path, ""

    # --- processes ----------------------------------------------------------------------------
    def _signal(self, signum, _frame) -> None:
        self.stop += 1
        # First signal: one SIGTERM each (checkpoint at the next cycle boundary, exit 3).
        # A second one: SIGINT again, and oscillon exits at once (resumable from its last
        # checkpoint), as a second Ctrl-C does to oscillon itself.
        sig = signal.SIGTERM if self.stop == 1 else signal.SIGINT
        if self.stop == 1:
            log(f"signal {signum}: stopping the running oscillon processes at their next cycle "
                f"boundary (a second signal stops them at once)")
        for name, (p, *_rest) in self.running.items():
            if p.poll() is None:
                try:
                    p.send_signal(sig)
                except ProcessLookupError:
                    pass

    def launch(self, r: Run, action: str, initial_state: Optional[str] = None) -> None:
        d = self.dir(r)
        if action == "resume":
            cmd, kind = [self.binary, "resume", d, "-q"], "resume"
        else:  # the run file relative to the repository (the cwd): metadata.json records it so
            cmd = [self.binary, "run", r.file, "-o", d, "-q"]
            if action == "run-force":
                cmd.append("--force")
            for s in r.all_sets(initial_state):
                cmd += ["--set", s]
            kind = "run"
        os.makedirs(os.path.join(self.out, "logs"), exist_ok=True)
        fh = open(os.path.join(self.out, "logs", r.name + ".log"), "a")
        fh.write(f"\n### {datetime.datetime.now().isoformat(timespec='seconds')}  "
                 f"{' '.join(shlex.quote(c) for c in cmd)}\n")
        fh.flush()
        self.timings.setdefault(r.name, {"sessions": []})
        log(f"{kind:6s} {r.name}" + (f" (was {run_state(d)})" if kind == "resume" else "") + ": " +
            " ".join(shlex.quote(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c)
                     for c in cmd[1:]))
        p = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT,
                             preexec_fn=_pdeathsig, start_new_session=True)
        self.running[r.name] = (p, time.monotonic(), kind, fh)
        self.digest_at[r.name] = time.monotonic()
        self.started += 1

    # --- --fill ---------------------------------------------------------------------------------
    def preemptible(self) -> bool:
        return any(not sent for sent in self.fillers.values())

    def stop_filler(self, name: str, why: str) -> None:
        """SIGTERM to a filler: it checkpoints at its next cycle boundary and exits, resumable."""
        self.fillers[name] = True
        log(f"stop   {name}: a filler (--fill), stopped at its next cycle boundary: {why}")
        self.messages[name] = f"a filler (--fill), stopped: {why}; resumable from its run directory"
        p = self.running[name][0]
        if p.poll() is None:
            try:
                p.send_signal(signal.SIGTERM)
            except ProcessLookupError:
                pass

    def fill_free_cores(self, spare: List[Run], waiting: set) -> None:
        """Starts fillers on the free cores: first a run this machine has already begun (its run
        directory resumes), then the longest; one whose initial state is not here is skipped.
        Not in the budget's last FILL_MIN_S."""
        while spare and len(self.running) < self.jobs and \
                self.deadline - time.monotonic() > FILL_MIN_S:
            spare.sort(key=lambda r: (run_state(self.dir(r)) in ("running", "stopped"),
                                      self.estimate(r)), reverse=True)
            r = spare.pop(0)
            action, _ = decide(r, self.digest(r.name), run_state(self.dir(r)))
            if action not in ("run", "run-force", "resume"):
                continue
            init = None
            if r.start_from and action != "resume":
                init, why = self.initial_state(r, waiting)
                if init is None:
                    continue
            log(f"fill   {r.name}: a free core and nothing else fits the budget: started to be "
                f"stopped at its end (resumable on this machine)")
            self.outcome[r.name] = "stopped"
            self.messages[r.name] = "a filler (--fill): started to be stopped at the budget's end"
            self.launch(r, action, init)
            self.fillers[r.name] = False

    def reap(self, name: str) -> None:
        """A process has ended: its timing, its outcome, and at once the run's digest."""
        p, t0, kind, fh = self.running.pop(name)
        wall = time.monotonic() - t0
        fh.close()
        rc = p.returncode
        rec = self.timings.setdefault(name, {"sessions": []})
        rec["sessions"].append({"kind": kind, "wall_s": round(wall, 3), "rc": rc,
                                "ended": datetime.datetime.now().isoformat(timespec="seconds")})
        write_json_atomic(self.timings_path, self.timings)
        state = run_state(os.path.join(self.out, name))
        if rc == 0 and state == "finished":
            self.outcome[name] = "finished"
            self.messages.pop(name, None)  # a filler that finished after all
            log(f"done   {name}: finished in {wall:.1f} s")
        elif rc == 3 or state == "stopped":
            self.outcome[name] = "stopped"
            log(f"stop   {name}: stopped after {wall:.1f} s (resumable)")
        elif rc in (130, -signal.SIGINT, -signal.SIGTERM) and self.stop:
            self.outcome[name] = "stopped"
            log(f"stop   {name}: interrupted after {wall:.1f} s (resumable from its last checkpoint)")
        else:
            self.outcome[name] = "failed" if state == "failed" else "error"
            msg = last_error_line(os.path.join(self.out, "logs", name + ".log"))
            self.messages[name] = msg
            log(f"FAIL   {name}: exit status {rc} after {wall:.1f} s: {msg}")
        if state != "absent":
            self.write_digest(self.by_name[name], error=self.messages.get(name, ""))

    def execute(self, selected: Sequence[str]) -> int:
        """Runs the runs named in `selected` (in the order of the mode's list); 0 when every one
        of them finished."""
        os.makedirs(self.out, exist_ok=True)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._signal)
        pending = [r for r in self.runs if r.name in selected]
        if self.deadline is not None:  # the runs begun on this machine first (their work here
            # counts only once they finish), then longest first: the cores stay busy to the end
            pending.sort(key=lambda r: (run_state(self.dir(r)) not in ("running", "stopped"),
                                        -self.estimate(r)))
        last_progress = time.monotonic()
        spare: List[Run] = []  # --fill: the runs that did not fit, to keep a free core busy
        while pending or self.running or (self.fill and spare and not self.stop and
                                          self.deadline - time.monotonic() > FILL_MIN_S):
            for r in list(pending):
                if self.stop or (len(self.running) >= self.jobs and not self.preemptible()):
                    break
                action, note = decide(r, self.digest(r.name), run_state(self.dir(r)))
                if action == "finished":
                    self.outcome[r.name] = "finished"
                    if note:
                        log(f"note   {r.name}: {note}")
                    pending.remove(r)
                    continue
                if action == "failed":
                    self.outcome[r.name] = "failed"
                    self.messages[r.name] = note
                    log(f"FAIL   {r.name}: failed in an earlier session (not retried; --redo "
                        f"{r.name} starts it afresh): {note}")
                    pending.remove(r)
                    continue
                init = None
                if r.start_from and action != "resume":
                    init, why = self.initial_state(r, {p.name for p in pending} | set(self.running))
                    if why == "wait":
                        continue
                    if init is None:
                        self.outcome[r.name] = "blocked"
                        self.messages[r.name] = why
                        log(f"skip   {r.name}: {why}")
                        pending.remove(r)
                        continue
                ok, why = self.fits(r)
                if not ok:  # the budget only shrinks: it will not fit later either
                    self.outcome[r.name] = "deferred"
                    self.messages[r.name] = f"not started: {why} (--budget)"
                    log(f"defer  {r.name}: {why}")
                    pending.remove(r)
                    if self.fill:
                        spare.append(r)
                    continue
                if len(self.running) >= self.jobs:  # a filler holds the core r needs
                    self.stop_filler(next(n for n, sent in self.fillers.items() if not sent),
                                     f"its core is needed by {r.name}")
                    break
                pending.remove(r)
                self.launch(r, action, init)
            if self.fill and not self.stop:
                self.fill_free_cores(spare, {p.name for p in pending} | set(self.running))
            if self.stop and not self.running:
                break
            for name in list(self.running):
                if self.running[name][0].poll() is not None:
                    self.reap(name)
                    if self.fillers.pop(name, None) is not None and self.fill and \
                            self.outcome.get(name) == "stopped" and self.deadline > time.monotonic():
                        spare.append(self.by_name[name])  # preempted: it may fill a core again
            if self.fill and time.monotonic() >= self.deadline:
                for name, sent in list(self.fillers.items()):
                    if not sent:
                        self.stop_filler(name, "the budget has ended")
            self.refresh_running()
            if self.running and time.monotonic() - last_progress > 60:
                last_progress = time.monotonic()
                parts = []
                for name in self.running:
                    s = read_json(os.path.join(self.out, name, "status.json"))
                    parts.append(f"{name} (checkpoint at cycle {s.get('cycle', '?')})")
                log("running: " + ", ".join(parts))
            time.sleep(0.25)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_DFL)
        if self.stop:
            return 3
        return 0 if all(self.outcome.get(n) == "finished" for n in selected) else 1


# =============================================================================================
# Per-run digests: one run directory -> digest.json (its analysis) + digest.h5 (arrays)
# =============================================================================================
# Everything here reads one run directory (RunDir); nothing here compares runs.
# --- numbers (used at report time too) -------------------------------------------------------
def nan() -> float:
    return float("nan")


def finite(x) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def mean_sem(x: np.ndarray) -> Tuple[float, float, float]:
    """mean, standard error of the mean, standard deviation (nan for empty input)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return nan(), nan(), nan()
    if len(x) == 1:
        return float(x[0]), nan(), nan()
    sd = float(np.std(x, ddof=1))
    return float(np.mean(x)), sd / math.sqrt(len(x)), sd


def gamma_round(g: float) -> float:
    return round(float(g), 6)


# --- the stages of a run ---------------------------------------------------------------------
def stage_rows(ts: dict, stage: int) -> np.ndarray:
    return np.flatnonzero(ts["stage"].astype(int) == stage) if ts else np.zeros(0, int)


def measure_stage(run: RunDir) -> int:
    """The stage named "measure" (the examples' convention), else the last one."""
    for s in run.stages():
        if s.name == "measure":
            return s.index
    return run.stages()[-1].index


def impact_from_rate(rate: np.ndarray, fraction: float = 0.5) -> float:
    """analysis::impact_phase_from_rate (src/analysis/hydro.cpp) on a rate binned in fractions
    of the cycle from phase 0, returned in the paper's convention ft = (x + 1/4) mod 1: the
    threshold is fraction * max; the flight is the longest cyclic run of bins below it; the
    impact is the upward crossing after it, interpolated between bin centres."""
    rate = np.asarray(rate, dtype=float)
    n = len(rate)
    if n == 0 or not np.all(np.isfinite(rate)) or not rate.max() > 0:
        return nan()
    thr = fraction * rate.max()
    below = rate < thr
    best_start, best_len = -1, 0
    for p in range(n):
        if not below[p] or below[p - 1]:
            continue
        ln = 0
        while ln < n and below[(p + ln) % n]:
            ln += 1
        if ln > best_len:
            best_start, best_len = p, ln
    if best_start < 0:
        return nan()
    last = (best_start + best_len - 1) % n
    hit = (last + 1) % n
    t = (thr - rate[last]) / (rate[hit] - rate[last])
    x = (last + 0.5 + t) / n
    return float((x + 0.25) % 1.0)


# --- Fig. 1 (per run) ------------------------------------------------------------------------
def fig1_stages(run: RunDir, n_frames: int) -> List[dict]:
    st = run.strobe()
    rows = []
    if st is None or len(st) == 0:
        return rows
    for s in run.stages():
        idx = st.of_stage(s.index)
        if len(idx) < 2:
            continue
        use = idx[-n_frames:] if len(idx) > n_frames else idx[1:]  # never the frame at the
        amp = st["amplitude"][use]                                   # stage's first cycle
        lam = st["wavelength"][use]
        name = s.name.lower()
        direction = -1 if name.startswith("down") else (1 if name.startswith("up") else 0)
        rows.append({"stage": s.index, "name": s.name, "Gamma": gamma_round(s.Gamma),
                     "dir": direction, "frames": int(len(use)),
                     "amp": float(np.mean(amp)), "amp_std": float(np.std(amp, ddof=1)),
                     "lam": float(np.mean(lam)), "lam_std": float(np.std(lam, ddof=1)),
                     "complete": bool(len(idx) >= (s.cycles // 2) - 1)})
    # A run with stages named down-*/up-* (the ramps): only those (not e.g. a "start" stage in
    # which the pattern forms from the initial gas). Otherwise every stage, its direction from
    # the change of Gamma.
    if any(r["dir"] for r in rows):
        rows = [r for r in rows if r["dir"]]
    for i, r in enumerate(rows):
        if r["dir"] == 0:
            prev = rows[i - 1]["Gamma"] if i else None
            r["dir"] = -1 if prev is None or r["Gamma"] < prev else 1
    return rows


def onset_analysis(rows: List[dict]) -> dict:
    """Gamma_c from the increasing branch; rule stated in the report (RULE_GAMMA_C)."""
    out = {"a_flat": nan(), "threshold": nan(), "Gamma_c": nan(), "Gamma_c_interp": nan(),
           "Gamma_c_err": nan(), "Gamma_d": nan(), "hysteresis": nan(), "hysteresis_err": nan(),
           "bound": "", "step": nan()}
    rows = [r for r in rows if r["complete"]]
    if len(rows) < 2:
        return out
    a_flat = min(r["amp"] for r in rows)
    thr = 3.0 * a_flat
    out.update(a_flat=a_flat, threshold=thr)
    gam = sorted({r["Gamma"] for r in rows})
    step = float(np.min(np.diff(gam))) if len(gam) > 1 else nan()
    out["step"] = step

    def lowest_above(branch):
        """(lowest Gamma from which on every stage of the branch is above thr, the stage just
        below it or None)."""
        br = sorted(branch, key=lambda r: r["Gamma"])
        if not br:
            return None, None
        k = len(br)
        while k > 0 and br[k - 1]["amp"] > thr:
            k -= 1
        if k == len(br):
            return None, br[-1]
        return br[k], (br[k - 1] if k > 0 else None)

    up = [r for r in rows if r["dir"] > 0]
    down = [r for r in rows if r["dir"] < 0]
    c, below = lowest_above(up)
    if c is not None:
        out["Gamma_c"] = c["Gamma"]
        out["Gamma_c_err"] = step / 2
        if below is not None:
            g0, a0, g1, a1 = below["Gamma"], below["amp"], c["Gamma"], c["amp"]
            out["Gamma_c_interp"] = g0 + (thr - a0) * (g1 - g0) / (a1 - a0)
        else:
            out["bound"] = "upper bound: the lowest Gamma of the increasing branch is patterned"
    d, _ = lowest_above(down)
    if d is not None:
        out["Gamma_d"] = d["Gamma"]
        if finite(out["Gamma_c"]):
            out["hysteresis"] = out["Gamma_c"] - d["Gamma"]
            out["hysteresis_err"] = step
    # Relative fluctuation of the amplitude above onset (paper: larger without friction).
    pat = [r for r in rows if r["amp"] > thr and r["amp"] > 0]
    out["rel_fluct"] = float(np.mean([r["amp_std"] / r["amp"] for r in pat])) if pat else nan()
    out["lam_fluct"] = float(np.mean([r["lam_std"] for r in pat])) if pat else nan()
    return out


RULE_GAMMA_C = (
    "flat-layer noise a_flat = the smallest per-Gamma mean amplitude of the run (the flattest "
    "state it reached); threshold a_th = 3 a_flat; Gamma_c = the lowest Gamma of the increasing "
    "branch from which on the mean amplitude of every stage of that branch exceeds a_th "
    "(uncertainty: half the Gamma step; `interp` is the linear interpolation of the crossing "
    "of a_th between the last stage below and Gamma_c); Gamma_d = the same on the decreasing "
    "branch (the lowest Gamma down to which the pattern survives); hysteresis width = "
    "Gamma_c - Gamma_d (uncertainty: one step)")


def digest_fig1(run: RunDir, variant: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    n_frames = FIG1_FRAMES[mode]
    rows = fig1_stages(run, n_frames)
    return {"n_frames": n_frames, "rows": rows, **onset_analysis(rows)}, {}


# --- Fig. 2 (per run) ------------------------------------------------------------------------
def wander(profile: np.ndarray, Lx: float) -> dict:
    """Dominant Fourier mode of the y-averaged column density of each frame, its phase as a
    peak position, and the rms displacement per strobed frame."""
    if profile is None or len(profile) < 3:
        return {}
    nx = profile.shape[1]
    F = np.fft.rfft(profile - profile.mean(axis=1, keepdims=True), axis=1)
    power = (np.abs(F) ** 2).sum(axis=0)
    power[0] = 0
    m = int(np.argmax(power))
    if m == 0:
        return {}
    k = 2 * math.pi * m / Lx
    phi = np.angle(F[:, m])
    dphi = (np.diff(phi) + math.pi) % (2 * math.pi) - math.pi
    dx = -dphi / k
    x = -phi[0] / k + np.concatenate([[0.0], np.cumsum(dx)])
    n = len(dx)
    rms = float(np.sqrt(np.mean(dx ** 2)))
    sd = float(np.std(dx, ddof=1)) if n > 1 else nan()
    return {"m": m, "wavelength": Lx / m, "steps": n, "rms_step": rms,
            "rms_step_err": rms / math.sqrt(2 * n), "mean_step": float(np.mean(dx)),
            "sd_step": sd, "sd_step_err": sd / math.sqrt(2 * (n - 1)) if n > 1 else nan(),
            "rms_dev": float(np.std(x)), "x": x.tolist(),
            "mode_amp": float(np.mean(np.abs(F[:, m])) * 2 / nx)}


def local_wander(profile: np.ndarray, Lx: float, m: int, window: int = 25,
                 band: float = 0.5) -> dict:
    """How far the peaks of a 1D pattern move about their own average locations, in the frame
    that moves with the pattern as a whole: Fig. 2's "the peaks fluctuate around the average
    locations". Each frame's profile is demodulated about its dominant mode m (the modes within
    m(1 +- band), a resolution of about two wavelengths for band = 1/2): the phase of the local
    complex amplitude, less the frame's mean phase (the translation of the whole pattern, which
    a frictionless layer in a periodic box makes steadily: its conserved horizontal momentum), is
    a local displacement u(x', t) = -phase / k at positions x' of the co-moving frame. Over
    windows of `window` frames, rms over x' and t of u about its window mean at x'. Returns the
    per-window values, their mean and the sd among windows (nan for one window)."""
    profile = np.asarray(profile, dtype=float)
    n, nx = profile.shape
    if n < window or m <= 0:
        return {}
    k = 2 * math.pi * m / Lx
    x = (np.arange(nx) + 0.5) * Lx / nx
    F = np.fft.rfft(profile - profile.mean(axis=1, keepdims=True), axis=1)
    keep = np.zeros(F.shape[1])
    keep[int(math.ceil(m * (1 - band))):int(math.floor(m * (1 + band))) + 1] = 2.0
    z = np.fft.ifft(np.pad(F * keep, ((0, 0), (0, nx - F.shape[1]))), axis=1)
    c = z * np.exp(-1j * k * x)[None, :]          # local amplitude; its phase: local shift
    g = np.angle(c.mean(axis=1))                  # the whole pattern's phase, frame by frame
    X = -np.concatenate([[0.0], np.cumsum((np.diff(g) + math.pi) % (2 * math.pi) - math.pi)]) / k
    rel = c * np.exp(-1j * g)[:, None]
    u = np.empty((n, nx))
    for t in range(n):  # sample at x' + X(t): the co-moving frame (interpolating cos and sin)
        xs = (x + X[t]) % Lx
        u[t] = -np.arctan2(np.interp(xs, x, rel[t].imag / np.maximum(np.abs(rel[t]), 1e-300), period=Lx),
                           np.interp(xs, x, rel[t].real / np.maximum(np.abs(rel[t]), 1e-300), period=Lx)) / k
    rms = [float(np.sqrt(np.mean((w - w.mean(axis=0)) ** 2)))
           for w in (u[s:s + window] for s in range(0, n - window + 1, window))]
    return {"window": window, "band": band, "rms": rms, "mean": float(np.mean(rms)),
            "sd": float(np.std(rms, ddof=1)) if len(rms) > 1 else nan()}


def fig2_frames(stage: np.ndarray, first: int, second: int) -> Tuple[np.ndarray, np.ndarray]:
    """Fig. 2's frames (indices into the strobed frames) before the switch (the second half of
    the frictional stage: the pattern has formed) and after it (the frictionless stage without
    its frame 0, which shows the previous stage's state)."""
    i0, i1 = np.flatnonzero(stage == first), np.flatnonzero(stage == second)
    return i0[len(i0) // 2:], i1[1:]


def digest_fig2(run: RunDir, variant: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    st = run.strobe()
    stages = run.stages()
    if st is None or len(st) == 0 or st.profile is None or len(stages) < 2:
        return {}, {}
    Lx = float(run.config["system"]["Lx"])
    before, after = fig2_frames(st["stage"].astype(int), stages[0].index, stages[1].index)
    res = {"before": wander(st.profile[before], Lx), "after": wander(st.profile[after], Lx),
           "frames_before": int(len(before)), "frames_after": int(len(after)),
           "cycles_before": [int(st["cycle"][before[0]]), int(st["cycle"][before[-1]])] if len(before) else [],
           "cycles_after": [int(st["cycle"][after[0]]), int(st["cycle"][after[-1]])] if len(after) else []}
    for key, idx in (("before", before), ("after", after)):
        if len(idx):
            res[key]["env_amp"] = float(np.mean(st["amplitude"][idx]))
            res[key]["env_amp_std"] = float(np.std(st["amplitude"][idx], ddof=1)) if len(idx) > 1 else nan()
            res[key]["env_lam"] = float(np.mean(st["wavelength"][idx]))
    b, a = res["before"], res["after"]
    res["ratio"] = (a["rms_step"] / b["rms_step"]) if b and a and b.get("rms_step", 0) > 0 else nan()
    res["ratio_err"] = (res["ratio"] * math.hypot(a["rms_step_err"] / a["rms_step"],
                                                  b["rms_step_err"] / b["rms_step"])
                        if finite(res["ratio"]) and a["rms_step"] > 0 else nan())
    res["switch_cycle"] = stages[1].first_cycle
    # The space-time diagram: the y-averaged column density of every strobed frame.
    arrays = {"strobe/profile": for_display(st.profile), "strobe/cycle": st["cycle"].astype(np.int32),
              "strobe/stage": st["stage"].astype(np.int16)}
    return res, arrays


# --- Sec. IV C (per run) ---------------------------------------------------------------------
def digest_sec4c(run: RunDir, variant: str, mode: str) -> Tuple[Optional[dict], Dict[str, np.ndarray]]:
    """The measure stage's collision counts and E_rot/E_trans (None before it has a cycle)."""
    ts = run.timeseries()
    idx = stage_rows(ts, measure_stage(run))
    if len(idx) == 0:
        return None, {}
    N = float(run.config["system"]["N"])
    part = ts["collisions_per_grain"][idx]
    events = (ts["pair_collisions"][idx] + ts["plate_collisions"][idx]
              + ts["wall_collisions"][idx]) / N
    cond, var = variant.split(":")
    m1, e1, _ = mean_sem(part)
    m2, e2, _ = mean_sem(events)
    m3, e3, _ = mean_sem(ts["rot_trans_ratio"][idx])
    return {"condition": cond, "variant": var, "cycles": int(len(idx)),
            "participations": m1, "participations_err": e1,
            "events": m2, "events_err": e2, "ratio": m3, "ratio_err": e3,
            "plate_per_grain": float(np.mean(ts["plate_collisions"][idx]) / N)}, {}


# --- Fig. 5 (per run) ------------------------------------------------------------------------
NU_T = 0.02   # T_g is shown (and its maximum taken) only where nu >= NU_T: in the layer, not
              # in the dilute, hot vapour above it


def digest_fig5(run: RunDir, variant: str, mode: str) -> Tuple[Optional[dict], Dict[str, np.ndarray]]:
    """The impact phase, the collision rates and the hydrodynamic profiles of the measure stage
    (None before it has a cycle)."""
    ts = run.timeseries()
    ms = measure_stage(run)
    stage = run.stages()[ms]
    idx = stage_rows(ts, ms)
    if len(idx) == 0:
        return None, {}
    key = "plate_collisions_by_phase"
    if key not in ts or not np.all(np.isfinite(ts[key][idx])):
        key = "collisions_by_phase"
    rates = ts[key][idx]
    mean_rate = rates.mean(axis=0)
    ft50 = impact_from_rate(mean_rate, 0.5)
    ft10 = impact_from_rate(mean_rate, 0.1)
    per = np.array([impact_from_rate(r, 0.5) for r in rates])
    per = per[np.isfinite(per)]
    dev = ((per - ft50 + 0.5) % 1.0) - 0.5 if finite(ft50) else per
    _, sem, sd = mean_sem(dev)
    n_bins = rates.shape[1]
    N = float(run.config["system"]["N"])
    r = {"impact_ft": ft50, "impact_ft10": ft10, "impact_sem": sem, "impact_sd": sd,
         "bin_width": 1.0 / n_bins, "rate_source": key, "cycles": int(len(idx)),
         "rate": (mean_rate / N).tolist(),
         "ft_bins": (((np.arange(n_bins) + 0.5) / n_bins + 0.25) % 1.0).tolist(),
         "collisions_per_grain": float(np.mean(ts["collisions_per_grain"][idx])),
         "events_per_grain": float(np.mean((ts["pair_collisions"][idx]
                                            + ts["plate_collisions"][idx]
                                            + ts["wall_collisions"][idx]) / N)),
         "ratio": float(np.mean(ts["rot_trans_ratio"][idx])), "stage": stage.name, "A": stage.A}
    arrays = {}
    h = run.hydro().get(stage.name)
    if h is not None and h.nu.size:
        filled = h.filled_phases()
        nu = h.nu[filled]
        r["nu_max"] = float(np.mean(nu.max(axis=1)))
        # Layer thickness: nu-weighted rms spread of z, averaged over the phases.
        zz = h.z[None, :]
        wsum = nu.sum(axis=1)
        zm = (nu * zz).sum(axis=1) / wsum
        r["thickness"] = float(np.mean(np.sqrt((nu * (zz - zm[:, None]) ** 2).sum(axis=1) / wsum)))
        r["T_max"] = float(np.max(np.where(h.nu >= NU_T, h.T, 0.0)) * 50)
        r["samples"] = int(h.samples)
        # z and ft exact (float64, a few hundred values): the figure's phases lie halfway
        # between bins, and float32 would change which of two equally near bins it shows; nu
        # float32, not float16: the figure masks T where nu < NU_T.
        arrays = {"hydro/z": h.z, "hydro/ft": h.ft, "hydro/nu": as_f32(h.nu), "hydro/T": as_f32(h.T)}
    return r, arrays


# --- Figs. 3 and 4 (per run) -----------------------------------------------------------------
def pattern_summary(run: RunDir, stage: Optional[int] = None) -> dict:
    st = run.strobe()
    if st is None or len(st) == 0:
        return {}
    idx = st.of_stage(stage) if stage is not None else np.arange(len(st))
    idx = idx[1:] if stage is not None and len(idx) > 1 else idx
    if len(idx) == 0:
        return {}
    half = idx[len(idx) // 2:]
    counts = Counter(PATTERN_LABELS.get(int(p), "?") for p in st["pattern"][idx])
    late = Counter(PATTERN_LABELS.get(int(p), "?") for p in st["pattern"][half])
    # The local bond order of the peaks, per frame (local_square_order): the measure of Fig. 3's
    # order that a pattern broken into domains does not lose.
    order = {}
    if st.column_density is not None:
        Lx, Ly = float(run.config["system"]["Lx"]), float(run.config["system"]["Ly"])
        order = local_square_order(st.column_density[idx], Lx, Ly, st["pattern_wavelength"][idx],
                                   walls=bool(run.config["system"].get("walls")))
        t0 = run.stages()[stage].first_cycle if stage is not None else 0
        order["t"] = [int(c) - t0 for c in st["cycle"][idx]]  # cycles since the stage began

    def late_order(key: str) -> float:  # the mean over the second half, as psi2 ... below
        x = np.asarray(order.get(key, []), float)[len(idx) // 2:]
        return float(np.mean(x[np.isfinite(x)])) if np.any(np.isfinite(x)) else nan()

    return {"frames": int(len(idx)), "labels": dict(counts), "labels_late": dict(late),
            "order": order, "psi4_local": late_order("psi4_local"),
            "psi6_local": late_order("psi6_local"),
            "majority_late": late.most_common(1)[0][0] if late else "",
            "psi2": float(np.mean(st["psi2"][half])), "psi4": float(np.mean(st["psi4"][half])),
            "psi6": float(np.mean(st["psi6"][half])),
            "contrast": float(np.mean(st["contrast"][half])),
            "pattern_wavelength": float(np.mean(st["pattern_wavelength"][half]))}


def pattern_peaks(frame: np.ndarray, Lx: float, Ly: float, wavelength: float) -> np.ndarray:
    """The peaks of a column-density frame (ny × nx over Lx × Ly, periodic): the field smoothed
    with a Gaussian of width wavelength/8, its local maxima over a disc of radius wavelength/3
    that stand out by more than half a standard deviation above the mean (of a plateau of equal
    values, one cell). Positions (x, y), in sigma, at the cell centres."""
    ny, nx = frame.shape
    dx, dy = Lx / nx, Ly / ny
    f = np.asarray(frame, float)
    kx = 2 * math.pi * np.fft.fftfreq(nx, d=dx)[None, :]
    ky = 2 * math.pi * np.fft.fftfreq(ny, d=dy)[:, None]
    width = wavelength / 8
    g = np.real(np.fft.ifft2(np.fft.fft2(f) * np.exp(-0.5 * width ** 2 * (kx ** 2 + ky ** 2))))
    r = wavelength / 3
    is_max = g > g.mean() + 0.5 * g.std()
    for oy in range(-int(r / dy), int(r / dy) + 1):
        for ox in range(-int(r / dx), int(r / dx) + 1):
            if (ox or oy) and (ox * dx) ** 2 + (oy * dy) ** 2 <= r * r:
                # ties (a plateau) go to one cell: strictly above the neighbours of one half
                nb = np.roll(g, (oy, ox), axis=(0, 1))
                is_max &= (g > nb) if (oy, ox) > (0, 0) else (g >= nb)
    iy, ix = np.nonzero(is_max)
    return np.column_stack([(ix + 0.5) * dx, (iy + 0.5) * dy])


def bond_order(points: np.ndarray, Lx: float, Ly: float, m: int, margin: float = 0.0) -> float:
    """Mean local m-fold bond-orientational order of a set of points in an Lx × Ly box: for
    each point |(1/m) sum_j exp(i m theta_j)| over its m nearest neighbours j (theta: the bond's
    angle), averaged over the points. 1 for a perfect square (m = 4) or triangular (m = 6)
    lattice whatever its orientation, so that a lattice broken into domains of several
    orientations stays ordered by this measure while the global psi_m of the spectrum drops.
    margin = 0: a periodic box (nearest images); margin > 0: a box with sidewalls, no images,
    and only the points at least `margin` from every wall are averaged (a point at a wall lacks
    the neighbours beyond it). nan for fewer than m + 1 points (or none averaged)."""
    n = len(points)
    if n < m + 1:
        return nan()
    d = points[None, :, :] - points[:, None, :]
    if margin <= 0:
        d[..., 0] -= Lx * np.round(d[..., 0] / Lx)
        d[..., 1] -= Ly * np.round(d[..., 1] / Ly)
    r2 = (d ** 2).sum(axis=2)
    np.fill_diagonal(r2, np.inf)
    near = np.argsort(r2, axis=1)[:, :m]
    rows = np.arange(n)[:, None]
    theta = np.arctan2(d[rows, near, 1], d[rows, near, 0])
    order = np.abs(np.exp(1j * m * theta).mean(axis=1))
    x, y = points[:, 0], points[:, 1]
    inner = (x >= margin) & (x <= Lx - margin) & (y >= margin) & (y <= Ly - margin)
    return float(np.mean(order[inner])) if np.any(inner) else nan()


def local_square_order(frames: np.ndarray, Lx: float, Ly: float, wavelengths: np.ndarray,
                       walls: bool = False) -> dict:
    """Per strobed frame: the mean local 4-fold (squares) and 6-fold (hexagons) bond order of
    the pattern's peaks (pattern_peaks, bond_order) and their number. With sidewalls, the
    peaks within one wavelength of a wall are left out of the mean."""
    psi4, psi6, peaks = [], [], []
    for frame, lam in zip(frames, wavelengths):
        if not (finite(float(lam)) and lam > 0):
            psi4.append(nan()), psi6.append(nan()), peaks.append(0)
            continue
        pts = pattern_peaks(frame, Lx, Ly, float(lam))
        margin = float(lam) if walls else 0.0
        psi4.append(bond_order(pts, Lx, Ly, 4, margin))
        psi6.append(bond_order(pts, Lx, Ly, 6, margin))
        peaks.append(int(len(pts)))
    return {"psi4_local": psi4, "psi6_local": psi6, "peaks": peaks}


def dominant_mode_track(cd: np.ndarray, Lx: float, Ly: float) -> dict:
    """The pattern's dominant 2D Fourier mode over a sequence of column-density frames (frames ×
    ny × nx): the mode of most power summed over the second half of the frames (wavelength
    > 5 sigma), and per frame its amplitude and its phase as a position along k (unwrapped)."""
    cd = cd.astype(float) - cd.mean(axis=(1, 2), keepdims=True)
    F = np.fft.rfft2(cd)
    half = len(cd) // 2
    P = (np.abs(F[half:]) ** 2).sum(axis=0)
    ny = cd.shape[1]
    my = np.fft.fftfreq(ny, d=1.0 / ny)[:, None]
    mx = np.arange(P.shape[1])[None, :]
    kk = 2 * math.pi * np.hypot(mx / Lx, my / Ly)
    P[(kk == 0) | (kk > 2 * math.pi / 5.0)] = 0   # pattern modes only: wavelength > 5 sigma
    ky, kx = np.unravel_index(int(np.argmax(P)), P.shape)
    mky = ky if ky <= ny // 2 else ky - ny
    k = 2 * math.pi * math.hypot(kx / Lx, mky / Ly)
    return {"mode": [int(kx), int(mky)], "k": k, "amplitude": np.abs(F[:, ky, kx]),
            "x": -np.unwrap(np.angle(F[:, ky, kx])) / k}


def pattern_wavelength(stages: Sequence[Tuple[float, bool]]) -> Optional[dict]:
    """The pattern's wavelength from per-stage mean wavelengths (λ, patterned?): the median over
    the patterned stages, robust to the few in which a long-wave deformation of the whole layer
    (m = 1, 2 in the quasi-2D box) is the most intense mode in some frames and drags that stage's
    mean to several times the pattern's λ; their count (λ ≥ 1.5 × the median) and the range of
    the others are reported with it. None without patterned stages."""
    lam = np.array([l for l, patterned in stages if patterned and finite(l)], dtype=float)
    if lam.size == 0:
        return None
    med = float(np.median(lam))
    core = lam[lam < 1.5 * med]
    return {"median": med, "n": int(lam.size), "n_long": int(lam.size - core.size),
            "low": float(core.min()), "high": float(core.max()), "mean": float(lam.mean())}


def oscillation_period(t: np.ndarray, x: np.ndarray) -> dict:
    """The period of an oscillation of x(t) about a slow drift: for each trial period between 4
    sampling intervals and 2/3 of the window (at least 1.5 periods observed), the least-squares
    fit of a sinusoid of that period plus a quadratic drift; the period whose sinusoid explains
    most of what the quadratic alone leaves (a Lomb-Scargle periodogram with a floating drift),
    that fraction, and the rms of the oscillation about the drift."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    if len(t) < 12:
        return {}
    tc = (t - t.mean()) / max(float(np.ptp(t)), 1e-12)  # centred and scaled: a well-posed fit
    drift = np.column_stack([np.ones_like(tc), tc, tc ** 2])
    coef, *_ = np.linalg.lstsq(drift, x, rcond=None)
    left = float(np.sum((x - drift @ coef) ** 2))
    if not left > 0:
        return {}
    dt = float(np.median(np.diff(t)))
    window = float(t[-1] - t[0])
    periods = np.linspace(4 * dt, 2 * window / 3, 400)
    explained, rms = np.empty(len(periods)), np.empty(len(periods))
    for n, T in enumerate(periods):
        w = 2 * math.pi / T
        A = np.column_stack([np.cos(w * t), np.sin(w * t), drift])
        coef, *_ = np.linalg.lstsq(A, x, rcond=None)
        explained[n] = 1 - float(np.sum((x - A @ coef) ** 2)) / left
        rms[n] = math.hypot(coef[0], coef[1]) / math.sqrt(2)
    j = int(np.argmax(explained))
    return {"period_T": float(periods[j]), "explained": float(explained[j]),
            "rms_displacement": float(rms[j]), "window_T": window,
            "searched_T": [float(periods[0]), float(periods[-1])]}


def stripe_oscillation(run: RunDir, stage: int) -> dict:
    """Fig. 4(b): the period of the stripes' oscillation about their mean position, from the
    phase of the dominant 2D mode of the column density (strobed at f/2), over the part of the
    stage where the stripes have formed: from the first frame whose mode amplitude reaches half
    the median amplitude of the stage's second half."""
    st = run.strobe()
    if st is None or st.column_density is None:
        return {}
    idx = st.of_stage(stage)[1:]
    if len(idx) < 16:
        return {}
    Lx, Ly = float(run.config["system"]["Lx"]), float(run.config["system"]["Ly"])
    track = dominant_mode_track(st.column_density[idx], Lx, Ly)
    amp = track["amplitude"]
    formed = int(np.argmax(amp >= 0.5 * np.median(amp[len(amp) // 2:])))
    t = st["cycle"][idx][formed:].astype(float)
    res = oscillation_period(t, track["x"][formed:])
    if not res:
        return {}
    return {**res, "mode": track["mode"], "wavelength": 2 * math.pi / track["k"],
            "frames": int(len(t)), "cycles": [int(t[0]), int(t[-1])]}


# The strobed frames that Figs. 3 and 4 show, the only column densities a digest keeps:
# (role, variant) -> (stage: 0 the first, -1 the last; cycles after the stage's start, a
# negative one counted back from its end).
FIG3_PREPARATIONS = ("squares", "walls-squares", "smoothwalls-squares")
FIG3_CONTINUATIONS = ("a", "b", "c", *(f"mu{mu}" for mu in FIG3_MU_W), "e0w0.1", "walls-b",
                      "smoothwalls-b")
SNAPSHOTS = {**{("fig3", v): (0, (20, 50, -2)) for v in FIG3_PREPARATIONS},
             **{("fig3", v): (-1, (0, 10, 20, 40, -2)) for v in FIG3_CONTINUATIONS},
             **{("fig4", v): (-1, (0, 20, 60, 100, 160, 198)) for v in "abc"},
             **{("fig4", f"{v}-e03"): (-1, (0, 10, 20, 40, -2)) for v in "abc"}}


def snapshot_arrays(run: RunDir, spec: Optional[Tuple[int, Sequence[int]]]) -> Dict[str, np.ndarray]:
    """The frames of `spec` (SNAPSHOTS): at every time the nearest strobed frame within 2
    cycles, each once; their column density, time since the stage began, cycle, pattern label
    and psi4."""
    st = run.strobe() if spec else None
    if st is None or st.column_density is None:
        return {}
    stage = run.stages()[spec[0]]
    idx = st.of_stage(stage.index)
    if len(idx) == 0:
        return {}
    cyc = st["cycle"][idx] - stage.first_cycle
    picked: List[int] = []
    for t in spec[1]:
        t = t if t >= 0 else stage.cycles + t
        j = int(np.argmin(np.abs(cyc - t)))
        if abs(cyc[j] - t) <= 2 and (not picked or picked[-1] != idx[j]):
            picked.append(int(idx[j]))
    if not picked:
        return {}
    k = np.array(picked)
    return {"snapshots/column_density": for_display(st.column_density[k]),
            "snapshots/t": (st["cycle"][k] - stage.first_cycle).astype(np.int32),
            "snapshots/cycle": st["cycle"][k].astype(np.int32),
            "snapshots/pattern": st["pattern"][k].astype(np.int8),
            "snapshots/psi4": as_f32(st["psi4"][k])}


def digest_fig3(run: RunDir, variant: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    """The pattern labels of the last stage (after t = 0), and the frames Fig. 3 shows."""
    res = pattern_summary(run, run.stages()[-1].index)
    return res, snapshot_arrays(run, SNAPSHOTS.get(("fig3", variant)))


def digest_fig4(run: RunDir, variant: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    """As Fig. 3, and the flat layer before the switch; (b): the stripes' oscillation."""
    s = run.stages()[-1].index
    res = pattern_summary(run, s)
    if res:  # (empty: no strobed frame after the switch yet, a run just started)
        res["before"] = pattern_summary(run, run.stages()[0].index)
        if variant == "b":
            res["oscillation"] = stripe_oscillation(run, s)
    return res, snapshot_arrays(run, SNAPSHOTS.get(("fig4", variant)))


# --- the digest ------------------------------------------------------------------------------
# role -> fn(run, variant, mode) -> (the run's analysis for digest.json, arrays for digest.h5)
DIGESTERS = {"fig1": digest_fig1, "fig2": digest_fig2, "sec4c": digest_sec4c,
             "fig5": digest_fig5, "fig3": digest_fig3, "fig4": digest_fig4}


def make_digest(r: Run, d: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    """Run r's directory d -> digest.json's content and digest.h5's arrays. A running run is
    read from its checkpointed results (RunDir: results.h5.ckpt). "analysis" is None while the
    run has no time series; "analysis_error" says why an analysis failed."""
    run = RunDir(d)
    status, meta = run.status, run.metadata
    system = run.config["system"]
    ts = run.timeseries()
    stages = run.stages()
    collisions = (float(np.sum(ts["pair_collisions"]) + np.sum(ts["plate_collisions"])
                        + np.sum(ts["wall_collisions"])) if "pair_collisions" in ts else None)
    doc = {"name": r.name, "role": r.role, "variant": r.variant,
           "definition": recorded_definition(meta),
           "state": status.get("state", "stopped"), "error": "",
           "cycles_done": int(len(ts.get("cycle", []))),
           "cycles": int(sum(s.cycles for s in stages)),
           "N": int(system["N"]), "Lx": float(system["Lx"]), "Ly": float(system["Ly"]),
           "H": float(run.layer_depth),
           "stages": [{"index": s.index, "name": s.name, "Gamma": s.Gamma, "fstar": s.fstar,
                       "A": s.A, "f": s.f, "cycles": s.cycles, "first_cycle": s.first_cycle}
                      for s in stages],
           # The run's own computing time, summed over its sessions, as of its last checkpoint.
           "wall_s": float(status["wall_s"]) if status.get("wall_s") else None,
           "collisions": collisions,
           "oscillon_version": meta.get("oscillon_version", "?"),
           "git_commit": meta.get("git_commit", "?"),
           "written": datetime.datetime.now().isoformat(timespec="seconds"),
           "analysis": None}
    arrays: Dict[str, np.ndarray] = {}
    if ts:
        try:
            doc["analysis"], arrays = DIGESTERS[r.role](run, r.variant, mode)
        except Exception as exc:  # a damaged results file: the digest still records the state
            traceback.print_exc()
            log(f"note   {r.name}: its analysis failed ({exc})")
            doc["analysis_error"] = str(exc)
    return doc, arrays


# =============================================================================================
# Report time: digests -> the numbers and the figures of the report
# =============================================================================================
# Everything here reads digests only (never a run directory); the numbers that compare
# runs (the Gamma_c ratio, friction factors, ...) are made here, and in build_report (Fig. 3's
# mu_w threshold, the comparisons with the paper).
# --- Fig. 1 (report time) --------------------------------------------------------------------
def amplitude_at_reduced(rows: List[dict], gc: float, eps: float) -> float:
    up = sorted([r for r in rows if r["dir"] > 0 and r["complete"]], key=lambda r: r["Gamma"])
    if not finite(gc) or len(up) < 2:
        return nan()
    g = np.array([r["Gamma"] for r in up])
    a = np.array([r["amp"] for r in up])
    x = gc * (1 + eps)
    if x < g[0] or x > g[-1]:
        return nan()
    return float(np.interp(x, g, a))


def report_fig1(digests: Dict[str, dict]) -> dict:
    """The two branches' onsets (from their digests) compared: the Gamma_c ratio, the amplitude
    ratio at equal reduced Gamma, the amplitudes at a common Gamma."""
    branches = {v: dg["analysis"] for v, dg in digests.items()}
    res = {"n_frames": next(iter(branches.values()))["n_frames"], "branches": branches}
    fr, fl = res["branches"].get("frictional"), res["branches"].get("frictionless")
    res["ratio"] = res["ratio_err"] = nan()
    res["amp_ratio"] = {}
    if fr and fl and finite(fr["Gamma_c"]) and finite(fl["Gamma_c"]):
        r = fl["Gamma_c"] / fr["Gamma_c"]
        res["ratio"] = r
        res["ratio_err"] = r * math.hypot(fl["Gamma_c_err"] / fl["Gamma_c"],
                                          fr["Gamma_c_err"] / fr["Gamma_c"])
        for eps in (0.1, 0.2, 0.3):
            a_fr = amplitude_at_reduced(fr["rows"], fr["Gamma_c"], eps)
            a_fl = amplitude_at_reduced(fl["rows"], fl["Gamma_c"], eps)
            if finite(a_fr) and finite(a_fl) and a_fr > 0:
                res["amp_ratio"][f"{eps:.1f}"] = {"frictional": a_fr, "frictionless": a_fl,
                                                  "ratio": a_fl / a_fr}
    # Amplitudes at a common Gamma (the quick mode's weaker fact).
    res["common"] = {}
    if fr and fl:
        for g in sorted({r["Gamma"] for r in fr["rows"]} & {r["Gamma"] for r in fl["rows"]}):
            a = [r["amp"] for r in fr["rows"] if r["Gamma"] == g and r["complete"]]
            b = [r["amp"] for r in fl["rows"] if r["Gamma"] == g and r["complete"]]
            if a and b:
                res["common"][f"{g:g}"] = {"frictional": float(np.mean(a)),
                                           "frictionless": float(np.mean(b))}
    return res


def plot_fig1(res: dict, path: str) -> bool:
    br = res["branches"]
    if not br:
        return False
    fig, axes = plt.subplots(1, len(br), figsize=(5.2 * len(br), 4.2), squeeze=False)
    for ax, (variant, b) in zip(axes[0], sorted(br.items())):
        for d, color, label in ((-1, "0.6", r"decreasing $\Gamma$"), (1, "k", r"increasing $\Gamma$")):
            rr = sorted([r for r in b["rows"] if r["dir"] == d], key=lambda r: r["Gamma"])
            if rr:
                ax.errorbar([r["Gamma"] for r in rr], [r["amp"] for r in rr],
                            yerr=[r["amp_std"] for r in rr], fmt="o-", color=color, ms=4,
                            lw=1.2, capsize=3, label=label)
        if finite(b["threshold"]):
            ax.axhline(b["threshold"], color="C0", lw=0.8, ls=":",
                       label=f"threshold 3 a_flat = {b['threshold']:.2f}")
        if finite(b["Gamma_c"]):
            ax.axvline(b["Gamma_c"], color="C3", lw=0.8, ls="--",
                       label=rf"$\Gamma_c$ = {b['Gamma_c']:.2f}")
        ax.set_xlabel(r"$\Gamma$")
        ax.set_ylabel(r"amplitude of the most intense mode / $\sigma$")
        ax.set_ylim(bottom=0)
        ax.set_title(f"{variant}: mean $\\pm$ std over the last {res['n_frames']} f/2 frames",
                     fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --- Fig. 2 (report time) --------------------------------------------------------------------
def fig2_local_wander(dg: dict, arrays: Dict[str, np.ndarray], res: dict) -> dict:
    """local_wander before and after the switch, from the digest's strobe/profile, about the
    dominant mode of the frames before it; and their ratio, with the sd among the windows after
    the switch as the uncertainty of one window on both sides."""
    if "strobe/profile" not in arrays or not res.get("before"):
        return {}
    frames = fig2_frames(arrays["strobe/stage"].astype(int), dg["stages"][0]["index"],
                         dg["stages"][1]["index"])
    profile = arrays["strobe/profile"].astype(float)
    out = {key: local_wander(profile[idx], float(dg["Lx"]), int(res["before"]["m"]))
           for key, idx in zip(("before", "after"), frames)}
    b, a = out["before"], out["after"]
    if b and a and b["mean"] > 0:
        sd = a["sd"] if finite(a["sd"]) else nan()
        out["ratio"] = a["mean"] / b["mean"]
        out["ratio_err"] = out["ratio"] * math.hypot(sd / math.sqrt(len(b["rms"])) / b["mean"],
                                                     sd / math.sqrt(len(a["rms"])) / a["mean"])
    return out


def plot_fig2(dg: dict, arrays: Dict[str, np.ndarray], res: dict, path: str) -> bool:
    """The space-time diagram from the digest's strobe/profile, with the peak positions of the
    digest's analysis (res)."""
    if "strobe/profile" not in arrays or len(arrays["strobe/cycle"]) < 2:
        return False
    profile = arrays["strobe/profile"].astype(float)
    stages = dg["stages"]
    Lx = float(dg["Lx"])
    t = arrays["strobe/cycle"].astype(int) - stages[1]["first_cycle"]
    frames = dict(zip(("before", "after"), fig2_frames(arrays["strobe/stage"].astype(int),
                                                       stages[0]["index"], stages[1]["index"])))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 6), gridspec_kw={"width_ratios": [3, 1.4]},
                                  sharey=True)
    dt = float(np.median(np.diff(t)))
    ax.imshow(profile, cmap="gray", aspect="auto", interpolation="nearest",
              extent=[0, Lx, t[-1] + dt / 2, t[0] - dt / 2])
    ax.axhline(0, color="w", ls="--", lw=1.2)
    ax.set_xlabel(r"$x\ /\ \sigma$")
    ax.set_ylabel(r"$t\ /\ T$ (friction removed at $t = 0$)")
    ax.set_title("f/2-strobed y-averaged column density (white = more grains)", fontsize=9)
    for key, color in (("before", "k"), ("after", "C3")):
        w = res.get(key) or {}
        if not w:
            continue
        x = np.asarray(w["x"])
        ax2.plot(x - x.mean(), t[frames[key]], "-", color=color, lw=1,
                 label=f"{key}: rms step {w['rms_step']:.2f}$\\sigma$/frame")
    ax2.axhline(0, color="0.5", ls="--", lw=0.8)
    ax2.set_xlabel(r"peak position $-$ its mean / $\sigma$")
    ax2.set_title("dominant mode's phase as a position", fontsize=9)
    ax2.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --- Sec. IV C (report time) -----------------------------------------------------------------
# (condition, variant) -> (collisions per grain per cycle, E_rot/E_trans) as printed in Sec. IV C
SEC4C_PAPER = {("a", "frictional"): (204, 0.029), ("b", "frictional"): (89, 0.044),
               ("a", "frictionless"): (99, None), ("b", "frictionless"): (44, None),
               ("a", "frictionless-e05"): (203, None), ("b", "frictionless-e05"): (100, None)}


def report_sec4c(digests: Dict[str, dict]) -> dict:
    """The runs next to the paper's numbers; which count the paper's are (the closer one); the
    factor by which friction raises the collision rate at equal e0."""
    res = {"runs": {}}
    for variant, dg in digests.items():
        p = SEC4C_PAPER.get(tuple(variant.split(":")), (None, None))
        res["runs"][variant] = {**dg["analysis"], "paper_collisions": p[0], "paper_ratio": p[1]}
    # Which definition is closer to the paper's numbers: mean |log(ours / paper)|.
    dev = {}
    for key in ("participations", "events"):
        d = [abs(math.log(r[key] / r["paper_collisions"])) for r in res["runs"].values()
             if r["paper_collisions"] and finite(r[key]) and r[key] > 0]
        dev[key] = float(np.mean(d)) if d else nan()
    res["log_dev"] = dev
    res["closer"] = (min(dev, key=lambda k: dev[k]) if all(finite(v) for v in dev.values())
                     else "")
    # Friction raises the collision rate at equal e0 (fact a).
    res["friction_factor"] = {}
    for cond in ("a", "b"):
        fr, fl = res["runs"].get(f"{cond}:frictional"), res["runs"].get(f"{cond}:frictionless")
        if fr and fl and fl["events"] > 0:
            res["friction_factor"][cond] = {
                "frictional": fr["events"], "frictionless": fl["events"],
                "factor": fr["events"] / fl["events"],
                "factor_err": fr["events"] / fl["events"] * math.hypot(
                    fr["events_err"] / fr["events"], fl["events_err"] / fl["events"])}
    return res


def plot_sec4c(res: dict, path: str) -> bool:
    rr = res.get("runs", {})
    if not rr:
        return False
    keys = sorted(rr, key=lambda k: (k.split(":")[0], ["frictional", "frictionless",
                                                         "frictionless-e05"].index(k.split(":")[1])))
    fig, ax = plt.subplots(figsize=(8.5, 4.2))
    x = np.arange(len(keys))
    w = 0.27
    ax.bar(x - w, [rr[k]["paper_collisions"] or 0 for k in keys], w, color="0.75", label="paper")
    ax.bar(x, [rr[k]["events"] for k in keys], w, yerr=[rr[k]["events_err"] for k in keys],
           color="k", label="ours: (pair + plate + wall)/N  (collision events per grain)")
    ax.bar(x + w, [rr[k]["participations"] for k in keys], w,
           yerr=[rr[k]["participations_err"] for k in keys], color="C0",
           label="ours: (2 pair + plate + wall)/N  (collisions a grain takes part in)")
    ax.set_xticks(x)
    ax.set_xticklabels([k.replace(":", "\n").replace("-e05", "\ne0=0.5") for k in keys], fontsize=8)
    ax.set_ylabel("collisions per grain per cycle")
    ax.set_title("Sec. IV C: (a) Gamma = 3.0, f* = 0.27; (b) Gamma = 3.0, f* = 0.44", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --- Fig. 5 (report time) --------------------------------------------------------------------
FIG5_PHASES = (0.05, 0.15, 0.23, 0.30, 0.40, 0.60, 0.80)


def report_fig5(digests: Dict[str, dict]) -> dict:
    return {"runs": {v: dg["analysis"] for v, dg in digests.items()}}


def plot_fig5(hydro: Dict[str, Dict[str, np.ndarray]], res: dict, path: str,
              path_rate: str) -> List[str]:
    """hydro: variant -> the arrays of its digest.h5 (hydro/z, ft, nu, T)."""
    written = []
    order = [v for v in ("frictionless", "frictional") if v in res.get("runs", {})]
    if not order:
        return written
    ncol = len(FIG5_PHASES)
    fig, axes = plt.subplots(len(order), ncol, figsize=(2.2 * ncol + 0.8, 2.7 * len(order) + 0.6),
                             squeeze=False, sharex=True)
    for row, variant in enumerate(order):
        r = res["runs"][variant]
        h = hydro.get(variant, {})
        if "hydro/nu" not in h:
            continue
        z, ft, nu, T = (h[f"hydro/{k}"].astype(float) for k in ("z", "ft", "nu", "T"))
        occ = np.flatnonzero(nu.max(axis=0) > 1e-3)
        zmax = float(z[occ[-1]] + 2) if len(occ) else float(z[-1])
        for col, ftw in enumerate(FIG5_PHASES):
            ax = axes[row, col]
            p = int(np.argmin(np.abs(((ft - ftw + 0.5) % 1) - 0.5)))
            ax.axvspan(0, r["A"] * (1 - math.cos(2 * math.pi * ft[p])), color="0.88", lw=0)
            ax.plot(z, nu[p], "-", color="k", lw=1.1)
            ax.set_ylim(0, 0.75)
            ax.set_xlim(0, zmax)
            t = ax.twinx()
            t.plot(z, np.where(nu[p] >= NU_T, 50 * T[p], np.nan), "--", color="C3", lw=1)
            t.set_ylim(0, max(1.0, r.get("T_max", 1.0)) * 1.05)
            t.tick_params(labelsize=6, colors="C3")
            ax.tick_params(labelsize=7)
            ax.set_title(f"({'a' if variant == 'frictionless' else 'b'}) ft = {ft[p]:.2f}",
                         fontsize=8)
            if col == 0:
                ax.set_ylabel(rf"{variant}: $\nu$", fontsize=8)
            if row == len(order) - 1:
                ax.set_xlabel(r"$z/\sigma$", fontsize=8)
    fig.suptitle(r"Fig. 5: volume fraction $\nu$ (solid) and $T_g$ in units of $g\sigma/50$ "
                 r"(dashed, red axis, where $\nu \geq$ " + f"{NU_T:g}) vs height above the plate's "
                 "lowest point; grey: below the plate", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    written.append(path)
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for variant, color in (("frictionless", "C0"), ("frictional", "k")):
        r = res["runs"].get(variant)
        if not r:
            continue
        ft = np.array(r["ft_bins"])
        o = np.argsort(ft)
        ax.plot(ft[o], np.array(r["rate"])[o], "o-", ms=3, color=color, lw=1, label=variant)
        if finite(r["impact_ft"]):
            ax.axvline(r["impact_ft"], color=color, ls="--", lw=0.8)
    ax.set_xlabel(r"$ft$ ($ft = 0$: plate at its lowest point)")
    ax.set_ylabel("plate collisions per grain per bin")
    ax.set_title("impact: where the plate collision rate rises after the flight (dashed: "
                 "half-maximum crossing)", fontsize=8.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path_rate, dpi=DPI)
    plt.close(fig)
    written.append(path_rate)
    return written


# --- Figs. 3 and 4 (report time) -------------------------------------------------------------
# Fig. 3's order: the local square order psi4 loc of the peaks (bond_order) between its two
# references, uncorrelated points (the Rayleigh mean of |the mean of 4 random unit phasors|,
# sqrt(pi/16) = 0.44) and a perfect lattice (1). A preparation is square-ordered at or above
# halfway between them; a continuation keeps its preparation's order while it stays above
# halfway between random and that preparation's own value at t = 0.
RANDOM_PSI4 = math.sqrt(math.pi / 16)
ORDERED_PSI4 = (1 + RANDOM_PSI4) / 2
FIG3_PREPARATION = {"walls-b": "walls-squares", "smoothwalls-b": "smoothwalls-squares"}  # else squares


def order_kept(prep: dict, cont: dict) -> dict:
    """A Fig. 3 continuation against its preparation (both pattern_summary results): ref = the
    preparation's mean psi4 loc over its last 5 frames (t = 0), late = the continuation's
    second-half mean, kept = (late - random) / (ref - random), and t_lost = the first frame below
    halfway, random + (ref - random) / 2, from which on most of the next 5 frames are below too."""
    y_p = np.asarray((prep.get("order") or {}).get("psi4_local", []), float)
    y_p = y_p[np.isfinite(y_p)][-5:]
    ref = float(np.mean(y_p)) if len(y_p) else nan()
    late = cont.get("psi4_local", nan())
    res = {"ref": ref, "late": late, "kept": nan(), "t_lost": nan(), "ordered": None}
    if not (finite(ref) and ref - RANDOM_PSI4 > 0.05 and finite(late)):
        return res  # no order to keep (or none measured)
    res["kept"] = (late - RANDOM_PSI4) / (ref - RANDOM_PSI4)
    res["ordered"] = bool(res["kept"] >= 0.5)
    o = cont.get("order") or {}
    y, t = np.asarray(o.get("psi4_local", []), float), o.get("t", [])
    below = y < RANDOM_PSI4 + 0.5 * (ref - RANDOM_PSI4)
    for j in range(len(y)):
        w = below[j:j + 5]
        if below[j] and len(w) >= 3 and np.mean(w) > 0.5:
            res["t_lost"] = float(t[j])
            break
    return res


def report_patterns(digests: Dict[str, dict]) -> dict:
    """Figs. 3 and 4: every case's pattern summary (the friction threshold and the comparisons
    are drawn from them in build_report)."""
    return {v: dg["analysis"] for v, dg in digests.items()}


def plot_order(digests: Dict[str, dict], path: str, title: str) -> bool:
    """The local square order (bond_order of the peaks, m = 4) of every case against time: the
    preparations (t < 0, time counted back from their end) and the continuations (t >= 0)."""
    series = [(v, dg["analysis"]["order"]) for v, dg in sorted(digests.items())
              if (dg.get("analysis") or {}).get("order", {}).get("psi4_local")]
    if not series:
        return False
    fig, ax = plt.subplots(figsize=(8.5, 4.4))
    for n, (v, o) in enumerate(series):
        t = np.asarray(o["t"], float)
        y = np.asarray(o["psi4_local"], float)
        prep = v.endswith("squares") or v.startswith("flat")
        if prep:  # t < 0: the preparation ends where the continuations begin
            t = t - (t[-1] + 2)
        ax.plot(t, y, "-" if not prep else "--", lw=1.2 if v in ("a", "b", "c", "squares") else 0.8,
                color=f"C{n % 10}", label=v)
    ax.axvline(0, color="0.5", lw=0.8, ls=":")
    ax.axhline(math.sqrt(math.pi / 16), color="0.6", lw=0.8, ls=":",
               label="random points (0.44)")
    ax.set_ylim(0, 1)
    ax.set_xlabel(r"$t\ /\ T$ (t = 0: the continuations start)")
    ax.set_ylabel(r"local square order $\langle|\psi_4|\rangle$ of the peaks")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncol=3, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


def snapshot_grid(rows: List[Tuple[str, dict, Dict[str, np.ndarray]]], path: str, title: str,
                  local_order: bool = False) -> bool:
    """rows: (label, digest, the arrays of its digest.h5): one row of panels per run, one panel
    per frame of its snapshots/*, titled with its time and its pattern label and global psi4, or
    (local_order) with the local square order of its peaks where the digest has it."""
    rows = [r for r in rows if "snapshots/column_density" in r[2]]
    if not rows:
        return False
    ncol = max(len(a["snapshots/t"]) for _, _, a in rows)
    fig, axes = plt.subplots(len(rows), ncol, figsize=(2.3 * ncol, 2.4 * len(rows) + 0.5),
                             squeeze=False)
    for i, (label, dg, a) in enumerate(rows):
        Lx, Ly = float(dg["Lx"]), float(dg["Ly"])
        n = len(a["snapshots/t"])
        order = (dg.get("analysis") or {}).get("order") or {}
        local = dict(zip(order.get("t", []), order.get("psi4_local", [])))
        for j in range(ncol):
            ax = axes[i, j]
            ax.set_xticks([])
            ax.set_yticks([])
            if j >= n:
                ax.set_visible(False)
                continue
            ax.imshow(a["snapshots/column_density"][j].astype(float), cmap="gray", origin="lower",
                      extent=[0, Lx, 0, Ly], interpolation="nearest")
            t = int(a["snapshots/t"][j])
            loc = local.get(t) if local_order else None
            if loc is not None and finite(loc):  # Fig. 3's measure (the label is the global one)
                ax.set_title(f"t = {t}T\n[local square order {loc:.2f}]", fontsize=7)
            else:
                lab = PATTERN_LABELS.get(int(a["snapshots/pattern"][j]), "?")
                ax.set_title(f"t = {t}T\n[{lab}, psi4 {float(a['snapshots/psi4'][j]):.2f}]",
                             fontsize=7)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
    fig.suptitle("\n".join(textwrap.wrap(title, 26 * ncol)), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --- all of it -------------------------------------------------------------------------------
def load_digests(runs: List[Run], results: str) -> Dict[str, dict]:
    """The digests of the runs that have one, their analyses with NaN where JSON has null."""
    out = {}
    for r in runs:
        dg = read_digest(results, r.name)
        if dg is None:
            continue
        if dg.get("analysis") is not None:
            dg["analysis"] = nan_for_null(dg["analysis"])
        out[r.name] = dg
    return out


def run_summary(dg: Optional[dict]) -> dict:
    """A digest's facts for the Runs table (results["info"])."""
    if not dg:
        return {}
    info = {k: dg.get(k) for k in ("N", "Lx", "Ly", "H", "cycles", "cycles_done", "wall_s")}
    info["collisions"] = dg["collisions"] if finite(dg.get("collisions")) else nan()
    info["version"] = f"{dg.get('oscillon_version', '?')} ({dg.get('git_commit', '?')})"
    return info


def analyse(runs: List[Run], digests: Dict[str, dict], results_dir: str,
            fig_dir: str) -> Tuple[dict, Dict[str, str]]:
    """The report's numbers and figures, from the digests alone."""
    results = {"info": {r.name: run_summary(digests.get(r.name)) for r in runs}}
    by_role: Dict[str, Dict[str, dict]] = {}
    for r in runs:
        dg = digests.get(r.name)
        if dg and dg.get("analysis_error"):
            results.setdefault("analysis_errors", {})[r.name] = dg["analysis_error"]
        if dg and dg.get("analysis") is not None:
            by_role.setdefault(r.role, {})[r.variant or r.name] = dg
    arrays = lambda dg: read_digest_arrays(results_dir, dg["name"])  # noqa: E731
    os.makedirs(fig_dir, exist_ok=True)
    figs: Dict[str, str] = {}

    def do_fig1(dg):
        results["fig1"] = report_fig1(dg)
        p = os.path.join(fig_dir, "fig1_amplitude_vs_gamma.png")
        if plot_fig1(results["fig1"], p):
            figs["fig1"] = p

    def do_fig2(dg):
        results["fig2"] = dict(dg["fig2"]["analysis"] or {})
        if results["fig2"]:
            results["fig2"]["local"] = fig2_local_wander(dg["fig2"], arrays(dg["fig2"]),
                                                         results["fig2"])
        p = os.path.join(fig_dir, "fig2_spacetime.png")
        if results["fig2"] and plot_fig2(dg["fig2"], arrays(dg["fig2"]), results["fig2"], p):
            figs["fig2"] = p

    def do_sec4c(dg):
        results["sec4c"] = report_sec4c(dg)
        p = os.path.join(fig_dir, "sec4c_collisions.png")
        if plot_sec4c(results["sec4c"], p):
            figs["sec4c"] = p

    def do_fig5(dg):
        results["fig5"] = report_fig5(dg)
        w = plot_fig5({v: arrays(d) for v, d in dg.items()}, results["fig5"],
                      os.path.join(fig_dir, "fig5_hydro.png"),
                      os.path.join(fig_dir, "fig5_impact_rate.png"))
        for p in w:
            figs["fig5" if p.endswith("hydro.png") else "fig5_rate"] = p

    def grid(dg, key, file, title, cases):
        rows = [(label, dg[v], arrays(dg[v])) for v, label in cases if v in dg]
        p = os.path.join(fig_dir, file)
        if snapshot_grid(rows, p, title, local_order=key.startswith("fig3")):
            figs[key] = p

    def box(key, dg):  # the system of a figure's runs, for its heading
        sizes = sorted({(d["N"], d["Lx"], d["Ly"]) for d in dg.values() if d.get("N")})
        results.setdefault("boxes", {})[key] = "; ".join(
            f"{n:,} grains in {lx:g}σ × {ly:g}σ" for n, lx, ly in sizes)

    def do_fig3(dg):
        results["fig3"] = report_patterns(dg)
        box("fig3", dg)
        grid(dg, "fig3", "fig3_column_density.png", "Fig. 3: column density (white = more grains); "
             "t = 0: (b) mu_w = 0, (c) mu_w = 0 and e0_w = 0.5, (a) unchanged",
             (("squares", "t < 0: squares"), ("a", "(a)"), ("b", "(b)"), ("c", "(c)")))
        grid(dg, "fig3_threshold", "fig3_threshold.png", "Fig. 3 text: the plate's friction mu_w "
             "lowered at t = 0 (e0_w = 0.7; last row mu_w = 0, e0_w = 0.1)",
             [(f"mu{mu}", f"mu_w = {mu}") for mu in FIG3_MU_W] + [("e0w0.1", "e0_w = 0.1")])
        grid(dg, "fig3_sidewalls", "fig3_sidewalls.png", "Fig. 3 text: rigid sidewalls, squares "
             "grown (t < 0), then mu_w = 0 at t = 0",
             (("walls-squares", "frictional walls\nt < 0"), ("walls-b", "frictional walls\nmu_w = 0"),
              ("smoothwalls-squares", "frictionless walls\nt < 0"),
              ("smoothwalls-b", "frictionless walls\nmu_w = 0")))
        p = os.path.join(fig_dir, "fig3_order.png")
        if plot_order(dg, p, "Fig. 3: local square order of the pattern's peaks (1: every peak "
                      "has four neighbours at right angles)"):
            figs["fig3_order"] = p

    def do_fig4(dg):
        results["fig4"] = report_patterns(dg)
        box("fig4", dg)
        grid(dg, "fig4", "fig4_column_density.png",
             "Fig. 4: frictionless grains, column density after the switch at t = 0",
             [(v, f"({v})") for v in "abc"])
        grid(dg, "fig4_e03", "fig4_e03.png", "Fig. 4 with e0 = 0.3 for grains and plate, after "
             "the switch at t = 0", [(f"{v}-e03", f"({v}) e0 = 0.3") for v in "abc"])

    for name, fn in (("fig1", do_fig1), ("fig2", do_fig2), ("sec4c", do_sec4c), ("fig5", do_fig5),
                     ("fig3", do_fig3), ("fig4", do_fig4)):
        if name not in by_role:
            continue
        try:
            fn(by_role[name])
        except Exception as exc:  # one analysis failing must not lose the report
            traceback.print_exc()
            log(f"note   analysis of {name} failed: {exc}")
            results.setdefault("analysis_errors", {})[name] = str(exc)
    return results, figs


# =============================================================================================
# The report
# =============================================================================================
def fmt(x, nd=3, err=None) -> str:
    if not finite(x):
        return "—"
    if abs(x) < 1e-12:
        return "0"
    s = f"{x:.{nd}g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"
    if finite(err):
        s += f" ± {err:.{max(1, nd - 1)}g}"
    return s


def fnum(x, digits=2) -> str:
    return f"{x:.{digits}f}" if finite(x) else "—"


def fbox(x) -> str:  # a box side: 200, 10.05
    return f"{x:.6g}" if finite(x) else "—"


class Report:
    def __init__(self):
        self.lines: List[str] = []
        self.comparisons: List[dict] = []
        self.disagree: List[str] = []

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def compare(self, what: str, paper: str, ours: str, agree: Optional[bool], note: str = "",
                tol: str = "") -> None:
        self.comparisons.append({"what": what, "paper": paper, "ours": ours, "agree": agree,
                                 "note": note, "tol": tol})
        if agree is False:
            self.disagree.append(f"{what}: paper {paper}, ours {ours}" + (f" — {note}" if note else ""))


def within(ours: float, paper: float, rel: float, err: float = 0.0) -> Optional[bool]:
    if not finite(ours) or not finite(paper):
        return None
    return abs(ours - paper) <= rel * abs(paper) + (2 * err if finite(err) else 0.0)


def pipeline_wall_text(pipe: "Pipeline", wall: float) -> str:
    """This invocation's wall time, and that of the invocations that ran oscillon processes."""
    hist = [h for h in pipe.timings.get("_pipeline", []) if h.get("processes")]
    this = f"Wall time of this invocation of the pipeline: {wall:.0f} s ({wall / 60:.1f} min)"
    if pipe.started:
        return this + (f", which started {pipe.started} oscillon processes (runs finished in an "
                       "earlier invocation are skipped and not counted).")
    if hist:
        h = hist[-1]
        return (this + f", starting no run (all were there). The last invocation that ran "
                f"oscillon ({h['ended']}, {h['processes']} processes) took {h['wall_s']:.0f} s "
                f"({h['wall_s'] / 60:.1f} min); all invocations together "
                f"{sum(x['wall_s'] for x in hist):.0f} s.")
    return this + "."


def fig3_order_section(f: Dict[str, dict], paper_text: Dict[str, str], R: "Report") -> List[str]:
    """Fig. 3's verdicts from the local square order (order_kept): the table, the comparisons
    with the paper (squares at t = 0; kept in (a), lost in (b), (c), e0_w = 0.1 and with
    sidewalls; lost within ~20 cycles in (b), (c)) and the friction threshold of the mu_w scan."""
    sec = ["", f"Local square order (ψ4 loc; random points {RANDOM_PSI4:.2f}, a perfect lattice 1). "
           f"A preparation is square-ordered at ψ4 loc ≥ {ORDERED_PSI4:.2f} (halfway); a "
           "continuation keeps the order when kept = (late − 0.44)/(t = 0 − 0.44) ≥ 0.5, and "
           "loses it at the first frame below halfway from which on most of the next 5 are below too.", "",
           "| case | paper | ψ4 loc at t = 0 (its preparation's last 5 frames) | ψ4 loc, 2nd half | "
           "kept | order lost at | verdict |", "|---|---|---|---|---|---|---|"]
    verdict = {}
    for prep in ("squares", "walls-squares", "smoothwalls-squares"):
        p = f.get(prep)
        if not p:
            continue
        ref = order_kept(p, p)["ref"]
        ok = finite(ref) and ref >= ORDERED_PSI4
        sec.append(f"| {prep} | stable squares | {fnum(ref)} | {fnum(p.get('psi4_local', nan()))} | — | — | "
                   f"{'square-ordered' if ok else 'not square-ordered'} |")
        R.compare(f"fig3 ({prep}): local square order at t = 0", "stable squares", fnum(ref),
                  ok if finite(ref) else None, tol=f"ordered: ≥ {ORDERED_PSI4:.2f}")
    for v in sorted(f):
        if v.endswith("squares") or not f[v]:
            continue
        prep = f.get(FIG3_PREPARATION.get(v, "squares"))
        k = order_kept(prep or {}, f[v])
        verdict[v] = k["ordered"]
        word = {True: "ordered", False: "disordered", None: "n/a"}[k["ordered"]]
        sec.append(f"| {v} | {paper_text.get(v, '')} | {fnum(k['ref'])} | {fnum(k['late'])} | "
                   f"{fnum(k['kept'])} | {fnum(k['t_lost'], 0) + 'T' if finite(k['t_lost']) else '—'} | {word} |")
        expect = {"a": True, "b": False, "c": False, "e0w0.1": False, "walls-b": False,
                  "smoothwalls-b": False}.get(v)
        if expect is not None:
            R.compare(f"fig3 ({v}): the local square order is kept", paper_text.get(v, ""), word,
                      None if k["ordered"] is None else k["ordered"] == expect, tol="kept ≥ 0.5")
        if v in ("b", "c"):
            R.compare(f"fig3 ({v}): cycles until the square order is lost", "≈ 20",
                      fnum(k["t_lost"], 0), within(k["t_lost"], 20, 0.5), tol="50%",
                      note="first frame below halfway with most of the next 5 below too")
    # The friction threshold: the least mu_w (of 0 = case b, the scan, 0.5 = case a) whose
    # square order is kept.
    scan = [(0.0, "b")] + [(mu, f"mu{mu}") for mu in FIG3_MU_W] + [(0.5, "a")]
    if all(verdict.get(v) is not None for _, v in scan):
        stable = [mu for mu, v in scan if verdict[v]]
        least = min(stable) if stable else nan()
        sec += ["", "Friction threshold: the square order is kept at μw = " +
                (", ".join(f"{mu:g}" for mu in stable) or "none") + " of " +
                ", ".join(f"{mu:g}" for mu, _ in scan) + "."]
        R.compare("Fig. 3: least μw at which the squares stay ordered", "> 0.3 (0.4 of this scan)",
                  fnum(least, 1), finite(least) and 0.3 < least <= 0.4,
                  note="scan 0, 0.1, 0.2, 0.3, 0.4, 0.5 from the same square pattern")
    return sec


def build_report(mode: str, pipe: Pipeline, runs: List[Run], results: dict, figs: Dict[str, str],
                 report_path: str, pipeline_wall: float, facts: List[dict]) -> str:
    R = Report()
    rel = lambda p: os.path.relpath(p, os.path.dirname(report_path))
    title = ("Reproduction of every figure and number of " + PAPER) if mode == "full" else \
        ("Quick reproduction (reduced sizes and durations) of " + PAPER)
    versions = sorted({i["version"] for i in results["info"].values() if i})
    R.add(f"# {title}", "",
          f"Generated by `python/paper.py {mode}` on "
          f"{datetime.datetime.now().strftime('%Y-%m-%d %H:%M')} with oscillon "
          f"{', '.join(versions) or '?'}; {os.cpu_count()} CPU cores, at most {pipe.jobs} runs at a "
          f"time. {pipeline_wall_text(pipe, pipeline_wall)} The paper: `/work/shared/paper/` "
          f"(Moon, Swift & Swinney 2004). Units: σ = m = g = 1.", "")
    if mode == "quick":
        R.add("**Quick mode.** Every system is reduced — boxes of 60σ × 10σ instead of 200σ × 10σ "
              "(Figs. 1, 2) and 20σ × 20σ instead of 100σ × 100σ (Sec. IV C), each with the "
              "paper's layer depth; Fig. 5 in the paper's box, with 20 instead of 100 measured "
              "cycles; Γ steps of 0.3 instead of "
              "0.1 over 3.3 → 2.4 → 3.3 (frictional) and 2.7 → 1.8 → 2.7 (frictionless) instead of "
              "3.5 → 2.1 → 3.5 and 2.8 → 1.5 → 2.8; 20 instead of 60 cycles per Γ, averages over 5 "
              "instead of 10 strobed frames; 10–40 measured cycles — with the paper's material "
              "and drive parameters. The numbers in the tables are therefore indicative, not "
              "asserted; what the quick mode asserts are the facts at the end (checked by "
              "`tests/e2e/test_paper_quick.sh`). Figs. 3 and 4 (181,390 and 65,500 grains) are "
              "part of `make paper` only.", "",
              "Why the quick ramps stop above the paper's lowest Γ: at Γ ≤ 2.2 (frictional) and "
              "Γ = 1.5 (frictionless) the quasi-2D layer crystallises, and in the paper's "
              "Ly = 10σ (a whole number of diameters) close-packed rows of 10 grains close on "
              "themselves around the periodic side: rigid rings, which hard spheres cannot hold "
              "without infinitely many collisions, whatever the restitution. oscillon then stops "
              "with its pile-up error naming the rings (a box of Ly = 10.05σ removes them; the "
              "run files keep the paper's 10σ). Seen while sizing this mode (frictional 60σ box "
              "at Γ = 2.1, frictionless at Γ = 1.5 with 2 of 3 seeds). `make paper` keeps the "
              "paper's ranges and box and reports such a failure if it happens.", "")
    states = {r.name: pipe.outcome.get(r.name, "not started") for r in runs}
    bad = [n for n, s in states.items() if s != "finished"]
    if bad:
        R.add("**Not every run finished**: " + ", ".join(f"`{n}` ({states[n]}"
                                                        + (f": {pipe.messages[n]}" if pipe.messages.get(n) else "") + ")"
                                                        for n in bad)
              + ". Their partial results (if any) are analysed below and marked.", "")

    # ---------------- Fig. 1
    f1 = results.get("fig1")
    sec: List[str] = []
    if f1 and f1["branches"]:
        sec += ["## Fig. 1 — pattern amplitude vs Γ, onset Γ_c, hysteresis", ""]
        if "fig1" in figs:
            sec += [f"![Fig. 1]({rel(figs['fig1'])})", ""]
        sec += [f"Amplitude of the most intense Fourier mode of the envelope (height where ν drops "
                f"to 0.2, strobed at the plate's mid-position moving up, every second cycle: "
                f"`strobe/amplitude`), mean ± sample std over the last {f1['n_frames']} f/2 frames "
                f"of every Γ (the first cycles of each Γ are the wait for saturation).", "",
                f"Rule for Γ_c: {RULE_GAMMA_C}.", ""]
        for variant, b in sorted(f1["branches"].items()):
            sec += [f"**{variant}** (a_flat = {fnum(b['a_flat'])}σ, threshold "
                    f"{fnum(b['threshold'])}σ): Γ_c = {fnum(b['Gamma_c'])} ± {fnum(b['Gamma_c_err'], 2)}"
                    f" (interp {fnum(b['Gamma_c_interp'])}){'; ' + b['bound'] if b['bound'] else ''}; "
                    f"Γ_d = {fnum(b['Gamma_d'])}; hysteresis width {fnum(b['hysteresis'])} ± "
                    f"{fnum(b['hysteresis_err'])}; mean relative std of the amplitude above onset "
                    f"{fnum(b.get('rel_fluct', nan()))}, mean std of the wavelength "
                    f"{fnum(b.get('lam_fluct', nan()))}σ.", "",
                    "| Γ | branch | frames | amplitude / σ | wavelength / σ |", "|---|---|---|---|---|"]
            for r in b["rows"]:
                sec.append(f"| {r['Gamma']:g} | {'up' if r['dir'] > 0 else 'down'} | {r['frames']}"
                           f"{'' if r['complete'] else ' (incomplete)'} | {r['amp']:.2f} ± "
                           f"{r['amp_std']:.2f} | {r['lam']:.1f} ± {r['lam_std']:.1f} |")
            sec.append("")
        fr, fl = f1["branches"].get("frictional"), f1["branches"].get("frictionless")
        for b, label, pv, ptxt in ((fr, "with friction", 2.5, "≈ 2.5"),
                                   (fl, "without friction", 1.75, "≈ 1.75 (30% below 2.5)")):
            if not b:
                continue
            if finite(b["Gamma_c"]):
                R.compare(f"Γ_c {label}", ptxt, f"{fnum(b['Gamma_c'])} ± {fnum(b['Gamma_c_err'])}"
                          f" (interp {fnum(b['Gamma_c_interp'])})",
                          within(b["Gamma_c"], pv, 0.1, b["Gamma_c_err"]), tol="10% + 2×unc",
                          note=b["bound"])
            elif finite(b["Gamma_d"]):
                R.compare(f"Γ_c {label}", ptxt, f"no increasing branch; Γ_d = {fnum(b['Gamma_d'])} "
                          f"(decreasing branch: the lowest Γ with a pattern)",
                          within(b["Gamma_d"], pv, 0.1, b["step"]), tol="10% + 2×step",
                          note="estimated from the decreasing branch only")
            else:
                R.compare(f"Γ_c {label}", ptxt, "not measured", None,
                          note="no Γ with and without a pattern in the run")
        lam = {v: pattern_wavelength([(r["lam"], r["amp"] > b["threshold"]) for r in b["rows"]])
               for v, b in (("frictional", fr), ("frictionless", fl)) if b}

        def lam_text(w):
            return (f"{w['median']:.1f}σ (median of {w['n']} patterned stages, range "
                    f"{w['low']:.1f}–{w['high']:.1f}σ" +
                    (f", and {w['n_long']} dominated by a mode ≥ 1.5 λ in some frames)" if w["n_long"]
                     else ")"))
        if lam.get("frictional"):
            other = (f"; frictionless: {lam_text(lam['frictionless'])}, which the paper does not give"
                     if lam.get("frictionless") else "")
            R.compare("wavelength of the pattern at f* = 0.3 (frictional)", "≈ 20σ",
                      lam_text(lam["frictional"]) + other,
                      within(lam["frictional"]["median"], 20.0, 0.15), tol="15%",
                      note="discrete: L_x/m in the quasi-2D box; a stage's λ is the mean of its "
                           "frames' dominant modes")
        if finite(f1["ratio"]):
            R.compare("Γ_c(frictionless) / Γ_c(frictional)", "≈ 0.7", fmt(f1["ratio"], 3, f1["ratio_err"]),
                      within(f1["ratio"], 0.7, 0.07, f1["ratio_err"]), tol="0.05 + 2×unc")
        if fr and fl and finite(fr["Gamma_c_interp"]) and finite(fl["Gamma_c_interp"]):
            ri = fl["Gamma_c_interp"] / fr["Gamma_c_interp"]
            R.compare("Γ_c ratio from the interpolated crossings", "≈ 0.7", fmt(ri, 3),
                      within(ri, 0.7, 0.07), tol="0.05")
        for variant, b in sorted(f1["branches"].items()):
            if finite(b["hysteresis"]):
                h = b["hysteresis"]
                R.compare(f"hysteresis width Γ_c − Γ_d ({variant})", "weakly hysteretic (small, > 0)",
                          f"{fnum(h)} ± {fnum(b['hysteresis_err'])}",
                          None if abs(h) < 1e-9 else h > 0,
                          note="not resolved at this Γ step" if abs(h) < 1e-9 else "")
        if f1["amp_ratio"]:
            txt = ", ".join(f"ε = {k}: {v['ratio']:.2f}" for k, v in f1["amp_ratio"].items())
            vals = [v["ratio"] for v in f1["amp_ratio"].values()]
            R.compare("amplitude frictionless / frictional at equal (Γ−Γ_c)/Γ_c", "≈ 2",
                      txt, bool(np.all(np.array(vals) > 1.5)) if vals else None,
                      note="interpolated on the increasing branches", tol="> 1.5")
        if fr and fl and finite(fr.get("rel_fluct", nan())) and finite(fl.get("rel_fluct", nan())):
            R.compare("amplitude fluctuates more without friction", "yes",
                      f"relative std {fl['rel_fluct']:.2f} (frictionless) vs {fr['rel_fluct']:.2f}",
                      fl["rel_fluct"] > fr["rel_fluct"])
    # ---------------- Fig. 2
    f2 = results.get("fig2")
    if f2:
        b, a = f2.get("before") or {}, f2.get("after") or {}
        sec += ["## Fig. 2 — space-time diagram, friction removed at t = 0", ""]
        if "fig2" in figs:
            sec += [f"![Fig. 2]({rel(figs['fig2'])})", ""]
        sec += ["Peak wander: in every f/2-strobed frame the dominant Fourier mode m of the "
                "y-averaged column density (`strobe/profile`) gives a phase φ, i.e. a peak position "
                "x = −φ/k (k = 2πm/L_x); the rms of its change between consecutive frames is the "
                "wander per frame (uncertainty rms/√(2n)); also the rms deviation of the "
                "accumulated position from its mean. Before: the second half of the frictional "
                f"stage (cycles {f2['cycles_before']}); after: the frictionless stage without its "
                f"first frame (cycles {f2['cycles_after']}), relative to the switch at cycle "
                f"{f2['switch_cycle']}. Without friction nothing exerts a horizontal force on the "
                "layer (periodic box, frictionless plate), so the total horizontal momentum it has "
                "at the switch is conserved and the whole layer, pattern included, translates at "
                "constant speed (checked in a quick run: mean v_x = −0.0345√(gσ) from the switch on, "
                "exactly the −0.46σ per frame of the measured mean step); the sd of the steps is "
                "the wander with that drift removed. Both are the whole pattern's motion; the "
                "paper's statement (the peaks fluctuate around their average locations) is "
                "judged on the peaks' own displacements, below the table.", "",
                "| | frames | mode m (λ/σ) | rms step / σ per frame | mean step (drift) / σ | sd of the steps (drift removed) / σ | rms deviation of the position / σ | envelope amplitude / σ |",
                "|---|---|---|---|---|---|---|---|"]
        for key, w in (("before (frictional)", b), ("after (frictionless, e0 = 0.5)", a)):
            if w:
                sec.append(f"| {key} | {w['steps'] + 1} | {w['m']} ({w['wavelength']:.1f}) | "
                           f"{w['rms_step']:.3f} ± {w['rms_step_err']:.3f} | {w['mean_step']:+.3f} | "
                           f"{w['sd_step']:.3f} ± {w['sd_step_err']:.3f} | {w['rms_dev']:.2f} | {w.get('env_amp', nan()):.2f} ± {w.get('env_amp_std', nan()):.2f} |")
        sec.append("")
        loc = f2.get("local") or {}
        if loc.get("before") and loc.get("after"):
            lb, la = loc["before"], loc["after"]
            sec += [f"Peaks about their own average locations (`local_wander`): each frame's "
                    f"profile is demodulated about mode m (modes m/2 to 3m/2, a resolution of about "
                    f"two wavelengths); the phase of the local amplitude less the frame's mean phase "
                    f"(the whole pattern's translation) is a local displacement of the peaks, taken "
                    f"in the frame that moves with the pattern; its rms about its mean at each "
                    f"place, over windows of {lb['window']} f/2 frames ({2 * lb['window']} T). "
                    f"Before: {', '.join(f'{v:.3f}' for v in lb['rms'])}σ; after: "
                    f"{', '.join(f'{v:.3f}' for v in la['rms'])}σ (mean {la['mean']:.3f}σ, sd "
                    f"{la['sd']:.3f}σ among windows).", ""]
        if finite(loc.get("ratio")):
            R.compare("peaks fluctuate about their average locations: after / before friction "
                      "removal", "> 1 (more without friction)",
                      f"{fmt(loc['ratio'], 3, loc['ratio_err'])} ({la['mean']:.3f}σ vs "
                      f"{lb['mean']:.3f}σ per {2 * lb['window']} T, in the frame moving with the "
                      f"pattern)",
                      True if loc["ratio"] - loc["ratio_err"] > 1 else
                      False if loc["ratio"] + loc["ratio_err"] < 1 else None,
                      tol="beyond 1 standard error",
                      note=f"{abs(loc['ratio'] - 1) / loc['ratio_err']:.1f} standard errors from 1; "
                           "uncertainty: the sd among the windows after the switch, for every "
                           "window; the whole pattern's steady translation removed")
        if finite(f2.get("ratio")):
            sd_ratio = a["sd_step"] / b["sd_step"] if b.get("sd_step", 0) > 0 else nan()
            drift = abs(a["mean_step"]) > 0.5 * a["rms_step"]
            R.compare("whole-pattern step per f/2 frame: after / before friction removal",
                      "(not stated)",
                      f"rms step {fmt(f2['ratio'], 3, f2['ratio_err'])} ({fmt(a['rms_step'], 3)}σ vs "
                      f"{fmt(b['rms_step'], 3)}σ); drift removed (sd of the steps): "
                      f"{fmt(sd_ratio, 3)} ({fmt(a['sd_step'], 3)}σ vs {fmt(b['sd_step'], 3)}σ)",
                      None,
                      note=("the phase of the mode over the whole box: the pattern's translation, "
                            "not its peaks' fluctuation; the frictionless layer drifts steadily "
                            f"(mean step {a['mean_step']:+.2f}σ per frame: its conserved "
                            "horizontal momentum)") if drift
                      else "the phase of the mode over the whole box: the pattern's translation")
        if b.get("env_amp") and a.get("env_amp"):
            ra = a["env_amp"] / b["env_amp"]
            R.compare("amplitude and wavelength kept nearly the same after the switch",
                      "nearly the same", f"amplitude ×{ra:.2f}, wavelength {b['env_lam']:.1f}σ → "
                      f"{a['env_lam']:.1f}σ", abs(ra - 1) < 0.25 and abs(a["env_lam"] / b["env_lam"] - 1) < 0.15,
                      tol="amplitude ±25%, λ ±15%")
    # ---------------- Sec. IV C
    s4 = results.get("sec4c")
    if s4 and s4["runs"]:
        sec += ["## Sec. IV C — collisions per grain per cycle, E_rot/E_trans", ""]
        if "sec4c" in figs:
            sec += [f"![Sec. IV C]({rel(figs['sec4c'])})", ""]
        sec += ["Two counts per cycle of the \"measure\" stage (mean ± standard error over its "
                "cycles): `timeseries/collisions_per_grain` = (2 pair + plate + wall)/N, the "
                "number of collisions a grain takes part in (every grain–grain collision counts "
                "for both grains), and (pair + plate + wall)/N, collision events per grain. "
                "E_rot/E_trans is `timeseries/rot_trans_ratio` (ratio of the sums over 20 samples "
                "per cycle).", "",
                "| condition | grains | cycles | paper | (2 pair + plate + wall)/N | (pair + plate + wall)/N | plate/N | E_rot/E_trans (paper) |",
                "|---|---|---|---|---|---|---|---|"]
        for k in sorted(s4["runs"]):
            r = s4["runs"][k]
            sec.append(f"| {r['condition']} | {r['variant']} | {r['cycles']} | {r['paper_collisions']} | "
                       f"{fmt(r['participations'], 4, r['participations_err'])} | "
                       f"{fmt(r['events'], 4, r['events_err'])} | {r['plate_per_grain']:.1f} | "
                       f"{fmt(r['ratio'], 3, r['ratio_err'])} ({r['paper_ratio'] if r['paper_ratio'] else '—'}) |")
        dv = s4["log_dev"]
        closer = {"events": "(pair + plate + wall)/N, collision events per grain",
                  "participations": "(2 pair + plate + wall)/N, collisions a grain takes part in"}
        sec += ["", f"Mean |ln(ours/paper)| over the rows: {fnum(dv.get('participations'))} for "
                f"(2 pair + plate + wall)/N, {fnum(dv.get('events'))} for (pair + plate + wall)/N. "
                + (f"The paper's numbers are most likely **{closer[s4['closer']]}**." if s4["closer"] else ""), ""]
        for k in sorted(s4["runs"]):
            r = s4["runs"][k]
            if r["paper_collisions"]:
                R.compare(f"collisions per grain per cycle, {r['condition']}, {r['variant']}",
                          f"{r['paper_collisions']}",
                          f"{fmt(r['events'], 3, r['events_err'])} events, "
                          f"{fmt(r['participations'], 3, r['participations_err'])} participations",
                          within(r["events"], r["paper_collisions"], 0.15, r["events_err"]),
                          note="compared as events per grain", tol="15% + 2×unc")
            if r["paper_ratio"]:
                R.compare(f"E_rot/E_trans, {r['condition']}, {r['variant']}", f"{r['paper_ratio']}",
                          fmt(r["ratio"], 3, r["ratio_err"]),
                          within(r["ratio"], r["paper_ratio"], 0.2, r["ratio_err"]), tol="20% + 2×unc")
        rr = [r["ratio"] for r in s4["runs"].values() if r["variant"] == "frictional" and r["ratio"] > 0]
        if rr:
            R.compare("E_trans/E_rot of frictional grains (Sec. V)", "≈ 30 (\"typically 30 times smaller\")",
                      ", ".join(f"{1 / x:.0f}" for x in rr), all(abs(1 / x / 30 - 1) <= 0.3 for x in rr),
                      tol="30%")
        for cond, ff in sorted(s4["friction_factor"].items()):
            pf = {"a": 204 / 99, "b": 89 / 44}[cond]
            R.compare(f"friction raises the collision rate ({cond}): frictional/frictionless at e0 = 0.7",
                      f"{pf:.2f} (\"nearly doubles\")", fmt(ff["factor"], 3, ff["factor_err"]),
                      within(ff["factor"], pf, 0.15, ff["factor_err"]), tol="15% + 2×unc")
    # ---------------- Fig. 5
    f5 = results.get("fig5")
    if f5 and f5["runs"]:
        sec += ["## Fig. 5 — shock wave: ν(z), T_g(z), impact phase", ""]
        for key in ("fig5", "fig5_rate"):
            if key in figs:
                sec += [f"![{key}]({rel(figs[key])})", ""]
        sec += ["`hydro/measure` (paper convention ft = 0 at the plate's lowest point). The impact "
                "phase is the rule of `oscillon analyze` (`analysis::impact_phase_from_rate`) on "
                "the mean over the measured cycles of `timeseries/plate_collisions_by_phase` "
                "(bins are fractions of the cycle from phase 0, converted to ft = (x + 1/4) mod 1): "
                "the upward crossing of half the maximum rate after the flight, interpolated; "
                "\"10%\" is the same at a tenth of the maximum (where the rise begins). "
                "Uncertainty: the standard error of the per-cycle values (bin width 1/"
                f"{round(1 / next(iter(f5['runs'].values()))['bin_width'])}).", "",
                "| grains | cycles | impact ft (½ max) | impact ft (10%) | per-cycle sd | mean max_z ν | thickness / σ | max T_g / (gσ/50) where ν ≥ 0.02 | collisions per grain (2p+w+s)/N, (p+w+s)/N |",
                "|---|---|---|---|---|---|---|---|---|"]
        for v in ("frictionless", "frictional"):
            r = f5["runs"].get(v)
            if r:
                sec.append(f"| {v} | {r['cycles']} | {fmt(r['impact_ft'], 3, r['impact_sem'])} | {fmt(r['impact_ft10'], 3)} | "
                           f"{fmt(r['impact_sd'], 2)} | {fmt(r.get('nu_max', nan()), 3)} | "
                           f"{fmt(r.get('thickness', nan()), 3)} | {fmt(r.get('T_max', nan()), 3)} | "
                           f"{r['collisions_per_grain']:.0f}, {r['events_per_grain']:.0f} |")
        sec.append("")
        for v, pv in (("frictionless", 0.15), ("frictional", 0.23)):
            r = f5["runs"].get(v)
            if r:
                err = math.hypot(r["impact_sem"] if finite(r["impact_sem"]) else 0, r["bin_width"] / 2)
                R.compare(f"impact phase ft, {v}", f"≈ {pv}", fmt(r["impact_ft"], 3, err)
                          + f" (10%: {fmt(r['impact_ft10'], 3)})",
                          within(r["impact_ft"], pv, 0, 0.02 / 2 + err), tol="0.02 + 2×unc")
        fr, fl = f5["runs"].get("frictional"), f5["runs"].get("frictionless")
        if fr and fl:
            R.compare("frictional layer strikes the plate later", "yes (0.23 vs 0.15)",
                      f"{fmt(fr['impact_ft'], 3)} vs {fmt(fl['impact_ft'], 3)}",
                      fr["impact_ft"] > fl["impact_ft"] if finite(fr["impact_ft"]) and finite(fl["impact_ft"]) else None)
            R.compare("frictional layer undergoes more collisions", "yes",
                      f"{fr['events_per_grain']:.0f} vs {fl['events_per_grain']:.0f} events per grain per cycle",
                      fr["events_per_grain"] > fl["events_per_grain"])
            if "nu_max" in fr and "nu_max" in fl:
                R.compare("frictional layer more compact", "yes",
                          f"mean max ν {fr['nu_max']:.3f} vs {fl['nu_max']:.3f}; thickness "
                          f"{fr['thickness']:.2f}σ vs {fl['thickness']:.2f}σ",
                          fr["nu_max"] > fl["nu_max"] and fr["thickness"] < fl["thickness"])
    # ---------------- Figs. 3, 4
    for key, label, paper_text in (
            ("fig3", "Fig. 3 — square pattern, plate friction removed",
             {"a": "squares persist", "b": "disordered within ~20 cycles", "c": "disordered",
              **{f"mu{mu}": "squares" if mu > 0.3 else "disordered" for mu in FIG3_MU_W},
              "e0w0.1": "disordered", "walls-b": "disordered", "smoothwalls-b": "disordered"}),
            ("fig4", "Fig. 4 — frictionless grains, switched from a flat layer",
             {"a": "unstable stripelike structure", "b": "stripes, oscillating (period ≈ 40T)",
              "c": "irregularly moving peaks, sometimes stripelike or cellular",
              "flat-e03": "flat (Γ = 2: the start of the e0 = 0.3 runs)",
              "a-e03": "no stable pattern", "b-e03": "no stable pattern",
              "c-e03": "no stable pattern"})):
        f = results.get(key)
        if not f:
            continue
        boxes = results.get("boxes", {}).get(key)
        sec += [f"## {label}" + (f" ({boxes})" if boxes else ""), ""]
        if key in figs:
            sec += [f"![{key}]({rel(figs[key])})", ""]
        for extra in ("threshold", "sidewalls", "e03", "order"):
            if f"{key}_{extra}" in figs:
                sec += [f"![{key} {extra}]({rel(figs[f'{key}_{extra}'])})", ""]
        sec += ["Pattern labels of the f/2-strobed column density (`strobe/pattern`; counts over "
                "the stage after t = 0, and over its second half), mean ψ2, ψ4, ψ6 and contrast "
                "over the second half. ψ2, ψ4, ψ6 are global: the angular order of the power "
                "spectrum's ring, which a pattern broken into domains of several orientations "
                "loses. ψ4 loc and ψ6 loc are local: the mean over the pattern's peaks (maxima "
                "of the column density smoothed over λ/8, over a disc of radius λ/3, more than "
                "half a standard deviation above the mean) of |Σ exp(imθ)|/m over each peak's "
                "m nearest neighbours (m = 4, 6), 1 for a perfect square (triangular) lattice "
                "whatever its orientation, 0.44 (0.36) for random points; second-half means.", "",
                "| case | paper | labels (all) | labels (2nd half) | ψ2 | ψ4 | ψ6 | ψ4 loc | ψ6 loc | contrast | λ / σ |",
                "|---|---|---|---|---|---|---|---|---|---|---|"]
        for v in sorted(f):
            p = f[v]
            if not p:
                continue
            lab = lambda c: ", ".join(f"{k} {n}" for k, n in sorted(c.items(), key=lambda kv: -kv[1]))
            sec.append(f"| {v} | {paper_text.get(v, 'stable squares (t < 0)')} | {lab(p['labels'])} | "
                       f"{lab(p['labels_late'])} | {p['psi2']:.2f} | {p['psi4']:.2f} | {p['psi6']:.2f} | "
                       f"{fnum(p.get('psi4_local', nan()))} | {fnum(p.get('psi6_local', nan()))} | "
                       f"{p['contrast']:.1f} | {p['pattern_wavelength']:.1f} |")
            expect = {"fig4": {"a": "stripes", "b": "stripes"}}.get(key, {}).get(v)
            if expect:
                R.compare(f"{key} ({v}): majority pattern label in the second half",
                          paper_text.get(v, "squares"), p["majority_late"], p["majority_late"] == expect)
        if key == "fig3":
            sec += fig3_order_section(f, paper_text, R)
        osc = (f.get("b") or {}).get("oscillation")
        if osc and finite(osc.get("period_T")):
            sec += ["", f"Fig. 4(b): the dominant mode's position (a quadratic drift removed) "
                    f"oscillates with period {osc['period_T']:.0f}T: the least-squares sinusoid "
                    f"of that period explains {100 * osc.get('explained', nan()):.0f}% of its "
                    f"variance (rms {osc['rms_displacement']:.2f}σ; {osc['frames']} f/2 frames "
                    f"from cycle {osc.get('cycles', ['?'])[0]} on, where the stripes have formed; "
                    f"periods searched {osc.get('searched_T', [nan(), nan()])[0]:.0f}T to "
                    f"{osc.get('searched_T', [nan(), nan()])[1]:.0f}T; λ = {osc['wavelength']:.1f}σ)."]
            R.compare("Fig. 4(b) stripe oscillation period", "≈ 40T", f"{osc['period_T']:.0f}T",
                      within(osc["period_T"], 40, 0.25), tol="25%")
        sec.append("")

    # ---------------- assemble
    R.add("## Paper vs ours", "",
          "| quantity | paper | ours | agrees? | tolerance / note |", "|---|---|---|---|---|")
    for c in R.comparisons:
        ag = {True: "yes", False: "**no**", None: "n/a"}[c["agree"]]
        R.add(f"| {c['what']} | {c['paper']} | {c['ours']} | {ag} | "
              f"{'; '.join(x for x in (c['tol'], c['note']) if x)} |")
    R.add("")
    R.add("### Where ours disagrees with the paper", "")
    if R.disagree:
        R.add(*[f"* {d}" for d in R.disagree])
    else:
        R.add("* nothing in the table above (see the notes for what could not be compared)")
    if pipe.messages:
        R.add(*[f"* run `{n}` did not finish: {m}" for n, m in pipe.messages.items()])
    R.add("")
    R.add(*sec)
    # Runs table.
    R.add("## Runs", "",
          "Wall time: the run's own computing time as of its last checkpoint (`wall_s` of its "
          "status.json, summed over the sessions when a run was resumed; the pipeline's "
          "`timings.json` when there is none); collisions/s: all collisions of the time series "
          "(pair + plate + wall) divided by that wall time; still to do: the wall time the "
          "run still needs, as the `--budget` planner estimates it.", "",
          "| run | what | run file and overrides | N | box | H/σ | cycles | state | wall / s | collisions | collisions/s | still to do / s |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|")
    tot_wall = 0.0
    for r in runs:
        info = results["info"].get(r.name) or {}
        # The digest's wall time: the run's own computing time (status.json: summed over its
        # sessions, as of its last checkpoint, like the collisions), or the pipeline's process
        # timings when there is none (those also count attempts later removed and redone).
        wall = float(info["wall_s"]) if finite(info.get("wall_s")) else nan()
        tot_wall += wall if finite(wall) else 0
        coll = info.get("collisions", nan())
        rate = coll / wall if finite(coll) and finite(wall) and wall > 0 else nan()
        sets = " ".join(f"`{s}`" for s in r.sets) + (f" (initial state: `{r.start_from}`)" if r.start_from else "")
        R.add(f"| `{r.name}` | {r.what} | `{r.file}` {sets} | {info.get('N', '—')} | "
              f"{fbox(info.get('Lx', nan()))}×{fbox(info.get('Ly', nan()))} | {fnum(info.get('H', nan()))} | "
              f"{info.get('cycles_done', '—')}/{info.get('cycles', '—')} | {states[r.name]} | "
              f"{fnum(wall, 1)} | {fmt(coll, 3)} | {fmt(rate, 3)} | "
              f"{'—' if states[r.name] == 'finished' or mode != 'full' else f'{pipe.estimate(r):.0f}'} |")
    R.add("", f"Sum of the runs' wall times: {tot_wall:.0f} s ({tot_wall / 3600:.2f} h of one core "
          f"each, run {pipe.jobs} at a time).", "")
    todo = [r for r in runs if states[r.name] != "finished"]
    if mode == "full" and todo:
        left = sum(pipe.estimate(r) for r in todo)
        R.add(f"Not finished yet: {len(todo)} runs, estimated {left / 3600:.1f} h of one core "
              f"more (`ESTIMATED_WALL_S` in `python/paper.py`: measured or scaled per cycle), so "
              f"the whole of `make paper` costs about {(tot_wall + left) / 3600:.0f} core-hours "
              f"on this machine: {(tot_wall + left) / 3600 / pipe.jobs:.0f} h of wall time on "
              f"its {pipe.jobs} cores.", "")
    if facts:
        R.add("## Facts asserted by the quick mode", "",
              "Checked by `tests/e2e/test_paper_quick.sh` (from `summary.json`). Fact (b) is the "
              "onset comparison itself, not a weaker substitute: while sizing this mode the two "
              "quick Fig. 1 runs were repeated with seeds 1–8 and the rule gave Γ_c = 2.7 (7 "
              "seeds) or 3.0 (1 seed) with friction and 2.1 (all 8) without, the frictional "
              "layer flat at Γ = 2.4 on the increasing branch every time (interpolated "
              "crossings 2.50–2.72 and 1.85–1.95). Fact (a) is a factor ≈ 2.3 with small "
              "cycle-to-cycle scatter (±1%).", "")
        for f in facts:
            R.add(f"* **({f['id']}) {'PASS' if f['ok'] else 'FAIL'}** — {f['text']}: {f['detail']}")
        R.add("")
    R.add("## How this was made", "",
          f"`make paper{'-quick' if mode == 'quick' else ''}` → `python/paper.py {mode}`; the run "
          "list, the analysis rules and the tolerances are in that file; see `paper/README.md`.")
    text = "\n".join(R.lines) + "\n"
    results["comparisons"] = R.comparisons
    results["disagreements"] = R.disagree
    return text


# =============================================================================================
# Quick-mode facts
# =============================================================================================
def quick_facts(results: dict, runs: List[Run], pipe: Pipeline, files: List[str]) -> List[dict]:
    facts = []
    s4 = results.get("sec4c") or {}
    ff = s4.get("friction_factor", {})
    ok = bool(ff) and all(v["frictional"] > v["frictionless"] for v in ff.values())
    facts.append({"id": "a", "ok": ok,
                  "text": "friction raises the collision rate per grain per cycle "
                          "(frictional > frictionless at e0 = 0.7)",
                  "detail": "; ".join(f"({c}) {v['frictional']:.1f} vs {v['frictionless']:.1f} "
                                      f"events per grain per cycle" for c, v in sorted(ff.items()))
                  or "no Sec. IV C results"})
    f1 = results.get("fig1") or {}
    br = f1.get("branches", {})
    fr, fl = br.get("frictional", {}), br.get("frictionless", {})
    gfr, gfl = fr.get("Gamma_c", nan()), fl.get("Gamma_c", nan())
    ok = finite(gfr) and finite(gfl) and gfl < gfr and not fr.get("bound")
    facts.append({"id": "b", "ok": bool(ok),
                  "text": "the frictionless pattern onset Gamma_c is below the frictional one "
                          "(increasing branches, rule of the Fig. 1 section)",
                  "detail": f"Gamma_c = {fnum(gfl)} (frictionless) vs {fnum(gfr)} (frictional)"
                            + (f"; {fr['bound']}" if fr.get("bound") else "")})
    states = {r.name: pipe.outcome.get(r.name, "not started") for r in runs}
    missing = [f for f in files if not (os.path.isfile(f) and os.path.getsize(f) > 0)]
    notdone = [n for n, s in states.items() if s != "finished"]
    facts.append({"id": "c", "ok": not notdone and not missing,
                  "text": "every run finished and the report and figures exist",
                  "detail": (f"{len(runs)} runs finished" if not notdone else
                             "not finished: " + ", ".join(f"{n} ({states[n]})" for n in notdone))
                  + ("" if not missing else "; missing: " + ", ".join(missing))
                  + f"; {len(files)} files"})
    return facts


# =============================================================================================
# Main
# =============================================================================================
def run_names(text: Optional[str], runs: List[Run], option: str, ap: argparse.ArgumentParser) -> List[str]:
    """NAME,... of --only / --redo, every name checked against the mode's runs."""
    if text is None:
        return []
    names = [n.strip() for n in text.split(",") if n.strip()]
    known = {r.name for r in runs}
    for n in names:
        if n not in known:
            ap.error(f"{option}: no run named {n!r} (runs: {', '.join(r.name for r in runs)})")
    return names


def redo(pipe: Pipeline, names: Sequence[str]) -> None:
    """--redo: the runs' directories, digests and stored or unpacked final states go."""
    for name in names:
        for path in (os.path.join(pipe.out, name), os.path.join(pipe.results, name)):
            if os.path.isdir(path):
                shutil.rmtree(path)
        unpacked = os.path.join(pipe.out, name + FINAL_STATE_SUFFIX)
        if os.path.exists(unpacked):
            os.remove(unpacked)
        log(f"redo   {name}: its run directory and digest are deleted; it runs again")


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 2)[2])
    ap.add_argument("mode", choices=sorted(MODES))
    ap.add_argument("-j", "--jobs", type=int, default=2, help="oscillon processes at a time (2)")
    ap.add_argument("--out", help="output directory: the runs, and then the report, the figures, "
                                  "summary.json and results/ too (default: runs in "
                                  "paper/out/<mode>/, report and figures in paper/)")
    ap.add_argument("--results", help="the digests and final states (default: paper/results/ in "
                                      "full mode without --out, else <out>/results/)")
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "oscillon"),
                    help="the oscillon binary (default build/oscillon)")
    ap.add_argument("--no-run", action="store_true",
                    help="start no run: only bring the digests up to date with the run "
                         "directories present and write the report from the digests (e.g. "
                         "while `full` is still in progress elsewhere, or on a checkout holding "
                         "only paper/results/)")
    ap.add_argument("--only", metavar="NAME,...", help="run only these runs (the report is about "
                                                       "every run)")
    ap.add_argument("--redo", metavar="NAME,...", help="delete these runs' directories and "
                                                       "digests and run them again")
    ap.add_argument("--budget", type=float, metavar="MINUTES",
                    help="start only runs that end within MINUTES from now (their estimated wall "
                         "time + 15%%), longest first; the others are deferred to a later "
                         "invocation (for a session of limited length: what is left running "
                         "when a machine goes away is lost)")
    ap.add_argument("--fill", action="store_true",
                    help="with --budget: a core that no run fitting the budget can use runs one "
                         "of the deferred runs anyway (a run begun on this machine first, then "
                         "the longest), stopped at its next cycle boundary when the budget ends "
                         "or a fitting run needs the core; resumable where the run directory "
                         "survives (the same machine), else lost")
    a = ap.parse_args(argv)
    if a.budget is not None and a.budget <= 0:
        ap.error(f"--budget must be positive minutes (got {a.budget:g})")
    if a.fill and a.budget is None:
        ap.error("--fill needs --budget")
    t_start = time.monotonic()
    mode = a.mode
    runs = MODES[mode]()
    redo_names = run_names(a.redo, runs, "--redo", ap)
    only = run_names(a.only, runs, "--only", ap)
    only = only + [n for n in redo_names if n not in only] if only else [r.name for r in runs]
    if redo_names and a.no_run:
        ap.error("--redo runs again: it cannot go with --no-run")
    suffix = "" if mode == "full" else "-quick"
    if a.out:
        out = os.path.abspath(a.out)
        report_path = os.path.join(out, f"REPORT{suffix}.md")
        fig_dir = os.path.join(out, f"figures{suffix}")
        results_dir = os.path.join(out, "results")
    else:
        out = os.path.join(ROOT, "paper", "out", mode)
        report_path = os.path.join(ROOT, "paper", f"REPORT{suffix}.md")
        fig_dir = os.path.join(ROOT, "paper", f"figures{suffix}")
        results_dir = os.path.join(ROOT, "paper", "results") if mode == "full" else \
            os.path.join(out, "results")
    results_dir = os.path.abspath(a.results) if a.results else results_dir
    binary = os.path.abspath(a.binary)
    if not a.no_run and not os.access(binary, os.X_OK):
        print(f"paper.py: the oscillon binary {binary} is missing (make build)", file=sys.stderr)
        return 1
    os.makedirs(out, exist_ok=True)
    if not a.no_run:  # --no-run only reads the run directories: it may run beside a pipeline
        lock = open(os.path.join(out, ".lock"), "w")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            print(f"paper.py: another pipeline is working in {out} (use --no-run to only "
                  f"rewrite the report)", file=sys.stderr)
            return 1
    pipe = Pipeline(mode, runs, out, results_dir, binary, max(1, a.jobs),
                    None if a.budget is None else 60.0 * a.budget, fill=a.fill)
    log(f"mode {mode}: {len(runs)} runs in {out}, digests in {results_dir}, {pipe.jobs} at a time")
    redo(pipe, redo_names)
    pipe.refresh_digests()
    rc = 0
    if not a.no_run:
        rc = pipe.execute(only)
        if rc == 3:
            log(f"interrupted; run the same command again to continue ({out})")
    log("analysing the digests")
    digests = load_digests(runs, results_dir)
    for r in runs:  # runs this invocation did not decide on: as their digests say
        dg = digests.get(r.name) or {}
        pipe.outcome.setdefault(r.name, dg.get("state", "not started"))
        if dg.get("error") and dg.get("state") != "finished":
            pipe.messages.setdefault(r.name, dg["error"])
    results, figs = analyse(runs, digests, results_dir, fig_dir)
    wall = time.monotonic() - t_start
    if pipe.started:
        pipe.timings.setdefault("_pipeline", []).append(
            {"ended": datetime.datetime.now().isoformat(timespec="seconds"), "wall_s": round(wall, 1),
             "processes": pipe.started, "jobs": pipe.jobs, "rc": rc})
        write_json_atomic(pipe.timings_path, pipe.timings)
    text = build_report(mode, pipe, runs, results, figs, report_path, wall, [])
    facts: List[dict] = []
    if mode == "quick":
        files = [report_path] + list(figs.values())
        with open(report_path, "w") as fh:  # exists before fact (c) looks for it
            fh.write(text)
        facts = quick_facts(results, runs, pipe, files)
        wall = time.monotonic() - t_start
        text = build_report(mode, pipe, runs, results, figs, report_path, wall, facts)
    with open(report_path + ".tmp", "w") as fh:
        fh.write(text)
    os.replace(report_path + ".tmp", report_path)
    summary = {"mode": mode, "out": out, "results_dir": results_dir, "report": report_path,
               "figures": figs, "pipeline_wall_s": wall, "states": pipe.outcome,
               "messages": pipe.messages, "timings": pipe.timings, "facts": facts,
               "results": results}
    write_json_atomic(os.path.join(out, "summary.json"), jsonable(summary))
    log(f"wrote {report_path} and {len(figs)} figures in {fig_dir} ({wall:.0f} s in all)")
    for f in facts:
        log(f"fact ({f['id']}) {'PASS' if f['ok'] else 'FAIL'}: {f['text']}: {f['detail']}")
    if rc == 0 and facts and not all(f["ok"] for f in facts):
        return 4
    return rc


if __name__ == "__main__":
    sys.exit(main())
