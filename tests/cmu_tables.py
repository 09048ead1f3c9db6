"""The real CMU BVH takes written out as joint tables (test helper), and their dataset configs.

:func:`write_take_tables` reads a take's two files with the package's BVH reader (kind
``bvh``: CMU units, the T-pose dropped, on the files' own 31-joint skeleton ``cmu31_mb``, no
map, no resampling) and writes one wide CSV per person with pandas: a time column ``t``
(seconds, the file frame number / 120) and ``<joint>_<axis>`` columns in centimetres.
:func:`table_options` is the ``kind: table`` entry that reads them back (and maps them to
kinect15 at 15 fps, as the BVH dataset ``config/cmu_pairs.yaml`` does).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from srbp.datasets import bvh as bvh_kind
from srbp.topology import load as load_topology

FPS = 120.0
#: the MotionBuilder-style pairs (one skeleton, cmu31_mb): group -> (label, file A, file B)
MB_TAKES = {"s20s21": ("high_five", "20_11", "21_11"), "s22s23": ("comforting", "22_07", "23_07")}


def bvh_options(root: Path, **changes) -> dict:
    """A ``kind: bvh`` entry of the MotionBuilder-style pairs (CMU units, T-pose dropped)."""
    opts = {"kind": "bvh", "root": str(root), "topology": "cmu31_mb", "units": "cmu",
            "drop_frames": [0],
            "sequences": [{"sequence": label, "group": g, "label": label, "file_A": f"{a}.bvh",
                           "file_B": f"{b}.bvh"} for g, (label, a, b) in MB_TAKES.items()]}
    opts.update(changes)
    return opts


def write_take_tables(cmu_root: Path, out: Path) -> dict[str, np.ndarray]:
    """``out/<group>/<label>/<label>-<A|B>.csv`` of every MB take; returns group -> the BVH
    reader's positions ``(T, 2, 31, 3)`` metres that were written."""
    settings = bvh_kind.BvhSettings.from_options("cmu", bvh_options(cmu_root))
    joints = load_topology("cmu31_mb").joints
    written = {}
    for group, (label, _, _) in MB_TAKES.items():
        cap = bvh_kind.read_group(settings, group)[0]
        folder = out / group / label
        folder.mkdir(parents=True, exist_ok=True)
        for p, person in enumerate(cap.persons):
            cols = {"t": cap.source_frames.astype(np.float64) / FPS}
            for j, joint in enumerate(joints):
                for a, axis in enumerate("xyz"):
                    cols[f"{joint}_{axis}"] = cap.positions[:, p, j, a].astype(np.float64) * 100
            pd.DataFrame(cols).to_csv(folder / f"{label}-{person}.csv", index=False,
                                      float_format="%.17g")
        written[group] = cap.positions
    return written


def table_options(root: Path, **changes) -> dict:
    """The ``kind: table`` entry reading :func:`write_take_tables`'s files."""
    opts = {"kind": "table", "root": str(root), "files": "{group}/{label}/{sequence}-{person}.csv",
            "persons": ["A", "B"], "coordinates": "{joint}_{axis}", "columns": {"time": "t"},
            "units": "cm", "topology": "cmu31_mb"}
    opts.update(changes)
    return opts
