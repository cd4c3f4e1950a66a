"""The phase-diagram maps behind python/maps.py (`make maps`, `make maps-quick`): the Gamma - f*
maps of examples/phase-diagram.toml (frictional) and examples/phase-diagram-frictionless.toml,
run point by point, resumably across sessions and machines, with the paper pipeline's machinery
(python/paperlib/pipeline.py: skip rules, --budget/--fill, packed partial runs), and drawn from
the committed per-point digests alone (docs/phase-diagrams.md).

    maps      the maps of each mode, their points (MapPoint: a paperlib Run), the cost model
    pipeline  MapPipeline: a point is `oscillon sweep MAP -o DIR --point I`; its digest
    figures   digests -> the phase diagrams (symbols, thumbnails, boundaries), lambda/H against
              f* with the published dispersion relation, the tables
    cli       the command line (python/maps.py)

Dependencies run one way: paperlib <- maps <- pipeline, figures <- cli.
"""
import os
import sys

sys.dont_write_bytecode = True  # keep python/ free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # python/
