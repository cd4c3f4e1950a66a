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
    for key in ("name", "collisions_per_second", "collisions", "wall_seconds", "peak_rss_bytes"):
        assert key in c, (c["name"], key)
    assert c["collisions"] > 0 and c["collisions_per_second"] > 0 and c["peak_rss_bytes"] > 0, c
assert cases[2]["collisions_per_grain_per_cycle"] > 0
print("bench JSON ok:", ", ".join(f'{c["name"]} {c["collisions_per_second"]:.3g}/s' for c in cases))
PYEOF
"$OSC" bench nonsense > /dev/null 2>&1 && { echo "unknown case accepted"; exit 1; }
echo "1 passed, 0 failed"
