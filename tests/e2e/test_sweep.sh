#!/usr/bin/env bash
# End-to-end tests of `oscillon sweep` run locally (issue: parameter sweeps and phase diagrams).
#   bash tests/e2e/test_sweep.sh <oscillon binary> <source dir>
# Checks, on a sweep of 4 tiny runs (200 grains, 86 cycles each, ~0.7 s per point: long enough
# that a point is still running a moment after its first checkpoint; about 30-50 s in all):
#   * axes with a bad key, a value out of range, an empty range or an empty list are refused
#     with exit status 2 and a message naming the axis; nothing is written;
#   * `oscillon check` validates a sweep file; `--list` prints the points;
#   * a sweep run with -j 2 finishes every point; each point is a normal run directory; the
#     sweep directory holds sweep.toml, points.csv, summary.csv (one row per point, the axis
#     values and the drive), summary.h5 (h5py reads it) and the two pictures;
#   * running it again redoes nothing;
#   * a sweep run with -j 1 and stopped by SIGTERM after its first point finished (the second
#     one running) exits with status 3, the second point stopped with a checkpoint; started
#     again, it does not touch the finished point, resumes the stopped one, runs the rest and
#     ends with the same results as the uninterrupted sweep (summary.csv without wall_s, and
#     every point's checkpoint.bin bit for bit);
#   * a sweep killed with SIGKILL and started again at once (its orphaned point still stopping)
#     also ends with those results;
#   * --slurm writes a job array script whose task runs exactly its point; --summary-only then
#     makes the summary.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_sweep "$@"

cat > "$work/sweep.toml" <<'TOML'
# 4 tiny runs: Gamma x f*
[base.system]
N = 200
Lx = 10
Ly = 10
seed = 5
[base.output]
checkpoint_every = 2
gsd_every = 0
[[base.stage]]
name = "warm"
cycles = 6
[[base.stage]]
name = "measure"
cycles = 80
[axes]
"drive.Gamma" = "2.5:0.5:3.0"
drive.fstar = [0.3, 0.5]
TOML

# --- bad axes are refused -------------------------------------------------------------------------
refused() {  # name, axes line, expected text
  local name=$1 axes=$2 text=$3 out rc
  sed '/^\[axes\]/,$d' "$work/sweep.toml" > "$work/bad.toml"
  printf '[axes]\n%s\n' "$axes" >> "$work/bad.toml"
  out=$("$OSC" sweep "$work/bad.toml" -o "$work/bad" -q 2>&1); rc=$?
  if [ $rc -eq 2 ] && grep -qF -- "$text" <<<"$out"; then pass "$name (rc=2): $out"; else fail "$name: rc=$rc, output: $out"; fi
  out=$("$OSC" check "$work/bad.toml" 2>&1); rc=$?
  [ $rc -eq 2 ] && grep -qF -- "$text" <<<"$out" || fail "check does not refuse $name: rc=$rc, $out"
}
refused "a bad axis key is refused naming it" '"drive.Gama" = [2.5, 3.0]' "unknown key 'drive.Gama'"
refused "a bad section is refused naming it" '"grain.mu" = [0, 0.5]' "unknown key 'grain'"
refused "an axis value out of range is refused" '"grains.e0" = [0.5, 1.5]' "grains.e0 = 1.5 is out of range"
refused "an empty range is refused" '"drive.Gamma" = "3:0.5:2"' 'axis "drive.Gamma" = "3:0.5:2" is empty'
refused "an empty list is refused" '"drive.fstar" = []' 'axis "drive.fstar" = [] is empty'
refused "a zero step is refused" '"drive.Gamma" = "2:0:3"' "the step must not be 0"
[ ! -e "$work/bad" ] && pass "nothing is written for a refused sweep" || fail "a refused sweep wrote $work/bad"

ok=1
for f in phase-diagram phase-diagram-frictionless; do
  out=$("$OSC" check "$SRC/examples/$f.toml" 2>&1) && grep -q "88 points, every one checked" <<<"$out" \
    && grep -q "^system     60,000 grains in 100.05 x 100.05 sigma" <<<"$out" \
    && grep -q "core-hours for the 88 points at their caps" <<<"$out" || { ok=0; echo "$out" | head -5; }
  full=$("$OSC" check "$SRC/examples/$f.toml" --full 2>&1) && grep -q "^N = 60000" <<<"$full" \
    && grep -q "^Lx = 100.0" <<<"$full" && ! grep -q "every one checked" <<<"$full" || { ok=0; echo "$full" | head -5; }
done
[ $ok -eq 1 ] && pass "examples/phase-diagram*.toml: 88 valid points each (Gamma 2..7 x f* 0.2..0.9)" \
  || fail "examples/phase-diagram*.toml do not check"

out=$("$OSC" check "$work/sweep.toml" 2>&1)
grep -q "4 points, every one checked" <<<"$out" && grep -q "^drive      Gamma = 2.5" <<<"$out" \
  && grep -q "^sweep      about .* core-hours for the 4 points" <<<"$out" && ! grep -q "^\[system\]" <<<"$out" \
  && pass "oscillon check summarises a sweep file: axes, the first point, the sweep's cost" \
  || fail "check of a sweep file: $out"

# --- a sweep with -j 2 --------------------------------------------------------------------------------
"$OSC" sweep "$work/sweep.toml" -o "$work/ref" -j 2 > "$work/ref.out" 2>&1; rc=$?
[ $rc -eq 0 ] && pass "sweep -j 2 finished (rc=0)" || { fail "sweep -j 2 rc=$rc"; cat "$work/ref.out"; }
grep -q "^\[4/4\] done" "$work/ref.out" && grep -q "ETA" "$work/ref.out" \
  && pass "one progress line per point started and finished, with counts and ETA" || fail "progress lines: $(cat "$work/ref.out")"
ok=1
for p in 0000 0001 0002 0003; do
  d="$work/ref/points/$p"
  for f in config.toml point.toml results.h5 checkpoint.bin status.json log.txt; do [ -e "$d/$f" ] || ok=0; done
  grep -q '"finished"' "$d/status.json" 2>/dev/null || ok=0
done
[ $ok -eq 1 ] && pass "every point is a finished run directory" || fail "point directories: $(ls -R "$work/ref" | head -40)"
for f in sweep.toml points.csv summary.csv summary.h5 sweep.log; do
  [ -s "$work/ref/$f" ] || fail "$f missing"
done
cmp -s "$work/sweep.toml" "$work/ref/sweep.toml" && pass "sweep.toml is a copy of the sweep file" || fail "sweep.toml differs"
"$OSC" resume "$work/ref/points/0002" -q && pass "a point directory is a normal run directory (resume says finished)" \
  || fail "resume of a finished point"

$PY - "$work/ref" <<'PYEOF' && pass "summary.csv and summary.h5: one row per point, axes, drive, measurements" || fail "summary tables"
import csv, math, sys, h5py
d = sys.argv[1]
rows = list(csv.DictReader(open(d + "/summary.csv")))
assert len(rows) == 4, rows
assert [r["point"] for r in rows] == ["0000", "0001", "0002", "0003"]
assert [(r["drive.Gamma"], r["drive.fstar"]) for r in rows] == [("2.5", "0.3"), ("2.5", "0.5"), ("3", "0.3"), ("3", "0.5")]
for r in rows:
    assert r["state"] == "finished", r
    assert float(r["Gamma"]) == float(r["drive.Gamma"]) and float(r["fstar"]) == float(r["drive.fstar"])
    assert r["pattern"] in ("flat", "stripes", "squares", "hexagons", "disordered"), r["pattern"]
    assert int(r["frames"]) == 10 and r["stage"] == "1", r
    for k in ("pattern_wavelength", "wavelength", "amplitude", "psi2", "psi4", "psi6", "collisions_per_grain"):
        assert math.isfinite(float(r[k])), (k, r[k])
    assert float(r["collisions_per_grain"]) > 0
    assert float(r["wall_s"]) > 0
    assert r["cycles_done"] == r["cycles"] == "86"
pts = list(csv.DictReader(open(d + "/points.csv")))
assert [p["drive.Gamma"] for p in pts] == ["2.5", "2.5", "3", "3"]
with h5py.File(d + "/summary.h5", "r") as f:
    assert [s.decode() for s in f["state"][()]] == ["finished"] * 4
    assert list(f["axes/drive.fstar"][()]) == [0.3, 0.5, 0.3, 0.5]
    assert f["Gamma"].attrs["unit"] == "1"
    assert abs(f["collisions_per_grain"][0] - float(rows[0]["collisions_per_grain"])) < 1e-6 * f["collisions_per_grain"][0]
PYEOF

if $PY -c 'import matplotlib' 2>/dev/null; then
  [ -s "$work/ref/phase-diagram.png" ] && [ -s "$work/ref/wavelength.png" ] \
    && pass "phase-diagram.png and wavelength.png written" || fail "pictures missing: $(cat "$work/ref/logs/plot.log" 2>/dev/null)"
else
  skip "the sweep's pictures: $PY cannot import matplotlib (apt-get install python3-matplotlib)"
fi

# Again: nothing is redone.
lines_before=$(cat "$work"/ref/points/*/log.txt | wc -l)
"$OSC" sweep "$work/sweep.toml" -o "$work/ref" -j 2 --no-plots > "$work/again.out" 2>&1; rc=$?
lines_after=$(cat "$work"/ref/points/*/log.txt | wc -l)
[ $rc -eq 0 ] && [ "$lines_before" = "$lines_after" ] && grep -q "4 finished earlier" "$work/again.out" \
  && ! grep -q "start" "$work/again.out" \
  && pass "a finished sweep run again starts nothing" || fail "second run: rc=$rc, log lines $lines_before -> $lines_after: $(cat "$work/again.out")"

"$OSC" sweep "$work/sweep.toml" -o "$work/ref" --list > "$work/list.out" 2>&1
grep -q "^0003	finished	3	0.5$" "$work/list.out" && pass "--list prints the points and their states" || fail "--list: $(cat "$work/list.out")"

# --- stopped half way, then started again ---------------------------------------------------------------
"$OSC" sweep "$work/sweep.toml" -o "$work/kill" -j 1 --no-plots > "$work/kill1.out" 2>&1 & pid=$!
for _ in $(seq 1 600); do [ -e "$work/kill/points/0001/checkpoint.bin" ] && break; sleep 0.02; done
# at once: the checkpoint is written atomically, and the point has ~80 cycles to go
kill -TERM $pid; wait $pid; rc=$?
state() { $PY -c 'import json,sys; print(json.load(open(sys.argv[1]))["state"])' "$work/kill/points/$1/status.json" 2>/dev/null || echo absent; }
s0=$(state 0000); s1=$(state 0001); s2=$(state 0002)
stopped_at=$($PY -c 'import json,sys; print(json.load(open(sys.argv[1]))["cycle"])' "$work/kill/points/0001/status.json" 2>/dev/null)
if [ $rc -eq 3 ] && [ "$s0" = finished ] && [ "$s1" = stopped ] && [ "$s2" = absent ]; then
  pass "SIGTERM half way: exit status 3, point 0000 finished, 0001 stopped with a checkpoint, 0002 not started"
else
  fail "SIGTERM: rc=$rc states $s0 $s1 $s2: $(cat "$work/kill1.out")"
fi
fingerprint() { (cd "$work/kill/points/0000" && wc -l < log.txt && md5sum checkpoint.bin results.h5 status.json && stat -c %Y status.json); }
before=$(fingerprint)
"$OSC" sweep "$work/sweep.toml" -o "$work/kill" -j 1 --no-plots > "$work/kill2.out" 2>&1; rc=$?
after=$(fingerprint)
[ $rc -eq 0 ] && pass "the restarted sweep finished (rc=0)" || { fail "restart rc=$rc"; cat "$work/kill2.out"; }
grep -q "1 finished earlier, 1 to resume, 2 to run" "$work/kill2.out" && [ "$before" = "$after" ] \
  && ! grep -q "start  0000" "$work/kill2.out" \
  && pass "the finished point was not redone (its log, checkpoint, results and status unchanged)" \
  || fail "finished point touched: $before vs $after; $(cat "$work/kill2.out")"
# It really resumed: from the cycle at which it stopped (its log line), not from the start.
grep -q "start  0001.*resume" "$work/kill2.out" && [ -n "$stopped_at" ] && [ "$stopped_at" -gt 0 ] \
  && grep -q "resuming .* at cycle $stopped_at of " "$work/kill/points/0001/log.txt" \
  && pass "the interrupted point was resumed at cycle $stopped_at, where it stopped" \
  || fail "0001 not resumed at cycle ${stopped_at:-?}: $(cat "$work/kill2.out"; grep resuming "$work/kill/points/0001/log.txt")"
same=1
for p in 0000 0001 0002 0003; do cmp -s "$work/ref/points/$p/checkpoint.bin" "$work/kill/points/$p/checkpoint.bin" || same=0; done
$PY - "$work/ref/summary.csv" "$work/kill/summary.csv" <<'PYEOF' || same=0
import csv, sys
a, b = ([{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(open(p))] for p in sys.argv[1:])
assert a == b, (a, b)
PYEOF
[ $same -eq 1 ] && pass "stopped and restarted sweep equals the uninterrupted one (summary, checkpoints bit for bit)" \
  || fail "stopped + restarted sweep differs from the reference"

# --- the sweep killed outright (SIGKILL) and started again at once ------------------------------------
# Its running point gets SIGTERM (PR_SET_PDEATHSIG) and stops at its next cycle boundary; the new
# sweep waits while that point's process still holds its lock, then resumes it. Proof that a
# running sweep was killed: it dies of the signal (rc 137) while point 0000 is "running"; proof
# that the restart resumed that point: the new sweep says so and the point's log names the cycle.
"$OSC" sweep "$work/sweep.toml" -o "$work/sigkill" -j 1 --no-plots > /dev/null 2>&1 & pid=$!
for _ in $(seq 1 600); do [ -e "$work/sigkill/points/0000/checkpoint.bin" ] && break; sleep 0.05; done
point_state=$(cat "$work/sigkill/points/0000/status.json" 2>/dev/null)
kill -KILL $pid; wait $pid 2>/dev/null; rc=$?
[ $rc -eq 137 ] && grep -q '"running"' <<<"$point_state" \
  && pass "SIGKILL killed a running sweep (rc=137, point 0000 running)" \
  || fail "SIGKILL did not kill a running sweep: rc=$rc, point 0000: $point_state"
"$OSC" sweep "$work/sweep.toml" -o "$work/sigkill" -j 2 --no-plots > "$work/sigkill.out" 2>&1; rc=$?
grep -q "start  0000.*resume" "$work/sigkill.out" && grep -q "resuming .* at cycle [1-9][0-9]* of " "$work/sigkill/points/0000/log.txt" \
  && pass "the restarted sweep resumed point 0000 ($(grep -o 'at cycle [0-9]* of [0-9]*' "$work/sigkill/points/0000/log.txt" | tail -1))" \
  || fail "point 0000 not resumed after SIGKILL: $(cat "$work/sigkill.out"; cat "$work/sigkill/points/0000/log.txt")"
same=1
for p in 0000 0001 0002 0003; do cmp -s "$work/ref/points/$p/checkpoint.bin" "$work/sigkill/points/$p/checkpoint.bin" || same=0; done
[ $rc -eq 0 ] && [ $same -eq 1 ] && [ "$(grep -c "done   " "$work/sigkill.out")" -eq 4 ] \
  && pass "a sweep killed by SIGKILL and restarted at once finishes with the same results" \
  || fail "SIGKILL + restart: rc=$rc same=$same $(cat "$work/sigkill.out")"

# A point whose lock another process holds is waited for, then run (never twice at once).
if command -v flock > /dev/null; then
  mkdir -p "$work/locked/points/0001"
  flock "$work/locked/points/0001/sweep.lock" sleep 2 & holder=$!
  sleep 0.2
  "$OSC" sweep "$work/sweep.toml" -o "$work/locked" -j 2 --no-plots > "$work/locked.out" 2>&1; rc=$?
  wait $holder
  [ $rc -eq 0 ] && grep -q "wait   0001: another process is running it" "$work/locked.out" \
    && [ "$(grep -c "start  0001" "$work/locked.out")" -eq 1 ] && cmp -s "$work/ref/points/0001/checkpoint.bin" "$work/locked/points/0001/checkpoint.bin" \
    && pass "a point locked by another process is waited for, then run once" || fail "locked point: rc=$rc $(cat "$work/locked.out")"
else
  skip "a point locked by another process: flock not found (util-linux)"
fi

# --- Slurm job array ----------------------------------------------------------------------------------
"$OSC" sweep "$work/sweep.toml" -o "$work/slurm" --slurm > "$work/slurm.out" 2>&1; rc=$?
script="$work/slurm/sweep.slurm"
if [ $rc -eq 0 ] && grep -q '^#SBATCH --array=0-3$' "$script" && grep -q -- '--point "$SLURM_ARRAY_TASK_ID"' "$script" \
   && bash -n "$script"; then
  pass "--slurm writes a job array script, one task per point"
else
  fail "--slurm: rc=$rc $(cat "$work/slurm.out") $(cat "$script" 2>/dev/null)"
fi
SLURM_ARRAY_TASK_ID=2 bash "$script" > "$work/task.out" 2>&1; rc=$?
[ $rc -eq 0 ] && [ -e "$work/slurm/points/0002/status.json" ] && [ ! -e "$work/slurm/points/0001/config.toml" ] \
  && [ ! -e "$work/slurm/summary.csv" ] && pass "an array task runs exactly its point" || fail "array task: rc=$rc $(cat "$work/task.out")"
"$OSC" sweep "$work/sweep.toml" -o "$work/slurm" --summary-only --no-plots > /dev/null 2>&1
$PY - "$work/slurm/summary.csv" <<'PYEOF' && pass "--summary-only makes the summary of what has run" || fail "--summary-only"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert [r["state"] for r in rows] == ["absent", "absent", "finished", "absent"], [r["state"] for r in rows]
assert rows[0]["amplitude"] == "nan" and rows[2]["pattern"] != ""
PYEOF
"$OSC" sweep "$work/sweep.toml" -o "$work/slurm" --point 4 > "$work/p4.out" 2>&1; rc=$?
[ $rc -eq 2 ] && grep -q "has 4 points (0 to 3)" "$work/p4.out" && pass "--point out of range is refused" || fail "--point 4: rc=$rc"

# A sweep directory holding other runs is refused.
sed 's/seed = 5/seed = 6/' "$work/sweep.toml" > "$work/changed.toml"
out=$("$OSC" sweep "$work/changed.toml" -o "$work/ref" -q 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q "holds runs that are not the points" <<<"$out" && pass "a directory of another sweep is refused" \
  || fail "changed sweep: rc=$rc $out"

e2e_finish
