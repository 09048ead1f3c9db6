"""Resampling joint positions to fps_out: exact on linear motion, frame counts, endpoints, NaN,
and agreement with numpy.interp / scipy's interp1d per coordinate."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import interp1d

from srbp.resample import output_times, resample_positions


def _linear_motion(times: np.ndarray, n_persons: int = 2, n_joints: int = 15) -> np.ndarray:
    rng = np.random.default_rng(0)
    start = rng.normal(size=(n_persons, n_joints, 3))
    velocity = rng.normal(size=(n_persons, n_joints, 3))
    return start[None] + times[:, None, None, None] * velocity[None], start, velocity


@pytest.mark.parametrize("fps_out", [15.0, 30, 45.5, 240.0])
def test_exact_on_linear_motion(fps_out: float) -> None:
    times = np.arange(303) / 120.0
    pos, start, velocity = _linear_motion(times)
    out, new_t = resample_positions(pos, times, fps_out)
    expected = start[None] + new_t[:, None, None, None] * velocity[None]
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)
    assert out.shape[1:] == pos.shape[1:] and out.dtype == np.float64


def test_frame_count_and_endpoints() -> None:
    times = np.arange(303) / 120.0  # 302 intervals = 2.5166 s
    new_t = output_times(times, 15)
    assert len(new_t) == int(np.floor(302 / 120 * 15)) + 1 == 38
    assert new_t[0] == 0.0 and new_t[-1] <= times[-1]
    np.testing.assert_allclose(np.diff(new_t), 1 / 15, rtol=0, atol=1e-12)
    # a whole number of output frames: both endpoints are kept, despite 0.1 * 3 != 0.3
    t = np.array([0.0, 0.1, 0.2, 0.30000000000000004])
    assert len(output_times(t, 10)) == 4
    assert len(output_times(np.arange(241) / 120.0, 30)) == 61
    # an offset start is kept
    shifted = output_times(times + 5.0, 30)
    assert shifted[0] == 5.0 and len(shifted) == len(output_times(times, 30))
    # the values at the endpoints are the input's exactly (float32 kept)
    pos, _, _ = _linear_motion(np.arange(241) / 120.0)
    pos = pos.astype(np.float32)
    out, _ = resample_positions(pos, np.arange(241) / 120.0, 30)
    assert out.dtype == np.float32 and len(out) == 61
    np.testing.assert_array_equal(out[0], pos[0])
    np.testing.assert_array_equal(out[-1], pos[-1])
    np.testing.assert_array_equal(out[::1][1], pos[4])  # 1/30 s = frame 4 at 120 fps


def test_same_rate_is_identity_and_irregular_times_match_interp1d() -> None:
    times = np.arange(50) / 15.0
    rng = np.random.default_rng(1)
    pos = rng.normal(size=(50, 3, 15, 3))
    out, new_t = resample_positions(pos, times, 15)
    np.testing.assert_allclose(new_t, times, atol=1e-12)
    np.testing.assert_allclose(out, pos, atol=1e-12)
    # irregular input times (a time column with jitter), against scipy
    irregular = np.cumsum(rng.uniform(0.02, 0.05, size=60))
    pos = rng.normal(size=(60, 2, 4, 3))
    out, new_t = resample_positions(pos, irregular, 24)
    ref = interp1d(irregular, pos, axis=0, kind="linear")(new_t)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12)


def test_nan_stays_local() -> None:
    """A missing joint spoils only the output samples bracketed by it (default), or none when
    ``max_gap_s`` bridges it; other joints and people are untouched."""
    times = np.arange(13) / 120.0
    pos, start, velocity = _linear_motion(times, n_persons=3)
    pos[5, 1, 7, 0] = np.nan  # person B, joint 7, one coordinate
    out, new_t = resample_positions(pos, times, 40)  # new frames on input frames 0, 3, 6, 9, 12
    exact = start[None] + new_t[:, None, None, None] * velocity[None]
    np.testing.assert_allclose(out, exact, atol=1e-12)  # exact hits never read frame 5
    out, new_t = resample_positions(pos, times, 48)  # 0, 2.5, 5, 7.5, 10, 12.5 input frames
    nan = np.isnan(out).any(axis=-1)
    assert np.argwhere(nan).tolist() == [[2, 1, 7]]  # t = 5/120 falls on the missing sample
    out, new_t = resample_positions(pos, times, 48, max_gap_s=2.5 / 120)
    assert not np.isnan(out).any()
    np.testing.assert_allclose(out, start[None] + new_t[:, None, None, None] * velocity[None],
                               atol=1e-12)
    pos[3:9, 0, 0] = np.nan  # a gap of 7 frame intervals: not bridged with a 2.5-frame limit
    out, _ = resample_positions(pos, times, 48, max_gap_s=2.5 / 120)
    assert np.argwhere(np.isnan(out).any(axis=-1)).tolist() == [[1, 0, 0], [2, 0, 0], [3, 0, 0]]


def test_nan_at_the_ends_is_not_extrapolated() -> None:
    times = np.arange(9) / 8.0
    pos = np.zeros((9, 1, 1, 3))
    pos[:, 0, 0, 0] = times
    pos[0] = pos[8] = np.nan
    out, new_t = resample_positions(pos, times, 4, max_gap_s=1.0)
    assert np.isnan(out[0]).all() and np.isnan(out[-1]).all()
    np.testing.assert_allclose(out[1:-1, 0, 0, 0], new_t[1:-1])


def test_single_frame_and_bad_input() -> None:
    one = np.ones((1, 2, 3, 3))
    out, t = resample_positions(one, [0.0], 30)
    assert out.shape == (1, 2, 3, 3) and t.tolist() == [0.0]
    with pytest.raises(ValueError, match="increase strictly: frame 2"):
        resample_positions(np.zeros((3, 1, 1, 3)), [0.0, 0.1, 0.1], 30)
    with pytest.raises(ValueError, match="fps_out must be > 0"):
        resample_positions(np.zeros((3, 1, 1, 3)), [0.0, 0.1, 0.2], 0)
    with pytest.raises(ValueError, match="3 times for 2 frames"):
        resample_positions(np.zeros((2, 1, 1, 3)), [0.0, 0.1, 0.2], 30)
    with pytest.raises(ValueError, match=r"\(T, P, J, 3\)"):
        resample_positions(np.zeros((2, 1, 3)), [0.0, 0.1], 30)


def test_resample_capture() -> None:
    from srbp.frames import Capture
    from srbp.resample import resample_capture

    times = np.arange(241) / 120.0
    pos, start, velocity = _linear_motion(times)
    cap = Capture("d/g/x/1", "d", "g", "x", pos, np.arange(10, 251), fps=120.0,
                  persons=("P1", "P2"), participants=("s18", "s19"), repairs=["note"])
    out = resample_capture(cap, 15)
    assert out.n_frames == 31 and out.fps == 15.0 and out.persons == ("P1", "P2")
    assert out.source_frames.tolist() == list(range(31)) and out.participants == ("s18", "s19")
    np.testing.assert_allclose(out.time_s, np.arange(31) / 15, atol=1e-6)
    expected = start[None] + (np.arange(31) / 15)[:, None, None, None] * velocity[None]
    np.testing.assert_allclose(out.positions, expected, atol=1e-5)  # float32 storage
    assert cap.n_frames == 241 and out.repairs == ["note"] and out.repairs is not cap.repairs
