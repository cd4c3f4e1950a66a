#!/usr/bin/env bash
# End-to-end: Ctrl-C (SIGINT) and a double Ctrl-C, as the README's Command line promises:
#   "3 stopped by SIGINT/SIGTERM with a checkpoint written (a second Ctrl-C exits at once)".
#   bash tests/e2e/test_cli_signals.sh <oscillon binary> <source dir>
# Reference: an uninterrupted run of the same file. Checks:
#  * one SIGINT while running: exit status 3, and the checkpoint it leaves resumes to the end,
#    bit for bit the uninterrupted run (checkpoint.bin identical);
#  * two SIGINTs within one cycle: the second exits at once (status 130, the shell's code for
#    SIGINT) instead of waiting for the cycle boundary, and the checkpoint left on disk (the
#    last one written, atomically) is valid: resume runs to the end, bit for bit the reference.
# Cycles of this layer take about half a second, so the second signal (0.1 s after the first,
# sent just after a cycle boundary) lands inside the same cycle.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_cli_signals "$@"

cat > "$work/run.toml" <<'TOML'
[system]
N = 3000
Lx = 25
Ly = 25
seed = 4
initial_speed = 1
[output]
checkpoint_every = 1
gsd_every = 1
[[stage]]
cycles = 5
TOML

"$OSC" run "$work/run.toml" -o "$work/ref" -q; rc=$?
[ $rc -eq 0 ] && pass "reference run finished" || die "reference run rc=$rc"

# Until the run has finished its first cycle (its first checkpoint appears); 0 if it did.
wait_for_checkpoint() {
  for _ in $(seq 1 6000); do [ -e "$1/checkpoint.bin" ] && return 0; sleep 0.01; done
  return 1
}

# --- one SIGINT ---------------------------------------------------------------------------------
"$OSC" run "$work/run.toml" -o "$work/int" -q & pid=$!
wait_for_checkpoint "$work/int" || fail "no first checkpoint within 60 s"
kill -INT $pid; wait $pid; rc=$?
[ $rc -eq 3 ] && pass "SIGINT: exit status 3 (stopped with a checkpoint)" || fail "SIGINT: rc=$rc (expected 3)"
"$OSC" resume "$work/int" -q; rc=$?
[ $rc -eq 0 ] && grep -q "resuming .* at cycle [1-4] of 5$" "$work/int/log.txt" \
  && cmp -s "$work/ref/checkpoint.bin" "$work/int/checkpoint.bin" \
  && pass "SIGINT + resume: resumed part way and equals the uninterrupted run bit for bit" \
  || fail "SIGINT + resume: rc=$rc, $(grep resuming "$work/int/log.txt")"

# --- a double SIGINT -----------------------------------------------------------------------------
# On a loaded machine the first signal's cycle boundary may come before the second signal: the
# run then stops with status 3 and the scenario proves nothing; it is tried again (3 tries).
for try in 1 2 3; do
  rm -rf "$work/int2"
  "$OSC" run "$work/run.toml" -o "$work/int2" -q & pid=$!
  wait_for_checkpoint "$work/int2" || fail "no first checkpoint within 60 s"
  kill -INT $pid; sleep 0.1
  if kill -0 $pid 2>/dev/null; then
    t0=$(date +%s.%N); kill -INT $pid; wait $pid; rc=$?; t1=$(date +%s.%N)
    break
  fi
  wait $pid; rc=$?; t0=0; t1=0
  echo "note: try $try: the run stopped at its cycle boundary (rc=$rc) before the second SIGINT; again"
done
elapsed=$("$PY" -c "print(f'{$t1 - $t0:.3f}')")
[ $rc -eq 130 ] && "$PY" -c "import sys; sys.exit(not $t1 - $t0 < 1.0)" \
  && pass "a second SIGINT exits at once (rc=130, ${elapsed} s after it)" \
  || fail "double SIGINT: rc=$rc (expected 130), exit ${elapsed} s after the second signal"
"$OSC" resume "$work/int2" -q; rc=$?
[ $rc -eq 0 ] && grep -q "resuming .* at cycle [1-4] of 5$" "$work/int2/log.txt" \
  && cmp -s "$work/ref/checkpoint.bin" "$work/int2/checkpoint.bin" \
  && pass "the checkpoint left by a double SIGINT is valid: resume equals the uninterrupted run bit for bit" \
  || fail "resume after a double SIGINT: rc=$rc, $(grep resuming "$work/int2/log.txt")"
"$PY" - "$work/ref/trajectory.gsd" "$work/int2/trajectory.gsd" <<'PYEOF' \
  && pass "the trajectory after a double SIGINT and resume equals the reference frame by frame" \
  || fail "trajectory after a double SIGINT differs"
import sys, numpy as np, gsd.hoomd
a, b = (gsd.hoomd.open(p, "rb") for p in sys.argv[1:])
assert len(a) == len(b) == 5, (len(a), len(b))
for fa, fb in zip(a, b):
    assert fa.configuration.step == fb.configuration.step
    assert np.array_equal(fa.particles.position, fb.particles.position)
PYEOF

e2e_finish
