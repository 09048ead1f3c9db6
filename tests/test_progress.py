"""``srbp.progress``: the terminal of ``tasks.py reproduce`` and ``srbp run``, one line per
finished job with a live count, fed Snakemake's own log records."""

from __future__ import annotations

import io
import logging
from pathlib import Path
from types import SimpleNamespace

from snakemake_interface_logger_plugins.common import LogEvent

from srbp.progress import LogHandler, progress_line, register


def _record(msg: str | None, level: int = logging.INFO, **extra) -> logging.LogRecord:
    rec = logging.LogRecord("snakemake", level, __file__, 1, msg, (), None)
    rec.__dict__.update(extra)
    return rec


def _handler(dryrun: bool = False) -> tuple[LogHandler, io.StringIO]:
    h = LogHandler(SimpleNamespace(dryrun=dryrun, quiet=set(), printshellcmds=False), None)
    h.stream = io.StringIO()
    return h, h.stream


def _job(h: LogHandler, jobid: int, rule: str, t: float, **wildcards) -> None:
    rec = _record(f" Rule: {rule}", event=LogEvent.JOB_INFO, jobid=jobid, rule_name=rule,
                  wildcards=wildcards, log=[])
    rec.created = t
    h.handle(rec)
    h.handle(_record("Shell command: srbp ...", event=LogEvent.SHELLCMD, shellcmd="srbp"))


def _finish(h: LogHandler, jobid: int, t: float, done: int, total: int) -> None:
    rec = _record(f"Finished jobid: {jobid}", event=LogEvent.JOB_FINISHED, job_id=jobid)
    rec.created = t
    h.handle(rec)
    h.handle(_record(None, event=LogEvent.PROGRESS, done=done, total=total))


def test_one_line_per_finished_job_with_the_count(tmp_path: Path) -> None:
    h, out = _handler()
    for text in ("Building DAG of jobs...", "Using shell: /usr/bin/bash", "Provided cores: 2",
                 "Select jobs to execute...", "Execute 1 jobs..."):
        h.handle(_record(text))
    h.handle(_record("Job stats:\njob  count\n...", event=LogEvent.RUN_INFO,
                     stats={"ingest": 10, "total": 12}))
    _job(h, 3, "features", 100.0, dataset="synthetic", fset="srbp_limb")
    _job(h, 5, "index", 100.5, dataset="synthetic")
    _finish(h, 5, 101.0, 1, 12)
    _finish(h, 3, 103.14, 2, 12)
    h.handle(_record("dataset 'sbu' is not used: datasets.sbu.root is not set",
                     logging.WARNING))
    h.handle(_record("Complete log: .snakemake/log/x.snakemake.log"))
    assert out.getvalue().splitlines() == [
        "12 jobs to run",
        "[ 1/12] index synthetic  0.5 s",
        "[ 2/12] features synthetic srbp_limb  3.1 s",
        "dataset 'sbu' is not used: datasets.sbu.root is not set",
        "Complete log: .snakemake/log/x.snakemake.log"]
    assert progress_line(7, 7, "report", 0.04) == "[7/7] report  0.0 s"


def test_a_failed_job_is_printed_in_full_with_its_log(tmp_path: Path) -> None:
    h, out = _handler()
    log = tmp_path / "dtw.log"
    log.write_text("".join(f"line {k}\n" for k in range(100)) + "srbp dtw: error: bad tile\n")
    _job(h, 7, "dtw", 1.0, dataset="sbu", matrix="jd")
    h.handle(_record("Error in rule dtw, jobid: 7", logging.ERROR, event=LogEvent.JOB_ERROR,
                     rule_name="dtw", rule_msg=None, jobid=7, input=["a"],
                     output=["results/dtw/sbu/jd"], log=[str(log)], conda_env=None,
                     container_img=None, aux={}, indent=False, shellcmd="srbp dtw ..."))
    h.handle(_record("Exiting because a job execution failed.", logging.ERROR))
    text = out.getvalue()
    assert "Error in rule dtw:" in text and "results/dtw/sbu/jd" in text
    assert f"--- last 40 lines of {log} ---" in text and "srbp dtw: error: bad tile" in text
    assert "line 61\n" in text and "line 60\n" not in text
    assert text.rstrip().endswith("Exiting because a job execution failed.")


def test_a_dry_run_shows_the_job_table_once() -> None:
    h, out = _handler(dryrun=True)
    table = "Job stats:\njob      count\n-------  -------\ningest   2\ntotal    2"
    for _ in range(2):
        h.handle(_record(table, event=LogEvent.RUN_INFO, stats={"ingest": 2, "total": 2}))
    h.handle(_record("This was a dry-run (flag -n). The order of jobs does not reflect ..."))
    assert out.getvalue() == table + "\nThis was a dry-run (flag -n). The order of jobs " \
                                      "does not reflect ...\n"


def test_the_plugin_registers_with_snakemake() -> None:
    from snakemake_interface_logger_plugins.registry import LoggerPluginRegistry

    register()
    register()  # once
    assert LoggerPluginRegistry().is_installed("srbp")
