#!/usr/bin/env bash
# End-to-end test of `oscillon sweep` under MPI: a sweep of 4 tiny runs under `mpirun -n 2`
# gives the same results as the same sweep run locally (summary.csv without wall_s, and every
# point's checkpoint.bin bit for bit), both ranks run points, and a second mpirun redoes nothing.
#   bash tests/e2e/test_sweep_mpi.sh <oscillon binary> <source dir>
# Exits 77 (ctest: skipped; under CI=true a failure) when mpirun is not installed or the binary
# was built without MPI.
# As root OpenMPI's mpirun needs --allow-run-as-root; --oversubscribe lets 2 ranks run on a
# machine with fewer cores. Both are given here, by the test, not asked of the user.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_sweep_mpi "$@"
command -v mpirun > /dev/null 2>&1 || skip_test "mpirun not found (apt-get install openmpi-bin)"
if "$OSC" --version | grep -q "no MPI"; then skip_test "$OSC was built without MPI (install libopenmpi-dev, rebuild)"; fi
MPIRUN=(mpirun --oversubscribe)
[ "$(id -u)" -eq 0 ] && MPIRUN+=(--allow-run-as-root)

cat > "$work/sweep.toml" <<'TOML'
[base.system]
N = 200
Lx = 10
Ly = 10
seed = 7
[base.output]
checkpoint_every = 4
gsd_every = 0
[[base.stage]]
name = "warm"
cycles = 4
[[base.stage]]
name = "measure"
cycles = 16
[axes]
"drive.Gamma" = [2.5, 3.2]
"grains.mu" = [0, 0.5]
TOML

"$OSC" sweep "$work/sweep.toml" -o "$work/local" -j 2 --no-plots -q; rc=$?
[ $rc -eq 0 ] && pass "local sweep finished" || fail "local sweep rc=$rc"

timeout 300 "${MPIRUN[@]}" -n 2 "$OSC" sweep "$work/sweep.toml" -o "$work/mpi" --no-plots > "$work/mpi.out" 2>&1; rc=$?
[ $rc -eq 0 ] && pass "mpirun -n 2 sweep finished (rc=0)" || { fail "mpirun sweep rc=$rc"; cat "$work/mpi.out"; }
grep -q "2 MPI ranks" "$work/mpi.out" && grep -q "on rank 0" "$work/mpi.out" && grep -q "on rank 1" "$work/mpi.out" \
  && pass "the points were shared out across both ranks" || fail "ranks: $(cat "$work/mpi.out")"
[ "$(grep -c "done   " "$work/mpi.out")" -eq 4 ] && pass "each point ran once" || fail "done lines: $(cat "$work/mpi.out")"

same=1
for p in 0000 0001 0002 0003; do
  cmp -s "$work/local/points/$p/checkpoint.bin" "$work/mpi/points/$p/checkpoint.bin" || { same=0; echo "point $p differs"; }
done
$PY - "$work/local/summary.csv" "$work/mpi/summary.csv" <<'PYEOF' || same=0
import csv, sys
a, b = ([{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(open(p))] for p in sys.argv[1:])
assert len(a) == 4 and all(r["state"] == "finished" for r in a), a
assert a == b, (a, b)
PYEOF
[ $same -eq 1 ] && pass "MPI results equal the local ones (summary.csv, checkpoints bit for bit)" || fail "MPI results differ"

timeout 120 "${MPIRUN[@]}" -n 2 "$OSC" sweep "$work/sweep.toml" -o "$work/mpi" --no-plots > "$work/mpi2.out" 2>&1; rc=$?
[ $rc -eq 0 ] && grep -q "4 finished earlier" "$work/mpi2.out" && ! grep -q "start  " "$work/mpi2.out" \
  && pass "a second mpirun redoes nothing" || fail "second mpirun: rc=$rc $(cat "$work/mpi2.out")"

e2e_finish
