#!/usr/bin/env bash
# Robustness of run directories (issue: nothing wrong ever finishes with exit 0):
# * damaged checkpoints (a bit flip, truncation, zeros, another run's, an older format) are
#   refused by resume, which changes nothing; the intact directory then resumes bit-identically;
# * a damaged results.h5.ckpt or results.h5 never loses the intact copy (the run resumes from
#   it); both damaged: refused, both left as they are;
# * a truncated trajectory.gsd is reported (log.txt and status.json notes);
# * a second run, run --force or resume in a running directory is refused (exit 2, the PID);
#   a stale `running` status is recognised;
# * a full disk (a small tmpfs, when root may mount one; else skipped with the reason) exits
#   non-zero naming the file, and the run resumes bit-identically once space is freed.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_robustness "$@"

cat > "$work/base.toml" <<'TOML'
[system]
N = 60
Lx = 6.0
Ly = 6.0
seed = 4
[output]
checkpoint_every = 2
gsd_every = 1
[[stage]]
name = "a"
cycles = 4
[[stage]]
name = "b"
cycles = 8
TOML

same_run() {  # two run directories, equal bit for bit where it matters
  cmp -s "$1/checkpoint.bin" "$2/checkpoint.bin" && cmp -s "$1/trajectory.gsd" "$2/trajectory.gsd"
}

"$OSC" run "$work/base.toml" -o "$work/ref" -q || die "reference run failed"
# A stopped run of the same file (same configuration): SIGTERM right after its first checkpoint.
"$OSC" run "$work/base.toml" -o "$work/stopped" -q & pid=$!
for _ in $(seq 1 400); do [ -e "$work/stopped/checkpoint.bin" ] && break; sleep 0.02; done
kill -TERM $pid; wait $pid; rc=$?
[ $rc -eq 3 ] || die "could not make a stopped run (rc=$rc)"

copy() { rm -rf "$2"; cp -a "$1" "$2"; }

# --- damaged checkpoints -------------------------------------------------------------------------
refused_unchanged() {  # name, dir, expected text
  local before out rc
  before=$(sha256sum "$2"/checkpoint.bin "$2"/results.h5 "$2"/results.h5.ckpt "$2"/trajectory.gsd)
  out=$("$OSC" resume "$2" -q 2>&1); rc=$?
  if [ $rc -ne 0 ] && grep -qF -- "$3" <<<"$out" && [ "$before" = "$(sha256sum "$2"/checkpoint.bin "$2"/results.h5 "$2"/results.h5.ckpt "$2"/trajectory.gsd)" ]; then
    pass "$1: refused (rc=$rc), nothing changed"
  else
    fail "$1: rc=$rc, output: $out"
  fi
}
size=$(stat -c %s "$work/stopped/checkpoint.bin")
copy "$work/stopped" "$work/flip"
printf '\x55' | dd of="$work/flip/checkpoint.bin" bs=1 seek=$((size / 2)) conv=notrunc status=none
refused_unchanged "a bit flip in the positions" "$work/flip" "CRC-32"
copy "$work/stopped" "$work/trunc"; truncate -s $((size - 100)) "$work/trunc/checkpoint.bin"
refused_unchanged "a truncated checkpoint" "$work/trunc" "damaged or truncated"
copy "$work/stopped" "$work/zeros"; dd if=/dev/zero of="$work/zeros/checkpoint.bin" bs=1 seek=200 count=500 conv=notrunc status=none
refused_unchanged "zeros over a checkpoint" "$work/zeros" "CRC-32"
copy "$work/stopped" "$work/old"; printf '1' | dd of="$work/old/checkpoint.bin" bs=1 seek=7 conv=notrunc status=none
refused_unchanged "an older checkpoint format" "$work/old" "format 1"
"$OSC" run "$work/base.toml" -o "$work/other" -q --set system.seed=9 --set stage.2.cycles=1 || die "other run failed"
copy "$work/stopped" "$work/foreign"; cp "$work/other/checkpoint.bin" "$work/foreign/checkpoint.bin"
refused_unchanged "another run's checkpoint" "$work/foreign" "different configuration"

# --- results.h5 and its copy ------------------------------------------------------------------
copy "$work/stopped" "$work/badcopy"; truncate -s 5000 "$work/badcopy/results.h5.ckpt"
out=$("$OSC" resume "$work/badcopy" -q 2>&1); rc=$?
[ $rc -eq 0 ] && grep -q "results.h5.ckpt is damaged" <<<"$out" && same_run "$work/badcopy" "$work/ref" \
  && pass "a truncated results.h5.ckpt: resumed from results.h5, reported, same run" || fail "damaged copy: rc=$rc $out"
copy "$work/stopped" "$work/badresults"; truncate -s 5000 "$work/badresults/results.h5"
"$OSC" resume "$work/badresults" -q; rc=$?
[ $rc -eq 0 ] && same_run "$work/badresults" "$work/ref" && /usr/bin/python3 -c "import h5py,sys; h5py.File(sys.argv[1])" "$work/badresults/results.h5" \
  && pass "a truncated results.h5: rebuilt from results.h5.ckpt" || fail "damaged results.h5: rc=$rc"
copy "$work/stopped" "$work/bothbad"; truncate -s 5000 "$work/bothbad/results.h5.ckpt" "$work/bothbad/results.h5"
refused_unchanged "both results files damaged" "$work/bothbad" "both files are left as they are"

# --- a truncated trajectory -------------------------------------------------------------------
copy "$work/stopped" "$work/gsd"; truncate -s $(( $(stat -c %s "$work/gsd/trajectory.gsd") / 2 )) "$work/gsd/trajectory.gsd"
out=$("$OSC" resume "$work/gsd" -q 2>&1); rc=$?
# Either the frames it lost are reported (stderr, log.txt, status.json) and the run goes on, or,
# when the file cannot be appended to, resume refuses naming it: never a silent gap.
if [ $rc -eq 0 ]; then
  grep -q "are lost" "$work/gsd/log.txt" && grep -q "are lost" "$work/gsd/status.json" && grep -q "are lost" <<<"$out" \
    && pass "a truncated trajectory.gsd is reported in stderr, log.txt and status.json" || fail "truncated GSD not reported: $out"
else
  grep -q "trajectory.gsd" <<<"$out" && pass "a truncated trajectory.gsd is refused naming it (rc=$rc)" \
    || fail "truncated GSD: rc=$rc $out"
fi

# --- one process per directory --------------------------------------------------------------------
"$OSC" run "$work/base.toml" -o "$work/busy" -q --set stage.2.cycles=100000 & pid=$!
for _ in $(seq 1 400); do [ -e "$work/busy/status.json" ] && break; sleep 0.02; done
for args in "run $work/base.toml -o $work/busy -q --force" "resume $work/busy -q" "run $work/base.toml -o $work/busy -q"; do
  out=$(HDF5_USE_FILE_LOCKING=FALSE "$OSC" $args 2>&1); rc=$?
  [ $rc -eq 2 ] && { grep -q "PID $pid" <<<"$out" || grep -q "already holds a run" <<<"$out"; } \
    && pass "refused in a running directory: ${args%% *}${args##* -q} (rc=2)" || fail "$args: rc=$rc $out"
done
kill -0 $pid 2>/dev/null && pass "the running process is untouched" || fail "the first run died"
kill -KILL $pid; wait $pid 2>/dev/null
grep -q '"running"' "$work/busy/status.json" || fail "status after kill -9 should be a stale running"
timeout 5 "$OSC" resume "$work/busy" -q & rpid=$!
sleep 2; kill -TERM $rpid 2>/dev/null; wait $rpid
grep -q "no process holds" "$work/busy/log.txt" && pass "a stale running status is recognised on resume" || fail "stale running not recognised"

# --- a full disk ------------------------------------------------------------------------------------
# 5/4 of the finished run's size: room for results.h5, its copy and the first checkpoint, not for
# the second copy's temporary file (results.h5.ckpt.tmp), so the write fails after a checkpoint.
mkdir -p "$work/full"
need=$(du -sk "$work/ref" | cut -f1)
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: disk-full check needs root to mount a small tmpfs"
elif ! mount -t tmpfs -o size=$((need * 5 / 4))k tmpfs "$work/full" 2>/dev/null; then
  echo "SKIP: disk-full check: cannot mount a tmpfs here (no CAP_SYS_ADMIN?)"
else
  out=$("$OSC" run "$work/base.toml" -o "$work/full/run" -q 2>&1); rc=$?
  [ $rc -ne 0 ] && grep -q "No space left" <<<"$out" && grep -qE "$work/full/run/[A-Za-z0-9_.]+" <<<"$out" \
    && pass "a full disk: exit $rc naming the file: $(grep -oE "$work/full/run/[A-Za-z0-9_.]+" <<<"$out" | head -1)" \
    || fail "full disk: rc=$rc $out"
  grep -q '"failed"' "$work/full/run/status.json" 2>/dev/null && pass "status.json says failed" || echo "NOTE: status.json could not be written on the full disk"
  mount -o remount,size=$((need * 4))k "$work/full"
  "$OSC" resume "$work/full/run" -q; rc=$?
  [ $rc -eq 0 ] && same_run "$work/full/run" "$work/ref" && pass "resumed bit-identically once space was freed" \
    || fail "resume after the full disk: rc=$rc"
  umount "$work/full"
fi
e2e_finish
