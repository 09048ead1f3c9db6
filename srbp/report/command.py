"""``srbp report``: Table 1, predictions, confusion matrices, Figures 2 and 3, summary skeleton.

Every output has a stable name under ``--out`` (suitable for ``snakemake --report``):
``table1.md``, ``table1.csv``, ``predictions.parquet``, ``confusion.csv``,
``confusion_<dataset>_<representation>.png``, ``figure2.csv``,
``figure2_accuracy_vs_step.png``, ``figure3_pose_<name>.png``,
``figure3_sequence_<name>.png``, ``figure3_ratios.csv``, ``figure3_ratios.json``,
``timings.csv``, ``summary.md``.

``srbp figure3`` (:func:`run_figure3`) writes Figure 3 alone (it needs features and matrices,
no evaluation), so that the workflow draws it while the evaluations run; ``srbp report
--figure3-ratios`` then lists its files in the summary.
"""

from __future__ import annotations

import argparse
import glob
import json
import logging
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from srbp.errors import ConfigError
from srbp.io.atomic import write_text_atomic
from srbp.io.parquet import with_metadata, write_atomic
from srbp.io.paths import recorded, recorded_one
from srbp.report import figures, similarity, tables

log = logging.getLogger(__name__)


def _safe(name: str) -> str:
    """File-name-safe form of a representation or dataset name."""
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", str(name))


def write_csv(df: pd.DataFrame, path: str | Path) -> Path:
    """CSV without the index, atomically."""
    return write_text_atomic(df.to_csv(index=False), path)


def _pairs(items: Sequence[str] | None, what: str) -> dict[str, str]:
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ConfigError(f"{what}: expected NAME=VALUE, got {it!r}")
        k, v = it.split("=", 1)
        out[k] = v
    return out


def concat_predictions(paths: Sequence[str | Path]) -> pd.DataFrame:
    """All prediction files stacked (decision columns of absent classes are null)."""
    frames = [pq.read_table(p).to_pandas() for p in paths]
    return pd.concat(frames, ignore_index=True, sort=False) if frames else pd.DataFrame()


def write_confusions(pred: pd.DataFrame, classifier: str, representations: Sequence[str] | None,
                     out: Path) -> tuple[list[Path], pd.DataFrame]:
    """Confusion PNG per (dataset, representation) of ``classifier``, pooled over folds."""
    sub = pred[pred["classifier"] == classifier]
    if representations is not None:
        sub = sub[sub["representation"].isin(representations)]
    pngs, rows = [], []
    for (ds, rep), g in sub.groupby(["dataset", "representation"], sort=True):
        classes = similarity.class_order(pd.concat([g["true_label"], g["predicted_label"]]))
        cm = tables.confusion_matrix(g["true_label"], g["predicted_label"], classes)
        acc = 100.0 * np.trace(cm) / cm.sum()
        pngs.append(figures.plot_confusion(
            cm, classes, f"{rep} on {ds}, {classifier} (pooled over folds, {acc:.2f}%)",
            out / f"confusion_{_safe(ds)}_{_safe(rep)}.png"))
        for i, t in enumerate(classes):
            for j, p in enumerate(classes):
                rows.append({"dataset": ds, "representation": rep, "classifier": classifier,
                             "true_label": t, "predicted_label": p, "count": int(cm[i, j])})
    cols = ["dataset", "representation", "classifier", "true_label", "predicted_label", "count"]
    return pngs, pd.DataFrame(rows, columns=cols)


def sweep_points(metrics: Sequence[Mapping[str, Any]], classifier: str) -> pd.DataFrame:
    """Figure-2 points: ``dataset, representation, series, step, accuracy_pct, pooled_pct,
    fold_std_pct, fold_min_pct, fold_max_pct`` (the spread of the per-fold accuracies: their
    population standard deviation, minimum and maximum)."""
    rows = []
    for m in metrics:
        step = m.get("step", None)
        if step is None:
            step = (m.get("tags") or {}).get("step")
        if step is None:
            raise ConfigError(f"{m.get('_path')}: sweep metrics carry no step")
        block = m["classifiers"].get(classifier)
        if block is None:
            raise ConfigError(f"{m.get('_path')}: no results for classifier {classifier}")
        unordered = tables.people_of(m) == "unordered"
        folds = [100.0 * a for a in block["accuracy_per_fold"].values() if a is not None]
        rows.append({"dataset": m["dataset"], "representation": m["representation"],
                     "series": f"{m['dataset']} / "
                               f"{(m.get('tags') or {}).get('series', m['representation'])}"
                               + (", people unordered" if unordered else ""),
                     "step": float(step),
                     "accuracy_pct": 100.0 * block["accuracy_mean_of_folds"],
                     "pooled_pct": 100.0 * block["accuracy_pooled"],
                     "fold_std_pct": float(np.std(folds)) if folds else float("nan"),
                     "fold_min_pct": min(folds, default=float("nan")),
                     "fold_max_pct": max(folds, default=float("nan"))})
    return pd.DataFrame(rows).sort_values(["series", "step"]).reset_index(drop=True)


def expand_paths(spec: str) -> list[str]:
    """Comma-separated paths or glob patterns (one feature file per capture group), sorted."""
    out: list[str] = []
    for part in spec.split(","):
        hits = sorted(glob.glob(part)) if glob.has_magic(part) else [part]
        if not hits:
            raise ConfigError(f"no file matches {part!r}")
        out += hits
    return out


def _labels_of(index: pd.DataFrame, ids: Sequence[str]) -> np.ndarray:
    lab = index.set_index("sequence_id")["label"].astype(str)
    missing = [s for s in ids if s not in lab.index]
    if missing:
        raise ConfigError(f"{len(missing)} sequences not in the index, e.g. {missing[:3]}")
    return lab.loc[list(ids)].to_numpy(dtype=object)


def _figure3_one(name: str, level: str, ids: Sequence[str], D: np.ndarray,
                 labels: np.ndarray, out: Path, extra: Mapping[str, Any]) -> dict[str, Any]:
    order = similarity.order_by_class(ids, labels)
    S = similarity.similarity_from_distances(D[np.ix_(order, order)])
    r = similarity.within_between_ratio(S, labels[order])
    what = "representative pose" if level == "pose" else "whole sequence (DTW)"
    png = figures.plot_similarity(
        similarity.row_rank(S), labels[order],
        f"{name}: {what}\nwithin/between similarity = {r.ratio:.3f}",
        out / f"figure3_{level}_{_safe(name)}.png", scale_label=similarity.ROW_RANK_LABEL)
    return {"name": name, "level": level, "n": len(ids), "mean_within": r.mean_within,
            "mean_between": r.mean_between, "ratio": r.ratio,
            "median_distance": similarity.median_scale(D), "png": png.name, **extra}


def write_figure3(index: pd.DataFrame, features: Mapping[str, str], matrices: Mapping[str, str],
                  pose_choice: str, pose_columns: Mapping[str, str], out: Path,
                  unordered: Sequence[str] = ()) -> pd.DataFrame:
    """Figure 3 pose-level and sequence-level similarity matrices, and their ratios.

    Pose distances of the ``features`` entries named in ``unordered`` are minimised over the
    permutations of the people (:func:`srbp.report.similarity.unordered_pose_distances`).
    """
    from srbp.dtw.store import read_matrix

    rows = []
    for name, path in features.items():
        ids, X, cols = [], [], None
        for one in expand_paths(path):
            i, x, cols = similarity.representative_poses(one, pose_choice,
                                                         pose_columns.get(name))
            ids += i
            X.append(x)
        if len(set(ids)) != len(ids):
            raise ConfigError(f"--fig3-features {name}: a sequence is in several files")
        if name in unordered:
            D = similarity.unordered_pose_distances(np.vstack(X), cols)
        else:
            D = similarity.euclidean_distances(np.vstack(X))
        rows.append(_figure3_one(name, "pose", ids, D, _labels_of(index, ids), out,
                                 {"pose_choice": pose_choice, "n_features": len(cols),
                                  "source": recorded_one(path, [out / "x"])}))
    known = set(index["sequence_id"].astype(str))
    for name, path in matrices.items():
        ids, D = read_matrix(path)
        keep = np.array([i for i, s in enumerate(ids) if s in known], dtype=np.int64)
        ids = [ids[i] for i in keep]
        D = D[np.ix_(keep, keep)]
        rows.append(_figure3_one(name, "sequence", ids, D, _labels_of(index, ids), out,
                                 {"pose_choice": None, "n_features": None,
                                  "source": recorded_one(path, [out / "x"])}))
    df = pd.DataFrame(rows)
    if not df.empty:
        df["n_features"] = df["n_features"].astype("Int64")
    return df


def figure3_files(args: argparse.Namespace, out: Path) -> list[Path]:
    """Figure 3 from ``--index``, ``--fig3-features``, ``--fig3-matrices`` (and the pose
    options) into ``out``: its PNGs, ``figure3_ratios.csv`` and ``figure3_ratios.json``."""
    if not args.index:
        raise ConfigError("Figure 3 needs --index (the class of each sequence)")
    index = pq.read_table(args.index, columns=["sequence_id", "label"]).to_pandas()
    f3 = write_figure3(index, _pairs(args.fig3_features, "--fig3-features"),
                       _pairs(args.fig3_matrices, "--fig3-matrices"), args.pose_choice,
                       _pairs(args.pose_columns, "--pose-columns"), out,
                       unordered=args.fig3_unordered)
    written = [out / n for n in f3["png"]]
    written.append(write_csv(f3, out / "figure3_ratios.csv"))
    written.append(write_text_atomic(
        json.dumps(json.loads(f3.to_json(orient="records")), indent=2) + "\n",
        out / "figure3_ratios.json"))
    return written


def figure3_listed(ratios: str | Path) -> list[Path]:
    """The files of a Figure 3 written by ``srbp figure3``, from its ``figure3_ratios.json``
    (the PNGs it names and the two ratio tables beside it); each must exist."""
    ratios = Path(ratios)
    try:
        rows = json.loads(ratios.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(f"--figure3-ratios {ratios}: cannot read it ({exc})") from None
    if not isinstance(rows, list) or not all(isinstance(r, dict) and "png" in r for r in rows):
        raise ConfigError(f"--figure3-ratios {ratios}: not a figure3_ratios.json (a list of "
                          "rows with a png)")
    files = [ratios.parent / r["png"] for r in rows]
    files += [ratios.with_suffix(".csv"), ratios]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise ConfigError(f"--figure3-ratios {ratios}: missing {', '.join(missing)}")
    return files


def _figure3_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--index", help="dataset index Parquet (labels for Figure 3)")
    p.add_argument("--fig3-features", nargs="*", default=[], metavar="NAME=PARQUET",
                   help="per-frame feature files for pose-level Figure 3; PARQUET may be "
                        "comma-separated paths or a quoted glob (one file per group)")
    p.add_argument("--fig3-unordered", nargs="*", default=[], metavar="NAME",
                   help="--fig3-features names whose pose distances are the minimum over the "
                        "permutations of the people (people unordered)")
    p.add_argument("--fig3-matrices", nargs="*", default=[], metavar="NAME=MATRIX",
                   help="DTW matrices for sequence-level Figure 3")
    p.add_argument("--pose-choice", choices=similarity.POSE_CHOICES, default="middle",
                   help="representative pose per sequence (default: temporal middle frame)")
    p.add_argument("--pose-columns", nargs="*", default=[], metavar="NAME=REGEX",
                   help="feature columns (regex) used for a pose set; default all")


def register_figure3(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``figure3`` subcommand (Figure 3 alone; it needs no evaluation)."""
    from srbp.cliutil import subcommand
    from srbp.report import figure3_command

    p = subcommand(subparsers, "figure3",
                   "Figure 3: similarity matrices of poses and sequences, with ratios",
                   figure3_command.__doc__)
    _figure3_arguments(p)
    p.add_argument("--out", required=True, help="output folder")


def run_figure3(args: argparse.Namespace) -> int:
    """Execute ``srbp figure3``."""
    if not (args.fig3_features or args.fig3_matrices):
        raise ConfigError("give --fig3-features and/or --fig3-matrices")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = figure3_files(args, out)
    log.info("figure3: %d files under %s", len(written), out)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``report`` subcommand."""
    from srbp.cliutil import subcommand

    p = subcommand(subparsers, "report", "Table 1, figures and summary from evaluations",
                   __doc__)
    p.add_argument("--metrics", nargs="*", default=[], help="metrics JSONs of evaluate")
    p.add_argument("--not-evaluated", nargs="*", default=[], metavar="DATASET=WHY",
                   help="datasets the study did not evaluate, and why (one line each in the "
                        "summary and Table 1)")
    p.add_argument("--predictions", nargs="*", default=[], help="predictions Parquets")
    p.add_argument("--sweep-metrics", nargs="*", default=[],
                   help="metrics JSONs of the step sweep (each carries its step)")
    p.add_argument("--param-sweep-metrics", nargs="*", default=[],
                   help="metrics JSONs of the C and window sweeps (<evaluation>.C<c>, .w<w>)")
    p.add_argument("--classifier", default="svm_linear",
                   help="classifier of Table 1, the confusions and Figure 2")
    p.add_argument("--row-map", nargs="*", default=[], metavar="REPR=ROW",
                   help="representation -> paper row (JD | 'SRBP only' | 'JD and SRBP'); "
                        "added to the defaults jd, srbp_paper, jd+srbp_paper")
    p.add_argument("--set-map", nargs="*", default=[], metavar="DATASET=SET",
                   help="dataset -> paper set ('Set 1' | 'Set 2'); added to the defaults "
                        "sbu=Set 1, sbu_noisy=Set 2")
    p.add_argument("--confusion-all", action="store_true",
                   help="confusion matrices for every representation, not only the paper rows")
    _figure3_arguments(p)
    p.add_argument("--figure3-ratios", nargs="*", default=[], metavar="JSON",
                   help="figure3_ratios.json of a Figure 3 written by srbp figure3: its files "
                        "are listed in the summary")
    p.add_argument("--queries", nargs="*", default=[], metavar="PARQUET",
                   help="answers of srbp query for the inbox (results/queries/<inbox>/<library>"
                        ".parquet): a summary section lists them")
    p.add_argument("--benchmarks", help="folder of Snakemake benchmark TSVs (column s)")
    p.add_argument("--notes", help="markdown file (on the gap to the paper) pasted into the "
                   "Notes section of summary.md when a dataset of the run is one of the paper's")
    p.add_argument("--out", required=True, help="output folder")


def run(args: argparse.Namespace) -> int:
    """Execute ``srbp report``."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    row_map = {**tables.DEFAULT_ROW_MAP, **_pairs(args.row_map, "--row-map")}
    set_map = {**tables.DEFAULT_SET_MAP, **_pairs(args.set_map, "--set-map")}
    bad = sorted(set(row_map.values()) - set(tables.PAPER_TABLE1))
    if bad:
        raise ConfigError(f"--row-map: unknown paper rows {bad}; use {list(tables.PAPER_TABLE1)}")
    written: list[Path] = []
    not_evaluated = _pairs(args.not_evaluated, "--not-evaluated")

    metrics = tables.load_metrics(args.metrics)
    t1 = tables.table1_frame(metrics, row_map, set_map)
    pred = concat_predictions(args.predictions) if args.predictions else None
    release = tables.release_differences(metrics, pred, set_map)
    for note in release:
        log.warning("%s", note)
    written.append(write_csv(t1, out / "table1.csv"))
    written.append(write_text_atomic(tables.table1_markdown(t1, args.classifier, release,
                                                            not_evaluated),
                                     out / "table1.md"))

    if pred is not None:
        sources = recorded(args.predictions, [out / "predictions.parquet"])
        table = with_metadata(pa.Table.from_pandas(pred, preserve_index=False),
                              {"kind": "predictions", "sources": sources})
        written.append(write_atomic(table, out / "predictions.parquet"))
        present = set(pred["representation"])
        # the paper rows, and their people-unordered twins (`jd.unordered`) when run
        rows = [*row_map, *(r + tables.UNORDERED_SUFFIX for r in row_map)]
        reps = None if args.confusion_all else [r for r in rows if r in present] or None
        pngs, conf = write_confusions(pred, args.classifier, reps, out)
        written += pngs
        written.append(write_csv(conf, out / "confusion.csv"))

    if args.sweep_metrics:
        pts = sweep_points(tables.load_metrics(args.sweep_metrics), args.classifier)
        written.append(write_csv(pts, out / "figure2.csv"))
        written.append(figures.plot_sweep(pts, out / "figure2_accuracy_vs_step.png"))

    if args.fig3_features or args.fig3_matrices:
        written += figure3_files(args, out)
    for ratios in args.figure3_ratios:
        written += figure3_listed(ratios)

    if args.param_sweep_metrics:
        sweep = tables.param_sweep_frame(tables.load_metrics(args.param_sweep_metrics), metrics)
        written.append(write_csv(sweep, out / "sweeps.csv"))
        written.append(write_text_atomic(tables.param_sweep_markdown(sweep), out / "sweeps.md"))

    timings = None
    if args.benchmarks:
        timings = tables.stage_timings(tables.read_benchmarks(args.benchmarks))
        written.append(write_csv(timings, out / "timings.csv"))
    notes = Path(args.notes).read_text() if args.notes else None
    names = [p.name for p in written] + ["summary.md"]
    write_text_atomic(tables.summary_markdown(metrics, t1, args.classifier, timings, notes,
                                              names, release, not_evaluated, args.queries),
                      out / "summary.md")
    log.info("report: %d files under %s", len(names), out)
    return 0
