#!/usr/bin/env bash
# Fuzz test: >= 300 run files mutated from the key table through `oscillon check` (exit 0 or 2,
# never a signal), a sample of the accepted ones run tiny (no crash, no exit-0 run with
# non-finite output). The mutations and checks are in fuzz_run_files.py.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_fuzz_run_files "$@"
out=$("$PY" "$SRC/tests/e2e/fuzz_run_files.py" "$OSC" "$work" 2>&1); rc=$?
echo "$out"
n=$(grep -oE '^[0-9]+ mutated run files' <<<"$out" | grep -oE '^[0-9]+')
[ "${n:-0}" -ge 300 ] && pass "$n mutated run files checked (>= 300)" || fail "only ${n:-0} mutated run files"
[ $rc -eq 0 ] && pass "check exits 0 or 2 on every file; sampled runs never crash" || fail "fuzz failures (above)"
e2e_finish
