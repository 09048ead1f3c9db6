"""Real Snakemake runs: a results path with spaces, no activated venv, the .test config,
empty sweeps, typos."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from tests.studies import TEST_CONFIG, Study, Workflow

pytestmark = pytest.mark.slow


#: every rule of the workflow but the inbox's (query_inbox)
EVERY_RULE = ("ingest", "index", "features", "dtw", "dtw_folds", "evaluate",
              "evaluate_representations", "evaluate_combinations", "evaluate_sweep", "select",
              "model", "model_selected", "figure3", "report")


@pytest.mark.xdist_group("small_study_elsewhere")
def test_results_path_with_spaces_without_an_activated_venv(small_study_elsewhere: Study) -> None:
    """Issue 14.3 and issue 10.5: every rule runs, every output lands inside the results path
    (the shared run as a new user runs it: .venv/bin/snakemake with the venv's bin/ not on
    PATH, each job the srbp console script)."""
    wf, results = small_study_elsewhere.workflow, small_study_elsewhere.results
    outside = results.parent
    jobs = Workflow.job_counts(small_study_elsewhere.stderr)
    for rule in EVERY_RULE:
        assert jobs.get(rule), rule
    assert sorted(p.name for p in outside.iterdir()) == ["res with space"]
    assert sorted(p.name for p in wf.workdir.iterdir()) == [".snakemake", "config"]
    layout = small_study_elsewhere.layout
    assert Path(layout.report("table1.csv")).is_file()
    assert Path(layout.report("figure2_accuracy_vs_step.png")).is_file()
    assert Path(layout.matrix("synthetic", "srbp_paper_trainweighted", foldwise=True)).is_dir()


def test_the_test_config_runs_every_rule_then_with_every_sweep_empty(tmp_path: Path) -> None:
    """The .test config (a results path with spaces): every rule runs. Issue 14.8: then every
    sweep empty (valid per the schema): the report is rewritten, no Figure 2 is declared,
    table1.csv and summary.md stay."""
    results = tmp_path / "out" / "res with space"
    wf = Workflow(tmp_path / "work")
    wf.configure(TEST_CONFIG, results=str(results))
    jobs = Workflow.job_counts(wf.run().stderr)
    for rule in EVERY_RULE:
        assert jobs.get(rule), rule
    assert (results / "dtw_folds" / "synthetic" / "tw").is_dir()
    before = (results / "report" / "table1.csv").stat().st_mtime_ns
    wf.configure(TEST_CONFIG, sweeps={"step": [], "C": [], "window": []}, results=str(results))
    jobs = wf.dry_run_jobs()
    assert jobs.get("report") == 1 and "evaluate_sweep" not in jobs
    wf.run()
    table = results / "report" / "table1.csv"
    assert table.stat().st_mtime_ns > before
    assert set(pd.read_csv(table)["representation"]) >= {"jd", "srbp_paper", "jd+tw"}
    assert (results / "report" / "summary.md").is_file()
    assert wf.dry_run_jobs() == {}


@pytest.mark.parametrize(("change", "message"), [
    ({"result": "/elsewhere"}, "'result' was unexpected"),
    ({"datasets": {"synthetic": {"n_set": 3}}},
     "datasets.synthetic: unknown setting(s) n_set for kind 'synthetic'"),
    ({"sweeps": {"step": [0.1], "stepp": [0.2]}}, "'stepp' was unexpected"),
])
def test_unknown_config_keys_are_config_errors(workflow: Workflow, change, message) -> None:
    """Issue 14.7: a typo of a key is a clear error at validation, not silently ignored."""
    workflow.configure(**change)
    res = workflow.run("-n", check=False)
    assert res.returncode != 0
    assert message in res.stderr + res.stdout
