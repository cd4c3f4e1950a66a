#!/usr/bin/env bash
# End-to-end test of `oscillon analyze DIR` and of the collision counts in /timeseries.
#   bash tests/e2e/test_analyze.sh <oscillon binary> <source dir>
# A small two-stage run (400 grains in 20 x 10, 6 + 6 cycles, gsd_every = strobe_every = 2),
# then `oscillon analyze`: exit 0, analysis.h5 and analysis.csv exist; with /usr/bin/python3:
# one analysis frame per GSD frame; the recomputed column density equals results.h5
# strobe/column_density frame by frame (up to a tiny fraction of cells: float32 positions can
# move a grain across a cell edge); per-cycle collisions (pair + plate + wall) equal the row sums
# of timeseries/collisions_by_phase, their totals equal the engine's final counters in log.txt,
# and the rows of timeseries/plate_collisions_by_phase sum to plate_collisions. `--every 2`
# halves the frames; a directory that is not a run, and a run without trajectory, exit 2.
# analyze's own comparison with results.h5 is asserted, and impact_ft lies in its physical range.
# Takes a few seconds.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_analyze "$@"
[ -x "$PY" ] || die "$PY not found (the checks need Debian's python3 with numpy, h5py, gsd)"
"$PY" -c 'import numpy, h5py, gsd.hoomd' 2>/dev/null || die "$PY lacks numpy, h5py or gsd"

cat > "$work/small.toml" <<'TOML'
[system]
N = 400
Lx = 20
Ly = 10
seed = 3
[output]
strobe_every = 2
gsd_every = 2
[[stage]]
name = "frictional"
cycles = 6
[[stage]]
name = "smooth-3.4"
cycles = 6
[stage.drive]
Gamma = 3.4
[stage.grains]
mu = 0
beta0 = -1
TOML

run="$work/run"
out=$("$OSC" run "$work/small.toml" -o "$run" -q 2>&1); rc=$?
[ $rc -eq 0 ] || die "oscillon run failed (rc=$rc): $out"
pass "small run finished"

out=$("$OSC" analyze "$run" 2>&1); rc=$?
echo "$out"
[ $rc -eq 0 ] || die "oscillon analyze failed (rc=$rc)"
pass "analyze exits 0"
for f in analysis.h5 analysis.csv; do
  if [ -s "$run/$f" ]; then pass "$f written"; else fail "$f missing or empty"; fi
done
# The contact sheet (its figure elements: tests/unit/test_output_contact_sheet.cpp): a PNG
# (signature, IHDR) wide enough for the 6 frames' panels in one row.
sheet=$("$PY" - "$run/images/contact_sheet.png" <<'PYEOF' 2>&1
import struct, sys
b = open(sys.argv[1], "rb").read(33)
ok = b[:8] == b"\x89PNG\r\n\x1a\n" and b[12:16] == b"IHDR"
w, h = struct.unpack(">II", b[16:24]) if ok else (0, 0)
print("ok" if ok and w > 6 * 150 and h > 150 else f"not the expected PNG: {b[:16]!r} {w} x {h}")
PYEOF
)
[ "$sheet" = ok ] && pass "images/contact_sheet.png written (a PNG of the 6 frames)" || fail "contact sheet: $sheet"
[ ! -e "$run/analysis.h5.tmp" ] || fail "analysis.h5.tmp left behind"
for s in frictional smooth-3.4 "column_density:" "impact_ft"; do
  grep -qF -- "$s" <<<"$out" || fail "analyze output lacks '$s'"
done
# Its comparison with results.h5, asserted: all 6 frames compared; recomputed from float32 GSD
# positions, at most 1% of the column-density cells differ (a grain moved across a cell edge),
# no pattern label differs, every other strobed quantity within 1e-3 of the live value, and the
# energies within 1e-6 (relative) of /timeseries at the same instant.
printf '%s\n' "$out" > "$work/analyze.out"
cmp_check=$("$PY" - "$work/analyze.out" 2>&1 <<'PYEOF'
import re, sys
text = open(sys.argv[1]).read()
bad = []
m = re.search(r"/strobe \((\d+) frames at the same cycles", text)
if not m or int(m.group(1)) != 6: bad.append(f"frames compared: {m.group(1) if m else 'none'} (expected 6)")
m = re.search(r"column_density: (\d+) of (\d+) cells differ", text)
if not m or int(m.group(1)) > 0.01 * int(m.group(2)): bad.append(f"column density: {m.group(0) if m else 'no line'}")
m = re.search(r"pattern label differs in (\d+) frame", text)
if not m or int(m.group(1)) != 0: bad.append(f"pattern labels: {m.group(0) if m else 'no line'}")
m = re.search(r"max \|diff\|:(.*)", text)
pairs = re.findall(r"(\w+) ([-+0-9.e]+|nan|inf)", m.group(1)) if m else []
if not pairs: bad.append("no max |diff| line")
for name, v in pairs:
    if not float(v) <= 1e-3: bad.append(f"max |diff| {name} {v}")
m = re.search(r"max relative diff ([-+0-9.e]+)", text)
if not m or not float(m.group(1)) <= 1e-6: bad.append(f"energies: {m.group(0) if m else 'no line'}")
print("\n".join(bad) if bad else "ok")
PYEOF
)
[ "$cmp_check" = ok ] && pass "analyze agrees with results.h5 (frames, column density, labels, fields, energies)" \
  || fail "analyze vs results.h5: $cmp_check"

check=$("$PY" - "$run" <<'PY' 2>&1
import sys, re, csv, math
import numpy as np, h5py, gsd.hoomd
run = sys.argv[1]
bad = []
def check(cond, what):
    print(("ok: " if cond else "BAD: ") + what)
    if not cond:
        bad.append(what)

traj = gsd.hoomd.open(run + "/trajectory.gsd", "rb")
n_gsd = len(traj)
gsd_cycles = [int(fr.configuration.step) for fr in traj]
with h5py.File(run + "/analysis.h5", "r") as a, h5py.File(run + "/results.h5", "r") as r:
    A = {k: a["frames/" + k][()] for k in a["frames"]}
    check(A["cycle"].shape[0] == n_gsd, f"analysis frames {A['cycle'].shape[0]} == GSD frames {n_gsd}")
    check(list(A["cycle"].astype(int)) == gsd_cycles, "analysis cycles are the GSD frames' cycles")
    check(A["column_density"].shape[0] == n_gsd and A["envelope"].shape[0] == n_gsd
          and A["profile"].shape[0] == n_gsd, "field datasets have one row per frame")
    for k in ("time", "amplitude", "wavelength", "pattern", "psi2", "psi4", "psi6",
              "E_trans", "E_rot", "ratio"):
        check(k in A and A[k].shape == (n_gsd,), f"frames/{k} has one row per frame")
    check(set(a["stages"].keys()) >= {"amplitude_mean", "amplitude_std", "impact_ft",
                                      "rot_trans_ratio"}, "stages/ group written")

    # Column density against the live recorder, at the same cycles.
    S = r["strobe"]
    s_cyc = list(S["cycle"][()].astype(int))
    s_cd = S["column_density"][()]
    matched = cells = differ = 0
    for i, c in enumerate(A["cycle"].astype(int)):
        if c not in s_cyc:
            continue
        j = s_cyc.index(c)
        mine, theirs = A["column_density"][i], s_cd[j]
        check(mine.shape == theirs.shape, f"frame {i}: column_density shape {mine.shape}")
        matched += 1
        cells += mine.size
        differ += int(np.count_nonzero(mine != theirs))
        check(abs(mine.sum() - theirs.sum()) < 1e-9, f"frame {i}: same number of grains counted")
    check(matched == n_gsd, f"every GSD frame has a /strobe row at its cycle ({matched} of {n_gsd})")
    check(differ <= max(4, 0.01 * cells), f"column density: {differ} of {cells} cells differ")
    same = np.array([a_ == S["amplitude"][s_cyc.index(c)] for a_, c in zip(A["amplitude"], A["cycle"].astype(int))])
    print(f"info: amplitude identical in {same.sum()} of {len(same)} frames")

    # Collision counts in /timeseries.
    T = r["timeseries"]
    pair, plate, wall = T["pair_collisions"][()], T["plate_collisions"][()], T["wall_collisions"][()]
    byp, pbyp = T["collisions_by_phase"][()], T["plate_collisions_by_phase"][()]
    n_cyc = pair.shape[0]
    check(n_cyc == 12, f"{n_cyc} timeseries rows (12 cycles)")
    check(byp.shape == pbyp.shape == (n_cyc, byp.shape[1]), f"by-phase shapes {byp.shape} {pbyp.shape}")
    check(np.array_equal(pair + plate + wall, byp.sum(axis=1)),
          "pair + plate + wall == row sums of collisions_by_phase, every cycle")
    check(np.array_equal(plate, pbyp.sum(axis=1)), "plate == row sums of plate_collisions_by_phase")
    check(bool(np.all(pbyp <= byp)) and bool(np.all(pbyp >= 0)), "0 <= plate bins <= all-collision bins")
    last = open(run + "/log.txt").read().strip().splitlines()[-1]
    m = re.search(r"finished (\d+) cycles: (\d+) grain-grain, (\d+) grain-plate, (\d+) grain-wall", last)
    check(m is not None, f"last log line: {last!r}")
    if m:
        C, P, Q, W = map(int, m.groups())
        check(C == n_cyc, f"log cycles {C} == rows {n_cyc}")
        check((int(pair.sum()), int(plate.sum()), int(wall.sum())) == (P, Q, W),
              f"totals {int(pair.sum())}, {int(plate.sum())}, {int(wall.sum())} == log {P}, {Q}, {W}")

rows = list(csv.DictReader(open(run + "/analysis.csv")))
check([r["name"] for r in rows] == ["frictional", "smooth-3.4"], "analysis.csv: one row per stage")
# The impact phase (paper's convention, ft = 0 at the plate's lowest point) in its physical range:
# the layer leaves the plate when the plate decelerates faster than g, at
# ft_t = asin(1/Gamma)/(2 pi) + 1/4 (0.304 at Gamma = 3, 0.298 at 3.4), and a completely inelastic
# ball thrown from there lands at ft = 0.254 (Gamma = 3) or 0.315 (Gamma = 3.4; flight 0.95 and
# 1.02 periods, computed by root finding); a layer's lowest grains land no later than its centre
# of mass, which flies like that ball, and not before the plate has started up (the paper's
# layers strike at ft = 0.15 to 0.23, Fig. 5). So 0 < impact_ft <= ball landing + 0.02; NaN (no
# impact found) fails.
landing = {"frictional": 0.254, "smooth-3.4": 0.315}
for r in rows:
    ft = float(r["impact_ft"])
    check(0 < ft <= landing[r["name"]] + 0.02,
          f"stage {r['name']}: impact_ft {ft} in (0, {landing[r['name']] + 0.02:.3f}]")
    check(int(r["frames"]) == 3 and int(r["amplitude_frames"]) == 3, f"stage {r['name']}: 3 frames")
    check(float(r["amplitude_mean"]) >= 0 and float(r["amplitude_std"]) >= 0, "amplitude mean, std")
    n = sum(int(r["n_" + p]) for p in ("flat", "stripes", "squares", "hexagons", "disordered"))
    check(n == 3, f"stage {r['name']}: pattern labels of 3 frames")
print("BAD" if bad else "ALL-OK")
PY
)
echo "$check"
if grep -qx "ALL-OK" <<<"$check"; then pass "analysis.h5 / results.h5 checks"; else fail "analysis.h5 / results.h5 checks"; fi

# --every 2: every second GSD frame.
out=$("$OSC" analyze "$run" --every 2 2>&1); rc=$?
if [ $rc -eq 0 ] && "$PY" -c '
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    c = f["frames/gsd_frame"][()]
sys.exit(0 if list(c) == [0, 2, 4] else 1)' "$run/analysis.h5"; then
  pass "--every 2 analyses frames 0, 2, 4"
else
  fail "--every 2 (rc=$rc): $out"
fi

# Refusals: exit 2 with a message.
mkdir -p "$work/empty"
out=$("$OSC" analyze "$work/empty" 2>&1); rc=$?
if [ $rc -eq 2 ] && grep -q "not a run directory" <<<"$out"; then pass "non-run directory: exit 2 ($out)"
else fail "non-run directory: rc=$rc, '$out'"; fi
out=$("$OSC" analyze "$work/does-not-exist" 2>&1); rc=$?
if [ $rc -eq 2 ]; then pass "missing directory: exit 2"; else fail "missing directory: rc=$rc, '$out'"; fi
out=$("$OSC" run "$work/small.toml" --set output.gsd_every=0 --set stage.1.cycles=1 \
        --set stage.2.cycles=1 -o "$work/nogsd" -q 2>&1) || die "run without trajectory failed: $out"
out=$("$OSC" analyze "$work/nogsd" 2>&1); rc=$?
if [ $rc -eq 2 ] && grep -q "gsd_every = 0" <<<"$out"; then pass "run without trajectory: exit 2 ($out)"
else fail "run without trajectory: rc=$rc, '$out'"; fi
[ ! -e "$work/nogsd/analysis.h5" ] || fail "a refused analyze wrote analysis.h5"

e2e_finish
