"""The paper pipeline behind python/paper.py (`make paper`, `make paper-quick`): Moon, Swift &
Swinney, Phys. Rev. E 69, 031301 (2004), run with oscillon and reported.

    runs      the runs of each mode and what each costs (the --budget planner's estimates)
    results   what lasts: per-run digests and stored final states (paper/results/), atomic files
    pipeline  executing the runs: skip rules, processes, --budget and --fill, digests as runs end
    digest    one run directory -> its digest (the per-run analyses of every figure)
    analysis  digests -> the report's numbers and figures (what compares runs)
    report    paper/REPORT.md and the quick mode's facts
    cli       the command line (python/paper.py)
    common    paths, the log line, number helpers

Dependencies run one way: common <- runs, results <- digest <- pipeline, analysis <- report <- cli.
Only numpy, h5py, matplotlib (Agg) and tomllib: Debian's /usr/bin/python3.
"""
import os
import sys

sys.dont_write_bytecode = True  # keep python/ free of __pycache__
# python/: oscillon_io (the run-directory reader shared with plot_run.py)
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
