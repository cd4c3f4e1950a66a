#!/usr/bin/env bash
# Every PNG that python/plot_run.py writes is a figure (README, "Pictures"): a title, labelled
# axes, and a labelled colour bar wherever a colour scale is drawn; the raw data images of the
# binary are named *_raw.png. A run strobed every cycle (the demo's output.strobe_every = 1) gets
# f2_response.png, whose three consecutive profiles of an f/2 pattern anticorrelate; one strobed
# every second cycle gets a note instead. Each figure is audited on the matplotlib Figure just
# before it is saved.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
e2e_init test_figures "$@"
"$PY" -c 'import matplotlib, h5py' 2> /dev/null || { echo "SKIP: Debian's python3 lacks matplotlib/h5py"; exit 77; }

cat > "$work/audit.py" <<'PY'
import sys
sys.path.insert(0, sys.argv[1] + "/python")
import plot_run

problems, audited = [], []

def audit(fig, path):
    name = path.rsplit("/", 1)[-1]
    axes = [a for a in fig.axes if a.get_visible()]
    bars = [a for a in axes if getattr(a, "_colorbar", None) is not None]  # set by fig.colorbar
    plots = [a for a in axes if a not in bars]
    if not (fig._suptitle is not None and fig._suptitle.get_text()) and not any(a.get_title() for a in plots):
        problems.append(f"{name}: no title")
    if not any(a.get_xlabel() for a in plots) or not any(a.get_ylabel() for a in plots):
        problems.append(f"{name}: unlabelled axes")
    for a in plots:
        if a.images or any(getattr(c, "get_array", lambda: None)() is not None for c in a.collections):
            if not (a.get_xlabel() and a.get_ylabel()):
                problems.append(f"{name}: an image without axis labels")
            if not bars:
                problems.append(f"{name}: a colour scale without a colour bar")
    for b in bars:
        if not (b.get_ylabel() or b.get_xlabel()):
            problems.append(f"{name}: a colour bar without a label")
    if "fig5_hydro" in name and not any("T_g" in a.get_ylabel() for a in plots):
        problems.append(f"{name}: the T_g axis is unlabelled")
    audited.append(name)

original = plot_run.save
def save(fig, path, written):
    audit(fig, path)
    original(fig, path, written)
plot_run.save = save
plot_run.main([sys.argv[2]])
print("AUDITED", " ".join(audited))
for p in problems:
    print("PROBLEM", p)
PY

run="$work/every1"
"$OSC" run -o "$run" -q --set system.N=1500 --set system.Lx=40 --set stage.1.cycles=12 --set output.strobe_every=1 \
  > /dev/null 2>&1 || die "run failed"
ls "$run/images" | grep -v '_raw\.png$' | grep -q . && fail "the binary wrote a PNG not named *_raw.png: $(ls "$run/images")" \
  || pass "the binary's own images are named *_raw.png: $(ls "$run/images" | tr '\n' ' ')"
res=$("$PY" "$work/audit.py" "$SRC" "$run" 2>"$work/err") || die "plot_run failed: $(cat "$work/err")"
grep -q "^AUDITED .*f2_response.png" <<<"$res" && pass "f2_response.png made for a run strobed every cycle" \
  || fail "no f2_response.png: $res"
for f in fig2_spacetime fig3_column_density amplitude timeseries fig5_hydro_pattern; do
  grep -q "^AUDITED .*$f.png" <<<"$res" && pass "$f.png audited" || fail "$f.png not made: $res"
done
grep -q "^PROBLEM" <<<"$res" && fail "$(grep PROBLEM <<<"$res")" || pass "every figure has a title, labelled axes and colour bars"
for f in $(ls "$run/images"); do
  case "$f" in *_raw.png) ;; *) grep -q "$f" <<<"$res" || fail "$f in images/ was not audited";; esac
done

# f/2: the last profile anticorrelates with the one before and correlates with the one two before.
corr=$("$PY" - "$run/results.h5" <<'PY'
import sys, h5py, numpy as np
p = h5py.File(sys.argv[1])["strobe/profile"][()]
print(f"{np.corrcoef(p[-1], p[-2])[0, 1]:.3f} {np.corrcoef(p[-1], p[-3])[0, 1]:.3f}")
PY
)
read -r c1 c2 <<<"$corr"
awk -v a="$c1" -v b="$c2" 'BEGIN {exit !(a < 0 && b > 0)}' \
  && pass "f/2 response: consecutive cycles anticorrelate ($c1), two cycles apart correlate ($c2)" \
  || fail "profiles: correlation $c1 with the cycle before, $c2 with two before"

run2="$work/every2"
"$OSC" run -o "$run2" -q --set system.N=1500 --set system.Lx=40 --set stage.1.cycles=6 --set output.strobe_every=2 \
  > /dev/null 2>&1 || die "run failed"
res=$("$PY" "$work/audit.py" "$SRC" "$run2" 2>"$work/err") || die "plot_run failed: $(cat "$work/err")"
! grep -q "f2_response" <<<"$res" && grep -q "f2_response.png needs strobed frames every cycle" "$work/err" \
  && pass "a run strobed every second cycle: no f2_response.png, a note says why" || fail "every2: $res $(cat "$work/err")"
e2e_finish
