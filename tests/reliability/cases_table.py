"""Corpus cases of joint tables (``kind: table``) and their manifests (``srbp ingest``).

Every case is generated: a valid dataset of two groups is written in one of five layouts
(long CSV, wide headerless text, one TSV file per person, a manifest with segments, long
Parquet), one file of group ``g1`` (or the manifest, or the settings) is damaged, and the real
``srbp ingest`` of ``g1`` must fail with one line naming the file and the line (text), row
(Parquet) or frame, while ``g2`` still ingests. These were ``tests/datasets/
test_table_errors.py``; see :mod:`tests.reliability.corpus` for the pattern.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from srbp.topology import load as load_topology
from tests.reliability.corpus import Format, Where, case, ingest_group, spec_path, whole_file_cases

JOINTS = load_topology("kinect15").joints
T = 6


def _pos(seed: int, persons: int = 2) -> np.ndarray:
    return np.round(np.random.default_rng(seed).uniform(-1, 2, (T, persons, len(JOINTS), 3)), 4)


# ------------------------------------------------------------------ the valid datasets
def _long_lines(pos: np.ndarray, persons=("A", "B")) -> list[str]:
    lines = ["frame,person,joint,x,y,z,unit"]
    for t in range(pos.shape[0]):
        for p, name in enumerate(persons):
            for j, joint in enumerate(JOINTS):
                x, y, z = pos[t, p, j].tolist()
                lines.append(f"{t},{name},{joint},{x},{y},{z},m")
    return lines


def build_long(root: Path) -> dict:
    for k, (g, label, seq) in enumerate([("g1", "wave", "s1"), ("g1", "hug", "s2"),
                                         ("g2", "wave", "s3")]):
        path = root / g / label / f"{seq}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("\n".join(_long_lines(_pos(k))) + "\n")
    return {"kind": "table", "root": str(root), "files": "{group}/{label}/{sequence}.csv",
            "layout": "long", "persons": ["A", "B"], "columns": {"unit": "unit"}, "fps": 30}


def build_wide(root: Path) -> dict:
    for k, (g, label, seq) in enumerate([("g1", "wave", "s1"), ("g2", "hug", "s3")]):
        pos = _pos(k)
        path = root / g / label / f"{seq}.txt"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("".join(",".join([str(t + 1), *map(str, pos[t].reshape(-1).tolist())])
                                + "\n" for t in range(T)))
    return {"kind": "table", "root": str(root), "files": "{group}/{label}/{sequence}.txt",
            "format": "csv", "header": False, "columns": {"frame": 1}, "leading": 1,
            "persons": 2, "joints": list(JOINTS), "fps": 15}


def build_per_person(root: Path) -> dict:
    for k, (g, label, seq) in enumerate([("g1", "wave", "s1"), ("g2", "wave", "s3")]):
        pos = _pos(k)
        for p, name in enumerate(("A", "B")):
            path = root / g / label / f"{seq}_{name}.tsv"
            path.parent.mkdir(parents=True, exist_ok=True)
            head = ["frame", *(f"{j}_{a}" for j in JOINTS for a in "xyz")]
            path.write_text("\n".join(["\t".join(head)] + [
                "\t".join([str(t), *map(str, pos[t, p].reshape(-1).tolist())])
                for t in range(T)]) + "\n")
    return {"kind": "table", "root": str(root), "files": "{group}/{label}/{sequence}_{person}.tsv",
            "coordinates": "{joint}_{axis}", "persons": ["A", "B"],
            "columns": {"frame": "frame"}, "fps": 15}


def build_manifest(root: Path) -> dict:
    spec = build_long(root / "data")
    (root / "manifest.csv").write_text(
        "sequence,group,label,file,start,stop\n"
        "a,g1,wave,g1/wave/s1.csv,0,3\n"
        "b,g1,hug,g1/wave/s1.csv,3,6\n"
        "c,g2,wave,g2/wave/s3.csv,,\n")
    del spec["files"]
    return {**spec, "manifest": str(root / "manifest.csv"), "root": str(root / "data")}


def build_parquet(root: Path) -> dict:
    for k, (g, label, seq) in enumerate([("g1", "wave", "s1"), ("g2", "wave", "s3")]):
        pos = _pos(k)
        t, p, j = np.meshgrid(np.arange(T), np.arange(2), np.arange(len(JOINTS)),
                              indexing="ij")
        path = root / g / label / f"{seq}.parquet"
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.table({
            "frame": t.reshape(-1), "person": ["AB"[i] for i in p.reshape(-1)],
            "joint": [JOINTS[i] for i in j.reshape(-1)], "x": pos[..., 0].reshape(-1),
            "y": pos[..., 1].reshape(-1), "z": pos[..., 2].reshape(-1)}), path)
    return {"kind": "table", "root": str(root), "files": "{group}/{label}/{sequence}.parquet",
            "layout": "long", "fps": 30}


def _format(name: str, build_spec: Callable[[Path], dict]) -> Format:
    """A table layout as a corpus format: the data under ``<scratch>/data``, the dataset's
    settings in ``<scratch>/spec.json``; ``srbp ingest`` of g1 (damaged) and of g2."""

    def build(scratch: Path) -> Path:
        root = scratch / "data"
        spec_path(root).write_text(json.dumps(build_spec(root)))
        return root

    return Format(name, build, ingest_group("mine", "g1"), output="g1.parquet",
                  other=ingest_group("mine", "g2"), other_output="g2.parquet")


LONG = _format("table-long", build_long)
WIDE = _format("table-wide", build_wide)
PER_PERSON = _format("table-per-person", build_per_person)
MANIFEST = _format("table-manifest", build_manifest)
PARQUET = _format("table-parquet", build_parquet)


def _edit(path: Path, fn: Callable[[list[str]], list[str]]) -> None:
    path.write_text("\n".join(fn(path.read_text().splitlines())) + "\n")


S1 = Path("g1") / "wave" / "s1.csv"


# ------------------------------------------------------------------ long layout
@case(LONG, "missing-column", r"missing column 'joint' \(joint\); columns: frame, person")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [",".join(c for k, c in enumerate(line.split(","))
                                          if k != 2) for line in ls])
    return Where(root / S1)


@case(LONG, "unknown-person", r"unknown person 'C' \(the dataset's persons are A, B\)$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls[:7], ls[7].replace(",A,", ",C,"), *ls[8:]])
    return Where(root / S1, 8)


@case(LONG, "duplicate-frame-person-joint",
      r"frame 0, person 'A', joint 'head' repeats line 2$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls, ls[1]])
    return Where(root / S1, len((root / S1).read_text().splitlines()))


@case(LONG, "missing-joint-row", r"frame 2 has no row for joint 'neck' of person 'B'$")
def _(root: Path) -> Where:
    row = 1 + (2 * 2 + 1) * len(JOINTS) + 1  # frame 2, person B, joint 1 (neck)
    _edit(root / S1, lambda ls: ls[:row] + ls[row + 1:])
    return Where(root / S1)


@case(LONG, "non-finite-value", r"z \(column 'z'\) is not finite \(nan\)$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls[:4], re.sub(r",[^,]*,m$", ",nan,m", ls[4]), *ls[5:]])
    return Where(root / S1, 5)


@case(LONG, "non-numeric-value", r"x \(column 'x'\) is not a number: 'abc'$")
def _(root: Path) -> Where:
    def bad(ls):
        parts = ls[9].split(",")
        parts[3] = "abc"
        return [*ls[:9], ",".join(parts), *ls[10:]]
    _edit(root / S1, bad)
    return Where(root / S1, 10)


@case(LONG, "mixed-units", r"mixed units in column 'unit': 'mm' here, 'm' on line 2$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls[:20], ls[20][:-1] + "mm", *ls[21:]])
    return Where(root / S1, 21)


@case(LONG, "unknown-unit", r"unknown unit 'furlong' in column 'unit'")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [ls[0], *(line[:-1] + "furlong" for line in ls[1:])])
    return Where(root / S1, 2)


@case(LONG, "frame-not-integer", r"frame number 2.5 is not an integer$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls[:40], "2.5" + ls[40][1:], *ls[41:]])
    return Where(root / S1, 41)


@case(LONG, "value-overflows-float32", r"frame 0: x of joint 'head' of person 'A' "
      r"\(1e\+300 source units\) is too large in magnitude in metres$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [ls[0], "0,A,head,1e300" + ls[1][ls[1].index(",", 11):],
                                 *ls[2:]])
    return Where(root / S1)


whole_file_cases(LONG, S1, {
    "empty-file": (b"", r"file is empty \(no header line\)$"),
    "binary-file": (b"\x00\xff\xfe\x00garbage", r"not a text file \(byte 1 is not UTF-8\)$"),
})


# ------------------------------------------------------------------ wide layout
W1 = Path("g1") / "wave" / "s1.txt"


@case(WIDE, "wrong-column-count-in-a-row", r"90 values, the first data line has 91$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [*ls[:3], ls[3].rsplit(",", 1)[0], *ls[4:]])
    return Where(root / W1, 4)


@case(WIDE, "wrong-column-count-in-the-file",
      r"92 values a row, expected 91 \(1 leading \+ 2 person\(s\) x 15 joints x 3\)$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [line + ",0" for line in ls])
    return Where(root / W1, 1)


@case(WIDE, "truncated-last-line", r"truncated last line \(no line end\): \d+ values")
def _(root: Path) -> Where:
    text = (root / W1).read_text().rstrip("\n")
    (root / W1).write_text(text[: len(text) - 40])
    return Where(root / W1, T)


@case(WIDE, "blank-line-inside", r"blank line inside the data$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [*ls[:2], "", *ls[2:]])
    return Where(root / W1, 3)


@case(WIDE, "frame-goes-back", r"frame number 3 goes back \(previous 4\)$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [ls[0], ls[1], ls[3], ls[2], *ls[4:]])
    return Where(root / W1, 4)


@case(WIDE, "frame-repeats-with-other-values",
      r"frame number 2 repeats with different values$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [ls[0], ls[1], "2" + ls[2][1:], *ls[3:]])
    return Where(root / W1, 3)


@case(WIDE, "unknown-label", r"label 'wave' is not in the dataset's labels \(hug\)$")
def _(root: Path) -> Where:
    spec = json.loads(spec_path(root).read_text())  # the label map is part of the config
    spec_path(root).write_text(json.dumps({**spec, "labels": {"hug": "hugging"}}))
    return Where(root / W1)


# ------------------------------------------------------------------ one file per person
P1 = Path("g1") / "wave" / "s1_A.tsv"


@case(PER_PERSON, "missing-coordinate-column",
      r"missing column 'r_hand_z' \(joint 'r_hand', axis z, person 'A'\)$")
def _(root: Path) -> Where:
    def drop(ls):
        k = ls[0].split("\t").index("r_hand_z")
        return ["\t".join(c for i, c in enumerate(line.split("\t")) if i != k) for line in ls]
    _edit(root / P1, drop)
    return Where(root / P1)


@case(PER_PERSON, "unknown-person-in-file-name",
      r"unknown person 'C' in the file name \(the dataset's persons are A, B\)$")
def _(root: Path) -> Where:
    path = root / "g1" / "wave" / "s1_C.tsv"
    path.write_text((root / P1).read_text())
    return Where(path)


@case(PER_PERSON, "file-of-a-person-missing",
      r"sequence g1/wave/s1 has no file for person 'B'")
def _(root: Path) -> Where:
    (root / "g1" / "wave" / "s1_B.tsv").unlink()
    return Where(root / P1)


# ------------------------------------------------------------------ manifest
def _row3(root: Path, row: str) -> Where:
    """The manifest's row on line 3 replaced by ``row``; the error names that line."""
    _edit(root / "manifest.csv", lambda ls: [*ls[:2], row, *ls[3:]])
    return Where(root / "manifest.csv", 3)


@case(MANIFEST, "segment-outside-its-recording",
      r"segment 3..9 of sequence 'b' is outside its recording \(6 frames: 0..6\)$")
def _(root: Path) -> Where:
    return _row3(root, "b,g1,hug,g1/wave/s1.csv,3,9")


@case(MANIFEST, "label-for-a-file-that-does-not-exist",
      r"file 'g1/wave/gone.csv' \(.*gone.csv\) does not exist$")
def _(root: Path) -> Where:
    return _row3(root, "b,g1,hug,g1/wave/gone.csv,,")


@case(MANIFEST, "manifest-sequence-twice", r"sequence 'a' of group 'g1' already listed "
      r"on line 2$")
def _(root: Path) -> Where:
    return _row3(root, "a,g1,hug,g1/wave/s1.csv,3,6")


@case(MANIFEST, "manifest-empty-label", r"column 'label' is empty")
def _(root: Path) -> Where:
    return _row3(root, "b,g1,,g1/wave/s1.csv,3,6")


# ------------------------------------------------------------------ Parquet
Q1 = Path("g1") / "wave" / "s1.parquet"


@case(PARQUET, "parquet-non-finite-value", r"row 17: y \(column 'y'\) is not finite "
      r"\(inf\)$")
def _(root: Path) -> Where:
    t = pq.read_table(root / Q1)
    y = t.column("y").to_numpy().copy()
    y[16] = np.inf
    pq.write_table(t.set_column(t.schema.get_field_index("y"), "y", pa.array(y)), root / Q1)
    return Where(root / Q1)


@case(PARQUET, "parquet-missing-column", r"missing column 'z' \(z\); columns: frame, ")
def _(root: Path) -> Where:
    pq.write_table(pq.read_table(root / Q1).drop_columns(["z"]), root / Q1)
    return Where(root / Q1)


@case(PARQUET, "parquet-unreadable", r"cannot read as Parquet")
def _(root: Path) -> Where:
    (root / Q1).write_bytes(b"PAR1 this is not a Parquet file")
    return Where(root / Q1)


# ------------------------------------------------------------------ reliability issue 20: digit
# separators, files that are not regular files, manifest files outside the dataset root
@case(LONG, "digit-separator-in-a-cell", r"x \(column 'x'\) is not a number: '1_0'$")
def _(root: Path) -> Where:
    def bad(ls):
        parts = ls[9].split(",")
        parts[3] = "1_0"  # Python's float() reads it as 10
        return [*ls[:9], ",".join(parts), *ls[10:]]
    _edit(root / S1, bad)
    return Where(root / S1, 10)


@case(WIDE, "digit-separator-in-a-wide-row", r"is not a number: '0\.5_1'$")
def _(root: Path) -> Where:
    path = root / "g1" / "wave" / "s1.txt"

    def bad(ls):
        parts = ls[2].split(",")
        parts[7] = "0.5_1"
        return [*ls[:2], ",".join(parts), *ls[3:]]
    _edit(path, bad)
    return Where(path, 3)


@case(LONG, "non-ascii-digits-in-a-cell", r"x \(column 'x'\) is not a number: '\u0661'$")
def _(root: Path) -> Where:
    def bad(ls):
        parts = ls[9].split(",")
        parts[3] = "\u0661"  # ARABIC-INDIC DIGIT ONE: float() reads it as 1.0
        return [*ls[:9], ",".join(parts), *ls[10:]]
    _edit(root / S1, bad)
    return Where(root / S1, 10)


@case(LONG, "fifo-matching-the-pattern", r"cannot read file: not a regular file \(a FIFO")
def _(root: Path) -> Where:
    (root / S1).unlink()
    os.mkfifo(root / S1)  # nobody writes it: reading it would wait for ever
    return Where(root / S1)


@case(LONG, "symlink-to-dev-zero", r"cannot read file: not a regular file \(a character device")
def _(root: Path) -> Where:
    (root / S1).unlink()
    (root / S1).symlink_to("/dev/zero")
    return Where(root / S1)


#: manifest row on line 3 -> the error it gives (after the path and line)
MANIFEST_ROWS = {
    "manifest-file-outside-the-root": (
        "b,g1,hug,../../../etc/passwd,,", r"column 'file': file '\.\./\.\./\.\./etc/passwd' is "
        r"outside the dataset root \S+; set allow_outside_root: true to read it$"),
    "manifest-absolute-path-outside-the-root": (
        "b,g1,hug,/etc/passwd,,", r"column 'file': file '/etc/passwd' is outside the dataset "
        r"root"),
    "manifest-digit-separator": ("b,g1,hug,g1/wave/s1.csv,0_1,6",
                                 r"column 'start': '0_1' is not an integer$"),
}
for _name, (_row, _expect) in MANIFEST_ROWS.items():
    case(MANIFEST, _name, _expect)(lambda root, row=_row: _row3(root, row))


@case(MANIFEST, "manifest-symlink-pointing-outside-the-root", r"column 'file': file 'g1/wave/"
      r"s9\.csv' is a link to /etc/passwd, outside the dataset root")
def _(root: Path) -> Where:
    (root / "data" / "g1" / "wave" / "s9.csv").symlink_to("/etc/passwd")
    return _row3(root, "b,g1,hug,g1/wave/s9.csv,,")


@case(MANIFEST, "manifest-names-a-fifo", r"file 'g1/wave/s9\.csv' \(.*\): not a regular file "
      r"\(a FIFO")
def _(root: Path) -> Where:
    os.mkfifo(root / "data" / "g1" / "wave" / "s9.csv")
    return _row3(root, "b,g1,hug,g1/wave/s9.csv,,")


@case(PARQUET, "parquet-fifo", r"cannot read as Parquet: not a regular file \(a FIFO")
def _(root: Path) -> Where:
    (root / Q1).unlink()
    os.mkfifo(root / Q1)
    return Where(root / Q1)
