"""Read an oscillon run directory from Python.

A run directory (written by ``oscillon run``; every file is described in docs/outputs.md)
holds the resolved configuration (config.toml / config.json), metadata.json, status.json,
results.h5 (time series, strobed frames, hydrodynamic profiles) and trajectory.gsd (strobed
particle snapshots). This module turns them into plain Python / numpy objects:

    run = RunDir("runs/demo")
    run.config["stage"][0]["drive"]            # the resolved configuration (dict)
    run.stages()                               # [Stage(index, name, cycles, Gamma, f, ...)]
    ts = run.timeseries()                      # {"cycle": array, "collisions_per_grain": ...}
    st = run.strobe()                          # StrobeFrames: scalars + column_density, ...
    for name, h in run.hydro().items(): ...    # HydroProfiles per stage (paper Fig. 5)
    for frame in run.frames(): frame.r         # GSD frames in lab coordinates

Units are oscillon's: grain diameter sigma = 1, grain mass m = 1, gravity g = 1 (so times are
in sqrt(sigma/g), velocities in sqrt(g sigma), energies in m g sigma).

Only numpy, h5py and (for the trajectory) gsd are needed; run it with Debian's
/usr/bin/python3, where they are installed.
"""
from __future__ import annotations

import json
import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Dict, Iterator, List, Optional

import numpy as np

try:  # Python >= 3.11
    import tomllib as _toml
except ImportError:  # pragma: no cover - older interpreters
    _toml = None

__all__ = [
    "RunDir", "Stage", "StrobeFrames", "HydroProfiles", "GsdFrame",
    "PATTERN_LABELS", "read_gsd_frames", "drive_gamma",
]

# strobe/pattern codes (analysis/pattern.hpp, PatternType).
PATTERN_LABELS = {0: "flat", 1: "stripes", 2: "squares", 3: "hexagons", 4: "disordered", 5: "cellular"}


def drive_gamma(A: float, f: float, gravity: float = 1.0) -> float:
    """Gamma = A (2 pi f)^2 / g, the nondimensional acceleration amplitude."""
    return A * (2.0 * math.pi * f) ** 2 / gravity


@dataclass
class Stage:
    """One stage of a run as it was executed (ramps are already expanded in config.*)."""
    index: int                 # 0-based, as in timeseries/stage and strobe/stage
    name: str
    cycles: int
    Gamma: float               # A (2 pi f)^2 / g
    f: float                   # drive frequency [sqrt(g/sigma)]
    A: float                   # drive amplitude [sigma]
    fstar: float               # f sqrt(H/g)
    first_cycle: int           # cycles completed before the stage starts
    params: dict = field(default_factory=dict)  # the stage table of config.json

    @property
    def last_cycle(self) -> int:
        """Cycles completed at the stage's end."""
        return self.first_cycle + self.cycles


@dataclass
class StrobeFrames:
    """The strobed frames of /strobe: one row per frame, in the order taken.

    scalars: {"time", "cycle", "stage", "amplitude", "wavelength", "kx", "ky", "pattern",
              "psi2", "psi4", "psi6", "pattern_wavelength", "contrast", "plate_z", "phase"},
              each of shape (frames,).
    column_density: (frames, ny, nx) grains per grid cell (row = y).
    envelope:       (frames, ny_env, nx_env) envelope height above the plate [sigma].
    profile:        (frames, nx) column density averaged over y.
    attrs: the group's attributes (grid, envelope_dx, envelope_dy, envelope_dz, description).
    """
    scalars: Dict[str, np.ndarray]
    column_density: Optional[np.ndarray]
    envelope: Optional[np.ndarray]
    profile: Optional[np.ndarray]
    attrs: Dict[str, object]

    def __len__(self) -> int:
        return len(self.scalars.get("cycle", ()))

    def __getitem__(self, key: str) -> np.ndarray:
        return self.scalars[key]

    def of_stage(self, stage: int) -> np.ndarray:
        """Indices of the frames taken during stage `stage` (strobe/stage == stage)."""
        return np.flatnonzero(self.scalars["stage"].astype(int) == stage)


@dataclass
class HydroProfiles:
    """/hydro/<stage>: phase-resolved volume fraction and granular temperature (Fig. 5).

    nu[p, k], T[p, k] at drive phase ft[p] (ft = 0: plate at its lowest point) and height
    z[k] above the plate's lowest point; T in g sigma (Fig. 5 plots 50 T).
    samples: the group's "samples" attribute (snapshots in phase bin 0).
    """
    stage: str
    nu: np.ndarray
    T: np.ndarray
    ft: np.ndarray
    z: np.ndarray
    samples: int
    description: str = ""

    def filled_phases(self) -> np.ndarray:
        """Indices of phase bins that received snapshots (a bin without any has nu = 0)."""
        return np.flatnonzero(self.nu.sum(axis=1) > 0)


@dataclass
class GsdFrame:
    """A trajectory.gsd frame in oscillon's lab frame (see src/io/gsd.hpp).

    r: (N, 3) positions, x in [0, Lx), y in [0, Ly), z the absolute lab height (the plate's
       mid-position is z = 0) [sigma];  v: (N, 3) lab velocities [sqrt(g sigma)];
    w: (N, 3) angular velocities [sqrt(g/sigma)] (from angmom = (0, 2 I w));
    diameter: (N,);  box: (Lx, Ly, Lz) of the GSD box;  log: the log/* scalars
    (time, cycle, phase, plate_z, plate_v, amplitude, frequency, z_offset).
    """
    step: int
    box: np.ndarray
    r: np.ndarray
    v: np.ndarray
    w: np.ndarray
    diameter: np.ndarray
    log: Dict[str, float]

    @property
    def cycle(self) -> int:
        return int(round(self.log.get("cycle", self.step)))


def _open_gsd(path: str):
    import gsd.hoomd
    try:  # gsd >= 3 spells read-only 'r'; gsd 2.x wants 'rb'.
        return gsd.hoomd.open(path, "rb")
    except ValueError:
        return gsd.hoomd.open(path, "r")


def read_gsd_frames(path: str) -> Iterator[GsdFrame]:
    """Yields the frames of an oscillon trajectory.gsd with lab coordinates recovered:
    x = x_gsd + box[0]/2, y = y_gsd + box[1]/2, z = z_gsd + log/z_offset."""
    with _open_gsd(path) as traj:
        for fr in traj:
            box = np.asarray(fr.configuration.box[:3], dtype=float)
            log = {k.split("/", 1)[-1]: float(np.ravel(v)[0]) for k, v in fr.log.items()}
            n = int(fr.particles.N)
            if n == 0:
                empty = np.zeros((0, 3))
                yield GsdFrame(int(fr.configuration.step), box, empty, empty, empty,
                               np.zeros(0), log)
                continue
            pos = np.asarray(fr.particles.position, dtype=float)
            r = pos + np.array([box[0] / 2, box[1] / 2, log.get("z_offset", 0.0)])
            v = np.asarray(fr.particles.velocity, dtype=float)
            inertia = np.asarray(fr.particles.moment_inertia, dtype=float)[:, 0]
            angmom = np.asarray(fr.particles.angmom, dtype=float)
            with np.errstate(divide="ignore", invalid="ignore"):
                w = np.where(inertia[:, None] > 0, angmom[:, 1:4] / (2.0 * inertia[:, None]), 0.0)
            yield GsdFrame(int(fr.configuration.step), box, r, v, w,
                           np.asarray(fr.particles.diameter, dtype=float), log)


class RunDir:
    """A run directory. Files are read lazily, on first use.

    results: which HDF5 file to read. "auto" (default) reads results.h5 unless status.json
    says the run is still running and results.h5.ckpt exists: a running oscillon holds
    results.h5 open for writing (HDF5 1.10 locks it and it may be mid-write), while the
    .ckpt copy is replaced atomically at every checkpoint. "results" / "ckpt" force one.
    """

    def __init__(self, path: str, results: str = "auto"):
        self.path = os.path.abspath(path)
        if not os.path.isdir(self.path):
            raise FileNotFoundError(f"{path} is not a directory")
        if results not in ("auto", "results", "ckpt"):
            raise ValueError("results must be 'auto', 'results' or 'ckpt'")
        self._results_choice = results
        self._config = None

    # --- plain files --------------------------------------------------------------------------
    def file(self, name: str) -> str:
        return os.path.join(self.path, name)

    def has(self, name: str) -> bool:
        return os.path.exists(self.file(name))

    @property
    def config(self) -> dict:
        """The resolved configuration: config.json (or config.toml when only it exists)."""
        if self._config is None:
            if self.has("config.json"):
                with open(self.file("config.json")) as fh:
                    self._config = json.load(fh)
            elif self.has("config.toml") and _toml is not None:
                with open(self.file("config.toml"), "rb") as fh:
                    self._config = _toml.load(fh)
            else:
                raise FileNotFoundError(f"{self.path}: no config.json / config.toml")
        return self._config

    def _json(self, name: str) -> dict:
        if not self.has(name):
            return {}
        with open(self.file(name)) as fh:
            return json.load(fh)

    @property
    def metadata(self) -> dict:
        """metadata.json: oscillon_version, git_commit, seed, run_file, overrides, N,
        layer_depth."""
        return self._json("metadata.json")

    @property
    def status(self) -> dict:
        """status.json: {"state": running|stopped|finished|failed, "stage", "cycle"}."""
        return self._json("status.json")

    @property
    def layer_depth(self) -> float:
        """H [sigma]: system.depth, or N (pi/6) / (0.58 Lx Ly) when depth = 0 (run_file.hpp)."""
        meta = self.metadata
        if "layer_depth" in meta:
            return float(meta["layer_depth"])
        s = self.config["system"]
        if float(s.get("depth", 0.0)) > 0:
            return float(s["depth"])
        return s["N"] * (math.pi / 6) / (0.58 * s["Lx"] * s["Ly"])

    def stages(self) -> List[Stage]:
        """The stages of the configuration, with the drive resolved to (A, f, Gamma, f*)."""
        cfg = self.config
        g = float(cfg["system"].get("gravity", 1.0))
        H = self.layer_depth
        out, first = [], 0
        for k, st in enumerate(cfg["stage"]):
            d = st.get("drive", {})
            if "Gamma" in d:
                Gamma, fstar = float(d["Gamma"]), float(d["fstar"])
                f = fstar / math.sqrt(H / g)
                A = Gamma * g / (2 * math.pi * f) ** 2
            else:
                A, f = float(d["A"]), float(d["f"])
                Gamma, fstar = drive_gamma(A, f, g), f * math.sqrt(H / g)
            cycles = int(st["cycles"])
            out.append(Stage(k, st.get("name", f"stage-{k + 1}"), cycles, Gamma, f, A, fstar,
                             first, st))
            first += cycles
        return out

    # --- results.h5 ---------------------------------------------------------------------------
    @property
    def results_path(self) -> Optional[str]:
        main, ckpt = self.file("results.h5"), self.file("results.h5.ckpt")
        if self._results_choice == "ckpt":
            return ckpt if os.path.exists(ckpt) else None
        if self._results_choice == "auto" and self.status.get("state") == "running" \
                and os.path.exists(ckpt):
            return ckpt
        return main if os.path.exists(main) else (ckpt if os.path.exists(ckpt) else None)

    def h5(self):
        """results.h5 opened read-only with h5py (use as a context manager)."""
        import h5py
        path = self.results_path
        if path is None:
            raise FileNotFoundError(f"{self.path}: no results.h5")
        try:
            return h5py.File(path, "r", locking=False)
        except TypeError:  # h5py < 3.5 has no locking argument
            return h5py.File(path, "r")

    def timeseries(self) -> Dict[str, np.ndarray]:
        """/timeseries as {name: array}: one row per completed cycle (collisions_by_phase is
        (cycles, field_phases)). Empty dict if the group is missing."""
        if self.results_path is None:
            return {}
        with self.h5() as f:
            if "timeseries" not in f:
                return {}
            return {k: f["timeseries"][k][()] for k in f["timeseries"]
                    if hasattr(f["timeseries"][k], "shape")}

    def units(self, group: str) -> Dict[str, str]:
        """The "unit" attribute of every dataset of a group (e.g. "timeseries")."""
        if self.results_path is None:
            return {}
        with self.h5() as f:
            if group not in f:
                return {}
            return {k: _as_str(v.attrs.get("unit", "")) for k, v in f[group].items()
                    if hasattr(v, "shape")}

    def strobe(self) -> Optional[StrobeFrames]:
        """/strobe as StrobeFrames, or None if the group is missing."""
        if self.results_path is None:
            return None
        with self.h5() as f:
            if "strobe" not in f:
                return None
            g = f["strobe"]
            fields = ("column_density", "envelope", "profile")
            scalars = {k: g[k][()] for k in g if k not in fields and hasattr(g[k], "shape")}
            get = lambda k: g[k][()] if k in g else None
            attrs = {k: _as_str(v) for k, v in g.attrs.items()}
            return StrobeFrames(scalars, get("column_density"), get("envelope"), get("profile"),
                                attrs)

    def hydro(self) -> Dict[str, HydroProfiles]:
        """/hydro/<stage name> for every stage written so far, in stage order."""
        if self.results_path is None:
            return {}
        import h5py
        out = {}
        with self.h5() as f:
            if "hydro" not in f:
                return {}
            # A stage name containing "/" ends up as nested groups (hydro/a/b for "a/b"), so
            # walk the tree: every group holding nu, T, ft and z is one stage.
            groups = []
            f["hydro"].visititems(lambda n, o: groups.append((n, o))
                                  if isinstance(o, h5py.Group) else None)
            for name, g in groups:
                if not all(k in g for k in ("nu", "T", "ft", "z")):
                    continue
                out[name] = HydroProfiles(name, g["nu"][()], g["T"][()], g["ft"][()], g["z"][()],
                                          int(g.attrs.get("samples", 0)),
                                          _as_str(g.attrs.get("description", "")))
        order = {s.name: s.index for s in self.stages()}
        return dict(sorted(out.items(), key=lambda kv: order.get(kv[0], 1 << 30)))

    # --- trajectory.gsd -----------------------------------------------------------------------
    def frames(self) -> Iterator[GsdFrame]:
        """The frames of trajectory.gsd in lab coordinates (nothing if there is no file)."""
        if not self.has("trajectory.gsd"):
            return iter(())
        return read_gsd_frames(self.file("trajectory.gsd"))


def _as_str(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.generic):
        return v.item()
    return v


if __name__ == "__main__":  # a quick look at a run directory
    import sys
    if len(sys.argv) != 2:
        sys.exit("usage: oscillon_io.py RUN_DIR")
    run = RunDir(sys.argv[1])
    print("status:", run.status)
    for s in run.stages():
        print(f"stage {s.index} {s.name!r}: {s.cycles} cycles, Gamma = {s.Gamma:.4g}, "
              f"f* = {s.fstar:.4g}")
    ts = run.timeseries()
    print("timeseries:", {k: v.shape for k, v in ts.items()})
    st = run.strobe()
    print("strobe frames:", 0 if st is None else len(st))
    print("hydro groups:", list(run.hydro()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        print("gsd frames:", sum(1 for _ in run.frames()))
