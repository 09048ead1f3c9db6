"""NTU RGB+D ``.skeleton`` files generated from real SBU sequences, for the ``ntu`` kind's tests.

No NTU file can be had here, so the tests write files in the documented format
(:mod:`srbp.datasets.ntu`) from SBU captures: each SBU person's 15 joints are put on the
Kinect v2 joints the map ``kinect25-to-kinect15`` reads them from, and the 10 other Kinect v2
joints are placed from them (the spine base between the hips, the wrists on the forearms, ...).
Read back with ``map_to: kinect15``, a generated file gives the SBU frames it was made from.
Coordinates are written with 9 significant digits, which round-trips float32 exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from srbp.topology import load as load_topology

K25 = load_topology("kinect25").joints
K15 = load_topology("kinect15").joints
#: Kinect v2 joint -> the SBU joint it carries (the inverse of the built-in map)
CARRIES = {"Head": "head", "SpineShoulder": "neck", "SpineMid": "torso",
           "ShoulderLeft": "l_shoulder", "ElbowLeft": "l_elbow", "HandLeft": "l_hand",
           "ShoulderRight": "r_shoulder", "ElbowRight": "r_elbow", "HandRight": "r_hand",
           "HipLeft": "l_hip", "KneeLeft": "l_knee", "AnkleLeft": "l_foot",
           "HipRight": "r_hip", "KneeRight": "r_knee", "AnkleRight": "r_foot"}


def to_kinect25(pos15: np.ndarray) -> np.ndarray:
    """``(T, P, 15, 3)`` kinect15 positions -> ``(T, P, 25, 3)`` Kinect v2 positions, each a
    float32 value (so that the file's 9 significant digits give it back exactly)."""
    j = {name: pos15[:, :, K15.index(name)].astype(np.float64) for name in K15}
    out = np.zeros((*pos15.shape[:2], len(K25), 3))
    for k, name in enumerate(K25):
        if name in CARRIES:
            out[:, :, k] = pos15[:, :, K15.index(CARRIES[name])]
    derived = {
        "SpineBase": (j["l_hip"] + j["r_hip"]) / 2,
        "Neck": j["neck"] + 0.4 * (j["head"] - j["neck"]),
        "WristLeft": j["l_elbow"] + 0.9 * (j["l_hand"] - j["l_elbow"]),
        "WristRight": j["r_elbow"] + 0.9 * (j["r_hand"] - j["r_elbow"]),
        "HandTipLeft": j["l_hand"] + 0.3 * (j["l_hand"] - j["l_elbow"]),
        "HandTipRight": j["r_hand"] + 0.3 * (j["r_hand"] - j["r_elbow"]),
        "ThumbLeft": j["l_hand"] + np.array([0.0, 0.03, 0.02]),
        "ThumbRight": j["r_hand"] + np.array([0.0, 0.03, 0.02]),
        "FootLeft": j["l_foot"] + np.array([0.0, -0.05, 0.12]),
        "FootRight": j["r_foot"] + np.array([0.0, -0.05, 0.12]),
    }
    for name, value in derived.items():
        out[:, :, K25.index(name)] = value
    return out.astype(np.float32).astype(np.float64)  # float32 values: 9 digits are exact


def body_lines(body_id: int, joints: np.ndarray) -> list[str]:
    """The 27 lines of one body: the info line, the joint count, one line per joint."""
    lines = [f"{body_id} 0 1 1 1 1 0 0.0123 -0.0456 2", "25"]
    for k, (x, y, z) in enumerate(joints):
        lines.append(f"{x:.9g} {y:.9g} {z:.9g} {250 + k}.5 {200 + k}.25 {960 + k}.5 "
                     f"{540 + k}.75 0.9 0.1 0.2 0.3 2")
    return lines


def skeleton_text(frames: Sequence[Sequence[tuple[int, np.ndarray]]]) -> str:
    """A ``.skeleton`` file: per frame, the (body id, ``(25, 3)`` joints) of its bodies."""
    lines = [str(len(frames))]
    for bodies in frames:
        lines.append(str(len(bodies)))
        for body_id, joints in bodies:
            lines.extend(body_lines(body_id, joints))
    return "\r\n".join(lines) + "\r\n"  # the release's files end lines with CRLF


def two_person_frames(pos25: np.ndarray, ids: tuple[int, int] = (72057594037931101,
                                                                 72057594037931102)
                      ) -> list[list[tuple[int, np.ndarray]]]:
    """Frames of a two-person take (person A listed first) from ``(T, 2, 25, 3)``."""
    return [[(ids[0], pos25[t, 0]), (ids[1], pos25[t, 1])] for t in range(len(pos25))]


def write(path: Path, frames: Sequence[Sequence[tuple[int, np.ndarray]]]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(skeleton_text(frames).encode("ascii"))
    return path


def table_body(n: int) -> np.ndarray:
    """A static wide, flat 'body' (a table seen as a skeleton): ``(n, 25, 3)``."""
    rng = np.random.default_rng(7)
    flat = np.stack([rng.uniform(-0.8, 0.8, 25), rng.uniform(0.70, 0.78, 25),
                     rng.uniform(2.9, 3.1, 25)], axis=1)
    return np.repeat(flat[None], n, axis=0)
