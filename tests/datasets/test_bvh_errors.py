"""Bad BVH input: each case is a real CMU file (20_11.bvh, CRLF with a few LF lines) with one
defect; the error is one line naming the file and the line (and the frame, in MOTION)."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest

from srbp.errors import CaptureError
from srbp.io import bvh

TAKE = "20_11.bvh"
MOTION_LINE = 185  # 'MOTION'; 'Frames: 233' is line 186, frame 0 is on line 188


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


def _truncate_mid_last_frame(text: str) -> str:
    lines = _lines(text)
    last = lines[-1].rstrip("\r\n")
    return "".join(lines[:-1]) + last[: len(last) // 2].rstrip()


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


def _zero_frames(text: str) -> str:
    lines = _lines(text)[:MOTION_LINE + 2]
    lines[MOTION_LINE] = "Frames: 0\r\n"
    return "".join(lines)


#: case -> (corruption, line named in the message, pattern the message must match)
CASES: dict[str, tuple[Callable[[str], str], int | None, str]] = {
    "truncated_last_frame": (_truncate_mid_last_frame, 420,
                             r"truncated MOTION section: last frame 232 holds \d+ of 96 values"),
    "truncated_after_MOTION": (lambda t: "".join(_lines(t)[:MOTION_LINE]), MOTION_LINE,
                               r"truncated MOTION section: 'Frames: N' line expected"),
    "truncated_in_hierarchy": (lambda t: "".join(_lines(t)[:100]), 100,
                               r"expected, found the end of the file"),
    "values_per_line": (_edit_line(198, lambda b: b.rsplit(" ", 1)[0]), 198,
                        r"frame 10: 95 values, the hierarchy declares 96 channels"),
    "unknown_channel": (_edit_line(9, lambda b: b.replace("Yrotation", "Wrotation")), 9,
                        r"unknown channel 'Wrotation' in joint 'LHipJoint'"),
    "channel_count_mismatch": (_edit_line(13, lambda b: b.replace(" Xrotation", "")), 13,
                               r"CHANNELS of joint 'LeftUpLeg' says 3 channels but lists 2"),
    "repeated_channel": (_edit_line(9, lambda b: b.replace("Yrotation", "Zrotation")), 9,
                         r"channel 'Zrotation' repeats in joint 'LHipJoint'"),
    "frames_more_than_lines": (_edit_line(186, lambda b: "Frames: 240"), 186,
                               r"'Frames: 240' but the MOTION section holds 233 frame lines"),
    "frames_fewer_than_lines": (_edit_line(186, lambda b: "Frames: 200"), 186,
                                r"'Frames: 200' but the MOTION section holds 233 frame lines"),
    "frames_not_a_number": (_edit_line(186, lambda b: "Frames: many"), 186,
                            r"Frames: 'many' is not a whole number"),
    "non_numeric_value": (_set_value(200, 4, "abc"), 200,
                          r"frame 12: value 5 \(Hips\.Yrotation\) is not a number: 'abc'"),
    "nan_value": (_set_value(201, 10, "nan"), 201,
                  r"frame 13: value 11 \(LeftUpLeg\.Yrotation\) is not finite \(nan\)"),
    "inf_value": (_set_value(202, 0, "-inf"), 202,
                  r"frame 14: value 1 \(Hips\.Xposition\) is not finite \(-inf\)"),
    "missing_root": (_edit_line(2, lambda b: b.replace("ROOT", "JOINT")), 2,
                     r"missing ROOT: 'ROOT' expected, found 'JOINT'"),
    "no_joint_at_all": (lambda t: "HIERARCHY\r\nMOTION\r\nFrames: 1\r\nFrame Time: 1\r\n0\r\n",
                        2, r"missing ROOT: the HIERARCHY section holds no joint"),
    "unbalanced_missing_close": (_delete_line(30), MOTION_LINE - 1,  # one line less above
                                 r"unbalanced braces: joint 'Hips' \(line 2\) is not closed "
                                 r"before MOTION"),
    "unbalanced_extra_close": (_insert_line(34, "}"), 36,
                               r"unbalanced braces: 'JOINT' after the hierarchy of ROOT 'Hips' "
                               r"was closed"),
    "unbalanced_extra_close_at_end": (_insert_line(MOTION_LINE, "}"), MOTION_LINE,
                                      r"unbalanced braces: '\}' without a matching '\{'"),
    "unbalanced_missing_open": (_delete_line(23), 23, r"unbalanced braces: '\{' expected "
                                r"\(opening joint 'LeftToeBase'\), found 'OFFSET'"),
    "duplicate_joint": (_edit_line(43, lambda b: b.replace("RightLeg", "LeftLeg")), 43,
                        r"duplicate joint name 'LeftLeg' \(first defined on line 14\)"),
    "zero_frames": (_zero_frames, 186, r"no frames: the MOTION section holds zero frames"),
    "blank_line_in_motion": (_insert_line(250, ""), 250,
                             r"frame 62: blank line inside the MOTION data"),
    "bad_offset": (_edit_line(12, lambda b: b.replace("1.37959", "1,37959")), 12,
                   r"OFFSET of joint 'LeftUpLeg': '1,37959' is not a number"),
    "bad_frame_time": (_edit_line(187, lambda b: "Frame Time: fast"), 187,
                       r"Frame Time: 'fast' is not a number"),
    "no_motion_section": (lambda t: "".join(_lines(t)[:MOTION_LINE - 1]), MOTION_LINE - 1,
                          r"truncated file: no MOTION section"),
    "not_bvh": (lambda t: "frame,x,y,z\r\n0,1,2,3\r\n", 1,
                r"not a BVH file: 'HIERARCHY' expected, found 'frame,x,y,z'"),
    "empty_file": (lambda t: "\r\n", None, r"file is empty"),
}


@pytest.fixture(scope="module")
def real_text(cmu_root: Path) -> str:
    return (cmu_root / TAKE).read_bytes().decode()


def test_real_take_is_valid(real_text: str) -> None:
    """The uncorrupted file parses: each case below is exactly one defect."""
    assert bvh.parse_text(real_text).n_frames == 233
    assert real_text.splitlines()[MOTION_LINE - 1] == "MOTION"


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_bvh(case: str, real_text: str, tmp_path: Path) -> None:
    corrupt, line, pattern = CASES[case]
    path = tmp_path / f"{case}.bvh"
    path.write_bytes(corrupt(real_text).encode())
    with pytest.raises(CaptureError) as info:
        bvh.parse(path)
    msg = str(info.value)
    assert "\n" not in msg
    where = f"{path}:{line}: " if line is not None else f"{path}: "
    assert msg.startswith(where), msg
    assert re.search(pattern, msg), msg


def test_binary_file(tmp_path: Path) -> None:
    path = tmp_path / "binary.bvh"
    path.write_bytes(b"HIERARCHY\x00\x01\x02")
    with pytest.raises(CaptureError, match=r"binary\.bvh: not a text file"):
        bvh.parse(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(CaptureError, match=r"nothere\.bvh: cannot read file"):
        bvh.parse(tmp_path / "nothere.bvh")
