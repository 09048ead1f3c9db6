"""Does a model know when it does not know? Held-out figures of the ``unknown`` answers on SBU.

Needs the results of a workflow run with SBU (``index/sbu.parquet``, ``dtw/sbu/*``,
``models/sbu/<model>/``). For each model of the dataset (its representations, people
protocol, classifiers and thresholds as ``model.json`` records them; its DTW matrices found
under ``dtw/<dataset>/`` by their digest), and for each outer fold of the index: a model is
trained on the other folds exactly as ``srbp model`` trains one (:func:`srbp.query.model.fit`
and :func:`~srbp.query.model.build` with the fold's training indices: C and the RBF width by
inner CV, the Platt calibration by inner CV over those training folds, the library's
nearest-neighbour distances of those folds), and the held-out fold's sequences are answered
from their DTW distances to the training sequences (the matrix's entries, which ``srbp
query`` recomputes for a capture: the same numbers to a few ulp). Nothing of the held-out
fold is fitted on.

Printed and written (``benchmarks/results/calibration.json``), per model: the fraction of
held-out captures flagged outside the library (per representation, and by the model's rule:
any representation), answered ``unknown``, not confident; per classifier the accuracy, the
multi-class Brier score (mean over captures of ``sum_k (p_k - y_k)^2``; 0 is perfect, a
uniform guess over K classes scores ``1 - 1/K``), the log loss, and a reliability table (the
predicted class's probability in 10 bins: captures, mean probability, accuracy) with the
expected calibration error (the bins' count-weighted mean ``|accuracy - mean probability|``).

Run: ``python benchmarks/bench_calibration.py --results /path/to/results [--dataset sbu]
[--models selected jd ...] [--C-grid ...] [--sigma-grid ...]`` (grids default to
``config/config.yaml``'s ``evaluation``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "benchmarks" / "results" / "calibration.json"
BINS = np.linspace(0.0, 1.0, 11)


def _grids() -> tuple[list[float], list[float]]:
    from srbp.io.yamlfile import load_yaml

    ev = load_yaml(REPO / "config" / "config.yaml")["evaluation"]
    return [float(c) for c in ev["C_grid"]], [float(s) for s in ev.get("sigma_grid", [1])]


def find_matrix(results: Path, dataset: str, rep: dict[str, Any], people: Any) -> Path:
    """The DTW matrix folder of ``rep`` (its digest and window) under the model's people."""
    from srbp.dtw.store import read_manifest

    for folder in sorted((results / "dtw" / dataset).glob("*")):
        try:
            key = read_manifest(folder)["key"]
        except Exception:  # not a matrix folder
            continue
        if (key["params_digest"] == rep["matrix_digest"] and key.get("window") == rep["window"]
                and (not key.get("people")) == (people == "ordered")):
            return folder
    raise SystemExit(f"no DTW matrix of representation {rep['name']} under "
                     f"{results / 'dtw' / dataset}")


def reliability(p_pred: np.ndarray, correct: np.ndarray) -> tuple[list[dict], float]:
    """Reliability table of the predicted class's probabilities and the ECE."""
    rows, ece = [], 0.0
    idx = np.clip(np.digitize(p_pred, BINS[1:-1]), 0, len(BINS) - 2)
    for b in range(len(BINS) - 1):
        m = idx == b
        if not m.any():
            continue
        conf, acc = float(p_pred[m].mean()), float(correct[m].mean())
        rows.append({"bin": f"{BINS[b]:.1f}-{BINS[b + 1]:.1f}", "n": int(m.sum()),
                     "mean_probability": round(conf, 4), "accuracy": round(acc, 4)})
        ece += m.sum() * abs(acc - conf)
    return rows, ece / len(p_pred)


def held_out(results: Path, dataset: str, name: str, C_grid: list[float],
             sigma_grid: list[float]) -> dict[str, Any]:
    """Every held-out figure of model ``name`` (see the module docstring)."""
    import pyarrow.parquet as pq

    from srbp.evaluate.inputs import drop_excluded, excluded_sequences, read_matrix
    from srbp.evaluate.protocol import fold_splits, make_problem
    from srbp.query import model as qm
    from srbp.query.unknown import assess

    saved = qm.load(results / "models" / dataset / name)
    meta = saved.meta
    mats = [str(find_matrix(results, dataset, r, meta["people"]))
            for r in meta["representations"]]
    table = pq.read_table(results / "index" / f"{dataset}.parquet").to_pandas()
    problem = make_problem(drop_excluded(table, excluded_sequences(mats), name),
                           [read_matrix(m) for m in mats])
    codes, K = problem.label_codes(), len(problem.classes)
    clfs, primary = list(saved.fitted), meta["primary"]
    rule = {k: meta["unknown"][k] for k in ("max_nn_percentile", "min_probability")}
    probs = {c: np.full((problem.n, K), np.nan) for c in clfs}
    preds = {c: np.full(problem.n, -1) for c in clfs}
    pct = np.full((problem.n, len(mats)), np.nan)
    answers = np.full(problem.n, "", dtype=object)
    tested = []
    for sp in fold_splits(problem.folds):
        fitted = qm.fit(problem, clfs, train=sp.train, C_grid=C_grid, sigma_grid=sigma_grid)
        model = qm.build(problem, fitted, saved.representations, dataset, name,
                         people=meta["people"], primary=primary, train=sp.train, **rule)
        blocks = [D[np.ix_(sp.test, sp.train)] for D in problem.matrices]
        for c in clfs:
            dec, pred = model.decide(blocks, c)
            preds[c][sp.test] = pred
            probs[c][sp.test] = model.probabilities(dec, c)
        for j, i in enumerate(sp.test):
            _, pct[i] = model.nn_percentiles([b[j] for b in blocks])
            label = problem.classes[preds[primary][i]]
            answers[i] = assess(label, float(probs[primary][i, preds[primary][i]]), pct[i],
                                rule)["answer"]
        tested.extend(sp.test.tolist())
    t = np.array(sorted(tested))
    outside = pct[t] > rule["max_nn_percentile"]
    unknown = answers[t] == "unknown"
    ok = preds[primary][t] == codes[t]
    out: dict[str, Any] = {
        "representations": [r["name"] for r in meta["representations"]],
        "matrices": [Path(m).name for m in mats], "people": meta["people"],
        "primary": primary, "thresholds": rule, "held_out_captures": len(t),
        "outside_fraction": round(float(outside.any(axis=1).mean()), 4),
        "outside_fraction_per_representation": {
            r["name"]: round(float(outside[:, m].mean()), 4)
            for m, r in enumerate(meta["representations"])},
        "unknown_fraction": round(float(unknown.mean()), 4),
        "not_confident_fraction": round(float(np.mean([
            probs[primary][i, preds[primary][i]] < rule["min_probability"] for i in t])), 4),
        "accuracy_of_the_answered": round(float(ok[~unknown].mean()), 4) if (~unknown).any()
        else None,
        "accuracy_of_the_unknown": round(float(ok[unknown].mean()), 4) if unknown.any()
        else None,
        "classifiers": {},
    }
    onehot = np.eye(K)[codes[t]]
    for c in clfs:
        p = probs[c][t]
        p_pred = p[np.arange(len(t)), preds[c][t]]
        correct = preds[c][t] == codes[t]
        table_rows, ece = reliability(p_pred, correct)
        out["classifiers"][c] = {
            "accuracy": round(float(correct.mean()), 4),
            "brier": round(float(((p - onehot) ** 2).sum(axis=1).mean()), 4),
            "brier_uniform_guess": round(1 - 1 / K, 4),
            "log_loss": round(float(-np.log(np.clip(p[np.arange(len(t)), codes[t]], 1e-15,
                                                    1)).mean()), 4),
            "ece": round(float(ece), 4), "reliability": table_rows}
    return out


def main() -> None:
    C_default, s_default = _grids()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=REPO / "results")
    ap.add_argument("--dataset", default="sbu")
    ap.add_argument("--models", nargs="+", default=None, help="default: every model")
    ap.add_argument("--C-grid", dest="C_grid", type=float, nargs="+", default=C_default)
    ap.add_argument("--sigma-grid", dest="sigma_grid", type=float, nargs="+",
                    default=s_default)
    args = ap.parse_args()
    folder = args.results / "models" / args.dataset
    names = args.models or sorted(p.name for p in folder.glob("*") if
                                  (p / "model.json").exists())
    t0 = time.perf_counter()
    models = {}
    for name in names:
        models[name] = r = held_out(args.results, args.dataset, name, args.C_grid,
                                    args.sigma_grid)
        print(f"{args.dataset}/{name} ({' + '.join(r['representations'])}, "
              f"{r['primary']}, {r['held_out_captures']} held-out captures): outside "
              f"{r['outside_fraction']:.2%}, unknown {r['unknown_fraction']:.2%} "
              f"(accuracy of the answered {r['accuracy_of_the_answered']}, of the unknown "
              f"{r['accuracy_of_the_unknown']})")
        for c, f in r["classifiers"].items():
            print(f"  {c:<12} accuracy {f['accuracy']:.4f}  Brier {f['brier']:.4f} (uniform "
                  f"{f['brier_uniform_guess']})  log loss {f['log_loss']:.3f}  ECE "
                  f"{f['ece']:.3f}")
            print("    " + "  ".join(f"{b['bin']}: {b['n']} p={b['mean_probability']:.2f} "
                                     f"acc={b['accuracy']:.2f}" for b in f["reliability"]))
    summary = {"benchmark": "bench_calibration", "dataset": args.dataset,
               "C_grid": args.C_grid, "sigma_grid": args.sigma_grid, "models": models,
               "seconds": round(time.perf_counter() - t0, 1),
               "command": "python benchmarks/bench_calibration.py --results <results with "
                          "SBU models>"}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(summary, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
