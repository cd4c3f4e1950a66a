"""MapPipeline: paperlib's Pipeline for the points of the maps and their continuations. A point's
process is `oscillon sweep MAP -o OUT/<map> --point I` (it runs, or resumes, DIR/points/NNNN under
the point's lock, exactly as a sweep by hand or a Slurm task does); its digest holds the point's
summary row (the sweep's own summary, src/sweep/summary.hpp: one copy of the rules), its
strobed labels and wavelengths, and the final column density (the thumbnails). A continuation
(mapslib/continuations.py) is an `oscillon run` from its point's final state in
OUT/continue/<name>; its digest holds its frames, their verdict and its last frame's column
density."""
from __future__ import annotations

import csv
import datetime
import hashlib
import os
import subprocess
import time
from typing import Dict, List, Optional, Tuple

import numpy as np

from oscillon_io import RunDir
from paperlib.common import ROOT, log
from paperlib.pipeline import Pipeline
from paperlib.results import for_display
from paperlib.runs import Run

from .continuations import Continuation, verdict
from .maps import MAPS, Map, MapPoint, RATE_FAST, expected_rate, gamma_ratios, measured_rate

# summary.csv columns kept in a digest (docs/outputs.md "summary.csv and summary.h5")
SUMMARY_TEXT = ("state", "pattern", "response", "settle")
SUMMARY_NUMBERS = ("Gamma", "fstar", "A", "f", "H", "grains_mu", "plate_mu", "stage", "frames", "last_frame_cycle",
                   "pattern_fraction", "frame_correlation", "pattern_wavelength", "wavelength",
                   "amplitude", "amplitude_std", "psi2", "psi4", "psi6", "contrast",
                   "collisions_per_grain", "rot_trans_ratio", "cycles_done", "cycles",
                   "settle_frames", "settle_wavelength_tol", "settled_cycle", "wall_s")


def _number(text: str):
    try:
        v = float(text)
    except ValueError:
        return None
    return v if np.isfinite(v) else None


def keep_frame(st, i: int, cycle: int, doc: dict, arrays: Dict[str, np.ndarray]) -> None:
    """Frame i's column density into a digest's arrays (the thumbnail), with its cycle and grid."""
    arrays["column_density"] = for_display(st.column_density[i])
    doc["column_density_cycle"] = int(cycle)
    doc["grid"] = float(st.attrs.get("grid", 1.0))


class MapPipeline(Pipeline):
    final_states_committed = False  # 4 MB per point, remade by --redo (.gitignore)

    def __init__(self, mode: str, runs: List[Run], *args, **kwargs):
        super().__init__(mode, runs, *args, **kwargs)
        self.maps: Dict[str, Map] = {m.name: m for m in MAPS[mode]}
        self._ratios: Dict[str, Tuple[float, Dict[float, float]]] = {}  # map -> (when read, ratios)

    def map_dir(self, p: MapPoint) -> str:
        return os.path.join(self.out, p.map)

    def dir(self, r: Run) -> str:
        if isinstance(r, MapPoint):
            return os.path.join(self.map_dir(r), "points", r.point)
        return os.path.join(self.out, "continue", r.name)

    def command(self, r: Run, action: str, initial_state: Optional[str]) -> Tuple[List[str], str]:
        if not isinstance(r, MapPoint):  # a continuation: `oscillon run` / `resume`, as the paper's runs
            return super().command(r, action, initial_state)
        # run, run --force and resume alike: the sweep decides from the point's directory
        cmd = [self.binary, "sweep", r.file, "-o", self.map_dir(r), "--point", str(r.index), "--no-plots"]
        return cmd, "resume" if action == "resume" else "run"

    def estimated_wall_s(self, r: MapPoint) -> float:
        """The point at its cap, at RATE_FAST collisions/s (the long side, as the paper's
        estimates are; a finished point's own wall time replaces it), at the collisions per grain
        per cycle of maps.expected_rate: its own measured rate where it has run a cycle, else the
        f* model times the ratio measured/model of the points of its Gamma row run so far (the
        model alone is 10-40 times short at Gamma = 2). The ratios are read from the digests at
        most once a minute."""
        if self.mode != "full":
            return 0.0
        mu = self.maps[r.map].mu
        if isinstance(r, Continuation):  # its point's rate (the layer it starts from) or the point's plan
            p = self.by_name[r.point]
            c = expected_rate(p, mu, measured_rate(self.digest(r.name)) or measured_rate(self.digest(p.name)),
                              self.gamma_ratios(r.map))
            return c * p.settings["N"] * r.cycles / RATE_FAST
        c = expected_rate(r, mu, measured_rate(self.digest(r.name)), self.gamma_ratios(r.map))
        return c * r.settings["N"] * r.settings["cycles"] / RATE_FAST

    def gamma_ratios(self, name: str) -> Dict[float, float]:
        now = time.monotonic()
        at, ratios = self._ratios.get(name, (-1e9, {}))
        if now - at > 60.0:
            measured = [(p, measured_rate(self.digest(p.name))) for p in self.runs
                        if isinstance(p, MapPoint) and p.map == name]
            ratios = gamma_ratios(self.maps[name].mu, [(p, c) for p, c in measured if c is not None])
            self._ratios[name] = (now, ratios)
        return ratios

    # --- the digest ---------------------------------------------------------------------------
    def summary_row(self, p: MapPoint) -> Optional[dict]:
        """The point's row of OUT/<map>/summary.csv, made afresh by `oscillon sweep --summary-only`
        unless it was made after the point's status.json last changed (one summary serves every
        point that has not changed since; without the binary, as --no-run may be: the summary.csv
        there is)."""
        mdir = self.map_dir(p)
        path = os.path.join(mdir, "summary.csv")
        status = os.path.join(self.dir(p), "status.json")
        fresh = (os.path.exists(path) and os.path.exists(status)
                 and os.path.getmtime(path) > os.path.getmtime(status))  # made after the point's last change
        if os.access(self.binary, os.X_OK) and not fresh:
            rc = subprocess.run([self.binary, "sweep", p.file, "-o", mdir, "--summary-only", "--no-plots", "-q"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=ROOT)
            if rc.returncode != 0:
                log(f"note   {p.name}: the sweep summary failed: {rc.stderr.strip()[-300:]}")
        if not os.path.exists(path):
            return None
        with open(path, newline="") as fh:
            for row in csv.DictReader(fh):
                if row["point"] == p.point:
                    out = {k: row.get(k, "") for k in SUMMARY_TEXT}
                    out.update({k: _number(row.get(k, "")) for k in SUMMARY_NUMBERS})
                    return out
        return None

    @staticmethod
    def run_record(r: Run, run: RunDir, d: str, cycles: int) -> dict:
        """What every digest of the maps holds about its run directory: definition, state,
        cycles, layer, wall time, collisions (pairs once, plate and walls), versions."""
        status, meta = run.status, run.metadata
        ts = run.timeseries()
        collisions = (float(np.sum(ts["pair_collisions"]) + np.sum(ts["plate_collisions"])
                            + np.sum(ts["wall_collisions"])) if "pair_collisions" in ts else None)
        with open(os.path.join(d, "config.toml"), "rb") as fh:
            config_sha = hashlib.sha256(fh.read()).hexdigest()
        system = run.config["system"]
        return {"name": r.name, "variant": r.variant, "definition": r.definition(), "config_sha256": config_sha,
                "state": status.get("state", "stopped"), "error": status.get("error", ""),
                "cycles_done": int(len(ts.get("cycle", []))), "cycles": int(cycles),
                "N": int(system["N"]), "Lx": float(system["Lx"]), "Ly": float(system["Ly"]),
                "H": float(run.layer_depth),
                "wall_s": float(status["wall_s"]) if status.get("wall_s") else None,
                "collisions": collisions,
                "oscillon_version": meta.get("oscillon_version", "?"),
                "git_commit": meta.get("git_commit", "?"),
                "written": datetime.datetime.now().isoformat(timespec="seconds")}

    def make_digest(self, r: Run, d: str) -> Tuple[dict, Dict[str, np.ndarray]]:
        if isinstance(r, Continuation):
            return self.continuation_digest(r, d)
        run = RunDir(d)
        doc = self.run_record(r, run, d, r.settings["cycles"])
        doc.update({"role": "map", "map": r.map, "point": r.point, "index": r.index,
                    "settle": run.status.get("settle", ""), "Gamma": r.Gamma, "fstar": r.fstar,
                    "summary": self.summary_row(r), "frames": None})
        arrays: Dict[str, np.ndarray] = {}
        st = run.strobe() if run.results_path else None
        if st is not None and len(st):
            last = st.of_stage(int(st["stage"].max()))
            doc["frames"] = {"stage": int(st["stage"].max()),
                             "cycle": st["cycle"][last].astype(int).tolist(),
                             "pattern": st["pattern"][last].astype(int).tolist(),
                             "pattern_wavelength": st["pattern_wavelength"][last].tolist()}
            if st.column_density is not None and len(st.column_density):
                # the last frame the summary measured (with settle.parity "best": of its parity,
                # so that an f/4 pattern is shown, not its node), else the last one
                want = (doc["summary"] or {}).get("last_frame_cycle")
                i = len(st.column_density) - 1
                hits = np.nonzero(st["cycle"][:len(st.column_density)] == want)[0] if want is not None else []
                if len(hits):
                    i = int(hits[-1])
                keep_frame(st, i, int(st["cycle"][i]), doc, arrays)
        return doc, arrays

    def continuation_digest(self, r: Continuation, d: str) -> Tuple[dict, Dict[str, np.ndarray]]:
        """Every strobed frame on the point's own count of cycles (the point's cycles_done, then
        the continuation's), their verdict (continuations.verdict) and the column density of
        the verdict's last frame."""
        run = RunDir(d)
        doc = self.run_record(r, run, d, r.cycles)
        start = int((self.digest(r.point) or {}).get("cycles_done") or 0)
        doc.update({"role": "continuation", "map": r.map, "point": r.point, "why": r.why,
                    "Gamma": r.Gamma, "fstar": r.fstar, "start_cycle": start, "frames": None, "verdict": None})
        arrays: Dict[str, np.ndarray] = {}
        st = run.strobe() if run.results_path else None
        if st is not None and len(st):
            frames = {"cycle": (st["cycle"].astype(int) + start).tolist(),
                      "pattern": st["pattern"].astype(int).tolist(),
                      "response": st["response"].astype(int).tolist()}
            for k in ("pattern_wavelength", "coherence", "snr"):
                frames[k] = [round(float(v), 4) for v in st[k]]
            doc["frames"] = frames
            v = doc["verdict"] = verdict(frames)
            if v is not None and st.column_density is not None and v["last_frame"] < len(st.column_density):
                keep_frame(st, v["last_frame"], frames["cycle"][v["last_frame"]], doc, arrays)
        return doc, arrays
