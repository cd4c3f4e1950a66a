#!/usr/bin/env bash
# End-to-end test of the Python post-processing (python/plot_run.py, python/oscillon_io.py).
#   bash tests/e2e/test_plots.sh <oscillon binary> <source dir>
# Runs a tiny two-stage run (500 grains, 4 + 4 cycles, the second stage at another Gamma) in a
# temporary directory, makes the figures with plot_run.py and checks: every expected PNG exists,
# is non-empty and is a PNG; summary.csv has its header and one row per stage; results.h5 opens
# with h5py and holds the groups the plots read; trajectory.gsd opens with
# gsd.hoomd.open(path, 'rb') and its lab coordinates lie in the box. Takes a few seconds.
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

listing=$("$PY" "$SRC/python/plot_run.py" "$run" 2>"$work/plot.err"); rc=$?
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
