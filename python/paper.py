#!/usr/bin/python3
"""Reproduce the figures and numbers of Moon, Swift & Swinney, Phys. Rev. E 69, 031301 (2004):
`python/paper.py full|quick [options]` (`make paper` / `make paper-quick`; --help says all). The
pipeline is the package python/paperlib/ (its __init__ lists the parts)."""
import os
import sys

sys.dont_write_bytecode = True  # keep python/ free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from paperlib.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
