"""Dataset skeleton settings (topology, map_to, fps_out): validation and what they do to a
capture."""

from __future__ import annotations

import numpy as np
import pytest

from srbp.datasets.skeleton import SkeletonSettings
from srbp.errors import ConfigError
from srbp.frames import Capture
from srbp.topology import load


def _capture(n_joints: int, T: int = 121, fps: float = 120.0) -> Capture:
    rng = np.random.default_rng(0)
    start = rng.normal(size=(1, 2, n_joints, 3))
    vel = rng.normal(size=(1, 2, n_joints, 3))
    t = (np.arange(T) / fps)[:, None, None, None]
    return Capture("cmu/g/walk/1", "cmu", "g", "walk", start + t * vel, np.arange(T), fps)


def test_defaults_keep_the_capture() -> None:
    opts = SkeletonSettings.from_options("sbu", {"root": "/x"})
    assert opts.topology.name == "kinect15" and opts.map is None and opts.fps_out is None
    cap = _capture(15)
    assert opts.apply(cap) is cap and opts.output_topology.name == "kinect15"
    assert SkeletonSettings.from_options("d", {"map_to": "kinect15"}).map is None  # identity


def test_map_then_resample() -> None:
    opts = SkeletonSettings.from_options("cmu", {"topology": "cmu31_mb", "map_to": "kinect15",
                                                "fps_out": 15})
    assert opts.output_topology.name == "kinect15" and opts.fps_out == 15.0
    assert len(opts.required_joints) == 18 and "LThumb" not in opts.required_joints
    cap = _capture(31)
    out = opts.apply(cap)
    assert out.positions.shape == (16, 2, 15, 3) and out.fps == 15.0
    expected = opts.map.apply(cap.positions[::8])  # linear motion: resampling is exact
    np.testing.assert_allclose(out.positions, expected, atol=1e-5)
    assert cap.positions.shape == (121, 2, 31, 3)  # input unchanged
    assert opts.to_dict()["map"]["target"] == "kinect15"


def test_joint_axis_by_name() -> None:
    topo = load("kinect15")
    names = [*reversed(topo.joints), "extra"]
    cap = _capture(16)
    plain = SkeletonSettings.from_options("d", {})
    out = plain.apply(cap, joints=names)
    np.testing.assert_array_equal(out.positions, cap.positions[:, :, [14 - k for k in range(15)]])
    with pytest.raises(ConfigError, match=r"^f\.csv: lacks joint\(s\) 'head' that topology "
                                          r"kinect15 of dataset 'd' needs$"):
        plain.check_joints([j for j in topo.joints if j != "head"], "f.csv")
    mapped = SkeletonSettings.from_options("cmu", {"topology": "cmu31_amc", "map_to": "kinect15"})
    with pytest.raises(ConfigError, match=r"^18_01\.bvh: lacks joint\(s\) 'lfemur' that map "
                                          r"cmu31_amc-to-kinect15"):
        mapped.check_joints([j for j in mapped.topology.joints if j != "lfemur"], "18_01.bvh")


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"topology": "nope"}, r"dataset 'x': topology: nope: neither a built-in topology"),
        ({"map_to": "kinect25"}, r"dataset 'x': map_to: no map from topology kinect15 "
                                 r"to kinect25"),
        ({"fps_out": 0}, r"dataset 'x': fps_out must be a number of frames per second > 0"),
        ({"fps_out": "15"}, r"fps_out must be a number"),
        ({"fps_out": True}, r"fps_out must be a number"),
        ({"fps_out": 15, "max_gap_s": -1}, r"dataset 'x': max_gap_s must be a number of "
                                           r"seconds >= 0, not -1"),
        ({"fps_out": 15, "max_gap_s": "0.1"}, r"max_gap_s must be a number of seconds"),
        ({"max_gap_s": 0.1}, r"dataset 'x': max_gap_s applies to resampling; set fps_out"),
    ],
)
def test_bad_options(options: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        SkeletonSettings.from_options("x", options)
