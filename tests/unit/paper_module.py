"""python/paperlib (python/paper.py's pipeline) for the Python unit tests
(tests/unit/test_paper_*.py): `from paper_module import pipeline, digest, ...`. Without Debian's
python3 (numpy, h5py, matplotlib) the test is skipped: exit status 77, ctest's SKIP_RETURN_CODE."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(ROOT, "python"))
try:
    import h5py  # noqa: F401
    import numpy  # noqa: F401
    from paperlib import analysis, cli, common, digest, pipeline, report, results, runs  # noqa: F401
except ImportError as exc:  # not Debian's python3: nothing to test with
    print(f"skipped: {exc}")
    sys.exit(77)
