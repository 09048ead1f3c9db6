"""Corpus cases of NTU RGB+D skeleton files (``kind: ntu``, ``srbp ingest``).

The valid input is five ``.skeleton`` files generated from real SBU sequences
(``tests/datasets/ntu_files.py``): three takes in group ``P001`` and two in ``P002``.
Each case damages one take of ``P001`` in one way. A malformed take is *quarantined*: the
ingest of its group still exits 0 and writes the group's other takes, and logs one line
``quarantined: <file>:<line>: <what>``; the other group ingests too.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import pytest

from srbp.datasets import sbu as sbu_reader
from tests.conftest import IN_CI, SBU_ROOT
from tests.datasets import ntu_files as gen
from tests.reliability.corpus import Format, Where, case, ingest_group, spec_path

TAKES = {"P001": ("S001C001P001R001A050", "S001C001P001R001A051", "S001C001P001R001A052"),
         "P002": ("S002C001P002R001A050", "S002C001P002R001A051")}
#: the take every case damages
TAKE = "S001C001P001R001A051"


def build(scratch: Path) -> Path:
    """Five generated takes (12 frames each, of real SBU sequences) and the dataset's settings
    (``spec.json`` beside them)."""
    if not (SBU_ROOT / "s01s02").is_dir():
        if IN_CI:
            pytest.fail(f"CI=true but the SBU release is missing at {SBU_ROOT}")
        pytest.skip(f"SBU release not found at {SBU_ROOT}")
    caps = sbu_reader.read_group(SBU_ROOT / "s01s02")
    root = scratch / "ntu"
    names = [n for takes in TAKES.values() for n in takes]
    for name, cap in zip(names, caps, strict=False):
        pos = gen.to_kinect25(cap.positions[:12])
        gen.write(root / f"{name}.skeleton", gen.two_person_frames(pos))
    spec = {"kind": "ntu", "root": str(root), "min_track_frames": 1, "max_missing_frames": 3}
    spec_path(root).write_text(json.dumps(spec))
    return root


NTU = Format("ntu", build, ingest_group("ntu", "P001"), output="P001.parquet",
             other=ingest_group("ntu", "P002"), other_output="P002.parquet")


def _path(root: Path) -> Path:
    return root / f"{TAKE}.skeleton"


def _set_line(n: int, text: str | None) -> Callable[[Path], Where]:
    """Replace 1-based line ``n`` of the damaged take (``None``: delete it)."""

    def damage(root: Path) -> Where:
        path = _path(root)
        lines = path.read_bytes().decode().split("\r\n")
        if text is None:
            del lines[n - 1]
        else:
            lines[n - 1] = text
        path.write_bytes("\r\n".join(lines).encode())
        return Where(path, line=n if text is not None else None)

    return damage


def _joint(*values: str) -> str:
    return " ".join(values)


GOOD = ("0.1", "0.2", "2.5", "250.5", "200.5", "960.5", "540.5", "0.9", "0.1", "0.2", "0.3", "2")

for _name, _line, _text, _expect in (
    ("frame-count-not-integer", 1, "12.5", r"the frame count is not an integer: '12\.5'"),
    ("frame-count-two-values", 1, "12 3", r"expected the frame count \(one integer\)"),
    ("body-count-beyond-six", 2, "7", r"body count of frame 1 7 is out of range \(0\.\.6\)"),
    ("body-line-short", 3, "1 0 1 1 1 1 0 0.01 2", r"body info line .* 9 values, expected 10"),
    ("body-id-not-integer", 3, "x1 0 1 1 1 1 0 0.01 -0.04 2", r"body id 'x1' is not an integer"),
    ("joint-count-not-25", 4, "20", r"joint count of body 1 of frame 1 20 is out of range"),
    ("joint-line-short", 5, _joint(*GOOD[:11]), r"joint 1 line has 11 values, expected 12"),
    ("joint-value-not-a-number", 6, _joint(GOOD[0], "abc", *GOOD[2:]),
     r"joint 2 line: value 'abc' is not a number"),
    ("joint-value-nan", 7, _joint(GOOD[0], "nan", *GOOD[2:]), r"joint 3 y is not finite"),
    ("joint-value-inf", 8, _joint("inf", *GOOD[1:]), r"joint 4 x is not finite"),
    ("joint-value-huge", 9, _joint(*GOOD[:2], "1e308", *GOOD[3:]),
     r"joint 5 z = 1e\+308 m is not a position"),
    ("frame-count-digit-separator", 1, "1_2", r"the frame count is not an integer: '1_2'"),
    ("body-id-digit-separator", 3, "1_1 0 1 1 1 1 0 0.01 -0.04 2",
     r"body id '1_1' is not an integer"),
    ("joint-value-digit-separator", 6, _joint(GOOD[0], "0.2_1", *GOOD[2:]),
     r"joint 2 line: value '0\.2_1' is not a number"),
    ("second-body-id-repeats", 30, "72057594037931101 0 1 1 1 1 0 0.01 -0.04 2",
     r"frame 1 lists body id 72057594037931101 twice"),
):
    case(NTU, _name, expect=_expect, quarantined=True)(_set_line(_line, _text))


@case(NTU, "joint-line-missing", expect=r"values, expected|truncated file",
      quarantined=True)
def _(root: Path) -> Where:
    _set_line(10, None)(root)
    return Where(_path(root))


@case(NTU, "truncated-inside-a-line", expect=r"ends inside this line: truncated file",
      quarantined=True)
def _(root: Path) -> Where:
    path = _path(root)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 40])
    return Where(path, line=data[: len(data) - 40].count(b"\n") + 1)


@case(NTU, "truncated-at-a-line-end", expect=r"truncated file", quarantined=True)
def _(root: Path) -> Where:
    path = _path(root)
    lines = path.read_bytes().split(b"\r\n")
    path.write_bytes(b"\r\n".join(lines[:100]) + b"\r\n")
    return Where(path)


@case(NTU, "data-after-the-last-frame", expect=r"data after the last of the 12 frames",
      quarantined=True)
def _(root: Path) -> Where:
    path = _path(root)
    n = path.read_bytes().count(b"\n")
    path.write_bytes(path.read_bytes() + b"0\r\n")
    return Where(path, line=n + 1)


@case(NTU, "empty-file", expect=r"file ends after line 0, expected the frame count",
      quarantined=True)
def _(root: Path) -> Where:
    _path(root).write_bytes(b"")
    return Where(_path(root))


@case(NTU, "binary-file", expect=r"not a text file", quarantined=True)
def _(root: Path) -> Where:
    _path(root).write_bytes(bytes(range(256)))
    return Where(_path(root))


@case(NTU, "no-body-in-any-frame", expect=r"no body in any frame", quarantined=True)
def _(root: Path) -> Where:
    gen.write(_path(root), [[] for _ in range(12)])
    return Where(_path(root))


@case(NTU, "one-person-only", expect=r"one person: a two-person take needs two",
      quarantined=True)
def _(root: Path) -> Where:
    path = _path(root)
    sk = _read(path)
    gen.write(path, [[(ids[0], xyz[0])] for ids, xyz in zip(sk.ids, sk.xyz, strict=True)])
    return Where(path)


@case(NTU, "person-missing-too-long", expect=r"person B is missing in 4 consecutive frames",
      quarantined=True)
def _(root: Path) -> Where:
    path = _path(root)
    sk = _read(path)
    gen.write(path, [[(ids[b], xyz[b]) for b in range(len(ids)) if b == 0 or not 3 <= t < 7]
                     for t, (ids, xyz) in enumerate(zip(sk.ids, sk.xyz, strict=True))])
    return Where(path)


@case(NTU, "a-folder-named-like-a-take", expect=r"not a regular file", quarantined=True)
def _(root: Path) -> Where:
    path = _path(root)
    path.unlink()
    path.mkdir()
    return Where(path)


@case(NTU, "fifo-named-like-a-take", expect=r"not a regular file \(a FIFO", quarantined=True)
def _(root: Path) -> Where:
    path = _path(root)
    path.unlink()
    os.mkfifo(path)  # nobody writes it: reading it would wait for ever
    return Where(path)


def _read(path: Path):
    from srbp.datasets.ntu import read_skeleton

    return read_skeleton(path)
