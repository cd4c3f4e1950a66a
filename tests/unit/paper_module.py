"""python/paperlib (python/paper.py's pipeline) for the Python unit tests
(tests/unit/test_paper_*.py): `from paper_module import pipeline, digest, ...`.

Without Debian's third-party packages (numpy, h5py) the test is skipped: it prints which one is
missing and exits 77 (ctest's SKIP_RETURN_CODE); under CI=true (CI installs everything) that is a
failure (exit 1). An ImportError inside our own code (paperlib) is never a skip: it fails with its
traceback."""
import importlib
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(ROOT, "python"))
for _dependency in ("numpy", "h5py"):
    try:
        importlib.import_module(_dependency)
    except ImportError as exc:  # not Debian's python3: nothing to test with
        print(f"SKIP: {sys.executable} cannot import {_dependency} ({exc}); "
              f"apt-get install python3-{_dependency}")
        if os.environ.get("CI") == "true":
            print("CI=true: a skip is a failure")
            sys.exit(1)
        sys.exit(77)
from paperlib import analysis, cli, common, digest, pipeline, report, results, runs  # noqa: E402,F401
