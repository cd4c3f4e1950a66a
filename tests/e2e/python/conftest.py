"""Shared fixtures of the Python module's tests (pytest, run by ctest with /usr/bin/python3 and
PYTHONPATH=build/python; OSCILLON_BINARY is the built command line, OSCILLON_SOURCE the tree)."""
import os
import subprocess

import pytest

import oscillon

BINARY = os.environ.get("OSCILLON_BINARY", "build/oscillon")
SOURCE = os.environ.get("OSCILLON_SOURCE", ".")

# A tiny quasi-2D layer (150 grains, H = 1.3 sigma): a cycle takes milliseconds.
TINY = """
[system]
N = 150
Lx = 20
Ly = 5.05
seed = 3
[drive]
Gamma = 3.0
fstar = 0.3
[output]
gsd_every = 1
checkpoint_every = 2
field_phases = 4
[[stage]]
name = "a"
cycles = 4
[[stage]]
name = "b"
cycles = 4
[stage.drive]
Gamma = 2.5
"""


def tiny_config(overrides=()):
    return oscillon.parse_run_file(TINY, list(overrides), "tiny.toml")


def cli(*args, check=True):
    """Runs the oscillon binary; returns the CompletedProcess (text)."""
    p = subprocess.run([BINARY, *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"oscillon {' '.join(args)} exited {p.returncode}: {p.stderr}")
    return p


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


@pytest.fixture
def tiny():
    return tiny_config


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under CI=true (set by .ci/run, whose make test installs every dependency) a skipped test
    is a failure, as everywhere in the suite (tests/e2e/lib.sh)."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and os.environ.get("CI") == "true" and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"CI=true: a skip is a failure: {report.longrepr}"
