"""Joint Distance features, JD (Yun et al. 2012).

Per frame, the Euclidean distances between all pairs of joints of all people, within and across
people. Joints are flattened in (person, joint) order and pairs are the upper triangle of that
list, row-major: ``(A.j0, A.j1), (A.j0, A.j2), ..., (A.j0, B.jlast), (A.j1, A.j2), ...`` —
``C(P * J, 2)`` values (435 for two people of 15 joints).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from srbp.frames import as_positions, person_labels
from srbp.topology import Topology


def jd_pairs(n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the upper triangle (``k = 1``) of ``n_points`` points."""
    return np.triu_indices(n_points, k=1)


def jd_columns(topology: Topology, persons: Sequence[str]) -> list[str]:
    """``A.head~A.neck, A.head~A.torso, ...`` in :func:`jd_pairs` order."""
    flat = [f"{p}.{j}" for p in persons for j in topology.joints]
    rows, cols = jd_pairs(len(flat))
    return [f"{flat[a]}~{flat[b]}" for a, b in zip(rows, cols, strict=True)]


def joint_distances(
    pos: np.ndarray, topology: Topology, persons: Sequence[str] | None = None
) -> tuple[np.ndarray, list[str]]:
    """JD features of every frame: the distance between every two joints of all people.

    Takes what every feature function of :mod:`srbp.features` takes: ``pos``, the ``(T, P, J,
    3)`` joint positions in metres; ``topology``, the skeleton (only its joint names are used
    here); ``persons``, ``P`` person labels for the column names (default ``A, B, ...``).

    Returns ``values``, ``(T, C(P * J, 2))`` float64 distances in metres (NaN where an end is
    not finite), and ``columns``, their names ``"<person>.<joint>~<person>.<joint>"``
    (:func:`jd_columns`).
    """
    pos = as_positions(pos, topology.n_joints)
    T, P, J, _ = pos.shape
    labels = person_labels(P, persons)
    flat = pos.reshape(T, P * J, 3)
    rows, cols = jd_pairs(P * J)
    diff = flat[:, rows] - flat[:, cols]
    values = np.sqrt(np.einsum("tki,tki->tk", diff, diff))
    return values, jd_columns(topology, labels)
