"""The Gamma - f* phase diagrams with and without friction (docs/phase-diagrams.md).

    /usr/bin/python3 python/maps.py full  [-j 2] [--out DIR] [--results DIR] [--binary build/oscillon]
                                          [--no-run] [--only NAME,...] [--redo NAME,...]
                                          [--budget MINUTES [--fill]]
    /usr/bin/python3 python/maps.py quick [same options]

(`make maps` / `make maps-quick`.) A mode is two maps (full: examples/phase-diagram.toml and
examples/phase-diagram-frictionless.toml, 88 points each; quick: maps/runs/quick-frictional.toml
and quick-frictionless.toml, 4 points each, seconds); each point is a run named <map>-NNNN (frictional-0007), executed as
`oscillon sweep MAP -o OUT/<map> --point I` into OUT/<map>/points/NNNN/ (OUT: maps/out/<mode>/,
or DIR with --out; git-ignored), at most -j at a time. The points run until their pattern has
settled (the settle rule of the map files, src/analysis/settle.hpp), at most to the cap. A mode
also has continuations (python/mapslib/continuations.py): a point run on from its final state for
hundreds of cycles more, named <point>-continued, executed as `oscillon run
maps/runs/[quick-]continue-<map>.toml` with the point's drive into OUT/continue/<name>/; it
starts once its point has finished (here, or from the point's final state stored in results/).

What lasts is the results directory (maps/results/ in full mode without --out, committed; else
<out>/results/): per point a digest.json (definition, state, settle verdict, the point's row of
the sweep summary, its strobed labels and wavelengths) and digest.h5 (its final column density),
per continuation its frames and their verdict, for a point that a continuation starts from its
final state (final_state.bin.xz), and for a point stopped part way its packed run directory (resume.tar.xz) that any machine
continues. The pictures (maps/figures/ or <out>/figures/), the tables (<map>.csv there) and the
report (maps/MAPS.md, or <out>/MAPS-quick.md / <out>/MAPS.md) are made from the digests alone
(--no-run redraws them without running anything, also without the binary).

The rules of resuming, --budget, --fill, --only, --redo and the exit status are those of
python/paper.py (paper/README.md), whose pipeline this is (python/paperlib/pipeline.py): a
finished point is skipped, a stopped one resumed (bit for bit), a failed one reported and not
retried, a packed one unpacked and resumed. --budget plans with each point's cost at its cap
(python/mapslib/maps.py), replaced by its own wall time once finished.
"""
from __future__ import annotations

import argparse
import fcntl
import os
import sys
import time
from typing import Optional, Sequence

from paperlib.cli import redo, run_names
from paperlib.common import ROOT, log
from paperlib.results import jsonable, write_json_atomic

from .continuations import continuations
from .figures import draw_all
from .maps import MAPS, mode_points
from .pipeline import MapPipeline


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 2)[2])
    ap.add_argument("mode", choices=sorted(MAPS))
    ap.add_argument("-j", "--jobs", type=int, default=2, help="oscillon processes at a time (2)")
    ap.add_argument("--out", help="output directory: the run directories, and the results, figures and "
                                  "report too (default: runs in maps/out/<mode>/)")
    ap.add_argument("--results", help="the digests (default: maps/results/ in full mode without --out, "
                                      "else <out>/results/)")
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "oscillon"))
    ap.add_argument("--no-run", action="store_true", help="start no point: bring the digests up to "
                    "date with the run directories present and redraw from the digests")
    ap.add_argument("--only", metavar="NAME,...", help="run only these points (frictional-0007, ...)")
    ap.add_argument("--redo", metavar="NAME,...", help="delete these points' directories and digests "
                                                       "and run them again")
    ap.add_argument("--budget", type=float, metavar="MINUTES",
                    help="start only points that end within MINUTES (estimate + 15%%), longest first")
    ap.add_argument("--fill", action="store_true", help="with --budget: keep idle cores busy with points "
                    "that do not fit, stopped and packed into results/ at the budget's end")
    a = ap.parse_args(argv)
    if a.budget is not None and a.budget <= 0:
        ap.error(f"--budget must be positive minutes (got {a.budget:g})")
    if a.fill and a.budget is None:
        ap.error("--fill needs --budget")
    t0 = time.monotonic()
    points = mode_points(a.mode)
    runs = points + continuations(a.mode, points)
    redo_names = run_names(a.redo, runs, "--redo", ap)
    only = run_names(a.only, runs, "--only", ap)
    only = only + [n for n in redo_names if n not in only] if only else [r.name for r in runs]
    if redo_names and a.no_run:
        ap.error("--redo runs again: it cannot go with --no-run")
    if a.out:
        out = os.path.abspath(a.out)
        results_dir, fig_dir = os.path.join(out, "results"), os.path.join(out, "figures")
        report = os.path.join(out, "MAPS.md" if a.mode == "full" else "MAPS-quick.md")
    else:
        out = os.path.join(ROOT, "maps", "out", a.mode)
        if a.mode == "full":
            results_dir = os.path.join(ROOT, "maps", "results")
            fig_dir, report = os.path.join(ROOT, "maps", "figures"), os.path.join(ROOT, "maps", "MAPS.md")
        else:
            results_dir, fig_dir = os.path.join(out, "results"), os.path.join(out, "figures")
            report = os.path.join(out, "MAPS-quick.md")
    results_dir = os.path.abspath(a.results) if a.results else results_dir
    binary = os.path.abspath(a.binary)
    if not a.no_run and not os.access(binary, os.X_OK):
        print(f"maps.py: the oscillon binary {binary} is missing (make build)", file=sys.stderr)
        return 1
    os.makedirs(out, exist_ok=True)
    if not a.no_run:
        lock = open(os.path.join(out, ".lock"), "w")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            print(f"maps.py: another pipeline is working in {out} (--no-run only redraws)", file=sys.stderr)
            return 1
    pipe = MapPipeline(a.mode, runs, out, results_dir, binary, max(1, a.jobs),
                       None if a.budget is None else 60.0 * a.budget, fill=a.fill, pack_stopped=not a.no_run)
    log(f"maps {a.mode}: {len(points)} points and {len(runs) - len(points)} continuations in {out}, digests in {results_dir}, {pipe.jobs} at a time")
    redo(pipe, redo_names)
    pipe.refresh_digests()
    rc = pipe.execute(only) if not a.no_run else 0
    if rc == 3:
        log(f"interrupted; run the same command again to continue ({out})")
    log("drawing the maps from the digests")
    files = draw_all(a.mode, results_dir, fig_dir, report)
    summary = {"mode": a.mode, "out": out, "results_dir": results_dir, "files": files,
               "states": pipe.outcome, "messages": pipe.messages, "wall_s": time.monotonic() - t0}
    write_json_atomic(os.path.join(out, "summary.json"), jsonable(summary))
    log(f"wrote {report} and {len(files) - 1} figures and tables in {fig_dir} ({time.monotonic() - t0:.0f} s)")
    return rc
