"""oscillon from Python: run files, the simulation, snapshots as numpy arrays, the measurements
and the readers of run directories.

    import oscillon
    config = oscillon.load_run_file("examples/fig2-friction-removed.toml", overrides=["system.N=2000"])
    sim = oscillon.Simulation(config, directory="runs/py")   # the same files as `oscillon run`
    sim.add_callback(lambda s: print(s.time, s.plate_z), phase=0.25)
    sim.run(cycles=10)
    s = sim.snapshot()
    h = oscillon.envelope_height(s, spacing=1.0, spacing_y=s.Ly)
    oscillon.dominant_mode(h, s.Lx, s.Ly).amplitude         # the paper's Fig. 1 amplitude
    run = oscillon.RunDir("runs/py")                         # results.h5 / trajectory.gsd as numpy

Units: grain diameter sigma = 1, grain mass m = 1, gravity g = 1 (times in sqrt(sigma/g),
velocities in sqrt(g sigma), energies in m g sigma). The API reference is docs/python.md.
"""
from ._oscillon import (  # noqa: F401  (the compiled part: src/python/module.cpp)
    ConfigError, Counters, Drive, Energies, FourierMode, HydroProfiles, KineticEnergies, Material,
    Output, Parameters, PatternInfo, RunConfig, Simulation, SimulationError, Snapshot, Stage,
    StageList, System, classify_pattern, column_density, demo_config, dominant_mode, drive_ft,
    envelope_height, hydro_profiles, kinetic_energies, load_run_file, parse_run_file,
    pattern_label, power_spectrum, radial_spectrum,
)
from . import rundir  # noqa: F401  (python/oscillon_io.py)
from .rundir import GsdFrame, PATTERN_LABELS, RunDir, read_gsd_frames  # noqa: F401


def snapshot_of_frame(frame: "GsdFrame") -> Snapshot:
    """A trajectory.gsd frame (RunDir.frames(), read_gsd_frames) as a Snapshot, for the
    measurement functions: lab positions, velocities and spins; time, phase and plate height
    from the frame's log; the box from the frame."""
    log = frame.log
    return Snapshot(frame.r, frame.v, frame.w, Lx=float(frame.box[0]), Ly=float(frame.box[1]),
                    time=log.get("time", 0.0), phase=log.get("phase", 0.0),
                    plate_z=log.get("plate_z", 0.0),
                    diameter=float(frame.diameter[0]) if len(frame.diameter) else 1.0)


__all__ = [name for name in dir() if not name.startswith("_")]
