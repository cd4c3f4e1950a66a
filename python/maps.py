#!/usr/bin/python3
"""The Gamma - f* phase diagrams with and without friction: `python/maps.py full|quick [options]`
(`make maps` / `make maps-quick`; --help says all; docs/phase-diagrams.md). The pipeline is the
package python/mapslib/ (on python/paperlib/'s machinery)."""
import os
import sys

sys.dont_write_bytecode = True  # keep python/ free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mapslib  # noqa: E402,F401  (python/ on the path)
from mapslib.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
