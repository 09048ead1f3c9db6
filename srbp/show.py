"""``srbp show``: look at a sequence, the skeletons of all its people over time.

    srbp show sbu/s01s02/06/001                      # -> show_sbu_s01s02_06_001.png
    srbp show synthetic/p01p02/08/001 --results results/default --out punch.gif --mesh
    srbp show cmu/18_19/handshake/001 --view side

The sequence is found by its id (``<dataset>/<group>/<class folder>/<sequence folder>``) in
``<results>/frames/<dataset>/<group>.parquet`` (or in ``--frames FILE``). A ``.png`` output is
a strip of ``--poses`` key poses (evenly spaced frames, first and last included), a ``.gif``
output an animation of every ``--every``-th frame at the capture's frame rate. Each person has
its own colour; ``--mesh`` also draws the SRBP mesh edges that join different people (the
inter-person edges of the frame's Delaunay mesh of feature points, ``--step`` apart, the
relations SRBP sums). The axes are in metres, the vertical axis up; ``--view auto`` (the
default) looks perpendicular to the line joining the two people (partners side by side),
``front`` / ``side`` / ``top`` or ``AZIMUTH,ELEVATION`` in degrees set the camera. Drawn with
matplotlib only (Agg backend, Pillow for the GIF), at a fixed size: ``--poses`` x 320 by 380
pixels for a strip, 520 x 520 for an animation (:mod:`srbp.sequence_drawing`).
"""

from __future__ import annotations

import argparse

from srbp.cliutil import subcommand
from srbp.errors import ConfigError
from srbp.layout import DEFAULT_RESULTS


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``show`` subcommand to an ``argparse`` subparsers object."""
    p = subcommand(subparsers, "show", "draw a sequence's skeletons (key poses PNG or GIF)",
                   __doc__)
    p.add_argument("sequence_id", help="e.g. sbu/s01s02/06/001 (see the index's sequence_id)")
    p.add_argument("--results", default=DEFAULT_RESULTS,
                   help=f"results folder (default {DEFAULT_RESULTS})")
    p.add_argument("--frames", help="frames Parquet file holding the sequence (instead)")
    p.add_argument("--out", help="output .png (key poses) or .gif (animation); default "
                   "show_<id>.png")
    p.add_argument("--poses", type=int, default=6, help="key poses of a PNG strip (6)")
    p.add_argument("--every", type=int, default=1, help="GIF: draw every n-th frame (1)")
    p.add_argument("--mesh", action="store_true",
                   help="also draw the SRBP mesh edges between people")
    p.add_argument("--view", default="auto",
                   help="camera: auto (perpendicular to the line joining the people), front, "
                   "side, top, or AZIMUTH,ELEVATION in degrees (default auto)")
    p.add_argument("--step", type=float, default=0.09,
                   help="feature-point spacing of the mesh, metres (0.09)")
    return p


def run(args: argparse.Namespace) -> int:
    """Execute ``srbp show``; prints the written file."""
    if args.poses < 1 or args.every < 1:
        raise ConfigError("--poses and --every must be >= 1")
    from srbp.sequence_drawing import show  # pyarrow, matplotlib

    out = show(args.sequence_id, args.out, args.results, args.frames, n_poses=args.poses,
               every=args.every, mesh=args.mesh, step=args.step, view=args.view)
    print(out)
    return 0

