"""RP and Joint Distance features."""

import numpy as np
import pytest

from srbp.errors import InputError
from srbp.features import joint_distances, relative_positions

from .scenes import KINECT, random_rotation, scene, yaw


def test_rp_columns():
    values, cols = relative_positions(scene(np.random.default_rng(0)), KINECT)
    assert values.shape == (4, 84) and len(cols) == 84 == 2 * 14 * 3
    assert cols[:4] == ["A.neck-head.x", "A.neck-head.y", "A.neck-head.z", "A.neck-torso.x"]
    assert cols[-1] == "B.r_knee-r_foot.z"
    norms = np.linalg.norm(values.reshape(4, 2, 14, 3), axis=-1)
    np.testing.assert_allclose(norms, 1.0)


def test_rp_hand_computed():
    pos = np.zeros((1, 1, 15, 3))
    j = KINECT.joint_index
    pos[0, 0, j("l_hip")] = [1.0, 1.0, 1.0]
    pos[0, 0, j("r_hip")] = [1.0, 1.1, 1.4]  # lateral axis +Z (vertical part ignored)
    pos[0, 0, j("neck")] = [1.0, 1.5, 1.0]
    pos[0, 0, j("head")] = [1.0, 1.8, 1.0]  # neck-head along +Y stays +Y
    pos[0, 0, j("l_shoulder")] = [1.3, 1.5, 1.0]  # along +X -> -Z after the turn
    pos[0, 0, j("r_shoulder")] = [1.0, 1.5, 1.5]  # along +Z -> +X
    pos[0, 0, j("torso")] = [1.0, 1.5 - 0.3, 1.0 + 0.3]  # (0, -1, 1)/sqrt2 -> (1, -1, 0)/sqrt2
    values, cols = relative_positions(pos, KINECT)
    got = dict(zip(cols, values[0], strict=True))

    def vec(bone):
        return [got[f"A.{bone}.{a}"] for a in "xyz"]

    np.testing.assert_allclose(vec("neck-head"), [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(vec("neck-l_shoulder"), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(vec("neck-r_shoulder"), [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(vec("neck-torso"), np.array([1, -1, 0]) / np.sqrt(2), atol=1e-12)


def test_rp_invariant_to_own_translation_and_turn():
    rng = np.random.default_rng(3)
    pos = scene(rng, n_frames=5)
    moved = pos.copy()
    for p in range(2):
        for t in range(5):
            rot = yaw(rng.uniform(-np.pi, np.pi))
            shift = rng.normal(size=3)
            moved[t, p] = pos[t, p] @ rot.T + shift
    a, _ = relative_positions(pos, KINECT)
    b, _ = relative_positions(moved, KINECT)
    np.testing.assert_allclose(a, b, atol=1e-12)
    # ... but not to a tilt away from the vertical
    tilted = pos @ random_rotation(rng).T
    assert not np.allclose(relative_positions(tilted, KINECT)[0], a, atol=1e-3)


def test_rp_nan_propagates_per_person():
    pos = scene(np.random.default_rng(4), n_frames=2)
    pos[1, 1, 0] = np.nan  # B's head in frame 1
    values, _ = relative_positions(pos, KINECT)
    assert np.isfinite(values[0]).all() and np.isfinite(values[1, :42]).all()
    assert np.isnan(values[1, 42:45]).all()


def test_jd_columns_and_hand_values():
    pos = np.zeros((1, 2, 15, 3))
    pos[0, 0, 0] = [0.0, 0.0, 0.0]  # A.head
    pos[0, 1, 0] = [3.0, 4.0, 0.0]  # B.head
    pos[0, 0, 1] = [0.0, 0.0, 2.0]  # A.neck
    values, cols = joint_distances(pos, KINECT)
    assert values.shape == (1, 435) and len(cols) == 435
    assert cols[:2] == ["A.head~A.neck", "A.head~A.torso"]
    assert cols[14] == "A.head~B.head" and cols[-1] == "B.r_knee~B.r_foot"
    got = dict(zip(cols, values[0], strict=True))
    assert got["A.head~B.head"] == pytest.approx(5.0)
    assert got["A.head~A.neck"] == pytest.approx(2.0)
    assert got["A.neck~B.head"] == pytest.approx(np.sqrt(9 + 16 + 4))


def test_jd_invariant_to_rigid_motion():
    rng = np.random.default_rng(5)
    pos = scene(rng, n_frames=3)
    moved = pos @ random_rotation(rng).T + rng.normal(size=3)
    np.testing.assert_allclose(
        joint_distances(moved, KINECT)[0], joint_distances(pos, KINECT)[0], atol=1e-12
    )


def test_wrong_joint_count_is_rejected():
    with pytest.raises(InputError, match="joints"):
        joint_distances(np.zeros((2, 2, 14, 3)), KINECT)
