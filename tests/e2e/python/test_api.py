"""The Python module's API on tiny layers (issue 21, "Tests that must exist"): ConfigError for bad
keys exactly as the CLI, RunConfig read and set, mid-run changes taking effect at the boundary by
the rules of stages, snapshots matching the GSD frame, callbacks at the right phase, the GIL
released, KeyboardInterrupt leaving a resumable directory, SimulationError."""
import json
import math
import os
import signal
import threading
import time

import numpy as np
import pytest

import oscillon
from conftest import BINARY, TINY, cli, read_bytes, tiny_config


# ---- run files and RunConfig ---------------------------------------------------------------------

@pytest.mark.parametrize("override,key", [
    ("grains.e0=1.3", "grains.e0"),            # out of range
    ("grains.e00=1", "grains.e00"),            # unknown key
    ("system.N=abc", "system.N"),              # wrong type
    ("stage.2.drive.Gamma=-1", "stage.2.drive.Gamma"),
])
def test_config_error_names_the_key_exactly_as_the_cli(tmp_path, override, key):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    with pytest.raises(oscillon.ConfigError) as err:
        oscillon.load_run_file(str(path), overrides=[override])
    assert isinstance(err.value, ValueError)
    assert err.value.key == key
    p = cli("check", str(path), "--set", override, check=False)
    assert p.returncode == 2
    assert p.stderr.strip() == f"oscillon: error: {err.value}"


def test_config_error_in_the_file_and_for_a_missing_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(TINY.replace("seed = 3", "seed = 3\nspeed = 1"))
    with pytest.raises(oscillon.ConfigError) as err:
        oscillon.load_run_file(str(path))
    assert "system.speed" in str(err.value) and str(path) in str(err.value)
    with pytest.raises(oscillon.ConfigError):
        oscillon.load_run_file(str(tmp_path / "none.toml"))


def test_run_config_is_readable_settable_and_prints_as_toml():
    c = tiny_config()
    assert c.system.N == 150 and len(c.stages) == 2 and c.stages[1].params.drive.Gamma == 2.5
    c.system.N = 120
    c.stages[0].cycles = 3
    c.stages[1].params.grains.mu = 0.0
    c.stages[1].params.plate.law = "constant"
    again = oscillon.parse_run_file(str(c))          # str() is the resolved TOML
    assert again.system.N == 120 and again.stages[0].cycles == 3
    assert again.stages[1].params.grains.mu == 0.0 and again.stages[1].params.plate.law == "constant"
    c.stages[1].params.grains.e0 = 1.5
    with pytest.raises(oscillon.ConfigError) as err:
        oscillon.Simulation(c)
    assert err.value.key == "stage.2.grains.e0"


# ---- the simulation -----------------------------------------------------------------------------

def test_run_cycles_stage_and_counters():
    sim = oscillon.Simulation(tiny_config())
    assert (sim.cycle, sim.total_cycles, sim.stage.name) == (0, 8, "a")
    sim.run(cycles=3)
    assert sim.cycle == 3 and sim.stage_cycle == 3 and not sim.finished
    sim.run_stage()
    assert sim.cycle == 4 and sim.stage.name == "b"
    c = sim.counters
    assert c.pair > 0 and c.plate > 0 and c.collisions == c.pair + c.plate + c.lid + c.sidewall
    e = sim.energies()
    assert e.total == pytest.approx(e.translational + e.rotational + e.potential)
    s = sim.snapshot()
    k = oscillon.kinetic_energies(s)
    assert k.translational == pytest.approx(e.translational) and k.rotational == pytest.approx(e.rotational)
    sim.run(cycles=100)                                # never past the end
    assert sim.finished and sim.cycle == 8


def test_a_run_in_pieces_is_the_run_in_one_go():
    whole = oscillon.Simulation(tiny_config())
    whole.run()
    pieces = oscillon.Simulation(tiny_config())
    pieces.run(cycles=1)
    pieces.advance_to_phase(0.3)
    pieces.advance_to_phase(0.7)
    pieces.run(cycles=2)
    pieces.run_stage()
    pieces.run()
    a, b = whole.snapshot(), pieces.snapshot()
    assert np.array_equal(a.position, b.position) and np.array_equal(a.angular_velocity, b.angular_velocity)
    assert whole.counters.pair == pieces.counters.pair


def test_a_change_takes_effect_at_the_next_boundary_by_the_rules_of_stages():
    # Gamma 3 -> 2 at cycle 2 from Python is the run file with a stage boundary there.
    sim = oscillon.Simulation(tiny_config())
    sim.run(cycles=1)
    sim.advance_to_phase(0.5)
    A0 = sim.snapshot().amplitude
    sim.set_drive(Gamma=2.0)                            # the cycle in progress keeps its drive
    assert sim.snapshot().amplitude == A0
    sim.set_material("grains", mu=0.1)
    sim.run(cycles=1)
    assert sim.cycle == 2 and sim.snapshot().amplitude == A0   # at the boundary, as a stage's end
    sim.advance_to_phase(0.0)                                  # the next cycle begins with the change
    assert sim.snapshot().amplitude == pytest.approx(A0 * 2.0 / 3.0, rel=1e-12)
    assert [s.name for s in sim.config.stages] == ["a", "a@2", "b"]
    assert [s.cycles for s in sim.config.stages] == [2, 2, 4]
    assert sim.config.stages[1].params.grains.mu == 0.1
    assert sim.config.stages[2].params.drive.Gamma == 2.5     # the plan's next stage keeps its own
    sim.run()
    ref = tiny_config(["stage.1.cycles=2"])
    split = oscillon.parse_run_file(str(ref).replace('[[stage]]\nname = "b"', """[[stage]]
name = "a@2"
cycles = 2
[stage.grains]
mu = 0.1
[stage.drive]
Gamma = 2.0

[[stage]]
name = "b\""""))
    assert [s.name for s in split.stages] == ["a", "a@2", "b"]
    other = oscillon.Simulation(split)
    other.run()
    assert np.array_equal(sim.snapshot().position, other.snapshot().position)
    assert sim.counters.pair == other.counters.pair


def test_changes_are_checked_like_a_run_file():
    sim = oscillon.Simulation(tiny_config())
    with pytest.raises(oscillon.ConfigError) as err:
        sim.change(["grains.e0=2"])
    assert err.value.key == "grains.e0" and "[0, 1]" in str(err.value)
    with pytest.raises(oscillon.ConfigError) as err:
        sim.set_drive(A=0.1)                           # the drive forms are not mixed...
    assert "drive" in err.value.key
    sim.set_drive(A=0.1, f=0.3)                        # ...switching needs both keys
    with pytest.raises(oscillon.ConfigError):
        sim.change(["system.N=10"])                    # only parameters change mid-run
    sim.run()
    with pytest.raises(RuntimeError):
        sim.set_drive(Gamma=2.0)                       # nothing left to act on


def test_a_change_from_a_callback_applies_at_the_next_boundary():
    sim = oscillon.Simulation(tiny_config())
    seen = []

    def feedback(s):
        seen.append((s.cycle, s.amplitude))
        if s.cycle == 1:
            sim.set_drive(Gamma=2.0)

    sim.add_callback(feedback, phase=0.5)
    sim.run(cycles=3)
    assert seen[1][1] == seen[0][1] and seen[2][1] == pytest.approx(seen[0][1] * 2.0 / 3.0, rel=1e-12)
    assert [s.name for s in sim.config.stages] == ["a", "a@2", "b"]


def test_callback_fires_at_its_phase():
    sim = oscillon.Simulation(tiny_config())
    got = []
    sim.add_callback(got.append, phase=0.25, every=2)
    sim.run(cycles=5)
    assert [s.cycle for s in got] == [0, 2, 4]
    f = sim.snapshot().frequency
    for s in got:
        assert s.phase == pytest.approx(math.pi / 2, abs=1e-9)         # a quarter cycle: the plate at its top
        assert s.plate_z == pytest.approx(s.amplitude, rel=1e-9)
        assert s.time == pytest.approx((s.cycle + 0.25) / f, rel=1e-9)


def test_snapshot_arrays_match_the_gsd_frame(tmp_path):
    sim = oscillon.Simulation(tiny_config(), directory=str(tmp_path / "run"))
    taken = []
    sim.add_callback(taken.append, phase=0.0)          # the strobe phase: where GSD frames are written
    sim.run(cycles=3)
    frames = list(oscillon.RunDir(str(tmp_path / "run")).frames())
    assert [f.cycle for f in frames] == [0, 1, 2]
    for s, f in zip(taken, frames):
        assert s.position.shape == (150, 3) and np.array_equal(s.id, np.arange(150))
        assert np.allclose(s.position, f.r, atol=2e-5)
        assert np.allclose(s.velocity, f.v, atol=2e-5)
        assert np.allclose(s.angular_velocity, f.w, atol=2e-5)
        assert (s.time, s.phase, s.plate_z) == pytest.approx((f.log["time"], f.log["phase"], f.log["plate_z"]))


def test_gil_is_released_while_the_engine_runs():
    sim = oscillon.Simulation(tiny_config(["system.N=400", "stage.1.cycles=40"]))
    ticks = [0]
    done = threading.Event()

    def spin():
        while not done.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    t = threading.Thread(target=spin)
    t.start()
    start = time.monotonic()
    sim.run_stage()
    elapsed = time.monotonic() - start
    done.set()
    t.join()
    assert elapsed > 0.05
    assert ticks[0] > 10        # the other thread ran during the run (it could not with the GIL held)


def interrupted_run(tmp_path, when):
    """A tiny run with a directory, interrupted by SIGINT; returns (directory, sim)."""
    d = tmp_path / "run"
    sim = oscillon.Simulation(tiny_config(["stage.1.cycles=150"]), directory=str(d))
    if when == "callback":
        def ctrl_c(s):
            if s.cycle == 5:
                signal.raise_signal(signal.SIGINT)      # Ctrl-C while Python code runs in a callback
        sim.add_callback(ctrl_c, phase=0.5)
    else:                                               # Ctrl-C while the engine runs, GIL released
        def arm(s):
            if s.cycle == 3:                            # 50 ms later: some cycles on, in the engine
                threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()
        sim.add_callback(arm, phase=0.5)
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    return d, sim


@pytest.mark.parametrize("when", ["callback", "engine"])
def test_keyboard_interrupt_leaves_a_resumable_directory(tmp_path, when):
    d, sim = interrupted_run(tmp_path, when)
    stopped_at = sim.cycle
    assert 0 < stopped_at < sim.total_cycles
    if when == "callback":
        assert stopped_at == 6                          # the boundary after the callback's cycle
    else:
        assert stopped_at >= 4
    status = json.loads((d / "status.json").read_text())
    assert status["state"] == "stopped" and status["cycle"] == stopped_at
    assert "oscillon resume" in (d / "log.txt").read_text()
    # the simulation goes on from Python, and the directory from the command line, bit for bit
    ref = tmp_path / "ref"
    (tmp_path / "run.toml").write_text((d / "config.toml").read_text())
    cli("run", str(tmp_path / "run.toml"), "-o", str(ref), "--quiet")
    cli("resume", str(d))
    assert read_bytes(d / "checkpoint.bin") == read_bytes(ref / "checkpoint.bin")
    assert json.loads((d / "status.json").read_text())["state"] == "finished"


def test_a_changed_run_directory_resumes_from_the_command_line(tmp_path):
    d = tmp_path / "run"
    sim = oscillon.Simulation(tiny_config(), directory=str(d))
    sim.run(cycles=2)
    sim.set_drive(Gamma=2.0)
    sim.run(cycles=1)
    del sim
    assert 'name = "a@2"' in (d / "config.toml").read_text()
    cli("resume", str(d))
    whole = oscillon.Simulation(oscillon.parse_run_file((d / "config.toml").read_text()))
    whole.run()
    final = oscillon.RunDir(str(d)).timeseries()
    assert int(final["cycle"][-1]) == 8
    assert json.loads((d / "status.json").read_text())["state"] == "finished"


def test_an_existing_run_is_refused_unless_forced(tmp_path):
    d = str(tmp_path / "run")
    oscillon.Simulation(tiny_config(), directory=d).run(cycles=1)
    with pytest.raises(oscillon.ConfigError):
        oscillon.Simulation(tiny_config(), directory=d)
    oscillon.Simulation(tiny_config(), directory=d, force=True)


def test_simulation_error_carries_the_engines_message():
    # Inelastic collapse: constant restitution e = 0.3, no friction, no speed floor for grains
    # (README, Robustness): the engine stops it and says what happened.
    c = tiny_config(["grains.law=constant", "grains.e0=0.3", "grains.mu=0", "drive.Gamma=1.5",
                     "stage.1.cycles=400"])
    sim = oscillon.Simulation(c)
    with pytest.raises(oscillon.SimulationError) as err:
        sim.run()
    assert isinstance(err.value, RuntimeError) and "collapse" in str(err.value).lower()
    with pytest.raises(RuntimeError):
        sim.run()                                       # cannot go on


def test_resume_from_python_continues_bit_for_bit(tmp_path):
    d = tmp_path / "run"
    sim = oscillon.Simulation(tiny_config(), directory=str(d))
    sim.run(cycles=3)
    del sim
    again = oscillon.Simulation.resume(str(d))
    assert again.cycle == 3 and again.stage.name == "a"
    again.run()
    assert again.finished
    (tmp_path / "run.toml").write_text((d / "config.toml").read_text())
    cli("run", str(tmp_path / "run.toml"), "-o", str(tmp_path / "ref"), "--quiet")
    assert read_bytes(d / "checkpoint.bin") == read_bytes(tmp_path / "ref" / "checkpoint.bin")
    with pytest.raises(RuntimeError):
        oscillon.Simulation.resume(str(tmp_path / "nothing"))


def overlap_grains_0_and_1(checkpoint):
    """Rewrites a checkpoint (format 2, src/io/checkpoint.cpp: magic, config TOML, position,
    drive, counters, then r as a count and x, y, z per grain, ..., a CRC-32 at the end) with grain
    0 put on grain 1 and the checksum made right again: intact as a file, impossible as a state."""
    import struct
    import zlib
    b = bytearray(read_bytes(checkpoint))
    (toml_len,) = struct.unpack_from("<Q", b, 8)
    r = 8 + 8 + toml_len + 4 + 8 + 8 + 5 * 8 + 6 * 8 + 3 * 8 + 8   # the first grain's x
    b[r:r + 24] = b[r + 24:r + 48]
    b[-4:] = struct.pack("<I", zlib.crc32(bytes(b[:-4])))
    with open(checkpoint, "wb") as f:
        f.write(bytes(b))


def test_resume_from_python_validates_the_checkpoint_as_the_cli_does(tmp_path):
    """Simulation.resume checks what it loads as `oscillon resume` does (output::open_to_resume,
    io::validate_checkpoint): a checkpoint with its checksum right but two grains on one spot is
    refused by both, naming the overlap, and the directory is left as it was."""
    d = tmp_path / "run"
    sim = oscillon.Simulation(tiny_config(), directory=str(d))
    sim.run(cycles=2)
    del sim
    overlap_grains_0_and_1(d / "checkpoint.bin")
    before = read_bytes(d / "checkpoint.bin")
    with pytest.raises(RuntimeError, match="(?s)not a state of this run.*overlap"):
        oscillon.Simulation.resume(str(d))
    p = cli("resume", str(d), check=False)
    assert p.returncode != 0 and "overlap" in p.stderr
    assert read_bytes(d / "checkpoint.bin") == before


def test_a_run_directory_has_one_writer(tmp_path):
    """The Python Simulation holds the directory's lock (io::DirLock) from its start or resume to
    the end of each run, as `oscillon run` and `resume` do: a second writer is refused meanwhile,
    and between runs the command line may continue the directory, after which this simulation
    refuses to write over it."""
    d = tmp_path / "run"
    sim = oscillon.Simulation(tiny_config(), directory=str(d))
    with pytest.raises(RuntimeError, match="in use by another oscillon process"):
        oscillon.Simulation(tiny_config(), directory=str(d), force=True)
    sim.run(cycles=2)                                   # the lock is free between runs
    again = oscillon.Simulation.resume(str(d))
    p = cli("resume", str(d), check=False)             # refused: the resumed simulation holds it
    assert p.returncode != 0 and "in use by another oscillon process" in p.stderr
    del again
    cli("resume", str(d))                               # the command line finishes it
    with pytest.raises(RuntimeError, match="continued by another process"):
        sim.run()
    assert json.loads((d / "status.json").read_text())["state"] == "finished"


def test_the_settle_rule_ends_the_last_stage_in_python_as_in_the_cli(tmp_path):
    """[settle] (src/analysis/settle.hpp): the tiny flat layer's last stage (4 cycles, strobed
    every cycle) settles after 3 flat frames (cycles 4, 5, 6) and the run ends at cycle 7, before
    its 8; the Python run is finished there, status.json says settled, and the CLI's run of the
    same file ends at the same cycle with the same checkpoint."""
    import subprocess
    sets = ["output.strobe_every=1", "settle.frames=3"]
    sim = oscillon.Simulation(tiny_config(sets), directory=str(tmp_path / "py"))
    sim.run()
    assert sim.finished and sim.cycle == 7
    status = json.load(open(tmp_path / "py" / "status.json"))
    assert status["state"] == "finished" and status["settle"] == "settled" and status["cycle"] == 7
    run_file = tmp_path / "tiny.toml"
    run_file.write_text(TINY)
    subprocess.run([BINARY, "run", str(run_file), "-o", str(tmp_path / "cli"), "-q"]
                   + [a for s in sets for a in ("--set", s)], check=True)
    cli = json.load(open(tmp_path / "cli" / "status.json"))
    assert cli["cycle"] == 7 and cli["settle"] == "settled"
    assert (tmp_path / "py" / "checkpoint.bin").read_bytes() == (tmp_path / "cli" / "checkpoint.bin").read_bytes()
