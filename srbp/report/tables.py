"""Table 1 (ours beside the paper's), confusion counts, stage timings and the summary skeleton.

All accuracies in the tables are percentages; "ours" is the mean of the per-fold accuracies
(the pooled accuracy over all test folds is given beside it). "gap" is ours minus the paper's.
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from srbp.datasets.sbu import fold_map
from srbp.errors import ConfigError, InputError
from srbp.folds import TEST_FOLD
from srbp.io.parquet import read_metadata
from srbp.quarantine import quarantine_lines

log = logging.getLogger(__name__)

#: Table 1 of the paper: row -> set -> accuracy (%).
PAPER_TABLE1: dict[str, dict[str, float]] = {
    "JD": {"Set 1": 88.89, "Set 2": 89.75},
    "SRBP only": {"Set 1": 92.17, "Set 2": 91.19},
    "JD and SRBP": {"Set 1": 93.90, "Set 2": 95.08},
}
#: The paper's wording of its rows.
PAPER_ROW_TITLES: dict[str, str] = {
    "JD": "Joint distance (JD) [Yun et al. 2012]",
    "SRBP only": "Our method (SRBP only)",
    "JD and SRBP": "Our method (JD and SRBP)",
}
#: Representation name -> paper row (a parameter of the report).
DEFAULT_ROW_MAP: dict[str, str] = {
    "jd": "JD",
    "srbp_paper": "SRBP only",
    "jd+srbp_paper": "JD and SRBP",
}
#: Dataset name -> paper set (a parameter of the report).
DEFAULT_SET_MAP: dict[str, str] = {"sbu": "Set 1", "sbu_noisy": "Set 2"}

RETRIEVAL_KEYS: tuple[str, ...] = ("mAP", "P@1", "P@5", "P@10")

#: Suffix of an evaluation's name under the people-unordered protocol (``jd.unordered``).
UNORDERED_SUFFIX = ".unordered"
#: Column titles of the two people protocols.
PEOPLE_TITLES: dict[str, str] = {"ordered": "people in file order",
                                 "unordered": "people unordered"}


def people_of(m: Mapping[str, Any]) -> str:
    """``"ordered"`` or ``"unordered"``: the people protocol of a metrics dict (absent key:
    people in file order)."""
    return str(m.get("people") or "ordered")


def base_name(name: str, people: str) -> str:
    """The evaluation's name without the protocol suffix: ``jd.unordered`` -> ``jd``, and
    ``jd.unordered.C0.1`` -> ``jd.C0.1``."""
    if people == "unordered" and UNORDERED_SUFFIX in name:
        head, _, tail = name.partition(UNORDERED_SUFFIX)
        return head + tail
    return name


def natural_key(text: str) -> tuple:
    """Sort key reading digit runs as numbers: ``srbp_paper_3cm`` before ``srbp_paper_11cm``,
    ``C0.1`` before ``C1`` before ``C10``; text that is no number sorts after numbers."""
    parts: list = []
    for k, piece in enumerate(re.split(r"(\d+(?:\.\d+)?)", str(text))):
        parts.append((0, float(piece), "") if k % 2 else (1, 0.0, piece))
    return tuple(parts)


def _pct(x: float | None) -> float:
    return float("nan") if x is None else 100.0 * float(x)


def table1_frame(
    metrics: Sequence[Mapping[str, Any]],
    row_map: Mapping[str, str] | None = None,
    set_map: Mapping[str, str] | None = None,
) -> pd.DataFrame:
    """Long table: one row per (representation, dataset, classifier), accuracies in %.

    Columns: ``representation, paper_row, dataset, paper_set, classifier, C_select,
    accuracy_pct`` (mean of folds), ``accuracy_std_pct, accuracy_pooled_pct, paper_pct,
    gap_pct, n_tested, fold_<f>_pct ..., mAP, P@1, P@5, P@10, step, metrics_file, people``
    (``ordered`` = people in file order, ``unordered``; ``metrics_file``: the metrics dict's
    ``_recorded`` path, relative to the results folder, else its ``_path`` as given),
    ``base`` (the representation's name
    without the protocol suffix, which decides the paper row).
    Ordered: paper rows in paper order, then other representations by name.
    """
    row_map = DEFAULT_ROW_MAP if row_map is None else row_map
    set_map = DEFAULT_SET_MAP if set_map is None else set_map
    rows = []
    for m in metrics:
        rep, ds = m["representation"], m["dataset"]
        people = people_of(m)
        base = base_name(rep, people)
        prow, pset = row_map.get(base), set_map.get(ds)
        paper = PAPER_TABLE1.get(prow or "", {}).get(pset or "")
        for clf, block in m["classifiers"].items():
            acc = _pct(block["accuracy_mean_of_folds"])
            row = {
                "representation": rep, "paper_row": prow, "dataset": ds, "paper_set": pset,
                "classifier": clf,
                "C_select": block.get("parameters", {}).get("C_select"),
                "accuracy_pct": acc,
                "accuracy_std_pct": _pct(block.get("accuracy_std_of_folds")),
                "accuracy_pooled_pct": _pct(block["accuracy_pooled"]),
                "paper_pct": paper if paper is not None else float("nan"),
                "gap_pct": acc - paper if paper is not None else float("nan"),
                "n_tested": sum(block["n_test_per_fold"].values()),
            }
            for f, a in sorted(block["accuracy_per_fold"].items(), key=lambda kv: int(kv[0])):
                row[f"fold_{f}_pct"] = _pct(a)
            ret = m.get("retrieval") or {}
            row.update({k: ret.get(k) for k in RETRIEVAL_KEYS})
            row["step"] = m.get("step")
            row["metrics_file"] = m.get("_recorded", m.get("_path"))
            row["people"] = people
            row["base"] = base
            rows.append(row)
    df = pd.DataFrame(rows)
    if df.empty:
        return df
    prow_rank = {r: i for i, r in enumerate(PAPER_TABLE1)}
    set_rank = {d: i for i, d in enumerate(set_map)}
    rep_rank = {r: i for i, r in enumerate(sorted(set(df["base"]), key=natural_key))}
    df["_r"] = df["paper_row"].map(lambda r: prow_rank.get(r, len(prow_rank)))
    df["_n"] = df["base"].map(rep_rank)
    df["_d"] = df["dataset"].map(lambda d: set_rank.get(d, len(set_rank)))
    df["_p"] = (df["people"] == "unordered").astype(int)
    df = df.sort_values(["_r", "_n", "_p", "_d", "dataset", "classifier"], kind="stable")
    dup = df.duplicated(["representation", "dataset", "classifier"], keep="last")
    if dup.any():
        log.warning("%d duplicate (representation, dataset, classifier) rows; kept the last",
                    int(dup.sum()))
        df = df[~dup]
    return df.drop(columns=["_r", "_n", "_d", "_p"]).reset_index(drop=True)


def _fmt(x: Any, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return str(x)


def _md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]
    return out


def _dataset_title(ds: str, pset: str | None) -> str:
    return f"{pset} ({ds})" if pset else ds


def inbox_markdown(paths: Sequence[str | Path]) -> list[str]:
    """The summary's inbox section: per answers file of ``srbp query`` (an unlabelled
    dataset against a library), how many captures it holds and how many were new when it was
    written, then each capture's answer (its predicted class, or ``unknown``), predicted class,
    calibrated probability and nearest library sequence."""
    if not paths:
        return []
    lines = ["", "## Inbox: new captures answered against the library", ""]
    for p in paths:
        meta = read_metadata(p)
        df = pd.read_parquet(p)
        lines += [f"`{Path(p).parent.name}` against `{meta.get('dataset')}` (model "
                  f"`{meta.get('model')}`, {meta.get('k')} neighbours each, `{p}`): "
                  f"{meta.get('captures')} captures, {meta.get('new')} new when it was last "
                  f"written (their DTW computed then), {meta.get('reused')} answered before, "
                  f"{meta.get('rejected')} rejected.", ""]
        first = df[df["rank"] == 1].sort_values("capture")
        known = {"answer", "probability"} <= set(df.columns)  # files written before lack them
        lines += _md_table(
            ["capture", *(["answer"] if known else []), "predicted", "classifier",
             *(["probability"] if known else []), "nearest library sequence", "its label",
             "distance", "person order"],
            [[r.capture, *([r.answer] if known else []), r.predicted_label, r.classifier,
              *([_probability(r.probability)] if known else []), r.sequence_id, r.label,
              float(r.distance), r.person_order] for r in first.itertuples()])
        lines.append("")
    return lines


def _probability(p: Any) -> str:
    """A calibrated probability as the inbox table shows it (``-``: no calibration)."""
    return "-" if p is None or pd.isna(p) else f"{float(p):.2f}"


def not_evaluated_markdown(not_evaluated: Mapping[str, str] | None) -> list[str]:
    """One line per dataset that the study did not evaluate, saying why (empty if none)."""
    return [f"- Dataset `{d}`: not evaluated: {why}." for d, why in (not_evaluated or {}).items()]


def table1_markdown(df: pd.DataFrame, classifier: str = "svm_linear",
                    release_notes: Sequence[str] | None = None,
                    not_evaluated: Mapping[str, str] | None = None) -> str:
    """Markdown of Table 1 for ``classifier``, then per-fold details and other classifiers.

    The paper's columns appear only for datasets the paper reports on; ``release_notes``
    (:func:`release_differences`) are printed above the table. Other classifiers are set
    beside ``classifier`` on the same representation and data (like with like), not beside
    the paper's figure, which is a linear SVM's.
    """
    lines = [f"# Table 1 — recognition accuracy (%), classifier `{classifier}`", "",
             "Ours = mean of the per-fold accuracies; gap = ours − paper.", ""]
    if f"fold_{TEST_FOLD}_pct" in df.columns and df[f"fold_{TEST_FOLD}_pct"].notna().any():
        lines[-1:-1] = ["Under a train/test protocol (one outer split, `srbp.folds`), ours is "
                        "the accuracy on the test part.", ""]
    skipped = not_evaluated_markdown(not_evaluated)
    if skipped:
        lines += [*skipped, ""]
    if df.empty:
        return "\n".join([*lines, "No evaluation ran.", ""])
    main = df[df["classifier"] == classifier]
    if main.empty:
        return "\n".join([*lines, f"No results for classifier `{classifier}`.", ""])
    datasets = list(dict.fromkeys(main["dataset"]))
    sets = {d: main.loc[main["dataset"] == d, "paper_set"].iloc[0] for d in datasets}
    both = "people" in main.columns and (main["people"] == "unordered").any()
    if both:
        lines[-1:-1] = ["Two protocols: *people in file order* compares person A with A and B "
                        "with B; *people unordered* takes the smaller DTW distance over the "
                        "permutations of the reference's people (who is A in a file is "
                        "arbitrary). Same folds, same classifiers.", ""]
    # the paper's columns only for a dataset the paper reports on (a paper set)
    compared = {d: bool(main.loc[main["dataset"] == d, "paper_pct"].notna().any())
                for d in datasets}
    if not any(compared.values()):
        lines += ["No dataset of this run is one of the paper's (SBU Set 1 / Set 2): only our "
                  "figures are shown.", ""]
    for note in release_notes or []:
        lines += [f"**Not the official release.** {note}", ""]
    lines += _table1_main(main, sets, compared, both)
    lines += _table1_per_fold(df, main, sets, classifier)
    lines += _table1_other_classifiers(df, main, classifier)
    lines += ["", "Retrieval (mAP, P@k, fractions) queries sequences of other capture groups "
              "only; it does not depend on the classifier.", ""]
    return "\n".join(lines)


def _table1_main(main: pd.DataFrame, sets: Mapping[str, str | None],
                 compared: Mapping[str, bool], both: bool) -> list[str]:
    """Table 1 proper: one row per representation, per dataset (``sets``: dataset -> paper
    set, in column order) ours, and where ``compared`` the paper's figure and the gap; with
    ``both`` people protocols, ours and the gap for each."""
    protocols = ["ordered", "unordered"] if both else ["ordered"]
    header = ["Method", "representation"]
    for d in sets:
        t = _dataset_title(d, sets[d])
        if both:
            ours = [f"{t}: ours, {PEOPLE_TITLES['ordered']}",
                    f"{t}: ours, {PEOPLE_TITLES['unordered']}"]
            header += ours + ([f"{t}: paper", f"{t}: gap, {PEOPLE_TITLES['ordered']}",
                               f"{t}: gap, {PEOPLE_TITLES['unordered']}"] if compared[d] else [])
        else:
            header += [f"{t}: ours", f"{t}: paper", f"{t}: gap"] if compared[d] else [f"{t}: ours"]
    body = []
    key = "base" if "base" in main.columns else "representation"
    for rep in dict.fromkeys(main[key]):
        sub = main[main[key] == rep]
        prow = sub["paper_row"].iloc[0]
        title = "(extra)" if pd.isna(prow) else PAPER_ROW_TITLES.get(prow, prow)
        row: list[Any] = [title, rep]
        for d in sets:
            cells = {}
            for people in protocols:
                r = sub[(sub["dataset"] == d)
                        & ((sub["people"] == people) if "people" in sub.columns else True)]
                cells[people] = r.iloc[0] if len(r) else None
            paper = next((c["paper_pct"] for c in cells.values() if c is not None), None)
            ours = [None if cells[p] is None else cells[p]["accuracy_pct"] for p in protocols]
            gaps = [None if cells[p] is None else cells[p]["gap_pct"] for p in protocols]
            row += [*ours, paper, *gaps] if compared[d] else ours
        body.append(row)
    return _md_table(header, body)


def _fold_header(column: str) -> str:
    """``fold_3_pct`` -> ``fold 3``; the test fold of a train/test protocol -> ``test part``."""
    fold = int(column.split("_")[1])
    return "test part" if fold == TEST_FOLD else f"fold {fold}"


def _table1_per_fold(df: pd.DataFrame, main: pd.DataFrame, sets: Mapping[str, str | None],
                     classifier: str) -> list[str]:
    """Per dataset, the per-fold accuracies of ``classifier`` and the retrieval figures."""
    lines: list[str] = []
    fold_cols = sorted((c for c in df.columns if c.startswith("fold_")),
                       key=lambda c: int(c.split("_")[1]))
    for d in sets:
        lines += ["", f"## Per fold — {_dataset_title(d, sets[d])}, `{classifier}`", ""]
        sub = main[main["dataset"] == d]
        hdr = ["representation", *[_fold_header(c) for c in fold_cols],
               "mean", "std", "pooled", "n", *RETRIEVAL_KEYS]
        lines += _md_table(hdr, [[r["representation"], *[r[c] for c in fold_cols],
                                  r["accuracy_pct"], r["accuracy_std_pct"],
                                  r["accuracy_pooled_pct"], r["n_tested"],
                                  *[_fmt(r[k], 3) for k in RETRIEVAL_KEYS]]
                                 for _, r in sub.iterrows()])
    return lines


def _table1_other_classifiers(df: pd.DataFrame, main: pd.DataFrame, classifier: str
                              ) -> list[str]:
    """The other classifiers beside ``classifier`` (same representation and data); empty when
    there are none."""
    others = df[df["classifier"] != classifier]
    if others.empty:
        return []
    base = main.set_index(["representation", "dataset"])["accuracy_pct"]
    lines = ["", f"## Other classifiers (mean of folds / pooled, %), beside `{classifier}`",
             "", f"Same representation, same data, same folds; the difference is to "
             f"`{classifier}` (the paper's figures are a linear SVM's, so they are "
             "compared in the table above only).", ""]
    rows = []
    for _, r in others.iterrows():
        ref = base.get((r["representation"], r["dataset"]))
        rows.append([r["representation"], r["dataset"], r["classifier"],
                     r["accuracy_pct"], r["accuracy_pooled_pct"], ref,
                     None if ref is None else r["accuracy_pct"] - ref])
    return lines + _md_table(["representation", "dataset", "classifier", "mean", "pooled",
                              f"{classifier} mean", f"− {classifier}"], rows)


def release_differences(
    metrics: Sequence[Mapping[str, Any]],
    predictions: pd.DataFrame | None = None,
    set_map: Mapping[str, str] | None = None,
) -> list[str]:
    """How each dataset compared with a paper set differs from the official SBU release.

    From the tested sequences (``predictions``: ``sequence_id`` = ``<dataset>/<set>/...`` and
    ``fold``) and the sequences left without a fold (``metrics``): sets beyond the official 21
    in the cross-validation, official sets missing, sets on another fold than the official one,
    and sets ingested without a fold. One sentence per dataset that differs; none when the
    data are the release's.
    """
    set_map = DEFAULT_SET_MAP if set_map is None else set_map
    official = fold_map()
    notes = []
    for ds in sorted({m["dataset"] for m in metrics if m["dataset"] in set_map}):
        parts = []
        if predictions is not None and not predictions.empty:
            sub = predictions[predictions["dataset"] == ds]
            folds = (sub.assign(group=sub["sequence_id"].str.split("/").str[1])
                     .groupby("group")["fold"].first())
            added = sorted(set(folds.index) - set(official))
            missing = sorted(set(official) - set(folds.index))
            moved = sorted(g for g, f in folds.items() if g in official and int(f) != official[g])
            if added:
                parts.append(f"{len(added)} set(s) beyond the official release are in the "
                             "cross-validation (" + ", ".join(
                                 f"{g} in fold {int(folds[g])}" for g in added) + ")")
            if missing:
                parts.append(f"{len(missing)} official set(s) are missing "
                             f"({', '.join(missing)})")
            if moved:
                parts.append("set(s) on another fold than the official one (" + ", ".join(
                    f"{g}: {int(folds[g])} instead of {official[g]}" for g in moved) + ")")
        left = sorted({str(sid).split("/")[1] for m in metrics if m["dataset"] == ds
                       for sid in m.get("sequences_without_fold", []) if "/" in str(sid)})
        if left:
            parts.append(f"set(s) {', '.join(left)} were ingested without a fold and left out "
                         "of the cross-validation")
        if parts:
            notes.append(f"{ds} ({set_map[ds]}) is not the official release: "
                         + "; ".join(parts) + f". Its figures are not the paper's "
                         f"{set_map[ds]} protocol as such.")
    return notes


def confusion_matrix(true: Sequence[str], pred: Sequence[str], classes: Sequence[str]
                     ) -> np.ndarray:
    """(K, K) int64 counts: row = true class, column = predicted class, in ``classes`` order.

    Labels outside ``classes`` raise :class:`~srbp.errors.InputError`.
    """
    pos = {c: i for i, c in enumerate(classes)}
    cm = np.zeros((len(classes), len(classes)), dtype=np.int64)
    for t, p in zip(true, pred, strict=True):
        if t not in pos or p not in pos:
            raise InputError(f"label {t!r} or {p!r} not among the classes {list(classes)}")
        cm[pos[t], pos[p]] += 1
    return cm


def read_benchmarks(folder: str | Path) -> pd.DataFrame:
    """Snakemake benchmark TSVs under ``folder`` (recursive): one row per file.

    Columns: ``stage`` (first folder below ``folder``, or ``-``), ``job`` (relative path
    without ``.tsv``), ``seconds`` (mean of column ``s`` over repeats), ``max_rss_mb`` (when
    present).
    """
    folder = Path(folder)
    rows = []
    for p in sorted(folder.rglob("*.tsv")):
        t = pd.read_csv(p, sep="\t")
        if "s" not in t.columns:
            log.warning("%s: no column 's'; skipped", p)
            continue
        rel = p.relative_to(folder)
        rows.append({
            "stage": rel.parts[0] if len(rel.parts) > 1 else "-",
            "job": str(rel.with_suffix("")),
            "seconds": float(pd.to_numeric(t["s"], errors="coerce").mean()),
            "max_rss_mb": (float(pd.to_numeric(t["max_rss"], errors="coerce").max())
                           if "max_rss" in t.columns else float("nan")),
        })
    return pd.DataFrame(rows, columns=["stage", "job", "seconds", "max_rss_mb"])


def stage_timings(bench: pd.DataFrame) -> pd.DataFrame:
    """Per stage: number of jobs, total and maximum seconds, maximum RSS (MB)."""
    if bench.empty:
        return pd.DataFrame(columns=["stage", "jobs", "total_s", "max_s", "max_rss_mb"])
    g = bench.groupby("stage", sort=True)
    return pd.DataFrame({  # rounded: benchmark seconds have 2 decimals, RSS 0.01 MB
        "jobs": g.size(), "total_s": g["seconds"].sum().round(2),
        "max_s": g["seconds"].max().round(2), "max_rss_mb": g["max_rss_mb"].max().round(2),
    }).reset_index()


def summary_markdown(
    metrics: Sequence[Mapping[str, Any]],
    table1: pd.DataFrame,
    classifier: str,
    timings: pd.DataFrame | None = None,
    notes: str | None = None,
    outputs: Sequence[str] = (),
    release_notes: Sequence[str] | None = None,
    not_evaluated: Mapping[str, str] | None = None,
    inbox: Sequence[str | Path] = (),
    quarantined: Sequence[tuple[str, str, str]] = (),
) -> str:
    """The summary skeleton: what ran, on which data, parameters, timings, paper vs ours.

    Only numbers are generated; explanations come from ``notes`` (the lead's markdown on the
    gap to the paper, pasted only when a dataset of the run is one the paper reports on),
    else a placeholder is left. ``release_notes`` (:func:`release_differences`) flag data that
    differ from the official release where they are compared with the paper;
    ``not_evaluated`` (dataset -> why) gets one line per dataset without classification;
    ``inbox``: the answers files of the inbox (:func:`inbox_markdown`); ``quarantined``:
    ``(dataset, group, error)`` of the capture groups left out (:mod:`srbp.quarantine`).
    """
    lines = ["# SRBP reproduction — summary", ""]
    if quarantined:
        lines += [f"## Quarantined capture groups ({len(quarantined)})", "",
                  "Left out of this run with their one-line error (every other group was "
                  "processed; each is retried when its files change):", "",
                  *quarantine_lines(quarantined), ""]
    lines += ["## What was run", ""]
    skipped = not_evaluated_markdown(not_evaluated)
    if skipped:
        lines += ["Datasets without classification (ingested, featurised; no evaluation, "
                  "selection or model):", "", *skipped, ""]
    lines += _md_table(
        ["representation", "dataset", "sequences", "tested", "classifiers", "C", "matrices"],
        [[m["representation"], m["dataset"], m["n_sequences"], m["n_tested"],
          ", ".join(m["classifiers"]), _c_text(m["parameters"]),
          ", ".join(Path(p).name for p in m.get("matrices", []))] for m in metrics])
    no_fold = sorted({s for m in metrics for s in m.get("sequences_without_fold", [])})
    lines += ["", f"Sequences without a fold (never tested or trained on): {len(no_fold)}."]
    lines += excluded_markdown(metrics)
    if metrics:
        lines += ["", "## Protocol parameters", "",
                  "Shared by every run (per-run values are in the table above):", ""]
        first = metrics[0]["parameters"]
        for k, v in first.items():
            if all(m["parameters"].get(k) == v for m in metrics):
                lines.append(f"- `{k}`: {v}")
    main = table1[table1["classifier"] == classifier] if not table1.empty else table1
    compared = bool(not main.empty and main["paper_pct"].notna().any())
    lines += _results_markdown(main, classifier, compared, release_notes)
    lines += inbox_markdown(inbox)
    lines += _timings_markdown(timings)
    if outputs:
        lines += ["", "## Files", ""] + [f"- `{o}`" for o in outputs]
    if notes and not compared:
        notes = ("The notes on the gap to the paper (`--notes`) concern the SBU runs; this run "
                 "has no SBU dataset, so they are left out.")
    lines += ["", "## Notes", "", notes.strip() if notes else "_(to be written by the lead)_", ""]
    return "\n".join(lines)


def _results_markdown(main: pd.DataFrame, classifier: str, compared: bool,
                      release_notes: Sequence[str] | None) -> list[str]:
    """The summary's accuracy section: paper vs ours when ``compared`` (a dataset the paper
    reports on), else ours alone; ``main``: Table 1's rows of ``classifier``."""
    lines: list[str] = []
    if compared:
        lines += ["", f"## Paper vs ours (classifier `{classifier}`, accuracy %)", ""]
        for note in release_notes or []:
            lines += [f"**Not the official release.** {note}", ""]
        return lines + _md_table(
            ["paper row", "representation", "people", "dataset", "paper set", "paper",
             "ours (mean)", "ours (pooled)", "gap"],
            [[r["paper_row"], r["representation"], r.get("people", "ordered"), r["dataset"],
              r["paper_set"], r["paper_pct"], r["accuracy_pct"], r["accuracy_pooled_pct"],
              r["gap_pct"]]
             for _, r in main.iterrows()])
    lines += ["", f"## Ours (classifier `{classifier}`, accuracy %)", "",
              "No dataset of this run is one the paper reports on (its Table 1 is on SBU; "
              "see the README, \"Adding the SBU Kinect Interaction dataset\").", ""]
    return lines + _md_table(
        ["representation", "dataset", "ours (mean)", "ours (pooled)"],
        [[r["representation"], r["dataset"], r["accuracy_pct"], r["accuracy_pooled_pct"]]
         for _, r in main.iterrows()])


def _timings_markdown(timings: pd.DataFrame | None) -> list[str]:
    """The summary's stage timings section (:func:`stage_timings`)."""
    lines = ["", "## Stage timings (Snakemake benchmarks)", ""]
    if timings is None or timings.empty:
        return [*lines, "No benchmark folder given."]
    return lines + _md_table(["stage", "jobs", "total s", "max s", "max RSS MB"],
                             timings[["stage", "jobs", "total_s", "max_s", "max_rss_mb"]]
                             .itertuples(index=False))


def excluded_markdown(metrics: Sequence[Mapping[str, Any]]) -> list[str]:
    """Summary lines naming the sequences that evaluations left out (their matrices lacked
    them, e.g. no valid frame), why, and which evaluations."""
    left_out: dict[tuple[str, str], tuple[str, list[str]]] = {}
    for m in metrics:
        for sid, why in (m.get("excluded_sequences") or {}).items():
            entry = left_out.setdefault((str(m.get("dataset")), sid), (why, []))
            entry[1].append(str(m["representation"]))
    lines = ["", f"Sequences left out of evaluations (the DTW stage excluded them): "
                 f"{len(left_out)}."]
    if left_out:
        rows = [[d, sid, why, ", ".join(sorted(evals))]
                for (d, sid), (why, evals) in sorted(left_out.items())]
        lines += ["", *_md_table(["dataset", "sequence", "why", "left out of"], rows)]
    return lines


def _c_text(params: Mapping[str, Any]) -> str:
    if params.get("C_select") == "inner_cv":
        return f"inner CV over {params.get('C_grid')}"
    return f"fixed {params.get('C')}"


_SWEEP_NAME = re.compile(r"^(.+)\.(C|w)([0-9][0-9.e+-]*)$")


def param_sweep_frame(
    metrics: Sequence[Mapping[str, Any]], bases: Sequence[Mapping[str, Any]] = ()
) -> pd.DataFrame:
    """Accuracy (%) against SVM C and DTW window, one row per (dataset, evaluation, value).

    ``metrics`` are sweep evaluations named ``<base>.C<value>`` or ``<base>.w<window>``;
    ``bases`` the base evaluations (C chosen by inner CV, default window), shown as the
    reference value ``inner CV`` / ``default``. Columns: ``dataset, evaluation, parameter,
    value, <classifier>_pct ...``.
    """
    rows = []

    def add(m: Mapping[str, Any], parameter: str, value: str, base: str) -> None:
        row = {"dataset": m["dataset"], "evaluation": base, "parameter": parameter,
               "value": value}
        for clf, block in m["classifiers"].items():
            row[f"{clf}_pct"] = _pct(block["accuracy_mean_of_folds"])
        rows.append(row)

    swept: dict[tuple[str, str], set[str]] = {}
    for m in metrics:
        match = _SWEEP_NAME.match(m["representation"])
        if match is None:
            raise ConfigError(f"{m.get('_path')}: {m['representation']!r} is no sweep name")
        base, letter, value = match.groups()
        parameter = "C" if letter == "C" else "window"
        add(m, parameter, value, base)
        swept.setdefault((m["dataset"], base), set()).add(parameter)
    for m in bases:
        for parameter in sorted(swept.get((m["dataset"], m["representation"]), ())):
            add(m, parameter, "inner CV" if parameter == "C" else "default",
                m["representation"])
    df = pd.DataFrame(rows)
    if df.empty:
        return df
    return df.sort_values(["dataset", "evaluation", "parameter", "value"], kind="stable",
                          key=lambda col: col.map(natural_key) if col.name == "value"
                          else col).reset_index(drop=True)


def param_sweep_markdown(df: pd.DataFrame) -> str:
    """Markdown of :func:`param_sweep_frame`."""
    lines = ["# Sweeps of SVM C and DTW window — accuracy (%), mean of folds", ""]
    if df.empty:
        return "\n".join([*lines, "No sweep was configured.", ""])
    clf_cols = [c for c in df.columns if c.endswith("_pct")]
    header = ["dataset", "evaluation", "parameter", "value",
              *[c.removesuffix("_pct") for c in clf_cols]]
    lines += _md_table(header, [[r[c] for c in ["dataset", "evaluation", "parameter", "value",
                                                *clf_cols]] for _, r in df.iterrows()])
    return "\n".join([*lines, ""])
