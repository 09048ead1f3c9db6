"""A Snakemake logger plugin for the terminal: one line per finished job, with a live count.

    python -m srbp.progress [SNAKEMAKE ARGUMENTS ...]   # what tasks.py reproduce and srbp run run

runs Snakemake (``snakemake.cli.main``) with this module registered as the logger plugin
``srbp`` (Snakemake 9's logger-plugin interface, ``snakemake-interface-logger-plugins``;
registered in the process, so that it works from an editable install, which plugin discovery
does not see) and ``--logger srbp``. Instead of Snakemake's five or more lines per job
(a timestamp, the job header with every input and output, the shell command, ``Finished
jobid``, ``N of M steps``) the terminal shows:

* one line when the run starts: ``61 jobs to run``;
* one line per finished job: ``[12/61] features synthetic srbp_limb  3.1 s`` (the count of
  finished jobs and of all jobs, the rule, its wildcard values, the job's wall time);
* every warning and error in full, and for a failed job Snakemake's error block and the last
  :data:`LOG_TAIL` lines of each of the job's logs;
* ``Nothing to be done``, ``Complete log(s): …`` and Snakemake's other closing lines.

The line Snakemake prints (outside its logger) when it reads the workflow's profile
(``profiles/default``) is left out.

A dry run (``-n``) prints Snakemake's job table once. Everything else stays in Snakemake's
log (``.snakemake/log/``) and each job's log.
"""

from __future__ import annotations

import contextlib
import io
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from snakemake_interface_logger_plugins.base import LogHandlerBase
from snakemake_interface_logger_plugins.common import LogEvent

#: the plugin's name (``--logger srbp``)
NAME = "srbp"
#: lines of a failed job's log printed under its error
LOG_TAIL = 40
#: the end of the line Snakemake prints when it reads a profile (left out)
PROFILE_LINE_END = "for setting default command line arguments."
#: Snakemake messages without an event that are printed (their beginnings)
KEPT_INFO = ("Nothing to be done", "Complete log", "This was a dry-run", "Unlock",
             "Would remove", "Removing ", "Touching ", "Report created", "Building report")


def job_label(rule: str, wildcards: dict[str, Any] | None) -> str:
    """``rule`` and its wildcard values, space-separated (``features synthetic jd``)."""
    return " ".join([rule, *(str(v) for v in (wildcards or {}).values())])


def progress_line(done: int, total: int, label: str, seconds: float) -> str:
    """``[ 3/61] features synthetic jd  3.1 s`` (the count as wide as the total)."""
    width = len(str(total))
    return f"[{done:>{width}}/{total}] {label}  {seconds:.1f} s"


def log_tail(path: str | Path, n: int = LOG_TAIL) -> list[str]:
    """The last ``n`` lines of a job's log (none when it cannot be read)."""
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except OSError:
        return []
    return lines[-n:]


class LogHandler(LogHandlerBase):
    """The terminal of :mod:`srbp.progress` (writes to stderr, as Snakemake does)."""

    def __post_init__(self) -> None:
        self.stream: TextIO = sys.stderr
        #: jobid -> (label, start time in s, log files)
        self.jobs: dict[int, tuple[str, float, list[str]]] = {}
        #: finished jobs waiting for the count that follows them: (label, seconds)
        self.finished: list[tuple[str, float]] = []
        self.table_shown = False

    @property
    def writes_to_stream(self) -> bool:
        return True

    @property
    def writes_to_file(self) -> bool:
        return False

    @property
    def has_filter(self) -> bool:
        return True

    @property
    def has_formatter(self) -> bool:
        return True

    @property
    def needs_rulegraph(self) -> bool:
        return False

    def _print(self, text: str) -> None:
        self.stream.write(text.rstrip("\n") + "\n")
        self.stream.flush()

    def emit(self, record: logging.LogRecord) -> None:
        """One record of Snakemake's logger: printed, counted or dropped (module docstring)."""
        try:
            self._emit(record)
        except Exception:  # never let the terminal stop the run
            self.handleError(record)

    def _emit(self, record: logging.LogRecord) -> None:
        event = getattr(record, "event", None)
        if event == LogEvent.JOB_INFO:
            self.jobs[record.jobid] = (job_label(record.rule_name, record.wildcards),
                                       record.created, list(record.log or []))
        elif event == LogEvent.JOB_FINISHED:
            label, start, _ = self.jobs.pop(record.job_id, (f"job {record.job_id}",
                                                            record.created, []))
            self.finished.append((label, record.created - start))
        elif event == LogEvent.PROGRESS:
            first = record.done - len(self.finished) + 1
            for k, (label, seconds) in enumerate(self.finished):
                self._print(progress_line(first + k, record.total, label, seconds))
            self.finished.clear()
        elif event == LogEvent.RUN_INFO:
            self._run_info(record)
        elif event in (LogEvent.JOB_ERROR, LogEvent.GROUP_ERROR):
            self._job_error(record)
        elif event in (LogEvent.SHELLCMD, LogEvent.WORKFLOW_STARTED, LogEvent.RESOURCES_INFO,
                       LogEvent.RULEGRAPH, LogEvent.DEBUG_DAG, LogEvent.JOB_STARTED,
                       LogEvent.GROUP_INFO):
            return
        elif record.levelno >= logging.WARNING:
            self._print(record.getMessage())
        elif record.levelno == logging.INFO and record.msg is not None:
            text = record.getMessage().strip()
            if text.startswith(KEPT_INFO):
                self._print(text)

    def _run_info(self, record: logging.LogRecord) -> None:
        """The job table: once in full in a dry run, else its total in one line."""
        if self.table_shown:
            return
        self.table_shown = True
        if self.common_settings.dryrun:
            self._print(record.getMessage())
            return
        total = (getattr(record, "stats", None) or {}).get("total")
        self._print(f"{total} jobs to run" if total is not None else record.getMessage())

    def _job_error(self, record: logging.LogRecord) -> None:
        """A failed job: Snakemake's error block, then the end of each of its logs."""
        from snakemake.logging import DefaultFormatter

        self._print(DefaultFormatter(self.common_settings.quiet).format(record))
        for path in getattr(record, "log", None) or []:
            tail = log_tail(path)
            if tail:
                self._print(f"--- last {len(tail)} lines of {path} ---")
                self._print("\n".join(tail))
                self._print("---")


def register() -> None:
    """Register this module as Snakemake's logger plugin :data:`NAME` (once per process)."""
    from snakemake_interface_logger_plugins.registry import LoggerPluginRegistry

    LoggerPluginRegistry().register_plugin(NAME, sys.modules[__name__])


def _parse(argv: list[str]):
    """Snakemake's ``parse_args``, minus the line it prints (not through its logger) when it
    reads the workflow's profile; anything else it prints is passed on."""
    from snakemake.cli import parse_args

    printed = io.StringIO()
    try:
        with contextlib.redirect_stderr(printed):
            return parse_args(argv)
    finally:
        for line in printed.getvalue().splitlines():
            if not (line.startswith("Using ") and line.endswith(PROFILE_LINE_END)):
                print(line, file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run Snakemake with ``argv`` and this terminal (as ``snakemake.cli.main`` does); its exit
    status."""
    register()
    from snakemake.cli import args_to_api, print_exception

    args = ["--logger", NAME, *(sys.argv[1:] if argv is None else argv)]
    try:
        parser, parsed = _parse(args)
        success = args_to_api(parsed, parser)
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except Exception as exc:
        print_exception(exc)
        return 1
    return 0 if success else 1


if __name__ == "__main__":
    sys.exit(main())
