"""The results layout: one definition of every path under a results folder."""

from __future__ import annotations

from pathlib import Path

from srbp.io.lock import results_lock_target
from srbp.layout import Layout


def test_every_path_of_the_layout() -> None:
    lay = Layout("results")
    assert lay.frames("sbu", "s01s02") == "results/frames/sbu/s01s02.parquet"
    assert lay.index("sbu") == "results/index/sbu.parquet"
    assert lay.feature_sets("sbu") == "results/features/sbu"
    assert lay.features("sbu", "jd") == "results/features/sbu/jd"
    assert lay.feature_file("sbu", "jd", "s01s02") == "results/features/sbu/jd/s01s02.parquet"
    assert lay.matrix("sbu", "jd.unordered.w3") == "results/dtw/sbu/jd.unordered.w3"
    assert lay.matrix("sbu", "srbp_tw", foldwise=True) == "results/dtw_folds/sbu/srbp_tw"
    assert lay.evaluation("sbu", "jd", "metrics") == "results/eval/sbu/jd/metrics.json"
    assert lay.evaluation("sbu", "jd", "predictions") == "results/eval/sbu/jd/predictions.parquet"
    assert lay.selection("sbu", "selected") == "results/eval/sbu/selected.json"
    assert lay.models("sbu") == "results/models/sbu"
    assert lay.model("sbu", "jd") == "results/models/sbu/jd"
    assert lay.queries() == "results/queries"
    assert lay.answers("new", "sbu") == "results/queries/new/sbu.parquet"
    assert lay.dtw_cache("sbu", "jd") == "results/cache/dtw/sbu/jd"
    assert lay.features_cache("sbu", "jd") == "results/cache/features/sbu/jd"
    assert lay.answers_copy("new", "sbu") == "results/cache/queries/new/sbu.parquet"
    assert lay.library_cache("sbu") == "results/cache/query/sbu"
    assert lay.report_dir() == "results/report"
    assert lay.report("table1.csv") == "results/report/table1.csv"
    assert lay.logs() == "results/logs"
    assert lay.log("dtw", "sbu", "jd") == "results/logs/dtw/sbu/jd.log"
    assert lay.log("report", "report") == "results/logs/report/report.log"
    assert lay.benchmarks() == "results/benchmarks"
    assert lay.benchmark("evaluate_combinations", "sbu") == (
        "results/benchmarks/evaluate_combinations/sbu.tsv")
    assert lay.run_lock() == "results/srbp-run"
    assert results_lock_target("results") == Path("results/srbp-run")


def test_parts_are_joined_as_given_so_wildcard_patterns_pass_through() -> None:
    """Snakemake rules give wildcard patterns as parts; a root is not normalised."""
    lay = Layout("/tmp/res with space")
    assert lay.matrix("{dataset}", "{matrix}") == "/tmp/res with space/dtw/{dataset}/{matrix}"
    assert lay.log("evaluate_sweep", "{dataset}", "{point}") == (
        "/tmp/res with space/logs/evaluate_sweep/{dataset}/{point}.log")
    assert Layout("out/").index("x") == "out//index/x.parquet"


def test_every_study_has_its_own_results_folder(tmp_path: Path) -> None:
    from srbp.layout import DEFAULT_RESULTS, results_folder, study_name

    assert study_name([]) == "default" and DEFAULT_RESULTS == "results/default"
    assert study_name(["config/config.yaml"]) == "default"  # the workflow's own file
    assert study_name(["config/config.yaml", "config/cmu_pairs.yaml"]) == "cmu_pairs"
    assert study_name([tmp_path / "my-sbu.yaml", "my inbox.yml"]) == "my-sbu+my_inbox"
    assert study_name(["a.yaml", "a.yaml"]) == "a"
    work = tmp_path / "w"
    assert study_name([work / "config" / "config.yaml", work / "b.yaml"], work) == "b"
    assert results_folder({"results": None, "name": None}) == "results/default"
    assert results_folder({}, ["config/cmu_pairs.yaml"]) == "results/cmu_pairs"
    assert results_folder({"name": "sbu"}, ["x.yaml"]) == "results/sbu"  # name: wins
    assert results_folder({"results": "/data/out", "name": "sbu"}) == "/data/out"  # results: too
    lay = Layout("results/sbu")
    assert lay.html_report() == "results/sbu/report/report.html"
    assert lay.run_record() == "results/sbu/logs/run.json"
