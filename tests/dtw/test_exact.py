"""Exactness of srbp.dtw against dtaidistance, tslearn and hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dtaidistance import dtw_ndim
from tslearn.metrics import dtw as tslearn_dtw

from srbp.dtw import DTWStats, cross_distances, distance_matrix
from srbp.dtw.kernel import cancellation_kappa, dtw_direct, dtw_pairs_block
from srbp.dtw.matrix import pack
from srbp.errors import DTWInputError
from tests.dtw.conftest import walks, white

RTOL = 1e-9


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative difference (absolute where the reference is 0)."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


def dtai_matrix(seqs: list[np.ndarray], window: int | None) -> np.ndarray:
    return dtw_ndim.distance_matrix_fast(seqs, window=window or 0, parallel=False)


def upper(M: np.ndarray) -> np.ndarray:
    return M[np.triu_indices(len(M), 1)]


# ----------------------------------------------------------------------------- hand-checked
def test_hand_checked_1d() -> None:
    # a = 0,1,2 ; b = 0,2: costs [[0,4],[1,1],[4,0]]; best path (0,0),(1,0),(2,1): 0+1+0 = 1
    a = np.array([[0.0], [1.0], [2.0]])
    b = np.array([[0.0], [2.0]])
    assert distance_matrix([a, b])[0, 1] == pytest.approx(1.0, rel=1e-15)
    assert cross_distances([a], [b])[0, 0] == pytest.approx(1.0, rel=1e-15)


def test_hand_checked_2d_single_frame() -> None:
    # every frame of a is matched to b's only frame: sqrt(0 + 25) = 5
    a = np.array([[0.0, 0.0], [3.0, 4.0]])
    b = np.array([[0.0, 0.0]])
    assert cross_distances([a], [b])[0, 0] == pytest.approx(5.0, rel=1e-15)


def test_hand_checked_window() -> None:
    # a = 0,1,2,3 ; b = 1,2,3,4. Free warping: 1 + 0 + 0 + 0 + 1 -> sqrt(2).
    # window=1 (diagonal only): 4 x 1 -> 2.  window=2 (|i-j| <= 1): sqrt(2) again.
    a = np.arange(4.0)[:, None]
    b = a + 1.0
    assert distance_matrix([a, b])[0, 1] == pytest.approx(math.sqrt(2), rel=1e-15)
    assert distance_matrix([a, b], window=1)[0, 1] == pytest.approx(2.0, rel=1e-15)
    assert distance_matrix([a, b], window=2)[0, 1] == pytest.approx(math.sqrt(2), rel=1e-15)


def test_window_widens_with_length_difference() -> None:
    # lengths 2 and 5 with window=1: the band is widened by 3 on the long side, so the
    # distance is finite and equals the unconstrained one here
    a = np.array([[0.0], [4.0]])
    b = np.array([[0.0], [1.0], [2.0], [3.0], [4.0]])
    d1 = distance_matrix([a, b], window=1)[0, 1]
    assert np.isfinite(d1)
    assert d1 == pytest.approx(dtw_ndim.distance(a, b, window=1), rel=1e-12)


# ----------------------------------------------------------------------------- references
CASES = [
    # (d, length range, window)
    (1, (12, 12), None),
    (1, (5, 30), None),
    (1, (5, 30), 3),
    (3, (10, 10), 1),
    (3, (4, 40), 2),
    (36, (10, 46), None),
    (36, (10, 46), 5),
    (300, (10, 46), None),
    (300, (8, 30), 4),
]


@pytest.mark.parametrize(("d", "lengths", "window"), CASES)
def test_matches_dtaidistance_random(d: int, lengths: tuple[int, int], window: int | None) -> None:
    rng = np.random.default_rng(d * 1000 + lengths[1] + (window or 0))
    seqs = white(rng, 18, d, *lengths)
    M = distance_matrix(seqs, window=window, n_jobs=2)
    assert rel_err(upper(M), upper(dtai_matrix(seqs, window))) < RTOL


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
@pytest.mark.parametrize(("d", "lengths", "window"), CASES[::2])
def test_matches_tslearn_random(d: int, lengths: tuple[int, int], window: int | None) -> None:
    rng = np.random.default_rng(7 + d + (window or 0))
    seqs = white(rng, 8, d, *lengths)
    M = distance_matrix(seqs, window=window)
    kw = {} if window is None else {"global_constraint": "sakoe_chiba"}
    if window is not None:
        kw["sakoe_chiba_radius"] = window - 1
    for i in range(len(seqs)):
        for j in range(i + 1, len(seqs)):
            ref = tslearn_dtw(seqs[i], seqs[j], **kw)
            assert rel_err(M[i, j], ref) < RTOL, (i, j)


@pytest.mark.parametrize("window", [None, 1, 3])
def test_cross_distances_match(window: int | None) -> None:
    rng = np.random.default_rng(11)
    q = walks(rng, 7, 40, 5, 35)
    r = walks(rng, 9, 40, 5, 35)
    C = cross_distances(q, r, window=window, n_jobs=2)
    assert C.shape == (7, 9)
    ref = np.array([[dtw_ndim.distance(a, b, window=window) for b in r] for a in q])
    assert rel_err(C, ref) < RTOL


def test_direct_kernel_matches_dtaidistance() -> None:
    rng = np.random.default_rng(3)
    a, b = white(rng, 2, 5, 3, 25)
    for w in (0, 1, 2, 7):
        ref = dtw_ndim.distance(a, b, window=w or None)
        assert rel_err(dtw_direct(a, b, w), ref) < 1e-12


# ----------------------------------------------------------------------------- properties
def test_symmetric_zero_diagonal_and_thread_independent() -> None:
    rng = np.random.default_rng(5)
    seqs = walks(rng, 40, 12)
    M1 = distance_matrix(seqs, n_jobs=1)
    M2 = distance_matrix(seqs, n_jobs=2)
    assert M1.dtype == np.float64 and M1.shape == (40, 40)
    assert np.array_equal(M1, M1.T)
    assert np.all(np.diag(M1) == 0.0)
    assert np.all(upper(M1) > 0)
    assert np.array_equal(M1, M2)  # blocks are deterministic whatever the thread count


def test_cross_of_a_set_with_itself_is_the_matrix() -> None:
    rng = np.random.default_rng(6)
    seqs = walks(rng, 15, 20)
    M = distance_matrix(seqs)
    C = cross_distances(seqs, seqs)
    assert np.allclose(np.diag(C), 0.0, atol=0.0)  # identical frames are recomputed exactly
    assert rel_err(upper(C), upper(M)) < RTOL


# ----------------------------------------------------------------------------- realistic data
@pytest.mark.parametrize("d", [36, 435])
def test_feature_like_walks_match_dtaidistance(d: int) -> None:
    rng = np.random.default_rng(d)
    seqs = walks(rng, 30, d)
    for window in (None, 4):
        M = distance_matrix(seqs, window=window, n_jobs=2)
        assert rel_err(upper(M), upper(dtai_matrix(seqs, window))) < RTOL


def near_duplicates(rng: np.random.Generator, d: int) -> list[np.ndarray]:
    """Walks with a large offset plus copies perturbed by 1e-7: cancellation territory."""
    seqs = walks(rng, 10, d, offset=100.0)
    return seqs + [s + 1e-7 * rng.normal(size=s.shape) for s in seqs[:5]] + [seqs[0].copy()]


def test_near_duplicates_are_exact() -> None:
    rng = np.random.default_rng(42)
    seqs = near_duplicates(rng, 435)
    stats = DTWStats()
    M = distance_matrix(seqs, stats=stats, n_jobs=2)
    ref = dtai_matrix(seqs, None)
    assert stats.exact_cells > 0  # the exact path was taken for the near-identical frames
    assert stats.exact_cells < 0.05 * stats.cells  # ... and only for those
    iu = np.triu_indices(len(seqs), 1)
    nz = ref[iu] > 0
    assert rel_err(M[iu][nz], ref[iu][nz]) < RTOL
    assert M[0, len(seqs) - 1] == 0.0  # an exact copy has distance exactly 0


def test_near_duplicates_break_the_naive_product() -> None:
    """Without the exact path the BLAS-derived costs miss the 1e-9 tolerance on this data,
    so the previous test does exercise the cancellation guard."""
    rng = np.random.default_rng(42)
    seqs = near_duplicates(rng, 435)[:15]
    p = pack(seqs)
    mu = p.frames.mean(axis=0)
    c = p.frames - mu
    norms = np.einsum("ij,ij->i", c, c)
    gram = c @ c.T
    pq, pr = np.triu_indices(p.n, 1)
    pq, pr = pq.astype(np.int64), pr.astype(np.int64)
    out = {}
    for kappa in (-np.inf, cancellation_kappa(p.dim)):
        res = np.empty(len(pq))
        dtw_pairs_block(
            gram, 0, 0, norms, norms, p.frames, p.frames, p.offsets, p.offsets, pq, pr, 0,
            kappa, res,
        )  # fmt: skip
        out[kappa] = res
    ref = upper(dtai_matrix(seqs, None))
    naive, guarded = out[-np.inf], out[cancellation_kappa(p.dim)]
    assert rel_err(guarded, ref) < RTOL
    assert rel_err(naive, ref) > RTOL


# ----------------------------------------------------------------------------- bad input
def test_nan_names_the_sequence() -> None:
    seqs = [np.zeros((3, 2)), np.zeros((4, 2)), np.zeros((5, 2))]
    seqs[2][1, 0] = np.nan
    with pytest.raises(ValueError, match="sequence 2 contains NaN"):
        distance_matrix(seqs)
    with pytest.raises(ValueError, match="reference 2 contains NaN"):
        cross_distances(seqs[:1], seqs)


@pytest.mark.parametrize(
    ("seqs", "match"),
    [
        ([np.zeros((3, 2)), np.zeros((3, 3))], "sequence 1: dimension 3 != 2"),
        ([np.zeros((3, 2)), np.zeros((0, 2))], "sequence 1: expected a non-empty"),
        ([np.zeros((3, 2)), np.full((2, 2), np.inf)], "sequence 1 contains infinite"),
    ],
)
def test_bad_sequences(seqs: list[np.ndarray], match: str) -> None:
    with pytest.raises(DTWInputError, match=match):
        distance_matrix(seqs)


@pytest.mark.parametrize("window", [0, -1, 2.5])
def test_bad_window(window: float) -> None:
    with pytest.raises(ValueError, match="window"):
        distance_matrix([np.zeros((3, 1)), np.ones((3, 1))], window=window)


def test_one_dimensional_input_and_empty_set() -> None:
    a, b = np.arange(5.0), np.arange(5.0)[::-1].copy()
    assert distance_matrix([a, b])[0, 1] == pytest.approx(dtw_ndim.distance(a[:, None], b[:, None]))
    assert distance_matrix([]).shape == (0, 0)
