#!/usr/bin/env bash
# End-to-end tests of the real binary (issue: oscillon as a tool).
#   bash tests/e2e/test_cli.sh <oscillon binary> <source dir>
# Checks: bad key / bad value / missing file are refused naming the problem; a run stopped by
# SIGTERM and resumed equals the uninterrupted run bit for bit (checkpoint files identical);
# a run killed with SIGKILL while running (rc 137, status "running" at a cycle before the end)
# resumes from its last checkpoint (the log names the cycle), its outputs still open, and it
# also ends bit-identical; GSD opens with python3-gsd and HDF5 with h5py; a staged run changes
# its parameters exactly at the stage boundary.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_cli "$@"

expect_refusal() {  # name, expected text, command...
  local name=$1 text=$2; shift 2
  local out rc
  out=$("$@" 2>&1); rc=$?
  if [ $rc -ne 0 ] && grep -qF -- "$text" <<<"$out"; then pass "$name (rc=$rc)"; else fail "$name: rc=$rc, output: $out"; fi
}

cat > "$work/base.toml" <<'TOML'
[system]
N = 400
Lx = 14
Ly = 10
seed = 3
[output]
checkpoint_every = 2
gsd_every = 2
[[stage]]
name = "frictional"
cycles = 6
[[stage]]
name = "smooth plate"
cycles = 120
[stage.plate]
mu = 0
e0 = 0.5
TOML

# --- bad input ---------------------------------------------------------------------------
printf '[grains]\ne00 = 0.7\ncycles = 3\n' > "$work/badkey.toml"
expect_refusal "unknown key is named" "grains.e00" "$OSC" run "$work/badkey.toml" -o "$work/x1" -q
printf '[grains]\ne0 = 1.3\n[[stage]]\ncycles = 3\n' > "$work/badvalue.toml"
expect_refusal "out-of-range value is named with its range" "grains.e0" "$OSC" run "$work/badvalue.toml" -o "$work/x2" -q
expect_refusal "missing file is named" "nonexistent.toml" "$OSC" run "$work/nonexistent.toml" -o "$work/x3" -q
expect_refusal "bad --set is named" "system.N" "$OSC" run "$work/base.toml" --set system.N=-5 -o "$work/x4" -q
expect_refusal "check refuses a bad value" "grains.e0" "$OSC" check "$work/badvalue.toml"
printf '[system]\nN = 100000\nLx = 10\nLy = 10\nlid = 5\n[[stage]]\ncycles = 3\n' > "$work/nofit.toml"
expect_refusal "impossible initial state is refused" "do not fit" "$OSC" run "$work/nofit.toml" -o "$work/x5" -q
[ ! -e "$work/x1/config.toml" ] && [ ! -e "$work/x5/config.toml" ] && pass "nothing written for refused runs" || fail "refused runs wrote output"

# --- uninterrupted reference ---------------------------------------------------------------
"$OSC" run "$work/base.toml" -o "$work/ref" -q; rc=$?
[ $rc -eq 0 ] && pass "reference run finished" || fail "reference run rc=$rc"

json_field() {  # file key: a field of a JSON object (status.json), empty if unreadable
  $PY -c 'import json, sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2" 2>/dev/null
}

wait_for_checkpoint() {  # dir: until the run has written its first checkpoint
  for _ in $(seq 1 200); do [ -e "$1/checkpoint.bin" ] && return 0; sleep 0.05; done
}

# --- SIGTERM, then resume ----------------------------------------------------------------------
"$OSC" run "$work/base.toml" -o "$work/term" -q & pid=$!
wait_for_checkpoint "$work/term"; sleep 0.5; kill -TERM $pid; wait $pid; rc=$?
stopped_at=$(json_field "$work/term/status.json" cycle)
grep -q '"stopped"' "$work/term/status.json" && [ $rc -eq 3 ] && [ -n "$stopped_at" ] && [ "$stopped_at" -lt 126 ] \
  && pass "SIGTERM stops cleanly with a checkpoint at cycle $stopped_at of 126 (rc=3)" \
  || fail "SIGTERM: rc=$rc status=$(cat "$work/term/status.json" 2>/dev/null)"
"$OSC" resume "$work/term" -q; rc=$?
grep -q "resuming .* at cycle ${stopped_at:-x} of 126$" "$work/term/log.txt" && [ "$(json_field "$work/term/status.json" cycle)" = 126 ] \
  && pass "resume after SIGTERM resumed at cycle $stopped_at and ran to cycle 126" \
  || fail "resume after SIGTERM: log '$(grep resuming "$work/term/log.txt")', status $(cat "$work/term/status.json")"
[ $rc -eq 0 ] && cmp -s "$work/ref/checkpoint.bin" "$work/term/checkpoint.bin" \
  && pass "SIGTERM + resume equals the uninterrupted run bit for bit" || fail "SIGTERM + resume differs (rc=$rc)"

# --- SIGKILL at a random moment, then resume ------------------------------------------------
# Proof that a running process was killed: it dies of the signal (rc 137; a run that had already
# ended would report its own exit status) with status.json still "running" at a cycle before the
# end (126 cycles); proof that resume resumed: its log line names that cycle, and the run ends at
# cycle 126.
"$OSC" run "$work/base.toml" -o "$work/kill" -q & pid=$!
wait_for_checkpoint "$work/kill"; sleep "0.$((RANDOM % 9))"
status_before=$(cat "$work/kill/status.json" 2>/dev/null)
kill -KILL $pid; wait $pid 2>/dev/null; rc=$?
killed_at=$(json_field "$work/kill/status.json" cycle)
if [ $rc -eq 137 ] && grep -q '"running"' <<<"$status_before" && [ "$(json_field "$work/kill/status.json" state)" = running ] \
   && [ -n "$killed_at" ] && [ "$killed_at" -lt 126 ]; then
  pass "SIGKILL killed a running run (rc=137, running at cycle $killed_at of 126)"
else
  fail "SIGKILL did not kill a running run: rc=$rc, status before $status_before, after $(cat "$work/kill/status.json")"
fi
if [ -e "$work/kill/checkpoint.bin" ]; then
  $PY - "$work/kill" <<'PYEOF' && pass "outputs of a killed run still open" || fail "outputs of a killed run do not open"
import sys, h5py, gsd.hoomd
d = sys.argv[1]
with h5py.File(d + "/results.h5.ckpt", "r") as f:
    assert f["timeseries/time"].shape[0] >= 1
t = gsd.hoomd.open(d + "/trajectory.gsd", "rb")
assert len(t) >= 1 and t[len(t) - 1].particles.N == 400
PYEOF
  "$OSC" resume "$work/kill" -q; rc=$?
  resumed_at=$(sed -n 's/.*resuming .* at cycle \([0-9]*\) of 126$/\1/p' "$work/kill/log.txt" | tail -1)
  [ -n "$resumed_at" ] && [ "$resumed_at" -le "${killed_at:-0}" ] && [ "$resumed_at" -lt 126 ] \
    && [ "$(json_field "$work/kill/status.json" cycle)" = 126 ] && [ "$(json_field "$work/kill/status.json" state)" = finished ] \
    && pass "resume after SIGKILL resumed at cycle $resumed_at (last checkpoint) and ran to cycle 126" \
    || fail "resume after SIGKILL: log says '$(grep resuming "$work/kill/log.txt")', status $(cat "$work/kill/status.json")"
  [ $rc -eq 0 ] && cmp -s "$work/ref/checkpoint.bin" "$work/kill/checkpoint.bin" \
    && pass "SIGKILL + resume equals the uninterrupted run bit for bit" || fail "SIGKILL + resume differs (rc=$rc)"
else
  fail "no checkpoint after SIGKILL"
fi

# --- outputs open in the field's tools; time series identical after resume; stage boundary ----
$PY - "$work/ref" "$work/term" "$work/kill" <<'PYEOF' && pass "GSD/HDF5 open; resumed outputs equal the reference; parameters change at the boundary" || fail "output checks"
import sys, numpy as np, h5py, gsd.hoomd
ref, *others = sys.argv[1:]
def load(d):
    with h5py.File(d + "/results.h5", "r") as f:
        return {k: f["timeseries/" + k][()] for k in f["timeseries"]}, f["strobe/column_density"][()]
ts, cd = load(ref)
n = len(ts["time"])
assert n == 126, n
assert cd.shape[0] == 63, cd.shape
for d in others:
    ts2, cd2 = load(d)
    for k in ts:
        assert np.array_equal(ts[k], ts2[k]), (d, k)
    assert np.array_equal(cd, cd2), d
    t = gsd.hoomd.open(d + "/trajectory.gsd", "rb")
    assert len(t) == 63, (d, len(t))
traj = gsd.hoomd.open(ref + "/trajectory.gsd", "rb")
f0 = traj[0]
assert f0.particles.N == 400 and np.allclose(f0.particles.diameter, 1.0)
assert abs(f0.configuration.box[0] - 14) < 1e-6 and abs(f0.configuration.box[1] - 10) < 1e-6
# stage index switches exactly after 6 cycles
stage = ts["stage"]
assert np.all(stage[:6] == 0) and np.all(stage[6:] == 1), stage
PYEOF

# Materials change exactly at the boundary: fully elastic smooth grains and plate dissipate
# nothing in stage 1; the first cycle of stage 2 (inelastic) dissipates.
cat > "$work/stagecheck.toml" <<'TOML'
[system]
N = 200
Lx = 10
Ly = 10
[grains]
e0 = 1.0
mu = 0
law = "constant"
[plate]
e0 = 1.0
mu = 0
law = "constant"
[[stage]]
name = "elastic"
cycles = 3
[[stage]]
name = "inelastic"
cycles = 2
[stage.grains]
e0 = 0.7
[stage.drive]
Gamma = 2.5
TOML
"$OSC" run "$work/stagecheck.toml" -o "$work/stage" -q
$PY - "$work/stage" <<'PYEOF' && pass "materials and drive change exactly at the stage boundary" || fail "stage boundary"
import sys, numpy as np, h5py
with h5py.File(sys.argv[1] + "/results.h5", "r") as f:
    diss = f["timeseries/dissipated"][()]; A = f["timeseries/amplitude"][()]
assert np.all(np.abs(diss[:3]) < 1e-9), diss
assert np.all(diss[3:] > 1e-3), diss
assert np.all(A[:3] == A[0]) and np.all(A[3:] == A[3]) and abs(A[3] / A[0] - 2.5 / 3.0) < 1e-12, A
PYEOF

# --- a run may start from another run's saved state ----------------------------------------------
"$OSC" run "$work/base.toml" -o "$work/from" -q --set "system.initial_state=\"$work/ref\"" --set stage.1.cycles=2 --set stage.2.cycles=2
$PY - "$work/ref/checkpoint.bin" "$work/from/trajectory.gsd" <<'PYEOF' && pass "a run starts from another run's checkpoint" || fail "initial_state"
import struct, sys, numpy as np, gsd.hoomd
b = open(sys.argv[1], "rb").read()
assert b[:8] == b"OSCCKPT2"  # format 2: a CRC-32 at the end
at = 8
(n,) = struct.unpack_from("<Q", b, at); at += 8 + n            # config text
at += 4 + 8 + 8 + 5 * 8 + 6 * 8 + 3 * 8                        # position, drive, counters
(n,) = struct.unpack_from("<Q", b, at); at += 8
r = np.frombuffer(b, "<f8", 3 * n, at).reshape(n, 3)
f0 = gsd.hoomd.open(sys.argv[2], "rb")[0]
box = f0.configuration.box
pos = f0.particles.position.astype(float) + [box[0] / 2, box[1] / 2, 0.0]
assert f0.particles.N == n and np.allclose(pos, r, atol=1e-4), np.abs(pos - r).max()
PYEOF

# --- help and version ------------------------------------------------------------------------
for sub in run resume check bench; do
  "$OSC" $sub --help > /dev/null 2>&1 && pass "$sub --help" || fail "$sub --help"
done
"$OSC" --version | grep -q oscillon && pass "--version" || fail "--version"

e2e_finish
