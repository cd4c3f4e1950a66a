"""examples/python/ run at tiny sizes and write what they say; docs/python.md is the module's
docstrings (python/python_api_docs.py --check), and every example it names exists."""
import csv
import os
import re
import subprocess
import sys

import pytest

from conftest import SOURCE

EXAMPLES = os.path.join(SOURCE, "examples", "python")


def run_example(name, out):
    p = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), "--tiny", "-o", str(out)],
                       capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stdout + p.stderr
    return p.stdout


def test_feedback_drive_changes_gamma_each_cycle(tmp_path):
    out = tmp_path / "feedback"
    run_example("feedback_drive.py", out)
    with open(out / "feedback.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["cycle"]) for r in rows] == list(range(1, 7))
    gammas = [float(r["Gamma"]) for r in rows]
    assert len(set(gammas)) > 1                         # the drive followed the measurement
    stages = re.findall(r'name = "([^"]+)"', (out / "config.toml").read_text())
    assert stages[0] == "pattern" and all(s.startswith("pattern@") for s in stages[1:])


def test_custom_observer_makes_its_table_and_figure(tmp_path):
    out = tmp_path / "observer"
    run_example("custom_observer.py", out)
    with open(out / "phase_resolved.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 20                          # 2 cycles after settling, 20 phases each
    assert os.path.getsize(out / "phase_resolved.png") > 10000


def test_analysis_notebook_makes_a_figure(tmp_path):
    out = tmp_path / "notebook"
    text = run_example("analysis_notebook.py", out)
    assert "dominant wavelength" in text
    assert os.path.getsize(out / "analysis.png") > 10000


def test_docs_are_the_docstrings():
    script = os.path.join(SOURCE, "python", "python_api_docs.py")
    p = subprocess.run([sys.executable, script, "--check", "--path", os.path.join(SOURCE, "docs", "python.md")],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    doc = open(os.path.join(SOURCE, "docs", "python.md")).read()
    for name in re.findall(r"examples/python/(\w+\.py)", doc):
        assert os.path.exists(os.path.join(EXAMPLES, name)), name
