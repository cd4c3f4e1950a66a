#!/usr/bin/python3
"""Phase diagram and wavelength plot of an oscillon sweep directory (`oscillon sweep`).

    /usr/bin/python3 python/plot_sweep.py SWEEP_DIR [--out SWEEP_DIR]

Reads SWEEP_DIR/summary.csv (one row per point, docs/outputs.md "Sweep directories") and writes
  phase-diagram.png  Gamma against f*, one symbol and colour per pattern type (flat, stripes,
                     squares, hexagons, disordered, cellular; mixed: no majority), filled for an f/2
                     response, open for f/4 and pale where it is undetermined
                     (the `response` column), as in the phase diagrams of vibrated-layer papers;
                     a dashed red ring: unsettled (`settle`: the settle rule's cap was reached);
                     one panel per combination of the other axes (e.g. grains.mu = 0 and 0.5)
  wavelength.png     dominant wavelength lambda / H (`pattern_wavelength` / `H`) against f* for
                     the patterned points (stripes, squares, hexagons), coloured by Gamma, with
                     the median over Gamma at each f* joined by a line; same panels
`oscillon sweep` runs this script at the end of a sweep (and with --summary-only); run it by
hand after editing, or when the binary could not find it.

Needs numpy and matplotlib: run it with Debian's /usr/bin/python3.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import sys
from collections import OrderedDict
from typing import Dict, List, Sequence, Tuple

sys.dont_write_bytecode = True

import numpy as np  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.colors  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

DPI = 130
# pattern -> (marker, colour, size)
STYLE = OrderedDict([
    ("flat", ("o", "#9e9e9e", 28)),
    ("stripes", ("D", "#1f77b4", 40)),
    ("squares", ("s", "#d62728", 46)),
    ("hexagons", ("h", "#2ca02c", 60)),
    ("disordered", ("X", "#444444", 44)),
    ("cellular", ("p", "#ff7f0e", 52)),
    ("mixed", ("*", "#9467bd", 60)),  # no label has a majority of the point's last frames
])
PATTERNED = ("stripes", "squares", "hexagons")
UNSETTLED = "#e31a1c"  # the ring of a point that reached the settle rule's cap unsettled
# A patterned point whose response (f/2 or f/4) is undetermined is drawn in its pattern's colour
# mixed with this much white, without an outline (symbol_fill): neither filled-and-outlined (f/2)
# nor hollow (f/4).
UNDETERMINED_WHITE = 0.6
DRIVE_KEYS = ("Gamma", "fstar", "A", "f")  # axes that place a point in the (f*, Gamma) plane


def note(msg: str) -> None:
    print(f"plot_sweep: {msg}", file=sys.stderr)


def number(s: str) -> float:
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def read_summary(path: str) -> Tuple[List[str], List[Dict[str, str]]]:
    """The axis keys (the columns between `point` and `state`) and the rows."""
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames or []
        rows = list(reader)
    if "point" not in header or "state" not in header:
        raise SystemExit(f"plot_sweep: {path} is not a sweep summary (no point/state columns)")
    axes = header[header.index("point") + 1:header.index("state")]
    return axes, rows


def panel_axes(axes: Sequence[str]) -> List[str]:
    """Axes other than the drive: each combination of their values gets its own panel."""
    return [a for a in axes if a.split(".")[-1] not in DRIVE_KEYS]


def panels(rows: Sequence[Dict[str, str]], others: Sequence[str]) -> "OrderedDict[tuple, list]":
    out: "OrderedDict[tuple, list]" = OrderedDict()
    for r in rows:
        out.setdefault(tuple(r[a] for a in others), []).append(r)
    return out


def panel_title(others: Sequence[str], key: tuple) -> str:
    return ", ".join(f"{a} = {v}" for a, v in zip(others, key))


def make_grid(n: int, width: float = 5.2, height: float = 4.4):
    cols = min(n, 3)
    rows = int(math.ceil(n / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    for ax in axs.flat[n:]:
        ax.set_visible(False)
    return fig, list(axs.flat[:n])


def symbol_fill(pattern: str, response: str, colour: str) -> Tuple[str, str, float]:
    """(face colour, edge colour, edge width) of a label's symbol: filled and outlined for an
    f/2 response (and for flat), hollow for f/4, pale and without an outline where the response
    is undetermined (a box-scale pattern whose strobed frames do not tell f/2 from f/4)."""
    if pattern == "flat" or response == "f/2":
        return colour, "k", 0.6
    if response == "f/4":
        return "none", colour, 1.4
    pale = matplotlib.colors.to_hex([(1 - UNDETERMINED_WHITE) * c + UNDETERMINED_WHITE
                                     for c in matplotlib.colors.to_rgb(colour)])
    return pale, pale, 0.6


def draw_symbol(ax, x: float, y: float, pattern: str, response: str, unsettled: bool) -> None:
    """One labelled point of a phase diagram (STYLE, symbol_fill), ringed in dashed red when it
    reached the settle rule's cap unsettled (src/analysis/settle.hpp)."""
    marker, colour, size = STYLE[pattern]
    face, edge, width = symbol_fill(pattern, response, colour)
    ax.scatter([x], [y], marker=marker, s=size, zorder=3, linewidths=width, facecolors=face,
               edgecolors=edge)
    if unsettled:
        ax.scatter([x], [y], marker="o", s=size * 3.2, facecolors="none", edgecolors=UNSETTLED,
                   linewidths=1.0, linestyle="--", zorder=4)


def legend_symbol(pattern: str, response: str) -> Line2D:
    """The legend entry of a (pattern, response) drawn by draw_symbol."""
    marker, colour, size = STYLE[pattern]
    face, edge, width = symbol_fill(pattern, response, colour)
    label = pattern + (f" ({response})" if response else
                       "" if pattern == "flat" else " (response undetermined)")
    return Line2D([], [], ls="", marker=marker, markersize=math.sqrt(size), markerfacecolor=face,
                  markeredgecolor=edge, markeredgewidth=width, label=label)


def phase_diagram(axes: Sequence[str], rows: Sequence[Dict[str, str]], out: str, title: str) -> None:
    others = panel_axes(axes)
    groups = panels(rows, others)
    fig, axs = make_grid(len(groups))
    seen = OrderedDict()
    for ax, (key, group) in zip(axs, groups.items()):
        for r in group:
            x, y = number(r["fstar"]), number(r["Gamma"])
            pattern, response = r.get("pattern", ""), r.get("response", "")
            if r.get("state") != "finished" or pattern not in STYLE:
                ax.scatter([x], [y], marker=".", color="#cccccc", s=20, zorder=1)
                seen.setdefault(("not finished", ""), None)
                continue
            draw_symbol(ax, x, y, pattern, response, r.get("settle") == "unsettled")
            seen.setdefault((pattern, response if pattern != "flat" else ""), None)
            if r.get("settle") == "unsettled":
                seen.setdefault(("unsettled", ""), None)
        ax.set_xlabel(r"$f^* = f\,\sqrt{H/g}$")
        ax.set_ylabel(r"$\Gamma = A\,(2\pi f)^2/g$")
        if others:
            ax.set_title(panel_title(others, key), fontsize=10)
        ax.grid(True, color="0.92", zorder=0)
    handles = []
    order = list(STYLE) + ["unsettled", "not finished"]
    for (pattern, response) in sorted(seen, key=lambda pr: (order.index(pr[0]), pr[1])):
        if pattern == "unsettled":
            handles.append(Line2D([], [], ls="", marker="o", markersize=10, markerfacecolor="none",
                                  markeredgecolor=UNSETTLED, label="unsettled (at the cap)"))
            continue
        if pattern == "not finished":
            handles.append(Line2D([], [], ls="", marker=".", color="#cccccc", label="not finished / no data"))
            continue
        handles.append(legend_symbol(pattern, response))
    if handles:
        fig.legend(handles=handles, loc="upper center", ncol=min(len(handles), 5), frameon=False,
                   bbox_to_anchor=(0.5, 1.0))
    fig.suptitle(title, y=1.06 if handles else 1.0, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93 if handles else 1))
    fig.savefig(out, dpi=DPI, bbox_inches="tight")
    plt.close(fig)


def wavelength_plot(axes: Sequence[str], rows: Sequence[Dict[str, str]], out: str, title: str) -> None:
    others = panel_axes(axes)
    groups = panels(rows, others)
    fig, axs = make_grid(len(groups))
    gammas = [number(r["Gamma"]) for r in rows]
    finite = [g for g in gammas if math.isfinite(g)]
    norm = matplotlib.colors.Normalize(min(finite, default=0), max(finite, default=1))
    cmap = plt.get_cmap("viridis")
    drawn = False
    for ax, (key, group) in zip(axs, groups.items()):
        pts = []
        for r in group:
            lam, H = number(r.get("pattern_wavelength")), number(r.get("H"))
            if r.get("state") != "finished" or r.get("pattern") not in PATTERNED or not (lam > 0 and H > 0):
                continue
            pts.append((number(r["fstar"]), lam / H, number(r["Gamma"]), r["pattern"]))
        for fs, y, g, pattern in pts:
            marker, _, size = STYLE[pattern]
            ax.scatter([fs], [y], marker=marker, s=size, color=cmap(norm(g)), edgecolors="k", linewidths=0.5,
                       zorder=3)
        if pts:
            drawn = True
            by_f: Dict[float, List[float]] = {}
            for fs, y, _, _ in pts:
                by_f.setdefault(fs, []).append(y)
            xs = sorted(by_f)
            ax.plot(xs, [float(np.median(by_f[x])) for x in xs], "-", color="0.5", lw=1, zorder=2,
                    label="median over Gamma")
        else:
            ax.text(0.5, 0.5, "no stripes, squares or hexagons", ha="center", va="center",
                    transform=ax.transAxes, color="0.4")
        ax.set_xlabel(r"$f^* = f\,\sqrt{H/g}$")
        ax.set_ylabel(r"$\lambda / H$")
        if others:
            ax.set_title(panel_title(others, key), fontsize=10)
        ax.grid(True, color="0.92", zorder=0)
    if drawn:
        sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
        sm.set_array([])
        fig.colorbar(sm, ax=axs, label=r"$\Gamma$", shrink=0.9)
        handles = [Line2D([], [], ls="", marker=STYLE[p][0], markerfacecolor="w", markeredgecolor="k", label=p)
                   for p in PATTERNED]
        axs[0].legend(handles=handles, fontsize=8, loc="upper right")
    fig.suptitle(title, fontsize=11)
    fig.savefig(out, dpi=DPI, bbox_inches="tight")
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("--out", help="where the pictures go (default: the sweep directory)")
    a = ap.parse_args(argv)
    summary = os.path.join(a.sweep_dir, "summary.csv")
    if not os.path.exists(summary):
        note(f"{summary} does not exist: make it with `oscillon sweep SWEEP.toml -o {a.sweep_dir} --summary-only`")
        return 2
    axes, rows = read_summary(summary)
    if not rows:
        note(f"{summary} has no points")
        return 2
    out = a.out or a.sweep_dir
    os.makedirs(out, exist_ok=True)
    name = os.path.basename(os.path.abspath(a.sweep_dir))
    done = sum(1 for r in rows if r.get("state") == "finished")
    title = f"{name}: {done} of {len(rows)} points finished"
    p1 = os.path.join(out, "phase-diagram.png")
    phase_diagram(axes, rows, p1, title)
    p2 = os.path.join(out, "wavelength.png")
    wavelength_plot(axes, rows, p2, title)
    print(f"wrote {p1}")
    print(f"wrote {p2}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
