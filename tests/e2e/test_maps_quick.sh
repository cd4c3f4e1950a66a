#!/usr/bin/env bash
# End-to-end test of the maps pipeline (python/maps.py quick, `make maps-quick`;
# docs/phase-diagrams.md) on its two tiny maps (4 points each, 1,500 grains, 4 warm-up cycles +
# the settle rule over 3 frames, capped at 8 cycles; ~10 s of computing in all, ~30-40 s).
#   bash tests/e2e/test_maps_quick.sh <oscillon binary> <source dir>
# Checks:
#   * the pipeline finishes every point (exit 0); each has a digest saying finished, with its
#     settle verdict, its row of the sweep summary and its final column density (digest.h5);
#     at least one point settled before the cap and one is unsettled (the quick maps hold both);
#   * the figures (phase-diagrams.png, thumbnails-<map>.png, wavelength.png) and tables
#     (<map>.csv, MAPS-quick.md with the label grid and the onset table) exist;
#   * again, it starts no oscillon (every point finished: skipped);
#   * with the run directories moved away, --no-run (without a binary) redraws byte-identical
#     figures and tables from the digests alone;
#   * the continuation (frictional-0000-continued: the point's final state run on 4 cycles) has
#     its digest (frames on the point's count of cycles, a verdict, its last column density),
#     and its point's final state is stored (final_state.bin.xz); with every run directory gone
#     (another machine), --redo of the continuation starts it from that stored state and runs
#     bit for bit as before (its energies, collision counts and strobed column densities; the
#     checkpoints differ in the path of system.initial_state that they record); with the stored
#     state gone too, the continuation is refused with a message naming --redo of the point and
#     the continuation, which then remakes the same continuation bit for bit;
#   * a point stopped part way (the pipeline signalled with SIGTERM) is packed into its digest
#     directory (resume.tar.xz); with its run directory gone (another machine), the next
#     invocation unpacks it and resumes it, and it ends bit for bit as the uninterrupted point
#     (checkpoint.bin), with the same summary row.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_maps_quick "$@"
MAPS="$SRC/python/maps.py"
[ -x "$PY" ] || skip_test "$PY not found (apt-get install python3 python3-numpy python3-h5py python3-matplotlib)"

nice -n 19 "$PY" "$MAPS" quick --binary "$OSC" --out "$work/a" -j 2 > "$work/a.log" 2>&1
rc=$?
[ $rc -eq 0 ] && pass "maps quick: exit 0" || fail "maps quick: exit $rc: $(tail -5 "$work/a.log")"

res=$("$PY" - "$work/a" <<'PY'
import json, os, sys
out, = sys.argv[1:]
bad, settled, unsettled = [], 0, 0
for m in ("frictional", "frictionless"):
    for i in range(4):
        d = os.path.join(out, "results", f"{m}-{i:04d}")
        doc = json.load(open(os.path.join(d, "digest.json")))
        s = doc.get("summary") or {}
        if doc["state"] != "finished" or s.get("state") != "finished": bad.append(f"{m}-{i:04d}: {doc['state']}")
        if doc["settle"] not in ("settled", "unsettled") or s.get("settle") != doc["settle"]:
            bad.append(f"{m}-{i:04d}: settle {doc['settle']!r} / summary {s.get('settle')!r}")
        settled += doc["settle"] == "settled"
        unsettled += doc["settle"] == "unsettled"
        if doc["definition"] != {"file": f"maps/runs/quick-{m}.toml", "point": f"{i:04d}",
                                 "sets": doc["definition"]["sets"]} or len(doc["definition"]["sets"]) != 2:
            bad.append(f"{m}-{i:04d}: definition {doc['definition']}")
        if doc.get("arrays") != ["column_density"] or not os.path.exists(os.path.join(d, "digest.h5")):
            bad.append(f"{m}-{i:04d}: arrays {doc.get('arrays')}")
        if doc["settle"] == "settled" and not doc["cycles_done"] < doc["cycles"]:
            bad.append(f"{m}-{i:04d}: settled but ran {doc['cycles_done']} of {doc['cycles']} cycles")
        if doc["settle"] == "unsettled" and doc["cycles_done"] != doc["cycles"]:
            bad.append(f"{m}-{i:04d}: unsettled after {doc['cycles_done']} of {doc['cycles']} cycles")
if not settled or not unsettled: bad.append(f"{settled} settled, {unsettled} unsettled: want both")
d = os.path.join(out, "results", "frictional-0000-continued")
doc = json.load(open(os.path.join(d, "digest.json")))
start = json.load(open(os.path.join(out, "results", "frictional-0000", "digest.json")))["cycles_done"]
v = doc.get("verdict") or {}
if doc["state"] != "finished" or doc["cycles_done"] != 4 or doc["start_cycle"] != start:
    bad.append(f"continuation: {doc['state']}, {doc['cycles_done']} cycles from {doc['start_cycle']} (point: {start})")
if (doc.get("frames") or {}).get("cycle") != list(range(start, start + 4)) or v.get("to_cycle") not in (start + 2, start + 3):
    bad.append(f"continuation frames {(doc.get('frames') or {}).get('cycle')}, verdict {v}")
if doc["definition"]["initial_state"] != "frictional-0000" or doc.get("arrays") != ["column_density"]:
    bad.append(f"continuation definition {doc['definition']}, arrays {doc.get('arrays')}")
if not os.path.getsize(os.path.join(out, "results", "frictional-0000", "final_state.bin.xz")):
    bad.append("frictional-0000: no final_state.bin.xz")
for f in ("phase-diagrams.png", "thumbnails-frictional.png", "thumbnails-frictionless.png", "wavelength.png",
          "continuations.png", "frictional.csv", "frictionless.csv"):
    if not os.path.getsize(os.path.join(out, "figures", f)): bad.append(f"{f} empty")
text = open(os.path.join(out, "MAPS-quick.md")).read()
for part in ("| Γ \\ f* | 0.3 | 0.6 |", "The edge of the flat layer", "unsettled at the cap",
             "## Continuations", "| frictional-0000-continued |"):
    if part not in text: bad.append(f"MAPS-quick.md lacks {part!r}")
print("\n".join(bad) if bad else f"ok ({settled} settled, {unsettled} unsettled)")
sys.exit(1 if bad else 0)
PY
) && pass "8 digests and a continuation's, figures and tables: $res" || fail "digests and figures: $res"

nice -n 19 "$PY" "$MAPS" quick --binary "$OSC" --out "$work/a" -j 2 > "$work/a2.log" 2>&1
if [ $? -eq 0 ] && ! grep -qE "\] (run|resume) " "$work/a2.log"; then pass "again: no oscillon started"
else fail "again: $(grep -E '\] (run|resume) ' "$work/a2.log" | head -3)"; fi

mkdir -p "$work/figs0" && cp "$work/a/figures/"* "$work/a/MAPS-quick.md" "$work/figs0/"
mkdir "$work/moved" && mv "$work/a/frictional" "$work/a/frictionless" "$work/a/continue" "$work/moved/" \
  || fail "moving the run directories"
"$PY" "$MAPS" quick --binary /nonexistent --out "$work/a" --no-run > "$work/a3.log" 2>&1 || fail "--no-run: $(tail -3 "$work/a3.log")"
same=1
for f in "$work/figs0/"*; do
  b=$(basename "$f")
  if [ "$b" = MAPS-quick.md ]; then cmp -s "$f" "$work/a/$b" || same=0; else cmp -s "$f" "$work/a/figures/$b" || same=0; fi
done
[ $same -eq 1 ] && pass "--no-run without run directories: figures and tables byte-identical" \
  || fail "--no-run redrew different files"

# The continuation again on "another machine": its point's run directory is gone, its stored
# final state (results/frictional-0000/final_state.bin.xz) is unpacked and checked.
nice -n 19 "$PY" "$MAPS" quick --binary "$OSC" --out "$work/a" --redo frictional-0000-continued > "$work/a4.log" 2>&1
rc=$?
if [ $rc -eq 0 ] && grep -q "state  frictional-0000-continued: starts from .*unpacked from" "$work/a4.log"; then
  same=$("$PY" - "$work/a/continue/frictional-0000-continued/results.h5" \
    "$work/moved/continue/frictional-0000-continued/results.h5" <<'PY'
import sys
import h5py, numpy as np
a, b = (h5py.File(p, "r") for p in sys.argv[1:])
keys = ("timeseries/E_trans", "timeseries/E_rot", "timeseries/pair_collisions", "timeseries/plate_collisions",
        "strobe/column_density")
print(all(np.array_equal(a[k][()], b[k][()]) for k in keys) or [k for k in keys if not np.array_equal(a[k][()], b[k][()])])
PY
)
  [ "$same" = True ] && pass "continuation from the stored final state: bit for bit as before (energies, collisions, frames)" \
    || fail "continuation from the stored final state differs: $same"
else
  fail "continuation --redo from the stored state: exit $rc: $(tail -4 "$work/a4.log")"
fi
# ... and with neither the point's directory nor its stored state: refused, naming the way out
# (--redo of both), which remakes the same continuation (the point is reproducible from its seed).
rm -rf "$work/a/frictional" "$work/a/continue" "$work/a/results/frictional-0000/final_state.bin.xz"*
nice -n 19 "$PY" "$MAPS" quick --binary "$OSC" --out "$work/a" --redo frictional-0000-continued > "$work/a5.log" 2>&1
rc=$?
if [ $rc -ne 0 ] && grep -q "skip   frictional-0000-continued: .*--redo frictional-0000,frictional-0000-continued" "$work/a5.log"; then
  pass "continuation without its initial state: refused (exit $rc), naming --redo of both"
else
  fail "continuation without its initial state: exit $rc: $(grep frictional-0000-continued "$work/a5.log" | tail -2)"
fi
nice -n 19 "$PY" "$MAPS" quick --binary "$OSC" --out "$work/a" --redo frictional-0000,frictional-0000-continued > "$work/a6.log" 2>&1
rc=$?
same=$("$PY" - "$work/a/continue/frictional-0000-continued/results.h5" \
  "$work/moved/continue/frictional-0000-continued/results.h5" <<'PY'
import sys
import h5py, numpy as np
try:
    a, b = (h5py.File(p, "r") for p in sys.argv[1:])
except OSError as exc:
    print(exc); sys.exit()
keys = ("timeseries/E_trans", "timeseries/pair_collisions", "strobe/column_density")
print(all(np.array_equal(a[k][()], b[k][()]) for k in keys))
PY
)
[ $rc -eq 0 ] && [ "$same" = True ] && pass "--redo of the point and its continuation: the same continuation, bit for bit" \
  || fail "--redo of both: exit $rc, same: $same: $(tail -3 "$work/a6.log")"

# A point stopped part way and continued elsewhere: frictional-0002 (12 cycles, unsettled).
nice -n 19 "$PY" "$MAPS" quick --binary "$OSC" --out "$work/b" --only frictional-0002 > "$work/b.log" 2>&1 &
pid=$!
st="$work/b/frictional/points/0002/status.json"
for _ in $(seq 1 400); do
  c=$("$PY" -c "import json,sys
try: print(json.load(open(sys.argv[1]))['cycle'])
except Exception: print(-1)" "$st" 2>/dev/null)
  [ "${c:--1}" -ge 2 ] && break
  sleep 0.02
done
kill -TERM $pid
wait $pid
rc=$?
if [ $rc -eq 3 ] && [ -s "$work/b/results/frictional-0002/resume.tar.xz" ]; then
  pass "stopped by SIGTERM (3): packed into results/frictional-0002/resume.tar.xz"
  rm -rf "$work/b/frictional"  # another machine: only results/ travels
  nice -n 19 "$PY" "$MAPS" quick --binary "$OSC" --out "$work/b" --only frictional-0002 > "$work/b2.log" 2>&1
  rc=$?
  grep -q "unpack frictional-0002" "$work/b2.log" && [ $rc -eq 0 ] && pass "unpacked and resumed elsewhere" \
    || fail "resume elsewhere: exit $rc: $(tail -4 "$work/b2.log")"
  cmp -s "$work/b/frictional/points/0002/checkpoint.bin" "$work/moved/frictional/points/0002/checkpoint.bin" \
    && pass "resumed elsewhere: checkpoint.bin bit for bit as the uninterrupted point" \
    || fail "resumed elsewhere: checkpoint.bin differs"
  [ ! -e "$work/b/results/frictional-0002/resume.tar.xz" ] && pass "the packed run is removed once finished" \
    || fail "resume.tar.xz still there after the point finished"
  same=$("$PY" -c "
import json, sys
a, b = (json.load(open(p))['summary'] for p in sys.argv[1:])
keys = set(a) - {'wall_s'}
print(all(a[k] == b[k] for k in keys) or [k for k in keys if a[k] != b[k]])" \
    "$work/a/results/frictional-0002/digest.json" "$work/b/results/frictional-0002/digest.json")
  [ "$same" = True ] && pass "resumed elsewhere: the same summary row" || fail "summary rows differ: $same"
else
  fail "SIGTERM: exit $rc (want 3), resume.tar.xz: $(ls "$work/b/results/frictional-0002" 2>&1): $(tail -4 "$work/b.log")"
fi

e2e_on_failure() { tail -20 "$work/a.log"; }
e2e_finish
