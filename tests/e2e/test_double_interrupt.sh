#!/usr/bin/env bash
# A second Ctrl-C (SIGINT) during a run exits at once with status 130 (128 + SIGINT) and leaves
# status.json "interrupted" (it used to leave "running"); `oscillon resume` continues from the
# last checkpoint and finishes. The last progress line reads "finished in N s"; run --help lists
# the exit statuses. Reference: src/app/commands.hpp (exit statuses), docs/outputs.md
# (status.json); src/output/progress.hpp (the progress line).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_double_interrupt "$@"

# The demo's layer (a cycle takes ~0.7 s on one core), a checkpoint every cycle.
"$OSC" run -o "$work/d" --quiet --set stage.1.cycles=6 --set output.checkpoint_every=1 --set output.gsd_every=0 &
pid=$!
for _ in $(seq 600); do  # wait for the first checkpoint (at most 60 s)
  [ -f "$work/d/checkpoint.bin" ] && break
  sleep 0.1
done
[ -f "$work/d/checkpoint.bin" ] || die "no checkpoint after 60 s"
kill -INT "$pid"
sleep 0.1  # two signals sent at once would merge into one (standard signals are not queued)
kill -INT "$pid"
wait "$pid"
rc=$?
[ "$rc" -eq 130 ] && pass "a second SIGINT exits with status 130" || fail "exit status $rc (expected 130)"
state=$("$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]))["state"])' "$work/d/status.json" 2>&1)
[ "$state" = interrupted ] && pass "status.json says interrupted" || fail "status.json state: $state"
ls "$work/d"/*.tmp > /dev/null 2>&1 && fail "a temporary file was left: $(ls "$work/d")" || pass "no temporary file left"

"$OSC" resume "$work/d" --quiet
rc=$?
state=$("$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]))["state"])' "$work/d/status.json" 2>&1)
[ "$rc" -eq 0 ] && [ "$state" = finished ] && pass "resume continues from the last checkpoint and finishes" \
  || fail "resume: exit status $rc, state $state"

# The last progress line says how the session ended (it used to end "ETA done").
"$OSC" run -o "$work/p" --force --set system.N=300 --set system.Lx=12 --set system.Ly=12 --set stage.1.cycles=3 \
  --set output.gsd_every=0 2> "$work/p.err" > /dev/null
last=$(grep "collisions/s" "$work/p.err" | tail -1)
grep -Eq "cycle 3/3 .*\| finished in [0-9]+ s$" <<<"$last" && ! grep -q "ETA done" "$work/p.err" \
  && pass "the last progress line: ...| finished in N s" || fail "last progress line: $last"

# A session of one cycle still gives its collision rate: rates count from the session's start
# (Observer::on_session_start), not from its first completed cycle (which made this "0
# collisions/s", as it did for every first cycle of a resumed slow map point).
"$OSC" run -o "$work/one" --force --set system.N=300 --set system.Lx=12 --set system.Ly=12 --set stage.1.cycles=1 \
  --set output.gsd_every=0 2> "$work/one.err" > /dev/null
last=$(grep "collisions/s" "$work/one.err" | tail -1)
grep -Eq "cycle 1/1 .*\| [1-9][0-9.e+]* collisions/s \| finished in" <<<"$last" \
  && pass "a one-cycle session reports its collision rate" || fail "one-cycle progress line: $last"

"$OSC" run --help | grep -q "130 a second Ctrl-C" && pass "run --help lists the exit statuses, 130 included" \
  || fail "run --help: $("$OSC" run --help | tail -5)"
e2e_finish
