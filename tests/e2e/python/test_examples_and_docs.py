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


def test_make_install_puts_the_module_where_python_finds_it(tmp_path):
    build = os.environ.get("OSCILLON_BUILD")
    if not build:
        pytest.skip("OSCILLON_BUILD (the build directory) is not set")
    p = subprocess.run(["cmake", "--install", build], capture_output=True, text=True,
                       env={**os.environ, "DESTDIR": str(tmp_path)})
    assert p.returncode == 0, p.stderr
    import sysconfig
    site = str(tmp_path) + sysconfig.get_path("platlib")     # where /usr/bin/python3 looks
    code = "import oscillon, sys; assert oscillon.__file__.startswith(sys.argv[1]); print(oscillon.Simulation)"
    p = subprocess.run([sys.executable, "-c", code, site], capture_output=True, text=True, cwd=str(tmp_path),
                       env={**{k: v for k, v in os.environ.items() if k != "PYTHONPATH"}, "PYTHONPATH": site})
    assert p.returncode == 0, p.stderr
    assert os.access(str(tmp_path) + "/usr/local/bin/oscillon", os.X_OK) or any(
        f == "oscillon" for _, _, files in os.walk(tmp_path) for f in files)
