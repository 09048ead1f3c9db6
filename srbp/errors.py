"""Errors raised for bad input: each names the file (and line or frame) and what is wrong."""

from __future__ import annotations

from pathlib import Path


class SrbpError(Exception):
    """Base class for every error the package raises on purpose."""


class CaptureError(SrbpError):
    """A capture file (or folder) cannot be read as the format requires.

    The message always starts with ``<path>[:<line>]: `` so that a user can open the spot.
    """

    def __init__(self, path: str | Path, message: str, line: int | None = None) -> None:
        self.path = str(path)
        self.line = line
        self.reason = message
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")


class TopologyError(SrbpError):
    """A skeleton topology (built in or from a YAML file) is inconsistent."""


class ConfigError(SrbpError):
    """The configuration names something that does not exist or does not fit."""


class SchedulerError(SrbpError):
    """A ``distributed`` scheduler does not answer, or has no worker within the bounded wait."""


class InputError(SrbpError, ValueError):
    """Bad user input that is neither a capture file nor the configuration: an argument, a
    value, a name or an array of the wrong shape. The message says what is wrong and where.

    It is a ``ValueError`` too, so code that catches ``ValueError`` keeps working, and a
    :class:`SrbpError`, so the command line prints it as one line (exit status 2).
    """


class DTWInputError(InputError):
    """Bad DTW input (NaN, empty or mis-shaped sequence, bad window); names the sequence."""


def shorten(text: str, limit: int = 40) -> str:
    """``repr(text)``, cut to about ``limit`` characters with the full length noted, so that an
    error message stays one short line however long the bad value is."""
    if len(text) <= limit:
        return repr(text)
    return f"{text[:limit]!r}... ({len(text):,} characters)"
