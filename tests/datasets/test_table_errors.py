"""Bad input of ``kind: table`` datasets and their manifests: one line naming the file and the
line (or row, or frame), exit status 2, nothing written, the other group still ingested.

Every case is generated: a valid dataset of two groups is written, one file of group ``g1``
is damaged, and the real ``srbp ingest`` command runs on ``g1`` (and on ``g2``, which must
still succeed) in its own process.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srbp.topology import load as load_topology

JOINTS = load_topology("kinect15").joints
T = 6


@dataclass(frozen=True)
class Where:
    """What the error must name: a file, and the line when it has one."""

    path: Path
    line: int | None = None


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


@dataclass(frozen=True)
class Case:
    name: str
    build: Callable[[Path], dict]
    damage: Callable[[Path], Where]
    expect: str


CASES: list[Case] = []


def case(build: Callable[[Path], dict], name: str, expect: str):
    def register(fn: Callable[[Path], Where]) -> Callable[[Path], Where]:
        CASES.append(Case(name, build, fn, expect))
        return fn
    return register


def _edit(path: Path, fn: Callable[[list[str]], list[str]]) -> None:
    path.write_text("\n".join(fn(path.read_text().splitlines())) + "\n")


S1 = Path("g1") / "wave" / "s1.csv"


# ------------------------------------------------------------------ long layout
@case(build_long, "missing-column", r"missing column 'joint' \(joint\); columns: frame, person")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [",".join(c for k, c in enumerate(line.split(","))
                                          if k != 2) for line in ls])
    return Where(root / S1)


@case(build_long, "unknown-person", r"unknown person 'C' \(the dataset's persons are A, B\)$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls[:7], ls[7].replace(",A,", ",C,"), *ls[8:]])
    return Where(root / S1, 8)


@case(build_long, "duplicate-frame-person-joint",
      r"frame 0, person 'A', joint 'head' repeats line 2$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls, ls[1]])
    return Where(root / S1, len((root / S1).read_text().splitlines()))


@case(build_long, "missing-joint-row", r"frame 2 has no row for joint 'neck' of person 'B'$")
def _(root: Path) -> Where:
    row = 1 + (2 * 2 + 1) * len(JOINTS) + 1  # frame 2, person B, joint 1 (neck)
    _edit(root / S1, lambda ls: ls[:row] + ls[row + 1:])
    return Where(root / S1)


@case(build_long, "non-finite-value", r"z \(column 'z'\) is not finite \(nan\)$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls[:4], re.sub(r",[^,]*,m$", ",nan,m", ls[4]), *ls[5:]])
    return Where(root / S1, 5)


@case(build_long, "non-numeric-value", r"x \(column 'x'\) is not a number: 'abc'$")
def _(root: Path) -> Where:
    def bad(ls):
        parts = ls[9].split(",")
        parts[3] = "abc"
        return [*ls[:9], ",".join(parts), *ls[10:]]
    _edit(root / S1, bad)
    return Where(root / S1, 10)


@case(build_long, "mixed-units", r"mixed units in column 'unit': 'mm' here, 'm' on line 2$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls[:20], ls[20][:-1] + "mm", *ls[21:]])
    return Where(root / S1, 21)


@case(build_long, "unknown-unit", r"unknown unit 'furlong' in column 'unit'")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [ls[0], *(line[:-1] + "furlong" for line in ls[1:])])
    return Where(root / S1, 2)


@case(build_long, "frame-not-integer", r"frame number 2.5 is not an integer$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [*ls[:40], "2.5" + ls[40][1:], *ls[41:]])
    return Where(root / S1, 41)


@case(build_long, "value-overflows-float32", r"frame 0: x of joint 'head' of person 'A' "
      r"\(1e\+300 source units\) is too large in magnitude in metres$")
def _(root: Path) -> Where:
    _edit(root / S1, lambda ls: [ls[0], "0,A,head,1e300" + ls[1][ls[1].index(",", 11):],
                                 *ls[2:]])
    return Where(root / S1)


@case(build_long, "empty-file", r"file is empty \(no header line\)$")
def _(root: Path) -> Where:
    (root / S1).write_text("")
    return Where(root / S1)


@case(build_long, "binary-file", r"not a text file \(byte 1 is not UTF-8\)$")
def _(root: Path) -> Where:
    (root / S1).write_bytes(b"\x00\xff\xfe\x00garbage")
    return Where(root / S1)


# ------------------------------------------------------------------ wide layout
W1 = Path("g1") / "wave" / "s1.txt"


@case(build_wide, "wrong-column-count-in-a-row", r"90 values, the first data line has 91$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [*ls[:3], ls[3].rsplit(",", 1)[0], *ls[4:]])
    return Where(root / W1, 4)


@case(build_wide, "wrong-column-count-in-the-file",
      r"92 values a row, expected 91 \(1 leading \+ 2 person\(s\) x 15 joints x 3\)$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [line + ",0" for line in ls])
    return Where(root / W1, 1)


@case(build_wide, "truncated-last-line", r"truncated last line \(no line end\): \d+ values")
def _(root: Path) -> Where:
    text = (root / W1).read_text().rstrip("\n")
    (root / W1).write_text(text[: len(text) - 40])
    return Where(root / W1, T)


@case(build_wide, "blank-line-inside", r"blank line inside the data$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [*ls[:2], "", *ls[2:]])
    return Where(root / W1, 3)


@case(build_wide, "frame-goes-back", r"frame number 3 goes back \(previous 4\)$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [ls[0], ls[1], ls[3], ls[2], *ls[4:]])
    return Where(root / W1, 4)


@case(build_wide, "frame-repeats-with-other-values",
      r"frame number 2 repeats with different values$")
def _(root: Path) -> Where:
    _edit(root / W1, lambda ls: [ls[0], ls[1], "2" + ls[2][1:], *ls[3:]])
    return Where(root / W1, 3)


@case(build_wide, "unknown-label", r"label 'wave' is not in the dataset's labels \(hug\)$")
def _(root: Path) -> Where:
    # the label map is part of the config: written beside the data for the command
    (root / "labels.json").write_text(json.dumps({"hug": "hugging"}))
    return Where(root / W1)


# ------------------------------------------------------------------ one file per person
P1 = Path("g1") / "wave" / "s1_A.tsv"


@case(build_per_person, "missing-coordinate-column",
      r"missing column 'r_hand_z' \(joint 'r_hand', axis z, person 'A'\)$")
def _(root: Path) -> Where:
    def drop(ls):
        k = ls[0].split("\t").index("r_hand_z")
        return ["\t".join(c for i, c in enumerate(line.split("\t")) if i != k) for line in ls]
    _edit(root / P1, drop)
    return Where(root / P1)


@case(build_per_person, "unknown-person-in-file-name",
      r"unknown person 'C' in the file name \(the dataset's persons are A, B\)$")
def _(root: Path) -> Where:
    path = root / "g1" / "wave" / "s1_C.tsv"
    path.write_text((root / P1).read_text())
    return Where(path)


@case(build_per_person, "file-of-a-person-missing",
      r"sequence g1/wave/s1 has no file for person 'B'")
def _(root: Path) -> Where:
    (root / "g1" / "wave" / "s1_B.tsv").unlink()
    return Where(root / P1)


# ------------------------------------------------------------------ manifest
@case(build_manifest, "segment-outside-its-recording",
      r"segment 3..9 of sequence 'b' is outside its recording \(6 frames: 0..6\)$")
def _(root: Path) -> Where:
    _edit(root / "manifest.csv", lambda ls: [*ls[:2], "b,g1,hug,g1/wave/s1.csv,3,9", *ls[3:]])
    return Where(root / "manifest.csv", 3)


@case(build_manifest, "label-for-a-file-that-does-not-exist",
      r"file 'g1/wave/gone.csv' \(.*gone.csv\) does not exist$")
def _(root: Path) -> Where:
    _edit(root / "manifest.csv", lambda ls: [*ls[:2], "b,g1,hug,g1/wave/gone.csv,,", *ls[3:]])
    return Where(root / "manifest.csv", 3)


@case(build_manifest, "manifest-sequence-twice", r"sequence 'a' of group 'g1' already listed "
      r"on line 2$")
def _(root: Path) -> Where:
    _edit(root / "manifest.csv", lambda ls: [*ls[:2], "a,g1,hug,g1/wave/s1.csv,3,6", *ls[3:]])
    return Where(root / "manifest.csv", 3)


@case(build_manifest, "manifest-empty-label", r"column 'label' is empty")
def _(root: Path) -> Where:
    _edit(root / "manifest.csv", lambda ls: [*ls[:2], "b,g1,,g1/wave/s1.csv,3,6", *ls[3:]])
    return Where(root / "manifest.csv", 3)


# ------------------------------------------------------------------ Parquet
Q1 = Path("g1") / "wave" / "s1.parquet"


@case(build_parquet, "parquet-non-finite-value", r"row 17: y \(column 'y'\) is not finite "
      r"\(inf\)$")
def _(root: Path) -> Where:
    t = pq.read_table(root / Q1)
    y = t.column("y").to_numpy().copy()
    y[16] = np.inf
    pq.write_table(t.set_column(t.schema.get_field_index("y"), "y", pa.array(y)), root / Q1)
    return Where(root / Q1)


@case(build_parquet, "parquet-missing-column", r"missing column 'z' \(z\); columns: frame, ")
def _(root: Path) -> Where:
    pq.write_table(pq.read_table(root / Q1).drop_columns(["z"]), root / Q1)
    return Where(root / Q1)


@case(build_parquet, "parquet-unreadable", r"cannot read as Parquet")
def _(root: Path) -> Where:
    (root / Q1).write_bytes(b"PAR1 this is not a Parquet file")
    return Where(root / Q1)


# ------------------------------------------------------------------ the runner
def _ingest(spec: dict, group: str, out: Path) -> subprocess.CompletedProcess:
    argv = [sys.executable, "-m", "srbp.cli", "ingest", "--dataset", "mine", "--spec",
            json.dumps(spec), "--group", group, "--out", str(out)]
    return subprocess.run(argv, capture_output=True, text=True, timeout=120)


def test_at_least_ten_table_and_manifest_cases():
    assert len(CASES) >= 10 and len({c.name for c in CASES}) == len(CASES)


@pytest.mark.parametrize("c", CASES, ids=[c.name for c in CASES])
def test_bad_input(c: Case, tmp_path: Path) -> None:
    root = tmp_path / "data"
    spec = c.build(root)
    where = c.damage(root)
    labels = root / "labels.json"
    if labels.exists():
        spec["labels"] = json.loads(labels.read_text())
    out_dir = tmp_path / "out"
    res = _ingest(spec, "g1", out_dir / "g1.parquet")
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    assert "Traceback" not in res.stderr
    errors = [ln for ln in res.stderr.splitlines() if ": error: " in ln]
    assert len(errors) == 1 and res.stderr.rstrip("\n").endswith(errors[0]), res.stderr[-2000:]
    place = re.escape(str(where.path)) + (f":{where.line}" if where.line else "")
    m = re.match(rf"srbp ingest: error: {place}: ", errors[0])
    assert m, errors[0]
    assert re.search(c.expect, errors[0][m.end():]), errors[0]
    assert not out_dir.exists() or not any(out_dir.iterdir())   # nothing written
    # the other group is unaffected
    res = _ingest(spec, "g2", out_dir / "g2.parquet")
    assert res.returncode == 0, res.stderr[-2000:]
    assert (out_dir / "g2.parquet").is_file()
