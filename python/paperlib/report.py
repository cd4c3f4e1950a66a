"""The report: paper/REPORT.md (the paper's values next to ours, every figure, the Runs table)
and the quick mode's facts."""
from __future__ import annotations

import datetime
import math
import os
from typing import Dict, List, Optional, Tuple

import numpy as np

from .analysis import FIG3_PREPARATION, ORDERED_PSI4, RANDOM_PSI4, order_kept
from .common import PAPER, finite, nan
from .digest import RULE_GAMMA_C, pattern_wavelength
from .pipeline import Pipeline
from .runs import FIG3_MU_W, Run


def fmt(x, nd=3, err=None) -> str:
    if not finite(x):
        return "—"
    if abs(x) < 1e-12:
        return "0"
    s = f"{x:.{nd}g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"
    if finite(err):
        s += f" ± {err:.{max(1, nd - 1)}g}"
    return s


def fnum(x, digits=2) -> str:
    return f"{x:.{digits}f}" if finite(x) else "—"


def fbox(x) -> str:  # a box side: 200, 10.05
    return f"{x:.6g}" if finite(x) else "—"


class Report:
    def __init__(self):
        self.lines: List[str] = []
        self.comparisons: List[dict] = []
        self.disagree: List[str] = []

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def compare(self, what: str, paper: str, ours: str, agree: Optional[bool], note: str = "",
                tol: str = "") -> None:
        self.comparisons.append({"what": what, "paper": paper, "ours": ours, "agree": agree,
                                 "note": note, "tol": tol})
        if agree is False:
            self.disagree.append(f"{what}: paper {paper}, ours {ours}" + (f" — {note}" if note else ""))


def within(ours: float, paper: float, rel: float, err: float = 0.0) -> Optional[bool]:
    if not finite(ours) or not finite(paper):
        return None
    return abs(ours - paper) <= rel * abs(paper) + (2 * err if finite(err) else 0.0)


def pipeline_wall_text(pipe: "Pipeline", wall: float) -> str:
    """This invocation's wall time, and that of the invocations that ran oscillon processes."""
    hist = [h for h in pipe.timings.get("_pipeline", []) if h.get("processes")]
    this = f"Wall time of this invocation of the pipeline: {wall:.0f} s ({wall / 60:.1f} min)"
    if pipe.started:
        return this + (f", which started {pipe.started} oscillon processes (runs finished in an "
                       "earlier invocation are skipped and not counted).")
    if hist:
        h = hist[-1]
        return (this + f", starting no run (all were there). The last invocation that ran "
                f"oscillon ({h['ended']}, {h['processes']} processes) took {h['wall_s']:.0f} s "
                f"({h['wall_s'] / 60:.1f} min); all invocations together "
                f"{sum(x['wall_s'] for x in hist):.0f} s.")
    return this + "."


# The order of the cases in the Fig. 3 and Fig. 4 tables: as the paper tells them.
CASE_ORDER = ("squares", "a", "b", "c", *(f"mu{mu}" for mu in FIG3_MU_W), "e0w0.1", "nofriction",
              "walls-squares", "walls-b", "smoothwalls-squares", "smoothwalls-b",
              "flat-e03", "a-e03", "b-e03", "c-e03")


def case_order(v: str) -> Tuple[int, str]:
    return (CASE_ORDER.index(v) if v in CASE_ORDER else len(CASE_ORDER), v)


def fig3_order_section(f: Dict[str, dict], paper_text: Dict[str, str], R: "Report") -> List[str]:
    """Fig. 3's verdicts from the local square order (order_kept): the table, the comparisons
    with the paper (squares at t = 0; kept in (a), lost in (b), (c), e0_w = 0.1, mu_g = mu_w = 0
    and with sidewalls; lost within ~20 cycles in (b), (c)) and the friction threshold of the mu_w scan."""
    sec = ["", f"Local square order (ψ4 loc; random points {RANDOM_PSI4:.2f}, a perfect lattice 1). "
           f"A preparation is square-ordered at ψ4 loc ≥ {ORDERED_PSI4:.2f} (halfway); a "
           "continuation keeps the order when kept = (late − 0.44)/(t = 0 − 0.44) ≥ 0.5, and "
           "loses it at the first frame below halfway from which on most of the next 5 are below too; "
           "its fall begins at the first such frame a tenth of the way down.", "",
           "| case | paper | ψ4 loc at t = 0 (its preparation's last 5 frames) | ψ4 loc, 2nd half | "
           "kept | fall begins | order lost at | verdict |", "|---|---|---|---|---|---|---|---|"]
    verdict = {}

    def cycles(x):
        return fnum(x, 0) + "T" if finite(x) else "—"
    for prep in ("squares", "walls-squares", "smoothwalls-squares"):
        p = f.get(prep)
        if not p:
            continue
        ref = order_kept(p, p)["ref"]
        ok = finite(ref) and ref >= ORDERED_PSI4
        sec.append(f"| {prep} | stable squares | {fnum(ref)} | {fnum(p.get('psi4_local', nan()))} | — | — | — | "
                   f"{'square-ordered' if ok else 'not square-ordered'} |")
        R.compare(f"fig3 ({prep}): local square order at t = 0", "stable squares", fnum(ref),
                  ok if finite(ref) else None, tol=f"ordered: ≥ {ORDERED_PSI4:.2f}")
    for v in sorted(f, key=case_order):
        if v.endswith("squares") or not f[v]:
            continue
        prep = f.get(FIG3_PREPARATION.get(v, "squares"))
        k = order_kept(prep or {}, f[v])
        partial = f[v].get("partial")
        verdict[v] = None if partial else k["ordered"]
        word = {True: "ordered", False: "disordered", None: "n/a"}[k["ordered"]]
        if partial:
            word = f"so far {word} (partial run: {partial}; no verdict)"
        sec.append(f"| {v} | {paper_text.get(v, '')} | {fnum(k['ref'])} | {fnum(k['late'])} | "
                   f"{fnum(k['kept'])} | {cycles(k['t_decline'])} | {cycles(k['t_lost'])} | {word} |")
        expect = {"a": True, "b": False, "c": False, "e0w0.1": False, "nofriction": False, "walls-b": False,
                  "smoothwalls-b": False}.get(v)
        if partial:
            continue
        if expect is not None:
            R.compare(f"fig3 ({v}): the local square order is kept", paper_text.get(v, ""), word,
                      None if k["ordered"] is None else k["ordered"] == expect, tol="kept ≥ 0.5")
        if v in ("b", "c"):
            R.compare(f"fig3 ({v}): cycles until the square order is lost", "≈ 20",
                      fnum(k["t_lost"], 0), within(k["t_lost"], 20, 0.5), tol="50%",
                      note="first frame below halfway with most of the next 5 below too; the "
                      f"fall began at {cycles(k['t_decline'])} (a tenth of the way down)")
    # The friction threshold: the least mu_w (of 0 = case b, the scan, 0.5 = case a) whose
    # square order is kept.
    scan = [(0.0, "b")] + [(mu, f"mu{mu}") for mu in FIG3_MU_W] + [(0.5, "a")]
    if all(verdict.get(v) is not None for _, v in scan):
        stable = [mu for mu, v in scan if verdict[v]]
        least = min(stable) if stable else nan()
        sec += ["", "Friction threshold: the square order is kept at μw = " +
                (", ".join(f"{mu:g}" for mu in stable) or "none") + " of " +
                ", ".join(f"{mu:g}" for mu, _ in scan) + "."]
        R.compare("Fig. 3: least μw at which the squares stay ordered", "> 0.3 (0.4 of this scan)",
                  fnum(least, 1), finite(least) and 0.3 < least <= 0.4,
                  note="scan 0, 0.1, 0.2, 0.3, 0.4, 0.5 from the same square pattern")
    return sec


def build_report(mode: str, pipe: Pipeline, runs: List[Run], results: dict, figs: Dict[str, str],
                 report_path: str, pipeline_wall: float, facts: List[dict]) -> str:
    R = Report()
    rel = lambda p: os.path.relpath(p, os.path.dirname(report_path))
    title = ("Reproduction of every figure and number of " + PAPER) if mode == "full" else \
        ("Quick reproduction (reduced sizes and durations) of " + PAPER)
    versions = sorted({i["version"] for i in results["info"].values() if i})
    R.add(f"# {title}", "",
          f"Generated by `python/paper.py {mode}` on "
          f"{datetime.datetime.now().strftime('%Y-%m-%d %H:%M')} with oscillon "
          f"{', '.join(versions) or '?'}; {os.cpu_count()} CPU cores, at most {pipe.jobs} runs at a "
          f"time. {pipeline_wall_text(pipe, pipeline_wall)} The paper: `/work/shared/paper/` "
          f"(Moon, Swift & Swinney 2004). Units: σ = m = g = 1.", "")
    if mode == "quick":
        R.add("**Quick mode.** Every system is reduced — boxes of 60σ × 10σ instead of 200σ × 10σ "
              "(Figs. 1, 2) and 20σ × 20σ instead of 100σ × 100σ (Sec. IV C), each with the "
              "paper's layer depth; Fig. 5 in the paper's box, with 20 instead of 100 measured "
              "cycles; Γ steps of 0.3 instead of "
              "0.1 over 3.3 → 2.4 → 3.3 (frictional) and 2.7 → 1.8 → 2.7 (frictionless) instead of "
              "3.5 → 2.1 → 3.5 and 2.8 → 1.5 → 2.8; 20 instead of 60 cycles per Γ, averages over 5 "
              "instead of 10 strobed frames; 10–40 measured cycles — with the paper's material "
              "and drive parameters. The numbers in the tables are therefore indicative, not "
              "asserted; what the quick mode asserts are the facts at the end (checked by "
              "`tests/e2e/test_paper_quick.sh`). Figs. 3 and 4 (181,390 and 65,500 grains) are "
              "part of `make paper` only.", "",
              "Why the quick ramps stop above the paper's lowest Γ: at Γ ≤ 2.2 (frictional) and "
              "Γ = 1.5 (frictionless) the quasi-2D layer crystallises, and in the paper's "
              "Ly = 10σ (a whole number of diameters) close-packed rows of 10 grains close on "
              "themselves around the periodic side: rigid rings, which hard spheres cannot hold "
              "without infinitely many collisions, whatever the restitution. oscillon then stops "
              "with its pile-up error naming the rings (a box of Ly = 10.05σ removes them; the "
              "run files keep the paper's 10σ). Seen while sizing this mode (frictional 60σ box "
              "at Γ = 2.1, frictionless at Γ = 1.5 with 2 of 3 seeds). `make paper` keeps the "
              "paper's ranges and box and reports such a failure if it happens.", "")
    states = {r.name: pipe.outcome.get(r.name, "not started") for r in runs}
    bad = [n for n, s in states.items() if s != "finished"]
    if bad:
        R.add("**Not every run finished**: " + ", ".join(f"`{n}` ({states[n]}"
                                                        + (f": {pipe.messages[n]}" if pipe.messages.get(n) else "") + ")"
                                                        for n in bad)
              + ". Their partial results (if any) are analysed below and marked.", "")

    # ---------------- Fig. 1
    f1 = results.get("fig1")
    sec: List[str] = []
    if f1 and f1["branches"]:
        sec += ["## Fig. 1 — pattern amplitude vs Γ, onset Γ_c, hysteresis", ""]
        if "fig1" in figs:
            sec += [f"![Fig. 1]({rel(figs['fig1'])})", ""]
        sec += [f"Amplitude of the most intense Fourier mode of the envelope (height where ν drops "
                f"to 0.2, strobed at the plate's mid-position moving up, every second cycle: "
                f"`strobe/amplitude`), mean ± sample std over the last {f1['n_frames']} f/2 frames "
                f"of every Γ (the first cycles of each Γ are the wait for saturation). The mass "
                f"amplitude, a cross-check that does not depend on the envelope's threshold: the "
                f"most intense Fourier mode of the y-averaged column density (`strobe/profile`) "
                f"over its mean, on the same frames.", "",
                f"Rule for Γ_c: {RULE_GAMMA_C}.", ""]
        for variant, b in sorted(f1["branches"].items()):
            sec += [f"**{variant}** (a_flat = {fnum(b['a_flat'])}σ, threshold "
                    f"{fnum(b['threshold'])}σ): Γ_c = {fnum(b['Gamma_c'])} ± {fnum(b['Gamma_c_err'], 2)}"
                    f" (interp {fnum(b['Gamma_c_interp'])}){'; ' + b['bound'] if b['bound'] else ''}; "
                    f"Γ_d = {fnum(b['Gamma_d'])}; hysteresis width {fnum(b['hysteresis'])} ± "
                    f"{fnum(b['hysteresis_err'])}; mean relative std of the amplitude above onset "
                    f"{fnum(b.get('rel_fluct', nan()))}, mean std of the wavelength "
                    f"{fnum(b.get('lam_fluct', nan()))}σ.", "",
                    "| Γ | branch | frames | amplitude / σ | wavelength / σ | mass amplitude / mean |",
                    "|---|---|---|---|---|---|"]
            for r in b["rows"]:
                sec.append(f"| {r['Gamma']:g} | {'up' if r['dir'] > 0 else 'down'} | {r['frames']}"
                           f"{'' if r['complete'] else ' (incomplete)'} | {r['amp']:.2f} ± "
                           f"{r['amp_std']:.2f} | {r['lam']:.1f} ± {r['lam_std']:.1f} | "
                           f"{fnum(r.get('amp_mass', nan()))} |")
            sec.append("")
        fr, fl = f1["branches"].get("frictional"), f1["branches"].get("frictionless")
        for b, label, pv, ptxt in ((fr, "with friction", 2.5, "≈ 2.5"),
                                   (fl, "without friction", 1.75, "≈ 1.75 (30% below 2.5)")):
            if not b:
                continue
            if finite(b["Gamma_c"]):
                R.compare(f"Γ_c {label}", ptxt, f"{fnum(b['Gamma_c'])} ± {fnum(b['Gamma_c_err'])}"
                          f" (interp {fnum(b['Gamma_c_interp'])})",
                          within(b["Gamma_c"], pv, 0.1, b["Gamma_c_err"]), tol="10% + 2×unc",
                          note=b["bound"])
            elif finite(b["Gamma_d"]):
                R.compare(f"Γ_c {label}", ptxt, f"no increasing branch; Γ_d = {fnum(b['Gamma_d'])} "
                          f"(decreasing branch: the lowest Γ with a pattern)",
                          within(b["Gamma_d"], pv, 0.1, b["step"]), tol="10% + 2×step",
                          note="estimated from the decreasing branch only")
            else:
                R.compare(f"Γ_c {label}", ptxt, "not measured", None,
                          note="no Γ with and without a pattern in the run")
        lam = {v: pattern_wavelength([(r["lam"], r["amp"] > b["threshold"]) for r in b["rows"]])
               for v, b in (("frictional", fr), ("frictionless", fl)) if b}

        def lam_text(w):
            return (f"{w['median']:.1f}σ (median of {w['n']} patterned stages, range "
                    f"{w['low']:.1f}–{w['high']:.1f}σ" +
                    (f", and {w['n_long']} dominated by a mode ≥ 1.5 λ in some frames)" if w["n_long"]
                     else ")"))
        if lam.get("frictional"):
            other = (f"; frictionless: {lam_text(lam['frictionless'])}, which the paper does not give"
                     if lam.get("frictionless") else "")
            R.compare("wavelength of the pattern at f* = 0.3 (frictional)", "≈ 20σ",
                      lam_text(lam["frictional"]) + other,
                      within(lam["frictional"]["median"], 20.0, 0.15), tol="15%",
                      note="discrete: L_x/m in the quasi-2D box; a stage's λ is the mean of its "
                           "frames' dominant modes")
        if finite(f1["ratio"]):
            R.compare("Γ_c(frictionless) / Γ_c(frictional)", "≈ 0.7", fmt(f1["ratio"], 3, f1["ratio_err"]),
                      within(f1["ratio"], 0.7, 0.07, f1["ratio_err"]), tol="0.05 + 2×unc")
        if fr and fl and finite(fr["Gamma_c_interp"]) and finite(fl["Gamma_c_interp"]):
            ri = fl["Gamma_c_interp"] / fr["Gamma_c_interp"]
            R.compare("Γ_c ratio from the interpolated crossings", "≈ 0.7", fmt(ri, 3),
                      within(ri, 0.7, 0.07), tol="0.05")
        for variant, b in sorted(f1["branches"].items()):
            if finite(b["hysteresis"]):
                h = b["hysteresis"]
                R.compare(f"hysteresis width Γ_c − Γ_d ({variant})", "weakly hysteretic (small, > 0)",
                          f"{fnum(h)} ± {fnum(b['hysteresis_err'])}",
                          None if abs(h) < 1e-9 else h > 0,
                          note="not resolved at this Γ step" if abs(h) < 1e-9 else "")
        if f1["amp_ratio"]:
            txt = ", ".join(f"ε = {k}: {v['ratio']:.2f}" for k, v in f1["amp_ratio"].items())
            vals = [v["ratio"] for v in f1["amp_ratio"].values()]
            R.compare("amplitude frictionless / frictional at equal (Γ−Γ_c)/Γ_c", "≈ 2",
                      txt, bool(np.all(np.array(vals) > 1.5)) if vals else None,
                      note="interpolated on the increasing branches" + "".join(
                          f"; {label} " + ", ".join(f"ε = {k}: {v['ratio']:.2f}"
                                                    for k, v in f1[key].items())
                          for key, label in (
                              ("amp_ratio_down", "on the decreasing ones"),
                              ("amp_ratio_mass", "cross-check on the mass (the y-averaged column "
                               "density's most intense mode over its mean), increasing"),
                              ("amp_ratio_mass_down", "decreasing"))
                          if f1.get(key)), tol="> 1.5")
        if fr and fl and finite(fr.get("rel_fluct", nan())) and finite(fl.get("rel_fluct", nan())):
            R.compare("amplitude fluctuates more without friction", "yes",
                      f"relative std {fl['rel_fluct']:.2f} (frictionless) vs {fr['rel_fluct']:.2f}",
                      fl["rel_fluct"] > fr["rel_fluct"])
    # ---------------- Fig. 2
    f2 = results.get("fig2")
    if f2:
        b, a = f2.get("before") or {}, f2.get("after") or {}
        sec += ["## Fig. 2 — space-time diagram, friction removed at t = 0", ""]
        if "fig2" in figs:
            sec += [f"![Fig. 2]({rel(figs['fig2'])})", ""]
        sec += ["Peak wander: in every f/2-strobed frame the dominant Fourier mode m of the "
                "y-averaged column density (`strobe/profile`) gives a phase φ, i.e. a peak position "
                "x = −φ/k (k = 2πm/L_x); the rms of its change between consecutive frames is the "
                "wander per frame (uncertainty rms/√(2n)); also the rms deviation of the "
                "accumulated position from its mean. Before: the second half of the frictional "
                f"stage (cycles {f2['cycles_before']}); after: the frictionless stage without its "
                f"first frame (cycles {f2['cycles_after']}), relative to the switch at cycle "
                f"{f2['switch_cycle']}. Without friction nothing exerts a horizontal force on the "
                "layer (periodic box, frictionless plate), so the total horizontal momentum it has "
                "at the switch is conserved and the whole layer, pattern included, translates at "
                "constant speed (checked in a quick run: mean v_x = −0.0345√(gσ) from the switch on, "
                "exactly the −0.46σ per frame of the measured mean step); the sd of the steps is "
                "the wander with that drift removed. Both are the whole pattern's motion; the "
                "paper's statement (the peaks fluctuate around their average locations) is "
                "judged on the peaks' own displacements, below the table.", "",
                "| | frames | mode m (λ/σ) | rms step / σ per frame | mean step (drift) / σ | sd of the steps (drift removed) / σ | rms deviation of the position / σ | envelope amplitude / σ |",
                "|---|---|---|---|---|---|---|---|"]
        for key, w in (("before (frictional)", b), ("after (frictionless, e0 = 0.5)", a)):
            if w:
                sec.append(f"| {key} | {w['steps'] + 1} | {w['m']} ({w['wavelength']:.1f}) | "
                           f"{w['rms_step']:.3f} ± {w['rms_step_err']:.3f} | {w['mean_step']:+.3f} | "
                           f"{w['sd_step']:.3f} ± {w['sd_step_err']:.3f} | {w['rms_dev']:.2f} | {w.get('env_amp', nan()):.2f} ± {w.get('env_amp_std', nan()):.2f} |")
        sec.append("")
        loc = f2.get("local") or {}
        if loc.get("before") and loc.get("after"):
            lb, la = loc["before"], loc["after"]
            sec += [f"Peaks about their own average locations (`local_wander`): each frame's "
                    f"profile is demodulated about mode m (modes m/2 to 3m/2, a resolution of about "
                    f"two wavelengths); the phase of the local amplitude less the frame's mean phase "
                    f"(the whole pattern's translation) is a local displacement of the peaks, taken "
                    f"in the frame that moves with the pattern; its rms about its mean at each "
                    f"place, over windows of {lb['window']} f/2 frames ({2 * lb['window']} T). "
                    f"Before: {', '.join(f'{v:.3f}' for v in lb['rms'])}σ; after: "
                    f"{', '.join(f'{v:.3f}' for v in la['rms'])}σ (mean {la['mean']:.3f}σ, sd "
                    f"{la['sd']:.3f}σ among windows).", ""]
        if finite(loc.get("ratio")):
            R.compare("peaks fluctuate about their average locations: after / before friction "
                      "removal", "> 1 (more without friction)",
                      f"{fmt(loc['ratio'], 3, loc['ratio_err'])} ({la['mean']:.3f}σ vs "
                      f"{lb['mean']:.3f}σ per {2 * lb['window']} T, in the frame moving with the "
                      f"pattern)",
                      True if loc["ratio"] - loc["ratio_err"] > 1 else
                      False if loc["ratio"] + loc["ratio_err"] < 1 else None,
                      tol="beyond 1 standard error",
                      note=f"{abs(loc['ratio'] - 1) / loc['ratio_err']:.1f} standard errors from 1; "
                           "uncertainty: the sd among the windows after the switch, for every "
                           "window; the whole pattern's steady translation removed")
        if finite(f2.get("ratio")):
            sd_ratio = a["sd_step"] / b["sd_step"] if b.get("sd_step", 0) > 0 else nan()
            drift = abs(a["mean_step"]) > 0.5 * a["rms_step"]
            R.compare("whole-pattern step per f/2 frame: after / before friction removal",
                      "(not stated)",
                      f"rms step {fmt(f2['ratio'], 3, f2['ratio_err'])} ({fmt(a['rms_step'], 3)}σ vs "
                      f"{fmt(b['rms_step'], 3)}σ); drift removed (sd of the steps): "
                      f"{fmt(sd_ratio, 3)} ({fmt(a['sd_step'], 3)}σ vs {fmt(b['sd_step'], 3)}σ)",
                      None,
                      note=("the phase of the mode over the whole box: the pattern's translation, "
                            "not its peaks' fluctuation; the frictionless layer drifts steadily "
                            f"(mean step {a['mean_step']:+.2f}σ per frame: its conserved "
                            "horizontal momentum)") if drift
                      else "the phase of the mode over the whole box: the pattern's translation")
        if b.get("env_amp") and a.get("env_amp"):
            ra = a["env_amp"] / b["env_amp"]
            R.compare("amplitude and wavelength kept nearly the same after the switch",
                      "nearly the same", f"amplitude ×{ra:.2f}, wavelength {b['env_lam']:.1f}σ → "
                      f"{a['env_lam']:.1f}σ", abs(ra - 1) < 0.25 and abs(a["env_lam"] / b["env_lam"] - 1) < 0.15,
                      tol="amplitude ±25%, λ ±15%")
    # ---------------- Sec. IV C
    s4 = results.get("sec4c")
    if s4 and s4["runs"]:
        sec += ["## Sec. IV C — collisions per grain per cycle, E_rot/E_trans", ""]
        if "sec4c" in figs:
            sec += [f"![Sec. IV C]({rel(figs['sec4c'])})", ""]
        sec += ["Two counts per cycle of the \"measure\" stage (mean ± standard error over its "
                "cycles): `timeseries/collisions_per_grain` = (2 pair + plate + wall)/N, the "
                "number of collisions a grain takes part in (every grain–grain collision counts "
                "for both grains), and (pair + plate + wall)/N, collision events per grain. "
                "E_rot/E_trans is `timeseries/rot_trans_ratio` (ratio of the sums over 20 samples "
                "per cycle).", "",
                "| condition | grains | cycles | paper | (2 pair + plate + wall)/N | (pair + plate + wall)/N | plate/N | E_rot/E_trans (paper) |",
                "|---|---|---|---|---|---|---|---|"]
        for k in sorted(s4["runs"]):
            r = s4["runs"][k]
            sec.append(f"| {r['condition']} | {r['variant']} | {r['cycles']} | {r['paper_collisions']} | "
                       f"{fmt(r['participations'], 4, r['participations_err'])} | "
                       f"{fmt(r['events'], 4, r['events_err'])} | {r['plate_per_grain']:.1f} | "
                       f"{fmt(r['ratio'], 3, r['ratio_err'])} ({r['paper_ratio'] if r['paper_ratio'] else '—'}) |")
        dv = s4["log_dev"]
        closer = {"events": "(pair + plate + wall)/N, collision events per grain",
                  "participations": "(2 pair + plate + wall)/N, collisions a grain takes part in"}
        sec += ["", f"Mean |ln(ours/paper)| over the rows: {fnum(dv.get('participations'))} for "
                f"(2 pair + plate + wall)/N, {fnum(dv.get('events'))} for (pair + plate + wall)/N. "
                + (f"The paper's numbers are most likely **{closer[s4['closer']]}**." if s4["closer"] else ""), ""]
        for k in sorted(s4["runs"]):
            r = s4["runs"][k]
            if r["paper_collisions"]:
                R.compare(f"collisions per grain per cycle, {r['condition']}, {r['variant']}",
                          f"{r['paper_collisions']}",
                          f"{fmt(r['events'], 3, r['events_err'])} events, "
                          f"{fmt(r['participations'], 3, r['participations_err'])} participations",
                          within(r["events"], r["paper_collisions"], 0.15, r["events_err"]),
                          note="compared as events per grain", tol="15% + 2×unc")
            if r["paper_ratio"]:
                R.compare(f"E_rot/E_trans, {r['condition']}, {r['variant']}", f"{r['paper_ratio']}",
                          fmt(r["ratio"], 3, r["ratio_err"]),
                          within(r["ratio"], r["paper_ratio"], 0.2, r["ratio_err"]), tol="20% + 2×unc")
        rr = [r["ratio"] for r in s4["runs"].values() if r["variant"] == "frictional" and r["ratio"] > 0]
        if rr:
            R.compare("E_trans/E_rot of frictional grains (Sec. V)", "≈ 30 (\"typically 30 times smaller\")",
                      ", ".join(f"{1 / x:.0f}" for x in rr), all(abs(1 / x / 30 - 1) <= 0.3 for x in rr),
                      tol="30%")
        for cond, ff in sorted(s4["friction_factor"].items()):
            pf = {"a": 204 / 99, "b": 89 / 44}[cond]
            R.compare(f"friction raises the collision rate ({cond}): frictional/frictionless at e0 = 0.7",
                      f"{pf:.2f} (\"nearly doubles\")", fmt(ff["factor"], 3, ff["factor_err"]),
                      within(ff["factor"], pf, 0.15, ff["factor_err"]), tol="15% + 2×unc")
    # ---------------- Fig. 5
    f5 = results.get("fig5")
    if f5 and f5["runs"]:
        sec += ["## Fig. 5 — shock wave: ν(z), T_g(z), impact phase", ""]
        for key in ("fig5", "fig5_rate"):
            if key in figs:
                sec += [f"![{key}]({rel(figs[key])})", ""]
        sec += ["`hydro/measure` (paper convention ft = 0 at the plate's lowest point). The impact "
                "phase is the rule of `oscillon analyze` (`analysis::impact_phase_from_rate`) on "
                "the mean over the measured cycles of `timeseries/plate_collisions_by_phase` "
                "(bins are fractions of the cycle from phase 0, converted to ft = (x + 1/4) mod 1): "
                "the upward crossing of half the maximum rate after the flight, interpolated; "
                "\"10%\" is the same at a tenth of the maximum (where the rise begins). "
                "Uncertainty: the standard error of the per-cycle values (bin width 1/"
                f"{round(1 / next(iter(f5['runs'].values()))['bin_width'])}).", "",
                "| grains | cycles | impact ft (½ max) | impact ft (10%) | per-cycle sd | mean max_z ν | thickness / σ | max T_g / (gσ/50) where ν ≥ 0.02 | collisions per grain (2p+w+s)/N, (p+w+s)/N |",
                "|---|---|---|---|---|---|---|---|---|"]
        for v in ("frictionless", "frictional"):
            r = f5["runs"].get(v)
            if r:
                sec.append(f"| {v} | {r['cycles']} | {fmt(r['impact_ft'], 3, r['impact_sem'])} | {fmt(r['impact_ft10'], 3)} | "
                           f"{fmt(r['impact_sd'], 2)} | {fmt(r.get('nu_max', nan()), 3)} | "
                           f"{fmt(r.get('thickness', nan()), 3)} | {fmt(r.get('T_max', nan()), 3)} | "
                           f"{r['collisions_per_grain']:.0f}, {r['events_per_grain']:.0f} |")
        sec.append("")
        for v, pv in (("frictionless", 0.15), ("frictional", 0.23)):
            r = f5["runs"].get(v)
            if r:
                err = math.hypot(r["impact_sem"] if finite(r["impact_sem"]) else 0, r["bin_width"] / 2)
                R.compare(f"impact phase ft, {v}", f"≈ {pv}", fmt(r["impact_ft"], 3, err)
                          + f" (10%: {fmt(r['impact_ft10'], 3)})",
                          within(r["impact_ft"], pv, 0, 0.02 / 2 + err), tol="0.02 + 2×unc")
        fr, fl = f5["runs"].get("frictional"), f5["runs"].get("frictionless")
        if fr and fl:
            R.compare("frictional layer strikes the plate later", "yes (0.23 vs 0.15)",
                      f"{fmt(fr['impact_ft'], 3)} vs {fmt(fl['impact_ft'], 3)}",
                      fr["impact_ft"] > fl["impact_ft"] if finite(fr["impact_ft"]) and finite(fl["impact_ft"]) else None)
            R.compare("frictional layer undergoes more collisions", "yes",
                      f"{fr['events_per_grain']:.0f} vs {fl['events_per_grain']:.0f} events per grain per cycle",
                      fr["events_per_grain"] > fl["events_per_grain"])
            if "nu_max" in fr and "nu_max" in fl:
                R.compare("frictional layer more compact", "yes",
                          f"mean max ν {fr['nu_max']:.3f} vs {fl['nu_max']:.3f}; thickness "
                          f"{fr['thickness']:.2f}σ vs {fl['thickness']:.2f}σ",
                          fr["nu_max"] > fl["nu_max"] and fr["thickness"] < fl["thickness"])
    # ---------------- Figs. 3, 4
    for key, label, paper_text in (
            ("fig3", "Fig. 3 — square pattern, plate friction removed",
             {"a": "squares persist", "b": "disordered within ~20 cycles", "c": "disordered",
              **{f"mu{mu}": "squares" if mu > 0.3 else "disordered" for mu in FIG3_MU_W},
              "e0w0.1": "disordered", "nofriction": "disordered (as b, c)", "walls-b": "disordered",
              "smoothwalls-b": "disordered"}),
            ("fig4", "Fig. 4 — frictionless grains, switched from a flat layer",
             {"a": "unstable stripelike structure", "b": "stripes, oscillating (period ≈ 40T)",
              "c": "irregularly moving peaks, sometimes stripelike or cellular",
              "flat-e03": "flat (Γ = 2: the start of the e0 = 0.3 runs)",
              "a-e03": "no stable pattern", "b-e03": "no stable pattern",
              "c-e03": "no stable pattern"})):
        f = results.get(key)
        if not f:
            continue
        boxes = results.get("boxes", {}).get(key)
        sec += [f"## {label}" + (f" ({boxes})" if boxes else ""), ""]
        if key in figs:
            sec += [f"![{key}]({rel(figs[key])})", ""]
        for extra in ("threshold", "sidewalls", "e03", "order", "stripes"):
            if f"{key}_{extra}" in figs:
                sec += [f"![{key} {extra}]({rel(figs[f'{key}_{extra}'])})", ""]
        sec += ["Pattern labels of the snapshots above by the classifier (`oscillon classify`, "
                "src/analysis/pattern.hpp: the one used by the runs' /strobe, `oscillon analyze` "
                "and the sweep summary; label and confidence per snapshot time, and the majority "
                "of the second half's snapshots, which the verdicts use). The labels the run "
                "recorded in `strobe/pattern` (counts over "
                "the stage after t = 0, and over its second half; by the classifier of the run's "
                "oscillon version), mean ψ2, ψ4, ψ6 and contrast "
                "over the second half. ψ2, ψ4, ψ6 are global: the angular order of the power "
                "spectrum's ring, which a pattern broken into domains of several orientations "
                "loses. ψ4 loc and ψ6 loc are local: the mean over the pattern's peaks (maxima "
                "of the column density smoothed over λ/8, over a disc of radius λ/3, more than "
                "half a standard deviation above the mean) of |Σ exp(imθ)|/m over each peak's "
                "m nearest neighbours (m = 4, 6), 1 for a perfect square (triangular) lattice "
                "whatever its orientation, 0.44 (0.36) for random points; second-half means.", "",
                "| case | paper | snapshots (classifier) | majority (2nd half) | recorded labels (all) | recorded (2nd half) | ψ2 | ψ4 | ψ6 | ψ4 loc | ψ6 loc | contrast | λ / σ |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for v in sorted(f, key=case_order):
            p = f[v]
            if not p:
                continue
            lab = lambda c: ", ".join(f"{k} {n}" for k, n in sorted(c.items(), key=lambda kv: -kv[1]))
            case = v + (f" (partial: {p['partial']})" if p.get("partial") else "")
            snaps = ", ".join(f"{x['t']}T {x['label']} {x['confidence']:.2f}" for x in p.get("snapshots", []))
            majority = p.get("majority_snapshots", p["majority_late"])
            sec.append(f"| {case} | {paper_text.get(v, 'stable squares (t < 0)')} | {snaps or '–'} | "
                       f"{majority} | {lab(p['labels'])} | "
                       f"{lab(p['labels_late'])} | {p['psi2']:.2f} | {p['psi4']:.2f} | {p['psi6']:.2f} | "
                       f"{fnum(p.get('psi4_local', nan()))} | {fnum(p.get('psi6_local', nan()))} | "
                       f"{p['contrast']:.1f} | {p['pattern_wavelength']:.1f} |")
            if p.get("partial"):
                continue
            expect = {"fig4": {"a": "stripes", "b": "stripes"}}.get(key, {}).get(v)
            if expect:
                R.compare(f"{key} ({v}): majority pattern label in the second half",
                          paper_text.get(v, "squares"), majority, majority == expect)
            # Sec. IV B: e0 = 0.3 "did not yield stable patterns": the frictional grains'
            # squares (a) and hexagons (c) do not form (for (b), stripes form at e0 = 0.7 too).
            frictional = {"fig4": {"a-e03": "squares", "c-e03": "hexagons"}}.get(key, {}).get(v)
            if frictional:
                R.compare(f"{key} ({v}): the frictional grains' {frictional} form at e0 = 0.3",
                          "no (\"did not yield stable patterns\")",
                          f"{majority} (ψ4 loc {fnum(p.get('psi4_local', nan()))}, "
                          f"ψ6 loc {fnum(p.get('psi6_local', nan()))})",
                          majority != frictional,
                          note="majority pattern label in the second half")
        if key == "fig3":
            sec += fig3_order_section(f, paper_text, R)
        osc = (f.get("b") or {}).get("oscillation")
        if osc and finite(osc.get("period_T")):
            sec += ["", f"Fig. 4(b): the dominant mode's position (a quadratic drift removed) "
                    f"oscillates with period {osc['period_T']:.0f}T: the least-squares sinusoid "
                    f"of that period explains {100 * osc.get('explained', nan()):.0f}% of its "
                    f"variance (rms {osc['rms_displacement']:.2f}σ; {osc['frames']} f/2 frames "
                    f"from cycle {osc.get('cycles', ['?'])[0]} on, where the stripes have formed; "
                    f"periods searched {osc.get('searched_T', [nan(), nan()])[0]:.0f}T to "
                    f"{osc.get('searched_T', [nan(), nan()])[1]:.0f}T; λ = {osc['wavelength']:.1f}σ)."]
            rel = osc["rms_displacement"] / osc["wavelength"]
            if "formed_t" in osc:
                sec += ["", f"The stripes form at t ≈ {osc['formed_t']}T (their mode reaches half its "
                        f"formed amplitude; before that it waxes and wanes, figure above). From then on "
                        f"the oscillation about the drift has an rms of {osc['rms_displacement']:.2f}σ, "
                        f"{100 * rel:.1f}% of λ."]
            R.compare("Fig. 4(b) stripe oscillation period", "≈ 40T", f"{osc['period_T']:.0f}T",
                      within(osc["period_T"], 40, 0.25), tol="25%",
                      note=f"rms {osc['rms_displacement']:.2f}σ ({100 * rel:.1f}% of λ) over "
                      f"{osc['window_T']:.0f}T of formed stripes, {100 * osc['explained']:.0f}% "
                      "of the variance")
        sec.append("")

    # ---------------- assemble
    R.add("## Paper vs ours", "",
          "| quantity | paper | ours | agrees? | tolerance / note |", "|---|---|---|---|---|")
    for c in R.comparisons:
        ag = {True: "yes", False: "**no**", None: "n/a"}[c["agree"]]
        R.add(f"| {c['what']} | {c['paper']} | {c['ours']} | {ag} | "
              f"{'; '.join(x for x in (c['tol'], c['note']) if x)} |")
    R.add("")
    R.add("### Where ours disagrees with the paper", "")
    if R.disagree:
        R.add(*[f"* {d}" for d in R.disagree])
    else:
        R.add("* nothing in the table above (see the notes for what could not be compared)")
    if pipe.messages:
        R.add(*[f"* run `{n}` did not finish: {m}" for n, m in pipe.messages.items()])
    R.add("")
    R.add(*sec)
    # Runs table.
    R.add("## Runs", "",
          "Wall time: the run's own computing time as of its last checkpoint (`wall_s` of its "
          "status.json, summed over the sessions when a run was resumed; the pipeline's "
          "`timings.json` when there is none); collisions/s: all collisions of the time series "
          "(pair + plate + wall) divided by that wall time; still to do: the wall time the "
          "run still needs, as the `--budget` planner estimates it.", "",
          "| run | what | run file and overrides | N | box | H/σ | cycles | state | wall / s | collisions | collisions/s | still to do / s |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|")
    tot_wall = 0.0
    for r in runs:
        info = results["info"].get(r.name) or {}
        # The digest's wall time: the run's own computing time (status.json: summed over its
        # sessions, as of its last checkpoint, like the collisions), or the pipeline's process
        # timings when there is none (those also count attempts later removed and redone).
        wall = float(info["wall_s"]) if finite(info.get("wall_s")) else nan()
        tot_wall += wall if finite(wall) else 0
        coll = info.get("collisions", nan())
        rate = coll / wall if finite(coll) and finite(wall) and wall > 0 else nan()
        sets = " ".join(f"`{s}`" for s in r.sets) + (f" (initial state: `{r.start_from}`)" if r.start_from else "")
        R.add(f"| `{r.name}` | {r.what} | `{r.file}` {sets} | {info.get('N', '—')} | "
              f"{fbox(info.get('Lx', nan()))}×{fbox(info.get('Ly', nan()))} | {fnum(info.get('H', nan()))} | "
              f"{info.get('cycles_done', '—')}/{info.get('cycles', '—')} | {states[r.name]} | "
              f"{fnum(wall, 1)} | {fmt(coll, 3)} | {fmt(rate, 3)} | "
              f"{'—' if states[r.name] == 'finished' or mode != 'full' else f'{pipe.estimate(r):.0f}'} |")
    R.add("", f"Sum of the runs' wall times: {tot_wall:.0f} s ({tot_wall / 3600:.2f} h of one core "
          f"each, run {pipe.jobs} at a time).", "")
    todo = [r for r in runs if states[r.name] != "finished"]
    if mode == "full" and todo:
        left = sum(pipe.estimate(r) for r in todo)
        R.add(f"Not finished yet: {len(todo)} runs, estimated {left / 3600:.1f} h of one core "
              f"more (`ESTIMATED_WALL_S` in `python/paperlib/runs.py`: measured or scaled per cycle), so "
              f"the whole of `make paper` costs about {(tot_wall + left) / 3600:.0f} core-hours "
              f"on this machine: {(tot_wall + left) / 3600 / pipe.jobs:.0f} h of wall time on "
              f"its {pipe.jobs} cores.", "")
    elif mode == "full":
        hours = tot_wall / 3600 / pipe.jobs
        R.add(f"Every run has finished. The whole of `make paper` costs {tot_wall / 3600:.1f} "
              f"core-hours on this machine: {hours:.1f} h of wall time on its {pipe.jobs} cores "
              f"with both kept busy (here it was spread over sessions, with the binaries listed "
              f"at the top). The issue's goal, well under two hours on the {pipe.jobs} cores, is "
              f"**not met**: that needs about {hours / 1.5:.0f}× the present speed "
              f"(docs/performance.md).", "")
    if facts:
        R.add("## Facts asserted by the quick mode", "",
              "Checked by `tests/e2e/test_paper_quick.sh` (from `summary.json`). Fact (b) is the "
              "onset comparison itself, not a weaker substitute: while sizing this mode the two "
              "quick Fig. 1 runs were repeated with seeds 1–8 and the rule gave Γ_c = 2.7 (7 "
              "seeds) or 3.0 (1 seed) with friction and 2.1 (all 8) without, the frictional "
              "layer flat at Γ = 2.4 on the increasing branch every time (interpolated "
              "crossings 2.50–2.72 and 1.85–1.95). Fact (a) is a factor ≈ 2.3 with small "
              "cycle-to-cycle scatter (±1%).", "")
        for f in facts:
            R.add(f"* **({f['id']}) {'PASS' if f['ok'] else 'FAIL'}** — {f['text']}: {f['detail']}")
        R.add("")
    R.add("## How this was made", "",
          f"`make paper{'-quick' if mode == 'quick' else ''}` → `python/paper.py {mode}`: the run "
          "list is in `python/paperlib/runs.py`, the analysis rules in `digest.py` (per run) and "
          "`analysis.py` (across runs), the tolerances in `report.py`; see `paper/README.md`.")
    text = "\n".join(R.lines) + "\n"
    results["comparisons"] = R.comparisons
    results["disagreements"] = R.disagree
    return text


def quick_facts(results: dict, runs: List[Run], pipe: Pipeline, files: List[str]) -> List[dict]:
    facts = []
    s4 = results.get("sec4c") or {}
    ff = s4.get("friction_factor", {})
    ok = bool(ff) and all(v["frictional"] > v["frictionless"] for v in ff.values())
    facts.append({"id": "a", "ok": ok,
                  "text": "friction raises the collision rate per grain per cycle "
                          "(frictional > frictionless at e0 = 0.7)",
                  "detail": "; ".join(f"({c}) {v['frictional']:.1f} vs {v['frictionless']:.1f} "
                                      f"events per grain per cycle" for c, v in sorted(ff.items()))
                  or "no Sec. IV C results"})
    f1 = results.get("fig1") or {}
    br = f1.get("branches", {})
    fr, fl = br.get("frictional", {}), br.get("frictionless", {})
    gfr, gfl = fr.get("Gamma_c", nan()), fl.get("Gamma_c", nan())
    ok = finite(gfr) and finite(gfl) and gfl < gfr and not fr.get("bound")
    facts.append({"id": "b", "ok": bool(ok),
                  "text": "the frictionless pattern onset Gamma_c is below the frictional one "
                          "(increasing branches, rule of the Fig. 1 section)",
                  "detail": f"Gamma_c = {fnum(gfl)} (frictionless) vs {fnum(gfr)} (frictional)"
                            + (f"; {fr['bound']}" if fr.get("bound") else "")})
    states = {r.name: pipe.outcome.get(r.name, "not started") for r in runs}
    missing = [f for f in files if not (os.path.isfile(f) and os.path.getsize(f) > 0)]
    notdone = [n for n, s in states.items() if s != "finished"]
    facts.append({"id": "c", "ok": not notdone and not missing,
                  "text": "every run finished and the report and figures exist",
                  "detail": (f"{len(runs)} runs finished" if not notdone else
                             "not finished: " + ", ".join(f"{n} ({states[n]})" for n in notdone))
                  + ("" if not missing else "; missing: " + ", ".join(missing))
                  + f"; {len(files)} files"})
    return facts
