"""The metrics files that ``srbp select`` and ``srbp report`` read.

Those of ``srbp evaluate`` (``"kind"``: :data:`METRICS_KIND`, written by
:mod:`srbp.evaluate.outputs`) and the selections of ``srbp select`` (same layout, no
``kind``). Each has :data:`METRICS_KEYS`; a file that is not one of them stops with one line
naming it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from srbp.errors import ConfigError

#: the ``kind`` of the metrics files of ``srbp evaluate``
METRICS_KIND = "evaluate_metrics"
#: the keys every metrics file (evaluation or selection) has
METRICS_KEYS = ("representation", "dataset", "classifiers")


def read_metrics(paths: Sequence[str | Path]) -> list[dict[str, Any]]:
    """The metrics dictionaries of ``paths`` (:data:`METRICS_KIND` or a selection), each with
    ``_path`` (the path as given); a file that is not one stops with one line naming it."""
    out = []
    for p in paths:
        try:
            m = json.loads(Path(p).read_text())
        except json.JSONDecodeError as exc:
            raise ConfigError(f"{p}: not a metrics file (not JSON: {exc})") from None
        if not isinstance(m, dict) or m.get("kind", METRICS_KIND) != METRICS_KIND or any(
                k not in m for k in METRICS_KEYS):
            kind = m.get("kind") if isinstance(m, dict) else None
            raise ConfigError(f"{p}: not a metrics file of srbp evaluate or srbp select"
                              + (f" (kind {kind!r})" if kind is not None else
                                 f" (it needs {', '.join(METRICS_KEYS)})"))
        m["_path"] = str(p)
        out.append(m)
    return out
