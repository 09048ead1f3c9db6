"""``srbp query --retarget``: a capture's bone lengths set to the library's mean skeleton.

Bodies of another dataset differ in size and proportions from the library's (CMU bodies mapped
to kinect15 have shorter hands than SBU's), and joint-distance features (JD) are not
scale-free. Retargeting keeps every bone's direction and each person's root (the topology's
``root``, e.g. the midpoint of the hips) where they are, frame by frame, and sets every bone
to the library's mean length: from each tree root of the topology's bones (a joint that is no
bone's child) outwards, ``child' = parent' + L_b (child - parent) / |child - parent|``, then
the person translated so that its root is at the recorded root again. The library's mean
bone lengths (:func:`library_bone_lengths`, metres) are the mean over every frame and person
of the model's training sequences, read from the library's frames files; a bone of zero or
undefined length in a capture frame keeps NaN there (the features then treat the frame as the
DTW stage treats missing frames).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from srbp.frames import Capture, read_captures
from srbp.query.plot import _frames_file
from srbp.topology import Topology


def bone_lengths(positions: np.ndarray, topology: Topology) -> np.ndarray:
    """``(T, P, n_bones)`` float64 bone lengths (metres) of positions ``(T, P, J, 3)``."""
    pos = np.asarray(positions, dtype=np.float64)
    return np.linalg.norm(pos[..., topology.child_index, :] - pos[..., topology.parent_index, :],
                          axis=-1)


def mean_bone_lengths(captures: Iterable[Capture], topology: Topology) -> np.ndarray:
    """``(n_bones,)`` mean of each bone's finite lengths over every frame and person."""
    total = np.zeros(topology.n_bones)
    count = np.zeros(topology.n_bones)
    for cap in captures:
        L = bone_lengths(cap.positions, topology).reshape(-1, topology.n_bones)
        ok = np.isfinite(L)
        total += np.where(ok, L, 0.0).sum(axis=0)
        count += ok.sum(axis=0)
    with np.errstate(invalid="ignore"):
        return total / count


def library_bone_lengths(results: Path, dataset: str, index: Mapping[str, Mapping[str, Any]],
                         ids: Iterable[str], topology: Topology) -> np.ndarray:
    """The library's mean bone lengths over the sequences ``ids`` (the model's training
    sequences), read from the frames files ``index`` records for them."""
    want = set(ids)
    files = sorted({str(index[s]["frames_file"]) for s in want if s in index})
    caps = (c for f in files for c in read_captures(_frames_file(results, dataset, f), topology)
            if c.sequence_id in want)
    return mean_bone_lengths(caps, topology)


def _bone_order(topology: Topology) -> list[int]:
    """Bone indices ordered so that each bone's parent joint is placed before it."""
    children = set(topology.child_index.tolist())
    placed = {j for j in range(topology.n_joints) if j not in children}
    order: list[int] = []
    todo = list(range(topology.n_bones))
    while todo:
        ready = [b for b in todo if int(topology.parent_index[b]) in placed]
        if not ready:  # a cycle: the topology loader does not forbid one; leave those bones
            break
        for b in ready:
            order.append(b)
            placed.add(int(topology.child_index[b]))
            todo.remove(b)
    return order


def retarget_positions(positions: np.ndarray, topology: Topology, lengths: np.ndarray
                       ) -> np.ndarray:
    """Positions ``(T, P, J, 3)`` with every bone set to ``lengths`` (n_bones,), directions
    and each person's root kept (see the module docstring); float64."""
    pos = np.asarray(positions, dtype=np.float64)
    out = pos.copy()
    for b in _bone_order(topology):
        p, c = int(topology.parent_index[b]), int(topology.child_index[b])
        v = pos[..., c, :] - pos[..., p, :]
        n = np.linalg.norm(v, axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(n > 0, v / n, np.nan)
        out[..., c, :] = out[..., p, :] + lengths[b] * unit
    root = topology.root_index
    shift = pos[..., root, :].mean(axis=-2) - out[..., root, :].mean(axis=-2)
    return out + shift[..., None, :]


def retarget(capture: Capture, topology: Topology, lengths: np.ndarray) -> Capture:
    """``capture`` with its bones set to ``lengths`` (a new :class:`Capture`; a repair note
    says so)."""
    pos = retarget_positions(capture.positions, topology, lengths)
    return replace(capture, positions=pos,
                   repairs=[*capture.repairs, "bone lengths retargeted to the library's mean"])
