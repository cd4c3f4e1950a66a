#!/usr/bin/env bash
# `oscillon movie DIR` (python/movie.py, ffmpeg): movie.mp4 holds one frame per f/2-strobed
# frame of results.h5 (a run strobed every cycle: every second cycle), at the size and frame
# rate written, so its duration is frames / fps; a quasi-2D box also gets movie_side.mp4 with one
# frame per trajectory.gsd frame. A directory that is not a run, or has no strobed frames, is
# refused (exit status 2) with a message. Checked with ffprobe (Debian's ffmpeg package).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_movie "$@"
command -v ffmpeg > /dev/null && command -v ffprobe > /dev/null || { echo "SKIP: ffmpeg/ffprobe missing"; exit 77; }

# probe FILE -> "width height frames duration"
probe() {
  ffprobe -v error -count_frames -select_streams v:0 \
    -show_entries stream=width,height,nb_read_frames,duration -of default=noprint_wrappers=1 "$1" |
    awk -F= '{v[$1]=$2} END {print v["width"], v["height"], v["nb_read_frames"], v["duration"]}'
}

# A quasi-2D layer, 13 cycles strobed every cycle (frames at cycles 0..12: 7 of them 2 cycles
# apart), particle frames every 4 cycles (cycles 0, 4, 8, 12: 4 frames).
run="$work/run"
out=$("$OSC" run -o "$run" -q --set system.N=1200 --set system.Lx=30 --set stage.1.cycles=13 \
  --set output.strobe_every=1 --set output.gsd_every=4 2>&1) || die "run failed: $out"
frames=$("$PY" -c 'import h5py,sys; print(len(h5py.File(sys.argv[1])["strobe/cycle"]))' "$run/results.h5")
[ "$frames" = 13 ] || fail "results.h5 holds $frames strobed frames (expected 13)"

log=$("$OSC" movie "$run" --fps 5 2>&1); rc=$?
[ $rc -eq 0 ] && pass "oscillon movie ran" || die "oscillon movie failed (rc=$rc): $log"
grep -q "movie.mp4 (top view): frame 7/7" <<<"$log" && pass "a progress line counts the frames" \
  || fail "progress line: $log"
grep -q "wrote $run/movie.mp4 (7 frames" <<<"$log" && pass "it says where the movie is" || fail "output: $log"

read -r w h n d <<<"$(probe "$run/movie.mp4")"
[ "$n" = 7 ] && pass "movie.mp4: 7 frames, one per f/2-strobed frame" || fail "movie.mp4 frames: $n (expected 7)"
# python/movie.py's sizes: 8 in wide at 100 dpi for a box with Ly/Lx >= 0.3, 8 (Ly/Lx) + 1.6 in high.
[ "$w" = 800 ] && [ "$h" = 426 ] && pass "movie.mp4: 800 x 426" || fail "movie.mp4 size ${w}x$h (expected 800x426)"
awk -v d="$d" 'BEGIN {exit !(d > 1.39 && d < 1.41)}' && pass "movie.mp4: 1.4 s = 7 frames at 5 frames/s" \
  || fail "movie.mp4 duration $d (expected 1.4)"

read -r w h n d <<<"$(probe "$run/movie_side.mp4")"
[ "$n" = 4 ] && pass "movie_side.mp4: 4 frames, one per trajectory frame" || fail "movie_side.mp4 frames: $n"
[ "$w" = 1280 ] && [ $((h % 2)) -eq 0 ] && [ "$h" -le 720 ] && pass "movie_side.mp4: 1280 x $h (even, at most 720)" \
  || fail "movie_side.mp4 size ${w}x$h"
awk -v d="$d" 'BEGIN {exit !(d > 0.79 && d < 0.81)}' && pass "movie_side.mp4: 0.8 s" \
  || fail "movie_side.mp4 duration $d (expected 0.8)"
ls "$run"/*.tmp.mp4 > /dev/null 2>&1 && fail "a temporary file was left" || pass "no temporary file left"

# --no-side and -o.
"$OSC" movie "$run" --no-side -o "$work/elsewhere" > /dev/null 2>&1 && [ -s "$work/elsewhere/movie.mp4" ] \
  && [ ! -e "$work/elsewhere/movie_side.mp4" ] && pass "--no-side, -o DIR" || fail "--no-side / -o"

# Refusals: not a run directory; a run directory without strobed frames.
msg=$("$OSC" movie "$work/nothing" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q "is not a run directory" <<<"$msg" && pass "a missing directory is refused (exit 2)" \
  || fail "missing directory: rc=$rc $msg"
mkdir -p "$work/empty" && cp "$run/config.toml" "$work/empty/"
msg=$("$OSC" movie "$work/empty" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q "has no strobed frames yet" <<<"$msg" && pass "a run without results.h5 is refused (exit 2)" \
  || fail "no results.h5: rc=$rc $msg"
"$PY" -c 'import h5py,sys; h5py.File(sys.argv[1], "w").close()' "$work/empty/results.h5"
msg=$("$OSC" movie "$work/empty" 2>&1); rc=$?
[ $rc -eq 2 ] && grep -q "has no strobed frames yet" <<<"$msg" && pass "a run without strobed frames is refused (exit 2)" \
  || fail "no frames: rc=$rc $msg"
e2e_finish
