"""When an answer does not know: the library's own distances and calibrated probabilities.

Two statistics a model stores at training time, from its training sequences only
(:func:`srbp.query.model.fit` and :func:`srbp.query.model.build` call these functions with
the training indices; nothing of another sequence is read):

**Nearest-neighbour distances of the library** (:func:`nn_reference`): per representation
(DTW matrix ``D_m``), for every training sequence its distance to the nearest training
sequence of *another fold* (leave one fold out: the unit the evaluation protocol holds out,
so a training sequence is placed against the rest of the library as a held-out capture is
against the library; SBU puts both person orders of a pair, ``s01s07`` and ``s07s01``, in one
fold, which leaving one capture group out would not hide), sorted ascending, ``(n_train,)``
float64 in the representation's distance units. Training sequences of a single fold fall
back to leaving the capture group out (:func:`leave_out`), a single group to leaving the
sequence itself out. A capture's nearest-neighbour distance ``d`` (its smallest
distance to a training sequence) is placed in it by :func:`percentile`: ``100 * #{values <=
d} / n_train``, so 0 for a capture closer to the library than any library sequence is to the
others and 100 for one farther than all of them.

**Calibrated probabilities** (:func:`calibrate`): per classifier and class, Platt's sigmoid
``P(class k | f_k) = 1 / (1 + exp(A_k f_k + B_k))`` of the one-vs-all decision value
``f_k``, fitted by maximum likelihood with Platt's smoothed targets (the Newton method of
Lin, Lin & Weng 2007) on out-of-fold decision values: leave-one-training-fold-out inner CV
over the training folds (:func:`srbp.evaluate.protocol.inner_splits`), each inner split
fitted with the C and width the model chose (:func:`srbp.evaluate.classifiers.prepare` /
``decide``). The K sigmoids of a capture are normalised to sum to 1
(:func:`probabilities`). A class without finite out-of-fold values to fit on keeps ``A``,
``B`` = ``None`` and gets probability 0 (the fit's ``+inf`` / ``-inf`` decision values give
1 / 0 before normalising).

**The answer** (:func:`assess`): ``unknown`` when the capture is outside the library (its
nearest-neighbour percentile above ``max_nn_percentile`` for some representation) or no class
is confident (the predicted class's probability below ``min_probability``; a model without a
calibration, trained on one fold, skips this test), else the predicted class. Both thresholds
are stored in the model (defaults :data:`MAX_NN_PERCENTILE`, :data:`MIN_PROBABILITY`, set by
``srbp model``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from srbp.errors import ConfigError
from srbp.evaluate.classifiers import decide, prepare
from srbp.evaluate.protocol import inner_splits, row_blocks
from srbp.memory import release_free_memory

#: default: a capture farther from the library than 99 % of the library's own sequences are
#: from the rest of it is outside
MAX_NN_PERCENTILE = 99.0
#: default: the predicted class must be more probable than every other class together
MIN_PROBABILITY = 0.5
UNKNOWN = "unknown"


def leave_out(problem: Any, train: np.ndarray) -> tuple[str, np.ndarray]:
    """``("fold", folds)`` when the training sequences ``train`` span 2 folds or more, else
    ``("group", groups)``: what :func:`nn_reference` leaves out (arrays over every sequence)."""
    folds = np.asarray(problem.folds)
    if len(set(folds[np.asarray(train, dtype=np.int64)].tolist())) > 1:
        return "fold", folds
    return "group", np.asarray(problem.groups)


def nn_reference(matrix: np.ndarray, train: np.ndarray, units: np.ndarray) -> np.ndarray:
    """Sorted ``(n_train,)`` nearest-neighbour distances of the training sequences ``train``
    (global indices) in ``matrix`` (N, N), each to the training sequences of another unit
    (``units`` (N,): folds or groups; a sequence alone in its unit: to every other one).

    Computed row block by row block (:func:`srbp.evaluate.protocol.row_blocks`): the
    temporaries are (block rows, n_train) blocks, never (n_train, n_train).
    """
    train = np.asarray(train, dtype=np.int64)
    if len(train) < 2:
        raise ConfigError("the library's nearest-neighbour distances need 2 training sequences")
    M = np.asarray(matrix, dtype=np.float64)
    g = np.asarray(units)[train]
    nearest = np.empty(len(train))
    for b in row_blocks(len(train)):
        D = M[np.ix_(train[b], train)]
        other = g[b, None] != g[None, :]
        alone = ~other.any(axis=1)
        other[alone] = True
        rows = np.arange(b.start, b.stop)
        other[rows - b.start, rows] = False
        np.putmask(D, ~other, np.inf)
        nearest[b] = D.min(axis=1)
    return np.sort(nearest)


def percentile(reference: np.ndarray, d: float) -> float:
    """Percentage (0-100) of ``reference`` values ``<= d`` (NaN ``d``: NaN)."""
    if not np.isfinite(d):
        return float("nan") if np.isnan(d) else 100.0
    return 100.0 * float(np.searchsorted(reference, d, side="right")) / len(reference)


def platt_fit(f: np.ndarray, y: np.ndarray, max_iter: int = 100) -> tuple[float, float]:
    """Platt's ``(A, B)`` of decision values ``f`` (n,) and binary targets ``y`` (n,) in {0, 1}:
    maximum likelihood of ``1 / (1 + exp(A f + B))`` with targets ``(N+ + 1) / (N+ + 2)`` and
    ``1 / (N- + 2)`` (Newton with backtracking, Lin, Lin & Weng 2007, Algorithm 1)."""
    f = np.asarray(f, dtype=np.float64)
    pos = np.asarray(y).astype(bool)
    n_pos, n_neg = int(pos.sum()), int((~pos).sum())
    t = np.where(pos, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))
    A, B = 0.0, float(np.log((n_neg + 1.0) / (n_pos + 1.0)))

    def objective(a: float, b: float) -> float:
        z = a * f + b
        return float(np.sum(np.where(z >= 0, t * z + np.log1p(np.exp(-z)),
                                     (t - 1.0) * z + np.log1p(np.exp(z)))))

    value = objective(A, B)
    for _ in range(max_iter):
        z = A * f + B
        p = np.where(z >= 0, np.exp(-z) / (1.0 + np.exp(-z)), 1.0 / (1.0 + np.exp(z)))
        w = p * (1.0 - p)
        h11, h22, h21 = float(np.sum(f * f * w)) + 1e-12, float(np.sum(w)) + 1e-12, float(
            np.sum(f * w))
        g1, g2 = float(np.sum(f * (t - p))), float(np.sum(t - p))
        if abs(g1) < 1e-5 and abs(g2) < 1e-5:
            break
        det = h11 * h22 - h21 * h21
        dA, dB = -(h22 * g1 - h21 * g2) / det, -(-h21 * g1 + h11 * g2) / det
        gd, step = g1 * dA + g2 * dB, 1.0
        while step >= 1e-10:
            new = objective(A + step * dA, B + step * dB)
            if new < value + 1e-4 * step * gd:
                A, B, value = A + step * dA, B + step * dB, new
                break
            step /= 2.0
        else:
            break
    return A, B


def inner_cv_decisions(name: str, problem: Any, train: np.ndarray, C: float | None,
                       sigma_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Out-of-fold decision values ``(n, K)`` and the sequences' indices ``(n,)`` of
    classifier ``name`` (at ``C`` and width multiplier ``sigma_scale``) over the
    leave-one-training-fold-out splits of ``train``."""
    codes = problem.label_codes()
    decs, rows = [], []
    for sp in inner_splits(problem.folds, train):
        prep = prepare(name, problem.matrices, sp, sigma_scale)
        dec, _ = decide(prep, codes, len(problem.classes), C)
        del prep  # this split's kernels go before the next split builds its own
        release_free_memory()
        decs.append(dec)
        rows.append(sp.test)
    return np.vstack(decs), np.concatenate(rows)


def calibrate(name: str, problem: Any, train: np.ndarray, C: float | None,
              sigma_scale: float = 1.0) -> dict[str, Any]:
    """The ``calibration`` record of classifier ``name`` fitted on ``train`` (see the module
    docstring): ``A`` / ``B`` (K lists, ``None`` where no fit), what it was fitted on.
    ``None`` values and an empty record (``{}``) when ``train`` spans fewer than 2 folds."""
    try:
        dec, rows = inner_cv_decisions(name, problem, train, C, sigma_scale)
    except ConfigError:
        return {}
    codes = problem.label_codes()[rows]
    A: list[float | None] = []
    B: list[float | None] = []
    for k in range(len(problem.classes)):
        ok = np.isfinite(dec[:, k])
        y = codes[ok] == k
        if not ok.any() or y.all() or not y.any():
            A.append(None)
            B.append(None)
            continue
        a, b = platt_fit(dec[ok, k], y)
        A.append(a)
        B.append(b)
    return {"method": "platt", "fitted_on": "leave-one-training-fold-out inner CV",
            "n_decisions": len(rows), "A": A, "B": B}


def probabilities(dec: np.ndarray, calibration: Mapping[str, Any]) -> np.ndarray | None:
    """Normalised class probabilities ``(n, K)`` of decision values ``dec`` (n, K); ``None``
    without a calibration."""
    if not calibration:
        return None
    dec = np.asarray(dec, dtype=np.float64)
    out = np.zeros(dec.shape)
    for k, (a, b) in enumerate(zip(calibration["A"], calibration["B"], strict=True)):
        if a is None:
            continue
        z = a * dec[:, k] + b
        with np.errstate(over="ignore", invalid="ignore"):
            p = np.where(z >= 0, np.exp(-z) / (1.0 + np.exp(-z)), 1.0 / (1.0 + np.exp(z)))
        out[:, k] = np.where(np.isnan(z), 0.0, p)
    total = out.sum(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, out / total, np.nan)


def check_thresholds(max_nn_percentile: float, min_probability: float) -> None:
    """Refuse thresholds outside 0-100 (percentile) and 0-1 (probability), one line."""
    if not (0.0 <= max_nn_percentile <= 100.0):
        raise ConfigError(f"--max-nn-percentile must be in 0..100, got {max_nn_percentile}")
    if not (0.0 <= min_probability <= 1.0):
        raise ConfigError(f"--min-probability must be in 0..1, got {min_probability}")


def assess(label: str, probability: float | None, nn_percentiles: Sequence[float],
           rule: Mapping[str, Any]) -> dict[str, Any]:
    """``answer`` (``label`` or :data:`UNKNOWN`), ``inside_library`` and ``why`` (the reasons
    of an unknown, empty otherwise) under the model's thresholds ``rule``."""
    inside = all(not (p > rule["max_nn_percentile"]) for p in nn_percentiles)
    why = []
    if not inside:
        why.append(f"outside the library (nearest-neighbour distance above percentile "
                   f"{rule['max_nn_percentile']:g})")
    if probability is not None and not probability >= rule["min_probability"]:
        why.append(f"not confident (probability {probability:.3f} below "
                   f"{rule['min_probability']:g})")
    return {"answer": UNKNOWN if why else label, "inside_library": inside, "why": why}
