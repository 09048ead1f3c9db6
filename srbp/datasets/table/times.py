"""A table's time column: its rows put on the frame grid of the dataset's frame rate.

A time column holds each row's time in seconds (``time_values: absolute``, the default) or the
step since the previous row (``time_values: steps``, wide tables: the times are the running
sum; the first row's step is not used). Absolute times of a wide table must increase, and
steps must be positive: a time that does not is an error naming its line.

The frame rate is the dataset's ``fps`` (or the manifest row's). Without one it is told from
the times: 1 / the median step when every time lies on that grid (within :data:`SNAP` of a
frame), else 1 / the mean step of the steps that are not gaps (jittery times: the median of
jittered steps is biased, the mean is not); either snapped to a whole number within 0.1 %
(times are often written with few decimals).

The frames are then on the grid ``t_0 + k / fps``, ``k = 0, 1, ...``:

* times on the grid (every one within :data:`SNAP` of a frame period of a grid time, no two
  at the same one: a regular recording, times written with few decimals, frames missing or
  not) give the rows as read, numbered ``round((t - t_0) * fps)``;
* other (jittery) times are resampled: each grid time up to the last row's is interpolated
  linearly between the two rows that bracket it, on their real times (a row exactly at it is
  taken as read), and a note is kept with the sequence's repairs. Where the two rows are more
  than :data:`GAP_FRAMES` frame periods apart (a gap: frames are missing there) the grid
  times between them get no frame: the frame numbers skip them, as a frame column's missing
  frames do (the later stages see NaN frames there, or bridge them as ``max_gap_s`` says).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from srbp.datasets.table.readers import RawTable

#: a row's time within this fraction of a frame period of a grid time is that frame
SNAP = 0.05
#: two rows more than this many frame periods apart leave a gap: no frame between them
GAP_FRAMES = 1.5
#: a row this close to a grid time (in frame periods: float rounding) is at it
_AT = 1e-9


def column_times(raw: RawTable, k: int, steps: bool) -> np.ndarray:
    """``(T,)`` float64 seconds of column ``k``: absolute times, which must increase, or the
    running sum of ``steps``, which must be > 0 (an error names the row's line)."""
    values = raw.floats(k, "time step" if steps else "time")
    if steps:
        bad = np.flatnonzero(values[1:] <= 0)
        if bad.size:
            r = int(bad[0]) + 1
            raise raw.error(r, f"time step {values[r]:g} s is not positive (time_values: "
                            "steps)")
        return np.concatenate([[0.0], np.cumsum(values[1:])])
    bad = np.flatnonzero(np.diff(values) <= 0)
    if bad.size:
        r = int(bad[0]) + 1
        raise raw.error(r, f"time {values[r]} s does not increase (previous "
                        f"{values[r - 1]} s)")
    return values


def _snapped(fps: float) -> float:
    """``fps`` rounded to a whole number when within 0.1 % of it."""
    return float(round(fps)) if abs(fps - round(fps)) < 1e-3 * fps else fps


def frame_rate(raw: RawTable, times: np.ndarray) -> float:
    """The frame rate told from increasing ``times`` (see the module docstring)."""
    if times.size < 2:
        raise raw.error(None, "one frame only: the frame rate cannot be told from the "
                        "time column; set fps")
    dt = np.diff(times)
    median = float(np.median(dt))
    fps = _snapped(1.0 / median)
    at = (times - times[0]) * fps
    if np.all(np.abs(at - np.round(at)) <= SNAP):
        return fps
    steps = dt[dt <= GAP_FRAMES * median]
    return _snapped(steps.size / float(steps.sum()))


@dataclass
class FrameGrid:
    """Rows -> frames: frame ``n`` of the output is ``numbers[n]`` (int64 frame numbers,
    gaps skipped), its values ``row[left] + weight * (row[right] - row[left])``."""

    numbers: np.ndarray
    fps: float
    left: np.ndarray
    right: np.ndarray
    weight: np.ndarray
    #: every output frame is one row as read, and every row is one frame
    exact: bool
    repairs: list[str] = field(default_factory=list)

    def apply(self, values: np.ndarray) -> np.ndarray:
        """``values`` ``(T, ...)`` per row -> ``(N, ...)`` per frame (float64)."""
        a, b = values[self.left], values[self.right]
        w = self.weight.reshape((-1,) + (1,) * (values.ndim - 1))
        return np.where(w == 0.0, a, a + w * (b - a))


def frame_grid(times: np.ndarray, fps: float) -> FrameGrid:
    """The frames at ``fps`` of rows at increasing ``times`` (seconds); see the module
    docstring."""
    at = (times - times[0]) * fps  # row times in frame periods
    rows = np.arange(at.size)
    numbers = np.round(at).astype(np.int64)
    if np.all(np.abs(at - numbers) <= SNAP) and np.all(np.diff(numbers) > 0):  # on the grid
        return FrameGrid(numbers, fps, rows, rows, np.zeros(at.size), exact=True)
    grid = np.arange(int(np.floor(at[-1] + _AT)) + 1, dtype=np.float64)
    # the first row at or after each grid time (to rounding: 1e-9 of a frame is at it)
    hi = np.clip(np.searchsorted(at, grid - _AT), 0, at.size - 1)
    lo = np.where(np.abs(at[hi] - grid) <= _AT, hi, np.maximum(hi - 1, 0))
    span = at[hi] - at[lo]
    keep = (lo == hi) | (span <= GAP_FRAMES)
    with np.errstate(divide="ignore", invalid="ignore"):
        weight = np.where(lo == hi, 0.0, (grid - at[lo]) / span)
    numbers = np.flatnonzero(keep).astype(np.int64)
    out = FrameGrid(numbers, fps, lo[keep], hi[keep], weight[keep], exact=False)
    out.repairs.append(f"irregular times: {at.size} rows resampled to {numbers.size} frames "
                       f"at {fps:g} fps (linear interpolation on the recorded times)")
    for k in np.flatnonzero(np.diff(numbers) > 1)[:20]:
        a, b = int(numbers[k]), int(numbers[k + 1])
        out.repairs.append(f"no frame between frames {a} and {b} (a gap of "
                           f"{(b - a) / fps:.3g} s in the times): {b - a - 1} missing")
    return out
