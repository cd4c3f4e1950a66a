#!/usr/bin/env python3
"""Side-by-side speed of two oscillon binaries: bench/compare.py OLD NEW [CASE ...].

Runs OLD and NEW alternately, case by case, for several rounds (the order within a round flips
each round, so neither binary always runs first), prints every measurement as it comes and, per
case, the medians and the ratio of the medians NEW/OLD. Only the standard library; any python3.

Cases (default: elastic-10k elastic-100k layer-quasi2d layer-3d layer-paper):
  * the cases every version's `oscillon bench` knows (elastic-10k, elastic-100k, layer-quasi2d,
    layer-3d): `BIN bench CASE --json --seconds S`, collisions/s and peak RSS from its JSON;
  * layer-paper (181,390 grains, 200 x 200 sigma, Gamma = 3, f* = 0.27: paper Fig. 3), which older
    binaries' bench does not know: both binaries run `BIN run` for --paper-cycles whole cycles
    from the same prepared, fluidised state (system.initial_state = the state NEW's
    `bench layer-paper` prepares once and caches in --cache-dir, default NEW's folder), with
    every optional output off; collisions/s = the collisions of the log's "finished" line / the
    run's wall_s (status.json). That wall time includes reading the state, the first
    synchronisation and writing results.h5 and the final checkpoint (a second or two against
    ~a minute per cycle), the same work for both binaries: it pulls the ratio slightly towards 1.
    The two runs must give the same collisions if the event sequence is unchanged: printed.

Wall-clock rates on a shared host drift between minutes: read the ratio of medians of one call,
and note the load (printed per round).
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

BENCH_CASES = ["elastic-10k", "elastic-100k", "layer-quasi2d", "layer-3d"]
PAPER = "layer-paper"
PAPER_N = 181390


def load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


class ChildFailed(Exception):
    pass


def run_child(cmd, fatal=True):
    """Runs cmd; returns (stdout, peak RSS in bytes of that child alone)."""
    with tempfile.TemporaryFile() as out:
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
        err = p.stderr.read().decode(errors="replace")
        p.stderr.close()
        if p.returncode != 0:
            if not fatal:
                raise ChildFailed(err)
            sys.exit(f"compare: {' '.join(cmd)} failed ({p.returncode}):\n{err}")
        out.seek(0)
        return out.read().decode(), usage.ru_maxrss * 1024


def format1_copy(state):
    """The prepared state as a checkpoint of format 1 (magic OSCCKPT1, no CRC-32), for binaries
    older than format 2 (which added the trailing CRC-32 and nothing else): written once beside it."""
    with open(state, "rb") as f:
        data = f.read()
    if data[:8] != b"OSCCKPT2":
        return state
    old = state + ".format1"
    if not os.path.exists(old) or os.path.getmtime(old) < os.path.getmtime(state):
        with open(old + ".tmp", "wb") as f:
            f.write(b"OSCCKPT1" + data[8:-4])
        os.replace(old + ".tmp", old)
    return old


def bench_case(binary, case, seconds):
    text, _ = run_child([binary, "bench", case, "--json", "--seconds", str(seconds)])
    j = json.loads(text)[0]
    return j["collisions_per_second"], j.get("bytes_per_grain", float("nan")), j.get("collisions", 0)


def paper_run(binary, state, cycles, workdir):
    toml = os.path.join(workdir, "layer-paper.toml")
    with open(toml, "w") as f:
        f.write(f"""# bench/compare.py: {cycles} cycle(s) of the paper's Fig. 3 layer from a prepared state
[system]
N = {PAPER_N}
Lx = 200
Ly = 200
initial_state = "{state}"
[drive]
Gamma = 3.0
fstar = 0.27
[output]
gsd_every = 0
strobe_every = {cycles + 1}
checkpoint_every = {cycles}
[[stage]]
name = "measure"
cycles = {cycles}
""")
    out = os.path.join(workdir, "run")
    _, rss = run_child([binary, "run", toml, "-o", out, "-q", "--force"], fatal=False)
    with open(os.path.join(out, "status.json")) as f:
        wall = json.load(f)["wall_s"]
    with open(os.path.join(out, "log.txt")) as f:
        m = re.search(r"finished \d+ cycles: (\d+) grain-grain, (\d+) grain-plate, (\d+) grain-wall", f.read())
    if not m:
        sys.exit(f"compare: no 'finished' line in {out}/log.txt")
    collisions = sum(int(x) for x in m.groups())
    return collisions / wall, rss / PAPER_N, collisions


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("cases", nargs="*", default=BENCH_CASES + [PAPER])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=10.0, help="bench measuring time per case")
    ap.add_argument("--paper-cycles", type=int, default=1, help="whole cycles per layer-paper run")
    ap.add_argument("--cache-dir", default=None, help="where NEW keeps layer-paper's prepared state")
    a = ap.parse_args()
    binaries = {"OLD": os.path.abspath(a.old), "NEW": os.path.abspath(a.new)}
    for c in a.cases:
        if c not in BENCH_CASES + [PAPER]:
            sys.exit(f"compare: unknown case {c} (cases: {', '.join(BENCH_CASES + [PAPER])})")
    print(f"OLD = {binaries['OLD']}\nNEW = {binaries['NEW']}")
    print(f"{a.rounds} rounds, alternating; load averages (1, 5, 15 min) at the start: {load()}", flush=True)
    state = None
    if PAPER in a.cases:
        cache = a.cache_dir or os.path.dirname(binaries["NEW"])
        state = os.path.join(cache, "bench-cache", "layer-paper.state")
        if not os.path.exists(state):  # NEW's bench prepares it once (and measures one cycle)
            run_child([binaries["NEW"], "bench", PAPER, "--json", "--seconds", "1", "--cache-dir", cache])
        print(f"layer-paper: both binaries start from the prepared state {state} (a binary that reads "
              "only checkpoints of format 1 gets a copy in that format)", flush=True)
    states = {"OLD": state, "NEW": state}
    summary = []
    for case in a.cases:
        rates = {"OLD": [], "NEW": []}
        print(f"\n{case}")
        for r in range(a.rounds):
            order = ["OLD", "NEW"] if r % 2 == 0 else ["NEW", "OLD"]
            for who in order:
                if case == PAPER:
                    rate, bpg, coll = None, None, None
                    for attempt in (states[who], format1_copy(state)):
                        with tempfile.TemporaryDirectory(prefix="oscillon-compare-") as d:
                            try:
                                rate, bpg, coll = paper_run(binaries[who], attempt, a.paper_cycles, d)
                                states[who] = attempt
                                break
                            except ChildFailed as e:
                                # A binary older than checkpoint format 2 reads the format-1 copy.
                                if "not an oscillon checkpoint" not in str(e) or attempt != states[who]:
                                    sys.exit(f"compare: {binaries[who]} run failed:\n{e}")
                    if rate is None:
                        sys.exit(f"compare: {binaries[who]} reads neither {state} nor its format-1 copy")
                else:
                    rate, bpg, coll = bench_case(binaries[who], case, a.seconds)
                rates[who].append(rate)
                print(f"  round {r + 1} {who}: {rate:.4g} collisions/s  ({coll} collisions, "
                      f"peak RSS {bpg:.0f} B/grain, load {load()})", flush=True)
        mo, mn = statistics.median(rates["OLD"]), statistics.median(rates["NEW"])
        print(f"  median OLD {mo:.4g}, NEW {mn:.4g}: NEW/OLD = {mn / mo:.3f}", flush=True)
        summary.append((case, mo, mn))
    print("\ncase            median OLD    median NEW    NEW/OLD")
    for case, mo, mn in summary:
        print(f"{case:<15} {mo:>10.4g}  {mn:>12.4g}  {mn / mo:>8.3f}")


if __name__ == "__main__":
    main()
