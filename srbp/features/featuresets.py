"""Feature-set specs from config dicts, their parameter digests and code versions.

A feature set is a config entry such as ``{"kind": "srbp", "level": "limb", "pairs": "inter",
"step": 0.09}``, ``{"kind": "rp"}`` or ``{"kind": "jd"}``. Any kind takes ``velocity: true``:
the per-frame rate of change of those values instead of the values (central differences over
the frame number, one-sided at the ends: :func:`velocity`), in the kind's unit per frame.
:func:`params_digest` hashes the kind, its (defaulted) parameters and the kind's
:data:`CODE_VERSION`: bump a kind's constant whenever a change to its code changes its values,
so every cached output is recomputed.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from srbp.errors import ConfigError
from srbp.features.jd import joint_distances
from srbp.features.points import DEFAULT_STEP
from srbp.features.relations import LEVELS, PAIRS, srbp
from srbp.features.rp import relative_positions
from srbp.topology import Topology

#: Per-kind code version; part of every digest. Bump on any change of a kind's values.
CODE_VERSION: dict[str, str] = {"rp": "1", "jd": "1", "srbp": "1"}

#: Unit of each kind's feature columns (stored as Parquet field descriptions).
UNITS: dict[str, str] = {
    "rp": "unitless direction cosine of the bone's unit vector (root-normalised frame)",
    "jd": "joint-to-joint Euclidean distance, metres",
    "srbp": "1/m per point: sum of inverse mesh-edge lengths over the parts' feature-point count",
}

_PARAM_KEYS: dict[str, tuple[str, ...]] = {"rp": (), "jd": (), "srbp": ("level", "pairs", "step")}


@dataclass(frozen=True)
class FeatureSpec:
    """A validated feature-set definition (parameters irrelevant to ``kind`` are ignored)."""

    kind: str
    level: str = "limb"
    pairs: str = "inter"
    step: float = DEFAULT_STEP
    velocity: bool = False

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FeatureSpec:
        """Validate a config dict; raises :class:`~srbp.errors.ConfigError` naming the problem."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"a feature set must be a mapping, not {data!r}")
        kind = data.get("kind")
        if kind not in CODE_VERSION:
            raise ConfigError(f"feature kind must be one of {sorted(CODE_VERSION)}, not {kind!r}")
        unknown = set(data) - {"kind", "velocity", *_PARAM_KEYS[kind]}
        if unknown:
            raise ConfigError(f"feature kind {kind!r} takes no {', '.join(sorted(unknown))}")
        level = data.get("level", "limb")
        pairs = data.get("pairs", "inter")
        step = data.get("step", DEFAULT_STEP)
        if level not in LEVELS:
            raise ConfigError(f"level must be one of {LEVELS}, not {level!r}")
        if pairs not in PAIRS:
            raise ConfigError(f"pairs must be one of {PAIRS}, not {pairs!r}")
        if isinstance(step, bool) or not isinstance(step, int | float) or not step > 0:
            raise ConfigError(f"step must be a positive number of metres, not {step!r}")
        vel = data.get("velocity", False)
        if not isinstance(vel, bool):
            raise ConfigError(f"velocity must be true or false, not {vel!r}")
        return cls(kind=kind, level=level, pairs=pairs, step=float(step), velocity=vel)

    @property
    def params(self) -> dict[str, Any]:
        """The parameters that matter for this kind (``{}`` for rp and jd), plus
        ``velocity: True`` when set (absent otherwise, so digests of plain sets never change)."""
        out: dict[str, Any] = {k: getattr(self, k) for k in _PARAM_KEYS[self.kind]}
        if self.velocity:
            out["velocity"] = True
        return out

    @property
    def unit(self) -> str:
        """Unit and meaning of the feature columns."""
        return UNITS[self.kind] + (", per frame (rate of change)" if self.velocity else "")

    @property
    def code_version(self) -> str:
        return CODE_VERSION[self.kind]

    def to_dict(self) -> dict[str, Any]:
        """The normalised config dict (round-trips through :meth:`from_dict`)."""
        return {"kind": self.kind, **self.params}


def as_spec(spec: FeatureSpec | Mapping[str, Any]) -> FeatureSpec:
    """``spec`` itself, or a :class:`FeatureSpec` from a config dict."""
    return spec if isinstance(spec, FeatureSpec) else FeatureSpec.from_dict(spec)


def params_digest(spec: FeatureSpec | Mapping[str, Any]) -> str:
    """Stable 16-hex-digit hash of the kind, its parameters and its code version."""
    s = as_spec(spec)
    blob = json.dumps(
        {"kind": s.kind, "params": s.params, "code_version": s.code_version},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def compute(
    spec: FeatureSpec, pos: np.ndarray, topology: Topology, persons: Sequence[str] | None = None
) -> tuple[np.ndarray, list[str], list[int]]:
    """Features of one sequence: ``(values (T, K) float64, columns, NaN frame indices)``.

    A frame counts as NaN when any of its values is NaN (for SRBP: its input was not finite or
    it could not be tetrahedralised even with joggled input).
    """
    if spec.kind == "rp":
        values, cols = relative_positions(pos, topology, persons)
    elif spec.kind == "jd":
        values, cols = joint_distances(pos, topology, persons)
    else:
        values, cols = srbp(pos, topology, spec.step, spec.level, spec.pairs, persons)
    if spec.velocity:
        values = velocity(values)
        cols = [f"d({c})" for c in cols]
    nan_frames = np.flatnonzero(np.isnan(values).any(axis=1)).tolist()
    return values, cols, nan_frames


def velocity(values: np.ndarray) -> np.ndarray:
    """``(T, K)`` per-frame rate of change of ``(T, K)`` values, in their unit per frame.

    Central differences ``(v[t+1] - v[t-1]) / 2`` inside, one-sided ``v[1] - v[0]`` and
    ``v[T-1] - v[T-2]`` at the ends (``numpy.gradient``); a single frame gives zeros. A NaN
    frame makes its neighbours' values NaN too.
    """
    if len(values) < 2:
        return np.zeros_like(values)
    return np.gradient(values, axis=0)
