"""Hand-made multi-person scenes (kinect15, metres, +Y up) for the feature tests."""

from __future__ import annotations

import numpy as np

from srbp.frames import Capture
from srbp.topology import Topology, from_dict, load

KINECT = load("kinect15")

#: A standing kinect15 person, metres, +Y up; l_hip -> r_hip points along -X.
TEMPLATE = np.array(
    [
        [0.00, 1.65, 0.00],  # head
        [0.00, 1.45, 0.00],  # neck
        [0.00, 1.15, 0.02],  # torso
        [0.18, 1.42, 0.00],  # l_shoulder
        [0.25, 1.15, 0.06],  # l_elbow
        [0.30, 0.90, 0.12],  # l_hand
        [-0.18, 1.42, 0.00],  # r_shoulder
        [-0.25, 1.15, 0.06],  # r_elbow
        [-0.30, 0.90, 0.12],  # r_hand
        [0.10, 0.95, 0.00],  # l_hip
        [0.12, 0.50, 0.03],  # l_knee
        [0.12, 0.05, 0.00],  # l_foot
        [-0.10, 0.95, 0.00],  # r_hip
        [-0.12, 0.50, 0.03],  # r_knee
        [-0.12, 0.05, 0.00],  # r_foot
    ]
)


def yaw(theta: float) -> np.ndarray:
    """Rotation by ``theta`` radians about +Y."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random proper 3D rotation."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def scene(rng: np.random.Generator, n_frames: int = 4, n_persons: int = 2) -> np.ndarray:
    """``(T, P, 15, 3)`` float64: people facing each other ~0.7 m apart, jittered per frame."""
    out = np.empty((n_frames, n_persons, 15, 3))
    for p in range(n_persons):
        angle = 2 * np.pi * p / n_persons
        centre = 0.35 * n_persons / 2 * np.array([np.sin(angle), 0.0, np.cos(angle)])
        rot = yaw(angle + np.pi / 2 + rng.uniform(-0.3, 0.3))
        for t in range(n_frames):
            body = TEMPLATE + rng.normal(scale=0.03, size=TEMPLATE.shape)
            out[t, p] = body @ rot.T + centre + np.array([0.0, 0.0, 2.5])
    return out


def captures(rng: np.random.Generator, lengths: list[int], n_persons: int = 2) -> list[Capture]:
    """Synthetic captures of one group with the given frame counts."""
    return [
        Capture(
            sequence_id=f"synthetic/g01/{k % 3 + 1:02d}/{k:03d}",
            dataset="synthetic",
            group="g01",
            label=f"class{k % 3 + 1}",
            positions=scene(rng, n, n_persons).astype(np.float32),
            source_frames=np.arange(n, dtype=np.int32),
            fps=15.0,
        )
        for k, n in enumerate(lengths)
    ]


def chain_topology() -> Topology:
    """Four joints in a chain (3 bones), limbs ``top = [a-b]`` and ``rest = [b-c, c-d]``."""
    return from_dict(
        {
            "name": "chain4",
            "joints": ["a", "b", "c", "d"],
            "bones": [["a", "b"], ["b", "c"], ["c", "d"]],
            "limbs": {"top": ["a-b"], "rest": ["b-c", "c-d"]},
            "root": ["a"],
            "facing": ["a", "d"],
            "vertical": "+Y",
        }
    )


def chain_through_midpoints(start: np.ndarray, midpoints: np.ndarray) -> np.ndarray:
    """Joints of a chain whose bones have the given midpoints: ``(len(midpoints) + 1, 3)``."""
    joints = [np.asarray(start, dtype=np.float64)]
    for m in midpoints:
        joints.append(2 * m - joints[-1])
    return np.array(joints)
