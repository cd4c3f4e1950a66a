"""Per-run digests: one run directory -> digest.json (its analysis) + digest.h5 (the arrays the
figures need). Everything here reads one run directory (RunDir); nothing here compares runs."""
from __future__ import annotations

import datetime
import math
import traceback
from collections import Counter
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from oscillon_io import PATTERN_LABELS, RunDir

from .common import finite, log, mean_sem, nan
from .results import as_f32, for_display, recorded_definition
from .runs import FIG1_FRAMES, FIG3_MU_W, Run


def gamma_round(g: float) -> float:
    return round(float(g), 6)


# --- the stages of a run ---------------------------------------------------------------------
def stage_rows(ts: dict, stage: int) -> np.ndarray:
    return np.flatnonzero(ts["stage"].astype(int) == stage) if ts else np.zeros(0, int)


def measure_stage(run: RunDir) -> int:
    """The stage named "measure" (the examples' convention), else the last one."""
    for s in run.stages():
        if s.name == "measure":
            return s.index
    return run.stages()[-1].index


def impact_from_rate(rate: np.ndarray, fraction: float = 0.5) -> float:
    """analysis::impact_phase_from_rate (src/analysis/hydro.cpp) on a rate binned in fractions
    of the cycle from phase 0, returned in the paper's convention ft = (x + 1/4) mod 1: the
    threshold is fraction * max; the flight is the longest cyclic run of bins below it; the
    impact is the upward crossing after it, interpolated between bin centres."""
    rate = np.asarray(rate, dtype=float)
    n = len(rate)
    if n == 0 or not np.all(np.isfinite(rate)) or not rate.max() > 0:
        return nan()
    thr = fraction * rate.max()
    below = rate < thr
    best_start, best_len = -1, 0
    for p in range(n):
        if not below[p] or below[p - 1]:
            continue
        ln = 0
        while ln < n and below[(p + ln) % n]:
            ln += 1
        if ln > best_len:
            best_start, best_len = p, ln
    if best_start < 0:
        return nan()
    last = (best_start + best_len - 1) % n
    hit = (last + 1) % n
    t = (thr - rate[last]) / (rate[hit] - rate[last])
    x = (last + 0.5 + t) / n
    return float((x + 0.25) % 1.0)


# --- Fig. 1 (per run) ------------------------------------------------------------------------
def relative_mode_amplitude(profiles: np.ndarray) -> np.ndarray:
    """Per row of `profiles` (frames, nx): the amplitude of its most intense Fourier mode
    (k >= 1; a profile a + b cos(k x + p) gives b) over its mean a. Fig. 1's cross-check on the
    mass: the same measure as the envelope's, taken on the y-averaged column density, so it does
    not depend on where the volume fraction drops to 0.2."""
    p = np.asarray(profiles, dtype=float)
    mean = p.mean(axis=1)
    f = np.abs(np.fft.rfft(p - mean[:, None], axis=1)) * (2.0 / p.shape[1])
    if p.shape[1] % 2 == 0:
        f[:, -1] /= 2.0  # the Nyquist mode b cos(pi n) has rfft n b, not n b / 2
    f[:, 0] = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mean > 0, f.max(axis=1) / mean, np.nan)


def fig1_stages(run: RunDir, n_frames: int) -> List[dict]:
    st = run.strobe()
    rows = []
    if st is None or len(st) == 0:
        return rows
    for s in run.stages():
        idx = st.of_stage(s.index)
        if len(idx) < 2:
            continue
        use = idx[-n_frames:] if len(idx) > n_frames else idx[1:]  # never the frame at the
        amp = st["amplitude"][use]                                   # stage's first cycle
        lam = st["wavelength"][use]
        name = s.name.lower()
        direction = -1 if name.startswith("down") else (1 if name.startswith("up") else 0)
        row = {"stage": s.index, "name": s.name, "Gamma": gamma_round(s.Gamma),
               "dir": direction, "frames": int(len(use)),
               "amp": float(np.mean(amp)), "amp_std": float(np.std(amp, ddof=1)),
               "lam": float(np.mean(lam)), "lam_std": float(np.std(lam, ddof=1)),
               "complete": bool(len(idx) >= (s.cycles // 2) - 1)}
        if st.profile is not None:
            row["amp_mass"] = float(np.nanmean(relative_mode_amplitude(st.profile[use])))
        rows.append(row)
    # A run with stages named down-*/up-* (the ramps): only those (not e.g. a "start" stage in
    # which the pattern forms from the initial gas). Otherwise every stage, its direction from
    # the change of Gamma.
    if any(r["dir"] for r in rows):
        rows = [r for r in rows if r["dir"]]
    for i, r in enumerate(rows):
        if r["dir"] == 0:
            prev = rows[i - 1]["Gamma"] if i else None
            r["dir"] = -1 if prev is None or r["Gamma"] < prev else 1
    return rows


def onset_analysis(rows: List[dict]) -> dict:
    """Gamma_c from the increasing branch; rule stated in the report (RULE_GAMMA_C)."""
    out = {"a_flat": nan(), "threshold": nan(), "Gamma_c": nan(), "Gamma_c_interp": nan(),
           "Gamma_c_err": nan(), "Gamma_d": nan(), "hysteresis": nan(), "hysteresis_err": nan(),
           "bound": "", "step": nan()}
    rows = [r for r in rows if r["complete"]]
    if len(rows) < 2:
        return out
    a_flat = min(r["amp"] for r in rows)
    thr = 3.0 * a_flat
    out.update(a_flat=a_flat, threshold=thr)
    gam = sorted({r["Gamma"] for r in rows})
    step = float(np.min(np.diff(gam))) if len(gam) > 1 else nan()
    out["step"] = step

    def lowest_above(branch):
        """(lowest Gamma from which on every stage of the branch is above thr, the stage just
        below it or None)."""
        br = sorted(branch, key=lambda r: r["Gamma"])
        if not br:
            return None, None
        k = len(br)
        while k > 0 and br[k - 1]["amp"] > thr:
            k -= 1
        if k == len(br):
            return None, br[-1]
        return br[k], (br[k - 1] if k > 0 else None)

    up = [r for r in rows if r["dir"] > 0]
    down = [r for r in rows if r["dir"] < 0]
    c, below = lowest_above(up)
    if c is not None:
        out["Gamma_c"] = c["Gamma"]
        out["Gamma_c_err"] = step / 2
        if below is not None:
            g0, a0, g1, a1 = below["Gamma"], below["amp"], c["Gamma"], c["amp"]
            out["Gamma_c_interp"] = g0 + (thr - a0) * (g1 - g0) / (a1 - a0)
        else:
            out["bound"] = "upper bound: the lowest Gamma of the increasing branch is patterned"
    d, _ = lowest_above(down)
    if d is not None:
        out["Gamma_d"] = d["Gamma"]
        if finite(out["Gamma_c"]):
            out["hysteresis"] = out["Gamma_c"] - d["Gamma"]
            out["hysteresis_err"] = step
    # Relative fluctuation of the amplitude above onset (paper: larger without friction).
    pat = [r for r in rows if r["amp"] > thr and r["amp"] > 0]
    out["rel_fluct"] = float(np.mean([r["amp_std"] / r["amp"] for r in pat])) if pat else nan()
    out["lam_fluct"] = float(np.mean([r["lam_std"] for r in pat])) if pat else nan()
    return out


RULE_GAMMA_C = (
    "flat-layer noise a_flat = the smallest per-Gamma mean amplitude of the run (the flattest "
    "state it reached); threshold a_th = 3 a_flat; Gamma_c = the lowest Gamma of the increasing "
    "branch from which on the mean amplitude of every stage of that branch exceeds a_th "
    "(uncertainty: half the Gamma step; `interp` is the linear interpolation of the crossing "
    "of a_th between the last stage below and Gamma_c); Gamma_d = the same on the decreasing "
    "branch (the lowest Gamma down to which the pattern survives); hysteresis width = "
    "Gamma_c - Gamma_d (uncertainty: one step)")


def digest_fig1(run: RunDir, variant: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    n_frames = FIG1_FRAMES[mode]
    rows = fig1_stages(run, n_frames)
    return {"n_frames": n_frames, "rows": rows, **onset_analysis(rows)}, {}


# --- Fig. 2 (per run) ------------------------------------------------------------------------
def wander(profile: np.ndarray, Lx: float) -> dict:
    """Dominant Fourier mode of the y-averaged column density of each frame, its phase as a
    peak position, and the rms displacement per strobed frame."""
    if profile is None or len(profile) < 3:
        return {}
    nx = profile.shape[1]
    F = np.fft.rfft(profile - profile.mean(axis=1, keepdims=True), axis=1)
    power = (np.abs(F) ** 2).sum(axis=0)
    power[0] = 0
    m = int(np.argmax(power))
    if m == 0:
        return {}
    k = 2 * math.pi * m / Lx
    phi = np.angle(F[:, m])
    dphi = (np.diff(phi) + math.pi) % (2 * math.pi) - math.pi
    dx = -dphi / k
    x = -phi[0] / k + np.concatenate([[0.0], np.cumsum(dx)])
    n = len(dx)
    rms = float(np.sqrt(np.mean(dx ** 2)))
    sd = float(np.std(dx, ddof=1)) if n > 1 else nan()
    return {"m": m, "wavelength": Lx / m, "steps": n, "rms_step": rms,
            "rms_step_err": rms / math.sqrt(2 * n), "mean_step": float(np.mean(dx)),
            "sd_step": sd, "sd_step_err": sd / math.sqrt(2 * (n - 1)) if n > 1 else nan(),
            "rms_dev": float(np.std(x)), "x": x.tolist(),
            "mode_amp": float(np.mean(np.abs(F[:, m])) * 2 / nx)}


def local_wander(profile: np.ndarray, Lx: float, m: int, window: int = 25,
                 band: float = 0.5) -> dict:
    """How far the peaks of a 1D pattern move about their own average locations, in the frame
    that moves with the pattern as a whole: Fig. 2's "the peaks fluctuate around the average
    locations". Each frame's profile is demodulated about its dominant mode m (the modes within
    m(1 +- band), a resolution of about two wavelengths for band = 1/2): the phase of the local
    complex amplitude, less the frame's mean phase (the translation of the whole pattern, which
    a frictionless layer in a periodic box makes steadily: its conserved horizontal momentum), is
    a local displacement u(x', t) = -phase / k at positions x' of the co-moving frame. Over
    windows of `window` frames, rms over x' and t of u about its window mean at x'. Returns the
    per-window values, their mean and the sd among windows (nan for one window)."""
    profile = np.asarray(profile, dtype=float)
    n, nx = profile.shape
    if n < window or m <= 0:
        return {}
    k = 2 * math.pi * m / Lx
    x = (np.arange(nx) + 0.5) * Lx / nx
    F = np.fft.rfft(profile - profile.mean(axis=1, keepdims=True), axis=1)
    keep = np.zeros(F.shape[1])
    keep[int(math.ceil(m * (1 - band))):int(math.floor(m * (1 + band))) + 1] = 2.0
    z = np.fft.ifft(np.pad(F * keep, ((0, 0), (0, nx - F.shape[1]))), axis=1)
    c = z * np.exp(-1j * k * x)[None, :]          # local amplitude; its phase: local shift
    g = np.angle(c.mean(axis=1))                  # the whole pattern's phase, frame by frame
    X = -np.concatenate([[0.0], np.cumsum((np.diff(g) + math.pi) % (2 * math.pi) - math.pi)]) / k
    rel = c * np.exp(-1j * g)[:, None]
    u = np.empty((n, nx))
    for t in range(n):  # sample at x' + X(t): the co-moving frame (interpolating cos and sin)
        xs = (x + X[t]) % Lx
        u[t] = -np.arctan2(np.interp(xs, x, rel[t].imag / np.maximum(np.abs(rel[t]), 1e-300), period=Lx),
                           np.interp(xs, x, rel[t].real / np.maximum(np.abs(rel[t]), 1e-300), period=Lx)) / k
    rms = [float(np.sqrt(np.mean((w - w.mean(axis=0)) ** 2)))
           for w in (u[s:s + window] for s in range(0, n - window + 1, window))]
    return {"window": window, "band": band, "rms": rms, "mean": float(np.mean(rms)),
            "sd": float(np.std(rms, ddof=1)) if len(rms) > 1 else nan()}


def fig2_frames(stage: np.ndarray, first: int, second: int) -> Tuple[np.ndarray, np.ndarray]:
    """Fig. 2's frames (indices into the strobed frames) before the switch (the second half of
    the frictional stage: the pattern has formed) and after it (the frictionless stage without
    its frame 0, which shows the previous stage's state)."""
    i0, i1 = np.flatnonzero(stage == first), np.flatnonzero(stage == second)
    return i0[len(i0) // 2:], i1[1:]


def digest_fig2(run: RunDir, variant: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    st = run.strobe()
    stages = run.stages()
    if st is None or len(st) == 0 or st.profile is None or len(stages) < 2:
        return {}, {}
    Lx = float(run.config["system"]["Lx"])
    before, after = fig2_frames(st["stage"].astype(int), stages[0].index, stages[1].index)
    res = {"before": wander(st.profile[before], Lx), "after": wander(st.profile[after], Lx),
           "frames_before": int(len(before)), "frames_after": int(len(after)),
           "cycles_before": [int(st["cycle"][before[0]]), int(st["cycle"][before[-1]])] if len(before) else [],
           "cycles_after": [int(st["cycle"][after[0]]), int(st["cycle"][after[-1]])] if len(after) else []}
    for key, idx in (("before", before), ("after", after)):
        if len(idx):
            res[key]["env_amp"] = float(np.mean(st["amplitude"][idx]))
            res[key]["env_amp_std"] = float(np.std(st["amplitude"][idx], ddof=1)) if len(idx) > 1 else nan()
            res[key]["env_lam"] = float(np.mean(st["wavelength"][idx]))
    b, a = res["before"], res["after"]
    res["ratio"] = (a["rms_step"] / b["rms_step"]) if b and a and b.get("rms_step", 0) > 0 else nan()
    res["ratio_err"] = (res["ratio"] * math.hypot(a["rms_step_err"] / a["rms_step"],
                                                  b["rms_step_err"] / b["rms_step"])
                        if finite(res["ratio"]) and a["rms_step"] > 0 else nan())
    res["switch_cycle"] = stages[1].first_cycle
    # The space-time diagram: the y-averaged column density of every strobed frame.
    arrays = {"strobe/profile": for_display(st.profile), "strobe/cycle": st["cycle"].astype(np.int32),
              "strobe/stage": st["stage"].astype(np.int16)}
    return res, arrays


# --- Sec. IV C (per run) ---------------------------------------------------------------------
def digest_sec4c(run: RunDir, variant: str, mode: str) -> Tuple[Optional[dict], Dict[str, np.ndarray]]:
    """The measure stage's collision counts and E_rot/E_trans (None before it has a cycle)."""
    ts = run.timeseries()
    idx = stage_rows(ts, measure_stage(run))
    if len(idx) == 0:
        return None, {}
    N = float(run.config["system"]["N"])
    part = ts["collisions_per_grain"][idx]
    events = (ts["pair_collisions"][idx] + ts["plate_collisions"][idx]
              + ts["wall_collisions"][idx]) / N
    cond, var = variant.split(":")
    m1, e1, _ = mean_sem(part)
    m2, e2, _ = mean_sem(events)
    m3, e3, _ = mean_sem(ts["rot_trans_ratio"][idx])
    return {"condition": cond, "variant": var, "cycles": int(len(idx)),
            "participations": m1, "participations_err": e1,
            "events": m2, "events_err": e2, "ratio": m3, "ratio_err": e3,
            "plate_per_grain": float(np.mean(ts["plate_collisions"][idx]) / N)}, {}


# --- Fig. 5 (per run) ------------------------------------------------------------------------
NU_T = 0.02   # T_g is shown (and its maximum taken) only where nu >= NU_T: in the layer, not
              # in the dilute, hot vapour above it


def digest_fig5(run: RunDir, variant: str, mode: str) -> Tuple[Optional[dict], Dict[str, np.ndarray]]:
    """The impact phase, the collision rates and the hydrodynamic profiles of the measure stage
    (None before it has a cycle)."""
    ts = run.timeseries()
    ms = measure_stage(run)
    stage = run.stages()[ms]
    idx = stage_rows(ts, ms)
    if len(idx) == 0:
        return None, {}
    key = "plate_collisions_by_phase"
    if key not in ts or not np.all(np.isfinite(ts[key][idx])):
        key = "collisions_by_phase"
    rates = ts[key][idx]
    mean_rate = rates.mean(axis=0)
    ft50 = impact_from_rate(mean_rate, 0.5)
    ft10 = impact_from_rate(mean_rate, 0.1)
    per = np.array([impact_from_rate(r, 0.5) for r in rates])
    per = per[np.isfinite(per)]
    dev = ((per - ft50 + 0.5) % 1.0) - 0.5 if finite(ft50) else per
    _, sem, sd = mean_sem(dev)
    n_bins = rates.shape[1]
    N = float(run.config["system"]["N"])
    r = {"impact_ft": ft50, "impact_ft10": ft10, "impact_sem": sem, "impact_sd": sd,
         "bin_width": 1.0 / n_bins, "rate_source": key, "cycles": int(len(idx)),
         "rate": (mean_rate / N).tolist(),
         "ft_bins": (((np.arange(n_bins) + 0.5) / n_bins + 0.25) % 1.0).tolist(),
         "collisions_per_grain": float(np.mean(ts["collisions_per_grain"][idx])),
         "events_per_grain": float(np.mean((ts["pair_collisions"][idx]
                                            + ts["plate_collisions"][idx]
                                            + ts["wall_collisions"][idx]) / N)),
         "ratio": float(np.mean(ts["rot_trans_ratio"][idx])), "stage": stage.name, "A": stage.A}
    arrays = {}
    h = run.hydro().get(stage.name)
    if h is not None and h.nu.size:
        filled = h.filled_phases()
        nu = h.nu[filled]
        r["nu_max"] = float(np.mean(nu.max(axis=1)))
        # Layer thickness: nu-weighted rms spread of z, averaged over the phases.
        zz = h.z[None, :]
        wsum = nu.sum(axis=1)
        zm = (nu * zz).sum(axis=1) / wsum
        r["thickness"] = float(np.mean(np.sqrt((nu * (zz - zm[:, None]) ** 2).sum(axis=1) / wsum)))
        r["T_max"] = float(np.max(np.where(h.nu >= NU_T, h.T, 0.0)) * 50)
        r["samples"] = int(h.samples)
        # z and ft exact (float64, a few hundred values): the figure's phases lie halfway
        # between bins, and float32 would change which of two equally near bins it shows; nu
        # float32, not float16: the figure masks T where nu < NU_T.
        arrays = {"hydro/z": h.z, "hydro/ft": h.ft, "hydro/nu": as_f32(h.nu), "hydro/T": as_f32(h.T)}
    return r, arrays


# --- Figs. 3 and 4 (per run) -----------------------------------------------------------------
def pattern_summary(run: RunDir, stage: Optional[int] = None) -> dict:
    st = run.strobe()
    if st is None or len(st) == 0:
        return {}
    idx = st.of_stage(stage) if stage is not None else np.arange(len(st))
    idx = idx[1:] if stage is not None and len(idx) > 1 else idx
    if len(idx) == 0:
        return {}
    half = idx[len(idx) // 2:]
    counts = Counter(PATTERN_LABELS.get(int(p), "?") for p in st["pattern"][idx])
    late = Counter(PATTERN_LABELS.get(int(p), "?") for p in st["pattern"][half])
    # The local bond order of the peaks, per frame (local_square_order): the measure of Fig. 3's
    # order that a pattern broken into domains does not lose.
    order = {}
    if st.column_density is not None:
        Lx, Ly = float(run.config["system"]["Lx"]), float(run.config["system"]["Ly"])
        order = local_square_order(st.column_density[idx], Lx, Ly, st["pattern_wavelength"][idx],
                                   walls=str(run.config["system"].get("walls", "none")))
        t0 = run.stages()[stage].first_cycle if stage is not None else 0
        order["t"] = [int(c) - t0 for c in st["cycle"][idx]]  # cycles since the stage began

    def late_order(key: str) -> float:  # the mean over the second half, as psi2 ... below
        x = np.asarray(order.get(key, []), float)[len(idx) // 2:]
        return float(np.mean(x[np.isfinite(x)])) if np.any(np.isfinite(x)) else nan()

    return {"frames": int(len(idx)), "labels": dict(counts), "labels_late": dict(late),
            "order": order, "psi4_local": late_order("psi4_local"),
            "psi6_local": late_order("psi6_local"),
            "majority_late": late.most_common(1)[0][0] if late else "",
            "psi2": float(np.mean(st["psi2"][half])), "psi4": float(np.mean(st["psi4"][half])),
            "psi6": float(np.mean(st["psi6"][half])),
            "contrast": float(np.mean(st["contrast"][half])),
            "pattern_wavelength": float(np.mean(st["pattern_wavelength"][half]))}


def digest_walls(dg: dict) -> str:
    """system.walls of a digest's run ("none" unless its definition sets it)."""
    for s in (dg.get("definition") or {}).get("sets", []):
        if str(s).startswith("system.walls="):
            return str(s).split("=", 1)[1]
    return "none"


def classify_frames(binary: str, frames: np.ndarray, Lx: float, Ly: float, walls: str = "none") -> List[dict]:
    """The pattern label of column-density frames (frames × ny × nx, grains per cell) by the
    one classifier, `oscillon classify` (src/analysis/pattern.hpp): per frame a dict of its CSV
    row (label, confidence, wavelength, snr, coherence, psi4_peaks, ..., reason; numbers as
    floats). Raises RuntimeError when the binary fails."""
    import csv
    import io as _io
    import os
    import subprocess
    import tempfile

    import h5py
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "frames.h5")
        with h5py.File(path, "w") as f:
            f.create_dataset("frames", data=np.asarray(frames, dtype=np.float32))
        r = subprocess.run([binary, "classify", path, "--dataset", "frames", "--Lx", repr(float(Lx)),
                            "--Ly", repr(float(Ly)), "--walls", walls], capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"oscillon classify failed ({r.returncode}): {r.stderr.strip()}")
    rows = []
    for row in csv.DictReader(_io.StringIO(r.stdout)):
        rows.append({k: (v if k in ("label", "reason") else float(v)) for k, v in row.items()})
    return rows


def pattern_peaks(frame: np.ndarray, Lx: float, Ly: float, wavelength: float) -> np.ndarray:
    """The peaks of a column-density frame (ny × nx over Lx × Ly, periodic): the field smoothed
    with a Gaussian of width wavelength/8, its local maxima over a disc of radius wavelength/3
    that stand out by more than half a standard deviation above the mean (of a plateau of equal
    values, one cell). Positions (x, y), in sigma, at the cell centres."""
    ny, nx = frame.shape
    dx, dy = Lx / nx, Ly / ny
    f = np.asarray(frame, float)
    kx = 2 * math.pi * np.fft.fftfreq(nx, d=dx)[None, :]
    ky = 2 * math.pi * np.fft.fftfreq(ny, d=dy)[:, None]
    width = wavelength / 8
    g = np.real(np.fft.ifft2(np.fft.fft2(f) * np.exp(-0.5 * width ** 2 * (kx ** 2 + ky ** 2))))
    r = wavelength / 3
    is_max = g > g.mean() + 0.5 * g.std()
    for oy in range(-int(r / dy), int(r / dy) + 1):
        for ox in range(-int(r / dx), int(r / dx) + 1):
            if (ox or oy) and (ox * dx) ** 2 + (oy * dy) ** 2 <= r * r:
                # ties (a plateau) go to one cell: strictly above the neighbours of one half
                nb = np.roll(g, (oy, ox), axis=(0, 1))
                is_max &= (g > nb) if (oy, ox) > (0, 0) else (g >= nb)
    iy, ix = np.nonzero(is_max)
    return np.column_stack([(ix + 0.5) * dx, (iy + 0.5) * dy])


def bond_order(points: np.ndarray, Lx: float, Ly: float, m: int, walls: str = "none",
               margin: float = 0.0) -> float:
    """Mean local m-fold bond-orientational order of a set of points in an Lx × Ly box: for
    each point |(1/m) sum_j exp(i m theta_j)| over its m nearest neighbours j (theta: the bond's
    angle), averaged over the points. 1 for a perfect square (m = 4) or triangular (m = 6)
    lattice whatever its orientation, so that a lattice broken into domains of several
    orientations stays ordered by this measure while the global psi_m of the spectrum drops.
    walls: the box's sidewalls as system.walls names them ("none", "x", "y", "xy"). Along a
    periodic axis the bonds go to the nearest images; along a walled one there are no images,
    and only the points at least `margin` from its walls are averaged (a point at a wall lacks
    the neighbours beyond it). nan for fewer than m + 1 points (or none averaged)."""
    if walls not in ("none", "x", "y", "xy"):
        raise ValueError(f"bond_order: walls = {walls!r}, not one of none, x, y, xy")
    n = len(points)
    if n < m + 1:
        return nan()
    d = points[None, :, :] - points[:, None, :]
    inner = np.ones(n, bool)
    for axis, (L, walled) in enumerate(((Lx, "x" in walls), (Ly, "y" in walls))):
        c = points[:, axis]
        if walled:
            inner &= (c >= margin) & (c <= L - margin)
        else:
            d[..., axis] -= L * np.round(d[..., axis] / L)
    r2 = (d ** 2).sum(axis=2)
    np.fill_diagonal(r2, np.inf)
    near = np.argsort(r2, axis=1)[:, :m]
    rows = np.arange(n)[:, None]
    theta = np.arctan2(d[rows, near, 1], d[rows, near, 0])
    order = np.abs(np.exp(1j * m * theta).mean(axis=1))
    return float(np.mean(order[inner])) if np.any(inner) else nan()


def local_square_order(frames: np.ndarray, Lx: float, Ly: float, wavelengths: np.ndarray,
                       walls: str = "none") -> dict:
    """Per strobed frame: the mean local 4-fold (squares) and 6-fold (hexagons) bond order of
    the pattern's peaks (pattern_peaks, bond_order) and their number. With sidewalls (walls as
    system.walls names them), the peaks within one wavelength of a wall are left out of the
    mean."""
    psi4, psi6, peaks = [], [], []
    for frame, lam in zip(frames, wavelengths):
        if not (finite(float(lam)) and lam > 0):
            psi4.append(nan()), psi6.append(nan()), peaks.append(0)
            continue
        pts = pattern_peaks(frame, Lx, Ly, float(lam))
        psi4.append(bond_order(pts, Lx, Ly, 4, walls, float(lam)))
        psi6.append(bond_order(pts, Lx, Ly, 6, walls, float(lam)))
        peaks.append(int(len(pts)))
    return {"psi4_local": psi4, "psi6_local": psi6, "peaks": peaks}


def dominant_mode_track(cd: np.ndarray, Lx: float, Ly: float) -> dict:
    """The pattern's dominant 2D Fourier mode over a sequence of column-density frames (frames ×
    ny × nx): the mode of most power summed over the second half of the frames (wavelength
    > 5 sigma), and per frame its amplitude and its phase as a position along k (unwrapped)."""
    cd = cd.astype(float) - cd.mean(axis=(1, 2), keepdims=True)
    F = np.fft.rfft2(cd)
    half = len(cd) // 2
    P = (np.abs(F[half:]) ** 2).sum(axis=0)
    ny = cd.shape[1]
    my = np.fft.fftfreq(ny, d=1.0 / ny)[:, None]
    mx = np.arange(P.shape[1])[None, :]
    kk = 2 * math.pi * np.hypot(mx / Lx, my / Ly)
    P[(kk == 0) | (kk > 2 * math.pi / 5.0)] = 0   # pattern modes only: wavelength > 5 sigma
    ky, kx = np.unravel_index(int(np.argmax(P)), P.shape)
    mky = ky if ky <= ny // 2 else ky - ny
    k = 2 * math.pi * math.hypot(kx / Lx, mky / Ly)
    return {"mode": [int(kx), int(mky)], "k": k, "amplitude": np.abs(F[:, ky, kx]),
            "x": -np.unwrap(np.angle(F[:, ky, kx])) / k}


def pattern_wavelength(stages: Sequence[Tuple[float, bool]]) -> Optional[dict]:
    """The pattern's wavelength from per-stage mean wavelengths (λ, patterned?): the median over
    the patterned stages, robust to the few in which a long-wave deformation of the whole layer
    (m = 1, 2 in the quasi-2D box) is the most intense mode in some frames and drags that stage's
    mean to several times the pattern's λ; their count (λ ≥ 1.5 × the median) and the range of
    the others are reported with it. None without patterned stages."""
    lam = np.array([l for l, patterned in stages if patterned and finite(l)], dtype=float)
    if lam.size == 0:
        return None
    med = float(np.median(lam))
    core = lam[lam < 1.5 * med]
    return {"median": med, "n": int(lam.size), "n_long": int(lam.size - core.size),
            "low": float(core.min()), "high": float(core.max()), "mean": float(lam.mean())}


def oscillation_period(t: np.ndarray, x: np.ndarray) -> dict:
    """The period of an oscillation of x(t) about a slow drift: for each trial period between 4
    sampling intervals and 2/3 of the window (at least 1.5 periods observed), the least-squares
    fit of a sinusoid of that period plus a quadratic drift; the period whose sinusoid explains
    most of what the quadratic alone leaves (a Lomb-Scargle periodogram with a floating drift),
    that fraction, and the rms of the oscillation about the drift."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    if len(t) < 12:
        return {}
    tc = (t - t.mean()) / max(float(np.ptp(t)), 1e-12)  # centred and scaled: a well-posed fit
    drift = np.column_stack([np.ones_like(tc), tc, tc ** 2])
    coef, *_ = np.linalg.lstsq(drift, x, rcond=None)
    left = float(np.sum((x - drift @ coef) ** 2))
    if not left > 0:
        return {}
    dt = float(np.median(np.diff(t)))
    window = float(t[-1] - t[0])
    periods = np.linspace(4 * dt, 2 * window / 3, 400)
    explained, rms = np.empty(len(periods)), np.empty(len(periods))
    for n, T in enumerate(periods):
        w = 2 * math.pi / T
        A = np.column_stack([np.cos(w * t), np.sin(w * t), drift])
        coef, *_ = np.linalg.lstsq(A, x, rcond=None)
        explained[n] = 1 - float(np.sum((x - A @ coef) ** 2)) / left
        rms[n] = math.hypot(coef[0], coef[1]) / math.sqrt(2)
    j = int(np.argmax(explained))
    return {"period_T": float(periods[j]), "explained": float(explained[j]),
            "rms_displacement": float(rms[j]), "window_T": window,
            "searched_T": [float(periods[0]), float(periods[-1])]}


def stripe_oscillation(run: RunDir, stage: int) -> Tuple[dict, Dict[str, np.ndarray]]:
    """Fig. 4(b): the period of the stripes' oscillation about their mean position, from the
    phase of the dominant 2D mode of the column density (strobed at f/2), over the part of the
    stage where the stripes have formed: from the first frame whose mode amplitude reaches half
    the median amplitude of the stage's second half. Also the mode's track over the whole stage
    (arrays stripes/t: cycles since the stage began, stripes/amplitude: over the second half's
    median, stripes/x: position along k [sigma]) for the figure."""
    st = run.strobe()
    if st is None or st.column_density is None:
        return {}, {}
    idx = st.of_stage(stage)[1:]
    if len(idx) < 16:
        return {}, {}
    Lx, Ly = float(run.config["system"]["Lx"]), float(run.config["system"]["Ly"])
    track = dominant_mode_track(st.column_density[idx], Lx, Ly)
    amp = track["amplitude"]
    ref = float(np.median(amp[len(amp) // 2:]))
    formed = int(np.argmax(amp >= 0.5 * ref))
    cycles = st["cycle"][idx].astype(float)
    t = cycles[formed:]
    res = oscillation_period(t, track["x"][formed:])
    if not res:
        return {}, {}
    t0 = run.stages()[stage].first_cycle
    arrays = {"stripes/t": (cycles - t0).astype(np.int32),
              "stripes/amplitude": as_f32(amp / ref if ref > 0 else amp),
              "stripes/x": as_f32(track["x"])}
    return {**res, "mode": track["mode"], "wavelength": 2 * math.pi / track["k"],
            "frames": int(len(t)), "cycles": [int(t[0]), int(t[-1])],
            "formed_t": int(t[0] - t0)}, arrays


# The strobed frames that Figs. 3 and 4 show, the only column densities a digest keeps:
# (role, variant) -> (stage: 0 the first, -1 the last; cycles after the stage's start, a
# negative one counted back from its end).
FIG3_PREPARATIONS = ("squares", "walls-squares", "smoothwalls-squares")
FIG3_CONTINUATIONS = ("a", "b", "c", *(f"mu{mu}" for mu in FIG3_MU_W), "e0w0.1", "nofriction", "walls-b",
                      "smoothwalls-b")
SNAPSHOTS = {**{("fig3", v): (0, (20, 50, -2)) for v in FIG3_PREPARATIONS},
             **{("fig3", v): (-1, (0, 10, 20, 40, -2)) for v in FIG3_CONTINUATIONS},
             **{("fig4", v): (-1, (0, 20, 60, 100, 160, 198)) for v in "abc"},
             **{("fig4", f"{v}-e03"): (-1, (0, 10, 20, 40, -2)) for v in "abc"}}


def snapshot_arrays(run: RunDir, spec: Optional[Tuple[int, Sequence[int]]]) -> Dict[str, np.ndarray]:
    """The frames of `spec` (SNAPSHOTS): at every time the nearest strobed frame within 2
    cycles, each once; their column density, time since the stage began, cycle, pattern label
    and psi4."""
    st = run.strobe() if spec else None
    if st is None or st.column_density is None:
        return {}
    stage = run.stages()[spec[0]]
    idx = st.of_stage(stage.index)
    if len(idx) == 0:
        return {}
    cyc = st["cycle"][idx] - stage.first_cycle
    picked: List[int] = []
    for t in spec[1]:
        t = t if t >= 0 else stage.cycles + t
        j = int(np.argmin(np.abs(cyc - t)))
        if abs(cyc[j] - t) <= 2 and (not picked or picked[-1] != idx[j]):
            picked.append(int(idx[j]))
    if not picked:
        return {}
    k = np.array(picked)
    return {"snapshots/column_density": for_display(st.column_density[k]),
            "snapshots/t": (st["cycle"][k] - stage.first_cycle).astype(np.int32),
            "snapshots/cycle": st["cycle"][k].astype(np.int32),
            "snapshots/pattern": st["pattern"][k].astype(np.int8),
            "snapshots/psi4": as_f32(st["psi4"][k])}


def digest_fig3(run: RunDir, variant: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    """The pattern labels of the last stage (after t = 0), and the frames Fig. 3 shows."""
    res = pattern_summary(run, run.stages()[-1].index)
    return res, snapshot_arrays(run, SNAPSHOTS.get(("fig3", variant)))


def digest_fig4(run: RunDir, variant: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    """As Fig. 3, and the flat layer before the switch; (b): the stripes' oscillation."""
    s = run.stages()[-1].index
    res = pattern_summary(run, s)
    arrays = snapshot_arrays(run, SNAPSHOTS.get(("fig4", variant)))
    if res:  # (empty: no strobed frame after the switch yet, a run just started)
        res["before"] = pattern_summary(run, run.stages()[0].index)
        if variant == "b":
            res["oscillation"], track = stripe_oscillation(run, s)
            arrays.update(track)
    return res, arrays


# --- the digest ------------------------------------------------------------------------------
# role -> fn(run, variant, mode) -> (the run's analysis for digest.json, arrays for digest.h5)
DIGESTERS = {"fig1": digest_fig1, "fig2": digest_fig2, "sec4c": digest_sec4c,
             "fig5": digest_fig5, "fig3": digest_fig3, "fig4": digest_fig4}


def make_digest(r: Run, d: str, mode: str) -> Tuple[dict, Dict[str, np.ndarray]]:
    """Run r's directory d -> digest.json's content and digest.h5's arrays. A running run is
    read from its checkpointed results (RunDir: results.h5.ckpt). "analysis" is None while the
    run has no time series; "analysis_error" says why an analysis failed."""
    run = RunDir(d)
    status, meta = run.status, run.metadata
    system = run.config["system"]
    ts = run.timeseries()
    stages = run.stages()
    collisions = (float(np.sum(ts["pair_collisions"]) + np.sum(ts["plate_collisions"])
                        + np.sum(ts["wall_collisions"])) if "pair_collisions" in ts else None)
    doc = {"name": r.name, "role": r.role, "variant": r.variant,
           "definition": recorded_definition(meta),
           "state": status.get("state", "stopped"), "error": "",
           "cycles_done": int(len(ts.get("cycle", []))),
           "cycles": int(sum(s.cycles for s in stages)),
           "N": int(system["N"]), "Lx": float(system["Lx"]), "Ly": float(system["Ly"]),
           "H": float(run.layer_depth),
           "stages": [{"index": s.index, "name": s.name, "Gamma": s.Gamma, "fstar": s.fstar,
                       "A": s.A, "f": s.f, "cycles": s.cycles, "first_cycle": s.first_cycle}
                      for s in stages],
           # The run's own computing time, summed over its sessions, as of its last checkpoint.
           "wall_s": float(status["wall_s"]) if status.get("wall_s") else None,
           "collisions": collisions,
           "oscillon_version": meta.get("oscillon_version", "?"),
           "git_commit": meta.get("git_commit", "?"),
           "written": datetime.datetime.now().isoformat(timespec="seconds"),
           "analysis": None}
    arrays: Dict[str, np.ndarray] = {}
    if ts:
        try:
            doc["analysis"], arrays = DIGESTERS[r.role](run, r.variant, mode)
        except Exception as exc:  # a damaged results file: the digest still records the state
            traceback.print_exc()
            log(f"note   {r.name}: its analysis failed ({exc})")
            doc["analysis_error"] = str(exc)
    return doc, arrays
