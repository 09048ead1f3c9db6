"""The files of ``srbp report``, from the evaluations' metrics and predictions.

Every output has a stable name in the output folder: ``table1.md``, ``table1.csv``
(:mod:`srbp.report.tables`), ``predictions.parquet`` (every prediction file stacked),
``confusion.csv`` and ``confusion_<dataset>_<representation>.png`` (pooled over folds),
``figure2.csv`` and ``figure2_accuracy_vs_step.png`` (the step sweep), ``sweeps.csv`` and
``sweeps.md`` (the C and window sweeps), Figure 3's files (:mod:`srbp.report.figure3`),
``timings.csv`` (Snakemake benchmarks of every job but the report's own) and ``summary.md``,
which lists them all.
"""

from __future__ import annotations

import logging
import shutil
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from srbp.errors import ConfigError
from srbp.evaluate.metrics import read_metrics
from srbp.ingest import sequence_metadata
from srbp.io.atomic import write_text_atomic
from srbp.io.parquet import with_metadata, write_atomic
from srbp.io.paths import recorded
from srbp.quarantine import index_quarantined
from srbp.report import figures, similarity, tables
from srbp.report.figure3 import Figure3Inputs, figure3_files, figure3_listed, safe_name, write_csv

log = logging.getLogger(__name__)


def concat_predictions(paths: Sequence[str | Path]) -> pd.DataFrame:
    """All prediction files stacked (decision columns of absent classes are null)."""
    frames = [pq.read_table(p).to_pandas() for p in paths]
    return pd.concat(frames, ignore_index=True, sort=False) if frames else pd.DataFrame()


def with_sequence_metadata(pred: pd.DataFrame, indexes: Sequence[str]) -> pd.DataFrame:
    """``pred`` with the indexes' per-sequence metadata columns (a manifest's other columns,
    :func:`srbp.ingest.sequence_metadata`) joined by ``sequence_id``; as it is when none."""
    meta = sequence_metadata(list(indexes))
    if meta is None or pred.empty:
        return pred
    extra = meta.to_pandas().drop_duplicates("sequence_id")
    extra = extra[[c for c in extra.columns if c == "sequence_id" or c not in pred.columns]]
    return pred.merge(extra, on="sequence_id", how="left", sort=False)


def write_confusions(pred: pd.DataFrame, classifier: str, representations: Sequence[str] | None,
                     out: Path) -> tuple[list[Path], pd.DataFrame]:
    """Confusion PNG per (dataset, representation) of ``classifier``, pooled over folds, and
    the counts (``dataset, representation, classifier, true_label, predicted_label, count``)."""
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
            out / f"confusion_{safe_name(ds)}_{safe_name(rep)}.png"))
        for i, t in enumerate(classes):
            for j, p in enumerate(classes):
                rows.append({"dataset": ds, "representation": rep, "classifier": classifier,
                             "true_label": t, "predicted_label": p, "count": int(cm[i, j])})
    cols = ["dataset", "representation", "classifier", "true_label", "predicted_label", "count"]
    return pngs, pd.DataFrame(rows, columns=cols)


def sweep_points(metrics: Sequence[Mapping[str, Any]], classifier: str) -> pd.DataFrame:
    """Figure-2 points: ``dataset, representation, series, step, accuracy_pct, pooled_pct,
    fold_std_pct, fold_min_pct, fold_max_pct`` (the spread of the per-fold accuracies: their
    population standard deviation, minimum and maximum).

    The step (metres) is the metrics' ``step``, else the tag ``step`` (``--tag step=...``).
    """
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


@dataclass(frozen=True)
class ReportInputs:
    """What ``srbp report`` reads.

    ``metrics``: metrics files of the evaluations and selections (Table 1, the summary);
    ``predictions``: their prediction files; ``sweep_metrics``: the step sweep's (Figure 2);
    ``param_sweep_metrics``: the C and window sweeps'; ``classifier``: that of Table 1, the
    confusions and Figure 2; ``row_map`` / ``set_map``: representation -> paper row and
    dataset -> paper set (over :data:`~srbp.report.tables.DEFAULT_ROW_MAP` /
    :data:`~srbp.report.tables.DEFAULT_SET_MAP`); ``confusion_all``: confusions of every
    representation; ``confusion_rows``: the evaluations whose confusions are drawn (with
    their people-unordered twins; default the paper rows of ``row_map``); ``not_evaluated``:
    dataset -> why; ``figure3``: Figure 3 drawn here; ``figure3_ratios``: Figure 3s drawn by
    ``srbp figure3``; ``queries``: inbox answers files; ``benchmarks``: folder of Snakemake
    benchmark TSVs; ``notes``: markdown file for the summary's Notes section.
    """

    metrics: Sequence[str] = ()
    predictions: Sequence[str] = ()
    sweep_metrics: Sequence[str] = ()
    param_sweep_metrics: Sequence[str] = ()
    classifier: str = "svm_linear"
    row_map: Mapping[str, str] = field(default_factory=dict)
    set_map: Mapping[str, str] = field(default_factory=dict)
    confusion_all: bool = False
    confusion_rows: Sequence[str] = ()
    not_evaluated: Mapping[str, str] = field(default_factory=dict)
    figure3: Figure3Inputs = field(default_factory=lambda: Figure3Inputs(None))
    figure3_ratios: Sequence[str] = ()
    queries: Sequence[str] = ()
    #: every dataset's index (the groups they list as quarantined: :mod:`srbp.quarantine`)
    indexes: Sequence[str] = ()
    benchmarks: str | None = None
    notes: str | None = None


def build_report(r: ReportInputs, out: Path) -> list[str]:
    """Write every file of the report into folder ``out`` (created); the names written, the
    summary last."""
    out.mkdir(parents=True, exist_ok=True)
    row_map = {**tables.DEFAULT_ROW_MAP, **r.row_map}
    set_map = {**tables.DEFAULT_SET_MAP, **r.set_map}
    bad = sorted(set(row_map.values()) - set(tables.PAPER_TABLE1))
    if bad:
        raise ConfigError(f"--row-map: unknown paper rows {bad}; use {list(tables.PAPER_TABLE1)}")
    metrics = read_metrics(r.metrics)
    # Table 1's metrics_file: relative to the results folder (srbp.io.paths)
    for m, rel in zip(metrics, recorded(r.metrics, [out / "table1.csv"]), strict=True):
        m["_recorded"] = rel
    t1 = tables.table1_frame(metrics, row_map, set_map)
    pred = concat_predictions(r.predictions) if r.predictions else None
    if pred is not None:
        pred = with_sequence_metadata(pred, r.indexes)
    release = tables.release_differences(metrics, pred, set_map)
    for note in release:
        log.warning("%s", note)
    written = [write_csv(t1, out / "table1.csv"),
               write_text_atomic(tables.table1_markdown(t1, r.classifier, release,
                                                        r.not_evaluated), out / "table1.md")]
    if pred is not None:
        written += _prediction_files(pred, r, row_map, out)
    written += _figure_files(r, metrics, out, set_map)
    timings = None
    if r.benchmarks:
        bench = tables.read_benchmarks(r.benchmarks)
        # benchmarks/report/ holds an earlier run's report job (this one's is written when
        # the job has ended): left out
        timings = tables.stage_timings(bench[bench["stage"] != "report"])
        written.append(write_csv(timings, out / "timings.csv"))
    notes = Path(r.notes).read_text() if r.notes else None
    names = [p.name for p in written] + ["summary.md"]
    write_text_atomic(tables.summary_markdown(metrics, t1, r.classifier, timings, notes,
                                              names, release, r.not_evaluated, r.queries,
                                              index_quarantined(r.indexes)),
                      out / "summary.md")
    return names


def _prediction_files(pred: pd.DataFrame, r: ReportInputs, row_map: Mapping[str, str],
                      out: Path) -> list[Path]:
    """``predictions.parquet``, the confusion PNGs and ``confusion.csv``."""
    sources = recorded(r.predictions, [out / "predictions.parquet"])
    table = with_metadata(pa.Table.from_pandas(pred, preserve_index=False),
                          {"kind": "predictions", "sources": sources})
    written = [write_atomic(table, out / "predictions.parquet")]
    present = set(pred["representation"])
    # the rows asked for (default the paper rows), and their people-unordered twins
    # (`jd.unordered`) when run
    base = list(r.confusion_rows) or list(row_map)
    rows = [*base, *(rep + tables.UNORDERED_SUFFIX for rep in base)]
    reps = None if r.confusion_all else [rep for rep in rows if rep in present] or None
    pngs, conf = write_confusions(pred, r.classifier, reps, out)
    return [*written, *pngs, write_csv(conf, out / "confusion.csv")]


def figure2_paper_point(datasets: Sequence[str], set_map: Mapping[str, str]
                        ) -> tuple[float, float] | None:
    """The paper's Figure-2 point (:data:`srbp.report.figures.PAPER_FIG2_POINT`, on SBU Set 1)
    when one of ``datasets`` is the paper's Set 1 in ``set_map``; else None (a figure of other
    data shows no paper point)."""
    return figures.PAPER_FIG2_POINT if any(set_map.get(d) == "Set 1" for d in datasets) else None


def _figure_files(r: ReportInputs, metrics: Sequence[Mapping[str, Any]], out: Path,
                  set_map: Mapping[str, str]) -> list[Path]:
    """Figure 2 (the paper's point only beside a dataset that is the paper's Set 1 in
    ``set_map``), Figure 3 (drawn here, or listed from ``srbp figure3``) and the C and window
    sweeps, in that order."""
    written: list[Path] = []
    if r.sweep_metrics:
        pts = sweep_points(read_metrics(r.sweep_metrics), r.classifier)
        written.append(write_csv(pts, out / "figure2.csv"))
        written.append(figures.plot_sweep(pts, out / "figure2_accuracy_vs_step.png",
                                          figure2_paper_point(pts["dataset"], set_map)))
    if r.figure3.wanted:
        written += figure3_files(r.figure3, out)
    for ratios in r.figure3_ratios:
        written += figure3_listed(ratios)
    if r.param_sweep_metrics:
        sweep = tables.param_sweep_frame(read_metrics(r.param_sweep_metrics), metrics)
        written.append(write_csv(sweep, out / "sweeps.csv"))
        written.append(write_text_atomic(tables.param_sweep_markdown(sweep), out / "sweeps.md"))
    return written


def remove_other_files(out: Path, keep: Collection[str]) -> list[str]:
    """Remove every entry of folder ``out`` whose name is not in ``keep`` (the files of this
    report: :func:`build_report`'s names), so that the folder holds one run's report and never
    files of an earlier run with other datasets or representations beside it. The names
    removed, sorted (each logged)."""
    removed = []
    for path in sorted(out.iterdir()):
        if path.name in keep:
            continue
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()
        log.info("report: removed %s (not a file of this run's report)", path)
        removed.append(path.name)
    return removed
