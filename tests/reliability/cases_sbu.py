"""Corpus cases of the SBU Kinect Interaction text format (``srbp ingest``, ``srbp groups``).

Covers every kind the README's "Bad input" section lists, and those of the reliability issue
(overflow to inf, frame numbers beyond int32, a BOM, digit separators, huge values, a release
root that is a file). See :mod:`tests.reliability.corpus` for the pattern.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np

from tests.reliability.corpus import Format, Where, case, whole_file_cases

SET = "s01s02"
SEQUENCES = ("01/001", "01/002", "02/001")
N_FRAMES = 12
FILE = Path(SET) / "01" / "001" / "skeleton_pos.txt"


def _line(rng: np.random.Generator, frame: int) -> str:
    xy = rng.uniform(0.2, 0.8, size=(30, 2))
    z = rng.uniform(1.5, 4.0, size=(30, 1))
    vals = np.hstack([xy, z]).ravel()
    return ",".join([str(frame)] + [f"{v:.7f}" for v in vals])


def build(scratch: Path) -> Path:
    """A valid release of one set, three sequences of 12 frames (deterministic)."""
    root = scratch / "sbu"
    rng = np.random.default_rng(2012)
    for seq in SEQUENCES:
        path = root / SET / seq / "skeleton_pos.txt"
        path.parent.mkdir(parents=True)
        path.write_text("".join(_line(rng, f) + "\n" for f in range(1, N_FRAMES + 1)))
    return root


def ingest(root: Path, out: Path) -> list[str]:
    return ["ingest", "--dataset", "sbu", "--spec", json.dumps({"root": str(root)}),
            "--group", SET, "--out", str(out)]


SBU = Format("sbu", build, ingest, output=f"{SET}.parquet")
SBU_ROOT = Format("sbu-root", build,
                  lambda root, out: ["groups", "--dataset", "sbu", "--spec",
                                     json.dumps({"root": str(root)})])


# ------------------------------------------------------------------ helpers
def _lines(root: Path) -> list[str]:
    return (root / FILE).read_text().splitlines()


def _save(root: Path, lines: list[str], end: str = "\n") -> Path:
    path = root / FILE
    path.write_text("\n".join(lines) + end)
    return path


def _set_value(root: Path, lineno: int, col: int, text: str) -> Where:
    """Replace value ``col`` (1-based; 1 = the frame number) of line ``lineno``."""
    lines = _lines(root)
    parts = lines[lineno - 1].split(",")
    parts[col - 1] = text
    lines[lineno - 1] = ",".join(parts)
    return Where(_save(root, lines), lineno)


# ------------------------------------------------------------------ values
@case(SBU, "extra-value", r"expected 91 comma-separated values, found 92")
def _(root: Path) -> Where:
    lines = _lines(root)
    lines[4] += ",0.5"
    return Where(_save(root, lines), 5)


@case(SBU, "missing-value", r"expected 91 comma-separated values, found 90")
def _(root: Path) -> Where:
    lines = _lines(root)
    lines[2] = lines[2].rsplit(",", 1)[0]
    return Where(_save(root, lines), 3)


@case(SBU, "semicolon-separated", r"expected 91 comma-separated values, found 88")
def _(root: Path) -> Where:
    lines = _lines(root)
    lines[2] = lines[2].replace(",", ";", 3)
    return Where(_save(root, lines), 3)


#: case -> (line, value (1 = the frame number), its new text, pattern the message must match)
SET_VALUE_CASES: dict[str, tuple[int, int, str, str]] = {
    "non-numeric": (3, 8, "abc", r"value 8 is not a number: 'abc'$"),
    "digit-separator": (4, 9, "0.2_1", r"value 9 is not a number: '0.2_1'$"),
    "huge-bad-value-is-cut": (2, 10, "x" * 200_000,
                              r"value 10 is not a number: 'xxxx+'\.\.\. \(200,000 characters\)$"),
    **{f"not-finite-{bad}": (7, 21, bad, r"value 21 is not finite")
       for bad in ("nan", "NaN", "inf", "-inf")},
    **{f"overflow-{big}": (6, 30, big, rf"value 30 \({re.escape(f'{float(big):g}')}\) is too "
                                       r"large in magnitude")
       for big in ("1e39", "-1e39", "1e308")},
    # frame numbers
    "frame-not-integer": (4, 1, "4.5", r"frame number 4\.5 is not an integer"),
    "frame-beyond-int32": (N_FRAMES, 1, str(2**31),
                           r"frame number 2147483648 is out of range 0\.\.2147483647"),
    "frame-negative": (1, 1, "-3", r"frame number -3 is out of range"),
    "frame-repeats-with-other-values": (6, 1, "5",
                                        r"frame number 5 repeats with different values"),
}

for _name, (_lineno, _col, _text, _expect) in SET_VALUE_CASES.items():

    @case(SBU, _name, _expect)
    def _(root: Path, line: int = _lineno, col: int = _col, text: str = _text) -> Where:
        return _set_value(root, line, col, text)


# ------------------------------------------------------------------ frame numbers
@case(SBU, "frame-goes-back", r"frame number 4 goes back \(previous 5\)")
def _(root: Path) -> Where:
    lines = _lines(root)
    lines[3], lines[4] = lines[4], lines[3]
    return Where(_save(root, lines), 5)


# ------------------------------------------------------------------ file structure
whole_file_cases(SBU, FILE, {
    "empty-file": (b"", r"file is empty"),
    "blank-lines-only": (b"\n \n\n", r"file is empty"),
    "binary-file": (b"\x00\xff\xfe garbage", r"not a text file \(byte 1 is not ASCII\)"),
})


@case(SBU, "blank-line-inside", r"blank line inside the data")
def _(root: Path) -> Where:
    lines = _lines(root)
    lines.insert(3, "")
    return Where(_save(root, lines), 4)


@case(SBU, "truncated-last-line", r"truncated last line \(no line end\)")
def _(root: Path) -> Where:
    lines = _lines(root)
    lines[-1] = lines[-1][: len(lines[-1]) // 2]
    return Where(_save(root, lines, end=""), len(lines))


@case(SBU, "non-ascii-byte", r"not a text file \(byte \d+ is not ASCII\)")
def _(root: Path) -> Where:
    data = (root / FILE).read_bytes()
    (root / FILE).write_bytes(data[:50] + "é".encode("latin-1") + data[51:])
    return Where(root / FILE)


@case(SBU, "utf8-bom", r"starts with a UTF-8 byte-order mark \(BOM\)")
def _(root: Path) -> Where:
    (root / FILE).write_bytes(b"\xef\xbb\xbf" + (root / FILE).read_bytes())
    return Where(root / FILE)


@case(SBU, "unreadable-file", r"cannot read file")
def _(root: Path) -> Where:
    (root / FILE).unlink()
    (root / FILE).mkdir()  # a folder where the file should be: reading fails even for root
    return Where(root / FILE)



@case(SBU, "fifo-named-skeleton-pos", r"cannot read file: not a regular file \(a FIFO")
def _(root: Path) -> Where:
    (root / FILE).unlink()
    os.mkfifo(root / FILE)  # nobody writes it: opening it for reading would wait for ever
    return Where(root / FILE)


@case(SBU, "symlink-to-dev-zero", r"cannot read file: not a regular file \(a character device")
def _(root: Path) -> Where:
    (root / FILE).unlink()
    (root / FILE).symlink_to("/dev/zero")  # reading it would never end (MemoryError)
    return Where(root / FILE)

# ------------------------------------------------------------------ folder layout
@case(SBU, "sequence-folder-without-file", r"sequence folder has no skeleton_pos\.txt")
def _(root: Path) -> Where:
    (root / FILE).unlink()
    return Where(root / FILE.parent)


@case(SBU, "unknown-class-folder", r"unknown class folder '09'")
def _(root: Path) -> Where:
    (root / SET / "09" / "001").mkdir(parents=True)
    return Where(root / SET / "09")


@case(SBU, "file-in-set-folder", r"unexpected file in a set folder")
def _(root: Path) -> Where:
    (root / SET / "notes.txt").write_text("x")
    return Where(root / SET / "notes.txt")


@case(SBU, "file-in-class-folder", r"unexpected file in a class folder")
def _(root: Path) -> Where:
    (root / SET / "01" / "readme").write_text("x")
    return Where(root / SET / "01" / "readme")


@case(SBU, "set-folder-without-sequences", r"set folder holds no sequences")
def _(root: Path) -> Where:
    for seq in SEQUENCES:
        (root / SET / seq / "skeleton_pos.txt").unlink()
        (root / SET / seq).rmdir()
    for cls in ("01", "02"):
        (root / SET / cls).rmdir()
    return Where(root / SET)


# ------------------------------------------------------------------ the release root
@case(SBU_ROOT, "root-is-a-file", r"SBU release root is a file, not a folder")
def _(root: Path) -> Where:
    bad = root.parent / "sbu.zip"
    bad.write_bytes(b"PK")
    root.rename(root.parent / "unused")
    bad.rename(root)
    return Where(root)


@case(SBU_ROOT, "root-missing", r"SBU release folder does not exist")
def _(root: Path) -> Where:
    root.rename(root.parent / "elsewhere")
    return Where(root)


# ------------------------------------------------------------------ repaired, not rejected
@case(SBU, "frame-gap", r"frame numbers skip from 5 to 9 \(3 missing\)", repaired=True)
def _(root: Path) -> Where:
    lines = _lines(root)
    del lines[5:8]
    return Where(_save(root, lines))


@case(SBU, "exact-duplicate-line", r"exact duplicate of frame 5 dropped", repaired=True)
def _(root: Path) -> Where:
    lines = _lines(root)
    lines.insert(5, lines[4])
    return Where(_save(root, lines))
