"""``srbp summary``: report files, Table 1's main rows and every warning of the job logs."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from srbp.cli import main
from srbp.report.run_summary import collect_warnings, terminal_summary


def _results(tmp_path: Path) -> Path:
    res = tmp_path / "results"
    (res / "report").mkdir(parents=True)
    (res / "report" / "summary.md").write_text("# summary\n")
    (res / "report" / "table1.md").write_text("# Table 1\n")
    pd.DataFrame([
        {"representation": "jd", "paper_row": "JD", "dataset": "sbu", "classifier": "svm_linear",
         "accuracy_pct": 89.31, "paper_pct": 88.89, "gap_pct": 0.42},
        {"representation": "jd", "paper_row": "JD", "dataset": "sbu", "classifier": "nn1",
         "accuracy_pct": 80.0, "paper_pct": 88.89, "gap_pct": -8.89},
        {"representation": "rp", "paper_row": None, "dataset": "sbu", "classifier": "svm_linear",
         "accuracy_pct": 68.5, "paper_pct": None, "gap_pct": None},
    ]).to_csv(res / "report" / "table1.csv", index=False)
    logs = res / "logs"
    (logs / "index").mkdir(parents=True)
    (logs / "dtw" / "sbu").mkdir(parents=True)
    (logs / "features" / "sbu").mkdir(parents=True)
    (logs / "index" / "sbu.log").write_text(
        "2026-12-16 20:00:00,000 INFO srbp.ingest: index of sbu: 297 sequences\n"
        "2026-12-16 20:00:00,001 WARNING srbp.ingest: groups without a fold (left out of "
        "cross-validation): s08s01\n")
    for rep in ("jd", "rp"):
        (logs / "dtw" / "sbu" / f"{rep}.log").write_text(
            "2026-12-16 20:00:01,000 WARNING srbp.dtw.store: DTW: excluding sequence "
            "sbu/s01s02/01/001: no valid frame\n")
    (logs / "features" / "sbu" / "srbp_limb.log").write_text(
        "x WARNING srbp.features.extract: features srbp_limb: sbu/s01s02/02/001: 2 NaN "
        "frame(s): [3, 4]\n")
    return res


def test_warnings_are_collected_once_with_their_logs(tmp_path: Path) -> None:
    ws = collect_warnings(_results(tmp_path) / "logs")
    assert len(ws) == 3
    dtw = next(w for w in ws if "excluding sequence" in w.message)
    assert dtw.logs == ("dtw/sbu/jd.log", "dtw/sbu/rp.log")


def test_terminal_summary_names_files_rows_and_warnings(tmp_path: Path, capsys) -> None:
    res = _results(tmp_path)
    text = terminal_summary(res, tmp_path / "report.html")
    assert f"{res}/report/summary.md" in text and f"{res}/report/table1.md" in text
    assert f"snakemake --report {tmp_path / 'report.html'}" in text  # not built yet
    assert "  jd               sbu          89.31  88.89   0.42" in text
    assert "80.00" not in text and "rp " not in text  # the paper's rows, Table 1's classifier
    assert "Warnings in the job logs (3 distinct" in text
    assert "groups without a fold (left out of cross-validation): s08s01  [index/sbu.log]" \
        in text
    assert "[dtw/sbu/jd.log (+1 more)]" in text and "2 NaN frame(s)" in text
    assert main(["summary", "--results", str(res), "--html", str(tmp_path / "r.html")]) == 0
    assert "Warnings in the job logs" in capsys.readouterr().out
    empty = tmp_path / "empty"
    assert "No warnings in the job logs" in terminal_summary(empty)


def test_long_names_keep_the_columns_aligned(tmp_path: Path) -> None:
    from srbp.report.run_summary import table1_rows

    csv = tmp_path / "table1.csv"
    pd.DataFrame([
        {"representation": "jd", "paper_row": "JD", "dataset": "sbu", "classifier": "svm_linear",
         "accuracy_pct": 89.31, "paper_pct": 88.89, "gap_pct": 0.42},
        {"representation": "srbp_paper.unordered", "paper_row": "SRBP only",
         "dataset": "sbu_noisy_release", "classifier": "svm_linear", "accuracy_pct": 92.02,
         "paper_pct": 92.17, "gap_pct": -0.15},
    ]).to_csv(csv, index=False)
    lines = table1_rows(csv)
    assert len({len(line) for line in lines}) == 1  # each row as long as the header
    header = lines[0]
    for row, ours in ((lines[1], "89.31"), (lines[2], "92.02")):
        assert row.index(ours) + len(ours) == header.index("ours") + len("ours")  # aligned
    assert lines[2].split() == ["srbp_paper.unordered", "sbu_noisy_release", "92.02", "92.17",
                                "-0.15"]


def test_the_html_report_is_named_only_when_this_report_built_it(tmp_path: Path) -> None:
    import os

    from srbp.layout import Layout
    from srbp.report.run_summary import html_line
    from srbp.runargs import write_run_record

    res = _results(tmp_path)
    html = Path(Layout(str(res)).html_report())
    assert "--report" in html_line(res) and str(html) in html_line(res)  # none yet
    write_run_record(str(res), "python3 tasks.py report --configfile my.yaml")
    assert html_line(res).endswith(": python3 tasks.py report --configfile my.yaml")
    html.write_text("<html>")
    summary = res / "report" / "summary.md"
    os.utime(html, (summary.stat().st_mtime - 60,) * 2)  # built before this report: stale
    assert "tasks.py report" in html_line(res)
    os.utime(html, (summary.stat().st_mtime + 1,) * 2)
    assert html_line(res) == f"  {html}  (HTML report with figures)"
    assert str(tmp_path / "report.html") not in terminal_summary(res)  # a ./report.html: not ours
