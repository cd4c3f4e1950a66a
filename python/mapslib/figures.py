"""The maps' pictures and tables, from the digests alone (maps/results/<map>-NNNN/digest.json
and digest.h5): never from a run directory, so that a checkout holding only the digests redraws
them (`python/maps.py full --no-run`).

    phase-diagrams.png       both maps as symbols (pattern, filled f/2, open f/4), unsettled
                             points ringed, points not finished as dots, and the boundaries
                             between regions (pattern and response) drawn between neighbours
    thumbnails-<map>.png     each point's final column density at its (f*, Gamma), framed in
                             its pattern's colour (dashed: unsettled), one colour bar
    wavelength.png           lambda / H against f*, both materials, with the dispersion relation
                             of Umbanhowar & Swinney, Physica A 288, 344 (2000):
                             lambda / H = 1.0 + 1.1 f*^-(1.32 +- 0.03)
    continuations.png        per continuation (mapslib/continuations.py) the label of each
                             strobed frame against the point's cycle, its wavelength and
                             coherence, and its last frame's column density
    <map>.csv                one row per point (the digest's summary and settle fields)
and the report (MAPS.md): per map the labels on the grid, the onset of patterns at each f*, the
settle statistics, the cost so far; the continuations' verdicts."""
from __future__ import annotations

import csv
import os
from collections import OrderedDict
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.colors  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from paperlib.results import read_digest, read_digest_arrays  # noqa: E402
from plot_sweep import STYLE, UNSETTLED, draw_symbol, legend_symbol  # noqa: E402  (one set of symbols for every phase diagram)

from oscillon_io import PATTERN_LABELS  # noqa: E402

from .continuations import HOLD_CYCLES, MAJORITY, VERDICT_CYCLES, Continuation, continuations, outcome  # noqa: E402
from .maps import (MAPS, Map, MapPoint, RATE_FAST, RATE_SLOW, expected_rate, gamma_ratios, least_cycles,  # noqa: E402
                   map_cost, measured_rate)

DPI = 130
# Umbanhowar & Swinney, Physica A 288, 344 (2000): the wavelength of the patterns of vibrated
# layers (lead and bronze spheres, several depths) collapses onto lambda / H = 1.0 + 1.1 f*^-(1.32
# +- 0.03) (as cited in docs/phase-diagrams.md, with where the numbers were read).
DISPERSION = (1.0, 1.1, 1.32, 0.03)
# Bizon, Shattuck, Swift, McCormick & Swinney, PRL 80, 57 (1998), Fig. 1: the panels' (f*,
# wavelength in sigma, response) for the layer of these maps (60,000 grains, 100 sigma, H = 5.42
# sigma), as the public repository cbizon/granular_benchmark gives them (challenge/cases.json;
# reference/manifests/figure1-paper.json: an FFT of the printed panels): a secondary source, cited
# as such in docs/phase-diagrams.md.
BIZON_1998 = ((0.27, 33.3, "f/2"), (0.44, 20.0, "f/2"), (0.38, 25.0, "f/2"),
              (0.47, 33.3, "f/4"), (0.84, 20.0, "f/4"), (0.75, 25.0, "f/4"))
BIZON_1998_H = 5.42
# The classifier gives a lattice label (squares, hexagons) only to a lattice of at least this
# many peaks or holes: a point and its neighbours (kLatticePoints, src/analysis/pattern.cpp). A
# box of side L holds about (L / lambda)^2 spots of a square pattern of wavelength lambda, so
# where that is fewer, the label cannot be a lattice whatever the layer does: "box-limited".
LATTICE_POINTS = 7
BOX_LIMITED = "†"
FSTAR_LABEL, GAMMA_LABEL = r"$f^* = f\,\sqrt{H/g}$", r"$\Gamma = A\,(2\pi f)^2/g$"


def dispersion(fstar: np.ndarray, exponent: Optional[float] = None) -> np.ndarray:
    a, b, e, _ = DISPERSION
    return a + b * np.asarray(fstar, float) ** (-(exponent if exponent is not None else e))


class Point:
    """One point as its digest says: where it is, its region, its settle verdict."""

    def __init__(self, p: MapPoint, doc: Optional[dict], arrays: Dict[str, np.ndarray]):
        self.p, self.doc = p, doc or {}
        s = self.doc.get("summary") or {}
        self.state = self.doc.get("state", "not run")
        self.finished = self.state == "finished"
        self.pattern = s.get("pattern") or ""
        self.response = s.get("response") or ""
        self.settle = s.get("settle") or self.doc.get("settle", "")
        self.wavelength = s.get("pattern_wavelength")
        self.amplitude = s.get("amplitude")  # the envelope's dominant mode, mean of the last frames [sigma]
        self.H = s.get("H") or self.doc.get("H")
        self.wall_s = self.doc.get("wall_s") or 0.0
        self.collisions = self.doc.get("collisions") or 0.0
        self.cycles_done = self.doc.get("cycles_done", 0)
        self.settled_cycle = s.get("settled_cycle")
        self.column_density = arrays.get("column_density")
        self.L = min(self.doc.get("Lx") or 0.0, self.doc.get("Ly") or 0.0)

    @property
    def box_limited(self) -> bool:
        """A finished patterned point whose wavelength leaves fewer than LATTICE_POINTS spots in
        the box: no lattice label is possible there (its squares or hexagons read disordered or
        cellular)."""
        lam = self.wavelength
        return (self.region is not None and self.pattern != "flat" and bool(lam) and self.L > 0
                and (self.L / lam) ** 2 < LATTICE_POINTS)

    @property
    def collisions_per_grain_cycle(self) -> Optional[float]:
        """Measured over the cycles done (pairs once, plate and wall collisions); None before a
        cycle is done."""
        return measured_rate(self.doc)

    @property
    def region(self) -> Optional[Tuple[str, str]]:
        """(pattern, response) of a finished point with a label; None otherwise."""
        if not self.finished or self.pattern not in STYLE:
            return None
        return self.pattern, "" if self.pattern == "flat" else self.response

    @property
    def unsettled(self) -> bool:
        return self.finished and self.settle == "unsettled"


def load(mode: str, results: str) -> "OrderedDict[str, List[Point]]":
    from .maps import map_points
    out: "OrderedDict[str, List[Point]]" = OrderedDict()
    for m in MAPS[mode]:
        out[m.name] = [Point(p, read_digest(results, p.name), read_digest_arrays(results, p.name))
                       for p in map_points(m)]
    return out


def grid_of(points: Sequence[Point]) -> Tuple[List[float], List[float]]:
    return sorted({q.p.fstar for q in points}), sorted({q.p.Gamma for q in points})


def spacing(values: Sequence[float], default: float) -> float:
    return min(np.diff(values)) if len(values) > 1 else default


def _draw_point(ax, q: Point) -> None:
    x, y = q.p.fstar, q.p.Gamma
    if q.region is None:
        ax.scatter([x], [y], marker=".", color="#bbbbbb", s=20, zorder=2)
        return
    draw_symbol(ax, x, y, q.pattern, q.response, q.unsettled)
    if q.box_limited:
        ax.annotate(BOX_LIMITED, (x, y), xytext=(5, 3), textcoords="offset points", fontsize=9, zorder=6)


def boundaries(points: Sequence[Point]) -> List[Tuple[Tuple[float, float], Tuple[float, float], bool]]:
    """Segments between grid neighbours of different regions (both finished): ((x0, y0), (x1,
    y1), onset) with onset = one side flat (the edge of the flat layer)."""
    fs, gs = grid_of(points)
    df, dg = spacing(fs, 0.1), spacing(gs, 0.5)
    at = {(q.p.fstar, q.p.Gamma): q for q in points}
    segs = []
    for (f, g), q in at.items():
        for nf, ng, vertical in ((f + df, g, True), (f, g + dg, False)):
            key = min(at, key=lambda k: abs(k[0] - nf) + abs(k[1] - ng)) if at else None
            if key is None or abs(key[0] - nf) > 1e-6 or abs(key[1] - ng) > 1e-6:
                continue
            r = at[key]
            if q.region is None or r.region is None or q.region == r.region:
                continue
            onset = (q.region[0] == "flat") != (r.region[0] == "flat")
            if vertical:
                xm = 0.5 * (f + nf)
                segs.append(((xm, g - dg / 2), (xm, g + dg / 2), onset))
            else:
                ym = 0.5 * (g + ng)
                segs.append(((f - df / 2, ym), (f + df / 2, ym), onset))
    return segs


def _legend(fig, seen, extra: Sequence[Line2D] = ()) -> None:
    order = list(STYLE)
    handles = []
    for pattern, response in sorted(seen, key=lambda pr: (order.index(pr[0]), pr[1])):
        handles.append(legend_symbol(pattern, response))
    handles += list(extra)
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 5), frameon=False,
               bbox_to_anchor=(0.5, -0.02), fontsize=9)


def phase_diagrams(maps: "OrderedDict[str, List[Point]]", mode: str, out: str,
                   continued: Optional[Dict[str, str]] = None) -> str:
    """Both maps as symbols; continued: point name -> its continuation's label (continued_labels),
    written beside the point as "→St/4"."""
    continued = continued or {}
    fig, axs = plt.subplots(1, len(maps), figsize=(6.0 * len(maps), 5.4), squeeze=False)
    seen = OrderedDict()
    materials = {m.name: m.material for m in MAPS[mode]}
    for ax, (name, points) in zip(axs[0], maps.items()):
        for q in points:
            _draw_point(ax, q)
            if q.region:
                seen.setdefault(q.region, None)
            if q.p.name in continued:
                ax.annotate("→" + continued[q.p.name], (q.p.fstar, q.p.Gamma), xytext=(7, -10),
                            textcoords="offset points", fontsize=7, color="#08519c", zorder=6)
        for (x0, y0), (x1, y1), onset in boundaries(points):
            ax.plot([x0, x1], [y0, y1], "-", color="k", lw=2.2 if onset else 1.0, zorder=5,
                    solid_capstyle="butt")
        fs, gs = grid_of(points)
        df, dg = spacing(fs, 0.1), spacing(gs, 0.5)
        ax.set_xlim(fs[0] - df * 0.7, fs[-1] + df * 0.7)
        ax.set_ylim(gs[0] - dg * 0.7, gs[-1] + dg * 0.7)
        done = sum(q.finished for q in points)
        uns = sum(q.unsettled for q in points)
        ax.set_title(f"{materials[name]}\n{done} of {len(points)} points finished, {uns} unsettled",
                     fontsize=10)
        ax.set_xlabel(FSTAR_LABEL)
        ax.set_ylabel(GAMMA_LABEL)
        ax.grid(True, color="0.93", zorder=0)
    extra = [Line2D([], [], ls="", marker="o", markersize=11, markerfacecolor="none",
                    markeredgecolor=UNSETTLED, label="unsettled at the cap"),
             Line2D([], [], ls="", marker=".", color="#bbbbbb", label="not finished"),
             Line2D([], [], color="k", lw=2.2, label="edge of the flat layer"),
             Line2D([], [], color="k", lw=1.0, label="other boundary")]
    if continued:
        extra.append(Line2D([], [], ls="", marker=r"$\rightarrow$", color="#08519c",
                            label="→ label after the point's continuation (200–300 cycles more)"))
    if any(q.box_limited for points in maps.values() for q in points):
        extra.append(Line2D([], [], ls="", marker=r"$\dagger$", color="k",
                            label=f"box-limited: under {LATTICE_POINTS} spots of its wavelength fit"))
    _legend(fig, seen, extra)
    pts = next(iter(maps.values()))
    d0 = pts[0].doc if pts and pts[0].doc else {}
    size = (f"{d0.get('N', '?')} grains, {d0.get('Lx', 0):g} x {d0.get('Ly', 0):g} sigma, "
            f"H = {d0.get('H', 0):.2f} sigma" if d0 else "")
    fig.suptitle(f"Phase diagrams of the vibrated layer, with and without friction ({mode})"
                 + (f"\n{size}; periodic sides" if size else ""), fontsize=11)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    path = os.path.join(out, "phase-diagrams.png")
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def thumbnails(name: str, points: Sequence[Point], material: str, out: str) -> str:
    fs, gs = grid_of(points)
    df, dg = spacing(fs, 0.1), spacing(gs, 0.5)
    fig, ax = plt.subplots(figsize=(max(1.15 * len(fs) + 2.2, 6.5), max(0.95 * len(gs) + 1.6, 4.2)))
    norm = matplotlib.colors.Normalize(0.0, 2.0)
    image = None
    for q in points:
        x, y = q.p.fstar, q.p.Gamma
        w, h = 0.9 * df, 0.9 * dg
        ext = (x - w / 2, x + w / 2, y - h / 2, y + h / 2)
        if q.column_density is None:
            ax.add_patch(Rectangle((ext[0], ext[2]), w, h, facecolor="#f3f3f3", edgecolor="#cccccc", lw=0.6))
            ax.text(x, y, "not run" if not q.doc else q.state, ha="center", va="center", fontsize=6, color="0.5")
            continue
        cd = np.asarray(q.column_density, float)
        mean = cd.mean() if cd.size and cd.mean() > 0 else 1.0
        image = ax.imshow(cd / mean, extent=ext, origin="lower", cmap="gray", norm=norm,
                          interpolation="nearest", aspect="auto", zorder=2)
        colour = STYLE[q.pattern][1] if q.region else "#bbbbbb"
        ax.add_patch(Rectangle((ext[0], ext[2]), w, h, fill=False, edgecolor=colour, zorder=3, lw=2.0))
        if q.unsettled or not q.finished:  # a dashed ring inside the frame
            ax.add_patch(Rectangle((ext[0] + 0.04 * w, ext[2] + 0.04 * h), 0.92 * w, 0.92 * h, fill=False,
                                   edgecolor=UNSETTLED if q.unsettled else "#888888", zorder=3, lw=1.4, ls="--"))
        tag = ((q.pattern[:4] if q.pattern else q.state) + (" f/4" if q.response == "f/4" and q.pattern != "flat" else "")
               + (" " + BOX_LIMITED if q.box_limited else ""))
        ax.text(ext[0] + 0.03 * w, ext[3] - 0.04 * h, tag, ha="left", va="top", fontsize=5.5, color=colour,
                zorder=4, bbox=dict(facecolor="white", edgecolor="none", pad=0.5, alpha=0.75))
    ax.set_xlim(fs[0] - df * 0.6, fs[-1] + df * 0.6)
    ax.set_ylim(gs[0] - dg * 0.6, gs[-1] + dg * 0.6)
    ax.set_xticks(fs)
    ax.set_yticks(gs)
    ax.set_xlabel(FSTAR_LABEL)
    ax.set_ylabel(GAMMA_LABEL)
    done = sum(q.finished for q in points)
    ax.set_title(f"{material}:\nthe final column density of each point (frame: its pattern's colour;\n"
                 f"dashed red: unsettled, dashed grey: not finished; {BOX_LIMITED}: box-limited, under "
                 f"{LATTICE_POINTS} spots of its wavelength fit;\n{done} of {len(points)} finished)", fontsize=9)
    if image is not None:
        fig.colorbar(image, ax=ax, label="column density / its mean (white: more grains)", shrink=0.85)
    path = os.path.join(out, f"thumbnails-{name}.png")
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def wavelength(maps: "OrderedDict[str, List[Point]]", mode: str, out: str) -> str:
    fig, ax = plt.subplots(figsize=(6.6, 4.8))
    materials = {m.name: m.material for m in MAPS[mode]}
    fill = {name: k == 0 for k, name in enumerate(maps)}
    # the materials side by side at each f* (a small offset, 1/12 of the grid step each way)
    fs_all = sorted({q.p.fstar for pts in maps.values() for q in pts})
    step = spacing(fs_all, 0.1) / 12
    shift = {name: (k - (len(maps) - 1) / 2) * 2 * step for k, name in enumerate(maps)}
    drawn, quarters = [], False
    for name, points in maps.items():
        for q in points:
            if q.region is None or q.pattern == "flat" or not (q.wavelength and q.H):
                continue
            marker, colour, size = STYLE[q.pattern]
            quarter = q.response == "f/4"
            ax.scatter([q.p.fstar + shift[name]], [q.wavelength / q.H], marker=marker, s=size, zorder=3,
                       facecolors=colour if fill[name] else "none",
                       edgecolors="red" if quarter else ("k" if fill[name] else colour),
                       linewidths=1.3 if (quarter or not fill[name]) else 0.6,
                       alpha=0.45 if q.unsettled else 1.0)
            drawn.append(q.pattern)
            quarters = quarters or quarter
    # the wavelengths a periodic box allows: L / n for n whole wavelengths across it
    Ls = sorted({q.doc.get("Lx") for pts in maps.values() for q in pts if q.doc.get("Lx")})
    Hs = [q.H for pts in maps.values() for q in pts if q.H]
    if Ls and Hs:
        L, H = Ls[0], float(np.median(Hs))
        for n in range(1, 9):  # down to 12.5 sigma: the relation at f* = 0.9
            ax.axhline(L / n / H, color="0.6", lw=0.6, ls=":", zorder=1)
            ax.text(0.995, L / n / H, f" L/{n}", fontsize=6, color="0.45", va="center", ha="left",
                    transform=ax.get_yaxis_transform(), clip_on=False)
    for f, lam, resp in BIZON_1998:
        ax.scatter([f], [lam / BIZON_1998_H], marker="*", s=110, zorder=4, facecolors="none" if resp == "f/4" else "gold",
                   edgecolors="red" if resp == "f/4" else "k", linewidths=1.0)
    fs = np.linspace(0.15, 1.0, 200)
    _, _, e, de = DISPERSION
    ax.fill_between(fs, dispersion(fs, e - de), dispersion(fs, e + de), color="0.8", zorder=1)
    ax.plot(fs, dispersion(fs), "-", color="0.25", lw=1.4, zorder=2,
            label=r"$\lambda/H = 1.0 + 1.1\,f^{*\,-1.32\pm0.03}$ (Umbanhowar & Swinney 2000)")
    handles = [Line2D([], [], color="0.25", lw=1.4, label=ax.get_lines()[-1].get_label())]
    for name in maps:
        handles.append(Line2D([], [], ls="", marker="o", markersize=7,
                              markerfacecolor="0.5" if fill[name] else "none", markeredgecolor="k",
                              label=materials[name] + (": filled" if fill[name] else ": open")))
    for pattern in [p for p in STYLE if p in drawn]:
        handles.append(Line2D([], [], ls="", marker=STYLE[pattern][0], markerfacecolor=STYLE[pattern][1],
                              markeredgecolor="k", label=pattern))
    if quarters:
        handles.append(Line2D([], [], ls="", marker="o", markersize=7, markerfacecolor="none",
                              markeredgecolor="red", label="f/4 response: red edge"))
    handles.append(Line2D([], [], ls="", marker="*", markersize=10, markerfacecolor="gold",
                          markeredgecolor="k", label="Bizon et al. 1998, Fig. 1 (f/2; f/4 open, red)"))
    handles.append(Line2D([], [], color="0.6", lw=0.6, ls=":", label="L/n: n wavelengths across the box"))
    if not drawn:
        ax.text(0.5, 0.9, "no patterned point finished yet", ha="center", transform=ax.transAxes, color="0.4")
    ax.legend(handles=handles, fontsize=7.5, loc="upper right")
    ax.set_xlabel(FSTAR_LABEL)
    ax.set_ylabel(r"$\lambda / H$ (pattern wavelength / layer depth)")
    ax.set_title(f"Pattern wavelength against frequency ({mode}): the column density's dominant\n"
                 f"wavelength; materials side by side at each f*; faded: unsettled", fontsize=9.5)
    ax.set_xlim(0.1, 1.0)
    ax.grid(True, color="0.93", zorder=0)
    path = os.path.join(out, "wavelength.png")
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def continuations_figure(mode: str, runs: Sequence[Continuation], docs: Dict[str, Optional[dict]],
                         arrays: Dict[str, Dict[str, np.ndarray]], out: str) -> str:
    """One row per continuation: (a) each strobed frame's label against the point's cycle (the
    verdict's parity large, the other small and grey; left of the dashed line, open: the map
    point's own frames, from its digest), (b) the wavelength and the orientation coherence of
    the verdict's parity, (c) the verdict's last column density. docs: the continuations' and
    their points' digests."""
    order = list(PATTERN_LABELS.values())
    fig, axes = plt.subplots(len(runs), 3, figsize=(14.0, 3.4 * len(runs) + 0.8), squeeze=False,
                             gridspec_kw={"width_ratios": [1.35, 1.35, 1.0]})
    for row, r in zip(axes, runs):
        doc, arr = docs.get(r.name) or {}, arrays.get(r.name) or {}
        fr, v = doc.get("frames"), doc.get("verdict")
        head = f"{r.point} (Γ = {r.Gamma:g}, f* = {r.fstar:g}), {r.cycles} cycles more"
        if not fr or not v:
            for ax in row:
                ax.axis("off")
            row[0].text(0.02, 0.6, f"{head}: {doc.get('state', 'not run yet')}\n{r.why}", fontsize=9,
                        transform=row[0].transAxes, va="center")
            continue
        cyc = np.asarray(fr["cycle"], float)
        pat = np.asarray(fr["pattern"], int)
        mine = cyc.astype(int) % 2 == v["parity"]
        ax = row[0]
        y = np.array([order.index(PATTERN_LABELS.get(c, "disordered")) for c in pat])
        ax.scatter(cyc[~mine], y[~mine] - 0.15, s=6, color="0.7")

        def marks(c, codes, hollow):  # the verdict's parity, one symbol per label
            c = np.asarray(c, float)
            yy = np.array([order.index(PATTERN_LABELS.get(int(k), "disordered")) for k in codes])
            for k, name in enumerate(order):
                sel = (c.astype(int) % 2 == v["parity"]) & (yy == k)
                if np.any(sel):
                    ax.scatter(c[sel], yy[sel], s=16, marker=STYLE[name][0], linewidths=0.8,
                               facecolors="none" if hollow else STYLE[name][1], edgecolors=STYLE[name][1])
        marks(cyc, pat, False)
        before = (docs.get(r.point) or {}).get("frames") or {}
        if before.get("cycle"):  # the map point's measured frames: open markers
            marks(before["cycle"], before["pattern"], True)
        ax.axvline(doc.get("start_cycle", 0) - 0.5, color="0.4", ls="--", lw=0.8)
        ax.axvspan(v["from_cycle"] - 0.5, v["to_cycle"] + 0.5, color="#fff2cc", zorder=0)
        ax.set_yticks(range(len(order)))
        ax.set_yticklabels(order, fontsize=8)
        ax.set_ylim(-0.6, len(order) - 0.4)
        ax.set_xlabel("cycle of the point")
        ax.set_title(f"{head}:\nlabel of each frame ({'odd' if v['parity'] else 'even'} cycles large)", fontsize=8.5)
        ax = row[1]
        lam = np.asarray(fr["pattern_wavelength"], float)
        ax.plot(cyc[mine], lam[mine], ".-", color="#1f77b4", lw=0.8, ms=3)
        ax.set_xlabel("cycle of the point")
        ax.set_ylabel(r"pattern wavelength $\lambda$ [$\sigma$]", color="#1f77b4")
        ax2 = ax.twinx()
        ax2.plot(cyc[mine], np.asarray(fr["coherence"], float)[mine], ".-", color="#d62728", lw=0.8, ms=3)
        ax2.set_ylabel("orientation coherence", color="#d62728")
        ax2.set_ylim(0, 1)
        ax.axvline(doc.get("start_cycle", 0) - 0.5, color="0.4", ls="--", lw=0.8)
        labels = ", ".join(f"{n} {c}" for n, c in v["labels"].items())
        ax.set_title(f"last {VERDICT_CYCLES} cycles ({v['frames']} frames): {labels};\n"
                     f"final label {v['final']} since cycle {v['final_since']}", fontsize=8.5)
        ax = row[2]
        cd = arr.get("column_density")
        if cd is None:
            ax.axis("off")
            continue
        cd = np.asarray(cd, float)
        g = doc.get("grid", 1.0)
        mean = cd.mean() if cd.size and cd.mean() > 0 else 1.0
        im = ax.imshow(cd / mean, origin="lower", cmap="gray", vmin=0.0, vmax=2.0, interpolation="nearest",
                       extent=(0, cd.shape[1] * g, 0, cd.shape[0] * g))
        ax.set_xlabel(r"$x$ [$\sigma$]")
        ax.set_ylabel(r"$y$ [$\sigma$]")
        ax.set_title(f"cycle {doc.get('column_density_cycle')}: {v['final']}", fontsize=8.5)
        fig.colorbar(im, ax=ax, label="column density / mean", shrink=0.85)
    fig.suptitle(f"Continuations ({mode}): map points run on from their final states. Left: the pattern label "
                 f"of each strobed frame, large for the verdict's parity (open: the map point's own frames),\n"
                 f"small grey for the other parity; dashed: the continuation starts; shaded: the verdict's last "
                 f"{VERDICT_CYCLES} cycles. Middle: wavelength and orientation coherence (the verdict's parity). "
                 f"Right: its last frame", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.75 / fig.get_figheight()))
    path = os.path.join(out, "continuations.png")
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def continuations_table(runs: Sequence[Continuation], docs: Dict[str, Optional[dict]]) -> List[str]:
    lines = ["| continuation | why | state | cycles (of the point) | last 100 cycles, one parity: labels | "
             "response | λ [σ] (min–median–max) | coherence | final label since cycle | ends in |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        doc = docs.get(r.name) or {}
        v = doc.get("verdict")
        if not v:
            lines.append(f"| {r.name} | {r.why} | {doc.get('state', 'not run')} | – | – | – | – | – | – | – |")
            continue
        rng = lambda t: "–" if not t else f"{t[0]:.1f}–{t[1]:.1f}–{t[2]:.1f}"  # noqa: E731
        coh = "–" if not v["coherence"] else f"{v['coherence'][0]:.2f}–{v['coherence'][2]:.2f}"
        lines.append(
            f"| {r.name} | {r.why} | {doc.get('state')} | {doc.get('start_cycle', 0)}–{v['to_cycle']} "
            f"({'odd' if v['parity'] else 'even'}) | "
            + ", ".join(f"{n} {c}" for n, c in v["labels"].items())
            + f" of {v['frames']} | " + ", ".join(f"{n} {c}" for n, c in v["responses"].items())
            + f" | {rng(v['wavelength'])} | {coh} | {v['final']} since {v['final_since']} | **{outcome(v)}** |")
    return lines


# --- tables ------------------------------------------------------------------------------------
CSV_COLUMNS = ("point", "Gamma", "fstar", "state", "settle", "settled_cycle", "cycles_done", "pattern",
               "response", "pattern_fraction", "pattern_wavelength", "lambda_over_H", "H", "amplitude",
               "psi4", "psi6", "collisions_per_grain", "wall_s")


def write_csv(name: str, points: Sequence[Point], out: str) -> str:
    path = os.path.join(out, f"{name}.csv")
    with open(path + ".tmp", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for q in points:
            s = (q.doc.get("summary") or {})
            lam_h = (q.wavelength / q.H) if (q.wavelength and q.H and q.region and q.pattern != "flat") else None
            vals = {"point": q.p.point, "Gamma": q.p.Gamma, "fstar": q.p.fstar, "state": q.state,
                    "settle": q.settle, "cycles_done": q.cycles_done, "lambda_over_H": lam_h,
                    "wall_s": q.doc.get("wall_s")}
            w.writerow([_cell(vals[c] if c in vals else s.get(c)) for c in CSV_COLUMNS])
    os.replace(path + ".tmp", path)
    return path


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


ABBREV = {"flat": "F", "stripes": "St", "squares": "Sq", "hexagons": "Hx", "disordered": "D", "cellular": "C",
          "mixed": "M"}


def continued_labels(runs: Sequence[Continuation], docs: Dict[str, Optional[dict]]) -> Dict[str, str]:
    """Point name -> the label its continuation ends in (continuations.outcome), abbreviated as in
    the label grid ("St/4": '/4' where most of the verdict's frames are f/4); only continuations
    that finished."""
    out = {}
    for r in runs:
        doc = docs.get(r.name) or {}
        v = doc.get("verdict")
        if doc.get("state") != "finished" or not v:
            continue
        quarter = v["responses"].get("f/4", 0) > sum(v["responses"].values()) / 2
        end = outcome(v)
        out[r.point] = ABBREV.get(end, end) + ("/4" if quarter and end != "flat" else "")
    return out


def label_grid(points: Sequence[Point], continued: Optional[Dict[str, str]] = None) -> List[str]:
    """Markdown table: Gamma rows (top: highest) x f* columns, each cell the pattern's
    abbreviation, '/4' for f/4, '?' unsettled, '†' box-limited, '·' not finished, and '→X' the
    label after the point's continuation (continued: continued_labels)."""
    continued = continued or {}
    fs, gs = grid_of(points)
    at = {(q.p.fstar, q.p.Gamma): q for q in points}
    lines = ["| Γ \\ f* | " + " | ".join(f"{f:g}" for f in fs) + " |",
             "|---|" + "---|" * len(fs)]
    for g in reversed(gs):
        cells = []
        for f in fs:
            q = at.get((f, g))
            if q is None or q.region is None:
                cells.append("·" if q is None or not q.finished else "–")
                continue
            c = ABBREV.get(q.pattern, q.pattern) + ("/4" if q.response == "f/4" and q.pattern != "flat" else "")
            cells.append(c + ("?" if q.unsettled else "") + (BOX_LIMITED if q.box_limited else "")
                         + (f" →{continued[q.p.name]}" if q.p.name in continued else ""))
        lines.append(f"| {g:g} | " + " | ".join(cells) + " |")
    return lines


def onsets(points: Sequence[Point]) -> List[str]:
    """Per f*, from the finished points only (increasing Gamma): the lowest patterned point (its
    label, † where box-limited, its wavelength and envelope amplitude: a weak box-scale mode
    reads differently from a standing wave), the highest flat point below it, the edge of the
    flat layer between them (their midpoint where they are grid neighbours, else the interval),
    and the points below the patterned one not finished yet. The edge stands only if those turn
    out flat: a patterned one lowers it."""
    fs, gs = grid_of(points)
    at = {(q.p.fstar, q.p.Gamma): q for q in points}
    rows = ["| f* | last flat Γ | first patterned Γ (label) | onset Γ_c | not finished below |",
            "|---|---|---|---|---|"]
    for f in fs:
        last_flat, first, missing = None, None, []
        for g in gs:
            q = at.get((f, g))
            if q is None or q.region is None:
                missing.append(g)
            elif q.pattern == "flat":
                last_flat = g
            else:
                first = q
                break
        if first is None:
            edge = "–" if last_flat is None else f"> {last_flat:g}"
            label = "–"
        else:
            resp = f", {first.response}" if first.response else ""
            parts = [f"{first.pattern}{BOX_LIMITED if first.box_limited else ''}{resp}"]
            if first.wavelength:
                parts.append(f"λ {first.wavelength:.0f}σ")
            if first.amplitude:
                parts.append(f"amplitude {first.amplitude:.2f}σ")
            label = f"{first.p.Gamma:g} ({'; '.join(parts)})"
            if last_flat is None:
                edge = f"≤ {first.p.Gamma:g}"
            elif any(g > last_flat for g in missing):  # unfinished between the two
                edge = f"{last_flat:g}–{first.p.Gamma:g}"
            else:
                edge = f"{0.5 * (last_flat + first.p.Gamma):g}"
        below = ", ".join(f"{g:g}" for g in missing) if missing else "none"
        rows.append(f"| {f:g} | {_g(last_flat)} | {label} | {edge} | {below} |")
    return rows


def flat_amplitudes(points: Sequence[Point]) -> str:
    """", the flat points' own: 0.06–0.98σ": the range of the envelope amplitude over the map's
    finished flat points (the scale against which a weak patterned point is read); "" if none."""
    a = [q.amplitude for q in points if q.region == ("flat", "") and q.amplitude is not None]
    return f"; the flat points' own: {min(a):.2f}–{max(a):.2f}σ" if a else ""


def cost_grid(points: Sequence[Point]) -> List[str]:
    """Markdown table: Gamma rows x f* columns, the measured collisions per grain per cycle of
    every point that has run a cycle (an unfinished point: over its cycles so far, marked *)."""
    fs, gs = grid_of(points)
    at = {(q.p.fstar, q.p.Gamma): q for q in points}
    lines = ["| Γ \\ f* | " + " | ".join(f"{f:g}" for f in fs) + " |", "|---|" + "---|" * len(fs)]
    for g in reversed(gs):
        cells = []
        for f in fs:
            q = at.get((f, g))
            c = q.collisions_per_grain_cycle if q is not None else None
            cells.append("·" if c is None else f"{c:.0f}" + ("" if q.finished else "*"))
        lines.append(f"| {g:g} | " + " | ".join(cells) + " |")
    return lines


def cost_left(m: Map, points: Sequence[Point], rate: float) -> Tuple[float, float]:
    """Core-hours still needed by the map's unfinished points, least (each settles at its first
    chance) and most (each runs to its cap), at `rate` collisions/s, each point at the
    collisions per grain per cycle of maps.expected_rate (its own where it has run a cycle, else
    the f* model times its Gamma row's measured ratio)."""
    ratios = gamma_ratios(m.mu, [(q.p, q.collisions_per_grain_cycle) for q in points
                                 if q.collisions_per_grain_cycle is not None])
    lo = hi = 0.0
    for q in points:
        if q.finished or q.state == "failed":
            continue
        s = q.p.settings
        c = expected_rate(q.p, m.mu, q.collisions_per_grain_cycle, ratios)
        least = least_cycles(s)
        lo += c * s["N"] * max(least - q.cycles_done, 0)
        hi += c * s["N"] * max(s["cycles"] - q.cycles_done, 0)
    return lo / rate / 3600, hi / rate / 3600


def report(maps: "OrderedDict[str, List[Point]]", mode: str, figs: Dict[str, str], out_md: str,
           cont: Sequence[Continuation] = (), cont_docs: Optional[Dict[str, Optional[dict]]] = None) -> str:
    rel = lambda p: os.path.relpath(p, os.path.dirname(out_md))  # noqa: E731
    lines = [f"# The Γ–f* maps ({mode})", "",
             "Written by `python/maps.py` from the digests alone (docs/phase-diagrams.md says how "
             "the maps are run, the settle rule, and the published maps they are compared with).", ""]
    for k, p in figs.items():
        lines.append(f"![{k}]({rel(p)})")
    lines.append("")
    for m in MAPS[mode]:
        points = maps[m.name]
        done = [q for q in points if q.finished]
        failed = [q for q in points if q.state == "failed"]
        uns = [q for q in done if q.unsettled]
        wall = sum(q.wall_s for q in points)
        coll = sum(q.collisions for q in points)
        cost = map_cost(m)
        lines += [f"## {m.name}: {m.material}", "",
                  f"`{m.file}`: {len(done)} of {len(points)} points finished ({len(uns)} unsettled at the "
                  f"cap), {len(failed)} failed, {len(points) - len(done) - len(failed)} to run. "
                  f"Computed so far: {wall / 3600:.2f} core-hours, {coll:.3g} collisions"
                  + (f" ({coll / wall:.3g} collisions/s)" if wall > 0 else "") + ". "
                  f"Estimate for the whole map (docs/phase-diagrams.md): {cost['core_hours_fast'][0]:.1f}–"
                  f"{cost['core_hours_fast'][1]:.1f} core-hours at {RATE_FAST:.2g} collisions/s, "
                  f"{cost['core_hours_slow'][0]:.1f}–{cost['core_hours_slow'][1]:.1f} at {RATE_SLOW:.2g}.", "",
                  "Labels (F flat, St stripes, Sq squares, Hx hexagons, D disordered, C cellular, M mixed; "
                  "/4: f/4 response; ?: unsettled at the cap; †: box-limited, fewer than "
                  f"{LATTICE_POINTS} spots of its wavelength fit in the box, so no lattice label is possible "
                  "there; –: finished without a label, failed; ·: not finished; →X: the label after the point's "
                  "continuation, below):", ""]
        lines += label_grid(points, continued_labels(cont, cont_docs or {})) + [
            "", "The edge of the flat layer (increasing Γ at each f*, from the finished points; it stands "
            "only if the points not finished below it turn out flat; the first patterned point with its "
            "wavelength and the amplitude of its envelope's dominant mode, which tells a standing wave "
            f"from a weak box-scale mode{flat_amplitudes(points)}):", ""]
        lines += onsets(points) + [""]
        settled = [q.settled_cycle for q in done if q.settle == "settled" and q.settled_cycle is not None]
        if settled:
            lines += [f"Settled points: the rule was met at run cycle {min(settled):.0f}–{max(settled):.0f} "
                      f"(median {float(np.median(settled)):.0f}).", ""]
        if any(q.collisions_per_grain_cycle is not None for q in points):
            rate = coll / wall if wall > 0 else RATE_FAST
            lo, hi = cost_left(m, points, rate)
            lines += ["Collisions per grain per cycle, measured (pairs once, plate and walls; *: over the "
                      "cycles of a point not finished yet; ·: not run):", ""]
            lines += cost_grid(points) + [
                "", f"Still to compute, from these rates (a point not run yet: the model's rate at its "
                f"f* times the ratio measured/model at its Γ; at a Γ where none has run, session 12's "
                f"measured ratio where there is one, `PRIOR_RATIOS` in python/mapslib/maps.py: 12 at "
                f"Γ = 2, 32 at Γ = 4.5 with friction), at the {rate:.3g} collisions/s measured "
                f"so far: {lo:.1f}–{hi:.1f} core-hours (every point settling at its first chance – "
                f"every point at its cap).", ""]
    if cont:
        lines += ["## Continuations", "",
                  "Map points run on from their final states (python/mapslib/continuations.py; "
                  "docs/phase-diagrams.md, *Continuations*): strobed every cycle; the verdict is that of "
                  f"the frames of the last {VERDICT_CYCLES} cycles of the parity whose last frames have "
                  "the larger signal-to-noise ratio. It *ends in* its final label where that label has "
                  f"held for the last {HOLD_CYCLES} cycles or carries {MAJORITY:.0%} of those frames, else "
                  "in a mixed state.", ""]
        lines += continuations_table(cont, cont_docs or {}) + [""]
    with open(out_md + ".tmp", "w") as fh:
        fh.write("\n".join(lines) + "\n")
    os.replace(out_md + ".tmp", out_md)
    return out_md


def draw_all(mode: str, results: str, fig_dir: str, report_path: str) -> Dict[str, str]:
    os.makedirs(fig_dir, exist_ok=True)
    maps = load(mode, results)
    figs = OrderedDict()
    cont = continuations(mode, [q.p for pts in maps.values() for q in pts])
    docs = {n: read_digest(results, n) for r in cont for n in (r.name, r.point)}
    figs["phase diagrams"] = phase_diagrams(maps, mode, fig_dir, continued_labels(cont, docs))
    for m in MAPS[mode]:
        figs[f"thumbnails, {m.name}"] = thumbnails(m.name, maps[m.name], m.material, fig_dir)
    figs["wavelength"] = wavelength(maps, mode, fig_dir)
    if cont:
        figs["continuations"] = continuations_figure(
            mode, cont, docs, {r.name: read_digest_arrays(results, r.name) for r in cont}, fig_dir)
    tables = [write_csv(m.name, maps[m.name], fig_dir) for m in MAPS[mode]]
    report(maps, mode, figs, report_path, cont, docs)
    return {**figs, **{os.path.basename(t): t for t in tables}, "report": report_path}


def _g(v) -> str:
    return "–" if v is None else f"{v:g}"
