"""Relative Position features, RP (paper Eq. 1).

Per person and frame, the root's translation and its rotation about the vertical axis are
removed: the horizontal part of the vector ``facing[0] -> facing[1]`` (l_hip -> r_hip for
kinect15) is turned to +X (to the first horizontal axis if X itself is vertical). RP is then the
unit vector of every bone, child minus parent, in that normalised frame. Translation removal does
not change bone vectors; the rotation does.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from srbp.frames import as_positions, person_labels
from srbp.topology import Topology

AXES = "xyz"


def rp_columns(topology: Topology, persons: Sequence[str]) -> list[str]:
    """``A.neck-head.x, A.neck-head.y, A.neck-head.z, ...`` in (person, bone, axis) order."""
    return [f"{p}.{b}.{a}" for p in persons for b in topology.bone_names for a in AXES]


def _facing_rotation(pos: np.ndarray, topology: Topology) -> np.ndarray:
    """``(T, P, 3, 3)`` rotations about the vertical axis turning each person's facing to +X."""
    v = topology.vertical_axis
    up = np.zeros(3)
    up[v] = topology.vertical_sign
    target = np.zeros(3)
    target[0 if v != 0 else 1] = 1.0  # +X, or +Y when X is vertical
    i, j = topology.facing_index
    lateral = pos[:, :, j] - pos[:, :, i]  # (T, P, 3)
    lateral[..., v] = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        e1 = lateral / np.linalg.norm(lateral, axis=-1, keepdims=True)
    e2 = np.cross(up, e1)
    src = np.stack([e1, e2, np.broadcast_to(up, e1.shape)], axis=-1)  # columns e1, e2, up
    dst = np.stack([target, np.cross(up, target), up], axis=-1)  # (3, 3)
    return np.einsum("ij,tpkj->tpik", dst, src)  # dst @ src.T


def relative_positions(
    pos: np.ndarray, topology: Topology, persons: Sequence[str] | None = None
) -> tuple[np.ndarray, list[str]]:
    """RP features of every frame.

    Parameters
    ----------
    pos:
        ``(T, P, J, 3)`` joint positions, metres, one world frame, topology's vertical axis up.
    topology:
        the skeleton (bones, facing joints, vertical axis).
    persons:
        ``P`` person labels for the column names (default ``A, B, ...``).

    Returns
    -------
    values:
        ``(T, P * n_bones * 3)`` float64, unitless direction cosines in [-1, 1]; NaN for a
        person-frame with non-finite input, a zero-length bone or a vertical facing vector.
    columns:
        names ``"<person>.<parent>-<child>.<axis>"``, see :func:`rp_columns`.
    """
    pos = as_positions(pos, topology.n_joints)
    T, P = pos.shape[:2]
    labels = person_labels(P, persons)
    rot = _facing_rotation(pos, topology)
    bones = pos[:, :, topology.child_index] - pos[:, :, topology.parent_index]  # (T, P, B, 3)
    turned = np.einsum("tpij,tpbj->tpbi", rot, bones)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = turned / np.linalg.norm(turned, axis=-1, keepdims=True)
    return unit.reshape(T, -1), rp_columns(topology, labels)
