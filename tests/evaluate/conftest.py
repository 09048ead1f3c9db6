"""Small clustered problems for the evaluation tests (Euclidean stand-in for DTW)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from srbp.evaluate.protocol import Problem, make_problem

CLASSES = ("a", "b", "c")


def clustered(
    n_groups: int = 10,
    per_class: int = 2,
    spread: float = 1.0,
    dim: int = 4,
    seed: int = 0,
    n_folds: int = 5,
) -> tuple[pd.DataFrame, np.ndarray]:
    """Index (group g -> fold g % n_folds + 1) and a Euclidean distance matrix (N, N)."""
    rng = np.random.default_rng(seed)
    rows, X = [], []
    for g in range(n_groups):
        for ci, c in enumerate(CLASSES):
            for r in range(per_class):
                rows.append({"sequence_id": f"g{g:02d}_{c}_{r}", "dataset": "toy", "label": c,
                             "group": f"g{g:02d}", "fold": g % n_folds + 1})
                X.append(rng.normal(size=dim) + spread * ci)
    X = np.asarray(X)
    D = np.sqrt(((X[:, None, :] - X[None, :, :]) ** 2).sum(-1))
    return pd.DataFrame(rows), D


def as_problem(index: pd.DataFrame, *matrices: np.ndarray) -> Problem:
    ids = list(index["sequence_id"])
    return make_problem(index, [(ids, D) for D in matrices])


@pytest.fixture
def make_clustered():
    """The :func:`clustered` generator."""
    return clustered


@pytest.fixture
def make_problem_from():
    """The :func:`as_problem` helper."""
    return as_problem


@pytest.fixture
def toy() -> Problem:
    """30 groups x 3 classes x 2, overlapping clusters (accuracy well below 1)."""
    index, D = clustered(n_groups=10, spread=1.0)
    index.loc[0, "fold"] = None
    return as_problem(index, D)
