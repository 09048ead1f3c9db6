"""``srbp evaluate`` then ``srbp report`` on a small synthetic problem: every file, read back.

Random clustered feature sequences (class-specific mean trajectories plus noise, 8..14 frames),
DTW by a plain numpy implementation, matrices in the long Parquet form.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srbp.evaluate import command as evaluate_command
from srbp.report import command as report_command

CLASSES = ("approaching", "kicking", "hugging", "punching")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def dtw(a: np.ndarray, b: np.ndarray) -> float:
    """Classical DTW: sqrt of the minimum cumulative squared Euclidean frame cost."""
    cost = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
    acc = np.full((len(a) + 1, len(b) + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            acc[i, j] = cost[i - 1, j - 1] + min(acc[i - 1, j], acc[i, j - 1], acc[i - 1, j - 1])
    return float(np.sqrt(acc[-1, -1]))


def make_sequences(seed: int = 0):
    """Index rows and per-sequence features (dict name -> (T, d)) of 6 groups (one unfolded)."""
    rng = np.random.default_rng(seed)
    protos = {c: rng.normal(size=(2, 10)) for c in CLASSES}  # start / end pose per class
    rows, seqs = [], {}
    for g in range(6):
        group = f"s{g + 1:02d}s{g + 2:02d}"
        for c in CLASSES:
            for r in range(2):
                sid = f"{group}_{c}_{r}"
                T = int(rng.integers(8, 15))
                w = np.linspace(0, 1, T)[:, None]
                x = (1 - w) * protos[c][0] + w * protos[c][1] + rng.normal(0, 1.5, (T, 10))
                seqs[sid] = x
                rows.append({"sequence_id": sid, "dataset": "sbu", "label": c, "group": group,
                             "fold": g + 1 if g < 5 else None})
    index = pd.DataFrame(rows)
    index["fold"] = index["fold"].astype("Int32")
    return index, seqs


FEATURE_SETS = {"jd": slice(0, 6), "srbp_body": slice(4, 10), "srbp_limb": slice(6, 10)}


def write_features(seqs: dict[str, np.ndarray], cols: slice, path: Path) -> Path:
    ids, frames, values = [], [], []
    for sid in sorted(seqs):
        x = seqs[sid][:, cols]
        ids += [sid] * len(x)
        frames += list(range(len(x)))
        values.append(x)
    X = np.vstack(values)
    data = {"sequence_id": ids, "frame": pa.array(frames, pa.int32())}
    data.update({f"inter.f{k}": X[:, k] for k in range(X.shape[1])})
    pq.write_table(pa.table(data), path)
    return path


def write_matrix(seqs: dict[str, np.ndarray], cols: slice, folder: Path) -> Path:
    ids = sorted(seqs)
    n = len(ids)
    D = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            D[i, j] = D[j, i] = dtw(seqs[ids[i]][:, cols], seqs[ids[j]][:, cols])
    folder.mkdir(parents=True)
    q, r = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    pq.write_table(pa.table({"query_id": np.array(ids, dtype=object)[q.ravel()],
                             "reference_id": np.array(ids, dtype=object)[r.ravel()],
                             "distance": D.ravel()}), folder / "part-0000.parquet")
    return folder


def run_cli(module, argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    module.register(sub)
    return module.run(parser.parse_args(argv))


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("e2e")
    index, seqs = make_sequences()
    pq.write_table(pa.Table.from_pandas(index, preserve_index=False), tmp / "index.parquet")
    feats = {n: str(write_features(seqs, s, tmp / f"{n}.parquet"))
             for n, s in FEATURE_SETS.items()}
    # one feature file per capture group, as the features stage writes them: pass a glob
    for g in sorted(index["group"].unique()):
        write_features({k: v for k, v in seqs.items() if k.startswith(g)}, FEATURE_SETS["jd"],
                       tmp / f"jdgroup_{g}.parquet")
    feats["jd"] = str(tmp / "jdgroup_*.parquet")
    mats = {n: write_matrix(seqs, s, tmp / f"{n}.dtw") for n, s in FEATURE_SETS.items()}
    reps = {"jd": [mats["jd"]], "srbp_paper": [mats["srbp_limb"]],
            "jd+srbp_paper": [mats["jd"], mats["srbp_limb"]], "srbp_body": [mats["srbp_body"]]}
    metrics, preds = [], []
    for name, ms in reps.items():
        m, p = tmp / "eval" / f"{name}.json", tmp / "eval" / f"{name}.parquet"
        assert run_cli(evaluate_command, [
            "evaluate", "--index", str(tmp / "index.parquet"), "--matrix", *map(str, ms),
            "--name", name, "--classifiers", "svm_linear", "nn1", "svm_rbf_dtw",
            "--C-grid", "0.1", "1", "10", "--out-predictions", str(p),
            "--out-metrics", str(m)]) == 0
        metrics.append(m)
        preds.append(p)
    sweep = []
    for step, mat in ((0.05, mats["srbp_body"]), (0.09, mats["srbp_limb"]), (0.12, mats["jd"])):
        m = tmp / "sweep" / f"step{step}.json"
        assert run_cli(evaluate_command, [
            "evaluate", "--index", str(tmp / "index.parquet"), "--matrix", str(mat),
            "--name", "srbp_paper", "--step", str(step), "--C", "1",
            "--out-predictions", str(tmp / "sweep" / f"step{step}.parquet"),
            "--out-metrics", str(m)]) == 0
        sweep.append(m)
    bench = tmp / "benchmarks"
    for stage, job, s in (("dtw", "jd", 3.5), ("dtw", "srbp", 1.5), ("features", "jd", 0.25)):
        (bench / stage).mkdir(parents=True, exist_ok=True)
        (bench / stage / f"{job}.tsv").write_text(f"s\th:m:s\tmax_rss\n{s}\t0:00:0{int(s)}\t64\n")
    notes = tmp / "notes.md"
    notes.write_text("The lead's explanation goes here.\n")
    out = tmp / "report"
    assert run_cli(report_command, [
        "report", "--metrics", *map(str, metrics), "--predictions", *map(str, preds),
        "--sweep-metrics", *map(str, sweep), "--index", str(tmp / "index.parquet"),
        "--fig3-features", *[f"{n}={p}" for n, p in feats.items()],
        "--fig3-matrices", *[f"{n}={p}" for n, p in mats.items()],
        "--pose-choice", "max_total", "--benchmarks", str(bench), "--notes", str(notes),
        "--out", str(out)]) == 0
    return out, tmp


def test_every_file_is_written(report_dir):
    out, _ = report_dir
    names = {p.name for p in out.iterdir()}
    expected = {"table1.md", "table1.csv", "predictions.parquet", "confusion.csv",
                "figure2.csv", "figure2_accuracy_vs_step.png", "figure3_ratios.csv",
                "figure3_ratios.json", "timings.csv", "summary.md"}
    expected |= {f"confusion_sbu_{r}.png" for r in ("jd", "srbp_paper", "jd+srbp_paper")}
    expected |= {f"figure3_{lv}_{n}.png" for lv in ("pose", "sequence") for n in FEATURE_SETS}
    assert expected <= names
    assert "confusion_sbu_srbp_body.png" not in names  # only the paper rows by default
    assert not [n for n in names if n.endswith(".tmp")]
    for n in names:
        if n.endswith(".png"):
            assert (out / n).read_bytes()[:8] == PNG_MAGIC, n


def test_table1_read_back(report_dir):
    out, _ = report_dir
    t = pd.read_csv(out / "table1.csv")
    assert len(t) == 4 * 3  # representations x classifiers
    svm = t[t.classifier == "svm_linear"].set_index("representation")
    assert svm.loc["jd", "paper_pct"] == 88.89 and svm.loc["srbp_paper", "paper_pct"] == 92.17
    assert svm.loc["jd+srbp_paper", "paper_pct"] == 93.90
    assert np.isnan(svm.loc["srbp_body", "paper_pct"])
    folds = [f"fold_{f}_pct" for f in range(1, 6)]
    np.testing.assert_allclose(svm[folds].mean(axis=1), svm["accuracy_pct"])
    np.testing.assert_allclose(svm["gap_pct"].dropna(),
                               (svm["accuracy_pct"] - svm["paper_pct"]).dropna())
    assert pl.read_csv(out / "table1.csv").height == len(t)
    got = duckdb.sql(f"select count(*) from read_csv_auto('{out / 'table1.csv'}')").fetchall()
    assert got[0][0] == len(t)
    md = (out / "table1.md").read_text()
    assert "Our method (JD and SRBP)" in md and "Set 1 (sbu): paper" in md
    assert "## Per fold" in md and "## Other classifiers" in md


def test_predictions_and_confusions_read_back(report_dir):
    out, _ = report_dir
    pred = pd.read_parquet(out / "predictions.parquet")
    n_tested = 5 * 4 * 2
    assert len(pred) == 4 * 3 * n_tested
    assert set(pred["representation"]) == {"jd", "srbp_paper", "jd+srbp_paper", "srbp_body"}
    assert pl.read_parquet(out / "predictions.parquet").height == len(pred)
    q = (f"select representation, count(*) as n from read_parquet('{out / 'predictions.parquet'}')"
         " where classifier = 'svm_linear' group by representation")
    assert {r[1] for r in duckdb.sql(q).fetchall()} == {n_tested}
    conf = pd.read_csv(out / "confusion.csv")
    assert (conf.groupby("representation")["count"].sum() == n_tested).all()
    sub = pred[(pred.classifier == "svm_linear") & (pred.representation == "jd")]
    diag = conf[(conf.representation == "jd") & (conf.true_label == conf.predicted_label)]
    assert diag["count"].sum() == (sub.true_label == sub.predicted_label).sum()


def test_figures_2_and_3_data(report_dir):
    out, _ = report_dir
    f2 = pd.read_csv(out / "figure2.csv")
    assert f2["step"].tolist() == [0.05, 0.09, 0.12]
    assert f2["accuracy_pct"].between(0, 100).all()
    # the per-fold spread of every point
    assert (f2["fold_min_pct"] <= f2["accuracy_pct"]).all()
    assert (f2["accuracy_pct"] <= f2["fold_max_pct"]).all() and (f2["fold_std_pct"] >= 0).all()
    f3 = pd.read_csv(out / "figure3_ratios.csv")
    assert set(zip(f3["name"], f3["level"], strict=True)) == {
        (n, lv) for n in FEATURE_SETS for lv in ("pose", "sequence")}
    assert (f3["n"] == 48).all()  # every sequence, also the one group without a fold
    # clustered classes: more similar within than between
    assert (f3["ratio"] > 1.0).all()
    np.testing.assert_allclose(f3["ratio"], f3["mean_within"] / f3["mean_between"])
    js = json.loads((out / "figure3_ratios.json").read_text())
    assert len(js) == len(f3) and {r["pose_choice"] for r in js if r["level"] == "pose"} == {
        "max_total"}


def test_summary_skeleton(report_dir):
    out, _ = report_dir
    md = (out / "summary.md").read_text()
    for section in ("## What was run", "## Protocol parameters", "## Paper vs ours",
                    "## Stage timings", "## Notes", "## Files"):
        assert section in md
    assert "The lead's explanation goes here." in md
    assert "| dtw | 2 | 5.00 |" in md
    assert "figure2_accuracy_vs_step.png" in md
    timings = pd.read_csv(out / "timings.csv")
    assert timings["total_s"].sum() == pytest.approx(5.25)


def test_figure3_alone_then_listed_by_the_report(report_dir):
    from srbp.errors import ConfigError
    from srbp.report import figure3_command

    out, tmp = report_dir
    feats = {"jd": str(tmp / "jdgroup_*.parquet"), "srbp_body": str(tmp / "srbp_body.parquet"),
             "srbp_limb": str(tmp / "srbp_limb.parquet")}
    alone = tmp / "alone"
    assert run_cli(figure3_command, [
        "figure3", "--index", str(tmp / "index.parquet"),
        "--fig3-features", *[f"{n}={p}" for n, p in feats.items()],
        "--fig3-matrices", *[f"{n}={tmp / f'{n}.dtw'}" for n in FEATURE_SETS],
        "--pose-choice", "max_total", "--out", str(alone)]) == 0
    # the same figure as the report's own (same inputs, same options)
    pd.testing.assert_frame_equal(pd.read_csv(alone / "figure3_ratios.csv"),
                                  pd.read_csv(out / "figure3_ratios.csv"))
    pngs = {f"figure3_{lv}_{n}.png" for lv in ("pose", "sequence") for n in FEATURE_SETS}
    assert pngs <= {p.name for p in alone.iterdir()}
    # the report lists a separately drawn Figure 3 in its summary
    metrics = sorted(map(str, (tmp / "eval").glob("*.json")))
    assert run_cli(report_command, [
        "report", "--metrics", *metrics, "--figure3-ratios", str(alone / "figure3_ratios.json"),
        "--out", str(alone)]) == 0
    md = (alone / "summary.md").read_text()
    for name in pngs | {"figure3_ratios.csv", "figure3_ratios.json"}:
        assert f"`{name}`" in md
    (alone / "figure3_pose_jd.png").unlink()
    with pytest.raises(ConfigError, match=r"missing .*figure3_pose_jd\.png"):
        run_cli(report_command, ["report", "--metrics", *metrics, "--figure3-ratios",
                                 str(alone / "figure3_ratios.json"), "--out", str(alone)])
    with pytest.raises(ConfigError, match="give --fig3-features and/or --fig3-matrices"):
        run_cli(figure3_command, ["figure3", "--out", str(alone)])


def test_the_papers_figure2_point_only_beside_sbu_set_1():
    """Figure 2 draws the paper's SBU Set 1 point only when a plotted dataset is Set 1."""
    from srbp.report.build import figure2_paper_point
    from srbp.report.figures import PAPER_FIG2_POINT
    from srbp.report.tables import DEFAULT_SET_MAP

    assert figure2_paper_point(["sbu"], DEFAULT_SET_MAP) == PAPER_FIG2_POINT
    assert figure2_paper_point(["synthetic", "sbu"], DEFAULT_SET_MAP) == PAPER_FIG2_POINT
    assert figure2_paper_point(["synthetic"], DEFAULT_SET_MAP) is None
    assert figure2_paper_point(["sbu_noisy"], DEFAULT_SET_MAP) is None  # Set 2
    assert figure2_paper_point(["mine"], {**DEFAULT_SET_MAP, "mine": "Set 1"}) == PAPER_FIG2_POINT


def test_the_report_folder_keeps_only_the_files_of_this_report(report_dir, tmp_path):
    """``--remove-others`` (the workflow's report job): an earlier run's files go."""
    _, tmp = report_dir
    metrics = sorted(map(str, (tmp / "eval").glob("*.json")))
    folder = tmp_path / "report"
    folder.mkdir()
    for stale in ("confusion_cmu_jd.png", "figure3_pose_rp.png", "report.html", "sweeps.md"):
        (folder / stale).write_text("an earlier run's")
    (folder / "old").mkdir()
    assert run_cli(report_command, ["report", "--metrics", *metrics, "--out", str(folder)]) == 0
    assert (folder / "sweeps.md").is_file()  # by hand, without the option: nothing removed
    assert run_cli(report_command, ["report", "--metrics", *metrics, "--out", str(folder),
                                    "--remove-others"]) == 0
    assert {p.name for p in folder.iterdir()} == {"table1.csv", "table1.md", "summary.md"}


def test_confusion_rows_are_drawn_as_asked(report_dir, tmp_path):
    """``--confusion-rows`` (the workflow passes ``evaluation.main``): the confusions of those
    evaluations, not only the paper rows'; default the paper rows."""
    from srbp.report.build import ReportInputs, _prediction_files
    from srbp.report.tables import DEFAULT_ROW_MAP

    out, _ = report_dir
    pred = pd.read_parquet(out / "predictions.parquet")
    src = [str(out / "predictions.parquet")]
    asked = _prediction_files(pred, ReportInputs(predictions=src,
                                                 confusion_rows=("jd", "srbp_body")),
                              DEFAULT_ROW_MAP, tmp_path / "asked")
    names = {p.name for p in asked if p.suffix == ".png"}
    assert names == {"confusion_sbu_jd.png", "confusion_sbu_srbp_body.png"}
    default = _prediction_files(pred, ReportInputs(predictions=src), DEFAULT_ROW_MAP,
                                tmp_path / "default")
    assert {p.name for p in default if p.suffix == ".png"} == {
        f"confusion_sbu_{r}.png" for r in ("jd", "srbp_paper", "jd+srbp_paper")}
