#!/usr/bin/env bash
# End-to-end: every file in examples/ (the README's tour and the paper's systems) and in maps/runs/
# (the maps' quick and continuation files) is accepted and runs, at a tiny size.
#   bash tests/e2e/test_examples.sh <oscillon binary> <source dir>
# Reference: README (Run files, Sweeps). For each run file: `oscillon check` accepts it (exit 0),
# and `oscillon run` with --set reductions (100 grains in 8 x 8, every [[stage]] 1 cycle; a ramp
# still expands into one stage per value) finishes with one time-series row per cycle, the
# number of cycles computed here from the file (a ramp from a to b by s: round((b - a)/s) + 1
# stages). For each sweep file: `check` accepts it, `sweep --list` lists as many points as the
# product of its axes' lengths (a list, or "start:step:stop" with stop included), and its first
# point runs (--point 0) from a copy reduced the same way.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_examples "$@"
[ -d "$SRC/examples" ] || die "$SRC/examples not found"

# Prints, for a run file: "run <total cycles> <--set arguments...>"; for a sweep file:
# "sweep <points>" (and writes the reduced copy to $2).
plan() {
  "$PY" - "$1" "$2" <<'PYEOF'
import math, re, sys, tomllib
path, reduced = sys.argv[1:]
doc = tomllib.load(open(path, "rb"))
def values(stage):
    r = stage.get("ramp")
    return 1 if r is None else round((r["to"] - r["from"]) / r["step"]) + 1
if "axes" in doc:
    n = 1
    for v in doc["axes"].values():
        if isinstance(v, str):
            a, s, b = (float(x) for x in v.split(":"))
            n *= round((b - a) / s) + 1
        else:
            n *= len(v)
    text = open(path).read()
    text = re.sub(r"(?m)^N = .*$", "N = 100", text)
    text = re.sub(r"(?m)^(Lx|Ly) = .*$", r"\1 = 8", text)
    text = re.sub(r"(?m)^depth = .*$", "depth = 0", text)
    text = re.sub(r"(?m)^cycles = .*$", "cycles = 1", text)
    text = re.sub(r"(?m)^frames = .*$", "frames = 0", text)  # [settle]: no frames fit 1 cycle
    open(reduced, "w").write(text)
    print("sweep", n)
else:
    sets = ["system.N=100", "system.Lx=8", "system.Ly=8"]
    if "depth" in doc.get("system", {}):
        sets.append("system.depth=0")
    stages = doc.get("stage", [])
    if stages:
        sets += [f"stage.{k}.cycles=1" for k in range(1, len(stages) + 1)]
        total = sum(values(s) for s in stages)
    else:
        sets.append("cycles=1")
        total = 1
    print("run", total, " ".join("--set " + s for s in sets))
PYEOF
}

count=0
for file in "$SRC"/examples/*.toml "$SRC"/maps/runs/*.toml; do
  name=$(basename "$file" .toml)
  count=$((count + 1))
  out=$("$OSC" check "$file" 2>&1); rc=$?
  [ $rc -eq 0 ] && pass "$name: check accepts it" || { fail "$name: check rc=$rc: $out"; continue; }
  read -r kind n rest <<<"$(plan "$file" "$work/$name.reduced.toml")"
  if [ "$kind" = sweep ]; then
    listed=$("$OSC" sweep "$file" -o "$work/$name" --list 2>&1 | grep -c "^[0-9]*	absent")
    [ "$listed" = "$n" ] && pass "$name: sweep --list lists its $n points" || fail "$name: --list shows $listed points, the axes make $n"
    "$OSC" sweep "$work/$name.reduced.toml" -o "$work/$name-tiny" --point 0 -q > "$work/$name.out" 2>&1; rc=$?
    [ $rc -eq 0 ] && [ -e "$work/$name-tiny/points/0000/results.h5" ] \
      && pass "$name: its first point runs at a tiny size" || fail "$name: --point 0 rc=$rc $(cat "$work/$name.out")"
  else
    # shellcheck disable=SC2086
    "$OSC" run "$file" $rest -o "$work/$name" -q > "$work/$name.out" 2>&1; rc=$?
    rows=$("$PY" -c 'import h5py, sys; print(h5py.File(sys.argv[1], "r")["timeseries/time"].shape[0])' "$work/$name/results.h5" 2>/dev/null)
    [ $rc -eq 0 ] && [ "$rows" = "$n" ] && pass "$name: runs at a tiny size ($n cycles)" \
      || fail "$name: run rc=$rc, $rows time-series rows (expected $n): $(cat "$work/$name.out"; tail -3 "$work/$name/log.txt" 2>/dev/null)"
  fi
done
[ $count -ge 9 ] && pass "$count example files checked" || fail "only $count example files found"

e2e_finish
