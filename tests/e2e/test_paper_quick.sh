#!/usr/bin/env bash
# End-to-end test of the paper pipeline in quick mode (python/paper.py quick, `make paper-quick`).
#   bash tests/e2e/test_paper_quick.sh <oscillon binary> <source dir>
# Runs the whole quick pipeline (11 reduced runs, 2 at a time; about 4-6 minutes on a 2-core
# machine) into a temporary directory (--out), then checks from its summary.json and files the
# facts that the quick report asserts:
#   (a) friction raises the collision rate per grain per cycle (frictional > frictionless at
#       equal e0 = 0.7, Sec. IV C conditions);
#   (b) the frictionless pattern onset Gamma_c is below the frictional one (Fig. 1, increasing
#       branches, the rule stated in the report);
#   (c) every run finished, and the report and its figures exist (non-empty PNG files);
# plus: every run directory's status.json says finished, and a second invocation starts no
# oscillon process (finished runs are skipped). Exits non-zero with a message naming the failed
# fact.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_paper_quick "$@"
[ -f "$SRC/python/paper.py" ] || die "$SRC/python/paper.py not found"
[ -x "$PY" ] || die "$PY not found (the pipeline needs Debian's python3 with numpy, matplotlib, h5py)"

out="$work/quick"
t0=$(date +%s)
"$PY" "$SRC/python/paper.py" quick --out "$out" --binary "$OSC" -j 2 > "$work/pipeline.log" 2>&1
rc=$?
t1=$(date +%s)
echo "quick pipeline: exit status $rc after $((t1 - t0)) s"
if [ $rc -ne 0 ] && [ $rc -ne 4 ]; then
  tail -n 40 "$work/pipeline.log"
  for f in "$out"/logs/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -n 5 "$f"; }; done
  die "python/paper.py quick failed (exit status $rc; 1: a run failed or an error, 3: interrupted)"
fi
[ -f "$out/summary.json" ] || { tail -n 40 "$work/pipeline.log"; die "no summary.json in $out"; }

# The facts, one line each: "<id> <ok> <text>: <detail>".
facts=$("$PY" - "$out/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
for f in s.get("facts", []):
    print(f"{f['id']}\t{int(bool(f['ok']))}\t{f['text']}: {f['detail']}")
PY
) || die "cannot read $out/summary.json"
for id in a b c; do
  line=$(printf '%s\n' "$facts" | awk -F'\t' -v id="$id" '$1 == id')
  if [ -z "$line" ]; then
    fail "fact ($id) is missing from summary.json"
  elif [ "$(printf '%s' "$line" | cut -f2)" = "1" ]; then
    pass "fact ($id): $(printf '%s' "$line" | cut -f3)"
  else
    fail "fact ($id) does not hold: $(printf '%s' "$line" | cut -f3)"
  fi
done
[ $rc -eq 0 ] || fail "paper.py exit status $rc although the facts were read (4: a fact failed)"

# (c), checked here as well: the report and every figure it links exist and are PNG files.
report="$out/REPORT-quick.md"
if [ -s "$report" ]; then
  pass "report $report exists"
  grep -q "Facts asserted by the quick mode" "$report" || fail "the report lacks its facts section"
  n=0
  for png in $(grep -o '](figures-quick/[^)]*\.png)' "$report" | sed 's/^](//; s/)$//'); do
    n=$((n + 1))
    f="$out/$png"
    if [ -s "$f" ] && [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; then
      :
    else
      fail "figure $png linked from the report is missing or not a PNG"
    fi
  done
  [ $n -ge 5 ] && pass "$n figures linked from the report exist and are PNG files" \
    || fail "only $n figures linked from the report (expected Figs. 1, 2, 5 (two) and Sec. IV C)"
else
  fail "report $report is missing or empty"
fi

# Every run directory says finished.
bad=$(for d in "$out"/*/; do
  [ -f "$d/status.json" ] || continue
  "$PY" -c 'import json,sys; s=json.load(open(sys.argv[1])); sys.exit(s.get("state")!="finished")' \
    "$d/status.json" || echo "$(basename "$d")"
done)
[ -z "$bad" ] && pass "every run directory's status.json says finished" \
  || fail "runs not finished: $bad"

# A second invocation resumes nothing and runs nothing: every run is finished.
"$PY" "$SRC/python/paper.py" quick --out "$out" --binary "$OSC" -j 2 > "$work/second.log" 2>&1
rc2=$?
if [ $rc2 -eq 0 ] && ! grep -qE '\] (run|resume) ' "$work/second.log"; then
  pass "a second invocation skips the finished runs and rewrites the report"
else
  cat "$work/second.log"
  fail "the second invocation (exit status $rc2) started runs again or failed"
fi

e2e_on_failure() { echo "pipeline log, last lines:"; tail -n 20 "$work/pipeline.log"; }
e2e_finish
