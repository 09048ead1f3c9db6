"""MkDocs hook: figures of ``benchmarks/results/*.json`` put into the pages as they are built.

A page writes ``{{ bench FILE KEY [FORMAT] }}``, e.g. ``{{ bench query.json
warm_answer_s_median .3f }}``: the value at ``KEY`` (dots between mapping keys and list
indices) of ``benchmarks/results/FILE``, formatted with ``FORMAT`` (a Python format spec;
default ``str``). A missing file or key stops the build, so a page never shows a figure the
benchmark files do not hold.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results"
_BENCH = re.compile(r"\{\{\s*bench\s+(?P<file>\S+)\s+(?P<key>\S+)(?:\s+(?P<fmt>\S+))?\s*\}\}")


def bench_value(file: str, key: str, fmt: str | None = None) -> str:
    """The formatted value at ``key`` of ``benchmarks/results/<file>``."""
    value: Any = json.loads((RESULTS / file).read_text())
    for part in key.split("."):
        value = value[int(part)] if isinstance(value, list) else value[part]
    return format(value, fmt) if fmt else str(value)


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    """Replace every ``{{ bench … }}`` of a page by its figure."""

    def figure(m: re.Match) -> str:
        try:
            return bench_value(m["file"], m["key"], m["fmt"])
        except (OSError, KeyError, IndexError, ValueError) as e:
            raise ValueError(f"{page.file.src_path}: {m[0]}: {e!r}") from e

    return _BENCH.sub(figure, markdown)
