"""Person labels and input checks shared by the feature modules."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

PERSON_IDS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"


def person_labels(n_persons: int, persons: Sequence[str] | None = None) -> tuple[str, ...]:
    """``persons`` checked against ``n_persons``, or the default ``A, B, C, ...``."""
    if persons is None:
        if n_persons > len(PERSON_IDS):
            raise ValueError(f"{n_persons} people: name them with persons=")
        return tuple(PERSON_IDS[:n_persons])
    labels = tuple(str(p) for p in persons)
    if len(labels) != n_persons:
        raise ValueError(f"{len(labels)} person labels for {n_persons} people")
    if len(set(labels)) != len(labels):
        raise ValueError(f"person labels must be unique: {labels}")
    return labels


def as_positions(pos: np.ndarray, n_joints: int) -> np.ndarray:
    """``pos`` as a float64 ``(T, P, J, 3)`` array with ``J == n_joints``, else ``ValueError``."""
    arr = np.asarray(pos, dtype=np.float64)
    if arr.ndim != 4 or arr.shape[-1] != 3:
        raise ValueError(f"positions must be (T, P, J, 3), not {arr.shape}")
    if arr.shape[2] != n_joints:
        raise ValueError(f"positions have {arr.shape[2]} joints, the topology {n_joints}")
    return arr
