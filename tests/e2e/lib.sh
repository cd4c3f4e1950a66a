# Shared setup of the end-to-end tests (sourced by tests/e2e/test_*.sh, not a test itself):
#   source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
#   e2e_init test_name "$@"      # $1 = the oscillon binary, $2 = the source directory
#   ... checks calling pass / fail / die ...
#   e2e_finish
# e2e_init sets OSC, SRC, PY (Debian's python3: the first python3 on PATH cannot see Debian's
# packages), work (a temporary directory, removed at exit) and a non-interactive Matplotlib, and
# checks that the binary exists. e2e_finish reports the count of failed checks and exits 1 if
# there were any (run e2e_on_failure first, if defined, to show more). skip / skip_test: a check /
# the whole test cannot run for want of a named dependency (printed; under CI=true a failure).
set -u

e2e_init() {
  E2E_NAME=$1
  shift
  OSC=${1:?usage: $E2E_NAME.sh <oscillon binary> <source dir>}
  SRC=${2:-}
  PY=/usr/bin/python3
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  export MPLBACKEND=Agg MPLCONFIGDIR="$work/mpl" PYTHONDONTWRITEBYTECODE=1
  failures=0
  t_start=$(date +%s)
  [ -x "$OSC" ] || die "oscillon binary '$OSC' is missing or not executable"
}

pass() { echo "PASS: $1"; }
# A check that cannot run here for want of a dependency it names: printed as SKIP; under CI=true
# (CI installs everything, scripts/install-deps.sh) a failure.
skip() {
  if [ "${CI:-}" = true ]; then fail "$1 (would be skipped, but CI=true: a skip is a failure)"
  else echo "SKIP: $1"; fi
}
# The whole test cannot run here for want of a dependency it names: exit 77 (ctest: skipped),
# a failure under CI=true.
skip_test() {
  echo "SKIP: $1"
  if [ "${CI:-}" = true ]; then echo "$E2E_NAME: CI=true: a skip is a failure"; exit 1; fi
  exit 77
}
fail() { echo "FAIL: $1"; failures=$((failures + 1)); }
die() { echo "FAIL: $1"; echo "$E2E_NAME: aborted"; exit 1; }

e2e_finish() {
  echo "$E2E_NAME: $(( $(date +%s) - t_start )) s"
  if [ "$failures" -ne 0 ]; then
    echo "$E2E_NAME: $failures check(s) failed"
    if declare -F e2e_on_failure > /dev/null; then e2e_on_failure; fi
    exit 1
  fi
  echo "$E2E_NAME: all checks passed"
}
