"""Reading the files srbp is given (captures, topologies, maps, manifests, configuration, specs),
with one-line errors naming the file.

Only regular files are read: a FIFO, a device (a symlink to ``/dev/zero``), a socket or a
folder is refused before a byte is read, so a reader never blocks on a pipe nor reads without
end. :func:`read_regular` is the one place that checks; :func:`read_source` (captures,
manifests: :class:`~srbp.errors.CaptureError`) and :func:`read_config_text` (YAML and JSON
settings files: :class:`~srbp.errors.ConfigError`) are its two wrappers, and
:func:`check_regular` checks a path another library opens (a Parquet file).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from srbp.errors import CaptureError, ConfigError

#: codec -> how an error message names it
_ENCODING_NAMES = {"ascii": "ASCII", "utf-8": "UTF-8", "utf-8-sig": "UTF-8"}

#: file type bits -> how an error message names a file that is not a regular file
_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


class NotRegularFileError(OSError):
    """The path (after symlinks) is not a regular file; ``strerror`` (and ``str()``) says what
    it is, ``filename`` names it."""

    def __init__(self, message: str, filename: str | None = None) -> None:
        super().__init__(message)
        self.strerror, self.filename = message, filename

    def __str__(self) -> str:
        return str(self.strerror)


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def _refusal(path: str | Path, mode: int) -> NotRegularFileError:
    return NotRegularFileError(f"not a regular file ({_kind(mode)}); only regular files are read",
                               str(path))


def check_regular(path: str | Path) -> None:
    """Raise :class:`NotRegularFileError` (an ``OSError``) unless ``path`` is a regular file
    (symlinks followed); ``FileNotFoundError`` and the like as ``os.stat`` raises them."""
    mode = os.stat(path).st_mode
    if not stat.S_ISREG(mode):
        raise _refusal(path, mode)


def read_regular(path: str | Path) -> bytes:
    """The bytes of the regular file ``path``.

    Opened without blocking (a FIFO opens at once) and checked with ``fstat`` on the open
    descriptor, so what is read is what was checked. Raises :class:`NotRegularFileError` or
    the ``OSError`` of opening or reading.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise _refusal(path, mode)
        os.set_blocking(fd, True)
        with os.fdopen(fd, "rb", closefd=True) as fh:
            fd = -1
            return fh.read()
    finally:
        if fd >= 0:
            os.close(fd)


def _why(exc: OSError) -> str:
    return str(exc) if isinstance(exc, NotRegularFileError) else (exc.strerror or str(exc))


def read_source(path: Path, what: str = "file") -> bytes:
    """The bytes of ``path``; :class:`CaptureError` ``cannot read <what>: <why>`` (``why``
    is also ``not a regular file (a FIFO (named pipe)); ...``)."""
    try:
        return read_regular(path)
    except OSError as exc:
        raise CaptureError(path, f"cannot read {what}: {_why(exc)}") from exc


def read_config_text(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of a settings file; :class:`ConfigError` ``<path>: cannot read <what>:
    <why>`` or ``<path>: not a UTF-8 text file``."""
    path = Path(path)
    try:
        data = read_regular(path)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what}: {_why(exc)}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {exc.start})") from None


def plain_number(token: str) -> bool:
    """``token`` is written as the formats write numbers: ASCII digits, no digit separator
    (spaces around it may be any). Python's ``float()`` and ``int()`` also take ``1_0`` (as
    10) and other scripts' digits (``١``); every reader of numbers in a file refuses those
    with this check."""
    return "_" not in token and (token.isascii()
                                 or all(c.isascii() or c.isspace() for c in token))


def strict_number(token: str, kind: type = float) -> float | int:
    """``kind(token)`` (``float`` or ``int``) of a :func:`plain_number` text; a ``ValueError``
    for any other, ``1_0`` included."""
    if not isinstance(token, str) or not plain_number(token):
        raise ValueError(f"not a plain number: {token!r}")
    return kind(token)


def decode_text(path: Path, data: bytes, encoding: str = "utf-8") -> str:
    """``data`` (the bytes of ``path``) decoded; :class:`CaptureError` naming the first byte
    that is not ``encoding`` (one of ``ascii``, ``utf-8``, ``utf-8-sig``)."""
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise CaptureError(path, f"not a text file (byte {exc.start} is not "
                                 f"{_ENCODING_NAMES[encoding]})") from exc
