"""Memory of a model job (issue 22, part 4): :func:`srbp.query.model.fit` and
:func:`~srbp.query.model.build` on every one of N = 1,200 sequences (their kernels are
(N, N)), for one matrix and for a two-matrix combination (:mod:`tests.evaluate.memory_problem`).

What the bound counts: the peak of the bytes ``tracemalloc`` traces while the problem is built
from the matrices (:func:`srbp.evaluate.protocol.make_problem`, as ``srbp model`` does) and
the model fitted and built, above what was traced before, less the model's own ``svm_linear``
array ``xtr`` (the standardised training rows, (N, M N): what the model stores and ``srbp
query`` reads; it cannot be smaller). The matrices are the inputs, built before. The bound is
two (N, N) float64 arrays; the figures: 1.04 for one matrix and for two (xtr's (N, N) Gram
matrix during the linear SVM's fit, and O(N) records), against 5.40 and 7.04 before issue
22's fix.
"""

from __future__ import annotations

import pytest

from srbp.evaluate.binary_svm import fast_path_in_use
from srbp.evaluate.protocol import make_problem
from srbp.query import model as qm
from tests.evaluate.memory_problem import (
    N_MEMORY,
    memory_index,
    memory_matrix,
    nn_units,
    peak_above,
)


@pytest.mark.parametrize("n_matrices", [1, 2])
def test_model_training_holds_at_most_two_nxn(n_matrices):
    n = N_MEMORY
    index = memory_index(n, "kfold")
    ids = list(index["sequence_id"])
    matrices = [memory_matrix(n, seed=k) for k in range(n_matrices)]
    fast_path_in_use()  # the LIBSVM check, once per process: not the job's

    def job() -> qm.Model:
        problem = make_problem(index, [(ids, D) for D in matrices])
        fitted = qm.fit(problem, ["svm_linear", "nn1", "svm_rbf_dtw"], C_grid=[1.0, 10.0],
                        sigma_grid=[0.5, 1.0])
        return qm.build(problem, fitted, [], "mem", "memory")

    peak, model = peak_above(job)
    xtr = model.fitted["svm_linear"].arrays["xtr"]
    assert xtr.shape == (n, n_matrices * n)
    assert (peak - xtr.nbytes) / nn_units(n) <= 2.0
