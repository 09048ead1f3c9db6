"""Content digests of files, recorded when a cache entry is written and checked when it is read."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import BinaryIO


def file_sha256(path: str | Path, chunk: int = 1 << 20) -> str:
    """SHA-256 (64 hex digits) of the bytes of ``path``, read in ``chunk``-byte pieces."""
    with open(path, "rb") as fh:
        return stream_sha256(fh, chunk)


def stream_sha256(fh: BinaryIO, chunk: int = 1 << 20) -> str:
    """SHA-256 (64 hex digits) of the bytes of the open binary file ``fh`` from its position
    to its end, read in ``chunk``-byte pieces (the caller may seek back and read the same
    bytes it hashed)."""
    h = hashlib.sha256()
    while block := fh.read(chunk):
        h.update(block)
    return h.hexdigest()


def bytes_sha256(data: bytes) -> str:
    """SHA-256 (64 hex digits) of ``data``."""
    return hashlib.sha256(data).hexdigest()
