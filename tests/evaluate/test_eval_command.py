"""``srbp evaluate`` end to end on files: matrices in long form, predictions and metrics."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml

from srbp.errors import ConfigError
from srbp.evaluate import command
from srbp.evaluate.evaluation import STUDY_PROTOCOL
from srbp.evaluate.inputs import read_matrix
from srbp.io.parquet import read_metadata


def write_long_matrix(ids: list[str], D: np.ndarray, folder: Path) -> Path:
    """A matrix dataset: one part file, both halves and the zero diagonal."""
    folder.mkdir(parents=True)
    q, r = np.meshgrid(np.arange(len(ids)), np.arange(len(ids)), indexing="ij")
    t = pa.table({"query_id": np.array(ids, dtype=object)[q.ravel()],
                  "reference_id": np.array(ids, dtype=object)[r.ravel()],
                  "distance": D.ravel()})
    pq.write_table(t, folder / "part-0000.parquet")
    return folder


def _cli(argv: list[str]) -> int:
    """Run a subcommand of ``srbp`` in this process, letting its errors through."""
    from srbp.cli import build_parser

    parser, handlers = build_parser(argv[0])
    return handlers[argv[0]](parser.parse_args(argv))


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    command.register(sub)
    return command.run(parser.parse_args(argv))


@pytest.fixture
def files(tmp_path, make_clustered):
    index, D1 = make_clustered(n_groups=10, spread=1.5, seed=0)
    _, D2 = make_clustered(n_groups=10, spread=1.5, seed=1)
    index.loc[3, "fold"] = None
    index["fold"] = index["fold"].astype("Int32")
    pq.write_table(pa.Table.from_pandas(index, preserve_index=False), tmp_path / "index.parquet")
    ids = list(index["sequence_id"])
    perm = np.random.default_rng(5).permutation(len(ids))  # stored order != index order
    m1 = write_long_matrix([ids[i] for i in perm], D1[np.ix_(perm, perm)], tmp_path / "m1")
    m2 = write_long_matrix(ids, D2, tmp_path / "m2")
    return tmp_path, index, m1, m2


def test_matrix_reader_sorts_ids(files, make_clustered):
    _tmp, index, m1, _ = files
    ids, D = read_matrix(m1)
    assert ids == sorted(index["sequence_id"])
    np.testing.assert_allclose(D, D.T)
    _, D1 = make_clustered(n_groups=10, spread=1.5, seed=0)  # as written, in index order
    order = np.argsort(np.array(index["sequence_id"], dtype=object))
    np.testing.assert_allclose(D, D1[np.ix_(order, order)])


def test_evaluate_cli_writes_predictions_and_metrics(files):
    tmp, index, m1, m2 = files
    pred, met = tmp / "out" / "pred.parquet", tmp / "out" / "metrics.json"
    rc = _run(["evaluate", "--index", str(tmp / "index.parquet"), "--matrix", str(m1), str(m2),
               "--name", "a+b", "--classifiers", "svm_linear", "nn1", "svm_rbf_dtw",
               "--C-grid", "0.1", "1", "10", "--C-select", "inner_cv", "--step", "0.09",
               "--tag", "feature_sets=[\"a\", \"b\"]",
               "--out-predictions", str(pred), "--out-metrics", str(met)])
    assert rc == 0
    df = pd.read_parquet(pred)
    classes = sorted(index["label"].unique())
    assert list(df.columns) == ["sequence_id", "dataset", "fold", "representation", "classifier",
                                "C", "true_label", "predicted_label",
                                *[f"decision_{c}" for c in classes]]
    n_tested = int(index["fold"].notna().sum())
    assert len(df) == 3 * n_tested
    assert df["fold"].dtype == np.int32
    assert df.loc[df.classifier == "nn1", "C"].isna().all()
    assert df.loc[df.classifier != "nn1", "C"].isin([0.1, 1.0, 10.0]).all()
    assert index.loc[3, "sequence_id"] not in set(df["sequence_id"])
    # predicted label = argmax of the decision columns for the SVMs
    svm = df[df.classifier != "nn1"]
    dec = svm[[f"decision_{c}" for c in classes]].to_numpy()
    assert (np.array(classes)[dec.argmax(1)] == svm["predicted_label"]).all()
    assert read_metadata(pred)["representation"] == "a+b"
    assert pl.read_parquet(pred).height == len(df)
    n = duckdb.sql(f"select count(distinct sequence_id) from read_parquet('{pred}')").fetchall()[0]
    assert n[0] == n_tested

    m = json.loads(met.read_text())
    assert m["representation"] == "a+b" and m["dataset"] == "toy" and m["step"] == 0.09
    assert m["tags"] == {"feature_sets": ["a", "b"]}
    assert m["sequences_without_fold"] == [index.loc[3, "sequence_id"]]
    assert m["parameters"]["C_select"] == "inner_cv" and m["parameters"]["n_matrices"] == 2
    for name in ("svm_linear", "nn1", "svm_rbf_dtw"):
        block = m["classifiers"][name]
        assert set(block["accuracy_per_fold"]) == {"1", "2", "3", "4", "5"}
        sub = df[df.classifier == name]
        per_fold = sub.groupby("fold").apply(
            lambda g: (g.true_label == g.predicted_label).mean(), include_groups=False)
        assert block["accuracy_mean_of_folds"] == pytest.approx(per_fold.mean())
        assert block["accuracy_pooled"] == pytest.approx(
            (sub.true_label == sub.predicted_label).mean())
    assert set(m["classifiers"]["svm_linear"]["C_per_fold"]) == {"1", "2", "3", "4", "5"}
    assert len(m["classifiers"]["svm_rbf_dtw"]["sigma_per_fold"]["1"]) == 2
    assert 0 < m["retrieval"]["mAP"] <= 1


def test_evaluate_cli_defaults_to_the_study_protocol(files, caplog):
    """By hand, with no protocol option, ``srbp evaluate`` runs what the workflow runs."""
    tmp, _, m1, _ = files
    met = tmp / "m.json"
    with caplog.at_level(logging.INFO, logger="srbp.evaluate.command"):
        assert _run(["evaluate", "--index", str(tmp / "index.parquet"), "--matrix", str(m1),
                     "--name", "a", "--out-predictions", str(tmp / "p.parquet"),
                     "--out-metrics", str(met)]) == 0
    m = json.loads(met.read_text())
    assert list(m["classifiers"]) == ["svm_linear", "nn1", "svm_rbf_dtw"]
    assert m["parameters"]["C_select"] == "inner_cv"
    assert m["parameters"]["C_grid"] == [0.01, 0.1, 1.0, 10.0, 100.0]
    assert m["parameters"]["sigma_grid"] == [0.5, 1.0, 2.0]
    assert "the study's, as the workflow runs it" in caplog.text


def test_study_protocol_is_the_configs_default():
    """The command's defaults are the ``evaluation:`` block of the shipped configuration."""
    cfg = yaml.safe_load((Path(__file__).parents[2] / "config" / "config.yaml").read_text())
    ev = cfg["evaluation"]
    assert {
        "classifiers": ev["classifiers"],
        "C_grid": [float(c) for c in ev["C_grid"]],
        "sigma_grid": [float(s) for s in ev["sigma_grid"]],
    } == STUDY_PROTOCOL


def test_evaluate_cli_fixed_c_says_it_is_not_the_study(files, caplog):
    tmp, _, m1, _ = files
    met = tmp / "m.json"
    with caplog.at_level(logging.INFO, logger="srbp.evaluate.command"):
        assert _run(["evaluate", "--index", str(tmp / "index.parquet"), "--matrix", str(m1),
                     "--name", "a", "--classifiers", "svm_linear", "--C", "1",
                     "--out-predictions", str(tmp / "p.parquet"),
                     "--out-metrics", str(met)]) == 0
    m = json.loads(met.read_text())
    assert list(m["classifiers"]) == ["svm_linear"]
    assert m["parameters"]["C_select"] == "fixed" and m["parameters"]["C"] == 1.0
    assert set(m["classifiers"]["svm_linear"]["C_per_fold"].values()) == {1.0}
    assert "NOT the study's protocol" in caplog.text


def test_evaluate_cli_records_the_sigma_choice_and_select_reads_it(files):
    from srbp import cli
    from srbp.evaluate.selection import SELECTED

    tmp, _, m1, m2 = files
    outs = {}
    for name, extra in (("wide", ["--sigma-grid", "2", "0.5", "1"]),
                        ("median", ["--sigma-grid", "1"])):
        met = tmp / name / "metrics.json"
        assert _run(["evaluate", "--index", str(tmp / "index.parquet"), "--matrix", str(m1),
                     str(m2), "--name", name, "--classifiers", "svm_linear", "svm_rbf_dtw",
                     "--C-grid", "0.1", "1", "10", *extra,
                     "--out-predictions", str(tmp / name / "p.parquet"),
                     "--out-metrics", str(met)]) == 0
        outs[name] = met
    m = json.loads(outs["wide"].read_text())
    assert m["parameters"]["sigma_grid"] == [0.5, 1.0, 2.0]
    rbf = m["classifiers"]["svm_rbf_dtw"]
    assert rbf["parameters"]["sigma_grid"] == [0.5, 1.0, 2.0]
    folds = {"1", "2", "3", "4", "5"}
    assert set(rbf["sigma_scale_per_fold"]) == folds
    assert set(rbf["sigma_scale_per_fold"].values()) <= {0.5, 1.0, 2.0}
    for f, s in rbf["sigma_scale_per_fold"].items():
        by_sigma = rbf["inner_cv_mean_accuracy_by_sigma"][f]
        assert set(by_sigma) == {"0.5", "1.0", "2.0"}
        assert by_sigma[str(s)] == rbf["inner_cv_mean_accuracy"][f]  # the chosen width's C curve
        best = max(v for per_c in by_sigma.values() for v in per_c.values())
        assert by_sigma[str(s)][str(rbf["C_per_fold"][f])] == best
        assert len(rbf["sigma_per_fold"][f]) == 2  # one width per matrix
    lin = m["classifiers"]["svm_linear"]
    assert "sigma_scale_per_fold" not in lin and "inner_cv_mean_accuracy_by_sigma" not in lin
    base = json.loads(outs["median"].read_text())["classifiers"]["svm_rbf_dtw"]
    assert set(base["sigma_scale_per_fold"].values()) == {1.0}
    assert "inner_cv_mean_accuracy_by_sigma" not in base
    for f, s in rbf["sigma_scale_per_fold"].items():  # same medians, scaled by the chosen s
        assert rbf["sigma_per_fold"][f] == pytest.approx([s * w for w in base["sigma_per_fold"][f]])

    # the nested selection reads these metrics; its choice carries C and s
    sel = tmp / "selected.json"
    assert cli.main(["select", "--metrics", str(outs["wide"]), str(outs["median"]),
                     "--out", str(sel)]) == 0
    block = json.loads(sel.read_text())["classifiers"][SELECTED]
    for f, choice in block["choice_per_fold"].items():
        rep, clf = choice.split("/")
        src = json.loads(outs[rep].read_text())["classifiers"][clf]
        assert block["inner_score_per_fold"][f] == max(src["inner_cv_mean_accuracy"][f].values())
        params = block["chosen_parameters_per_fold"][f]
        assert params["C"] == src["C_per_fold"][f]
        if clf == "svm_rbf_dtw":
            assert params["sigma_scale"] == src["sigma_scale_per_fold"][f]
        else:
            assert "sigma_scale" not in params
    # a file that is no metrics file is refused in one line naming it, by select and report
    other = tmp / "other.json"
    other.write_text(json.dumps({"kind": "dtw_summary", "representation": "a"}))
    for argv in (["select", "--metrics", str(other), "--out", str(tmp / "s.json")],
                 ["report", "--metrics", str(other), "--out", str(tmp / "report")]):
        with pytest.raises(ConfigError, match=rf"^{other}: not a metrics file .*'dtw_summary'"):
            _cli(argv)
    other.write_text("[1]")
    with pytest.raises(ConfigError, match=rf"^{other}: not a metrics file .* \(it needs"):
        _cli(["select", "--metrics", str(other), "--out", str(tmp / "s.json")])


def _without_timing(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k != "seconds"}


def test_many_writes_each_evaluation_as_its_own_call_would(files):
    tmp, _index, m1, m2 = files
    common = ["--classifiers", "svm_linear", "nn1", "--C", "10", "--C-select", "fixed",
              "--tag", "window=4"]
    alone = {}
    for name, mats in (("a", [m1]), ("a+b", [m1, m2])):
        out = tmp / "alone" / name
        assert _run(["evaluate", "--index", str(tmp / "index.parquet"), "--matrix",
                     *map(str, mats), "--name", name, *common,
                     "--out-predictions", str(out / "p.parquet"),
                     "--out-metrics", str(out / "m.json")]) == 0
        alone[name] = out
    many = [{"name": name, "matrix": [str(m) for m in mats],
             "out_predictions": str(tmp / "many" / name / "p.parquet"),
             "out_metrics": str(tmp / "many" / name / "m.json")}
            for name, mats in (("a", [m1]), ("a+b", [m1, m2]))]
    assert _run(["evaluate", "--index", str(tmp / "index.parquet"), "--many", json.dumps(many),
                 *common]) == 0
    for name, out in alone.items():
        got = tmp / "many" / name
        assert pq.read_table(got / "p.parquet").equals(pq.read_table(out / "p.parquet"))
        assert (_without_timing(json.loads((got / "m.json").read_text()))
                == _without_timing(json.loads((out / "m.json").read_text())))
    # an item's own step and tags override --step and add to --tag
    own = [{**many[0], "step": 0.05, "tags": {"series": "paper"},
            "out_metrics": str(tmp / "own" / "m.json"),
            "out_predictions": str(tmp / "own" / "p.parquet")}]
    assert _run(["evaluate", "--index", str(tmp / "index.parquet"), "--many", json.dumps(own),
                 *common, "--step", "0.09"]) == 0
    got = json.loads((tmp / "own" / "m.json").read_text())
    assert got["step"] == 0.05 and got["tags"] == {"window": 4, "series": "paper"}
    # the same list from a file
    spec = tmp / "many.json"
    spec.write_text(json.dumps(many[:1]))
    (tmp / "many" / "a" / "m.json").unlink()
    assert _run(["evaluate", "--index", str(tmp / "index.parquet"), "--many", f"@{spec}",
                 *common]) == 0
    assert (tmp / "many" / "a" / "m.json").is_file()


@pytest.mark.parametrize(("many", "message"), [
    ("[{]", "--many: not JSON"),
    ("[]", "expected a non-empty JSON list"),
    ('[{"name": "a", "out_metrics": "m.json"}]', "item 0: missing keys ['out_predictions']"),
    ('[{"name": "a", "matrix": "m1", "out_predictions": "p", "out_metrics": "m"}]',
     "matrix must be a list of paths"),
    ('[{"name": "a", "out_predictions": "p", "out_metrics": "m", "C": 1}]',
     "unknown keys ['C']"),
    ('[{"name": "a", "matrix": ["x"], "out_predictions": "p", "out_metrics": "m"},'
     ' {"name": "b", "matrix": ["x"], "out_predictions": "p", "out_metrics": "n"}]',
     "item 1: writes p, as item 0 does"),
    ('[{"name": "a", "matrix": ["x"], "out_predictions": "p", "out_metrics": "p"}]',
     "item 0: writes p twice"),
    ('[{"name": "a", "matrix": ["x"], "out_predictions": null, "out_metrics": "m"}]',
     "item 0: out_predictions must be a non-empty string, got null"),
    ('[{"name": "a", "fold_matrices": 3, "out_predictions": "p", "out_metrics": "m"}]',
     "item 0: fold_matrices must be a non-empty string, got 3"),
    ('[{"name": "a", "matrix": 5, "out_predictions": "p", "out_metrics": "m"}]',
     "item 0: matrix must be a list of paths, got 5"),
    ('[{"name": "a", "out_predictions": "p", "out_metrics": "m"}]',
     "item 0: give matrix and/or fold_matrices"),
    ('[{"name": "a", "matrix": ["x"], "out_predictions": "p", "out_metrics": "m", '
     '"step": "9cm"}]', 'item 0: step must be a number of metres, got "9cm"'),
    ('[{"name": "a", "matrix": ["x"], "out_predictions": "p", "out_metrics": "m", '
     '"tags": [1]}]', "item 0: tags must be an object, got [1]"),
])
def test_many_rejects_bad_lists_naming_the_problem(files, capsys, many, message):
    tmp, *_ = files
    with pytest.raises(SystemExit):
        _run(["evaluate", "--index", str(tmp / "index.parquet"), "--many", many])
    assert message in capsys.readouterr().err


def test_many_excludes_the_single_evaluation_options(files):
    from srbp.errors import ConfigError

    tmp, _index, m1, _ = files
    many = json.dumps([{"name": "a", "matrix": [str(m1)], "out_predictions": "p",
                        "out_metrics": "m"}])
    with pytest.raises(ConfigError, match="--many replaces --name, --matrix"):
        _run(["evaluate", "--index", str(tmp / "index.parquet"), "--many", many,
              "--name", "a", "--matrix", str(m1)])
    with pytest.raises(ConfigError, match="give --name, --out-predictions, --out-metrics"):
        _run(["evaluate", "--index", str(tmp / "index.parquet"), "--matrix", str(m1)])
    with pytest.raises(ConfigError, match="x: give --matrix and/or --fold-matrices"):
        _run(["evaluate", "--index", str(tmp / "index.parquet"), "--name", "x",
              "--out-predictions", "p", "--out-metrics", "m"])


def test_sequences_a_matrix_excluded_are_left_out_and_recorded(tmp_path, make_clustered):
    """A matrix whose manifest records excluded sequences (no valid frame): the evaluation
    runs on the others and names them; a sequence missing without a recorded reason is
    still an error."""
    from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset

    index, D = make_clustered(n_groups=10, spread=1.5, seed=0)
    pq.write_table(pa.Table.from_pandas(index, preserve_index=False), tmp_path / "index.parquet")
    ids = list(index["sequence_id"])
    gone = {ids[4]: "jd: no valid frame (all 20 frames have NaN features)"}
    keep = [i for i, s in enumerate(ids) if s not in gone]
    seqs = [np.full((3, 1), float(k)) for k in keep]  # any sequences: distances replaced below
    out = tmp_path / "m"
    compute_matrix_dataset([ids[i] for i in keep], seqs, out, MatrixKey("jd", "d"),
                           progress=False, excluded=gone)
    for f in out.glob("*.parquet"):  # the clustered distances, same rows
        t = pq.read_table(f).to_pandas()
        pos = {s: i for i, s in enumerate(ids)}
        t["distance"] = [D[pos[q], pos[r]] for q, r in zip(t.query_id, t.reference_id,
                                                            strict=True)]
        pq.write_table(pa.Table.from_pandas(t, preserve_index=False), f)
    met = tmp_path / "out" / "metrics.json"
    args = ["evaluate", "--index", str(tmp_path / "index.parquet"), "--matrix", str(out),
            "--name", "jd", "--classifiers", "nn1", "--out-predictions",
            str(tmp_path / "out" / "p.parquet"), "--out-metrics", str(met)]
    assert _run(args) == 0
    metrics = json.loads(met.read_text())
    assert metrics["excluded_sequences"] == gone
    assert metrics["n_sequences"] == len(ids) - 1
    assert metrics["index"] == "index.parquet" and metrics["matrices"] == ["m"]
    assert "seconds" not in metrics
    # a sequence missing without a reason in the manifest is an error, as before
    man = json.loads((out / "_manifest.json").read_text())
    man["excluded"] = {}
    (out / "_manifest.json").write_text(json.dumps(man))
    with pytest.raises(ConfigError, match="distance matrix lacks 1 sequences"):
        _run(args)
