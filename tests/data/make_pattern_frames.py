#!/usr/bin/python3
"""The labelled real test set of the pattern classifier (issue 18): column-density frames of real
runs, each labelled by eye, stored as tests/data/pattern_frames.h5 (float32, gzip) and drawn with
the labels in tests/data/pattern_frames.png.

Sources: the strobed snapshots of the paper's runs (paper/results/*/digest.h5,
snapshots/column_density) and the issue's run at the hexagon conditions with sidewalls (Gamma =
4.0, f* = 0.38, e0 = 0.7, beta0 = 0.35, mu = 0.5, H = 5.4 sigma, walls = "xy", strobed every
cycle): tests/data/hex100-walls.toml (60,000 grains in 100 x 100 sigma, 40 cycles; 831 s on one
core, 3.0e8 collisions). Left out: exact duplicates (every Fig. 3 continuation starts from the
same frame) and every frame whose wavelength is more than a third of the box (fewer than three
wavelengths across: no lattice can be judged): the Fig. 4 frames of long wavelength, and the
settled frames of tests/data/hex60-walls.toml (60 x 60 sigma with sidewalls, lambda = 21 sigma:
four to six cells inside the walls; the run that showed the issue's 100-sigma box is needed).

    /usr/bin/python3 tests/data/make_pattern_frames.py [--run hex100-walls=RUN/results.h5]
        [--binary build/oscillon]

where RUN is `oscillon run tests/data/hex100-walls.toml -o RUN`; a new run not given has its
frames carried over from the current tests/data/pattern_frames.h5 (so the set regenerates without
rerunning them). Each frame is the dataset frames/NNN ((ny, nx), grains per cell) with attributes
source, cycle, Lx, Ly, walls and label (the judgement below). The figure shows the judgement and
what `oscillon classify` says (with its confidence); the C++ test
(tests/unit/test_output_pattern_realset.cpp) asserts how often they agree.
"""
import argparse, csv, io, json, os, subprocess, sys, tempfile
import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# The judgement, by looking at each frame (run, cycle) -> label. Fig. 3 (200 x 200, lambda ~ 28):
# square networks of bright nodes and ridges around dark cells = squares; once the plate or
# grain friction is removed the network becomes irregular = cellular. Fig. 4 (100 x 100):
# stripes, cells, spots. First judged on 180-pixel thumbnails; fig3-nofriction c10, c20, c58,
# fig3-walls-b c10, c20 and fig4-b c40 were judged again on larger pictures (disordered ->
# cellular, squares -> cellular, disordered -> stripes: the cells' walls and the stripes'
# domains were not visible on the thumbnails).
LABELS = {
    "fig3-a": {0: "squares", 10: "squares", 20: "squares", 40: "squares", 58: "squares"},
    "fig3-b": {10: "squares", 20: "squares", 40: "cellular", 58: "cellular"},
    "fig3-c": {10: "squares", 20: "cellular", 40: "cellular", 58: "cellular"},
    "fig3-e01": {10: "squares", 20: "squares", 40: "cellular", 58: "cellular"},
    "fig3-mu0.1": {10: "squares", 20: "squares", 40: "squares", 58: "squares"},
    "fig3-mu0.2": {10: "squares", 20: "squares", 40: "squares", 58: "squares"},
    "fig3-mu0.3": {10: "squares", 20: "squares", 40: "squares", 58: "squares"},
    "fig3-mu0.4": {10: "squares", 20: "squares", 40: "squares", 58: "squares"},
    "fig3-nofriction": {10: "cellular", 20: "cellular", 40: "cellular", 58: "cellular"},
    "fig3-smoothwalls-b": {0: "squares", 10: "squares", 20: "squares", 40: "cellular", 58: "cellular"},
    "fig3-smoothwalls-squares": {20: "cellular", 50: "cellular", 98: "squares"},
    "fig3-squares": {20: "cellular", 50: "cellular", 98: "squares"},
    "fig3-walls-b": {0: "squares", 10: "cellular", 20: "cellular", 40: "cellular", 58: "cellular"},
    "fig3-walls-squares": {20: "cellular", 50: "cellular", 98: "squares"},
    "fig4-a-e03": {0: "disordered"},
    "fig4-b-e03": {10: "stripes", 20: "stripes", 40: "stripes", 58: "stripes"},
    "fig4-b": {40: "stripes", 80: "stripes", 120: "stripes", 180: "stripes", 218: "stripes"},
    "fig4-c-e03": {10: "disordered", 20: "disordered", 40: "cellular", 58: "cellular"},
    "fig4-c": {40: "cellular", 80: "stripes", 120: "stripes", 180: "cellular", 218: "cellular"},
    # (hex60-walls, cycles 33-36, f/2 hexagons in a 60-sigma box: left out, lambda = 21 sigma is
    # more than a third of the box; see the docstring.)
    # The same, 100 x 100 sigma, settled (cycles 28-39 of 40): a hexagonal array of holes inside a
    # honeycomb of ridges (even cycles) and of bright spots (odd cycles), distorted, a few defects.
    "hex100-walls": {c: "hexagons" for c in range(28, 40)},
}

# A second look (issue 18's second session, on larger pictures with the classifier's numbers)
# that doubts the judgement above; the judgement is kept (the test counts it), the doubt is shown
# on the contact sheet in blue. (A doubt about fig4-c-e03 c40, "ridge pieces, no closed cells", was
# withdrawn on a third look, the integrator's: its ridges close around several low cells.)
SECOND_LOOK = {
    ("fig4-c-e03", 58): "2nd look: stripes? (long dark lanes, ridges mostly parallel)",
    ("fig4-c", 180): "2nd look: stripes? (dark lanes between parallel ridges)",
}

# The new runs (tests/data/NAME.toml): box Lx, Ly [sigma] and walls.
NEW_RUNS = {"hex100-walls": (100.0, 100.0, "xy")}


def walls_of(digest: dict) -> str:
    for s in (digest.get("definition") or {}).get("sets", []):
        if s.startswith("system.walls="):
            return s.split("=", 1)[1]
    return "none"


def stored_frames(path: str) -> dict:
    """(source, cycle) -> frame of an existing set (to carry a new run's frames over)."""
    if not os.path.exists(path):
        return {}
    with h5py.File(path, "r") as f:
        return {(ds.attrs["source"], int(ds.attrs["cycle"])): ds[()] for ds in f["frames"].values()}


def frames(run_results: dict, stored: dict):
    """(source, cycle, Lx, Ly, walls, frame) of every labelled frame, duplicates left out."""
    seen = []
    for run, cycles in LABELS.items():
        if run in NEW_RUNS:
            Lx, Ly, walls = NEW_RUNS[run]
            if run in run_results:
                with h5py.File(run_results[run], "r") as f:
                    cyc = list(f["strobe/cycle"][()].astype(int))
                    cd = f["strobe/column_density"][()]
                got = {c: cd[cyc.index(c)] for c in cycles}
            else:
                missing = [c for c in cycles if (run, c) not in stored]
                if missing:
                    raise SystemExit(f"{run}: cycles {missing} are not in the stored set; give --run "
                                     f"{run}=RUN/results.h5 (oscillon run tests/data/{run}.toml -o RUN)")
                got = {c: stored[(run, c)] for c in cycles}
            for c in cycles:
                yield run, c, Lx, Ly, walls, np.asarray(got[c], np.float32)
            continue
        d = os.path.join(ROOT, "paper", "results", run)
        dg = json.load(open(os.path.join(d, "digest.json")))
        f = h5py.File(os.path.join(d, "digest.h5"), "r")
        cyc = list(f["snapshots/cycle"][()].astype(int))
        cd = f["snapshots/column_density"][()]
        for c in cycles:
            fr = cd[cyc.index(c)].astype(np.float32)
            if any(fr.shape == s.shape and np.array_equal(fr, s) for s in seen):
                raise SystemExit(f"{run} cycle {c} duplicates an earlier frame: leave it out of LABELS")
            seen.append(fr)
            yield run, c, float(dg["Lx"]), float(dg["Ly"]), walls_of(dg), fr


def classify(binary: str, path: str, name: str, Lx: float, Ly: float, walls: str) -> dict:
    out = subprocess.run([binary, "classify", path, "--dataset", name, "--Lx", str(Lx), "--Ly", str(Ly),
                          "--walls", walls], check=True, capture_output=True, text=True).stdout
    return next(csv.DictReader(io.StringIO(out)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", action="append", default=[], metavar="NAME=RESULTS.h5",
                    help="results.h5 of the run of tests/data/NAME.toml (one of " + ", ".join(NEW_RUNS) +
                    "); a run not given has its frames carried over from the current set")
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "oscillon"))
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "data"))
    a = ap.parse_args()
    h5 = os.path.join(a.out, "pattern_frames.h5")
    tmp = h5 + ".tmp"
    runs = dict(r.split("=", 1) for r in a.run)
    unknown = set(runs) - set(NEW_RUNS)
    if unknown:
        raise SystemExit(f"--run {sorted(unknown)}: not one of {', '.join(NEW_RUNS)}")
    stored = stored_frames(h5)
    rows = []
    with h5py.File(tmp, "w") as f:
        f.attrs["description"] = ("real column-density frames (grains per cell, row = y) labelled by eye; "
                                  "tests/data/make_pattern_frames.py")
        for k, (run, c, Lx, Ly, walls, fr) in enumerate(frames(runs, stored)):
            ds = f.create_dataset(f"frames/{k:03d}", data=np.asarray(fr, np.float32), compression="gzip",
                                  compression_opts=9, shuffle=True)
            for key, v in (("source", run), ("cycle", c), ("Lx", Lx), ("Ly", Ly), ("walls", walls),
                           ("label", LABELS[run][c])):
                ds.attrs[key] = v
            rows.append((k, run, c, Lx, Ly, walls, LABELS[run][c], fr))
        f.attrs["frames"] = len(rows)
    os.replace(tmp, h5)
    got = [classify(a.binary, h5, f"frames/{k:03d}", Lx, Ly, w) for k, _, _, Lx, Ly, w, _, _ in rows]
    agree = sum(g["label"] == r[6] for g, r in zip(got, rows))
    print(f"{len(rows)} frames, classifier agrees on {agree} ({100 * agree / len(rows):.0f}%)")
    for g, r in zip(got, rows):
        if g["label"] != r[6]:
            print(f"  #{r[0]} {r[1]} c{r[2]}: judged {r[6]}, classifier {g['label']} ({g['reason']})")
    sheet(rows, got, agree, os.path.join(a.out, "pattern_frames.png"))
    return 0


def sheet(rows, got, agree, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cols = 9
    nrow = (len(rows) + cols - 1) // cols
    fig, axs = plt.subplots(nrow, cols, figsize=(2.1 * cols, 2.35 * nrow + 0.8))
    vmax = 12
    for ax in axs.flat:
        ax.axis("off")
    for ax, r, g in zip(axs.flat, rows, got):
        k, run, c, Lx, Ly, walls, lab, fr = r
        im = ax.imshow(fr, cmap="gray", origin="lower", extent=[0, Lx, 0, Ly], vmin=0, vmax=vmax)
        ax.axis("on")
        ax.set_xticks([0, Lx])
        ax.set_yticks([0, Ly])
        ax.tick_params(labelsize=5, length=2, pad=1)
        ok = g["label"] == lab
        ax.set_title(f"#{k} {run} c{c}{' walls' if walls != 'none' else ''}\njudged {lab}\n"
                     f"classifier {g['label']} {float(g['confidence']):.2f}", fontsize=5.5,
                     color="k" if ok else "C3")
        if (run, c) in SECOND_LOOK:
            ax.text(0.5, -0.16, SECOND_LOOK[(run, c)].replace(" (", "\n("), transform=ax.transAxes,
                    ha="center", va="top", fontsize=5, color="C0")
    fig.suptitle(f"Real column-density frames (x, y in σ; grey: grains per 1σ cell), labelled by eye "
                 f"(judged) and by oscillon classify (label, confidence): {agree} of {len(rows)} agree; "
                 f"red: they differ; blue: a second look doubts the judgement (kept)", fontsize=10)
    fig.subplots_adjust(left=0.02, right=0.93, top=1 - 0.9 / fig.get_figheight(), bottom=0.01, hspace=0.75,
                        wspace=0.25)
    fig.colorbar(im, cax=fig.add_axes([0.95, 0.35, 0.012, 0.3]), label="grains per cell")
    fig.savefig(path, dpi=80)


if __name__ == "__main__":
    sys.exit(main())
