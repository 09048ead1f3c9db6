"""Feature-point sampling along bones (paper Sec. 4.2.1), vectorised over all frames.

On a bone of length ``L`` (metres) we place ``n = max(1, ceil(L / step))`` points at the centres
of ``n`` equal sub-segments, i.e. at ``parent + (k + 0.5) / n * (child - parent)`` for
``k = 0 .. n-1``. No point sits on a joint, so no two bones share a point.

The points of all frames of a sequence are returned as one flat array in *CSR* layout: the points
of frame ``t`` are ``points[offsets[t]:offsets[t + 1]]``, ordered by (person, bone, k).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srbp.errors import InputError
from srbp.frames import as_positions
from srbp.topology import Topology

#: Default spacing of feature points along a bone, metres (the paper's 9 cm).
DEFAULT_STEP = 0.09


@dataclass(frozen=True)
class FeaturePoints:
    """The sampled feature points of a sequence.

    Attributes
    ----------
    points:
        ``(N, 3)`` float64, metres: all points of all frames, frame-major.
    bone:
        ``(N,)`` int32: global bone id of each point, ``person * n_bones + bone``.
    offsets:
        ``(T + 1,)`` int64: frame ``t`` owns ``points[offsets[t]:offsets[t + 1]]``.
    counts:
        ``(T, P, n_bones)`` int64: points per bone per frame (0 for a frame with NaN input).
    valid:
        ``(T,)`` bool: False where a position of the frame is not finite (no points sampled).
    """

    points: np.ndarray
    bone: np.ndarray
    offsets: np.ndarray
    counts: np.ndarray
    valid: np.ndarray

    @property
    def n_frames(self) -> int:
        return int(self.counts.shape[0])


def bone_point_counts(lengths: np.ndarray, step: float) -> np.ndarray:
    """``max(1, ceil(L / step))`` for an array of bone lengths ``L`` (metres); int64."""
    if not step > 0:
        raise InputError(f"step must be > 0 metres, not {step!r}")
    return np.maximum(1, np.ceil(lengths / step)).astype(np.int64)


def sample_points(pos: np.ndarray, topology: Topology, step: float = DEFAULT_STEP) -> FeaturePoints:
    """Sample the feature points of every frame of ``pos``.

    Parameters
    ----------
    pos:
        ``(T, P, J, 3)`` positions, metres.
    topology:
        the skeleton; its bones are sampled in bone order.
    step:
        spacing along a bone, metres.

    Frames with any non-finite position get no points (``valid[t]`` False, ``counts[t] == 0``).
    """
    pos = as_positions(pos, topology.n_joints)
    T = pos.shape[0]
    B = topology.n_bones
    valid = np.isfinite(pos).all(axis=(1, 2, 3))
    start = pos[:, :, topology.parent_index]  # (T, P, B, 3)
    vec = pos[:, :, topology.child_index] - start
    lengths = np.sqrt(np.einsum("tpbi,tpbi->tpb", vec, vec))
    with np.errstate(invalid="ignore"):
        counts = bone_point_counts(np.where(valid[:, None, None], lengths, 0.0), step)
    counts[~valid] = 0
    n_max = int(counts.max()) if counts.size else 0
    k = np.arange(n_max, dtype=np.float64)
    mask = k[None, None, None, :] < counts[..., None]  # (T, P, B, n_max)
    n_safe = np.maximum(counts, 1)[..., None].astype(np.float64)
    frac = (k + 0.5) / n_safe  # (T, P, B, n_max)
    tt, pp, bb, kk = np.nonzero(mask)  # C order == (frame, person, bone, k) order
    f = frac[tt, pp, bb, kk][:, None]
    points = start[tt, pp, bb] + f * vec[tt, pp, bb]
    bone = (pp * B + bb).astype(np.int32)
    per_frame = counts.reshape(T, -1).sum(axis=1)
    offsets = np.zeros(T + 1, dtype=np.int64)
    np.cumsum(per_frame, out=offsets[1:])
    return FeaturePoints(points=points, bone=bone, offsets=offsets, counts=counts, valid=valid)
