"""The NTU RGB+D ``.skeleton`` file format: a strict reader (the format is described in
:mod:`srbp.datasets.ntu`, which builds the two people of a take from what it reads).

Every malformed file is a one-line :class:`~srbp.errors.CaptureError` naming the file and line:
truncated, wrong counts, non-numeric (``1_0`` included: :func:`srbp.io.source.strict_number`)
or non-finite values, a coordinate beyond :data:`MAX_METRES`, data after the last frame; only
a regular file is read (:func:`srbp.io.source.read_source`).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srbp.errors import CaptureError
from srbp.io.source import read_source, strict_number

#: values of a body line and of a joint line
BODY_VALUES, JOINT_VALUES = 10, 12
#: joints of a Kinect v2 body
JOINTS = 25
#: a coordinate beyond this many metres is not a position a Kinect v2 reports (its range is
#: about 0.5-8 m); it is an error rather than a point
MAX_METRES = 1.0e3
#: most bodies a Kinect v2 tracks in one frame
MAX_BODIES = 6


# --------------------------------------------------------------------------- the format
@dataclass
class SkeletonFile:
    """A parsed ``.skeleton`` file: per frame, the bodies it lists.

    ``ids[f]`` are the body ids of frame ``f`` (file order), ``xyz[f]`` their joint positions
    ``(bodies, 25, 3)`` float64 metres, camera space; ``lines[f]`` the 1-based line of each
    body's info line.
    """

    path: Path
    ids: list[list[int]]
    xyz: list[np.ndarray]
    lines: list[list[int]]
    checksum: str

    @property
    def n_frames(self) -> int:
        return len(self.ids)


class _Lines:
    """The lines of a file, read one at a time with their 1-based numbers."""

    def __init__(self, path: Path, text: str) -> None:
        self.path = path
        self.lines = text.splitlines()
        self.i = 0

    def next(self, what: str) -> tuple[int, list[str]]:
        if self.i >= len(self.lines):
            raise CaptureError(self.path, f"file ends after line {len(self.lines)}, "
                                          f"expected {what} (truncated file)")
        self.i += 1
        return self.i, self.lines[self.i - 1].split()

    def integer(self, what: str, low: int, high: int) -> tuple[int, int]:
        lineno, tok = self.next(what)
        if len(tok) != 1:
            raise CaptureError(self.path, f"expected {what} (one integer), found "
                                          f"{len(tok)} values", lineno)
        try:
            v = strict_number(tok[0], int)
        except ValueError:
            raise CaptureError(self.path, f"{what} is not an integer: {tok[0][:40]!r}",
                               lineno) from None
        if not low <= v <= high:
            raise CaptureError(self.path, f"{what} {v} is out of range ({low}..{high})", lineno)
        return lineno, v


def _floats(path: Path, lineno: int, tok: list[str], n: int, what: str) -> list[float]:
    if len(tok) != n:
        raise CaptureError(path, f"{what} has {len(tok)} values, expected {n}", lineno)
    try:
        vals = [strict_number(t) for t in tok]
    except ValueError:
        bad = next(t for t in tok if not _is_float(t))
        raise CaptureError(path, f"{what}: value {bad[:40]!r} is not a number", lineno) from None
    return vals


def _joints(path: Path, src: _Lines, b: int, f: int, underscore: bool = True) -> np.ndarray:
    """The (25, 3) positions of body ``b`` of frame ``f`` (0-based), from its 25 joint lines.

    Fast path: the body's lines converted at once by ``float`` (the function
    :func:`~srbp.io.source.strict_number` applies, after a check that no token holds ``_``,
    skipped when ``underscore`` says the file has none) and checked as an array. Anything
    wrong, and the lines are checked one by one (:func:`_joint_line`), which raises the same
    error, on the same line, as reading them one at a time always did (a truncation after a
    bad line reports the bad line)."""
    rows: list[tuple[int, list[str]]] = []
    try:
        for j in range(JOINTS):
            rows.append(src.next(f"joint {j + 1} of body {b + 1} of frame {f + 1}"))
    except CaptureError:
        for j, (jl, jt) in enumerate(rows):
            _joint_line(path, j, jl, jt)
        raise
    if all(len(t) == JOINT_VALUES for _, t in rows):
        flat = [v for _, t in rows for v in t]
        if not underscore or not any("_" in v for v in flat):
            try:
                vals = np.array(list(map(float, flat))).reshape(JOINTS, JOINT_VALUES)[:, :3]
            except ValueError:
                vals = None
            if vals is not None and bool(np.all(np.abs(vals) <= MAX_METRES)):
                return vals  # NaN and infinities fail the test above
    out = np.empty((JOINTS, 3))
    for j, (jl, jt) in enumerate(rows):
        out[j] = _joint_line(path, j, jl, jt)
    return out


def _joint_line(path: Path, j: int, lineno: int, tok: list[str]) -> tuple[float, float, float]:
    """``(x, y, z)`` of joint ``j`` (0-based) from its line's tokens, or the line's error."""
    vals = _floats(path, lineno, tok, JOINT_VALUES, f"joint {j + 1} line")
    x, y, z = vals[0], vals[1], vals[2]
    for axis, v in zip("xyz", (x, y, z), strict=True):
        if not math.isfinite(v):
            raise CaptureError(path, f"joint {j + 1} {axis} is not finite ({v})", lineno)
        if abs(v) > MAX_METRES:
            raise CaptureError(path, f"joint {j + 1} {axis} = {v:g} m is not a "
                                     f"position (|value| > {MAX_METRES:g} m)", lineno)
    return x, y, z


def _is_float(text: str) -> bool:
    try:
        strict_number(text)
    except ValueError:
        return False
    return True


def read_skeleton(path: str | Path) -> SkeletonFile:
    """Parse one ``.skeleton`` file (format in the module docstring); one-line
    :class:`~srbp.errors.CaptureError` naming the file and line for anything malformed."""
    path = Path(path)
    data = read_source(path)  # only a regular file: a FIFO or device is refused
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise CaptureError(path, "not a text file (non-ASCII bytes)") from None
    try:
        return _parse(path, text, hashlib.sha256(data).hexdigest())
    except CaptureError as exc:
        last = len(text.splitlines())
        if exc.line == last and text and not text.endswith(("\n", "\r")):
            raise CaptureError(path, f"{exc.reason} (the file ends inside this line: "
                                     "truncated file)", exc.line) from None
        raise


def _parse(path: Path, text: str, checksum: str) -> SkeletonFile:
    src = _Lines(path, text)
    underscore = "_" in text
    _, n_frames = src.integer("the frame count", 0, 10**6)
    ids: list[list[int]] = []
    xyz: list[np.ndarray] = []
    lines: list[list[int]] = []
    for f in range(n_frames):
        _, n_bodies = src.integer(f"the body count of frame {f + 1}", 0, MAX_BODIES)
        fid, fl, fpos = [], [], np.empty((n_bodies, JOINTS, 3))
        for b in range(n_bodies):
            lineno, tok = src.next(f"the info line of body {b + 1} of frame {f + 1}")
            if len(tok) != BODY_VALUES:
                raise CaptureError(path, f"body info line of frame {f + 1} has {len(tok)} "
                                         f"values, expected {BODY_VALUES}", lineno)
            try:
                fid.append(strict_number(tok[0], int))
            except ValueError:
                raise CaptureError(path, f"body id {tok[0][:40]!r} is not an integer",
                                   lineno) from None
            fl.append(lineno)
            src.integer(f"the joint count of body {b + 1} of frame {f + 1}", JOINTS, JOINTS)
            fpos[b] = _joints(path, src, b, f, underscore)
        ids.append(fid)
        xyz.append(fpos)
        lines.append(fl)
    rest = [k + src.i + 1 for k, ln in enumerate(src.lines[src.i:]) if ln.strip()]
    if rest:
        raise CaptureError(path, f"data after the last of the {n_frames} frames the file "
                                 "declares", rest[0])
    return SkeletonFile(path, ids, xyz, lines, checksum)
