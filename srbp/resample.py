"""Resampling joint positions to another frame rate (``fps_out``), by linear interpolation over
time.

Needed to compare captures of different rates on one time base (120 fps mocap with 15 fps SBU:
DTW aligns frames, so a sequence at 8 times the rate is 8 times longer and costs 64 times more).

:func:`output_times` gives the new time base: ``t_0 + k / fps_out`` for ``k = 0, 1, ...`` up to
the last input time (both endpoints included when the span is a whole number of output frames,
to 1e-9 of a frame). :func:`resample_positions` interpolates every coordinate linearly between
the two input samples that bracket each new time; it is vectorised over frames, people and
joints (one ``searchsorted`` and one gather, no Python loop).

NaN handling (per person and joint; a joint is missing in a frame when any of its coordinates
is not finite): by default a new sample is NaN when either bracketing input sample is missing,
and equals the input exactly when it falls on an input time. With ``max_gap_s`` the nearest
present samples on either side are used instead, as long as they are at most ``max_gap_s``
apart, so an occasional dropped frame does not spread to the output; longer gaps, and times
before the first or after the last present sample, stay NaN. Nothing is extrapolated.

:func:`resample_capture` does the same for a :class:`~srbp.frames.Capture` (what a dataset
reader applies for ``datasets.<name>.fps_out``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from srbp.errors import InputError

if TYPE_CHECKING:
    from srbp.frames import Capture

#: Tolerance on the last output time, in output frames (absorbs rounding of ``span * fps``).
_END_TOLERANCE = 1e-9


def output_times(times_s: np.ndarray, fps_out: float) -> np.ndarray:
    """``(N,)`` float64 times ``t_0 + k / fps_out`` covering ``[t_0, t_end]``.

    ``N = floor((t_end - t_0) * fps_out + 1e-9) + 1``: the first output time is the first input
    time, the last is at most the last input time (equal to it when the span is a whole number of
    output frames).
    """
    t = _check_times(times_s)
    fps = _check_fps(fps_out)
    n = int(np.floor((t[-1] - t[0]) * fps + _END_TOLERANCE)) + 1
    return t[0] + np.arange(n, dtype=np.float64) / fps


def resample_positions(
    pos: np.ndarray,
    times_s: np.ndarray,
    fps_out: float,
    max_gap_s: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions at ``fps_out``, linearly interpolated over time.

    Parameters
    ----------
    pos:
        ``(T, P, J, 3)`` positions (any unit; typically metres), ``T >= 1``; NaN = missing.
    times_s:
        ``(T,)`` strictly increasing sample times, seconds.
    fps_out:
        target frame rate, frames per second (> 0); it may be above or below the input's.
    max_gap_s:
        ``None``: interpolate only between the two input samples that bracket a new time (NaN if
        either is missing). A number of seconds: bridge missing samples by interpolating between
        the nearest present samples before and after, when those are at most ``max_gap_s``
        apart.

    Returns
    -------
    positions:
        ``(N, P, J, 3)``, dtype of ``pos`` when floating (else float64), same unit.
    times:
        ``(N,)`` float64 output times, seconds (:func:`output_times`).
    """
    arr = np.asarray(pos)
    if arr.ndim != 4 or arr.shape[-1] != 3:
        raise InputError(f"positions must be (T, P, J, 3), not {arr.shape}")
    t = _check_times(times_s)
    if len(t) != arr.shape[0]:
        raise InputError(f"{len(t)} times for {arr.shape[0]} frames")
    if max_gap_s is not None and not (np.isfinite(max_gap_s) and max_gap_s >= 0):
        raise InputError(f"max_gap_s must be a number of seconds >= 0, not {max_gap_s!r}")
    new_t = output_times(t, fps_out)
    dtype = arr.dtype if np.issubdtype(arr.dtype, np.floating) else np.float64
    T, P, J, _ = arr.shape
    x = arr.reshape(T, P * J, 3).astype(np.float64, copy=False)
    N = len(new_t)
    if T == 1:
        return np.broadcast_to(x, (N, P * J, 3)).reshape(N, P, J, 3).astype(dtype), new_t
    # bracket: t[i] <= new_t < t[i + 1], with i = T - 2 for the last input time itself
    i = np.clip(np.searchsorted(t, new_t, side="right") - 1, 0, T - 2)
    present = np.isfinite(x).all(axis=2)  # (T, S), S = P * J series
    if max_gap_s is None:
        left = np.broadcast_to(i[:, None], (N, P * J))
        right = left + 1
    else:
        idx = np.arange(T)[:, None]
        prev = np.maximum.accumulate(np.where(present, idx, -1), axis=0)  # last present <= k
        nxt = np.minimum.accumulate(np.where(present, idx, T)[::-1], axis=0)[::-1]  # first >= k
        left = prev[i]  # (N, S)
        right = nxt[i + 1]
        # a new time on a present left sample needs no right neighbour
        on_left = (new_t[:, None] == t[i][:, None]) & present[i]
        left = np.where(on_left, i[:, None], left)
        right = np.where(on_left, i[:, None] + 1, right)
    lo = np.clip(left, 0, T - 1)
    hi = np.clip(right, 0, T - 1)
    s = np.arange(P * J)[None, :]
    tl, th = t[lo], t[hi]
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where(th > tl, (new_t[:, None] - tl) / (th - tl), 0.0)  # (N, S)
    a, b = x[lo, s], x[hi, s]  # (N, S, 3)
    # w == 0 takes a exactly (b may be NaN there); w == 1 takes b exactly
    out = np.where(w[..., None] == 0.0, a, a + w[..., None] * (b - a))
    out = np.where(w[..., None] == 1.0, b, out)
    need_l, need_r = w < 1.0, w > 0.0  # an exact hit on an input time needs one sample only
    ok_l = present[lo, s] & (left >= 0)
    ok_r = present[hi, s] & (right <= T - 1)
    valid = (~need_l | ok_l) & (~need_r | ok_r)
    if max_gap_s is not None:
        valid &= ~(need_l & need_r) | ((th - tl) <= max_gap_s * (1 + 1e-12))
    out[~valid] = np.nan
    return out.reshape(N, P, J, 3).astype(dtype, copy=False), new_t


def _check_times(times_s: np.ndarray) -> np.ndarray:
    t = np.asarray(times_s, dtype=np.float64)
    if t.ndim != 1 or len(t) == 0:
        raise InputError(f"times must be a non-empty 1-D array, not shape {t.shape}")
    if not np.isfinite(t).all():
        raise InputError(f"times must be finite (frame {int(np.flatnonzero(~np.isfinite(t))[0])})")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        k = int(bad[0]) + 1
        raise InputError(
            f"times must increase strictly: frame {k} at {t[k]:.6g} s follows {t[k - 1]:.6g} s"
        )
    return t


def _check_fps(fps_out: float) -> float:
    if isinstance(fps_out, bool) or not isinstance(fps_out, int | float | np.number):
        raise InputError(f"fps_out must be a number of frames per second, not {fps_out!r}")
    fps = float(fps_out)
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"fps_out must be > 0 frames per second, not {fps_out!r}")
    return fps


def resample_capture(capture: Capture, fps_out: float, max_gap_s: float | None = None) -> Capture:
    """A copy of ``capture`` at ``fps_out`` (:func:`resample_positions` over its times).

    Input times are ``(source_frames - source_frames[0]) / fps`` (float64, seconds). The result
    has ``fps = fps_out`` and frames numbered ``0 .. N-1`` at that rate (its ``time_s`` is
    ``k / fps_out``): after resampling no frame is one of the source file's, so ``source_frame``
    counts output frames. Everything else (ids, label, persons, participants, checksum,
    repairs) is kept.
    """
    times = (capture.source_frames.astype(np.float64) - float(capture.source_frames[0])) / float(
        capture.fps
    )
    pos, new_t = resample_positions(capture.positions, times, fps_out, max_gap_s)
    return replace(
        capture,
        positions=pos,
        source_frames=np.arange(len(new_t), dtype=np.int32),
        fps=_check_fps(fps_out),
        repairs=list(capture.repairs),
    )
