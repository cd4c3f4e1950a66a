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
# oscillon process (finished runs are skipped). Then what lasts across machines (the digests in
# <out>/results/, reusing the runs made above): (i) every run has a digest.json saying finished;
# (ii) with the run directories moved away, `--no-run` rewrites the same report (but for its
# line with the generation time and the pipeline's wall time) and the same figures from the
# digests alone; (iii) without run directories, the pipeline starts no oscillon process (the
# digests say finished). Exits non-zero with a message naming the failed check.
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
check_figures() {  # $1: what made the report
  local n=0 png f
  for png in $(grep -o '](figures-quick/[^)]*\.png)' "$report" | sed 's/^](//; s/)$//'); do
    n=$((n + 1))
    f="$out/$png"
    if [ -s "$f" ] && [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; then
      :
    else
      fail "$1: figure $png linked from the report is missing or not a PNG"
    fi
  done
  [ $n -ge 5 ] && pass "$1: $n figures linked from the report exist and are PNG files" \
    || fail "$1: only $n figures linked from the report (expected Figs. 1, 2, 5 (two) and Sec. IV C)"
}
if [ -s "$report" ]; then
  pass "report $report exists"
  grep -q "Facts asserted by the quick mode" "$report" || fail "the report lacks its facts section"
  check_figures "the pipeline"
else
  fail "report $report is missing or empty"
fi
cp "$report" "$work/report-1.md"
cp -r "$out/figures-quick" "$work/figures-1"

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

# (i) Every run has a digest in <out>/results/ that says finished.
bad=$("$PY" - "$out/summary.json" "$out/results" <<'PY'
import json, os, sys
names = json.load(open(sys.argv[1]))["states"]
for n in names:
    p = os.path.join(sys.argv[2], n, "digest.json")
    state = json.load(open(p)).get("state") if os.path.exists(p) else "no digest"
    if state != "finished":
        print(f"{n} ({state})")
PY
)
[ -z "$bad" ] && pass "every run has a digest.json saying finished" || fail "digests not finished: $bad"
du -b "$out"/results/*/digest.* | sed 's|'"$out"'/||' | sort -n | awk '{ t += $1; print "  " $0 } END { print "  digests in all: " t " bytes" }'

# (ii) A new machine: only results/ (and the logs) left. The report and its figures from the
# digests alone must be those of the first invocation.
mkdir -p "$work/moved"
for d in "$out"/*/; do
  [ -f "$d/status.json" ] && mv "$d" "$work/moved/"
done
"$PY" "$SRC/python/paper.py" quick --out "$out" --no-run > "$work/norun.log" 2>&1
rc3=$?
[ $rc3 -eq 0 ] && pass "--no-run without run directories: exit status 0" \
  || { tail -n 20 "$work/norun.log"; fail "--no-run without run directories: exit status $rc3"; }
if diff <(grep -v '^Generated by' "$work/report-1.md") <(grep -v '^Generated by' "$report") > "$work/report.diff"; then
  pass "the report from the digests alone equals the first one (but for its generation line)"
else
  head -n 40 "$work/report.diff"
  fail "the report from the digests alone differs from the first one"
fi
check_figures "--no-run without run directories"
same=1
for f in "$work"/figures-1/*.png; do
  cmp -s "$f" "$out/figures-quick/$(basename "$f")" || { same=0; echo "differs: $(basename "$f")"; }
done
[ $same -eq 1 ] && pass "the figures from the digests alone are byte-identical to the first ones" \
  || fail "figures differ from the first invocation's"

# (iii) Without run directories, the digests say finished: nothing starts.
"$PY" "$SRC/python/paper.py" quick --out "$out" --binary "$OSC" -j 2 > "$work/third.log" 2>&1
rc4=$?
if [ $rc4 -eq 0 ] && ! grep -qE '\] (run|resume) ' "$work/third.log" \
    && ! grep -q 'definition changed' "$work/third.log" \
    && [ -z "$(find "$out" -mindepth 2 -maxdepth 2 -name status.json)" ]; then
  pass "without run directories the pipeline starts no oscillon process (the digests say finished, with the current definitions)"
else
  cat "$work/third.log"
  fail "without run directories the pipeline (exit status $rc4) started runs or failed"
fi

e2e_on_failure() { echo "pipeline log, last lines:"; tail -n 20 "$work/pipeline.log"; }
e2e_finish
