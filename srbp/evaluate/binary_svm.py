"""One binary SVM on a precomputed kernel, fitted by LIBSVM through scikit-learn.

:func:`fit_binary` returns what the decision function needs (support indices, dual
coefficients, intercept), exactly what ``SVC(kernel="precomputed", C=C).fit(K, y)`` stores in
``support_``, ``dual_coef_[0]`` and ``intercept_[0]``.

Why not always ``SVC.fit``: the inner cross-validation fits thousands of tiny binary SVMs
(about 2,700 per evaluation job on the synthetic default, ~50 training sequences each). There
``SVC.fit`` spends about 0.5 ms per call in input validation (``check_array``,
``_validate_targets``, dataframe detection) around a LIBSVM solve of under 0.1 ms. Where the
installed scikit-learn provides it, the fit therefore calls the LIBSVM binding that
``SVC.fit`` itself calls (``sklearn.svm._libsvm.fit``), with the arguments ``SVC`` passes for a
dense precomputed kernel (its defaults, class weights of 1, no sample weights, LIBSVM's output
silenced), and applies ``SVC``'s binary sign convention; our inputs are built
by :mod:`srbp.evaluate.classifiers` (float64, C-contiguous, finite, labels 0/1), so the
validation has nothing to find. Measured (``python benchmarks/bench_evaluate.py``): 0.54 ms ->
0.07 ms per fit with 48 training sequences, and the classifiers of one evaluation of the
synthetic default's shape (inner CV over 5 C x 3 s) 8.7x faster (1.45 s -> 0.17 s), with
identical metrics.

That binding is not public API. So the fast path is checked once per process against
``SVC`` on a fixed problem (same support, coefficients and intercept); if the binding is
missing, has another signature or disagrees, every fit goes through ``SVC`` (a warning says
so) and only speed is lost. ``tests/evaluate/test_binary_svm.py`` compares the two paths on
random linear and RBF problems, and fails when the fast path is not in use, so a scikit-learn
upgrade that breaks it is noticed.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass

import numpy as np

log = logging.getLogger(__name__)

#: SVC's defaults for the arguments LIBSVM reads with a precomputed kernel
_TOL = 1e-3
_CACHE_MB = 200.0


@dataclass(frozen=True)
class BinarySVM:
    """A fitted binary SVM: ``decision(K_rows) = K_rows[:, support] @ dual_coef + intercept``.

    ``support`` (n_sv,) int indices into the training rows; ``dual_coef`` (n_sv,) float64
    (``y_i alpha_i``, |value| <= C); ``intercept`` float. Positive decision = label 1.
    """

    support: np.ndarray
    dual_coef: np.ndarray
    intercept: float

    def decision(self, K_rows: np.ndarray) -> np.ndarray:
        """(n,) decision values of kernel rows ``K_rows`` (n, n_train)."""
        return K_rows[:, self.support] @ self.dual_coef + self.intercept

    def unbounded(self, C: float) -> bool:
        """True when no dual coefficient sits at the bound ``C`` (relative tolerance 1e-6)."""
        return bool(np.abs(self.dual_coef).max() < C * (1.0 - 1e-6))


def fit_binary_sklearn(K: np.ndarray, y: np.ndarray, C: float) -> BinarySVM:
    """Fit through the public ``SVC(kernel="precomputed")``: the reference path."""
    from sklearn import config_context
    from sklearn.svm import SVC

    with config_context(skip_parameter_validation=True, assume_finite=True):
        m = SVC(kernel="precomputed", C=float(C)).fit(K, y)
    return BinarySVM(np.asarray(m.support_), np.asarray(m.dual_coef_[0], dtype=np.float64),
                     float(m.intercept_[0]))


def fit_binary_libsvm(K: np.ndarray, y: np.ndarray, C: float) -> BinarySVM:
    """Fit through LIBSVM's binding with ``SVC``'s arguments (see the module docstring).

    ``K`` (n, n) float64 C-contiguous kernel; ``y`` (n,) labels 0/1, both present.
    """
    from sklearn.svm import _libsvm

    # SVC encodes the labels as indices of np.unique (here 0.0 / 1.0), float64
    yf = np.ascontiguousarray(y, dtype=np.float64)
    _libsvm.set_verbosity_wrap(0)  # as SVC does before each fit: LIBSVM prints to stdout
    support, _, _, dual_coef, intercept, _, _, status, _ = _libsvm.fit(
        K, yf, svm_type=0, sample_weight=np.empty(0), class_weight=np.ones(2),
        kernel="precomputed", C=float(C), nu=0.0, probability=False, degree=3,
        shrinking=True, tol=_TOL, cache_size=_CACHE_MB, coef0=0.0, gamma=0.0, epsilon=0.0,
        max_iter=-1, random_seed=0)
    if status != 0:  # SVC warns likewise (max_iter is unlimited here, so never expected)
        from sklearn.exceptions import ConvergenceWarning

        warnings.warn("LIBSVM terminated early (max_iter reached)", ConvergenceWarning,
                      stacklevel=2)
    # SVC's binary convention: the decision sign is flipped so that positive means label 1
    return BinarySVM(np.asarray(support), -np.asarray(dual_coef[0], dtype=np.float64),
                     -float(intercept[0]))


def _check_fast_path() -> bool:
    """Whether :func:`fit_binary_libsvm` gives ``SVC``'s solution on a fixed problem."""
    rng = np.random.default_rng(20261212)
    X = rng.normal(size=(30, 4))
    y = (X[:, 0] + 0.5 * rng.normal(size=30) > 0).astype(np.int64)
    K = np.ascontiguousarray(X @ X.T)
    try:
        fast = fit_binary_libsvm(K, y, 0.7)
    except Exception as exc:  # any failure means: do not use it
        log.warning("LIBSVM fast path unavailable (%s: %s); fitting through sklearn SVC",
                    type(exc).__name__, exc)
        return False
    ref = fit_binary_sklearn(K, y, 0.7)
    same = (np.array_equal(fast.support, ref.support)
            and np.allclose(fast.dual_coef, ref.dual_coef, rtol=1e-12, atol=1e-12)
            and abs(fast.intercept - ref.intercept) <= 1e-12)
    if not same:
        log.warning("LIBSVM fast path disagrees with sklearn SVC on the check problem; "
                    "fitting through sklearn SVC")
    else:
        log.info("binary SVMs: fitted through LIBSVM's binding (same solution as sklearn SVC "
                 "on the check problem)")
    return same


_FAST: bool | None = None


def fast_path_in_use() -> bool:
    """True when :func:`fit_binary` uses the LIBSVM binding (checked on first call)."""
    global _FAST
    if _FAST is None:
        _FAST = _check_fast_path()
    return _FAST


def fit_binary(K: np.ndarray, y: np.ndarray, C: float) -> BinarySVM:
    """Binary SVM on precomputed kernel ``K`` (n, n) float64 and labels ``y`` (n,) in {0, 1}.

    The same solution as ``SVC(kernel="precomputed", C=C).fit(K, y)``; both labels must be
    present.
    """
    if fast_path_in_use():
        return fit_binary_libsvm(K, y, C)
    return fit_binary_sklearn(K, y, C)
