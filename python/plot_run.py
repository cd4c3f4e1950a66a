#!/usr/bin/python3
"""Figures and a per-stage summary of an oscillon run directory, in the style of
Moon, Swift & Swinney, PRE 69, 031301 (2004).

    /usr/bin/python3 python/plot_run.py RUN_DIR [--out RUN_DIR/images] [--frames 10]

Writes (PNG, into --out; the C++ code's raw data images spacetime_raw.png /
column_density_raw.png are left alone):
  fig2_spacetime.png        strobed y-averaged column density, x across, cycles down, white =
                            more grains, stage boundaries dashed (paper Fig. 2); a run strobed
                            every cycle is shown every second cycle, the paper's f/2 strobe
  f2_response.png           three consecutive cycles' profiles and the last 24 cycles every
                            cycle: the f/2 pattern inverts from one cycle to the next (only for
                            runs strobed every cycle, output.strobe_every = 1, as the demo)
  fig3_column_density.png   column density of the last strobed frame (Figs. 3-4)
  amplitude.png             amplitude (and wavelength) of the most intense Fourier mode of the
                            envelope per strobed frame, stage boundaries marked
  timeseries.png            collisions per grain per cycle, <E_rot>/<E_trans>, energy injected
                            and dissipated per grain per cycle, Gamma of the drive
  fig5_hydro_<stage>.png    nu(z) (solid) and T_g(z) in units of g sigma/50 (dashed) at several
                            phases ft, one figure per /hydro/<stage> group (Fig. 5)
  fig1_amplitude_vs_gamma.png  mean +- std of the amplitude over the last --frames strobed
                            frames of each stage vs Gamma, black increasing / gray decreasing
                            Gamma (Fig. 1); only for runs whose stages have several Gamma values
and RUN_DIR/summary.csv (one row per stage). Plots whose data are missing are skipped with a
note. Prints the files written.

Needs numpy, matplotlib, h5py and gsd: run it with Debian's /usr/bin/python3.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import re
import sys
from collections import Counter
from typing import Dict, List, Optional, Sequence

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.axes_grid1 import make_axes_locatable  # noqa: E402

sys.dont_write_bytecode = True  # keep python/ free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oscillon_io import PATTERN_LABELS, RunDir, Stage, StrobeFrames  # noqa: E402

DPI = 130
T_UNIT = 1.0 / 50.0     # Fig. 5 plots T_g in units of g sigma / 50
NU_MIN_FOR_T = 0.005    # T_g is drawn only where the slab holds some grains


def note(msg: str) -> None:
    print(f"plot_run: {msg}", file=sys.stderr)


def safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "stage"


def stage_boundaries(stages: Sequence[Stage], last_cycle: float) -> List[Stage]:
    """Stages (after the first) that had started by `last_cycle`."""
    return [s for s in stages[1:] if s.first_cycle <= last_cycle]


MAX_STAGE_LABELS = 12


def stage_labels_shown(stages: Sequence[Stage], hi: float) -> bool:
    return 2 <= len([s for s in stages if s.first_cycle <= hi]) <= MAX_STAGE_LABELS


def mark_stages(ax, stages: Sequence[Stage], lo: float, hi: float, vertical: bool,
                color: str = "0.4", labels: bool = True) -> None:
    """Dashed lines at the stage starts within [lo, hi], with the stage names when there are
    at most MAX_STAGE_LABELS stages."""
    shown = [s for s in stages if lo <= s.first_cycle <= hi]
    started = [s for s in stages if s.first_cycle <= hi]
    for s in shown:
        if s.index == 0:
            continue
        if vertical:
            ax.axvline(s.first_cycle, color=color, ls="--", lw=0.9)
        else:
            ax.axhline(s.first_cycle, color=color, ls="--", lw=1.2)
    if not labels or len(started) < 2 or len(started) > MAX_STAGE_LABELS:
        return
    for s in started:
        pos = max(s.first_cycle, lo)
        if vertical:
            ax.text(pos, 1.0, " " + s.name, transform=ax.get_xaxis_transform(), fontsize=7,
                    va="bottom", ha="left", rotation=30 if len(started) > 4 else 0,
                    color="0.2", clip_on=False)
        else:
            ax.text(1.01, pos, s.name, transform=ax.get_yaxis_transform(), fontsize=7,
                    va="top", ha="left", color="0.2", clip_on=False)


def save(fig, path: str, written: List[str]) -> None:
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    written.append(path)


# --- (a) space-time diagram ------------------------------------------------------------------
def f2_strobe(st: StrobeFrames, every: int):
    """The frames of the paper's f/2 strobe (every second cycle) and their spacing in cycles:
    every second frame of a run strobed every cycle, else all frames."""
    idx = np.arange(len(st))
    if every == 1:
        cyc = st["cycle"].astype(np.int64)
        idx = np.flatnonzero((cyc - cyc[0]) % 2 == 0)
        every = 2
    return idx, every


def plot_spacetime(st: StrobeFrames, stages, Lx: float, every: int, out: str, written) -> None:
    if st is None or st.profile is None or len(st) == 0:
        note("no strobed profiles: space-time diagram skipped")
        return
    idx, every = f2_strobe(st, every)
    prof = st.profile[idx]
    cyc = st["cycle"][idx]
    nx = prof.shape[1]
    lo, hi = np.percentile(prof, [1, 99])
    if hi <= lo:
        hi = lo + 1
    t0, t1 = float(cyc[0]), float(cyc[-1]) + every
    fig, ax = plt.subplots(figsize=(8, 6))
    im = ax.imshow(prof, cmap="gray", vmin=lo, vmax=hi, aspect="auto", interpolation="nearest",
                   extent=[0, Lx, t1, t0])
    mark_stages(ax, stages, t0, t1, vertical=False, color="white")
    ax.set_xlabel(r"$x\ /\ \sigma$")
    ax.set_ylabel(r"$t\ /\ T$  (drive cycles)")
    ax.set_title(f"strobed every {every} cycles at phase {st['phase'][0]/(2*math.pi):.2f}: "
                 f"y-averaged column density ({nx} cells)", fontsize=9)
    named = stage_labels_shown(stages, t1)
    cb = fig.colorbar(im, ax=ax, fraction=0.04, pad=0.12 if named else 0.03)
    cb.set_label("grains per cell (white = more grains)")
    fig.tight_layout()
    save(fig, os.path.join(out, "fig2_spacetime.png"), written)


# --- (a') the f/2 response: consecutive cycles -----------------------------------------------
F2_CYCLES = 24  # cycles shown in the every-cycle space-time panel


def plot_f2_response(st: StrobeFrames, Lx: float, every: int, out: str, written) -> None:
    """The y-averaged column density at three consecutive cycles n-2, n-1, n, and the last
    F2_CYCLES cycles as a space-time diagram: an f/2 pattern (period 2T) is inverted from one
    cycle to the next and back after two (paper Sec. I: the layer responds at half the drive
    frequency). Needs frames every cycle (output.strobe_every = 1, as the demo)."""
    if st is None or st.profile is None or every != 1 or len(st) < 3:
        note("f2_response.png needs strobed frames every cycle (output.strobe_every = 1, as the "
             "demo): skipped")
        return
    cyc = st["cycle"].astype(np.int64)
    if not (cyc[-1] - cyc[-2] == 1 and cyc[-2] - cyc[-3] == 1):
        note("f2_response.png: the last three frames are not consecutive cycles: skipped")
        return
    prof = st.profile
    nx = prof.shape[1]
    x = (np.arange(nx) + 0.5) * Lx / nx
    first = max(0, len(st) - F2_CYCLES)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [3, 2]})
    for k, (style, color) in zip((-3, -2, -1), (("-", "0.55"), ("-", "C3"), ("--", "k"))):
        a1.plot(x, prof[k], style, color=color, lw=1.3, label=f"cycle {int(cyc[k])}")
    a1.set_xlim(0, Lx)
    a1.set_xlabel(r"$x\ /\ \sigma$")
    a1.set_ylabel("y-averaged column density / grains per cell")
    a1.legend(fontsize=8, loc="upper right")
    c = np.corrcoef(prof[-1], prof[-2])[0, 1], np.corrcoef(prof[-1], prof[-3])[0, 1]
    a1.set_title(f"three consecutive cycles at phase {st['phase'][-1]/(2*math.pi):.2f}: correlation "
                 f"{c[0]:+.2f} with the cycle before, {c[1]:+.2f} with two before", fontsize=9)
    lo, hi = np.percentile(prof[first:], [1, 99])
    im = a2.imshow(prof[first:], cmap="gray", vmin=lo, vmax=max(hi, lo + 1e-9), aspect="auto",
                   interpolation="nearest", extent=[0, Lx, cyc[-1] + 1, cyc[first]])
    a2.set_xlabel(r"$x\ /\ \sigma$")
    a2.set_ylabel(r"$t\ /\ T$  (drive cycles), every cycle")
    a2.set_title("every cycle: the pattern alternates (a checkerboard in time)", fontsize=9)
    cb = fig.colorbar(im, ax=a2, fraction=0.05, pad=0.03)
    cb.set_label("grains per cell (white = more grains)")
    fig.suptitle("f/2 response: the standing wave repeats every second drive cycle, inverted in between",
                 fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(out, "f2_response.png"), written)


# --- (b) column density of the last frame ----------------------------------------------------
def plot_column_density(st: StrobeFrames, stages, Lx: float, Ly: float, out: str, written) -> None:
    if st is None or st.column_density is None or len(st) == 0:
        note("no strobed column density: snapshot skipped")
        return
    cd = st.column_density[-1]
    k = len(st) - 1
    stage_name = next((s.name for s in stages if s.index == int(st["stage"][k])), "?")
    aspect = Ly / Lx
    w = 11.0 if aspect < 0.3 else 6.5
    h = max(2.2, min(7.0, w * aspect + 1.4))
    fig, ax = plt.subplots(figsize=(w, h))
    im = ax.imshow(cd, cmap="gray", origin="lower", extent=[0, Lx, 0, Ly],
                   interpolation="nearest", vmin=0)
    ax.set_xlabel(r"$x\ /\ \sigma$")
    ax.set_ylabel(r"$y\ /\ \sigma$")
    pat = PATTERN_LABELS.get(int(st["pattern"][k]), "?")
    ax.set_title(f"cycle {int(st['cycle'][k])} (stage {stage_name!r}), column density, "
                 f"pattern: {pat}", fontsize=9)
    cax = make_axes_locatable(ax).append_axes("right", size=0.15, pad=0.1)
    cb = fig.colorbar(im, cax=cax)
    cb.set_label("grains per cell")
    fig.tight_layout()
    save(fig, os.path.join(out, "fig3_column_density.png"), written)


# --- (c) pattern amplitude vs time -----------------------------------------------------------
def plot_amplitude(st: StrobeFrames, stages, out: str, written) -> None:
    if st is None or len(st) == 0 or "amplitude" not in st.scalars:
        note("no strobe/amplitude: amplitude plot skipped")
        return
    cyc = st["cycle"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True,
                                 gridspec_kw={"height_ratios": [2, 1]})
    a1.plot(cyc, st["amplitude"], "o-", color="k", ms=3, lw=1)
    a1.set_ylabel(r"amplitude of the dominant mode / $\sigma$")
    a1.set_ylim(bottom=0)
    a2.plot(cyc, st["wavelength"], "s", color="0.3", ms=3)
    a2.set_ylabel(r"wavelength / $\sigma$")
    a2.set_xlabel(r"$t\ /\ T$  (drive cycles)")
    lo, hi = float(cyc[0]), float(cyc[-1])
    for ax in (a1, a2):
        mark_stages(ax, stages, lo, hi + 1, vertical=True, labels=(ax is a1))
    a1.set_title("envelope (height where nu drops to 0.2): most intense Fourier mode",
                 fontsize=9, pad=28 if stage_labels_shown(stages, hi) else 6)
    fig.tight_layout()
    save(fig, os.path.join(out, "amplitude.png"), written)


# --- (d) time series -------------------------------------------------------------------------
def plot_timeseries(ts: Dict[str, np.ndarray], stages, N: int, gravity: float, out: str,
                    written) -> None:
    need = ("cycle", "collisions_per_grain", "rot_trans_ratio", "injected", "dissipated")
    if not ts or any(k not in ts for k in need) or len(ts["cycle"]) == 0:
        note("no /timeseries: time-series plot skipped")
        return
    c = ts["cycle"]
    have_gamma = "amplitude" in ts and "frequency" in ts
    n = 4 if have_gamma else 3
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.1 * n + 0.6), sharex=True)
    axes[0].plot(c, ts["collisions_per_grain"], "-", color="k", lw=1)
    axes[0].set_ylabel("collisions per\ngrain per cycle")
    axes[1].plot(c, ts["rot_trans_ratio"], "-", color="k", lw=1)
    axes[1].set_ylabel(r"$\langle E_{rot}\rangle / \langle E_{trans}\rangle$")
    axes[2].plot(c, ts["injected"] / N, "-", color="C3", lw=1, label="injected by the plate")
    axes[2].plot(c, ts["dissipated"] / N, "--", color="C0", lw=1, label="dissipated")
    axes[2].set_ylabel("energy per grain\nper cycle / $mg\\sigma$")
    axes[2].legend(fontsize=7, loc="best")
    if have_gamma:
        G = ts["amplitude"] * (2 * np.pi * ts["frequency"]) ** 2 / gravity
        axes[3].plot(c, G, "-", color="k", lw=1)
        axes[3].set_ylabel(r"$\Gamma = A(2\pi f)^2/g$")
    axes[-1].set_xlabel("cycle")
    for ax in axes:
        mark_stages(ax, stages, float(c[0]) - 1, float(c[-1]), vertical=True,
                    labels=(ax is axes[0]))
    fig.suptitle(f"time series per drive cycle ({N} grains)")
    fig.tight_layout()
    save(fig, os.path.join(out, "timeseries.png"), written)


# --- (e) hydrodynamic profiles ---------------------------------------------------------------
def pick_phases(h, n: int = 8) -> np.ndarray:
    filled = h.filled_phases()
    if len(filled) <= n:
        return filled
    return filled[np.unique(np.round(np.linspace(0, len(filled) - 1, n)).astype(int))]


def plot_hydro(hydro, stage_by_name, out: str, written) -> None:
    if not hydro:
        note("no /hydro groups: Fig. 5 profiles skipped")
        return
    for name, h in hydro.items():
        phases = pick_phases(h)
        if len(phases) == 0 or h.nu.size == 0:
            note(f"hydro/{name} holds no samples: skipped")
            continue
        occupied = np.flatnonzero(h.nu.max(axis=0) > 1e-3)
        zmax = float(h.z[occupied[-1]] + 2.0) if len(occupied) else float(h.z[-1])
        numax = float(h.nu.max()) * 1.1 or 1.0
        Tshow = np.where(h.nu >= NU_MIN_FOR_T, h.T / T_UNIT, np.nan)
        Tmax = np.nanmax(Tshow[phases]) if np.isfinite(Tshow[phases]).any() else 1.0
        ncol = min(4, len(phases))
        nrow = int(math.ceil(len(phases) / ncol))
        fig, axes = plt.subplots(nrow, ncol, figsize=(3.0 * ncol + 0.6, 2.6 * nrow + 0.8),
                                 squeeze=False, sharex=True, sharey=True)
        twins = []
        s = stage_by_name.get(name)
        for ax, p in zip(axes.flat, phases):
            if s is not None:  # the plate, at A (1 - cos 2 pi ft) above its lowest point
                ax.axvspan(0, s.A * (1 - math.cos(2 * math.pi * h.ft[p])), color="0.88", lw=0)
            ax.plot(h.z, h.nu[p], "-", color="k", lw=1.2)
            ax.set_xlim(0, zmax)
            ax.set_ylim(0, numax)
            t = ax.twinx()
            t.plot(h.z, Tshow[p], "--", color="C3", lw=1.1)
            t.set_ylim(0, Tmax * 1.1)
            twins.append(t)
            ax.set_title(f"ft = {h.ft[p]:.3f}", fontsize=9)
        for ax in axes.flat[len(phases):]:
            ax.set_visible(False)
        for t in twins:
            t.tick_params(labelsize=7, colors="C3")
        for ax in axes[:, 0]:
            ax.set_ylabel(r"$\nu$ (solid)")
        for row in range(nrow):  # the right-hand axis of the row's last panel in use
            used = [k for k in range(ncol) if row * ncol + k < len(phases)]
            twins[row * ncol + used[-1]].set_ylabel(r"$T_g\ /\ (g\sigma/50)$ (dashed)",
                                                    color="C3", fontsize=8)
        for ax in axes[-1, :]:
            ax.set_xlabel(r"$z\ /\ \sigma$ above the plate's lowest point")
        cond = f", Gamma = {s.Gamma:.3g}, f* = {s.fstar:.3g}" if s else ""
        empty = h.nu.shape[0] - len(h.filled_phases())
        fig.suptitle(f"hydro/{name}{cond}: volume fraction (solid, left) and granular "
                     f"temperature $T_g$ in units of $g\\sigma/50$ (dashed, right; where "
                     f"$\\nu \\geq {NU_MIN_FOR_T}$); grey: below the plate" + (f"\n{empty} of {h.nu.shape[0]} phase "
                                                         f"bins hold no snapshot" if empty else ""),
                     fontsize=8.5)
        fig.tight_layout()
        save(fig, os.path.join(out, f"fig5_hydro_{safe_name(name)}.png"), written)


# --- per-stage statistics, (f) amplitude vs Gamma, summary.csv -------------------------------
def stage_stats(stages, ts, st, n_frames: int) -> List[dict]:
    rows = []
    for s in stages:
        r = {"stage": s.index, "name": s.name, "Gamma": s.Gamma, "f": s.f, "fstar": s.fstar,
             "A": s.A, "cycles": s.cycles, "cycles_done": 0,
             "collisions_per_grain": math.nan, "rot_trans_ratio": math.nan,
             "amplitude_mean": math.nan, "amplitude_std": math.nan, "amplitude_frames": 0,
             "wavelength": math.nan, "pattern_wavelength": math.nan, "pattern": ""}
        if ts and "stage" in ts:
            m = ts["stage"].astype(int) == s.index
            r["cycles_done"] = int(m.sum())
            if m.any():
                r["collisions_per_grain"] = float(np.mean(ts["collisions_per_grain"][m]))
                r["rot_trans_ratio"] = float(np.mean(ts["rot_trans_ratio"][m]))
        if st is not None and len(st):
            idx = st.of_stage(s.index)[-n_frames:]
            if len(idx):
                amp = st["amplitude"][idx]
                r["amplitude_frames"] = len(idx)
                r["amplitude_mean"] = float(np.mean(amp))
                r["amplitude_std"] = float(np.std(amp, ddof=1)) if len(idx) > 1 else 0.0
                # The dominant mode's wavelength is discrete (L / m): take the most frequent,
                # ties going to the one with the larger summed amplitude.
                lam = np.round(st["wavelength"][idx], 9)
                counts = Counter(lam.tolist())
                r["wavelength"] = max(counts, key=lambda v: (counts[v], amp[lam == v].sum()))
                r["pattern_wavelength"] = float(np.mean(st["pattern_wavelength"][idx]))
                pats = Counter(int(p) for p in st["pattern"][idx])
                r["pattern"] = PATTERN_LABELS.get(pats.most_common(1)[0][0], "?")
        rows.append(r)
    return rows


SUFFIX = re.compile(r"^(.*)-([+-]?\d+(?:\.\d*)?(?:[eE][+-]?\d+)?)$")


def ramp_directions(rows: List[dict]) -> Dict[int, int]:
    """+1 (increasing Gamma) or -1 (decreasing) for the stages that belong in Fig. 1.

    Stages named "<prefix>-<value>" (as ramps are expanded) form groups of consecutive stages
    with the same prefix; a group whose Gamma changes is a Gamma ramp and all its stages take
    its direction. Without such groups every stage is used, its direction read from the change
    of Gamma from the previous stage (or to the next one)."""
    groups: List[List[dict]] = []
    for r in rows:
        m = SUFFIX.match(r["name"])
        prefix = m.group(1) if m else None
        if prefix is not None and groups and groups[-1][0]["_prefix"] == prefix:
            groups[-1].append(r)
        else:
            groups.append([r])
        r["_prefix"] = prefix
    out: Dict[int, int] = {}
    for g in groups:
        if g[0]["_prefix"] is None or len(g) < 2:
            continue
        d = np.sign(g[-1]["Gamma"] - g[0]["Gamma"])
        if d != 0:
            for r in g:
                out[r["stage"]] = int(d)
    for r in rows:
        r.pop("_prefix", None)
    if out:
        return out
    G = [r["Gamma"] for r in rows]
    prev = 1
    for i, r in enumerate(rows):
        d = np.sign(G[i] - G[i - 1]) if i > 0 else 0
        if d == 0 and i + 1 < len(rows):
            d = np.sign(G[i + 1] - G[i])
        prev = int(d) if d != 0 else prev
        out[r["stage"]] = prev
    return out


def plot_amplitude_vs_gamma(rows, n_frames: int, out: str, written) -> None:
    have = [r for r in rows if r["amplitude_frames"] > 0]
    if len({round(r["Gamma"], 9) for r in have}) < 2:
        note("fewer than two values of Gamma among the stages: Fig. 1 skipped")
        return
    dirs = ramp_directions(have)
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    for d, color, label in ((-1, "0.6", r"decreasing $\Gamma$"), (1, "k", r"increasing $\Gamma$")):
        br = [r for r in have if dirs.get(r["stage"]) == d]
        if not br:
            continue
        ax.errorbar([r["Gamma"] for r in br], [r["amplitude_mean"] for r in br],
                    yerr=[r["amplitude_std"] for r in br], fmt="o-", color=color, ms=4,
                    lw=1.2, capsize=3, label=label)
    ax.set_xlabel(r"$\Gamma$")
    ax.set_ylabel(r"amplitude of the most intense mode / $\sigma$")
    ax.set_ylim(bottom=0)
    fs = sorted({round(r["fstar"], 4) for r in have})
    frames = sorted({r["amplitude_frames"] for r in have})
    ax.set_title(f"mean $\\pm$ std over the last {n_frames} strobed frames of each stage "
                 f"(available: {frames[0]}" + (f"-{frames[-1]}" if frames[-1] != frames[0] else "")
                 + "); f* = "
                 + ", ".join(f"{v:g}" for v in fs), fontsize=8.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, os.path.join(out, "fig1_amplitude_vs_gamma.png"), written)


CSV_COLUMNS = ["stage", "name", "Gamma", "f", "fstar", "A", "cycles", "cycles_done",
               "collisions_per_grain", "rot_trans_ratio", "amplitude_mean", "amplitude_std",
               "amplitude_frames", "wavelength", "pattern_wavelength", "pattern"]


def write_summary(rows, path: str, written) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([(f"{r[c]:.6g}" if isinstance(r[c], float) else r[c]) for c in CSV_COLUMNS])
    written.append(path)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", help="an oscillon run directory")
    ap.add_argument("--out", help="where the PNG files go (default RUN_DIR/images)")
    ap.add_argument("--frames", type=int, default=10,
                    help="strobed frames at the end of each stage averaged for Fig. 1 and the "
                         "summary (default 10, as in the paper)")
    ap.add_argument("--results", choices=("auto", "results", "ckpt"), default="auto",
                    help="read results.h5 or its checkpoint copy results.h5.ckpt (auto: the "
                         "copy while the run is still running)")
    a = ap.parse_args(argv)

    run = RunDir(a.run_dir, results=a.results)
    out = a.out or run.file("images")
    os.makedirs(out, exist_ok=True)
    cfg = run.config
    system, output = cfg["system"], cfg.get("output", {})
    Lx, Ly, N = float(system["Lx"]), float(system["Ly"]), int(system["N"])
    gravity = float(system.get("gravity", 1.0))
    every = int(output.get("strobe_every", 2))
    stages = run.stages()
    stage_by_name = {s.name: s for s in stages}
    if run.results_path is None:
        note(f"{run.path} has no results.h5: only the summary from the configuration")
    elif run.results_path.endswith(".ckpt"):
        note(f"reading {run.results_path} (the run is still running)")

    ts = run.timeseries()
    st = run.strobe()
    hydro = run.hydro()
    written: List[str] = []
    plot_spacetime(st, stages, Lx, every, out, written)
    plot_f2_response(st, Lx, every, out, written)
    plot_column_density(st, stages, Lx, Ly, out, written)
    plot_amplitude(st, stages, out, written)
    plot_timeseries(ts, stages, N, gravity, out, written)
    plot_hydro(hydro, stage_by_name, out, written)
    rows = stage_stats(stages, ts, st, a.frames)
    plot_amplitude_vs_gamma(rows, a.frames, out, written)
    write_summary(rows, run.file("summary.csv"), written)
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
