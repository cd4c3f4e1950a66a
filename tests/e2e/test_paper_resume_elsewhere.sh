#!/bin/bash
# End-to-end: a run stopped part way continues on "another machine" from its packed directory.
# Reference: the resume guarantee of docs/outputs.md (a resumed run is bit-identical to an
# uninterrupted one) carried through python/paperlib/results.py's store_run_dir/unpack_run_dir,
# which the paper pipeline uses to commit a stopped run (paper/results/<run>/resume.tar.xz) and
# to continue it elsewhere. A small layer is stopped by SIGTERM, packed, its directory deleted,
# unpacked under another path and resumed with the real binary: its checkpoint and trajectory
# must equal those of the same run made without a stop.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_paper_resume_elsewhere "$@"
"$PY" -c "import numpy, h5py" 2>/dev/null || skip_test "$PY cannot import numpy, h5py (apt-get install python3-numpy python3-h5py)"

printf '[system]\nN = 800\nLx = 20\nLy = 10\n[output]\ncheckpoint_every = 5\ngsd_every = 5\n[[stage]]\ncycles = 60\n' \
  > "$work/base.toml"
"$OSC" run "$work/base.toml" -o "$work/ref" -q; rc=$?
[ $rc -eq 0 ] && pass "reference run finished" || die "reference run rc=$rc"

"$OSC" run "$work/base.toml" -o "$work/first/r" -q & pid=$!
for _ in $(seq 1 200); do [ -e "$work/first/r/checkpoint.bin" ] && break; sleep 0.05; done
kill -TERM $pid; wait $pid; rc=$?
grep -q '"stopped"' "$work/first/r/status.json" && [ $rc -eq 3 ] \
  && pass "SIGTERM stopped the run part way (rc=3)" || die "SIGTERM: rc=$rc $(cat "$work/first/r/status.json")"

"$PY" - "$SRC/python" "$work" <<'PYEOF' && pass "packed, deleted, unpacked elsewhere (checkpoint sha256 checked)" || fail "pack/unpack"
import os, shutil, sys
sys.path.insert(0, sys.argv[1])
from paperlib import results
work = sys.argv[2]
rec = results.store_run_dir(os.path.join(work, "first", "r"), os.path.join(work, "results", "r", results.RESUME_XZ))
assert 0 < rec["cycle"] < 60, rec
shutil.rmtree(os.path.join(work, "first"))
os.makedirs(os.path.join(work, "second"))
results.unpack_run_dir(os.path.join(work, "results", "r", results.RESUME_XZ), os.path.join(work, "second", "r"),
                       rec["checkpoint_sha256"])
PYEOF

"$OSC" resume "$work/second/r" -q; rc=$?
[ $rc -eq 0 ] && grep -q '"finished"' "$work/second/r/status.json" \
  && pass "resumed from the unpacked directory and finished" || fail "resume rc=$rc"
cmp -s "$work/ref/checkpoint.bin" "$work/second/r/checkpoint.bin" \
  && cmp -s "$work/ref/trajectory.gsd" "$work/second/r/trajectory.gsd" \
  && pass "checkpoint and trajectory equal the uninterrupted run bit for bit" || fail "the continued run differs"
e2e_finish
