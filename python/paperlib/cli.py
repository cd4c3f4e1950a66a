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
without a run directory whose digest holds a packed one (resume.tar.xz: a run stopped part way,
packed by the pipeline that stopped it) gets it unpacked, checked and resumed; any other run
without a run directory (a partial digest without an archive, or none) is started. A run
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
machine first, then the shortest: the likeliest to finish) and stops it, resumable, at its next cycle boundary when the
budget ends or when a fitting run needs the core; its run directory is packed into results/
(resume.tar.xz), so the next invocation continues it on this machine or another one.

Exit status: 0 all runs finished (and, in quick mode, every asserted fact holds); 1 a run failed
or could not start, or an error; 3 interrupted (resumable); 4 quick mode: a fact failed.

Only numpy, h5py, matplotlib (Agg) and tomllib are needed: Debian's /usr/bin/python3.
"""
from __future__ import annotations

import argparse
import datetime
import fcntl
import os
import shutil
import sys
import time
from typing import List, Optional, Sequence

from .analysis import analyse, load_digests
from .common import ROOT, log
from .pipeline import Pipeline
from .report import build_report, quick_facts
from .results import FINAL_STATE_SUFFIX, jsonable, write_json_atomic
from .runs import MODES, Run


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
        for path in (pipe.dir(pipe.by_name[name]), os.path.join(pipe.results, name)):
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
                         "invocation (for a session of limited length: a run is packed into "
                         "results/ for another machine only once it has stopped)")
    ap.add_argument("--fill", action="store_true",
                    help="with --budget: a core that no run fitting the budget can use runs one "
                         "of the deferred runs anyway (a run begun on this machine first, then "
                         "the shortest), stopped at its next cycle boundary when the budget ends "
                         "or a fitting run needs the core; its run directory is packed into "
                         "results/<run>/resume.tar.xz, so that any machine continues it")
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
                    None if a.budget is None else 60.0 * a.budget, fill=a.fill,
                    pack_stopped=not a.no_run)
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
    results, figs = analyse(runs, digests, results_dir, fig_dir, binary)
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
