"""``srbp.runargs``: the results folder a Snakemake command line names, and the command that
builds its HTML report as it works where the run was started."""

from __future__ import annotations

import os
import shlex
from pathlib import Path

import yaml

from srbp.runargs import (
    config_overrides,
    html_report_of,
    recorded_report_command,
    report_command,
    results_of,
    snakemake_executable,
    write_run_record,
)


def _work(tmp_path: Path, **default) -> Path:
    work = tmp_path / "work"
    (work / "config").mkdir(parents=True)
    (work / "config" / "config.yaml").write_text(yaml.safe_dump({"results": None, **default}))
    (work / "cmu_pairs.yaml").write_text("datasets: {synthetic: {enabled: false}}\n")
    (work / "named.yaml").write_text("name: sbu\n")
    return work


def test_the_results_folder_of_a_command_line(tmp_path: Path, monkeypatch) -> None:
    work = _work(tmp_path)
    monkeypatch.chdir(work)
    assert results_of([]) == "results/default"
    assert results_of(["--cores", "2", "--configfile", "config/config.yaml", "cmu_pairs.yaml",
                       "-n"]) == "results/cmu_pairs"
    assert results_of(["--configfile=cmu_pairs.yaml"]) == "results/cmu_pairs"
    # the README's Dask check: its own folder, not the local run's
    assert results_of(["--config", "dask_scheduler=tcp://h:8786", "name=dask-check"]) == (
        "results/dask-check")
    assert results_of(["--configfile", "cmu_pairs.yaml", "named.yaml"]) == "results/sbu"
    assert results_of(["--config", "results=/data/out"]) == "/data/out"
    assert html_report_of(["--configfile", "cmu_pairs.yaml"]) == (
        "results/cmu_pairs/report/report.html")
    monkeypatch.chdir(tmp_path)  # another working folder: the report's path is absolute
    assert html_report_of(["-d", "work"]) == str(work / "results/default/report/report.html")
    monkeypatch.chdir(work)
    assert config_overrides(["--config", "a=1", "b=x y", "--cores", "2"]) == {"a": "1",
                                                                             "b": "x y"}
    (work / "config" / "config.yaml").write_text("results: out\n")  # an explicit folder wins
    assert results_of(["--configfile", "cmu_pairs.yaml"]) == "out"


def test_the_report_command_works_from_where_the_run_started(tmp_path: Path,
                                                             monkeypatch) -> None:
    work = _work(tmp_path)
    monkeypatch.chdir(work)
    exe = snakemake_executable()
    here = report_command("results/cmu_pairs", work / "Snakefile", [work / "cmu_pairs.yaml"],
                          {"threads": 2}, started_in=work)
    words = shlex.split(here)
    assert Path(words[0]).resolve() == Path(exe).resolve()  # by its path, never off PATH
    assert os.sep in words[0]
    assert words[1:] == ["--report", "results/cmu_pairs/report/report.html", "--configfile",
                         "cmu_pairs.yaml", "--config", "threads=2"]
    # started elsewhere (tests: -s and --directory): both named, the report path absolute
    repo = tmp_path / "repo"
    repo.mkdir()
    there = shlex.split(report_command("results/x y", repo / "Snakefile", [], {},
                                       started_in=repo))
    assert there[1:] == ["-d", str(work), "--report",
                         str(work / "results" / "x y" / "report" / "report.html")]
    elsewhere = shlex.split(report_command("r", tmp_path / "S", [], {}, started_in=repo))
    assert elsewhere[1:3] == ["-s", str(tmp_path / "S")] and "-d" in elsewhere
    write_run_record("results/cmu_pairs", here)
    assert recorded_report_command("results/cmu_pairs") == here
    assert recorded_report_command("results/none") is None
    assert os.path.isfile("results/cmu_pairs/logs/run.json")
