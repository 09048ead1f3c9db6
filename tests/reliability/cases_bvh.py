"""Corpus cases of BVH motion capture (``kind: bvh``, ``srbp ingest``).

The valid input is four real CMU takes (``../shared/data/cmu_pairs``: CRLF with a few LF
lines) as a dataset of two groups, ``g1`` = 20_11 + 21_11 (the high five) and ``g2`` = 22_07
+ 23_07, with the settings of ``config/cmu_pairs.yaml`` (cmu31_mb mapped to kinect15, CMU
units, the T-pose dropped, 15 fps). Each case damages a file of ``g1`` (mostly ``20_11.bvh``,
read first) or its settings in one way; ``srbp ingest`` of ``g1`` must fail with one line
naming the file and line (and, in ``MOTION``, the frame), and ``g2`` must still ingest.

These were ``tests/datasets/test_bvh_errors.py`` (the parser's cases, then checked on
:func:`srbp.io.bvh.parse` alone) plus the kind's own errors that the README lists. See
:mod:`tests.reliability.corpus` for the pattern.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.conftest import CMU_ROOT, IN_CI
from tests.reliability.corpus import Format, Where, case, ingest_group, spec_path, whole_file_cases

TAKE = "20_11.bvh"  # file_A of g1: parsed first
PARTNER = "21_11.bvh"
MOTION_LINE = 185  # 'MOTION' in 20_11.bvh; 'Frames: 233' is line 186, frame 0 is on line 188
GROUPS = {"g1": ("20_11", "21_11"), "g2": ("22_07", "23_07")}


def build(scratch: Path) -> Path:
    """Copies of four real takes and the dataset's settings (``spec.json`` beside them)."""
    if not all((CMU_ROOT / f"{t}.bvh").is_file() for ts in GROUPS.values() for t in ts):
        if IN_CI:
            pytest.fail(f"CI=true but the CMU BVH takes are missing at {CMU_ROOT}")
        pytest.skip(f"CMU BVH takes not found at {CMU_ROOT}")
    root = scratch / "takes"
    root.mkdir()
    for takes in GROUPS.values():
        for t in takes:
            (root / f"{t}.bvh").write_bytes((CMU_ROOT / f"{t}.bvh").read_bytes())
    spec = {"kind": "bvh", "root": str(root), "topology": "cmu31_mb", "map_to": "kinect15",
            "units": "cmu", "drop_frames": [0], "fps_out": 15,
            "sequences": [{"sequence": "take", "group": g, "label": "l", "file_A": f"{a}.bvh",
                           "file_B": f"{b}.bvh"} for g, (a, b) in GROUPS.items()]}
    spec_path(root).write_text(json.dumps(spec))
    return root


BVH = Format("bvh", build, ingest_group("mocap", "g1"), output="g1.parquet",
             other=ingest_group("mocap", "g2"),
             other_output="g2.parquet")


# ------------------------------------------------------------------ helpers
def _edit(root: Path, fn: Callable[[str], str], name: str = TAKE) -> Path:
    """Replace the text of file ``name`` (bytes decoded as they are; line ends kept)."""
    path = root / name
    path.write_bytes(fn(path.read_bytes().decode()).encode())
    return path


def _lines(text: str) -> list[str]:
    return text.splitlines(keepends=True)


def _edit_line(n: int, fn: Callable[[str], str]) -> Callable[[str], str]:
    """Apply ``fn`` to 1-based line ``n`` (its line end kept)."""

    def edit(text: str) -> str:
        lines = _lines(text)
        body = lines[n - 1].rstrip("\r\n")
        lines[n - 1] = fn(body) + lines[n - 1][len(body):]
        return "".join(lines)

    return edit


def _set_value(n: int, col: int, value: str) -> Callable[[str], str]:
    def fn(body: str) -> str:
        parts = body.split()
        parts[col] = value
        return " ".join(parts)

    return _edit_line(n, fn)


def _delete_line(n: int) -> Callable[[str], str]:
    def edit(text: str) -> str:
        lines = _lines(text)
        return "".join(lines[: n - 1] + lines[n:])

    return edit


def _insert_line(n: int, new: str) -> Callable[[str], str]:
    def edit(text: str) -> str:
        lines = _lines(text)
        return "".join([*lines[:n - 1], new + "\r\n", *lines[n - 1:]])

    return edit


def _truncate_mid_last_frame(text: str) -> str:
    lines = _lines(text)
    last = lines[-1].rstrip("\r\n")
    return "".join(lines[:-1]) + last[: len(last) // 2].rstrip()


def _zero_frames(text: str) -> str:
    lines = _lines(text)[:MOTION_LINE + 2]
    lines[MOTION_LINE] = "Frames: 0\r\n"
    return "".join(lines)


def _set_spec(root: Path, **changes) -> None:
    """Change the dataset's settings; ``seq=...`` changes g1's sequence entry."""
    spec = json.loads(spec_path(root).read_text())
    spec["sequences"][0].update(changes.pop("seq", {}))
    spec.update(changes)
    spec_path(root).write_text(json.dumps(spec))


# ------------------------------------------------------------------ the parser's cases
#: case -> (damage of 20_11.bvh, line named in the message, pattern the message must match)
PARSER_CASES: dict[str, tuple[Callable[[str], str], int | None, str]] = {
    "truncated-last-frame": (_truncate_mid_last_frame, 420,
                             r"truncated MOTION section: last frame 232 holds \d+ of 96 values"),
    "truncated-after-MOTION": (lambda t: "".join(_lines(t)[:MOTION_LINE]), MOTION_LINE,
                               r"truncated MOTION section: 'Frames: N' line expected"),
    "truncated-in-hierarchy": (lambda t: "".join(_lines(t)[:100]), 100,
                               r"expected, found the end of the file"),
    "values-per-line": (_edit_line(198, lambda b: b.rsplit(" ", 1)[0]), 198,
                        r"frame 10: 95 values, the hierarchy declares 96 channels"),
    "unknown-channel": (_edit_line(9, lambda b: b.replace("Yrotation", "Wrotation")), 9,
                        r"unknown channel 'Wrotation' in joint 'LHipJoint'"),
    "channel-count-mismatch": (_edit_line(13, lambda b: b.replace(" Xrotation", "")), 13,
                               r"CHANNELS of joint 'LeftUpLeg' says 3 channels but lists 2"),
    "repeated-channel": (_edit_line(9, lambda b: b.replace("Yrotation", "Zrotation")), 9,
                         r"channel 'Zrotation' repeats in joint 'LHipJoint'"),
    "frames-more-than-lines": (_edit_line(186, lambda b: "Frames: 240"), 186,
                               r"'Frames: 240' but the MOTION section holds 233 frame lines"),
    "frames-fewer-than-lines": (_edit_line(186, lambda b: "Frames: 200"), 186,
                                r"'Frames: 200' but the MOTION section holds 233 frame lines"),
    "frames-not-a-number": (_edit_line(186, lambda b: "Frames: many"), 186,
                            r"Frames: 'many' is not a whole number"),
    "non-numeric-value": (_set_value(200, 4, "abc"), 200,
                          r"frame 12: value 5 \(Hips\.Yrotation\) is not a number: 'abc'"),
    "nan-value": (_set_value(201, 10, "nan"), 201,
                  r"frame 13: value 11 \(LeftUpLeg\.Yrotation\) is not finite \(nan\)"),
    "inf-value": (_set_value(202, 0, "-inf"), 202,
                  r"frame 14: value 1 \(Hips\.Xposition\) is not finite \(-inf\)"),
    "missing-root": (_edit_line(2, lambda b: b.replace("ROOT", "JOINT")), 2,
                     r"missing ROOT: 'ROOT' expected, found 'JOINT'"),
    "no-joint-at-all": (lambda t: "HIERARCHY\r\nMOTION\r\nFrames: 1\r\nFrame Time: 1\r\n0\r\n",
                        2, r"missing ROOT: the HIERARCHY section holds no joint"),
    "unbalanced-missing-close": (_delete_line(30), MOTION_LINE - 1,  # one line less above
                                 r"unbalanced braces: joint 'Hips' \(line 2\) is not closed "
                                 r"before MOTION"),
    "unbalanced-extra-close": (_insert_line(34, "}"), 36,
                               r"unbalanced braces: 'JOINT' after the hierarchy of ROOT 'Hips' "
                               r"was closed"),
    "unbalanced-extra-close-at-end": (_insert_line(MOTION_LINE, "}"), MOTION_LINE,
                                      r"unbalanced braces: '\}' without a matching '\{'"),
    "unbalanced-missing-open": (_delete_line(23), 23, r"unbalanced braces: '\{' expected "
                                r"\(opening joint 'LeftToeBase'\), found 'OFFSET'"),
    "duplicate-joint": (_edit_line(43, lambda b: b.replace("RightLeg", "LeftLeg")), 43,
                        r"duplicate joint name 'LeftLeg' \(first defined on line 14\)"),
    "zero-frames": (_zero_frames, 186, r"no frames: the MOTION section holds zero frames"),
    "blank-line-in-motion": (_insert_line(250, ""), 250,
                             r"frame 62: blank line inside the MOTION data"),
    "bad-offset": (_edit_line(12, lambda b: b.replace("1.37959", "1,37959")), 12,
                   r"OFFSET of joint 'LeftUpLeg': '1,37959' is not a number"),
    "bad-frame-time": (_edit_line(187, lambda b: "Frame Time: fast"), 187,
                       r"Frame Time: 'fast' is not a number"),
    "no-motion-section": (lambda t: "".join(_lines(t)[:MOTION_LINE - 1]), MOTION_LINE - 1,
                          r"truncated file: no MOTION section"),
    "not-bvh": (lambda t: "frame,x,y,z\r\n0,1,2,3\r\n", 1,
                r"not a BVH file: 'HIERARCHY' expected, found 'frame,x,y,z'"),
    "empty-file": (lambda t: "\r\n", None, r"file is empty"),
}

def _register(cases: dict[str, tuple[Callable[[str], str], int | None, str]]) -> None:
    """One corpus case per entry: ``name -> (damage of 20_11.bvh, line, expect)``."""
    for name, (damage, line, expect) in cases.items():
        case(BVH, name, expect)(lambda root, d=damage, n=line: Where(_edit(root, d), n))


_register(PARSER_CASES)


whole_file_cases(BVH, Path(TAKE), {
    "binary-file": (b"HIERARCHY\x00\x01\x02", r"not a text file"),
    "missing-file": (None, r"cannot read file"),
})


# ------------------------------------------------------------------ the kind's cases
@case(BVH, "joint-the-map-needs", r"the hierarchy of ROOT 'Hips' lacks joints: map "
      r"cmu31_mb-to-kinect15 needs 'RightHand'")
def _(root: Path) -> Where:
    return Where(_edit(root, lambda t: t.replace("RightHand\r", "RightPalm\r"), PARTNER), 2)


@case(BVH, "partner-shorter-than-offset", r"partner file too short: offset 232 of person B "
      r"in sequence 'take' .* needs at least 233 frames, the file has 232 after drop_frames")
def _(root: Path) -> Where:
    _set_spec(root, seq={"offset_B": 232})
    return Where(root / PARTNER)


@case(BVH, "partners-at-different-rates",
      r"different frame rates \(20_11\.bvh 120 fps, 21_11\.bvh 30 fps\)")
def _(root: Path) -> Where:
    _edit(root, lambda t: t.replace("Frame Time: .0083333", "Frame Time: 0.033333"), PARTNER)
    return Where(root / TAKE)


@case(BVH, "drop-frames-beyond-the-file",
      r"drop_frames names frame 233 but the file holds 233 frames")
def _(root: Path) -> Where:
    _set_spec(root, files={PARTNER: {"drop_frames": [0, 233]}})
    return Where(root / PARTNER, 188)


@case(BVH, "segment-outside-the-recording", r"segment 200\.\.300 of sequence 'take' .* is "
      r"outside its recording")
def _(root: Path) -> Where:
    _set_spec(root, seq={"start": 200, "stop": 300})
    return Where(root / TAKE)


@case(BVH, "two-roots-in-a-per-person-file",
      r"holds 2 ROOT hierarchies; a per-person file \(file_A")
def _(root: Path) -> Where:
    def two_roots(text: str) -> str:
        head, _, motion = text.partition("MOTION")
        hierarchy = head.split("HIERARCHY", 1)[1].strip("\r\n")
        second = hierarchy.replace("ROOT ", "ROOT b:").replace("JOINT ", "JOINT b:")
        lines = motion.strip().splitlines()
        frames = [f"{ln.strip()} {ln.strip()}" for ln in lines[2:]]
        return ("HIERARCHY\r\n" + hierarchy + "\r\n" + second + "\r\nMOTION\r\n"
                + "\r\n".join([lines[0], lines[1], *frames]) + "\r\n")

    return Where(_edit(root, two_roots))


# ------------------------------------------------------------------ values the parser must not
# take as numbers, values that overflow, files that are not regular files (reliability issue 20)
INPUT_CASES: dict[str, tuple[Callable[[str], str], int | None, str]] = {
    "huge-motion-value": (_set_value(200, 0, "1e308"), 200,
                          r"frame 12: value 1 \(Hips\.Xposition = 1e\+308\) is too large in "
                          r"magnitude: the positions overflow float32 metres"),
    "huge-offset": (_edit_line(12, lambda b: b.replace("1.37959", "1e308")), 12,
                    r"OFFSET of joint 'LeftUpLeg' \(1e\+308 file units\) is too large in "
                    r"magnitude: the positions overflow float32 metres"),
    "digit-separator-in-motion": (_set_value(200, 4, "1_0"), 200,
                                  r"frame 12: value 5 \(Hips\.Yrotation\) is not a number: "
                                  r"'1_0'"),
    "digit-separator-in-offset": (_edit_line(12, lambda b: b.replace("1.37959", "1_0")), 12,
                                  r"OFFSET of joint 'LeftUpLeg': '1_0' is not a number"),
    "non-ascii-digits": (_set_value(200, 4, "\u0661\u0662"), 200,
                         r"frame 12: value 5 \(Hips\.Yrotation\) is not a number"),
    "digit-separator-in-frame-time": (_edit_line(187, lambda b: "Frame Time: 0.008_3"), 187,
                                      r"Frame Time: '0\.008_3' is not a number"),
    "frame-time-nan": (_edit_line(187, lambda b: "Frame Time: nan"), 187,
                       r"Frame Time: 'nan' is not finite"),
    "frame-count-superscript": (_edit_line(186, lambda b: "Frames: \u00b2"), 186,
                                r"Frames: '\u00b2' is not a whole number"),
}

for _name, (_time, _shown) in {"tiny": ("1e-300", "1e-300"), "zero": ("0", "0"),
                               "negative": ("-0.0083333", r"-0\.0083333"),
                               "huge": ("1e300", r"1e\+300")}.items():
    INPUT_CASES[f"frame-time-{_name}"] = (
        _edit_line(187, lambda b, t=_time: f"Frame Time: {t}"), 187,
        rf"Frame Time {_shown} s is outside 1e-05\.\.10 s \(set fps in the dataset config\)")

_register(INPUT_CASES)


def nested_chain(depth: int, newline: str = "\r\n") -> str:
    """A take whose ROOT has a chain of ``depth`` nested joints, one keyword a line, one
    frame (also used by ``tests/io/test_bvh.py``)."""
    lines = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0",
             "CHANNELS 3 Xposition Yposition Zposition"]
    for k in range(1, depth + 1):
        lines += [f"JOINT j{k}", "{", "OFFSET 0 1 0", "CHANNELS 1 Zrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * (depth + 1)
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.0083333", " ".join(["0"] * (3 + depth))]
    return newline.join(lines) + newline


@case(BVH, "joints-nested-990-deep", r"joint 'j201' is nested 201 deep below its ROOT; at "
      r"most 200 levels are read")
def _(root: Path) -> Where:
    (root / TAKE).write_text(nested_chain(990), newline="")
    return Where(root / TAKE, 5 + 200 * 4 + 1)  # the JOINT line of j201


@case(BVH, "fifo-take", r"cannot read file: not a regular file \(a FIFO \(named pipe\)\)")
def _(root: Path) -> Where:
    (root / TAKE).unlink()
    os.mkfifo(root / TAKE)  # nobody writes it: reading it would wait for ever
    return Where(root / TAKE)


@case(BVH, "symlink-to-dev-zero", r"cannot read file: not a regular file \(a character "
      r"device\)")
def _(root: Path) -> Where:
    (root / TAKE).unlink()
    (root / TAKE).symlink_to("/dev/zero")  # reading it would never end
    _set_spec(root, allow_outside_root=True)  # (else: a link outside the root, refused first)
    return Where(root / TAKE)


@case(BVH, "file-outside-the-root", r"file of sequence 'take' is outside the dataset root "
      r"\S*/takes; set allow_outside_root: true to read it$")
def _(root: Path) -> Where:
    outside = root.parent / "elsewhere" / TAKE
    outside.parent.mkdir()
    outside.write_bytes((root / TAKE).read_bytes())
    _set_spec(root, seq={"file_A": f"../elsewhere/{TAKE}"})
    return Where(root / ".." / "elsewhere" / TAKE)


@case(BVH, "symlink-pointing-outside-the-root", r"file of sequence 'take' is a link to "
      r"\S*/elsewhere/20_11\.bvh, outside the dataset root; set allow_outside_root: true")
def _(root: Path) -> Where:
    outside = root.parent / "elsewhere" / TAKE
    outside.parent.mkdir()
    (root / TAKE).rename(outside)
    (root / TAKE).symlink_to(outside)
    return Where(root / TAKE)
