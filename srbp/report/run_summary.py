"""``srbp summary``: the end of a run on the terminal (the workflow's ``onsuccess`` prints it).

    srbp summary --results results/default [--html results/default/report/report.html]

Where the report is (``summary.md``, ``table1.md``, the HTML report when one was built from this
report, else the command that builds it, as the run recorded it), the main rows of Table 1
(the paper's rows, the table's classifier), the inbox's answers, the capture groups
quarantined (:mod:`srbp.quarantine`) and every warning in the job logs of the results
(``<results>/logs/**/*.log``: groups without a fold, NaN frames, excluded sequences, repaired
captures, data that differ from the official release, ...), each message once with the log it
came from, so that nothing that matters stays hidden in a log.
"""

from __future__ import annotations

import argparse
import math
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

from srbp.cliutil import subcommand
from srbp.layout import DEFAULT_RESULTS, Layout
from srbp.quarantine import quarantine_lines, read_quarantined

#: A warning line of a job log (the package's logging format).
_WARNING = re.compile(r"\bWARNING\s+(?P<logger>[\w.]+):\s*(?P<message>.*)$")
#: At most this many distinct warnings are printed (the rest are counted).
MAX_WARNINGS = 30


@dataclass(frozen=True)
class Warning_:
    """One distinct warning message and the job logs that carry it."""

    message: str
    logs: tuple[str, ...]


def collect_warnings(logs: str | Path) -> list[Warning_]:
    """Distinct warning messages of every ``*.log`` under ``logs`` (sorted by first log)."""
    seen: dict[str, list[str]] = {}
    root = Path(logs)
    for path in sorted(root.rglob("*.log")) if root.is_dir() else []:
        try:
            text = path.read_text(errors="replace")
        except OSError:
            continue
        for line in text.splitlines():
            m = _WARNING.search(line)
            if m:
                where = seen.setdefault(m["message"].strip(), [])
                rel = str(path.relative_to(root))
                if rel not in where:
                    where.append(rel)
    return [Warning_(msg, tuple(where)) for msg, where in seen.items()]


def _pct(x) -> str:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "—"
    return "—" if math.isnan(v) else f"{v:.2f}"


def table1_rows(table1_csv: str | Path, classifier: str = "svm_linear") -> list[str]:
    """Lines of Table 1's main rows: the paper's rows for ``classifier``, ours beside theirs
    (the columns as wide as their longest name)."""
    import pandas as pd

    path = Path(table1_csv)
    if not path.is_file():
        return [f"(no {path})"]
    try:
        df = pd.read_csv(path)
    except pd.errors.EmptyDataError:  # no dataset of the run was evaluated
        return ["  (no evaluation ran: summary.md says why)"]
    main = df[(df["classifier"] == classifier) & df["paper_row"].notna()]
    if main.empty:
        main = df[df["classifier"] == classifier]
    rep_w = max([16, *(len(str(r)) + 1 for r in main["representation"])])
    ds_w = max([11, *(len(str(d)) + 1 for d in main["dataset"])])
    lines = [f"  {'representation':<{rep_w}} {'dataset':<{ds_w}} {'ours':>6} {'paper':>6} "
             f"{'gap':>6}"]
    for _, r in main.iterrows():
        lines.append(f"  {r['representation']:<{rep_w}} {r['dataset']:<{ds_w}} "
                     f"{_pct(r['accuracy_pct']):>6} {_pct(r['paper_pct']):>6} "
                     f"{_pct(r['gap_pct']):>6}")
    return lines


def inbox_lines(results: Path) -> list[str]:
    """One line per answers file of the inbox (``results/queries/<inbox>/<library>.parquet``):
    its captures and how many were new when it was written."""
    from srbp.io.parquet import read_metadata

    files = sorted(Path(Layout(str(results)).queries()).glob("*/*.parquet"))
    if not files:
        return []
    lines = ["", "Inbox (new captures answered against a library):"]
    for f in files:
        meta = read_metadata(f)
        lines.append(f"  {f.parent.name} against {meta.get('dataset')} (model "
                     f"{meta.get('model')}): {meta.get('captures')} captures, "
                     f"{meta.get('new')} new when last written, {meta.get('reused')} answered "
                     f"before  [{f}]")
    return lines


def html_line(results: str | Path, html: str | Path | None = None) -> str:
    """The HTML report's line: its path when the results folder has one built after the
    report's ``summary.md`` (one of this report, not of an earlier run), else the command that
    builds it (the one the run recorded: :mod:`srbp.runargs`)."""
    from srbp.runargs import recorded_report_command, snakemake_executable

    layout = Layout(str(results))
    html = Path(html or layout.html_report())
    summary = Path(layout.report("summary.md"))
    if html.is_file() and (not summary.is_file()
                           or html.stat().st_mtime >= summary.stat().st_mtime):
        return f"  {html}  (HTML report with figures)"
    command = recorded_report_command(results)
    if command is None:
        command = shlex.join([snakemake_executable(), "--report", str(html)])
    return f"  HTML report (figures, captions): {command}"


def terminal_summary(results: str | Path, html: str | Path | None = None,
                     classifier: str = "svm_linear") -> str:
    """The end-of-run text: report files, Table 1's main rows, the warnings of the job logs;
    ``html``: the HTML report (default: the results folder's ``report/report.html``)."""
    results = Path(results)
    layout = Layout(str(results))
    report = Path(layout.report_dir())
    lines = ["", "=" * 72, f"srbp: the study's results are in {results}/", ""]
    for name, what in (("summary.md", "what ran, paper vs ours, timings, notes"),
                       ("table1.md", "Table 1, per fold, other classifiers"),
                       ("sweeps.md", "accuracy against C and DTW window")):
        if (report / name).is_file():
            lines.append(f"  {report / name}  ({what})")
    lines.append(html_line(results, html))
    lines += ["", f"Table 1, classifier {classifier}, accuracy % (mean of folds):",
              *table1_rows(report / "table1.csv", classifier)]
    lines += inbox_lines(results)
    found = read_quarantined(results)
    if found:
        lines += ["", f"Quarantined capture groups ({len(found)}; left out, retried when their "
                  "files change; `srbp run` exits 3):", *quarantine_lines(found, "  - ")]
    logs = layout.logs()
    warnings = collect_warnings(Path(logs))
    lines.append("")
    if not warnings:
        lines.append(f"No warnings in the job logs ({logs}/).")
    else:
        lines.append(f"Warnings in the job logs ({len(warnings)} distinct, "
                     f"{logs}/):")
        for w in warnings[:MAX_WARNINGS]:
            more = f" (+{len(w.logs) - 1} more)" if len(w.logs) > 1 else ""
            lines.append(f"  - {w.message}  [{w.logs[0]}{more}]")
        if len(warnings) > MAX_WARNINGS:
            lines.append(f"  ... and {len(warnings) - MAX_WARNINGS} more: grep -r WARNING "
                         f"{logs}")
    lines += ["=" * 72, ""]
    return "\n".join(lines)


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``summary`` subcommand."""
    p = subcommand(subparsers, "summary", "print the end-of-run summary (report files, "
                   "Table 1's main rows, every warning of the job logs)", __doc__)
    p.add_argument("--results", default=DEFAULT_RESULTS,
                   help=f"results folder (default {DEFAULT_RESULTS})")
    p.add_argument("--html", default=None, help="HTML report path (default: the results "
                   "folder's report/report.html)")
    p.add_argument("--classifier", default="svm_linear", help="Table 1's classifier")
    return p


def run(args: argparse.Namespace) -> int:
    """Print the summary to stdout."""
    print(terminal_summary(args.results, args.html, args.classifier))
    return 0
