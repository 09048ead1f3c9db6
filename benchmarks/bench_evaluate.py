"""Evaluation cost: one binary SVM fit, and a whole evaluation's classifiers, by fit path.

1. One binary SVM on a precomputed kernel (the inner-CV shape of the synthetic default,
   n = 48, and of SBU, n = 180): milliseconds per fit through the public
   ``SVC(kernel="precomputed").fit`` and through :func:`srbp.evaluate.binary_svm.fit_binary_libsvm`
   (the LIBSVM binding that ``SVC.fit`` calls), best of 3 runs of 300 fits.
2. :func:`srbp.evaluate.evaluation.evaluate` with the workflow's default options (svm_linear,
   nn1, svm_rbf_dtw; C grid 0.01..100 chosen by inner CV; sigma grid 0.5 1 2) on a seeded
   random distance problem shaped like the synthetic default (80 sequences, 8 classes,
   5 folds): seconds with each fit path, and whether the metrics are identical.

Prints the figures and writes ``benchmarks/results/evaluate.json``.
Run: ``python benchmarks/bench_evaluate.py``.  Shared machine: short runs, noisy.
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import numpy as np
import pandas as pd

from srbp.evaluate import binary_svm
from srbp.evaluate.evaluation import evaluate
from srbp.evaluate.protocol import make_problem

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def per_fit_ms(fit, K: np.ndarray, y: np.ndarray, reps: int = 300) -> float:
    """Best of 3: milliseconds per ``fit(K, y, 1.0)``."""
    best = np.inf
    for _ in range(3):
        t = time.perf_counter()
        for _ in range(reps):
            fit(K, y, 1.0)
        best = min(best, (time.perf_counter() - t) / reps * 1e3)
    return float(best)


def fit_shapes() -> list[dict]:
    rng = np.random.default_rng(0)
    out = []
    for n in (48, 180):
        X = rng.normal(size=(n, 40))
        y = (rng.random(n) < 1 / 8).astype(np.int64)
        y[:2] = [0, 1]
        K = np.ascontiguousarray(X @ X.T)
        svc = per_fit_ms(binary_svm.fit_binary_sklearn, K, y)
        fast = per_fit_ms(binary_svm.fit_binary_libsvm, K, y)
        out.append({"n_train": n, "svc_ms": round(svc, 4), "libsvm_ms": round(fast, 4),
                    "speedup": round(svc / fast, 2)})
        print(f"  n = {n:3d}: SVC.fit {svc:.3f} ms, LIBSVM binding {fast:.3f} ms "
              f"({svc / fast:.1f}x)")
    return out


def synthetic_problem(n_classes: int = 8, per_class: int = 10, n_folds: int = 5):
    """Seeded distances with class structure: |z_i - z_j| over noisy class centres."""
    rng = np.random.default_rng(1)
    labels = np.repeat([f"c{k}" for k in range(n_classes)], per_class)
    z = rng.normal(size=(n_classes, 6))[np.repeat(np.arange(n_classes), per_class)]
    z = z + 0.8 * rng.normal(size=z.shape)
    D = np.sqrt(((z[:, None] - z[None]) ** 2).sum(-1))
    n = len(labels)
    ids = [f"s{i:03d}" for i in range(n)]
    index = pd.DataFrame({"sequence_id": ids, "label": labels, "group": [f"g{i % 10}"
                          for i in range(n)], "fold": [i % 10 // 2 + 1 for i in range(n)],
                          "dataset": "bench"})
    return make_problem(index, [(ids, D)])


def evaluation_seconds() -> dict:
    problem = synthetic_problem()
    opts = dict(classifiers=["svm_linear", "nn1", "svm_rbf_dtw"],
                C_grid=[0.01, 0.1, 1, 10, 100], C_select="inner_cv", sigma_grid=[0.5, 1, 2])
    out, metrics = {}, {}
    for label, fast in (("svc", False), ("libsvm", True)):
        binary_svm._FAST = fast
        best = np.inf
        for _ in range(3):
            t = time.perf_counter()
            _, m = evaluate(problem, "bench", **opts)
            best = min(best, time.perf_counter() - t)
        out[f"{label}_s"] = round(float(best), 3)
        metrics[label] = m["classifiers"]
    binary_svm._FAST = None
    out["identical_metrics"] = metrics["svc"] == metrics["libsvm"]
    out["speedup"] = round(out["svc_s"] / out["libsvm_s"], 2)
    print(f"  evaluate (80 sequences, inner CV over 5 C x 3 s): SVC.fit {out['svc_s']:.2f} s, "
          f"LIBSVM binding {out['libsvm_s']:.2f} s ({out['speedup']:.1f}x); "
          f"identical metrics: {out['identical_metrics']}")
    return out


def main() -> None:
    print("1. one binary SVM, precomputed kernel")
    fits = fit_shapes()
    print("2. one evaluation's classifiers (in process, imports excluded)")
    ev = evaluation_seconds()
    report = {"command": "python benchmarks/bench_evaluate.py",
              "machine": {"python": platform.python_version()},
              "note": "shared 2-core machine; best of 3 short runs",
              "binary_fit": fits, "evaluation": ev}
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / "evaluate.json"
    path.write_text(json.dumps(report, indent=2) + "\n")
    print(f"-> {path}")


if __name__ == "__main__":
    main()
