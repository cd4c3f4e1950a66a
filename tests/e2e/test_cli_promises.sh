#!/usr/bin/env bash
# End-to-end: promises of the README's Command line and Run files not covered elsewhere.
#   bash tests/e2e/test_cli_promises.sh <oscillon binary> <source dir>
# Checks:
#  * the demo (`run` with no file) at tiny size: the built-in stage with --set reductions runs to
#    its end; a second run into the same directory is refused (exit 2) unless --force, which
#    starts over;
#  * `--help` of every subcommand prints its usage (exit 0);
#  * a pile-up (inelastic collapse: constant e = 0.1, grains on a plate at Gamma = 0.5) is exit
#    status 1 with a message that says what happened; with the TC model (grains.tc, plate.tc)
#    the same layer runs;
#  * sidewalls and a lid from a run file (system.walls = "xy", system.lid): the run collides with
#    them and every grain stays inside the box below the lid (trajectory.gsd); a lid alone over
#    periodic sides is hit (every grain-wall collision then is a lid collision).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_cli_promises "$@"

status_field() {  # dir key
  "$PY" -c 'import json, sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1/status.json" "$2" 2>/dev/null
}

# --- the demo, tiny --------------------------------------------------------------------------------
tiny=(--set system.N=150 --set system.Lx=10 --set system.Ly=6 --set stage.1.cycles=2)
"$OSC" run "${tiny[@]}" -o "$work/demo" -q; rc=$?
[ $rc -eq 0 ] && [ "$(status_field "$work/demo" cycle)" = 2 ] && grep -q "finished 2 cycles" "$work/demo/log.txt" \
  && grep -q "150 grains, 10 x 6 box" "$work/demo/log.txt" \
  && pass "the demo with --set reductions runs its 2 cycles" || fail "demo: rc=$rc $(cat "$work/demo/log.txt" 2>/dev/null)"
"$PY" - "$work/demo/results.h5" <<'PYEOF' && pass "the demo wrote its results (2 cycles of time series)" || fail "demo results.h5"
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    assert f["timeseries/time"].shape[0] == 2, f["timeseries/time"].shape
PYEOF
out=$("$OSC" run "${tiny[@]}" -o "$work/demo" -q 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q -- "--force" <<<"$out" && pass "a second run into a run directory is refused (rc=2, names --force)" \
  || fail "second run into the demo directory: rc=$rc $out"
lines=$(wc -l < "$work/demo/log.txt")
"$OSC" run "${tiny[@]}" --set stage.1.cycles=3 -o "$work/demo" -q --force; rc=$?
[ $rc -eq 0 ] && [ "$(status_field "$work/demo" cycle)" = 3 ] && grep -q "finished 3 cycles" "$work/demo/log.txt" \
  && pass "--force starts the run over (3 cycles now)" || fail "--force: rc=$rc $(tail -3 "$work/demo/log.txt")"

# --- --help of every subcommand ----------------------------------------------------------------------
for sub in run resume check sweep bench analyze; do
  out=$("$OSC" $sub --help 2>&1); rc=$?
  [ $rc -eq 0 ] && grep -q "Usage:.*$sub" <<<"$out" && pass "$sub --help prints its usage" || fail "$sub --help: rc=$rc $out"
done

# --- a pile-up is exit status 1 -----------------------------------------------------------------------
cat > "$work/collapse.toml" <<'TOML'
[system]
N = 200
Lx = 6
Ly = 6
seed = 3
initial_speed = 0.5
[grains]
e0 = 0.1
law = "constant"
mu = 0
[plate]
e0 = 0.1
law = "constant"
mu = 0
[drive]
Gamma = 0.5
[[stage]]
cycles = 20
TOML
out=$("$OSC" run "$work/collapse.toml" -o "$work/collapse" 2>&1); rc=$?
[ $rc -eq 1 ] && grep -q "pile up" <<<"$out" && grep -qi "inelastic collapse" <<<"$out" \
  && grep -q "pile up" "$work/collapse/log.txt" \
  && pass "a pile-up (inelastic collapse) is exit status 1 with its cause (stderr and log.txt)" || fail "pile-up: rc=$rc $out"

# The README's remedy, the TC model (Luding & McNamara: elastic if a grain collided less than tc
# ago), removes that collapse: the same file with grains.tc = plate.tc = 0.01 runs its cycles.
"$OSC" run "$work/collapse.toml" --set grains.tc=0.01 --set plate.tc=0.01 --set stage.1.cycles=2 \
  -o "$work/tc" -q; rc=$?
[ $rc -eq 0 ] && grep -q "finished 2 cycles" "$work/tc/log.txt" \
  && pass "with the TC model (tc = 0.01) the same layer runs without a pile-up" || fail "TC model run: rc=$rc $(tail -2 "$work/tc/log.txt")"

# --- sidewalls and a lid from a run file --------------------------------------------------------------
cat > "$work/walls.toml" <<'TOML'
[system]
N = 120
Lx = 6
Ly = 5
seed = 2
walls = "xy"
lid = 8
initial_speed = 2
[drive]
A = 0.3
f = 0.5
[output]
gsd_every = 1
[[stage]]
cycles = 4
TOML
"$OSC" run "$work/walls.toml" -o "$work/walls" -q; rc=$?
walls_hit=$(sed -n 's/.* \([0-9]*\) grain-wall collisions$/\1/p' "$work/walls/log.txt")
[ $rc -eq 0 ] && [ -n "$walls_hit" ] && [ "$walls_hit" -gt 100 ] \
  && pass "walls from the run file: $walls_hit grain-wall collisions" || fail "walls run: rc=$rc $(tail -2 "$work/walls/log.txt")"
"$PY" - "$work/walls" <<'PYEOF' && pass "every grain stays inside the walls and below the lid" || fail "grains outside walls/lid"
import sys, json, numpy as np, h5py, gsd.hoomd
d = sys.argv[1]
cfg = json.load(open(d + "/config.json"))
traj = gsd.hoomd.open(d + "/trajectory.gsd", "rb")
assert len(traj) >= 4, len(traj)
top = 0.0
for fr in traj:
    box = fr.configuration.box
    assert abs(box[0] - 6) < 1e-6 and abs(box[1] - 5) < 1e-6, box
    p = fr.particles.position.astype(float) + [box[0] / 2, box[1] / 2, 0.0]
    assert p[:, 0].min() >= 0.5 - 1e-5 and p[:, 0].max() <= 6 - 0.5 + 1e-5, (p[:, 0].min(), p[:, 0].max())
    assert p[:, 1].min() >= 0.5 - 1e-5 and p[:, 1].max() <= 5 - 0.5 + 1e-5, (p[:, 1].min(), p[:, 1].max())
    # The lid is 8 above the plate's mid-position and moves with it (amplitude 0.3).
    assert p[:, 2].max() <= 8 + 0.3 - 0.5 + 1e-5, p[:, 2].max()
    top = max(top, p[:, 2].max())
print(f"highest grain centre {top:.3f} (lid reach 7.8)")
PYEOF
# The lid alone (periodic sides): every grain-wall collision of results.h5 is a lid collision
# (wall_collisions counts sidewall + lid), and a lid 3 sigma above the plate is hit.
"$OSC" run "$work/walls.toml" --set system.walls=none --set system.lid=3 --set system.N=30 -o "$work/lid" -q; rc=$?
"$PY" - "$work/lid/results.h5" <<'PYEOF' && pass "a lid from the run file alone is hit (rc=$rc)" || fail "lid alone: rc=$rc"
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    hits = f["timeseries/wall_collisions"][()].sum()
print(f"lid collisions {hits}")
assert hits > 10, hits
PYEOF

e2e_finish
