"""MkDocs hook: figures of ``benchmarks/results/*.json`` put into the pages as they are built.

A page writes ``{{ bench FILE KEY [FORMAT] }}``, e.g. ``{{ bench query.json
warm_answer_s_median .3f }}``: the value at ``KEY`` (dots between mapping keys and list
indices) of ``benchmarks/results/FILE``, formatted with ``FORMAT`` (a Python format spec;
default ``str``). ``KEY`` may list alternatives, ``A|B|"TEXT"``: the first key the file holds,
else the quoted text verbatim (a figure that older results files lack, e.g. ``"—"``). A
missing file, or a key with no alternative the file holds, stops the build, so a page never
shows a figure the benchmark files do not hold.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results"
_BENCH = re.compile(r"\{\{\s*bench\s+(?P<file>\S+)\s+(?P<key>\S+)(?:\s+(?P<fmt>\S+))?\s*\}\}")


def _lookup(data: Any, key: str) -> Any:
    """The value at the dotted ``key`` of ``data`` (KeyError or IndexError if absent)."""
    for part in key.split("."):
        data = data[int(part)] if isinstance(data, list) else data[part]
    return data


def bench_value(file: str, key: str, fmt: str | None = None) -> str:
    """The formatted value at ``key`` of ``benchmarks/results/<file>`` (``key``'s
    alternatives: see the module docstring)."""
    data: Any = json.loads((RESULTS / file).read_text())
    alternatives = key.split("|")
    for i, alt in enumerate(alternatives):
        if len(alt) >= 2 and alt[0] == alt[-1] == '"':
            return alt[1:-1]
        try:
            value = _lookup(data, alt)
        except (KeyError, IndexError):
            if i == len(alternatives) - 1:
                raise
            continue
        return format(value, fmt) if fmt else str(value)
    raise KeyError(key)  # not reached: the last alternative returns or raises


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    """Replace every ``{{ bench … }}`` of a page by its figure."""

    def figure(m: re.Match) -> str:
        try:
            return bench_value(m["file"], m["key"], m["fmt"])
        except (OSError, KeyError, IndexError, ValueError) as e:
            raise ValueError(f"{page.file.src_path}: {m[0]}: {e!r}") from e

    return _BENCH.sub(figure, markdown)
