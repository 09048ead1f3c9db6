"""Quarantined capture groups: what a scheduled run leaves out, and where it says so.

A capture group is quarantined when its name is refused (the study plan lists it in
:attr:`srbp.study.plan.DatasetPlan.refused`; no job runs for it) or when its ingest fails with a
one-line :class:`~srbp.errors.CaptureError` (the workflow's ingest job then writes the group's
*quarantine record* instead of frames and succeeds: :func:`srbp.ingest.write_quarantine`). Every
other group, dataset and answer of the run goes on. The dataset's index lists its quarantined
groups with their errors (metadata ``quarantined``: group -> error), and so do the inbox's
answers files; the report's summary, ``srbp summary`` and ``srbp run`` (exit status 3) read them
from the indexes (:func:`read_quarantined`). A quarantine record is its ingest job's output
as frames would be, so Snakemake retries the group only when its files (or the code) change.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from srbp.io.parquet import read_metadata
from srbp.layout import Layout


def quarantined_of(frames_file: str | Path) -> str | None:
    """The one-line ingest error of a frames file that is a group's quarantine record (no
    sequences, metadata ``quarantined``), else ``None``."""
    return read_metadata(frames_file).get("quarantined")


def index_quarantined(index_files: Iterable[str | Path]) -> list[tuple[str, str, str]]:
    """``(dataset, group, one-line error)`` of every group the indexes list as quarantined,
    sorted; an index that cannot be read is skipped (its job's error says why)."""
    out = []
    for path in index_files:
        try:
            meta = read_metadata(path)
        except Exception:
            continue
        dataset = meta.get("dataset") or Path(path).stem
        out += [(dataset, g, why) for g, why in (meta.get("quarantined") or {}).items()]
    return sorted(out)


def read_quarantined(results: str | Path) -> list[tuple[str, str, str]]:
    """:func:`index_quarantined` of every index under the results folder ``results``."""
    folder = Path(Layout(str(results)).index("x")).parent
    return index_quarantined(sorted(folder.glob("*.parquet")) if folder.is_dir() else [])


def quarantine_lines(found: Iterable[tuple[str, str, str]], indent: str = "- ") -> list[str]:
    """One line per quarantined group: ``<indent>dataset/group: error``."""
    return [f"{indent}{d}/{g}: {why}" for d, g, why in found]
