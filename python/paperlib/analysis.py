"""Report time: digests -> the numbers and the figures of the report. Everything here reads
digests only (never a run directory); the numbers that compare runs (the Gamma_c ratio, friction
factors, ...) are made here, and in report.build_report (Fig. 3's mu_w threshold, the comparisons
with the paper)."""
from __future__ import annotations

import math
import os
from collections import Counter
import textwrap
import traceback
from typing import Dict, List, Optional, Tuple

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from oscillon_io import PATTERN_LABELS

from .common import DPI, finite, log, nan
from .digest import NU_T, bond_order, classify_frames, digest_walls, fig2_frames, local_wander, pattern_peaks
from .results import nan_for_null, read_digest, read_digest_arrays
from .runs import FIG3_MU_W, Run


# --- Fig. 1 (report time) --------------------------------------------------------------------
def amplitude_at_reduced(rows: List[dict], gc: float, eps: float, direction: int = 1,
                         key: str = "amp") -> float:
    """The mean amplitude (rows' `key`) at Gamma = gc (1 + eps), interpolated linearly between
    the stages of one branch (direction 1: increasing Gamma, -1: decreasing); nan outside the
    branch or where a stage lacks `key`."""
    up = sorted([r for r in rows if r["dir"] == direction and r["complete"]],
                key=lambda r: r["Gamma"])
    if any(key not in r for r in up):
        return nan()
    if not finite(gc) or len(up) < 2:
        return nan()
    g = np.array([r["Gamma"] for r in up])
    a = np.array([r[key] for r in up])
    x = gc * (1 + eps)
    if x < g[0] or x > g[-1]:
        return nan()
    return float(np.interp(x, g, a))


def report_fig1(digests: Dict[str, dict]) -> dict:
    """The two branches' onsets (from their digests) compared: the Gamma_c ratio, the amplitude
    ratio at equal reduced Gamma, the amplitudes at a common Gamma."""
    branches = {v: dg["analysis"] for v, dg in digests.items()}
    res = {"n_frames": next(iter(branches.values()))["n_frames"], "branches": branches}
    fr, fl = res["branches"].get("frictional"), res["branches"].get("frictionless")
    res["ratio"] = res["ratio_err"] = nan()
    res["amp_ratio"] = {}
    if fr and fl and finite(fr["Gamma_c"]) and finite(fl["Gamma_c"]):
        r = fl["Gamma_c"] / fr["Gamma_c"]
        res["ratio"] = r
        res["ratio_err"] = r * math.hypot(fl["Gamma_c_err"] / fl["Gamma_c"],
                                          fr["Gamma_c_err"] / fr["Gamma_c"])
        for eps in (0.1, 0.2, 0.3):
            a_fr = amplitude_at_reduced(fr["rows"], fr["Gamma_c"], eps)
            a_fl = amplitude_at_reduced(fl["rows"], fl["Gamma_c"], eps)
            if finite(a_fr) and finite(a_fl) and a_fr > 0:
                res["amp_ratio"][f"{eps:.1f}"] = {"frictional": a_fr, "frictionless": a_fl,
                                                  "ratio": a_fl / a_fr}
            # the same on the decreasing branches (the same Gamma_c), and on the mass profile
            # (amp_mass: the y-averaged column density's most intense mode over its mean), for
            # comparison
            for out_key, direction, key in (("amp_ratio_down", -1, "amp"),
                                            ("amp_ratio_mass", 1, "amp_mass"),
                                            ("amp_ratio_mass_down", -1, "amp_mass")):
                c_fr = amplitude_at_reduced(fr["rows"], fr["Gamma_c"], eps, direction, key)
                c_fl = amplitude_at_reduced(fl["rows"], fl["Gamma_c"], eps, direction, key)
                if finite(c_fr) and finite(c_fl) and c_fr > 0:
                    res.setdefault(out_key, {})[f"{eps:.1f}"] = {
                        "frictional": c_fr, "frictionless": c_fl, "ratio": c_fl / c_fr}
    # Amplitudes at a common Gamma (the quick mode's weaker fact).
    res["common"] = {}
    if fr and fl:
        for g in sorted({r["Gamma"] for r in fr["rows"]} & {r["Gamma"] for r in fl["rows"]}):
            a = [r["amp"] for r in fr["rows"] if r["Gamma"] == g and r["complete"]]
            b = [r["amp"] for r in fl["rows"] if r["Gamma"] == g and r["complete"]]
            if a and b:
                res["common"][f"{g:g}"] = {"frictional": float(np.mean(a)),
                                           "frictionless": float(np.mean(b))}
    return res


def plot_fig1(res: dict, path: str) -> bool:
    br = res["branches"]
    if not br:
        return False
    fig, axes = plt.subplots(1, len(br), figsize=(5.2 * len(br), 4.2), squeeze=False)
    for ax, (variant, b) in zip(axes[0], sorted(br.items())):
        for d, color, label in ((-1, "0.6", r"decreasing $\Gamma$"), (1, "k", r"increasing $\Gamma$")):
            rr = sorted([r for r in b["rows"] if r["dir"] == d], key=lambda r: r["Gamma"])
            if rr:
                ax.errorbar([r["Gamma"] for r in rr], [r["amp"] for r in rr],
                            yerr=[r["amp_std"] for r in rr], fmt="o-", color=color, ms=4,
                            lw=1.2, capsize=3, label=label)
        if finite(b["threshold"]):
            ax.axhline(b["threshold"], color="C0", lw=0.8, ls=":",
                       label=f"threshold 3 a_flat = {b['threshold']:.2f}")
        if finite(b["Gamma_c"]):
            ax.axvline(b["Gamma_c"], color="C3", lw=0.8, ls="--",
                       label=rf"$\Gamma_c$ = {b['Gamma_c']:.2f}")
        ax.set_xlabel(r"$\Gamma$")
        ax.set_ylabel(r"amplitude of the most intense mode / $\sigma$")
        ax.set_ylim(bottom=0)
        ax.set_title(f"{variant}: mean $\\pm$ std over the last {res['n_frames']} f/2 frames",
                     fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --- Fig. 2 (report time) --------------------------------------------------------------------
def fig2_local_wander(dg: dict, arrays: Dict[str, np.ndarray], res: dict) -> dict:
    """local_wander before and after the switch, from the digest's strobe/profile, about the
    dominant mode of the frames before it; and their ratio, with the sd among the windows after
    the switch as the uncertainty of one window on both sides."""
    if "strobe/profile" not in arrays or not res.get("before"):
        return {}
    frames = fig2_frames(arrays["strobe/stage"].astype(int), dg["stages"][0]["index"],
                         dg["stages"][1]["index"])
    profile = arrays["strobe/profile"].astype(float)
    out = {key: local_wander(profile[idx], float(dg["Lx"]), int(res["before"]["m"]))
           for key, idx in zip(("before", "after"), frames)}
    b, a = out["before"], out["after"]
    if b and a and b["mean"] > 0:
        sd = a["sd"] if finite(a["sd"]) else nan()
        out["ratio"] = a["mean"] / b["mean"]
        out["ratio_err"] = out["ratio"] * math.hypot(sd / math.sqrt(len(b["rms"])) / b["mean"],
                                                     sd / math.sqrt(len(a["rms"])) / a["mean"])
    return out


def plot_fig2(dg: dict, arrays: Dict[str, np.ndarray], res: dict, path: str) -> bool:
    """The space-time diagram from the digest's strobe/profile, with the peak positions of the
    digest's analysis (res)."""
    if "strobe/profile" not in arrays or len(arrays["strobe/cycle"]) < 2:
        return False
    profile = arrays["strobe/profile"].astype(float)
    stages = dg["stages"]
    Lx = float(dg["Lx"])
    t = arrays["strobe/cycle"].astype(int) - stages[1]["first_cycle"]
    frames = dict(zip(("before", "after"), fig2_frames(arrays["strobe/stage"].astype(int),
                                                       stages[0]["index"], stages[1]["index"])))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 6), gridspec_kw={"width_ratios": [3, 1.4]},
                                  sharey=True)
    dt = float(np.median(np.diff(t)))
    ax.imshow(profile, cmap="gray", aspect="auto", interpolation="nearest",
              extent=[0, Lx, t[-1] + dt / 2, t[0] - dt / 2])
    ax.axhline(0, color="w", ls="--", lw=1.2)
    ax.set_xlabel(r"$x\ /\ \sigma$")
    ax.set_ylabel(r"$t\ /\ T$ (friction removed at $t = 0$)")
    ax.set_title("f/2-strobed y-averaged column density (white = more grains)", fontsize=9)
    for key, color in (("before", "k"), ("after", "C3")):
        w = res.get(key) or {}
        if not w:
            continue
        x = np.asarray(w["x"])
        ax2.plot(x - x.mean(), t[frames[key]], "-", color=color, lw=1,
                 label=f"{key}: rms step {w['rms_step']:.2f}$\\sigma$/frame")
    ax2.axhline(0, color="0.5", ls="--", lw=0.8)
    ax2.set_xlabel(r"peak position $-$ its mean / $\sigma$")
    ax2.set_title("dominant mode's phase as a position", fontsize=9)
    ax2.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --- Sec. IV C (report time) -----------------------------------------------------------------
# (condition, variant) -> (collisions per grain per cycle, E_rot/E_trans) as printed in Sec. IV C
SEC4C_PAPER = {("a", "frictional"): (204, 0.029), ("b", "frictional"): (89, 0.044),
               ("a", "frictionless"): (99, None), ("b", "frictionless"): (44, None),
               ("a", "frictionless-e05"): (203, None), ("b", "frictionless-e05"): (100, None)}


def report_sec4c(digests: Dict[str, dict]) -> dict:
    """The runs next to the paper's numbers; which count the paper's are (the closer one); the
    factor by which friction raises the collision rate at equal e0."""
    res = {"runs": {}}
    for variant, dg in digests.items():
        p = SEC4C_PAPER.get(tuple(variant.split(":")), (None, None))
        res["runs"][variant] = {**dg["analysis"], "paper_collisions": p[0], "paper_ratio": p[1]}
    # Which definition is closer to the paper's numbers: mean |log(ours / paper)|.
    dev = {}
    for key in ("participations", "events"):
        d = [abs(math.log(r[key] / r["paper_collisions"])) for r in res["runs"].values()
             if r["paper_collisions"] and finite(r[key]) and r[key] > 0]
        dev[key] = float(np.mean(d)) if d else nan()
    res["log_dev"] = dev
    res["closer"] = (min(dev, key=lambda k: dev[k]) if all(finite(v) for v in dev.values())
                     else "")
    # Friction raises the collision rate at equal e0 (fact a).
    res["friction_factor"] = {}
    for cond in ("a", "b"):
        fr, fl = res["runs"].get(f"{cond}:frictional"), res["runs"].get(f"{cond}:frictionless")
        if fr and fl and fl["events"] > 0:
            res["friction_factor"][cond] = {
                "frictional": fr["events"], "frictionless": fl["events"],
                "factor": fr["events"] / fl["events"],
                "factor_err": fr["events"] / fl["events"] * math.hypot(
                    fr["events_err"] / fr["events"], fl["events_err"] / fl["events"])}
    return res


def plot_sec4c(res: dict, path: str) -> bool:
    rr = res.get("runs", {})
    if not rr:
        return False
    keys = sorted(rr, key=lambda k: (k.split(":")[0], ["frictional", "frictionless",
                                                         "frictionless-e05"].index(k.split(":")[1])))
    fig, ax = plt.subplots(figsize=(8.5, 4.2))
    x = np.arange(len(keys))
    w = 0.27
    ax.bar(x - w, [rr[k]["paper_collisions"] or 0 for k in keys], w, color="0.75", label="paper")
    ax.bar(x, [rr[k]["events"] for k in keys], w, yerr=[rr[k]["events_err"] for k in keys],
           color="k", label="ours: (pair + plate + wall)/N  (collision events per grain)")
    ax.bar(x + w, [rr[k]["participations"] for k in keys], w,
           yerr=[rr[k]["participations_err"] for k in keys], color="C0",
           label="ours: (2 pair + plate + wall)/N  (collisions a grain takes part in)")
    ax.set_xticks(x)
    ax.set_xticklabels([k.replace(":", "\n").replace("-e05", "\ne0=0.5") for k in keys], fontsize=8)
    ax.set_ylabel("collisions per grain per cycle")
    ax.set_title("Sec. IV C: (a) Gamma = 3.0, f* = 0.27; (b) Gamma = 3.0, f* = 0.44", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --- Fig. 5 (report time) --------------------------------------------------------------------
FIG5_PHASES = (0.05, 0.15, 0.23, 0.30, 0.40, 0.60, 0.80)


def report_fig5(digests: Dict[str, dict]) -> dict:
    return {"runs": {v: dg["analysis"] for v, dg in digests.items()}}


def plot_fig5(hydro: Dict[str, Dict[str, np.ndarray]], res: dict, path: str,
              path_rate: str) -> List[str]:
    """hydro: variant -> the arrays of its digest.h5 (hydro/z, ft, nu, T)."""
    written = []
    order = [v for v in ("frictionless", "frictional") if v in res.get("runs", {})]
    if not order:
        return written
    ncol = len(FIG5_PHASES)
    fig, axes = plt.subplots(len(order), ncol, figsize=(2.2 * ncol + 0.8, 2.7 * len(order) + 0.6),
                             squeeze=False, sharex=True)
    for row, variant in enumerate(order):
        r = res["runs"][variant]
        h = hydro.get(variant, {})
        if "hydro/nu" not in h:
            continue
        z, ft, nu, T = (h[f"hydro/{k}"].astype(float) for k in ("z", "ft", "nu", "T"))
        occ = np.flatnonzero(nu.max(axis=0) > 1e-3)
        zmax = float(z[occ[-1]] + 2) if len(occ) else float(z[-1])
        for col, ftw in enumerate(FIG5_PHASES):
            ax = axes[row, col]
            p = int(np.argmin(np.abs(((ft - ftw + 0.5) % 1) - 0.5)))
            ax.axvspan(0, r["A"] * (1 - math.cos(2 * math.pi * ft[p])), color="0.88", lw=0)
            ax.plot(z, nu[p], "-", color="k", lw=1.1)
            ax.set_ylim(0, 0.75)
            ax.set_xlim(0, zmax)
            t = ax.twinx()
            t.plot(z, np.where(nu[p] >= NU_T, 50 * T[p], np.nan), "--", color="C3", lw=1)
            t.set_ylim(0, max(1.0, r.get("T_max", 1.0)) * 1.05)
            t.tick_params(labelsize=6, colors="C3")
            ax.tick_params(labelsize=7)
            ax.set_title(f"({'a' if variant == 'frictionless' else 'b'}) ft = {ft[p]:.2f}",
                         fontsize=8)
            if col == 0:
                ax.set_ylabel(rf"{variant}: $\nu$", fontsize=8)
            if row == len(order) - 1:
                ax.set_xlabel(r"$z/\sigma$", fontsize=8)
    fig.suptitle(r"Fig. 5: volume fraction $\nu$ (solid) and $T_g$ in units of $g\sigma/50$ "
                 r"(dashed, red axis, where $\nu \geq$ " + f"{NU_T:g}) vs height above the plate's "
                 "lowest point; grey: below the plate", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    written.append(path)
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for variant, color in (("frictionless", "C0"), ("frictional", "k")):
        r = res["runs"].get(variant)
        if not r:
            continue
        ft = np.array(r["ft_bins"])
        o = np.argsort(ft)
        ax.plot(ft[o], np.array(r["rate"])[o], "o-", ms=3, color=color, lw=1, label=variant)
        if finite(r["impact_ft"]):
            ax.axvline(r["impact_ft"], color=color, ls="--", lw=0.8)
    ax.set_xlabel(r"$ft$ ($ft = 0$: plate at its lowest point)")
    ax.set_ylabel("plate collisions per grain per bin")
    ax.set_title("impact: where the plate collision rate rises after the flight (dashed: "
                 "half-maximum crossing)", fontsize=8.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path_rate, dpi=DPI)
    plt.close(fig)
    written.append(path_rate)
    return written


# --- Figs. 3 and 4 (report time) -------------------------------------------------------------
# Fig. 3's order: the local square order psi4 loc of the peaks (bond_order) between its two
# references, uncorrelated points (the Rayleigh mean of |the mean of 4 random unit phasors|,
# sqrt(pi/16) = 0.44) and a perfect lattice (1). A preparation is square-ordered at or above
# halfway between them; a continuation keeps its preparation's order while it stays above
# halfway between random and that preparation's own value at t = 0.
RANDOM_PSI4 = math.sqrt(math.pi / 16)
ORDERED_PSI4 = (1 + RANDOM_PSI4) / 2
FIG3_PREPARATION = {"walls-b": "walls-squares", "smoothwalls-b": "smoothwalls-squares"}  # else squares


def order_kept(prep: dict, cont: dict) -> dict:
    """A Fig. 3 continuation against its preparation (both pattern_summary results): ref = the
    preparation's mean psi4 loc over its last 5 frames (t = 0), late = the continuation's
    second-half mean, kept = (late - random) / (ref - random), and t_lost = the first frame below
    halfway, random + (ref - random) / 2, from which on most of the next 5 frames are below too;
    t_decline the same a tenth of the way down (ref - (ref - random) / 10): when the fall began."""
    y_p = np.asarray((prep.get("order") or {}).get("psi4_local", []), float)
    y_p = y_p[np.isfinite(y_p)][-5:]
    ref = float(np.mean(y_p)) if len(y_p) else nan()
    late = cont.get("psi4_local", nan())
    res = {"ref": ref, "late": late, "kept": nan(), "t_lost": nan(), "t_decline": nan(),
           "ordered": None}
    if not (finite(ref) and ref - RANDOM_PSI4 > 0.05 and finite(late)):
        return res  # no order to keep (or none measured)
    res["kept"] = (late - RANDOM_PSI4) / (ref - RANDOM_PSI4)
    res["ordered"] = bool(res["kept"] >= 0.5)
    o = cont.get("order") or {}
    y, t = np.asarray(o.get("psi4_local", []), float), o.get("t", [])
    for key, fraction_left in (("t_lost", 0.5), ("t_decline", 0.9)):
        below = y < RANDOM_PSI4 + fraction_left * (ref - RANDOM_PSI4)
        for j in range(len(y)):
            w = below[j:j + 5]
            if below[j] and len(w) >= 3 and np.mean(w) > 0.5:
                res[key] = float(t[j])
                break
    return res


def report_patterns(digests: Dict[str, dict], labels: Optional[Dict[str, List[dict]]] = None) -> dict:
    """Figs. 3 and 4: every case's pattern summary (the friction threshold and the comparisons
    are drawn from them in build_report); a run not finished yet is marked "partial" (its
    cycles done and state): it is shown, and given no verdict. labels: per run name, the
    classifier's labels of its snapshots (snapshot_labels): "snapshots" lists them (t, label,
    confidence) and "majority_snapshots" is the majority label of those at t >= 0 in the
    second half of the snapshots' times ("mixed" without a majority)."""
    out = {}
    for v, dg in digests.items():
        a = dg.get("analysis")
        if a and dg.get("state") != "finished":
            a = {**a, "partial": f"{dg.get('cycles_done', '?')}/{dg.get('cycles', '?')} cycles, "
                                 f"{dg.get('state', '?')}"}
        snaps = (labels or {}).get(dg.get("name", ""))
        if a is not None and snaps:
            a = {**a, "snapshots": snaps}
            ts = [x["t"] for x in snaps]
            late = [x["label"] for x in snaps if x["t"] >= 0 and x["t"] >= max(ts) / 2]
            top = Counter(late).most_common(1)
            a["majority_snapshots"] = top[0][0] if top and 2 * top[0][1] > len(late) else "mixed"
        out[v] = a
    return out


def snapshot_labels(binary: Optional[str], digests: Dict[str, dict], arrays) -> Dict[str, List[dict]]:
    """Per run with snapshots/column_density in its digest.h5: the label of each snapshot by the
    one classifier (`oscillon classify`, digest.classify_frames), with its time t. Empty when
    the binary is not there (the report then says so)."""
    out: Dict[str, List[dict]] = {}
    if not binary or not os.access(binary, os.X_OK):
        return out
    for dg in digests.values():
        a = arrays(dg)
        if "snapshots/column_density" not in a:
            continue
        rows = classify_frames(binary, a["snapshots/column_density"], float(dg["Lx"]), float(dg["Ly"]),
                               digest_walls(dg))
        out[dg["name"]] = [{"t": int(t), "label": r["label"], "confidence": r["confidence"],
                            "reason": r["reason"]} for t, r in zip(a["snapshots/t"], rows)]
    return out


def plot_order(digests: Dict[str, dict], path: str, title: str) -> bool:
    """The local square order (bond_order of the peaks, m = 4) of every case against time: the
    preparations (t < 0, time counted back from their end) and the continuations (t >= 0)."""
    series = [(v, dg["analysis"]["order"]) for v, dg in sorted(digests.items())
              if (dg.get("analysis") or {}).get("order", {}).get("psi4_local")]
    if not series:
        return False
    fig, ax = plt.subplots(figsize=(8.5, 4.4))
    for n, (v, o) in enumerate(series):
        t = np.asarray(o["t"], float)
        y = np.asarray(o["psi4_local"], float)
        prep = v.endswith("squares") or v.startswith("flat")
        if prep:  # t < 0: the preparation ends where the continuations begin
            t = t - (t[-1] + 2)
        ax.plot(t, y, "-" if not prep else "--", lw=1.2 if v in ("a", "b", "c", "squares") else 0.8,
                color=f"C{n % 10}", label=v)
    ax.axvline(0, color="0.5", lw=0.8, ls=":")
    ax.axhline(math.sqrt(math.pi / 16), color="0.6", lw=0.8, ls=":",
               label="random points (0.44)")
    ax.set_ylim(0, 1)
    ax.set_xlabel(r"$t\ /\ T$ (t = 0: the continuations start)")
    ax.set_ylabel(r"local square order $\langle|\psi_4|\rangle$ of the peaks")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncol=3, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


def plot_stripes(osc: dict, arrays: Dict[str, np.ndarray], path: str) -> bool:
    """Fig. 4(b)'s stripes: the dominant mode's amplitude (over its second-half median) and its
    position along k against time since the switch, the part where the stripes have formed
    marked (stripe_oscillation's arrays)."""
    if "stripes/t" not in arrays or not osc:
        return False
    t = arrays["stripes/t"].astype(float)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8.5, 5.2), sharex=True)
    a1.plot(t, arrays["stripes/amplitude"], "-o", ms=2.5, lw=1, color="C0")
    a1.axhline(0.5, color="0.6", lw=0.8, ls=":", label="half the formed amplitude")
    a1.set_ylabel("mode amplitude / formed")
    a1.legend(fontsize=7, loc="upper left")
    a2.plot(t, arrays["stripes/x"], "-o", ms=2.5, lw=1, color="C1")
    a2.set_ylabel(r"mode position along $k$ / $\sigma$")
    a2.set_xlabel(r"$t\ /\ T$ since the switch (f/2-strobed frames)")
    for ax in (a1, a2):
        ax.axvspan(osc.get("formed_t", t[0]), t[-1], color="0.92", lw=0)
    a1.set_title(f"Fig. 4(b): the stripes' mode (λ = {osc['wavelength']:.1f}σ); shaded: formed, where "
                 f"the position's oscillation is fitted\n(rms {osc['rms_displacement']:.2f}σ about "
                 "a quadratic drift). Paper: the peaks' positions oscillate, period ≈ 40T", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


def snapshot_grid(rows: List[Tuple[str, dict, Dict[str, np.ndarray]]], path: str, title: str,
                  local_order: bool = False, labels: Optional[Dict[str, List[dict]]] = None) -> bool:
    """rows: (label, digest, the arrays of its digest.h5): one row of panels per run, one panel
    per frame of its snapshots/*, titled with its time, its pattern label and confidence by the
    classifier (labels, snapshot_labels; without them the label the run recorded) and, as
    evidence, the global psi4 or (local_order) the local square order of its peaks where the
    digest has it."""
    rows = [r for r in rows if "snapshots/column_density" in r[2]]
    if not rows:
        return False
    ncol = max(len(a["snapshots/t"]) for _, _, a in rows)
    fig, axes = plt.subplots(len(rows), ncol, figsize=(2.3 * ncol, 2.4 * len(rows) + 0.5),
                             squeeze=False)
    for i, (label, dg, a) in enumerate(rows):
        Lx, Ly = float(dg["Lx"]), float(dg["Ly"])
        n = len(a["snapshots/t"])
        order = (dg.get("analysis") or {}).get("order") or {}
        local = dict(zip(order.get("t", []), order.get("psi4_local", [])))
        for j in range(ncol):
            ax = axes[i, j]
            ax.set_xticks([])
            ax.set_yticks([])
            if j >= n:
                ax.set_visible(False)
                continue
            ax.imshow(a["snapshots/column_density"][j].astype(float), cmap="gray", origin="lower",
                      extent=[0, Lx, 0, Ly], interpolation="nearest")
            t = int(a["snapshots/t"][j])
            loc = local.get(t) if local_order else None
            lam = (dg.get("analysis") or {}).get("pattern_wavelength")
            if local_order and loc is None and finite(lam) and lam > 0:
                # a frame the order series leaves out (a continuation's t = 0: its preparation's
                # last state): the same measure, at the run's mean wavelength
                walls = "xy" if "walls" in str(dg.get("variant", "")) else "none"  # FIG3_WALLS
                loc = bond_order(pattern_peaks(a["snapshots/column_density"][j].astype(float), Lx,
                                               Ly, lam), Lx, Ly, 4, walls, lam)
            snaps = (labels or {}).get(dg.get("name", ""))
            lab = (f"{snaps[j]['label']} {snaps[j]['confidence']:.2f}" if snaps and j < len(snaps)
                   else PATTERN_LABELS.get(int(a["snapshots/pattern"][j]), "?") + " (run)")
            if loc is not None and finite(loc):  # Fig. 3's local measure, as evidence
                ax.set_title(f"t = {t}T: {lab}\n[local square order {loc:.2f}]", fontsize=7)
            else:
                ax.set_title(f"t = {t}T: {lab}\n[global psi4 {float(a['snapshots/psi4'][j]):.2f}]",
                             fontsize=7)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
    lines = textwrap.wrap(title, 26 * ncol)
    fig.suptitle("\n".join(lines), fontsize=9)
    # the panels below the title: ~0.17 inch per title line and a margin
    fig.tight_layout(rect=(0, 0, 1, 1 - (0.12 + 0.17 * len(lines)) / fig.get_figheight()))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --- all of it -------------------------------------------------------------------------------
def load_digests(runs: List[Run], results: str) -> Dict[str, dict]:
    """The digests of the runs that have one, their analyses with NaN where JSON has null."""
    out = {}
    for r in runs:
        dg = read_digest(results, r.name)
        if dg is None:
            continue
        if dg.get("analysis") is not None:
            dg["analysis"] = nan_for_null(dg["analysis"])
        out[r.name] = dg
    return out


def run_summary(dg: Optional[dict]) -> dict:
    """A digest's facts for the Runs table (results["info"])."""
    if not dg:
        return {}
    info = {k: dg.get(k) for k in ("N", "Lx", "Ly", "H", "cycles", "cycles_done", "wall_s")}
    info["collisions"] = dg["collisions"] if finite(dg.get("collisions")) else nan()
    info["version"] = f"{dg.get('oscillon_version', '?')} ({dg.get('git_commit', '?')})"
    return info


def analyse(runs: List[Run], digests: Dict[str, dict], results_dir: str,
            fig_dir: str, binary: Optional[str] = None) -> Tuple[dict, Dict[str, str]]:
    """The report's numbers and figures, from the digests alone (and the oscillon binary, whose
    `classify` labels the digests' snapshots: the one pattern classifier)."""
    results = {"info": {r.name: run_summary(digests.get(r.name)) for r in runs}}
    by_role: Dict[str, Dict[str, dict]] = {}
    for r in runs:
        dg = digests.get(r.name)
        if dg and dg.get("analysis_error"):
            results.setdefault("analysis_errors", {})[r.name] = dg["analysis_error"]
        if dg and dg.get("analysis") is not None:
            by_role.setdefault(r.role, {})[r.variant or r.name] = dg
    arrays = lambda dg: read_digest_arrays(results_dir, dg["name"])  # noqa: E731
    os.makedirs(fig_dir, exist_ok=True)
    labels = snapshot_labels(binary, {d["name"]: d for r in ("fig3", "fig4") for d in by_role.get(r, {}).values()},
                             arrays)
    results["snapshot_labels_by"] = "oscillon classify" if labels else ""
    figs: Dict[str, str] = {}

    def do_fig1(dg):
        results["fig1"] = report_fig1(dg)
        p = os.path.join(fig_dir, "fig1_amplitude_vs_gamma.png")
        if plot_fig1(results["fig1"], p):
            figs["fig1"] = p

    def do_fig2(dg):
        results["fig2"] = dict(dg["fig2"]["analysis"] or {})
        if results["fig2"]:
            results["fig2"]["local"] = fig2_local_wander(dg["fig2"], arrays(dg["fig2"]),
                                                         results["fig2"])
        p = os.path.join(fig_dir, "fig2_spacetime.png")
        if results["fig2"] and plot_fig2(dg["fig2"], arrays(dg["fig2"]), results["fig2"], p):
            figs["fig2"] = p

    def do_sec4c(dg):
        results["sec4c"] = report_sec4c(dg)
        p = os.path.join(fig_dir, "sec4c_collisions.png")
        if plot_sec4c(results["sec4c"], p):
            figs["sec4c"] = p

    def do_fig5(dg):
        results["fig5"] = report_fig5(dg)
        w = plot_fig5({v: arrays(d) for v, d in dg.items()}, results["fig5"],
                      os.path.join(fig_dir, "fig5_hydro.png"),
                      os.path.join(fig_dir, "fig5_impact_rate.png"))
        for p in w:
            figs["fig5" if p.endswith("hydro.png") else "fig5_rate"] = p

    def grid(dg, key, file, title, cases):
        rows = [(label, dg[v], arrays(dg[v])) for v, label in cases if v in dg]
        p = os.path.join(fig_dir, file)
        if snapshot_grid(rows, p, title, local_order=key.startswith("fig3"), labels=labels):
            figs[key] = p

    def box(key, dg):  # the system of a figure's runs, for its heading
        sizes = sorted({(d["N"], d["Lx"], d["Ly"]) for d in dg.values() if d.get("N")})
        results.setdefault("boxes", {})[key] = "; ".join(
            f"{n:,} grains in {lx:g}σ × {ly:g}σ" for n, lx, ly in sizes)

    def do_fig3(dg):
        results["fig3"] = report_patterns(dg, labels)
        box("fig3", dg)
        grid(dg, "fig3", "fig3_column_density.png", "Fig. 3: column density (white = more grains); "
             "t = 0: (b) mu_w = 0, (c) mu_w = 0 and e0_w = 0.5, (a) unchanged",
             (("squares", "t < 0: squares"), ("a", "(a)"), ("b", "(b)"), ("c", "(c)")))
        grid(dg, "fig3_threshold", "fig3_threshold.png", "Fig. 3 text: the plate's friction mu_w "
             "lowered at t = 0 (e0_w = 0.7; then mu_w = 0 with e0_w = 0.1, and mu_g = mu_w = 0)",
             [(f"mu{mu}", f"mu_w = {mu}") for mu in FIG3_MU_W] + [("e0w0.1", "e0_w = 0.1"),
                                                                   ("nofriction", "mu_g = mu_w = 0")])
        grid(dg, "fig3_sidewalls", "fig3_sidewalls.png", "Fig. 3 text: rigid sidewalls, squares "
             "grown (t < 0), then mu_w = 0 at t = 0",
             (("walls-squares", "frictional walls\nt < 0"), ("walls-b", "frictional walls\nmu_w = 0"),
              ("smoothwalls-squares", "frictionless walls\nt < 0"),
              ("smoothwalls-b", "frictionless walls\nmu_w = 0")))
        p = os.path.join(fig_dir, "fig3_order.png")
        if plot_order(dg, p, "Fig. 3: local square order of the pattern's peaks (1: every peak "
                      "has four neighbours at right angles)"):
            figs["fig3_order"] = p

    def do_fig4(dg):
        results["fig4"] = report_patterns(dg, labels)
        box("fig4", dg)
        grid(dg, "fig4", "fig4_column_density.png",
             "Fig. 4: frictionless grains, column density after the switch at t = 0",
             [(v, f"({v})") for v in "abc"])
        grid(dg, "fig4_e03", "fig4_e03.png", "Fig. 4 with e0 = 0.3 for grains and plate, after "
             "the switch at t = 0", [(f"{v}-e03", f"({v}) e0 = 0.3") for v in "abc"])
        if "b" in dg:
            p = os.path.join(fig_dir, "fig4_stripes.png")
            if plot_stripes((dg["b"].get("analysis") or {}).get("oscillation") or {}, arrays(dg["b"]), p):
                figs["fig4_stripes"] = p

    for name, fn in (("fig1", do_fig1), ("fig2", do_fig2), ("sec4c", do_sec4c), ("fig5", do_fig5),
                     ("fig3", do_fig3), ("fig4", do_fig4)):
        if name not in by_role:
            continue
        try:
            fn(by_role[name])
        except Exception as exc:  # one analysis failing must not lose the report
            traceback.print_exc()
            log(f"note   analysis of {name} failed: {exc}")
            results.setdefault("analysis_errors", {})[name] = str(exc)
    return results, figs
