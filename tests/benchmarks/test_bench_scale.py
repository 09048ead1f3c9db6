"""``benchmarks/bench_scale.py``'s pure parts: the stage of an ``srbp`` process, the per-stage
figures of a run's ``benchmark:`` files with the sampled anonymous peaks, and the N x N
arrays fitted from both memory figures (and from results recorded with max_rss alone), and
the cost model's prediction (the wall time on W workers, the workers for an hour, --refit)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.bench_scale import (
    fit,
    memory_growth,
    predicted_wall,
    refit,
    stage_figures,
    stage_of,
    stage_of_command,
    workers_for,
)


@pytest.mark.parametrize(("sub", "stage"), [
    ("ingest", "ingest"), ("index", "ingest"), ("features", "features"), ("dtw", "dtw"),
    ("dtw-folds", "dtw"), ("evaluate", "evaluation"), ("select", "evaluation"),
    ("model", "models"), ("figure3", "report"), ("report", "report"),
    ("query", "query_inbox"), ("summary", "summary"),
])
def test_an_srbp_process_is_in_its_rules_stage(sub: str, stage: str) -> None:
    assert stage_of_command(["/venv/bin/python", "/venv/bin/srbp", sub, "--out", "x"]) == stage
    assert stage_of_command(["python", "-m", "srbp", sub]) == stage


def test_the_subcommands_stages_are_their_rules() -> None:
    """The rules of the workflow that run each subcommand (``workflow/rules/*.smk``)."""
    for rule, sub in [("ingest", "ingest"), ("index", "index"), ("dtw_folds", "dtw-folds"),
                      ("evaluate_representations", "evaluate"), ("select_preregistered", "select"),
                      ("model_selected", "model"), ("figure3", "figure3"),
                      ("query_inbox", "query")]:
        assert stage_of(rule) == stage_of_command(["srbp", sub]), rule


def _tsv(path: Path, seconds: float, max_rss: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"s\th:m:s\tmax_rss\tmax_vms\n{seconds}\t0:00:01\t{max_rss}\t1\n")


def test_stage_figures_join_the_benchmark_files_and_the_sampled_peaks(tmp_path: Path) -> None:
    bench = tmp_path / "benchmarks"
    _tsv(bench / "dtw" / "ntu" / "jd.tsv", 2.5, "300.5")
    _tsv(bench / "dtw_folds" / "ntu" / "srbp.tsv", 1.25, "410.0")
    _tsv(bench / "models" / "ntu" / "jd.tsv", 3.0, "-")
    sampled = {"dtw": {"processes": 2, "peak_anon_mib": 250.0},
               "summary": {"processes": 1, "peak_anon_mib": 50.0}}
    assert stage_figures(tmp_path, sampled) == {
        "dtw": {"jobs": 2, "job_seconds": 3.75, "longest_job_seconds": 2.5,
                "peak_rss_mib": 410.0, "peak_anon_mib": 250.0},
        "models": {"jobs": 1, "job_seconds": 3.0, "longest_job_seconds": 3.0,
                   "peak_rss_mib": 0.0, "peak_anon_mib": 0.0}}
    assert "peak_anon_mib" not in stage_figures(tmp_path)["dtw"]


def _rows(anon: bool) -> list[dict]:
    """Exact quadratics in MiB: anonymous 100 + 0.05 N + 2 N x N float64 arrays, max_rss
    200 + 0.1 N + 5 arrays."""
    nxn = 8 / 2**20  # MiB of one N x N float64 array, per N^2
    rows = []
    for n in (200, 300, 400, 600):
        s = {"peak_rss_mib": 200 + 0.1 * n + 5 * nxn * n * n}
        if anon:
            s["peak_anon_mib"] = 100 + 0.05 * n + 2 * nxn * n * n
        rows.append({"n": n, "stages": {"evaluation": s}})
    return rows


def test_memory_growth_fits_the_anonymous_and_the_rss_figures() -> None:
    m = memory_growth(_rows(anon=True))["evaluation"]
    assert (m["nxn_arrays"], m["nxn_arrays_rss"]) == (2.0, 5.0)
    assert m["anon"]["nxn_arrays"] == 2.0 and m["rss"]["nxn_arrays"] == 5.0
    assert m["anon"]["fixed_mib"] == 100.0 and m["rss"]["fixed_mib"] == 200.0
    assert m["anon"]["mib_per_1000_sequences"] == 50.0
    assert m["rss"]["mib_per_1000_sequences"] == 100.0
    assert m["anon"]["peak_mib_at_largest_n"] == round(100 + 30 + 2 * 8 * 600**2 / 2**20, 1)


def test_memory_growth_of_runs_without_the_anonymous_figure_is_max_rss_only() -> None:
    m = memory_growth(_rows(anon=False))["evaluation"]
    assert set(m) == {"nxn_arrays_rss", "rss"} and m["nxn_arrays_rss"] == 5.0
    assert memory_growth(_rows(anon=True)[:2]) == {}  # fewer than three N: no fit


def _stage(t: float, jobs: int, longest: float | None = None) -> dict:
    out = {"predicted_job_seconds": t, "jobs_at_largest_n": jobs}
    return out if longest is None else {**out, "predicted_longest_job_seconds": longest}


def test_the_prediction_spreads_the_stages_and_finds_the_workers_for_an_hour() -> None:
    """DTW / W, the models over their 4 jobs, the report whole; the floor is what no number
    of workers removes, and the fewest workers under the target are found exactly."""
    model = {"dtw": _stage(36_000.0, 3), "models": _stage(4_000.0, 4),
             "report": _stage(100.0, 2)}
    assert predicted_wall(model, 2) == 18_000.0 + 2_000.0 + 100.0
    assert predicted_wall(model, 16) == 2_250.0 + 1_000.0 + 100.0
    assert predicted_wall(model, None) == 1_100.0
    # 36,000 / W + 1,100 <= 3,600  <=>  W >= 14.4
    assert workers_for(model, 3_600) == 15
    assert workers_for(model, 1_000) is None
    # a models job of 1,600 s out of 4,000: the floor is it, not 4,000 / 4
    model["models"] = _stage(4_000.0, 4, longest=1_600.0)
    assert predicted_wall(model, None) == 1_700.0
    assert predicted_wall(model, 2) == 18_000.0 + 2_000.0 + 100.0
    assert predicted_wall(model, 3) == 12_000.0 + 1_600.0 + 100.0  # 1,600 > 4,000 / 3
    assert predicted_wall(model, 16) == 2_250.0 + 1_600.0 + 100.0
    # 36,000 / W + 1,700 <= 3,600  <=>  W >= 18.9
    assert workers_for(model, 3_600) == 19


def test_the_longest_job_keeps_its_share_of_the_stage() -> None:
    """The longest job's share at the largest N scales with the stage; runs recorded without
    it count the jobs as equal."""
    runs = [{"n": n, "stages": {"models": {"job_seconds": 4e-4 * n * n, "jobs": 4,
                                           "longest_job_seconds": 2e-4 * n * n}}}
            for n in (500, 1000)]
    m = fit(runs, 2000)["stages"]["models"]
    assert m["longest_job_share"] == 0.5
    assert m["predicted_job_seconds"] == 1600.0 and m["predicted_longest_job_seconds"] == 800.0
    for r in runs:
        del r["stages"]["models"]["longest_job_seconds"]
    m = fit(runs, 2000)["stages"]["models"]
    assert m["longest_job_share"] == 0.25 and m["predicted_longest_job_seconds"] == 400.0


def test_refit_recomputes_the_model_from_the_recorded_runs(tmp_path: Path) -> None:
    runs = [{"n": n, "stages": {"dtw": {"job_seconds": 1e-4 * n * n, "jobs": 3},
                                "report": {"job_seconds": 10.0, "jobs": 2}}}
            for n in (500, 1000, 2000)]
    src = tmp_path / "scale.json"
    src.write_text(json.dumps({"runs": runs, "model": {"stale": True}, "date": "d"}))
    out = tmp_path / "refit.json"
    assert refit(src, 8000, out) == 0
    got = json.loads(out.read_text())
    assert got["runs"] == runs and got["date"] == "d"
    assert got["model"] == fit(runs, 8000)
    dtw = got["model"]["stages"]["dtw"]
    assert dtw["exponent_largest"] == 2.0 and dtw["predicted_job_seconds"] == 6400.0
    assert got["model"]["floor_seconds"] == 10.0
    # 6,400 / W + 10 <= 3,600 from W = 2
    assert got["model"]["workers_for_target"] == 2
    assert got["model"]["workers_for_target_text"] == "2 workers"
    for r in runs:  # one model job of 1e-4 N^2 s: 6,400 s at N = 8,000, on any cluster
        r["stages"]["models"] = {"job_seconds": 1e-4 * r["n"] ** 2, "jobs": 1}
    late = fit(runs, 8000)
    assert late["floor_seconds"] == 6410.0 and late["workers_for_target"] is None
    assert late["workers_for_target_text"] == "none: the floor is above 1 h"
