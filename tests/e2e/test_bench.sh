#!/usr/bin/env bash
# The benchmark runs every case and prints the JSON the issue specifies (not a timed test:
# the figures themselves are reported, never asserted).
set -euo pipefail
OSC=$1
out=$("$OSC" bench --quick --json --seconds 0.3)
/usr/bin/python3 - "$out" <<'PYEOF'
import json, sys
cases = json.loads(sys.argv[1])
names = [c["name"] for c in cases]
assert names == ["elastic-10k", "elastic-100k", "layer-quasi2d", "layer-3d"], names
for c in cases:
    for key in ("name", "collisions_per_second", "collisions", "wall_seconds", "peak_rss_bytes", "cpu",
                "instruction_set"):
        assert key in c, (c["name"], key)
    assert c["collisions"] > 0 and c["collisions_per_second"] > 0 and c["peak_rss_bytes"] > 0, c
assert cases[2]["collisions_per_grain_per_cycle"] > 0
assert all(c["instruction_set"] in ("avx2", "sse2") for c in cases), cases
print("bench JSON ok:", ", ".join(f'{c["name"]} {c["collisions_per_second"]:.3g}/s' for c in cases))
PYEOF
"$OSC" bench nonsense > /dev/null 2>&1 && { echo "unknown case accepted"; exit 1; }
# layer-paper (here its --quick size) starts from a state prepared once and cached: the first
# run prepares it, the second reuses it, and each says so.
cache=$(mktemp -d)
trap 'rm -rf "$cache"' EXIT
first=$("$OSC" bench --quick --json --seconds 0.3 --cache-dir "$cache" layer-paper)
second=$("$OSC" bench --quick --json --seconds 0.3 --cache-dir "$cache" layer-paper)
/usr/bin/python3 - "$first" "$second" "$cache" <<'PYEOF'
import json, os, sys
first, second = (json.loads(x)[0] for x in sys.argv[1:3])
state = os.path.join(sys.argv[3], "bench-cache", "layer-paper-quick.state")
assert os.path.exists(state), state
assert first["name"] == "layer-paper" and first["collisions"] > 0, first
assert first["prepared_state"].startswith("prepared now") and state in first["prepared_state"], first
assert second["prepared_state"] == "started from the prepared state " + state, second
print("layer-paper:", second["prepared_state"])
PYEOF
echo "1 passed, 0 failed"
