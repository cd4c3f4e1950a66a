#!/usr/bin/env bash
# End-to-end test of the settle rule (src/analysis/settle.hpp, [settle] in run files; the
# phase-diagram maps, docs/phase-diagrams.md) through `oscillon sweep`.
#   bash tests/e2e/test_sweep_settle.sh <oscillon binary> <source dir>
# A sweep of 2 tiny points (2,400 grains in 20 sigma x 20 sigma, H ~ 6.9, Gamma = 4, f* = 0.3;
# 4 warm-up cycles, then a measure stage capped at 16 cycles, strobed every cycle, rule over 6
# frames) that differ only in settle.wavelength_tol: 0.1 (the pattern, whatever its label, keeps
# its wavelength within a few per cent: it settles) and 0.0001 (no two patterned frames have the
# same wavelength to 0.01%: it runs to the cap, unsettled). ~25 s. Checks:
#   * the settling point ended at the first frame where the rule holds, recomputed here in
#     Python from its results.h5 (/strobe/pattern, /strobe/pattern_wavelength of the last
#     stage) by an implementation of the documented rule independent of the C++ one; before the
#     cap; status.json says finished, settled; log.txt says so;
#   * the capped point ran all 20 cycles and the rule holds at none of its frames (Python
#     again); status.json says unsettled;
#   * summary.csv: settle = settled / unsettled, settled_cycle, settle_frames, the tolerance;
#     the sweep's "done" lines say settled / unsettled;
#   * `oscillon resume` of the settled point does not run more cycles ("already finished");
#   * the settling point stopped by SIGTERM part way and resumed ends exactly as the
#     uninterrupted one (checkpoint.bin bit for bit, the same /strobe rows): the rule's window
#     is rebuilt from results.h5 on resume;
#   * `oscillon check` prints the rule; a rule whose frames cannot fit the last stage is refused
#     with exit status 2 naming settle.frames.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_sweep_settle "$@"

cat > "$work/sweep.toml" <<'TOML'
[base.system]
N = 2400
Lx = 20
Ly = 20
seed = 3
[base.drive]
Gamma = 4.0
fstar = 0.3
[base.output]
strobe_every = 1
gsd_every = 0
checkpoint_every = 2
[base.settle]
frames = 6
[[base.stage]]
name = "warm"
cycles = 4
[[base.stage]]
name = "measure"
cycles = 16
[axes]
"settle.wavelength_tol" = [0.1, 0.0001]
TOML

out=$("$OSC" check "$work/sweep.toml" 2>&1) && pass "check accepts the settle sweep" || fail "check refused the sweep: $out"
sed 's/^frames = 6$/frames = 17/' "$work/sweep.toml" > "$work/bad.toml"
"$OSC" check "$work/bad.toml" > "$work/bad.txt" 2>&1
rc=$?
if [ $rc -eq 2 ] && grep -q "settle.frames = 17 strobed frames cannot fit the last stage 'measure'" "$work/bad.txt"; then
  pass "settle.frames beyond the last stage refused (2)"
else fail "settle.frames=17: exit $rc: $(cat "$work/bad.txt")"; fi

nice -n 19 "$OSC" sweep "$work/sweep.toml" -o "$work/sw" -j 2 --no-plots > "$work/sweep.log" 2>&1
rc=$?
[ $rc -eq 0 ] && pass "the sweep finished (0)" || fail "sweep exit status $rc: $(tail -5 "$work/sweep.log")"
grep -q "0000 .*finished in .*settled after" "$work/sweep.log" && pass "the done line of point 0 says settled" \
  || fail "no 'settled after' in: $(grep done "$work/sweep.log")"
grep -q "0001 .*finished in .*unsettled at the cap" "$work/sweep.log" && pass "the done line of point 1 says unsettled" \
  || fail "no 'unsettled at the cap' in: $(grep done "$work/sweep.log")"
grep -q "settled: the pattern label and wavelength were stable over 6 strobed frames" "$work/sw/points/0000/log.txt" \
  && pass "the settled run's log says so" || fail "log.txt of point 0: $(tail -3 "$work/sw/points/0000/log.txt")"

# The rule, implemented again from its documentation (analysis/settle.hpp), on the stored frames.
cat > "$work/check.py" <<'PY'
import csv, json, sys
import h5py, numpy as np
sw, = sys.argv[1:]
rows = {r["point"]: r for r in csv.DictReader(open(f"{sw}/summary.csv"))}
def first_settled(labels, lams, n, tol):
    for i in range(n - 1, len(labels)):
        lab, lam = labels[i - n + 1:i + 1], lams[i - n + 1:i + 1]
        if len(set(lab)) != 1: continue
        if lab[0] == 0: return i  # flat: no wavelength asked
        if not np.all(np.isfinite(lam) & (lam > 0)): continue
        med = np.median(lam)
        if np.max(np.abs(lam - med)) <= tol * med: return i
    return None
bad = []
for name, tol in (("0000", 0.1), ("0001", 0.0001)):
    d = f"{sw}/points/{name}"
    status = json.load(open(f"{d}/status.json"))
    with h5py.File(f"{d}/results.h5", "r") as f:
        st = f["strobe/stage"][()]; last = st == 1
        labels = [int(x) for x in f["strobe/pattern"][()][last]]
        lams = f["strobe/pattern_wavelength"][()][last]
        cycles = f["strobe/cycle"][()][last]
        done = len(f["timeseries/stage"][()])
    i = first_settled(labels, lams, 6, tol)
    r = rows[name]
    print(f"{name}: labels {labels}, lambda {np.round(lams, 2).tolist()}, rule first met at frame {i}, "
          f"{done} cycles, status {status}")
    if name == "0000":
        if i is None: bad.append("0000: the rule holds at no frame: it should have settled")
        else:
            want = int(cycles[i]) + 1  # the run stops at the boundary after that frame's cycle
            if done != want or status.get("cycle") != want: bad.append(f"0000 ran {done} cycles, want {want}")
            if want >= 20: bad.append("0000 settled only at the cap")
            if status.get("settle") != "settled": bad.append(f"0000 status {status}")
            if r["settle"] != "settled" or int(r["settled_cycle"]) != int(cycles[i]): bad.append(f"0000 summary {r}")
    else:
        if i is not None: bad.append(f"0001: the rule holds at frame {i}: it should not have")
        if done != 20: bad.append(f"0001 ran {done} cycles, not the cap's 20")
        if status.get("settle") != "unsettled": bad.append(f"0001 status {status}")
        if r["settle"] != "unsettled" or int(r["settled_cycle"]) != -1: bad.append(f"0001 summary {r}")
    if status.get("state") != "finished" or r["state"] != "finished": bad.append(f"{name} not finished")
    if int(r["settle_frames"]) != 6 or abs(float(r["settle_wavelength_tol"]) - tol) > 1e-12: bad.append(f"{name} rule columns {r}")
print("\n".join(bad) if bad else "ok")
sys.exit(1 if bad else 0)
PY
res=$("$PY" "$work/check.py" "$work/sw" 2>&1) && pass "settled and capped points follow the documented rule" \
  || fail "the rule: $res"
echo "$res" | head -3

cycle_of() { "$PY" -c "import json,sys; print(json.load(open(sys.argv[1]))['cycle'])" "$1"; }
before=$(cycle_of "$work/sw/points/0000/status.json")
"$OSC" resume "$work/sw/points/0000" --quiet > "$work/resume.txt" 2>&1
rc=$?
after=$(cycle_of "$work/sw/points/0000/status.json")
if [ $rc -eq 0 ] && [ "$before" = "$after" ] && grep -q "already finished" "$work/sw/points/0000/log.txt"; then
  pass "resume of the settled run runs no more cycles"
else fail "resume of the settled run: exit $rc, cycle $before -> $after: $(tail -2 "$work/sw/points/0000/log.txt")"; fi

# Runs CONFIG into DIR, stops it by SIGTERM once its status.json is at cycle 6 or later, and
# resumes it to its end (a run that ended before the signal is left as it is).
stop_and_resume() {
  local config=$1 dir=$2 pid c rc
  nice -n 19 "$OSC" run "$config" -o "$dir" --quiet > "$dir.log" 2>&1 &
  pid=$!
  for _ in $(seq 1 600); do
    c=$("$PY" -c "import json,sys
try: print(json.load(open(sys.argv[1]))['cycle'])
except Exception: print(-1)" "$dir/status.json" 2>/dev/null)
    [ "${c:--1}" -ge 6 ] && break
    sleep 0.05
  done
  kill -TERM $pid 2>/dev/null
  wait $pid
  rc=$?
  echo "stopped with exit status $rc at cycle $(cycle_of "$dir/status.json")"
  if [ $rc -eq 3 ]; then
    nice -n 19 "$OSC" resume "$dir" --quiet > "$dir.resume.log" 2>&1 || fail "resume after SIGTERM: $(tail -2 "$dir.resume.log")"
  else
    echo "(the run ended before the signal: compared as it is)"
  fi
}

# Stopped part way by SIGTERM and resumed: the same end, bit for bit.
mkdir -p "$work/stop"
"$OSC" check "$work/sw/points/0000/config.toml" > /dev/null 2>&1 || fail "check of the point's config.toml"
stop_and_resume "$work/sw/points/0000/config.toml" "$work/stop/r"
if cmp -s "$work/stop/r/checkpoint.bin" "$work/sw/points/0000/checkpoint.bin"; then
  pass "stopped and resumed: checkpoint.bin bit for bit as the uninterrupted point"
else fail "stopped and resumed: checkpoint.bin differs"; fi
same=$("$PY" -c "
import h5py, numpy as np, sys
a, b = (h5py.File(p + '/results.h5', 'r') for p in sys.argv[1:])
print(all(np.array_equal(a['strobe/' + k][()], b['strobe/' + k][()], equal_nan=True)
          for k in ('cycle', 'pattern', 'pattern_wavelength', 'column_density')))" "$work/stop/r" "$work/sw/points/0000")
[ "$same" = True ] && pass "stopped and resumed: the same /strobe rows" || fail "stopped and resumed: /strobe differs ($same)"
grep -q '"settle": "settled"' "$work/stop/r/status.json" && pass "stopped and resumed: settled" \
  || fail "stopped and resumed: $(cat "$work/stop/r/status.json")"

# --- settle.parity = "best" (settle.hpp, Parity): the same layer, the rule on one cycle parity --------
sed -e 's/^"settle.wavelength_tol" = .*$/"settle.parity" = ["best"]/' -e 's/^frames = 6$/frames = 4/' \
  "$work/sweep.toml" > "$work/parity.toml"
nice -n 19 "$OSC" sweep "$work/parity.toml" -o "$work/par" --no-plots > "$work/parity.log" 2>&1 \
  && pass "a sweep with settle.parity = best finished" || fail "parity sweep: $(tail -5 "$work/parity.log")"
cat > "$work/check_parity.py" <<'PY'
import csv, json, sys
import h5py, numpy as np
d, = sys.argv[1:]
def settled(labels, lams):
    if len(set(labels)) != 1: return False
    if labels[0] == 0: return True
    lams = np.asarray(lams)
    if not np.all(np.isfinite(lams) & (lams > 0)): return False
    med = np.median(lams)
    return np.max(np.abs(lams - med)) <= 0.1 * med
with h5py.File(f"{d}/points/0000/results.h5", "r") as f:
    last = f["strobe/stage"][()] == 1
    lab = [int(x) for x in f["strobe/pattern"][()][last]]
    lam = f["strobe/pattern_wavelength"][()][last]
    cyc = [int(c) for c in f["strobe/cycle"][()][last]]
    snr = f["strobe/snr"][()][last]
    done = len(f["timeseries/stage"][()])
n, at = 4, None
for i in range(2 * n - 1, len(lab)):  # windows of 2n frames; the parity of larger median snr
    w = range(i - 2 * n + 1, i + 1)
    med = {p: np.median([snr[j] for j in w if cyc[j] % 2 == p]) for p in (0, 1)}
    p = 1 - cyc[i] % 2 if med[1 - cyc[i] % 2] > med[cyc[i] % 2] else cyc[i] % 2
    pick = [j for j in w if cyc[j] % 2 == p]
    if settled([lab[j] for j in pick], [lam[j] for j in pick]):
        at = i
        break
row = next(csv.DictReader(open(f"{d}/summary.csv")))
status = json.load(open(f"{d}/points/0000/status.json"))
print(f"frames every cycle {cyc}, labels {lab}, snr {np.round(snr, 1).tolist()}: rule first met at frame {at}; "
      f"{done} cycles; summary settled_cycle {row['settled_cycle']}, frames {row['frames']}")
ok = (at is not None and done == cyc[at] + 1 and int(row["settled_cycle"]) == cyc[at]
      and row["settle"] == "settled" and status.get("settle") == "settled" and int(row["frames"]) == n)
sys.exit(0 if ok else 1)
PY
res=$("$PY" "$work/check_parity.py" "$work/par" 2>&1) \
  && pass "parity best: the run ends at the first window whose better parity meets the rule; the summary measures those 4 frames" \
  || fail "parity best: $res"
echo "$res" | head -2
# stopped part way and resumed: the window (with each frame's cycle and snr) is rebuilt from results.h5
stop_and_resume "$work/par/points/0000/config.toml" "$work/stop/p"
cmp -s "$work/stop/p/checkpoint.bin" "$work/par/points/0000/checkpoint.bin" \
  && pass "parity best, stopped and resumed: checkpoint.bin bit for bit, ended at the same cycle" \
  || fail "parity best, stopped and resumed: checkpoint.bin differs"
sed 's/^strobe_every = 1$/strobe_every = 2/' "$work/parity.toml" > "$work/parity-bad.toml"
"$OSC" check "$work/parity-bad.toml" > "$work/pbad.txt" 2>&1
[ $? -eq 2 ] && grep -q 'settle.parity = "best" compares the frames of even and odd cycles' "$work/pbad.txt" \
  && pass "parity best with strobe_every = 2 refused (2)" || fail "parity best, strobe_every 2: $(cat "$work/pbad.txt")"

e2e_on_failure() { cat "$work/sweep.log"; }
e2e_finish
