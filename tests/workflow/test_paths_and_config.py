"""Real Snakemake runs: a results path with spaces, no activated venv, empty sweeps, typos."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

from tests.studies import TEST_CONFIG, Workflow

pytestmark = pytest.mark.slow


def test_results_path_with_spaces_without_an_activated_venv(tmp_path: Path) -> None:
    """Issue 14.3 and issue 10.5: every rule runs (the .test config), every output lands inside
    the results path."""
    outside = tmp_path / "out"
    outside.mkdir()
    results = outside / "res with space"
    wf = Workflow(tmp_path / "work")
    wf.configure(TEST_CONFIG, results=str(results))
    # as a new user runs it: .venv/bin/snakemake (the default of Workflow.run) with the
    # venv's bin/ not on PATH
    env = {k: v for k, v in os.environ.items() if k != "VIRTUAL_ENV"}
    env["PATH"] = "/usr/bin:/bin"
    res = wf.run(env=env)
    jobs = Workflow.job_counts(res.stderr)
    for rule in ("ingest", "index", "features", "dtw", "dtw_folds", "evaluate",
                 "evaluate_representations", "evaluate_combinations", "evaluate_sweep",
                 "select", "model", "model_selected", "figure3", "report"):
        assert jobs.get(rule), rule
    assert sorted(p.name for p in outside.iterdir()) == ["res with space"]
    assert sorted(p.name for p in wf.workdir.iterdir()) == [".snakemake", "config"]
    assert (results / "report" / "table1.csv").is_file()
    assert (results / "report" / "figure2_accuracy_vs_step.png").is_file()
    assert (results / "dtw_folds" / "synthetic" / "tw").is_dir()

    # Issue 14.8: every sweep empty (valid per the schema): the report is rewritten, no
    # Figure 2 is declared, table1.csv and summary.md stay
    before = (results / "report" / "table1.csv").stat().st_mtime_ns
    wf.configure(TEST_CONFIG, sweeps={"step": [], "C": [], "window": []}, results=str(results))
    jobs = wf.dry_run_jobs()
    assert jobs.get("report") == 1 and "evaluate_sweep" not in jobs
    wf.run(env=env)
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
