"""The Python module against the command line: the built-in demo configuration run for 10 cycles
from Python gives the same collision counts and the same checkpoint bytes as `oscillon run`
(issue 21, "the same numbers as the CLI"), and `oscillon resume` accepts the Python directory."""
import json
import re

import numpy as np

import oscillon
from conftest import cli, read_bytes


def test_demo_ten_cycles_same_counts_and_checkpoint_as_cli(tmp_path):
    ref, py = tmp_path / "cli", tmp_path / "py"
    out = cli("run", "--set", "stage.1.cycles=10", "-o", str(ref), "--quiet")
    sim = oscillon.Simulation(oscillon.demo_config(["stage.1.cycles=10"]), directory=str(py))
    sim.run()
    assert sim.finished and sim.cycle == 10
    # the collision counts of the CLI's log line and of both results.h5 files
    log = (ref / "log.txt").read_text()
    m = re.search(r"finished 10 cycles: (\d+) grain-grain, (\d+) grain-plate, (\d+) grain-wall", log)
    assert m, log + out.stderr
    c = sim.counters
    assert (c.pair, c.plate, c.sidewall + c.lid) == tuple(int(x) for x in m.groups())
    a, b = oscillon.RunDir(str(ref)).timeseries(), oscillon.RunDir(str(py)).timeseries()
    assert np.array_equal(a["collisions_per_grain"], b["collisions_per_grain"])
    # the same state, counters and observer states, byte for byte
    assert read_bytes(ref / "checkpoint.bin") == read_bytes(py / "checkpoint.bin")
    assert (ref / "config.toml").read_text() == (py / "config.toml").read_text()
    assert json.loads((py / "status.json").read_text())["state"] == "finished"
    assert "already finished" in cli("resume", str(py)).stderr
