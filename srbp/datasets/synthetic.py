"""The embedded synthetic dataset: procedurally animated two-person interactions.

The pipeline's default dataset when no real data is configured, and the source of scale tests.
It mimics the *structure* of the SBU Kinect Interaction dataset (8 classes in
:data:`~srbp.datasets.classes.SBU_CLASSES` order, participants playing persons A and B in
sets, 5 folds by set, 15 fps, 10-46 frames per sequence, kinect15 joints in metres with +Y up
and Z the depth from the sensor) but none of its data.

Participants are ``p01``, ``p02``, ...; a set (a capture *group*) ``p03p05`` is participant
p03 as person A and p05 as person B. Each participant has a height (1.5-1.95 m) and slightly
varying body proportions, hence fixed bone lengths. For each class and repeat, one of the two
people is the actor; the motion is built from joint angles over time and forward kinematics
(:mod:`srbp.datasets.synthetic_motion`), placed facing each other in front of the sensor,
with timing variation (duration, speed warp, start and end phase), small random changes of
pose, place and heading, and Gaussian joint noise.

Determinism: a sequence's random numbers come from ``numpy.random.default_rng`` seeded with a
BLAKE2 hash of ``(seed, group, class, repeat)``, and a participant's body from one of
``(seed, participant)``. A group's captures therefore depend only on the seed, the group and the
generator settings (not on which other groups or how many repeats exist); the same config gives
byte-identical positions (with the same NumPy version).
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, fields
from functools import cache
from itertools import islice
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from srbp.datasets import sbu
from srbp.datasets import synthetic_motion as sm
from srbp.datasets.classes import SBU_CLASSES
from srbp.datasets.kind import DatasetEntry, DatasetKind
from srbp.errors import ConfigError
from srbp.frames import Capture
from srbp.topology import Topology
from srbp.topology import load as load_topology

DATASET = "synthetic"
N_FOLDS = 5
TOPOLOGY = "kinect15"
#: Participants of the SBU-like default: its 21 sets are SBU's, with ``sAA`` read as ``pAA``.
SBU_PARTICIPANTS = 7

#: Per-sequence uniform draws that are not class knobs (each in [0, 1)).
_DRAWS = (
    "actor_b", "warp", "start", "end", "scene_yaw", "scene_x", "depth", "floor", "lateral",
    "heading_x", "heading_y", "offset_x", "offset_y", "sway_freq", "sway_x", "sway_y",
    "gait_x", "gait_y",
)  # fmt: skip
_COL = {name: k for k, name in enumerate(_DRAWS)}
_POSE_JITTER_DEG = 3.0


@dataclass(frozen=True)
class SyntheticSettings:
    """Generator settings.

    ``seed``: base of every random draw. ``n_participants``: participants ``p01``...
    ``n_sets``: how many sets (groups); ``None`` means SBU-like (SBU's 21 sets for 7
    participants; with fewer, SBU's sets among them; with more, every ordered pair), otherwise
    the first ``n_sets`` of a fixed list of ordered pairs that starts with SBU's sets.
    ``sequences_per_class``: repeats of each class per set. ``noise_m``: standard deviation of
    the Gaussian joint noise per coordinate, metres. ``fps``: frame rate. ``min_frames`` and
    ``max_frames``: bounds of a sequence's length.
    """

    seed: int = 0
    n_participants: int = 7
    n_sets: int | None = None
    sequences_per_class: int = 1
    noise_m: float = 0.015
    fps: float = 15.0
    min_frames: int = 10
    max_frames: int = 46

    def __post_init__(self) -> None:
        if self.n_participants < 2:
            raise ConfigError(f"synthetic: n_participants must be >= 2, not {self.n_participants}")
        most = self.n_participants * (self.n_participants - 1)
        if self.n_sets is not None and not 1 <= self.n_sets <= most:
            raise ConfigError(
                f"synthetic: n_sets must be in 1..{most} for {self.n_participants} "
                f"participants (ordered pairs), not {self.n_sets}"
            )
        if self.sequences_per_class < 1:
            raise ConfigError("synthetic: sequences_per_class must be >= 1")
        if not self.noise_m >= 0.0:
            raise ConfigError(f"synthetic: noise_m must be >= 0, not {self.noise_m}")
        if not self.fps > 0.0:
            raise ConfigError(f"synthetic: fps must be > 0, not {self.fps}")
        if not 2 <= self.min_frames <= self.max_frames:
            raise ConfigError(
                f"synthetic: need 2 <= min_frames <= max_frames, not {self.min_frames}, "
                f"{self.max_frames}"
            )

    @classmethod
    def from_options(cls, options: Mapping[str, Any] | None) -> SyntheticSettings:
        """Settings from a dataset entry's generator settings; missing keys take their defaults.

        Raises :class:`ConfigError` for an unknown key or a value of the wrong kind.
        """
        d = dict(options or {})
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(d) - set(known))
        if unknown:
            raise ConfigError(
                f"synthetic: unknown setting(s) {', '.join(unknown)} (known: {', '.join(known)})"
            )
        kwargs: dict[str, Any] = {}
        for key, value in d.items():
            kind = float if key in ("noise_m", "fps") else int
            if value is None and key == "n_sets":
                kwargs[key] = None
                continue
            try:
                kwargs[key] = kind(value)
            except (TypeError, ValueError):
                raise ConfigError(f"synthetic: {key} must be a number, not {value!r}") from None
        return cls(**kwargs)


# ---------------------------------------------------------------------- participants and sets
def participant_id(k: int) -> str:
    """``1 -> "p01"``."""
    return f"p{k:02d}"


def _sbu_pairs() -> list[tuple[int, int]]:
    pairs = (sbu.participants(s) for s in sorted(sbu.fold_map()))
    return [(int(a[1:]), int(b[1:])) for a, b in pairs]


def _pair_order(n: int) -> Iterator[tuple[int, int]]:
    """All ordered pairs of participants ``1..n``: SBU's sets among them, the other pairs of
    the first seven, then for each further participant ``k`` its pairs ``(1, k), (k, 1), (2, k),
    ...``. The list for ``n`` participants extends the one for fewer (from 7 on)."""
    first = [p for p in _sbu_pairs() if max(p) <= n]
    yield from first
    core = range(1, min(n, SBU_PARTICIPANTS) + 1)
    yield from sorted({(a, b) for a in core for b in core if a != b} - set(first))
    for k in range(SBU_PARTICIPANTS + 1, n + 1):
        for a in range(1, k):
            yield a, k
            yield k, a


def _n_sets(cfg: SyntheticSettings) -> int:
    if cfg.n_sets is not None:
        return cfg.n_sets
    n = cfg.n_participants
    if n <= SBU_PARTICIPANTS:
        return sum(1 for p in _sbu_pairs() if max(p) <= n)
    return n * (n - 1)


@cache
def _sets(n_participants: int, n_sets: int) -> Mapping[str, tuple[str, str]]:
    """Group name -> (participant A, participant B), in the fixed pair order (read-only)."""
    out = {}
    for a, b in islice(_pair_order(n_participants), n_sets):
        pa, pb = participant_id(a), participant_id(b)
        out[pa + pb] = (pa, pb)
    return MappingProxyType(out)


def _selected_sets(cfg: SyntheticSettings) -> Mapping[str, tuple[str, str]]:
    return _sets(cfg.n_participants, _n_sets(cfg))


def groups(cfg: SyntheticSettings) -> list[str]:
    """The sets (capture groups) of ``cfg``, sorted: ``["p01p02", "p01p03", ...]``."""
    return sorted(_selected_sets(cfg))


def fold_map(cfg: SyntheticSettings) -> dict[str, int]:
    """Group -> fold (1..5): dealt round-robin along the fixed pair order.

    Fold sizes differ by at most one, and adding sets (a larger ``n_sets``) keeps the folds of
    the existing ones.
    """
    return {g: k % N_FOLDS + 1 for k, g in enumerate(_selected_sets(cfg))}


def _rng(*key: object) -> np.random.Generator:
    """A generator seeded by a stable hash of ``key`` (not Python's salted ``hash``)."""
    text = "\x1f".join(str(k) for k in (DATASET, *key))
    digest = hashlib.blake2b(text.encode(), digest_size=16).digest()
    return np.random.default_rng(int.from_bytes(digest, "little"))


@cache
def _body(seed: int, participant: str) -> tuple[float, np.ndarray]:
    """``(height m, bone lengths (n_bones,) m)`` of one participant, read-only."""
    rng = _rng("participant", seed, participant)
    height = float(np.clip(rng.normal(1.72, 0.10), 1.50, 1.95))
    scale = np.clip(rng.normal(1.0, 0.03, len(sm.PROPORTION_GROUPS)), 0.92, 1.08)
    factor = dict(zip(sm.PROPORTION_GROUPS, scale, strict=True))
    ratios = (sm.BONE_RATIOS[b] for b in load_topology(TOPOLOGY).bone_names)
    lengths = np.array([height * r * factor[g] for r, g in ratios])
    lengths.setflags(write=False)
    return height, lengths


_GROUP_NAME = re.compile(r"^(p[0-9]{2,})(p[0-9]{2,})$")


def _group_participants(group: str) -> tuple[str, str]:
    """``"p03p05" -> ("p03", "p05")``; :class:`ConfigError` unless two different participants."""
    m = _GROUP_NAME.match(group)
    if m is None or m.group(1) == m.group(2) or int(m.group(1)[1:]) < 1:
        raise ConfigError(
            f"synthetic: unknown group {group!r} (a set is named pAApBB with two different "
            "participants, e.g. p01p02)"
        )
    return m.group(1), m.group(2)


def participant_sizes(cfg: SyntheticSettings) -> dict[str, float]:
    """Participant id -> body height in metres (1.5 to 1.95)."""
    ids = (participant_id(k) for k in range(1, cfg.n_participants + 1))
    return {p: _body(cfg.seed, p)[0] for p in ids}


# ---------------------------------------------------------------------- generation
@dataclass
class _Draws:
    """Random draws of a batch of ``n`` sequences (one generator per sequence)."""

    classes: np.ndarray  # (n,) class index
    n_frames: np.ndarray  # (n,) int
    uniform: np.ndarray  # (n, len(_DRAWS) + N_KNOBS) in [0, 1)
    jitter: np.ndarray  # (n, 2, n_angles) standard normal, per role
    noise: list[np.ndarray]  # (T_i, 2, J, 3) standard normal, per person A, B

    def u(self, name: str, lo: float, hi: float) -> np.ndarray:
        """Draw ``name`` of every sequence mapped to ``[lo, hi)``, ``(n,)``."""
        return lo + (hi - lo) * self.uniform[:, _COL[name]]

    @property
    def actor_b(self) -> np.ndarray:
        """``(n,)`` bool: person B is the actor (role 0)."""
        return self.u("actor_b", 0.0, 1.0) >= 0.5


def _draw(cfg: SyntheticSettings, group: str, topology: Topology) -> _Draws:
    """The draws of one group's sequences, class by class, repeats within a class."""
    classes, lengths, uniform, jitter, noise = [], [], [], [], []
    n_uniform = len(_DRAWS) + sm.N_KNOBS
    for c, seconds in enumerate(sm.CLASS_SECONDS):
        for r in range(cfg.sequences_per_class):
            rng = _rng("sequence", cfg.seed, group, c, r)
            t = round(seconds * cfg.fps * math.exp(0.2 * float(rng.standard_normal())))
            t = min(max(t, cfg.min_frames), cfg.max_frames)
            classes.append(c)
            lengths.append(t)
            uniform.append(rng.random(n_uniform))
            jitter.append(rng.standard_normal((2, len(sm.ANGLE_KEYS))))
            noise.append(rng.standard_normal((t, 2, topology.n_joints, 3)))
    return _Draws(np.array(classes), np.array(lengths), np.array(uniform), np.array(jitter), noise)


def _animate(
    draws: _Draws, lengths: np.ndarray, fps: float, topology: Topology
) -> tuple[sm.Motion, np.ndarray]:
    """Motions of the batch and its time axis ``(n, T)`` in seconds.

    ``lengths`` ``(n, 2, n_bones)`` are the bone lengths of (actor, partner).
    """
    t_max = int(draws.n_frames.max())
    last = (draws.n_frames - 1)[:, None]
    frame = np.minimum(np.arange(t_max)[None, :], last)  # padding holds the last frame
    warp = np.exp(draws.u("warp", -0.3, 0.3))[:, None]
    s0, s1 = draws.u("start", -0.08, 0.08)[:, None], draws.u("end", 0.92, 1.08)[:, None]
    s = s0 + (s1 - s0) * (frame / last) ** warp
    knobs = draws.uniform[:, len(_DRAWS) :]
    parts = []
    for c, motion in enumerate(sm.CLASS_MOTIONS):  # classes are contiguous, in this order
        idx = np.flatnonzero(draws.classes == c)
        ctx = sm.Context(s[idx], frame[idx] / fps, knobs[idx], lengths[idx], topology)
        m = motion(ctx)
        if m.contact is None:
            m.contact, m.peak = np.full((len(idx), 2), -1), np.zeros(len(idx), dtype=int)
        parts.append(m)
    joined = sm.Motion(
        angles={k: np.concatenate([m.angles[k] for m in parts]) for k in sm.ANGLE_KEYS},
        advance=np.concatenate([m.advance for m in parts]),
        yaw=np.concatenate([m.yaw for m in parts]),
        distance=np.concatenate([m.distance for m in parts]),
        contact=np.concatenate([m.contact for m in parts]),
        peak=np.concatenate([m.peak for m in parts]),
    )
    return joined, frame / fps


def _add_idle(m: sm.Motion, draws: _Draws, time_s: np.ndarray) -> np.ndarray:
    """Static pose jitter and a slow sway of the upper body; returns the lateral sway (m)."""
    for k, key in enumerate(sm.ANGLE_KEYS):
        m.angles[key] += _POSE_JITTER_DEG * draws.jitter[:, :, k, None]
    freq = draws.u("sway_freq", 0.2, 0.5)[:, None, None]
    phase = 2.0 * np.pi * np.stack([draws.u("sway_x", 0, 1), draws.u("sway_y", 0, 1)], 1)
    sway = np.sin(2.0 * np.pi * freq * time_s[:, None, :] + phase[:, :, None])
    m.angles["lean"] += sway
    return 0.01 * sway


def _place(
    body: np.ndarray, m: sm.Motion, draws: _Draws, lateral_sway: np.ndarray, topology: Topology
) -> np.ndarray:
    """Body-frame joints ``(n, 2, T, J, 3)`` (roles) to sensor coordinates, metres.

    The people face each other along X (person A on the +X side), the ankles of the lower foot
    on the floor; then the whole scene is turned about the vertical axis and moved in front of
    the sensor.
    """
    n = body.shape[0]
    root = body[..., topology.root_index, :].mean(axis=-2)  # (n, 2, T, 3)
    rows = np.arange(n)[:, None]
    roles = np.arange(2)[None, :]
    touch = m.contact >= 0
    joint = np.where(touch, m.contact, 0)
    reach = (
        body[rows, roles, m.peak[:, None], joint, 2]
        - root[rows, roles, m.peak[:, None], 2]
        + m.advance[rows, roles, m.peak[:, None]]
    )
    distance = np.where(touch[:, 0], reach.sum(axis=1) + m.distance, m.distance)
    actor_b = draws.actor_b
    side = np.stack([np.where(actor_b, -1.0, 1.0), np.where(actor_b, 1.0, -1.0)], 1)[..., None]
    feet = [topology.joint_index(j) for j in ("l_foot", "r_foot")]
    local = (
        body
        - np.stack([root[..., 0], body[..., feet, 1].min(axis=-1), root[..., 2]], axis=-1)[
            ..., None, :
        ]
    )
    heading = np.stack([draws.u("heading_x", -5, 5), draws.u("heading_y", -5, 5)], 1)
    theta = np.radians(-90.0 * side + heading[..., None] + m.yaw)[..., None]
    x = side * (distance[:, None, None] / 2.0 - m.advance)
    x -= (x[:, :, :1] + x[:, :, -1:]).mean(axis=1, keepdims=True) / 2.0  # centre the path
    offset = np.stack([draws.u("offset_x", -0.02, 0.02), draws.u("offset_y", -0.02, 0.02)], 1)
    z = draws.u("lateral", -0.1, 0.1)[:, None, None] + offset[..., None] + lateral_sway
    floor = draws.u("floor", -1.4, -1.2)[:, None, None, None]
    lx, ly, lz = local[..., 0], local[..., 1], local[..., 2]
    wx = lx * np.cos(theta) + lz * np.sin(theta) + x[..., None]
    wz = lz * np.cos(theta) - lx * np.sin(theta) + z[..., None]
    yaw = np.radians(draws.u("scene_yaw", -15.0, 15.0))[:, None, None, None]
    sx = wx * np.cos(yaw) + wz * np.sin(yaw) + draws.u("scene_x", -0.15, 0.15)[:, None, None, None]
    sz = wz * np.cos(yaw) - wx * np.sin(yaw) + draws.u("depth", 1.9, 2.5)[:, None, None, None]
    return np.stack([sx, ly + floor, sz], axis=-1)


def generate_group(group: str, cfg: SyntheticSettings) -> list[Capture]:
    """All captures of one set: ``8 * sequences_per_class`` sequences, class by class.

    Each capture has positions ``(T, 2, 15, 3)`` float32 in metres (kinect15 joints; +Y up,
    Z depth from the sensor; person A is the set's first participant), ``min_frames <= T <=
    max_frames``, source frame numbers ``1..T`` at ``cfg.fps``. Ids are
    ``synthetic/<group>/<class 01-08>/<repeat 001...>``. Any well-formed set name ``pAApBB``
    (two different participants) is generated, whether or not :func:`groups` lists it for
    this ``n_participants`` and ``n_sets``: a group's content never depends on which other
    groups exist. Raises :class:`ConfigError` for a malformed name.
    """
    pa, pb = _group_participants(group)
    topology = load_topology(TOPOLOGY)
    draws = _draw(cfg, group, topology)
    actor_b = draws.actor_b
    body_a, body_b = _body(cfg.seed, pa)[1], _body(cfg.seed, pb)[1]
    lengths = np.stack(
        [np.where(actor_b[:, None], body_b, body_a), np.where(actor_b[:, None], body_a, body_b)],
        axis=1,
    )
    motion, time_s = _animate(draws, lengths, cfg.fps, topology)
    lateral_sway = _add_idle(motion, draws, time_s)
    leg = (
        lengths[:, :, topology.bone_names.index("l_hip-l_knee")]
        + lengths[:, :, topology.bone_names.index("l_knee-l_foot")]
    )
    phase = 2.0 * np.pi * np.stack([draws.u("gait_x", 0, 1), draws.u("gait_y", 0, 1)], 1)
    sm.add_gait(motion, leg, cfg.fps, phase)
    body = sm.forward_kinematics(topology, motion.angles, lengths)
    world = _place(body, motion, draws, lateral_sway, topology)
    world = np.where(actor_b[:, None, None, None, None], world[:, ::-1], world)  # roles -> A, B
    captures = []
    for i, (c, t) in enumerate(zip(draws.classes, draws.n_frames, strict=True)):
        r = i % cfg.sequences_per_class
        pos = world[i, :, :t].transpose(1, 0, 2, 3) + cfg.noise_m * draws.noise[i]
        pos = pos.astype(np.float32)
        captures.append(
            Capture(
                sequence_id=f"{DATASET}/{group}/{c + 1:02d}/{r + 1:03d}",
                dataset=DATASET,
                group=group,
                label=SBU_CLASSES[c],
                positions=pos,
                source_frames=np.arange(1, t + 1),
                fps=cfg.fps,
                source=f"synthetic:seed={cfg.seed}",
                persons=("A", "B"),
                participants=(pa, pb),
                checksum=hashlib.sha256(pos.tobytes()).hexdigest(),
            )
        )
    return captures


# ---------------------------------------------------------------------- the dataset kind
class SyntheticKind(DatasetKind):
    """Kind ``synthetic``: the embedded generator; its sets are the capture groups."""

    name = "synthetic"
    description = "the embedded procedural two-person dataset (no download)"
    settings: ClassVar[dict[str, Any]] = {
        "seed": {"type": "integer", "description": "base of every random draw"},
        "n_participants": {"type": "integer", "minimum": 2,
                           "description": "participants p01, p02, ..."},
        "n_sets": {"type": ["integer", "null"], "minimum": 1,
                   "description": "sets (ordered participant pairs); null = SBU-like"},
        "sequences_per_class": {"type": "integer", "minimum": 1,
                                "description": "repeats of each class per set"},
        "noise_m": {"type": "number", "minimum": 0,
                    "description": "joint noise (standard deviation per coordinate), metres"},
        "fps": {"type": "number", "exclusiveMinimum": 0, "description": "frame rate"},
        "min_frames": {"type": "integer", "minimum": 2, "description": "shortest sequence"},
        "max_frames": {"type": "integer", "minimum": 2, "description": "longest sequence"},
    }
    #: which sets exist (a set's content depends only on the seed and its own name)
    layout_settings = ("n_sets", "n_participants")
    sources = ("datasets/synthetic*.py", "datasets/sbu.py")
    embedded = True
    #: the generator draws the actor (person A or B) at random for every sequence: no fixed
    #: roles, so people are unordered; the one-minute demonstration runs the file-order
    #: protocol only (``protocols: [ordered, unordered]`` runs both)
    people = "unordered"
    protocols = ("ordered",)

    def groups(self, spec: DatasetEntry) -> list[str]:
        return groups(SyntheticSettings.from_options(spec.options))

    def read_group(self, spec: DatasetEntry, group: str) -> list[Capture]:
        return generate_group(group, SyntheticSettings.from_options(spec.options))

    def fold_map(self, spec: DatasetEntry) -> dict[str, int]:
        return fold_map(SyntheticSettings.from_options(spec.options))

    def read_capture(self, spec: DatasetEntry, files: Sequence[Path], name: str) -> Capture:
        """The generated sequences are SBU-shaped (two people on kinect15, metres, Y up,
        15 fps): a new capture for a synthetic library is read as an SBU file
        (:func:`srbp.datasets.sbu.read_capture`)."""
        return sbu.read_capture(files, name)

    def group_labels(self, spec: DatasetEntry) -> dict[str, frozenset[str]]:
        """Every set holds every class (:func:`generate_group`)."""
        return {g: frozenset(SBU_CLASSES) for g in self.groups(spec)}


KIND = SyntheticKind()
