#!/usr/bin/env bash
# `oscillon check`: a compact summary by default (N, box, H, Gamma, f*, A, f, materials, one
# line per stage, total cycles, a cost estimate with its calibration), the complete resolved TOML
# with --full; --set applied with and without a run file; every example run file takes a
# top-level --set and runs with it (a stage that only restates a value does not pin it).
# Reference: README "Command line", src/io/run_file.hpp ("Overrides"), src/app/check.cpp.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_check_summary "$@"

out=$("$OSC" check "$SRC/examples/fig1-quasi2d-ramp.toml" 2>&1) || die "check failed: $out"
lines=$(wc -l <<<"$out")
[ "$lines" -le 45 ] && pass "check of the Fig. 1 ramp: $lines lines (was 752)" || fail "check prints $lines lines"
for want in "8,900 grains in 200 x 10.05 sigma" "H = 3.997 sigma" "Gamma = 3.5, f\* = 0.3" "A = 3.938 sigma" \
  "f = 0.1501 sqrt(g/sigma)" "e0 = 0.7, beta0 = 0.35, mu = 0.5" "29 stages, 1,740 cycles in all" \
  "up-3.5 .* 60 cycles  Gamma = 3.5 (A = 3.938 sigma)" "core-hours" "collisions per grain per cycle"; do
  grep -q -- "$want" <<<"$out" && pass "summary shows '$want'" || fail "summary lacks '$want': $out"
done
# The cost of the Fig. 1 ramp is its own calibration run: 1,740 cycles x 8,900 grains x 86.
grep -q "about 1.3e9 collisions, 0.33 core-hours" <<<"$out" && pass "cost of the Fig. 1 ramp as measured" \
  || fail "cost line: $(grep cost <<<"$out")"

full=$("$OSC" check --full "$SRC/examples/fig1-quasi2d-ramp.toml" 2>&1)
[ "$(grep -c '^\[\[stage\]\]' <<<"$full")" = 29 ] && pass "--full prints the resolved run file (29 stages)" \
  || fail "--full: $(head -5 <<<"$full")"
"$OSC" check --full > "$work/demo.toml" && "$OSC" check "$work/demo.toml" > /dev/null \
  && pass "--full's output is a valid run file" || fail "--full output does not read back"

# --set without a file: the demo with the override (it used to be ignored).
out=$("$OSC" check --set drive.Gamma=2.5 2>&1)
grep -q "Gamma = 2.5, f\* = 0.3" <<<"$out" && ! grep -q warning <<<"$out" \
  && pass "check --set without a file applies the override" || fail "check --set: $out"
msg=$("$OSC" check --set grains.e0=1.5 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q "grains.e0" <<<"$msg" && pass "check --set without a file refuses a bad value" \
  || fail "check --set grains.e0=1.5: rc=$rc $msg"

# Every example run file accepts a top-level drive and material override and runs with it.
for f in "$SRC"/examples/*.toml; do
  grep -q '^\[axes\]' "$f" && continue  # sweep files take no --set
  name=$(basename "$f" .toml)
  full=$("$OSC" check --full "$f" --set drive.fstar=0.35 --set plate.e0=0.8 2>"$work/warn") \
    || { fail "$name: check failed: $(cat "$work/warn")"; continue; }
  first=$(awk '/^\[\[stage\]\]/{n++} n==1' <<<"$full")
  grep -q "^fstar = 0.35$" <<<"$first" && [ "$(awk '/^\[stage.plate\]/{p=1} p&&/^e0/{print; exit}' <<<"$first")" = "e0 = 0.8" ] \
    && [ ! -s "$work/warn" ] && pass "$name: --set drive.fstar and plate.e0 reach stage 1, no warning" \
    || fail "$name: stage 1 $(grep -E '^(fstar|e0)' <<<"$first" | tr '\n' ' '); warnings: $(cat "$work/warn")"
done
# The README's example: --set drive.Gamma=2.5 on the demo, no warning.
out=$("$OSC" check --full --set system.N=4000 --set drive.Gamma=2.5 2>&1)
grep -q "^Gamma = 2.5$" <<<"$out" && ! grep -q "warning" <<<"$out" \
  && pass "the README's --set drive.Gamma=2.5 on the demo takes effect" || fail "README example: $out"
e2e_finish
