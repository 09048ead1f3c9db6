"""A deterministic large problem and a ``tracemalloc`` peak meter for the memory tests of the
evaluation and models stages (issue 22: no job holds more than two N x N float64 arrays).

The distances are Euclidean distances between clustered points (symmetric, zero diagonal,
like a DTW matrix), so the SVMs converge quickly; the fold layouts are those of
:mod:`srbp.folds`: ``"kfold"`` (SBU: folds 1..5, every fold tested once) and ``"train_test"``
(NTU: fold 0 = the test part, folds 1..5 = the inner folds of the training part).
"""

from __future__ import annotations

import gc
import tracemalloc
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

#: sequences of the memory tests: one (N, N) float64 array is 11.5 MB, far above everything
#: of size O(N x n_classes) the stages keep
N_MEMORY = 1200
N_CLASSES = 6


def memory_index(n: int = N_MEMORY, layout: str = "kfold") -> pd.DataFrame:
    """Index of ``n`` sequences (ids sorted as the matrices' rows), ``N_CLASSES`` labels,
    groups of 8 sequences; folds by group (``layout``: ``kfold`` 1..5, ``train_test``: every
    third group in the test part 0, the rest in folds 1..5)."""
    rows = []
    for i in range(n):
        g = i // 8
        if layout == "kfold":
            fold = g % 5 + 1
        elif layout == "train_test":
            fold = 0 if g % 3 == 0 else g % 5 + 1
        else:
            raise ValueError(layout)
        rows.append({"sequence_id": f"s{i:05d}", "dataset": "mem", "label": f"c{i % N_CLASSES}",
                     "group": f"g{g:04d}", "fold": fold})
    return pd.DataFrame(rows)


def memory_matrix(n: int = N_MEMORY, seed: int = 0) -> np.ndarray:
    """(n, n) float64 symmetric distances with a zero diagonal (clustered by ``i % N_CLASSES``)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, N_CLASSES))
    X[np.arange(n), np.arange(n) % N_CLASSES] += 4.0  # class c: centre 4 e_c
    sq = (X * X).sum(axis=1)
    D = sq[:, None] + sq[None, :]
    D -= 2.0 * (X @ X.T)
    np.maximum(D, 0.0, out=D)
    np.sqrt(D, out=D)
    D = np.triu(D, 1)
    D += D.T
    return D


def nn_units(n: int) -> float:
    """Bytes of one (n, n) float64 array."""
    return float(n) * n * 8


def peak_above(fn: Callable[[], Any]) -> tuple[int, Any]:
    """``(peak bytes traced during fn() above what was traced before it, fn's result)``."""
    gc.collect()
    started = not tracemalloc.is_tracing()
    if started:
        tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        out = fn()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        if started:
            tracemalloc.stop()
    return peak - base, out
