"""Biovision Hierarchy (BVH) motion files: a strict parser and vectorised forward kinematics.

A BVH file has a ``HIERARCHY`` section (one or more ``ROOT`` joints, each a tree of ``JOINT``
and ``End Site`` entries with an ``OFFSET`` and, for joints, a ``CHANNELS`` list) and a
``MOTION`` section (``Frames: N``, ``Frame Time: dt`` seconds, then one line per frame holding
every joint's channel values in hierarchy order). This module reads it as it comes from real
exporters: CRLF, LF and CR line ends mixed in one file, tabs or spaces, several ``ROOT``
hierarchies in one file (one character each), any order of the six channel names per joint.

Forward kinematics (:func:`forward_kinematics`) follows the convention of the format and of
the common libraries (``bvhio``, Blender's importer): a joint sits at its ``OFFSET`` in its
parent's frame, except that a position channel, where the joint has one, gives that
coordinate instead (the root's ``Xposition Yposition Zposition`` are its place in the world);
its rotation is the product of its rotation channels in the order its ``CHANNELS`` line lists
them, each about the axis it names, angles in degrees (``Zrotation Yrotation Xrotation`` gives
``R = Rz @ Ry @ Rx``); the order of position channels among the rotations does not matter. A
child is at ``p_parent + R_parent @ t_child`` with ``R_child = R_parent @ R_local``.
Positions come out in the file's units (CMU's: 1 unit = 1/0.45 inch = 5.644 cm); the caller
scales them.

Bad input raises :class:`srbp.errors.CaptureError` whose message starts with
``<file>:<line>:`` and says what is wrong (for a MOTION line also which frame and which
channel). The frame count stated in ``Frames:`` is checked against the lines present, never
used to allocate. Numbers are written in ASCII as C reads them: Python's extras (digit
separators ``1_0``, other scripts' digits) are not numbers. Joints nest at most
:data:`MAX_DEPTH` deep.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srbp.errors import CaptureError
from srbp.io.source import decode_text, plain_number, read_source, strict_number

#: The six channel names of the format.
CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
_AXIS = {"X": 0, "Y": 1, "Z": 2}
_KEYWORDS = {"ROOT", "JOINT", "End", "OFFSET", "CHANNELS", "{", "}", "MOTION", "HIERARCHY"}
_FRAMES = re.compile(r"^\s*Frames\s*:\s*(\S*)\s*$")
_FRAME_TIME = re.compile(r"^\s*Frame\s+Time\s*:\s*(\S*)\s*$")
#: The deepest a joint may nest below its ``ROOT`` (the root is depth 0; real skeletons stay
#: below 30): deeper is an error naming the joint's line.
MAX_DEPTH = 200


def _whole(tok: str) -> bool:
    """``tok`` is a whole number in ASCII digits (``str.isdigit`` also takes ``²``)."""
    return tok.isascii() and tok.isdigit()


@dataclass(frozen=True)
class BvhJoint:
    """One node of the hierarchy (a ``ROOT``, a ``JOINT`` or an ``End Site``).

    ``offset`` is in file units; ``channels`` lists the channel names in file order and
    ``first_channel`` is the column of the first of them in a MOTION line. An end site has no
    channels and is named ``<parent>_end`` (``<parent>_end2``, ... if a joint has several).
    ``line`` is the 1-based line of its ``ROOT``/``JOINT``/``End Site`` keyword,
    ``offset_line`` that of its ``OFFSET`` (0: not known).
    """

    name: str
    parent: int
    offset: tuple[float, float, float]
    channels: tuple[str, ...]
    first_channel: int
    end_site: bool
    line: int
    offset_line: int = 0


@dataclass(frozen=True)
class BvhFile:
    """A parsed BVH file.

    Attributes
    ----------
    path:
        the file read.
    joints:
        every node in file (depth-first) order, end sites included; a parent always comes
        before its children.
    frame_time:
        seconds per frame as stated in ``Frame Time:`` (may be wrong: real files state 30 fps
        for 120 fps captures; the dataset config can override it).
    values:
        ``(T, C)`` float64, the MOTION lines (C = total channel count), degrees and file units.
    first_frame_line:
        1-based line number of frame 0, so that frame k is on line ``first_frame_line + k``.
    sha256:
        SHA-256 of the file's bytes.
    """

    path: str
    joints: tuple[BvhJoint, ...]
    frame_time: float
    values: np.ndarray
    first_frame_line: int
    sha256: str

    @property
    def n_frames(self) -> int:
        return int(self.values.shape[0])

    @property
    def roots(self) -> tuple[int, ...]:
        """Indices (into :attr:`joints`) of the ``ROOT`` joints, one per character."""
        return tuple(k for k, j in enumerate(self.joints) if j.parent < 0)

    def joint_names(self, end_sites: bool = False) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints if end_sites or not j.end_site)

    def subtree(self, root: int) -> tuple[int, ...]:
        """Indices of the nodes in the hierarchy of ``root`` (itself included), file order."""
        inside = {root}
        for k in range(root + 1, len(self.joints)):
            if self.joints[k].parent in inside:
                inside.add(k)
            elif self.joints[k].parent < 0:
                break
        return tuple(sorted(inside))

    def positions(self, end_sites: bool = False) -> np.ndarray:
        """``(T, J, 3)`` float64 world positions, file units (see :func:`forward_kinematics`)."""
        return forward_kinematics(self.joints, self.values, end_sites=end_sites)


# --------------------------------------------------------------------------- parsing
class _Tokens:
    """The hierarchy's tokens with their 1-based line numbers, up to (not past) ``MOTION``."""

    def __init__(self, path: Path, lines: list[str]) -> None:
        self.path = path
        self.items: list[tuple[str, int]] = []
        self.motion_line: int | None = None
        for n, line in enumerate(lines, start=1):
            words = line.replace("{", " { ").replace("}", " } ").split()
            if words[:1] == ["MOTION"]:
                self.motion_line = n
                if len(words) > 1:
                    raise CaptureError(path, f"unexpected {words[1]!r} after MOTION", line=n)
                break
            self.items.extend((w, n) for w in words)
        self.pos = 0
        self.last_line = len(lines)

    def peek(self) -> tuple[str | None, int]:
        if self.pos < len(self.items):
            return self.items[self.pos]
        return None, self.motion_line or self.last_line

    def next(self, what: str) -> tuple[str, int]:
        tok, line = self.peek()
        if tok is None:
            end = "MOTION" if self.motion_line else "the end of the file"
            raise CaptureError(self.path, f"{what} expected, found {end}", line=line)
        self.pos += 1
        return tok, line

    def expect(self, word: str, what: str) -> int:
        tok, line = self.next(f"{word!r} ({what})")
        if tok != word:
            if word == "{":
                raise CaptureError(
                    self.path, f"unbalanced braces: '{{' expected ({what}), found {tok!r}",
                    line=line)
            raise CaptureError(self.path, f"{word!r} expected ({what}), found {tok!r}", line=line)
        return line

    def number(self, what: str) -> float:
        tok, line = self.next(what)
        try:
            v = strict_number(tok)
        except ValueError:
            raise CaptureError(self.path, f"{what}: {tok!r} is not a number", line=line) from None
        if not math.isfinite(v):
            raise CaptureError(self.path, f"{what}: {tok!r} is not finite", line=line)
        return v


def _parse_node(
    tk: _Tokens, name: str, line: int, parent: int, joints: list[BvhJoint],
    seen: dict[str, int], n_channels: list[int], depth: int = 0,
) -> None:
    """Parse ``{ OFFSET ... [CHANNELS ...] children }`` of the joint ``name`` (after its name).

    Appends the joint, then its children depth-first, to ``joints``; ``n_channels[0]`` counts
    the channels so far (the column of this joint's first channel in a MOTION line);
    ``depth`` is the joint's below its ``ROOT`` (at most :data:`MAX_DEPTH`).
    """
    path = tk.path
    if depth > MAX_DEPTH:
        raise CaptureError(path, f"joint {name!r} is nested {depth} deep below its ROOT; at "
                           f"most {MAX_DEPTH} levels are read", line=line)
    if name in seen:
        raise CaptureError(
            path, f"duplicate joint name {name!r} (first defined on line {seen[name]})", line=line)
    seen[name] = line
    tk.expect("{", f"opening joint {name!r}")
    oline = tk.expect("OFFSET", f"first entry of joint {name!r}")
    offset = tuple(tk.number(f"OFFSET of joint {name!r}") for _ in range(3))
    channels = _parse_channels(tk, name)
    me = len(joints)
    joints.append(BvhJoint(name, parent, offset, channels, n_channels[0], False, line, oline))
    n_channels[0] += len(channels)
    _parse_children(tk, name, line, me, joints, seen, n_channels, depth)


def _parse_channels(tk: _Tokens, name: str) -> tuple[str, ...]:
    """The joint's ``CHANNELS n name...`` line, if it has one (else no channels)."""
    path = tk.path
    tok, cline = tk.peek()
    if tok != "CHANNELS":
        return ()
    tk.next("CHANNELS")
    count_tok, _ = tk.next(f"channel count of joint {name!r}")
    if not _whole(count_tok):
        raise CaptureError(
            path, f"CHANNELS of joint {name!r}: count {count_tok!r} is not a whole number",
            line=cline)
    want = int(count_tok)
    names: list[str] = []
    for _ in range(want):
        ctok, cl = tk.peek()
        if ctok is None or ctok in _KEYWORDS:
            raise CaptureError(
                path, f"CHANNELS of joint {name!r} says {want} channels but lists "
                f"{len(names)}", line=cline)
        tk.next("channel")
        if ctok not in CHANNEL_NAMES:
            raise CaptureError(
                path, f"unknown channel {ctok!r} in joint {name!r} (expected "
                f"{', '.join(CHANNEL_NAMES)})", line=cl)
        if ctok in names:
            raise CaptureError(path, f"channel {ctok!r} repeats in joint {name!r}", line=cl)
        names.append(ctok)
    extra, el = tk.peek()
    if el == cline and extra in CHANNEL_NAMES:
        raise CaptureError(
            path, f"CHANNELS of joint {name!r} says {want} channels but lists more",
            line=cline)
    return tuple(names)


def _parse_children(
    tk: _Tokens, name: str, line: int, me: int, joints: list[BvhJoint],
    seen: dict[str, int], n_channels: list[int], depth: int,
) -> None:
    """The ``JOINT`` and ``End Site`` entries of joint ``me`` (at ``depth``) up to its
    closing ``}``."""
    path = tk.path
    n_end = 0
    while True:
        if tk.peek()[0] is None:
            end = "MOTION" if tk.motion_line else "the end of the file"
            raise CaptureError(
                path, f"unbalanced braces: joint {name!r} (line {line}) is not closed before "
                f"{end}", line=tk.peek()[1])
        tok, tline = tk.next(f"JOINT, End Site or '}}' closing joint {name!r}")
        if tok == "}":
            return
        if tok == "JOINT":
            child, cl = tk.next("joint name")
            if child in _KEYWORDS:
                raise CaptureError(path, f"JOINT without a name (found {child!r})", line=cl)
            _parse_node(tk, child, tline, me, joints, seen, n_channels, depth + 1)
        elif tok == "End":
            n_end += 1
            _parse_end_site(tk, name, tline, me, n_end, joints, n_channels[0])
        elif tok in ("ROOT", "MOTION"):
            raise CaptureError(
                path, f"unbalanced braces: joint {name!r} (line {line}) is not closed before "
                f"{tok}", line=tline)
        else:
            raise CaptureError(
                path, f"unexpected {tok!r} in joint {name!r} (JOINT, End Site or '}}' expected)",
                line=tline)


def _parse_end_site(tk: _Tokens, name: str, line: int, me: int, n_end: int,
                    joints: list[BvhJoint], first_channel: int) -> None:
    """``Site { OFFSET x y z }`` after ``End``: the ``n_end``-th end site of joint ``me``."""
    site, sl = tk.next("'Site' after 'End'")
    if site != "Site":
        raise CaptureError(tk.path, f"'End Site' expected, found 'End {site}'", line=sl)
    ename = f"{name}_end" if n_end == 1 else f"{name}_end{n_end}"
    tk.expect("{", f"opening the end site of {name!r}")
    oline = tk.expect("OFFSET", f"the end site of {name!r}")
    eoff = tuple(tk.number(f"OFFSET of the end site of {name!r}") for _ in range(3))
    tk.expect("}", f"closing the end site of {name!r} (an end site has only an OFFSET)")
    joints.append(BvhJoint(ename, me, eoff, (), first_channel, True, line, oline))


def _decode(path: Path, data: bytes) -> str:
    if b"\x00" in data:
        raise CaptureError(path, "not a text file (it holds NUL bytes)")
    return decode_text(path, data)


def parse(path: str | Path) -> BvhFile:
    """Read and check one BVH file; raises :class:`CaptureError` naming the line on bad input."""
    path = Path(path)
    data = read_source(path)
    return parse_text(_decode(path, data), path, sha256=hashlib.sha256(data).hexdigest())


def parse_text(text: str, path: str | Path = "<text>", sha256: str = "") -> BvhFile:
    """Parse BVH content (``path`` is only used in error messages); see :func:`parse`."""
    path = Path(path)
    lines = text.splitlines()  # \r\n, \n and \r alike
    if not any(line.strip() for line in lines):
        raise CaptureError(path, "file is empty")
    tk = _Tokens(path, lines)
    tok, line = tk.next("HIERARCHY")
    if tok != "HIERARCHY":
        raise CaptureError(path, f"not a BVH file: 'HIERARCHY' expected, found {tok!r}",
                           line=line)
    joints: list[BvhJoint] = []
    seen: dict[str, int] = {}
    n_channels = [0]
    while True:
        tok, line = tk.peek()
        if tok is None:
            break
        tk.next("ROOT")
        if tok == "}":
            raise CaptureError(path, "unbalanced braces: '}' without a matching '{'", line=line)
        if tok != "ROOT" and joints:
            raise CaptureError(
                path, f"unbalanced braces: {tok!r} after the hierarchy of ROOT "
                f"{joints[0].name!r} was closed (one '}}' too many above?)", line=line)
        if tok != "ROOT":
            raise CaptureError(path, f"missing ROOT: 'ROOT' expected, found {tok!r}", line=line)
        name, nl = tk.next("root name")
        if name in _KEYWORDS:
            raise CaptureError(path, f"ROOT without a name (found {name!r})", line=nl)
        _parse_node(tk, name, line, -1, joints, seen, n_channels)
    if not joints:
        where = "MOTION" if tk.motion_line else "the end of the file"
        raise CaptureError(path, f"missing ROOT: the HIERARCHY section holds no joint "
                           f"(found {where})", line=tk.motion_line or len(lines))
    if tk.motion_line is None:
        raise CaptureError(path, "truncated file: no MOTION section after the hierarchy",
                           line=len(lines))
    values, frame_time, first = _parse_motion(path, lines, tk.motion_line, joints, n_channels[0],
                                              text)
    return BvhFile(str(path), tuple(joints), frame_time, values, first, sha256)


def _header_line(path: Path, lines: list[str], k: int, pattern: re.Pattern, what: str,
                 text: str) -> str:
    if k >= len(lines):
        raise CaptureError(path, f"truncated MOTION section: {what!r} line expected, found the "
                           "end of the file", line=len(lines))
    m = pattern.match(lines[k])
    if not m:
        raise CaptureError(path, f"{what!r} expected, found {lines[k].strip()[:40]!r}",
                           line=k + 1)
    return m.group(1)


def _parse_motion(
    path: Path, lines: list[str], motion_line: int, joints: list[BvhJoint], n_channels: int,
    text: str,
) -> tuple[np.ndarray, float, int]:
    k = motion_line  # 0-based index of the line after MOTION
    frames_tok = _header_line(path, lines, k, _FRAMES, "Frames: N", text)
    if not _whole(frames_tok):
        raise CaptureError(path, f"Frames: {frames_tok!r} is not a whole number", line=k + 1)
    stated = int(frames_tok)
    time_tok = _header_line(path, lines, k + 1, _FRAME_TIME, "Frame Time: seconds", text)
    try:
        frame_time = strict_number(time_tok)
    except ValueError:
        raise CaptureError(path, f"Frame Time: {time_tok!r} is not a number",
                           line=k + 2) from None
    if not math.isfinite(frame_time):
        raise CaptureError(path, f"Frame Time: {time_tok!r} is not finite", line=k + 2)
    first = k + 3  # 1-based line number of frame 0
    data = lines[k + 2:]
    while data and not data[-1].strip():
        data.pop()
    if not data:
        raise CaptureError(path, f"no frames: the MOTION section holds zero frames "
                           f"(Frames: {stated})", line=k + 1)
    rows = [line.split() for line in data]
    bad = [i for i, r in enumerate(rows) if len(r) != n_channels]
    if bad:
        i = bad[0]
        lineno = first + i
        if not rows[i]:
            raise CaptureError(path, f"frame {i}: blank line inside the MOTION data",
                               line=lineno)
        if i == len(rows) - 1 and len(rows[i]) < n_channels and not text.endswith(
                ("\n", "\r")):
            raise CaptureError(
                path, f"truncated MOTION section: last frame {i} holds {len(rows[i])} of "
                f"{n_channels} values (no line end)", line=lineno)
        raise CaptureError(
            path, f"frame {i}: {len(rows[i])} values, the hierarchy declares {n_channels} "
            "channels", line=lineno)
    if len(rows) != stated:
        raise CaptureError(
            path, f"'Frames: {stated}' but the MOTION section holds {len(rows)} frame lines",
            line=k + 1)
    try:
        values = np.array(rows, dtype=np.float64)
    except ValueError:
        values = None
    plain = all(plain_number(tok) for i, line in enumerate(data) if not plain_number(line)
                for tok in rows[i])  # a line with a non-ASCII space may hold plain numbers
    if values is None or not plain or not np.isfinite(values).all():
        _raise_bad_value(path, rows, first, joints, values)
    return values.reshape(len(rows), n_channels), frame_time, first


def _channel_label(joints: list[BvhJoint], col: int) -> str:
    for j in joints:
        if j.first_channel <= col < j.first_channel + len(j.channels):
            return f"{j.name}.{j.channels[col - j.first_channel]}"
    return f"column {col}"


def _raise_bad_value(path: Path, rows: list[list[str]], first: int, joints: list[BvhJoint],
                     values: np.ndarray | None) -> None:
    for i, row in enumerate(rows):
        for c, tok in enumerate(row):
            try:
                v = strict_number(tok)
            except ValueError:
                raise CaptureError(
                    path, f"frame {i}: value {c + 1} ({_channel_label(joints, c)}) is not a "
                    f"number: {tok!r}", line=first + i) from None
            if not math.isfinite(v):
                raise CaptureError(
                    path, f"frame {i}: value {c + 1} ({_channel_label(joints, c)}) is not "
                    f"finite ({tok})", line=first + i)
    raise AssertionError("unreachable: a bad value was detected but not found")


# --------------------------------------------------------------------------- kinematics
def _axis_rotations(angles_deg: np.ndarray, axis: int) -> np.ndarray:
    """``(T, 3, 3)`` rotation matrices about coordinate ``axis`` by ``angles_deg`` degrees."""
    a = np.radians(angles_deg)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((a.shape[0], 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[:, axis, axis] = 1.0
    out[:, i, i] = c
    out[:, j, j] = c
    out[:, i, j] = -s
    out[:, j, i] = s
    return out


def local_transforms(joint: BvhJoint, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(R (T, 3, 3), t (T, 3))``: a joint's rotation and translation in its parent's frame."""
    T = values.shape[0]
    t = np.broadcast_to(np.asarray(joint.offset, np.float64), (T, 3)).copy()
    R = None
    for k, ch in enumerate(joint.channels):
        col = values[:, joint.first_channel + k]
        axis = _AXIS[ch[0]]
        if ch.endswith("position"):
            t[:, axis] = col
        else:
            Rk = _axis_rotations(col, axis)
            R = Rk if R is None else R @ Rk
    if R is None:
        R = np.broadcast_to(np.eye(3), (T, 3, 3))
    return R, t


def forward_kinematics(
    joints: tuple[BvhJoint, ...] | list[BvhJoint], values: np.ndarray, end_sites: bool = False,
) -> np.ndarray:
    """World positions ``(T, J, 3)`` float64 of every joint (file order; end sites if asked).

    Vectorised over frames: one pass over the joints, each a few ``(T, 3, 3)`` products.
    ``values`` is ``(T, C)``, the MOTION lines (degrees, file units).
    """
    values = np.asarray(values, np.float64)
    T = values.shape[0]
    rot: list[np.ndarray] = []
    pos: list[np.ndarray] = []
    for j in joints:
        R, t = local_transforms(j, values)
        if j.parent < 0:
            rot.append(R)
            pos.append(t)
        else:
            Rp = rot[j.parent]
            pos.append(pos[j.parent] + np.einsum("tij,tj->ti", Rp, t))
            rot.append(Rp @ R)
    keep = [k for k, j in enumerate(joints) if end_sites or not j.end_site]
    if not keep:
        return np.zeros((T, 0, 3))
    return np.stack([pos[k] for k in keep], axis=1)
