"""Forward the package's log warnings to another logger (the workflow's: Snakemake's own).

While Snakemake builds the workflow, the package logs through :mod:`logging` (for example
one line per entry of an SBU release folder that is not a set folder); Snakemake's log file
(``.snakemake/log/``) only holds what its own logger receives. :func:`forward_warnings`
attaches a handler to the ``srbp`` logger that passes every warning on.
"""

from __future__ import annotations

import logging
from collections.abc import Callable


class _Forward(logging.Handler):
    def __init__(self, emit: Callable[[str], object]) -> None:
        super().__init__(logging.WARNING)
        self._emit = emit

    def emit(self, record: logging.LogRecord) -> None:
        self._emit(record.getMessage())


def forward_warnings(emit: Callable[[str], object], name: str = "srbp") -> None:
    """Pass every warning of logger ``name`` (and its children) to ``emit(message)``, once
    (calling it again replaces the earlier forwarding)."""
    logger = logging.getLogger(name)
    for h in [h for h in logger.handlers if isinstance(h, _Forward)]:
        logger.removeHandler(h)
    logger.addHandler(_Forward(emit))
