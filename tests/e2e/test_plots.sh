#!/usr/bin/env bash
# End-to-end test of the Python post-processing (python/plot_run.py, python/oscillon_io.py).
#   bash tests/e2e/test_plots.sh <oscillon binary> <source dir>
# Runs a tiny two-stage run (500 grains, 4 + 4 cycles, the second stage at another Gamma) in a
# temporary directory, makes the figures with plot_run.py and checks: every expected PNG exists,
# is non-empty and is a PNG; summary.csv has its header and one row per stage; results.h5 opens
# with h5py and holds the groups the plots read; trajectory.gsd opens with
# gsd.hoomd.open(path, 'rb') and its lab coordinates lie in the box; the figures' content: the
# expected number of axes, data in every panel, colour bars, titles, and no blank PNG. Takes a
# few seconds.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_plots "$@"
[ -f "$SRC/python/plot_run.py" ] || die "$SRC/python/plot_run.py not found"
[ -x "$PY" ] || die "$PY not found (the plots need Debian's python3 with numpy, matplotlib, h5py, gsd)"
missing=$("$PY" -c '
import importlib
print(" ".join(m for m in ("numpy", "matplotlib", "h5py", "gsd.hoomd") if importlib.util.find_spec(m.split(".")[0]) is None))' 2>&1) \
  || die "$PY cannot run: $missing"
[ -z "$missing" ] || die "$PY lacks the modules: $missing"

cat > "$work/tiny.toml" <<'TOML'
[system]
N = 500
Lx = 16
Ly = 8
seed = 5
[output]
strobe_every = 2
gsd_every = 2
[[stage]]
name = "frictional"
cycles = 4
[[stage]]
name = "higher-3.4"
cycles = 4
[stage.drive]
Gamma = 3.4
[stage.plate]
mu = 0
TOML

run="$work/run"
out=$("$OSC" run "$work/tiny.toml" -o "$run" -q 2>&1); rc=$?
[ $rc -eq 0 ] || die "oscillon run failed (rc=$rc): $out"
pass "tiny run finished"

# plot_run.py run through a probe of its one save() (python/plot_run.py): for every figure, the
# number of axes and what each draws, recorded before it is written.
listing=$("$PY" - "$run" "$SRC/python" "$work/probe.json" 2>"$work/plot.err" <<'PYEOF'
import json, sys, numpy as np
run, pydir, out = sys.argv[1:]
sys.path.insert(0, pydir)
import plot_run
seen, save = {}, plot_run.save
def probe(fig, path, written):
    axes = []
    for ax in fig.axes:
        def varies(y):
            y = np.asarray(y, float)
            y = y[np.isfinite(y)]
            return y.size >= 2 and y.max() > y.min()
        lines = sum(1 for l in ax.get_lines() if varies(l.get_ydata()))
        images = sum(1 for im in ax.get_images() if np.nanstd(np.asarray(im.get_array(), float)) > 0)
        collections = sum(1 for c in ax.collections if len(c.get_offsets()) > 0 or len(c.get_paths()) > 0)
        axes.append({"lines": lines, "images": images, "collections": collections,
                     "colorbar": hasattr(ax, "_colorbar"),
                     "labelled": bool(ax.get_xlabel() or ax.get_ylabel() or ax.get_title())})
    seen[path.rsplit("/", 1)[-1]] = {"axes": axes, "title": bool(fig._suptitle and fig._suptitle.get_text())
                                     or any(ax.get_title() for ax in fig.axes)}
    save(fig, path, written)
plot_run.save = probe
rc = plot_run.main([run])
json.dump(seen, open(out, "w"))
sys.exit(rc)
PYEOF
); rc=$?
if [ $rc -ne 0 ]; then
  cat "$work/plot.err"
  die "plot_run.py failed (rc=$rc)"
fi
pass "plot_run.py ran"

expected="fig2_spacetime.png fig3_column_density.png amplitude.png timeseries.png
          fig5_hydro_frictional.png fig5_hydro_higher-3.4.png fig1_amplitude_vs_gamma.png"
for f in $expected; do
  p="$run/images/$f"
  if [ ! -s "$p" ]; then
    fail "$f missing or empty"
  elif [ "$(head -c 8 "$p" | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ]; then
    fail "$f is not a PNG file"
  elif ! grep -qxF "$p" <<<"$listing"; then
    fail "$f was written but not listed by plot_run.py"
  else
    pass "$f written"
  fi
done
while read -r p; do
  [ -s "$p" ] || fail "plot_run.py listed $p, which is missing or empty"
done <<<"$listing"

# Content, not just a file: each figure has the expected number of axes (panels; colour bars and
# twin axes counted), every data panel draws data (a line that is not constant, an image that is
# not uniform, or points), image figures carry a colour bar, every figure a title and labelled
# axes; and every PNG, the engine's own included, is not blank (pixel statistics).
check=$("$PY" - "$work/probe.json" "$run/images" <<'PYEOF' 2>&1
import json, sys, glob, numpy as np
import matplotlib.image as mpimg
seen, images = json.load(open(sys.argv[1])), sys.argv[2]
expected_axes = {"fig2_spacetime.png": 2, "fig3_column_density.png": 2, "amplitude.png": 2,
                 "timeseries.png": 4, "fig5_hydro_frictional.png": 16,
                 "fig5_hydro_higher-3.4.png": 16, "fig1_amplitude_vs_gamma.png": 1}
bad = []
for name, n in expected_axes.items():
    fig = seen.get(name)
    if fig is None:
        bad.append(f"{name}: not drawn"); continue
    axes = fig["axes"]
    if len(axes) != n: bad.append(f"{name}: {len(axes)} axes, expected {n}")
    data = [a for a in axes if not a["colorbar"]]
    empty = [i for i, a in enumerate(data) if a["lines"] + a["images"] + a["collections"] == 0]
    if empty: bad.append(f"{name}: panels {empty} draw nothing")
    if any(a["images"] for a in data) and not any(a["colorbar"] for a in axes):
        bad.append(f"{name}: an image without a colour bar")
    if not fig["title"]: bad.append(f"{name}: no title")
    if not any(a["labelled"] for a in data): bad.append(f"{name}: no axis labels")
for p in sorted(glob.glob(images + "/*.png")):
    im = mpimg.imread(p).astype(float)
    im = im[..., :3] if im.ndim == 3 else im[..., None]
    bg = np.median(im.reshape(-1, im.shape[-1]), axis=0)
    drawn = (np.abs(im - bg).max(axis=-1) > 0.05).mean()
    if im.std() < 0.05 or drawn < 0.02:
        bad.append(f"{p.rsplit('/', 1)[-1]}: blank (pixel std {im.std():.3f}, {100 * drawn:.1f}% drawn)")
print("\n".join(bad) if bad else "ok")
PYEOF
)
[ "$check" = ok ] && pass "figures: expected axes, data in every panel, colour bars, titles; no PNG blank" || fail "figure content: $check"

csv="$run/summary.csv"
if [ ! -s "$csv" ]; then
  fail "summary.csv missing or empty"
else
  check=$("$PY" - "$csv" <<'PY' 2>&1
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
need = ["stage", "name", "Gamma", "f", "cycles", "collisions_per_grain", "rot_trans_ratio",
        "amplitude_mean", "amplitude_std", "wavelength"]
missing = [c for c in need if c not in (rows[0] if rows else {})]
assert not missing, f"columns missing: {missing}"
assert [r["name"] for r in rows] == ["frictional", "higher-3.4"], f"stages: {[r['name'] for r in rows]}"
assert abs(float(rows[0]["Gamma"]) - 3.0) < 1e-6 and abs(float(rows[1]["Gamma"]) - 3.4) < 1e-6, "Gamma"
for r in rows:
    for c in ("collisions_per_grain", "rot_trans_ratio", "amplitude_mean", "wavelength"):
        v = float(r[c])
        assert math.isfinite(v) and v > 0, f"{r['name']}: {c} = {r[c]}"
print("ok")
PY
)
  [ "$check" = ok ] && pass "summary.csv has one complete row per stage" || fail "summary.csv: $check"
fi

check=$("$PY" - "$run/results.h5" <<'PY' 2>&1
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    for name in ("timeseries/cycle", "timeseries/collisions_per_grain", "strobe/amplitude",
                 "strobe/profile", "strobe/column_density", "hydro/frictional/nu",
                 "hydro/higher-3.4/T"):
        assert name in f, f"{name} missing"
    assert f["timeseries/cycle"].shape == (8,), f"timeseries rows: {f['timeseries/cycle'].shape}"
    assert f["strobe/cycle"].shape == (4,), f"strobe frames: {f['strobe/cycle'].shape}"
print("ok")
PY
)
[ "$check" = ok ] && pass "results.h5 opens with h5py" || fail "results.h5: $check"

check=$("$PY" - "$run/trajectory.gsd" <<'PY' 2>&1
import sys, gsd.hoomd, numpy as np
with gsd.hoomd.open(sys.argv[1], "rb") as t:
    assert len(t) == 4, f"{len(t)} frames"
    fr = t[-1]
    assert fr.particles.N == 500, f"N = {fr.particles.N}"
    box = fr.configuration.box
    log = {k.split("/")[-1]: float(np.ravel(v)[0]) for k, v in fr.log.items()}  # gsd 2 / 3 keys
    r = fr.particles.position + np.array([box[0] / 2, box[1] / 2, log["z_offset"]])
    assert (r[:, 0] >= 0).all() and (r[:, 0] < 16).all() and (r[:, 1] >= 0).all() and (r[:, 1] < 8).all(), "x, y"
    assert (r[:, 2] > -box[2] / 2).all() and (r[:, 2] < box[2] / 2).all(), "z"
print("ok")
PY
)
[ "$check" = ok ] && pass "trajectory.gsd opens with gsd.hoomd.open(path, 'rb')" || fail "trajectory.gsd: $check"

check=$(cd "$SRC/python" && "$PY" -c "
import oscillon_io as o
r = o.RunDir('$run')
fr = list(r.frames())
assert len(fr) == 4 and fr[-1].cycle == 6, [f.cycle for f in fr]
assert (fr[-1].r[:, 0] >= 0).all() and (fr[-1].r[:, 1] < 8).all()
assert [s.name for s in r.stages()] == ['frictional', 'higher-3.4']
assert list(r.hydro()) == ['frictional', 'higher-3.4'], list(r.hydro())
print('ok')" 2>&1)
[ "$check" = ok ] && pass "oscillon_io reads the run" || fail "oscillon_io: $check"

e2e_finish
