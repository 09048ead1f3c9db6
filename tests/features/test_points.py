"""Feature-point sampling."""

import numpy as np

from srbp.features.points import bone_point_counts, sample_points

from .scenes import KINECT, scene


def test_counts_follow_ceil_rule():
    lengths = np.array([0.0, 0.05, 0.09, 0.0901, 0.2, 0.45])
    assert bone_point_counts(lengths, 0.09).tolist() == [1, 1, 1, 2, 3, 5]


def test_points_are_subsegment_centres():
    pos = np.zeros((1, 1, 15, 3))
    pos[0, 0, KINECT.joint_index("head"), 1] = 0.25  # neck-head: 0.25 m along +Y -> 3 points
    fp = sample_points(pos, KINECT, 0.09)
    b = KINECT.bone_names.index("neck-head")
    mine = fp.points[fp.bone == b]
    np.testing.assert_allclose(mine[:, 1], [0.25 / 6, 0.25 / 2, 0.25 * 5 / 6])
    assert fp.counts[0, 0, b] == 3
    # zero-length bones still get one point each
    assert (fp.counts[0, 0] >= 1).all() and fp.offsets[-1] == fp.counts.sum()


def test_frames_are_contiguous_and_ordered():
    pos = scene(np.random.default_rng(1), n_frames=3)
    fp = sample_points(pos, KINECT, 0.09)
    for t in range(3):
        bones = fp.bone[fp.offsets[t] : fp.offsets[t + 1]]
        assert (np.diff(bones) >= 0).all()
        assert len(bones) == fp.counts[t].sum()
    # no two bones share a point: all points of a frame are distinct
    pts = fp.points[fp.offsets[0] : fp.offsets[1]]
    assert len(np.unique(pts, axis=0)) == len(pts)


def test_nan_frame_has_no_points():
    pos = scene(np.random.default_rng(2), n_frames=3)
    pos[1, 0, 4, 2] = np.nan
    fp = sample_points(pos, KINECT)
    assert fp.valid.tolist() == [True, False, True]
    assert fp.offsets[2] == fp.offsets[1] and fp.counts[1].sum() == 0
    assert np.isfinite(fp.points).all()
