"""The whole workflow, end to end, as a real Snakemake run on a small synthetic configuration
(the session's shared study :func:`tests.conftest.small_study`, read by every test here;
those that write or rerun work on a copy of it)."""

from __future__ import annotations

import json
from pathlib import Path

import duckdb
import pandas as pd
import polars as pl
import pytest
import yaml

from tests.studies import REPO, SMALL, Study
from tests.test_readme import run_readme_examples
from tests.warm_jobs import warm_srbp

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("small_study")]

def _log_json(path: Path) -> dict:
    """The JSON summary a stage prints as the last line of its log."""
    return json.loads(path.read_text().strip().splitlines()[-1])


def test_the_run_ends_with_where_the_results_are_and_writes_the_report(
        small_study: Study) -> None:
    # the end of the run on the terminal: where the results are, Table 1, the warnings
    terminal = small_study.stdout + small_study.stderr
    assert "srbp: the study's results are in results/" in terminal
    assert "results/report/summary.md" in terminal and "Table 1, classifier svm_linear" in terminal
    assert "Warnings in the job logs" in terminal or "No warnings in the job logs" in terminal
    run_log = "".join(p.read_text() for p in small_study.path(".snakemake/log").glob("*.log"))
    assert "this run uses the embedded synthetic dataset only" in run_log
    assert "to add SBU, download its release and set datasets.sbu.root" in run_log
    report = small_study.path("results/report")
    for name in ("summary.md", "table1.md", "table1.csv", "predictions.parquet",
                 "figure2_accuracy_vs_step.png", "figure3_ratios.csv",
                 "confusion_synthetic_jd.png", "figure3_sequence_srbp_limb.png"):
        assert (report / name).is_file(), name
    table = pd.read_csv(report / "table1.csv")
    assert {"jd", "srbp_paper", "jd+srbp_paper"} <= set(table["representation"])
    assert "synthetic" in (report / "summary.md").read_text()


def test_analysts_readers_on_the_real_outputs(small_study: Study) -> None:
    res = small_study.path("results")
    report = res / "report"
    pred = pl.read_parquet(report / "predictions.parquet")
    assert set(pred["classifier"].unique()) == {"svm_linear", "nn1", "svm_rbf_dtw"}
    assert pred.filter(pl.col("representation") == "jd").height == 3 * 40
    jd = res / "dtw" / "synthetic" / "jd"
    n_pairs = duckdb.sql(f"select count(*) from read_parquet('{jd}/*.parquet')").fetchall()
    assert n_pairs == [(40 * 40,)]
    feats = pd.read_parquet(res / "features" / "synthetic" / "srbp_limb")
    assert feats.shape[1] == 2 + 36 and feats["sequence_id"].nunique() == 40
    # the batched evaluation of the paper's representation still carries its step (Figure 2)
    paper = json.loads((res / "eval" / "synthetic" / "srbp_paper" / "metrics.json").read_text())
    assert paper["step"] == 0.09 and paper["tags"] == {"series": "srbp_paper"}
    fig2 = pd.read_csv(report / "figure2.csv")
    assert sorted(fig2["step"].unique()) == [0.09, 0.15]


def test_sweep_points_and_a_transformed_representation(small_study: Study) -> None:
    res = small_study.path("results")
    # the C sweep point's job evaluated every main representation, each in its own files
    ev = res / "eval" / "synthetic"
    for name in ("jd", "srbp_paper", "jd+srbp_paper"):
        point = json.loads((ev / f"{name}.C1" / "metrics.json").read_text())
        assert point["representation"] == f"{name}.C1"
        assert point["parameters"]["C_select"] == "fixed" and point["parameters"]["C"] == 1.0
        window = json.loads((ev / f"{name}.w4" / "metrics.json").read_text())
        assert window["tags"] == {"window": 4}
    metrics = json.loads((res / "eval" / "synthetic" / "jd.C1" / "metrics.json").read_text())
    assert metrics["classifiers"]["svm_linear"]["C_per_fold"] == {str(f): 1.0 for f in range(1, 6)}
    # the fixed-C sweep still chooses the RBF width multiplier by inner CV
    rbf = metrics["classifiers"]["svm_rbf_dtw"]
    assert set(rbf["sigma_scale_per_fold"].values()) <= {0.5, 1.0, 2.0}
    assert set(rbf["inner_cv_mean_accuracy_by_sigma"]["1"]) == {"0.5", "1.0", "2.0"}
    # a transformed representation: its own matrix, keyed apart from the untransformed join
    logged = _log_json(res / "logs" / "dtw" / "synthetic" / "srbp_paper_log.log")
    plain = _log_json(res / "logs" / "dtw" / "synthetic" / "srbp_paper.log")
    assert logged["transforms"] == ["none", "log1p"] and plain["transforms"] == ["none", "none"]
    assert logged["params_digest"] != plain["params_digest"]
    selected = json.loads((res / "eval" / "synthetic" / "selected.json").read_text())
    assert {"jd+srbp_paper_log/svm_rbf_dtw", "srbp_paper_log/svm_linear"} <= set(
        selected["candidates"])


def test_the_readme_examples_on_the_run(small_study: Study, tmp_path: Path) -> None:
    """The examples of the README and the manual (tests/test_readme.py), run in a copy of the
    run's folder (their srbp commands warm, tests.warm_jobs)."""
    workflow = small_study.copy(tmp_path / "work")
    res = workflow.path("results")
    # the README's examples read the default study's folder, results/default: this study's
    (res / "default").symlink_to(".", target_is_directory=True)
    with warm_srbp() as env:
        ns = run_readme_examples(workflow.workdir, env)
    assert ns["pos"].ndim == 4 and ns["pos"].shape[1:] == (2, 15, 3)
    assert ns["D"].shape == (4, 4) and not ns["nearest"].empty
    by_hand = json.loads(workflow.path("by_hand/jd.json").read_text())
    ran = json.loads((res / "eval" / "synthetic" / "jd" / "metrics.json").read_text())
    for clf, block in ran["classifiers"].items():  # by hand = the study's protocol
        assert by_hand["classifiers"][clf]["accuracy_per_fold"] == block["accuracy_per_fold"]
    assert workflow.path("by_hand/hugging.png").is_file()
    assert workflow.path("by_hand/punching.gif").is_file()
    assert len(list(workflow.path("by_hand/jd_vel").glob("*.parquet"))) == 5
    answers = pd.read_parquet(workflow.path("by_hand/answers.parquet"))  # srbp query --frames
    nearest = answers[answers["rank"] == 1]
    assert len(nearest) == 8 and (nearest["distance"] == 0.0).all()
    assert (nearest["sequence_id"] == nearest["capture"]).all()

    # complete: nothing to do (the examples wrote under by_hand/ only)
    assert workflow.dry_run_jobs() == {}


def test_the_html_report_has_the_figures_and_their_captions(
        small_study: Study, tmp_path: Path) -> None:
    workflow = small_study.copy(tmp_path / "work")
    workflow.run("--report", "report.html")
    html = workflow.path("report.html").read_text()
    for text in ("figure3_sequence_srbp_limb.png", "figure2_accuracy_vs_step.png",
                 "ordered by class with the class blocks", "Table 1", "sweeps.md",
                 "against the Sakoe-Chiba DTW window"):
        assert text in html, text


def test_the_models_load_with_their_digests_checked(small_study: Study) -> None:
    """The main evaluations' models and the selection's winner."""
    from srbp.query import model as qm

    res = small_study.path("results")
    selected = json.loads((res / "eval" / "synthetic" / "selected.json").read_text())
    for name in ("jd", "srbp_paper", "jd+srbp_paper", "selected"):
        m = qm.load(res / "models" / "synthetic" / name)
        assert m.meta["people"] == "ordered" and len(m.training_ids) == 40, name
    winner = qm.load(res / "models" / "synthetic" / "selected").meta["selection"]
    assert winner["evaluation"] in {c.rsplit("/", 1)[0] for c in selected["candidates"]}


def test_what_a_change_of_the_config_reruns(small_study: Study, tmp_path: Path) -> None:
    """Each change runs only its own jobs (dry runs), then a new capture group reuses old work
    (a real run), in a copy of the run's folder."""
    workflow = small_study.copy(tmp_path / "work")
    res = workflow.path("results")
    assert workflow.dry_run_jobs() == {}  # the copy is up to date
    # one more sweep value runs only its own chain
    workflow.configure(**{**SMALL, "sweeps": {**SMALL["sweeps"], "step": [0.09, 0.15, 0.12]}})
    assert workflow.dry_run_jobs() == {
        "features": 1, "dtw": 1, "evaluate": 1, "select": 1, "model_selected": 1, "report": 1,
        "all": 1,
    }

    # one more fixed C: one sweep-point job for all main representations, then the report
    workflow.configure(**{**SMALL, "sweeps": {**SMALL["sweeps"], "C": [1.0, 10.0]}})
    assert workflow.dry_run_jobs() == {"evaluate_sweep": 1, "report": 1, "all": 1}
    # one more window: that window's matrices of the main representations, one sweep job, and
    # the nested selection (window points choose C by inner CV, so they are candidates)
    workflow.configure(**{**SMALL, "sweeps": {**SMALL["sweeps"], "window": [4, 8]}})
    assert workflow.dry_run_jobs() == {"dtw": 2, "evaluate_sweep": 1, "select": 1,
                                       "model_selected": 1, "report": 1, "all": 1}

    # one more representation: its matrix, then the batch of representations (one process for
    # all of them), the selection and the report; the combinations' batch is untouched
    base = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    reps = {**base["representations"], "jd_copy": {"features": ["jd"]}}
    workflow.configure(**{**SMALL, "representations": reps})
    assert workflow.dry_run_jobs() == {"dtw": 1, "evaluate_representations": 1, "select": 1,
                                       "model_selected": 1, "report": 1, "all": 1}

    # a new capture group: its ingest, then every aggregate, but old work is reused
    grown = {**SMALL, "datasets": {"synthetic": {**SMALL["datasets"]["synthetic"], "n_sets": 6}}}
    workflow.configure(**grown)
    jobs = workflow.dry_run_jobs()
    assert jobs["ingest"] == 1 and jobs["index"] == 1
    workflow.run()
    log = (res / "logs" / "features" / "synthetic" / "srbp_limb.log").read_text()
    assert log.count(": reused ") == 5
    dtw = _log_json(res / "logs" / "dtw" / "synthetic" / "jd.log")
    n_old, n_new = 40, 8
    assert dtw["evaluations"] == n_new * n_old + n_new * (n_new - 1) // 2
    assert workflow.dry_run_jobs() == {}
