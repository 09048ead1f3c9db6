"""Person labels and input checks shared by the feature modules."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

PERSON_IDS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"


def default_person_ids(n_persons: int) -> tuple[str, ...]:
    """The default person ids of ``n_persons`` people: ``A, B, ..., Z``, then ``AA, AB, ...``
    (spreadsheet-column style), so any number of people gets distinct, dot-free names."""
    out: list[str] = []
    for k in range(n_persons):
        name, q = "", k + 1
        while q:
            q, r = divmod(q - 1, len(PERSON_IDS))
            name = PERSON_IDS[r] + name
        out.append(name)
    return tuple(out)


def person_labels(n_persons: int, persons: Sequence[str] | None = None) -> tuple[str, ...]:
    """``persons`` checked against ``n_persons``, or :func:`default_person_ids`
    (``A, B, C, ...``).

    Feature column names are ``<person>.<joint, bone or part>`` (joined by ``~`` for a pair),
    so a person label may not contain ``.`` or ``~``.
    """
    if persons is None:
        return default_person_ids(n_persons)
    labels = tuple(str(p) for p in persons)
    bad = [p for p in labels if not p or "." in p or "~" in p]
    if bad:
        raise ValueError(f"person labels must be non-empty without '.' or '~': {bad}")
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
