"""Large arrays in memory-mapped scratch files: the N x N matrices a job reads and the linear
SVM's training rows, held as file-backed pages instead of the job's own (anonymous) memory.

An array of at least :func:`min_bytes` bytes is allocated in an unlinked temporary file
(``tempfile.TemporaryFile``) of the scratch folder and memory-mapped: the kernel writes its
pages back and evicts them under memory pressure, so a job whose inputs exceed the free
memory still runs (its row-block passes read the file sequentially), and the file is gone
when the array is, even after a crash. Smaller arrays are ordinary numpy arrays. The numbers
are the same either way: only where the bytes live differs.

Folder: ``$SRBP_SCRATCH``, else the system's temporary folder (``$TMPDIR``, else ``/tmp``).
It should be a disk: on a memory file system (``tmpfs``) the pages stay in memory.
Threshold: ``$SRBP_SCRATCH_MIN_BYTES`` (default :data:`MIN_BYTES`, 4 MiB: an N x N float64
matrix from N = 725; ``0`` maps every array).
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np

#: environment variable naming the scratch folder
SCRATCH_ENV = "SRBP_SCRATCH"
#: environment variable overriding :data:`MIN_BYTES`
MIN_BYTES_ENV = "SRBP_SCRATCH_MIN_BYTES"
#: arrays of at least this many bytes are memory-mapped (4 MiB)
MIN_BYTES = 4 * 2**20


def scratch_dir() -> Path:
    """The folder of the scratch files (``$SRBP_SCRATCH``, else the temporary folder)."""
    return Path(os.environ.get(SCRATCH_ENV) or tempfile.gettempdir())


def min_bytes() -> int:
    """Size (bytes) from which an array is memory-mapped (``$SRBP_SCRATCH_MIN_BYTES``)."""
    raw = os.environ.get(MIN_BYTES_ENV)
    if raw is None or raw == "":
        return MIN_BYTES
    try:
        value = int(raw)
    except ValueError:
        raise ValueError(f"{MIN_BYTES_ENV}={raw!r}: not a whole number of bytes") from None
    if value < 0:
        raise ValueError(f"{MIN_BYTES_ENV}={raw!r}: must be >= 0")
    return value


def empty(shape: tuple[int, ...], dtype: np.dtype | type = np.float64) -> np.ndarray:
    """An uninitialised C-ordered array of ``shape``; memory-mapped from an unlinked scratch
    file when it has at least :func:`min_bytes` bytes (a plain ``np.ndarray`` view of the
    mapping either way)."""
    dt = np.dtype(dtype)
    nbytes = math.prod(shape) * dt.itemsize
    if nbytes == 0 or nbytes < min_bytes():
        return np.empty(shape, dtype=dt)
    folder = scratch_dir()
    try:
        with tempfile.TemporaryFile(dir=folder, prefix="srbp-scratch-") as f:
            mapped = np.memmap(f, dtype=dt, mode="w+", shape=shape)
    except OSError as exc:
        raise OSError(f"scratch folder {folder} ({SCRATCH_ENV}): cannot map "
                      f"{nbytes / 2**20:.0f} MiB: {exc}") from exc
    return mapped.view(np.ndarray)  # the mapping stays open while the array lives


def full(shape: tuple[int, ...], fill: float | int, dtype: np.dtype | type = np.float64
         ) -> np.ndarray:
    """:func:`empty` filled with ``fill``."""
    out = empty(shape, dtype)
    out.fill(fill)
    return out


def is_mapped(a: np.ndarray) -> bool:
    """Whether ``a``'s memory is a scratch mapping (for tests and logs)."""
    base = a
    while base is not None:
        if isinstance(base, np.memmap):
            return True
        base = base.base
    return False
