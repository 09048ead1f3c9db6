"""``srbp figure3``: Figure 3 alone (similarity matrices of poses and sequences, their ratios).

It needs the index, per-frame features and DTW matrices, no evaluation, so the workflow draws it
while the evaluations run. Same files as ``srbp report`` with ``--fig3-*``:
``figure3_pose_<name>.png``, ``figure3_sequence_<name>.png``, ``figure3_ratios.csv`` and
``figure3_ratios.json`` (see :mod:`srbp.report.command`).
"""

from __future__ import annotations

from srbp.report.command import register_figure3 as register
from srbp.report.command import run_figure3 as run

__all__ = ["register", "run"]
