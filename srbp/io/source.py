"""Reading a capture source file's bytes and text, with one-line errors naming the file."""

from __future__ import annotations

from pathlib import Path

from srbp.errors import CaptureError

#: codec -> how an error message names it
_ENCODING_NAMES = {"ascii": "ASCII", "utf-8": "UTF-8", "utf-8-sig": "UTF-8"}


def read_source(path: Path, what: str = "file") -> bytes:
    """The bytes of ``path``; :class:`CaptureError` ``cannot read <what>: <why>``."""
    try:
        return path.read_bytes()
    except OSError as exc:
        raise CaptureError(path, f"cannot read {what}: {exc.strerror or exc}") from exc


def decode_text(path: Path, data: bytes, encoding: str = "utf-8") -> str:
    """``data`` (the bytes of ``path``) decoded; :class:`CaptureError` naming the first byte
    that is not ``encoding`` (one of ``ascii``, ``utf-8``, ``utf-8-sig``)."""
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise CaptureError(path, f"not a text file (byte {exc.start} is not "
                                 f"{_ENCODING_NAMES[encoding]})") from exc
