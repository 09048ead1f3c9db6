"""Paths as outputs record them: relative to the results folder, so outputs are portable.

A metrics file or a Parquet file's metadata that named its inputs by absolute path would
differ between two runs of the same inputs in two folders (and break when the folder moves).
Recorded paths are made relative to the *common folder* of the job's inputs and outputs: in
the workflow every stage reads and writes under the results folder (``index/``, ``dtw/``,
``eval/`` side by side), so that folder is the results folder and ``index/sbu.parquet`` is
what gets recorded. Paths with nothing in common but the file-system root (data outside the
results folder, such as the raw SBU files) are recorded as given.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path


def common_root(paths: Iterable[str | Path]) -> Path | None:
    """The deepest folder holding every path (made absolute), or ``None`` when that is only
    the file-system root (or there are no paths)."""
    absolute = [os.path.abspath(p) for p in paths]
    if not absolute:
        return None
    root = Path(os.path.commonpath(absolute))
    if root == Path(root.anchor):
        return None
    return root


def recorded(paths: Sequence[str | Path], outputs: Sequence[str | Path]) -> list[str]:
    """``paths`` relative to the common folder of ``paths`` and ``outputs`` (POSIX form), or
    as given when that folder is the file-system root.

    The folder is computed from the parent folders of ``outputs`` (an output file alone is
    never its own root).
    """
    anchors = [os.path.dirname(os.path.abspath(o)) for o in outputs]
    root = common_root([*map(str, paths), *anchors])
    if root is None:
        return [str(p) for p in paths]
    return [Path(os.path.relpath(os.path.abspath(p), root)).as_posix() for p in paths]


def recorded_one(path: str | Path, outputs: Sequence[str | Path]) -> str:
    """:func:`recorded` of a single path."""
    return recorded([path], outputs)[0]
