"""The LIBSVM fast path of binary_svm against scikit-learn's public SVC."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from sklearn.svm import SVC

from srbp.evaluate import binary_svm
from srbp.evaluate.binary_svm import (
    fast_path_in_use,
    fit_binary,
    fit_binary_libsvm,
    fit_binary_sklearn,
)


def _problems():
    """Linear Gram and RBF kernels of random two-class data, separable and overlapping."""
    rng = np.random.default_rng(7)
    for trial in range(12):
        n = int(rng.integers(12, 70))
        X = rng.normal(size=(n, 5))
        shift = 3.0 if trial % 2 else 0.3  # separable-ish, then heavily overlapping
        y = (rng.random(n) < 0.3).astype(np.int64)
        y[:2] = [0, 1]
        X[y == 1] += shift
        gram = np.ascontiguousarray(X @ X.T)
        sq = ((X[:, None, :] - X[None, :, :]) ** 2).sum(-1)
        rbf = np.ascontiguousarray(np.exp(-sq / np.median(sq)))
        for K in (gram, rbf):
            for C in (0.01, 1.0, 100.0):
                yield K, y, C, rng.normal(size=(9, n))


def test_the_installed_scikit_learn_takes_the_fast_path():
    # fails when a scikit-learn upgrade changes the private binding: fits then still give
    # SVC's solution (through SVC), but the evaluation jobs lose their speed
    assert fast_path_in_use()


@pytest.mark.parametrize("path", [fit_binary_libsvm, fit_binary])
def test_fast_path_gives_svc_solution_and_decisions(path):
    for K, y, C, rows in _problems():
        ref = SVC(kernel="precomputed", C=C).fit(K, y)
        got = path(K, y, C)
        np.testing.assert_array_equal(got.support, ref.support_)
        np.testing.assert_allclose(got.dual_coef, ref.dual_coef_[0], rtol=1e-12, atol=1e-12)
        assert got.intercept == pytest.approx(ref.intercept_[0], rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(got.decision(K), ref.decision_function(K),
                                   rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(got.decision(rows), ref.decision_function(rows),
                                   rtol=1e-10, atol=1e-10)
        assert np.abs(got.dual_coef).max() <= C * (1 + 1e-12)


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_fast_path_prints_nothing():
    # LIBSVM prints its progress to C stdout unless silenced (SVC silences it before each fit);
    # C-level output is only flushed at exit, so this runs in its own process
    code = ("import numpy as np\n"
            "from srbp.evaluate.binary_svm import fit_binary_libsvm\n"
            "X = np.random.default_rng(0).normal(size=(20, 3))\n"
            "y = (X[:, 0] > 0).astype(np.int64)\n"
            "fit_binary_libsvm(np.ascontiguousarray(X @ X.T), y, 1.0)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert res.stdout == ""


def test_reference_path_is_svc():
    K, y, C, rows = next(_problems())
    ref = SVC(kernel="precomputed", C=C).fit(K, y)
    got = fit_binary_sklearn(K, y, C)
    np.testing.assert_allclose(got.decision(rows), ref.decision_function(rows), rtol=1e-12)


def test_a_broken_binding_falls_back_to_svc(monkeypatch, caplog):
    def broken(*args, **kwargs):
        raise TypeError("fit() got an unexpected keyword argument 'nu'")

    monkeypatch.setattr(binary_svm, "fit_binary_libsvm", broken)
    monkeypatch.setattr(binary_svm, "_FAST", None)
    assert not binary_svm.fast_path_in_use()
    assert "fitting through sklearn SVC" in caplog.text
    K, y, C, rows = next(_problems())
    ref = SVC(kernel="precomputed", C=C).fit(K, y)
    np.testing.assert_allclose(binary_svm.fit_binary(K, y, C).decision(rows),
                               ref.decision_function(rows), rtol=1e-12)


def test_a_disagreeing_binding_falls_back_to_svc(monkeypatch, caplog):
    def wrong_sign(K, y, C):
        m = fit_binary_sklearn(K, y, C)
        return binary_svm.BinarySVM(m.support, -m.dual_coef, -m.intercept)

    monkeypatch.setattr(binary_svm, "fit_binary_libsvm", wrong_sign)
    monkeypatch.setattr(binary_svm, "_FAST", None)
    assert not binary_svm.fast_path_in_use()
    assert "disagrees" in caplog.text
