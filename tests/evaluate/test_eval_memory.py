"""Memory of an evaluation job (issue 22, part 4): ``run_targets`` on N = 1,200 sequences, for
one matrix and for a two-matrix combination, under SBU's k-fold layout and NTU's train/test
layout (:mod:`tests.evaluate.memory_problem`).

What the bound counts: the peak of the bytes ``tracemalloc`` traces (numpy reports every array
buffer to it) while ``run_targets`` runs, above what was traced when it started. The matrices
the job reads are its inputs: the test builds them before and the reader hands them over
without a copy, so they are not in the peak. Everything the job allocates is: aligned
matrices, checks, medians, features, kernels, Gram matrices, decision values, the retrieval
and the written tables. The bound is two (N, N) float64 arrays. Figures at N = 1,200, in
(N, N) float64 units: k-fold 1.34 (one matrix) and 1.98 (two: the linear SVM's standardised
training rows, (0.8 N, 1.6 N), with their (0.8 N, 0.8 N) Gram matrix, 1.92 by themselves),
train/test 0.94 and 1.60; before issue 22's fix 11.66, 18.91, 3.71 and 8.27.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import srbp.evaluate.evaluation as ev
from tests.evaluate.memory_problem import (
    N_MEMORY,
    memory_index,
    memory_matrix,
    nn_units,
    peak_above,
)

GRIDS = {"kfold": ([1.0], [1.0]), "train_test": ([1.0, 10.0], [0.5, 1.0])}


def run_job(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, layout: str, n_matrices: int
            ) -> float:
    """Peak of one ``run_targets`` job above its inputs, in (N, N) float64 arrays."""
    n = N_MEMORY
    ids = [f"s{i:05d}" for i in range(n)]
    stored = {f"m{k}": memory_matrix(n, seed=k) for k in range(n_matrices)}
    for D in stored.values():
        D.flags.writeable = False
    monkeypatch.setattr(ev, "read_matrix", lambda p: (ids, stored[str(p)]))
    monkeypatch.setattr(ev, "excluded_sequences", lambda paths: {})
    monkeypatch.setattr(ev, "matrices_people", lambda paths: "ordered")
    memory_index(n, layout).to_parquet(tmp_path / "index.parquet")
    C_grid, sigma_grid = GRIDS[layout]
    options = ev.Options(index=str(tmp_path / "index.parquet"),
                         classifiers=["svm_linear", "nn1", "svm_rbf_dtw"], C=1.0,
                         C_grid=C_grid, C_select="inner_cv", sigma_grid=sigma_grid)
    target = ev.Target(name="mem", matrix=tuple(stored), fold_matrices=None,
                       out_predictions=str(tmp_path / "predictions.parquet"),
                       out_metrics=str(tmp_path / "metrics.json"))
    ev.run_targets(options, [target])  # warm: imports and the LIBSVM check are not the job's
    peak, _ = peak_above(lambda: ev.run_targets(options, [target]))
    assert (tmp_path / "metrics.json").exists()
    return peak / nn_units(n)


@pytest.mark.parametrize("n_matrices", [1, 2])
def test_train_test_job_holds_at_most_two_nxn(tmp_path, monkeypatch, n_matrices):
    assert run_job(tmp_path, monkeypatch, "train_test", n_matrices) <= 2.0


@pytest.mark.slow
@pytest.mark.parametrize("n_matrices", [1, 2])
def test_kfold_job_holds_at_most_two_nxn(tmp_path, monkeypatch, n_matrices):
    assert run_job(tmp_path, monkeypatch, "kfold", n_matrices) <= 2.0


def test_aligned_matrix_is_a_view_and_checked_by_blocks():
    from srbp.errors import ConfigError
    from srbp.evaluate.protocol import align_matrix

    n = N_MEMORY
    D = memory_matrix(n)
    ids = [f"s{i:05d}" for i in range(n)]
    peak, out = peak_above(lambda: align_matrix(ids, D, ids))
    assert np.shares_memory(out, D) and not out.flags.writeable
    assert peak < 0.5 * nn_units(n)  # the checks' (64, N) blocks: no (N, N) temporary
    n = 300
    D = memory_matrix(n)
    ids = [f"s{i:05d}" for i in range(n)]
    shuffled = ids[::-1]
    again = align_matrix(shuffled, D[::-1, ::-1], ids)
    assert np.array_equal(again, D)
    bad = D.copy()
    bad[3, 250] += 1e-6
    with pytest.raises(ConfigError, match="not symmetric"):
        align_matrix(ids, bad, ids)
    bad = D.copy()
    bad[299, 0] = np.nan
    with pytest.raises(ConfigError, match="non-finite"):
        align_matrix(ids, bad, ids)
