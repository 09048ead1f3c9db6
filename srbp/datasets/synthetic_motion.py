"""Procedural kinematics of the synthetic two-person interactions (kinect15 skeleton).

Everything here is vectorised over a batch of ``n`` sequences, two *roles* per sequence
(index 0 = the actor X, index 1 = the partner Y) and ``T`` frames (sequences shorter than ``T``
are padded by holding their last phase value). A motion is a set of joint angles over time
(:data:`ANGLE_KEYS`, degrees), an advance of each person toward the other (metres) and a turn of
each person's heading (degrees). :func:`forward_kinematics` turns angles and constant bone
lengths into joint positions in the body frame: x = the person's left, y = up, z = forward,
neck at the origin. Bone lengths therefore stay exactly constant.

Each class function maps the phase ``s`` of the action (``(n, T)``, about 0 at the start and 1
at the end) and per-sequence uniform random knobs to a :class:`Motion`. Classes whose persons
touch (kicking, pushing, shaking hands, exchanging an object, punching) name the touching
joints and the frame of contact; the placement then sets the distance between the two people so
that the joints meet at that frame, whatever the body sizes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from srbp.topology import Topology

SIDES = {"l": 1.0, "r": -1.0}  # +x is the person's left
_LIMB_KEYS = ("sh_flex", "sh_abd", "elbow", "fa_abd", "hip_flex", "hip_abd", "knee")

#: Joint angles of one person, degrees. ``lean`` pitches the upper body forward, ``twist``
#: turns it to the left (right shoulder forward), ``head`` pitches the head forward. Per side
#: ``l_``/``r_``: shoulder flexion (0 = arm down, 90 = forward) and abduction (positive = out,
#: negative = across the body), elbow bend, forearm abduction, hip flexion and abduction, knee
#: bend.
ANGLE_KEYS: tuple[str, ...] = (
    "lean",
    "twist",
    "head",
    *(f"{side}_{key}" for side in SIDES for key in _LIMB_KEYS),
)

#: Rest pose, degrees.
REST: dict[str, float] = {
    "lean": 3.0,
    "twist": 0.0,
    "head": 5.0,
    **{
        f"{side}_{key}": value
        for side in SIDES
        for key, value in zip(_LIMB_KEYS, (8.0, 8.0, 15.0, 4.0, 2.0, 4.0, 4.0), strict=True)
    },
}

#: Bone length as a fraction of body height (about the SBU skeletons' proportions), and the
#: proportion group that scales it.
BONE_RATIOS: dict[str, tuple[float, str]] = {
    "neck-head": (0.122, "head"),
    "neck-torso": (0.125, "spine"),
    "neck-l_shoulder": (0.088, "shoulder"),
    "l_shoulder-l_elbow": (0.168, "upper_arm"),
    "l_elbow-l_hand": (0.163, "forearm"),
    "neck-r_shoulder": (0.088, "shoulder"),
    "r_shoulder-r_elbow": (0.168, "upper_arm"),
    "r_elbow-r_hand": (0.163, "forearm"),
    "torso-l_hip": (0.138, "hip"),
    "l_hip-l_knee": (0.250, "thigh"),
    "l_knee-l_foot": (0.240, "shin"),
    "torso-r_hip": (0.138, "hip"),
    "r_hip-r_knee": (0.250, "thigh"),
    "r_knee-r_foot": (0.240, "shin"),
}
PROPORTION_GROUPS: tuple[str, ...] = tuple(dict.fromkeys(g for _, g in BONE_RATIOS.values()))

_SHOULDER_DROP = np.radians(6.0)  # neck -> shoulder points this much below horizontal
_HIP_SPREAD = np.radians(26.0)  # torso -> hip points this much out from straight down


@dataclass
class Motion:
    """A batch of motions; arrays of shape ``(n, 2, T)`` over (sequence, role, frame).

    ``angles`` are degrees (keys :data:`ANGLE_KEYS`), ``advance`` metres walked toward the
    partner, ``yaw`` degrees turned to the left from facing the partner. ``distance`` ``(n,)``:
    without a contact, the distance between the two roots before anyone advances; with a contact
    (``contact`` = joint index of the actor's and of the partner's touching joint, ``(n, 2)``),
    the gap left between those joints along the line between the people at frame ``peak``
    ``(n,)``.
    """

    angles: dict[str, np.ndarray]
    advance: np.ndarray
    yaw: np.ndarray
    distance: np.ndarray
    contact: np.ndarray | None = None
    peak: np.ndarray | None = None


@dataclass(frozen=True)
class Context:
    """What a class function may use: phase, time, knobs, bodies.

    ``s`` and ``time_s`` are ``(n, T)`` (action phase, seconds since the first frame);
    ``knobs`` ``(n, K)`` uniform in [0, 1) (each class gives its own meaning to the columns);
    ``lengths`` ``(n, 2, n_bones)`` metres for (actor, partner); ``topology`` names the bones.
    """

    s: np.ndarray
    time_s: np.ndarray
    knobs: np.ndarray
    lengths: np.ndarray
    topology: Topology

    def knob(self, k: int, lo: float, hi: float) -> np.ndarray:
        """Knob column ``k`` mapped to ``[lo, hi)``, shaped ``(n, 1)`` to broadcast over time."""
        return (lo + (hi - lo) * self.knobs[:, k])[:, None]

    def length(self, bone: str) -> np.ndarray:
        """``(n, 2)`` length of ``bone`` for (actor, partner), metres."""
        return self.lengths[:, :, self.topology.bone_names.index(bone)]

    def joint(self, name: str) -> int:
        return self.topology.joint_index(name)

    def rest_motion(self, distance: np.ndarray) -> Motion:
        """Both people in the rest pose, standing still at ``distance`` ``(n,)``."""
        shape = (*self.s.shape[:1], 2, self.s.shape[1])
        angles = {k: np.full(shape, REST[k]) for k in ANGLE_KEYS}
        return Motion(angles, np.zeros(shape), np.zeros(shape), distance)


# ---------------------------------------------------------------------- time profiles
def ramp(s: np.ndarray, a: float | np.ndarray, b: float | np.ndarray) -> np.ndarray:
    """Minimum-jerk rise from 0 (``s <= a``) to 1 (``s >= b``)."""
    x = np.clip((s - a) / (b - a), 0.0, 1.0)
    return x * x * x * (10.0 + x * (6.0 * x - 15.0))


def bump(s: np.ndarray, c: float | np.ndarray, w: float | np.ndarray) -> np.ndarray:
    """Raised-cosine pulse: 1 at ``s = c``, 0 beyond ``|s - c| >= w``."""
    x = np.clip((s - c) / w, -1.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * x))


def plateau(s: np.ndarray, a: float | np.ndarray, b: float | np.ndarray, r: float) -> np.ndarray:
    """Rise over ``[a, a + r]``, hold, fall over ``[b, b + r]``."""
    return ramp(s, a, a + r) * (1.0 - ramp(s, b, b + r))


def _blend(m: Motion, role: int, key: str, target: np.ndarray | float, env: np.ndarray) -> None:
    """Move angle ``key`` of ``role`` from its current value toward ``target`` by ``env``."""
    cur = m.angles[key][:, role]
    m.angles[key][:, role] = cur + (target - cur) * env


# ---------------------------------------------------------------------- arm geometry
def shoulder_height(ctx: Context) -> np.ndarray:
    """``(n, 2)`` approximate shoulder height above the ankles in the rest pose, metres."""
    L = ctx.length
    return (
        L("l_knee-l_foot")
        + L("l_hip-l_knee")
        + L("torso-l_hip") * np.cos(_HIP_SPREAD)
        + L("neck-torso")
        - L("neck-l_shoulder") * np.sin(_SHOULDER_DROP)
    )


def aim_flex(ctx: Context, drop: np.ndarray, elbow: np.ndarray, abd: np.ndarray) -> np.ndarray:
    """Shoulder flexion (degrees, ``(n, 2)``) that puts the right hand ``drop`` below the shoulder.

    The arm is upper arm plus forearm bent by ``elbow`` in the flexion plane and tilted by
    ``abd`` (degrees, both segments); ``drop``, ``elbow`` and ``abd`` broadcast to ``(n, 2)``.
    """
    L1, L2 = ctx.length("r_shoulder-r_elbow"), ctx.length("r_elbow-r_hand")
    e, a = np.radians(elbow), np.radians(abd)
    reach = np.hypot(L1 + L2 * np.cos(e), L2 * np.sin(e)) * np.cos(a)
    delta = np.arctan2(L2 * np.sin(e), L1 + L2 * np.cos(e))
    return np.degrees(np.arccos(np.clip(drop / reach, -0.98, 0.98)) - delta)


def midline_abd(ctx: Context) -> np.ndarray:
    """``(n, 2)`` arm abduction (degrees, negative) that brings the right hand to the midline."""
    sw = ctx.length("neck-r_shoulder") * np.cos(_SHOULDER_DROP)
    arm = ctx.length("r_shoulder-r_elbow") + ctx.length("r_elbow-r_hand")
    return -np.degrees(np.arcsin(np.clip(sw / arm, 0.0, 0.9)))


def _peak_at(ctx: Context, c: np.ndarray) -> np.ndarray:
    """``(n,)`` frame whose phase is nearest ``c`` ``(n, 1)``."""
    return np.argmin(np.abs(ctx.s - c), axis=1)


def _contact(ctx: Context, actor: str | np.ndarray, partner: str) -> np.ndarray:
    n = ctx.s.shape[0]
    a = np.broadcast_to(np.asarray(actor), (n,))
    return np.stack([[ctx.joint(j) for j in a], np.full(n, ctx.joint(partner))], axis=1)


# ---------------------------------------------------------------------- the eight classes
def approaching(ctx: Context) -> Motion:
    """The actor walks from 1.3-2.0 m up to 0.5-0.8 m from the partner."""
    d0, d1 = ctx.knob(0, 1.3, 2.0), ctx.knob(1, 0.5, 0.8)
    m = ctx.rest_motion(d0[:, 0])
    m.advance[:, 0] = (d0 - d1) * ramp(ctx.s, 0.0, 1.0)
    _blend(m, 0, "head", ctx.knob(2, 0.0, 12.0), ramp(ctx.s, 0.5, 1.0))
    return m


def departing(ctx: Context) -> Motion:
    """The actor turns round (either way) and walks from 0.5-0.8 m to 1.2-2.0 m away."""
    d0, d1 = ctx.knob(0, 0.5, 0.8), ctx.knob(1, 1.2, 2.0)
    m = ctx.rest_motion(d0[:, 0])
    turn = np.where(ctx.knob(2, 0.0, 1.0) < 0.5, -1.0, 1.0) * ctx.knob(3, 150.0, 180.0)
    m.yaw[:, 0] = turn * ramp(ctx.s, 0.0, 0.35)
    m.advance[:, 0] = -(d1 - d0) * ramp(ctx.s, 0.2, 1.0)
    return m


def kicking(ctx: Context) -> Motion:
    """The actor swings one leg (right 3 times in 4) up at the partner, who recoils."""
    s, c = ctx.s, ctx.knob(0, 0.42, 0.58)
    m = ctx.rest_motion(ctx.knob(1, 0.1, 0.35)[:, 0])
    right = ctx.knob(2, 0.0, 1.0) < 0.75
    lift = bump(s, c, 0.4)
    bend = ctx.knob(3, 60.0, 90.0) * lift * (1.0 - bump(s, c, 0.15))  # bent, extended at c
    for side, on in (("r", right), ("l", ~right)):
        _blend(m, 0, f"{side}_hip_flex", ctx.knob(4, 55.0, 85.0), lift * on)
        m.angles[f"{side}_knee"][:, 0] += bend * on
        _blend(m, 0, f"{side}_sh_abd", 30.0, lift)
    _blend(m, 0, "lean", -12.0, lift)
    hit = bump(s, c + 0.15, 0.3)
    _blend(m, 1, "lean", ctx.knob(5, 5.0, 18.0), hit)
    for side in SIDES:
        _blend(m, 1, f"{side}_sh_flex", 35.0, hit)
        _blend(m, 1, f"{side}_elbow", 70.0, hit)
    m.advance[:, 1] = -ctx.knob(6, 0.05, 0.25) * ramp(s, c, c + 0.3)
    m.contact = _contact(ctx, np.where(right[:, 0], "r_foot", "l_foot"), "torso")
    m.peak = _peak_at(ctx, c)
    return m


def pushing(ctx: Context) -> Motion:
    """The actor pushes with both arms; the partner is pushed a step back and leans back."""
    s, c = ctx.s, ctx.knob(0, 0.4, 0.55)
    m = ctx.rest_motion(ctx.knob(1, 0.12, 0.3)[:, 0])
    reach = ramp(s, 0.05, c) * (1.0 - 0.7 * ramp(s, c + 0.2, 1.0))
    extend = ramp(s, c - 0.15, c)
    for side in SIDES:
        _blend(m, 0, f"{side}_sh_flex", ctx.knob(2, 70.0, 90.0), reach)
        _blend(m, 0, f"{side}_sh_abd", 2.0, reach)
        _blend(m, 0, f"{side}_fa_abd", -6.0, reach)
        _blend(m, 0, f"{side}_elbow", 80.0 - 65.0 * extend, reach)
    _blend(m, 0, "lean", ctx.knob(3, 5.0, 15.0), reach)
    m.advance[:, 0] = ctx.knob(4, 0.1, 0.25) * ramp(s, c - 0.15, c + 0.2)
    m.advance[:, 1] = -ctx.knob(5, 0.2, 0.45) * ramp(s, c, c + 0.35)
    _blend(m, 1, "lean", -ctx.knob(6, 8.0, 18.0), bump(s, c + 0.12, 0.25))
    m.contact = _contact(ctx, "r_hand", "torso")
    m.peak = _peak_at(ctx, c)
    return m


def _hands_meet(
    ctx: Context,
    m: Motion,
    env: np.ndarray,
    below: np.ndarray,
    elbow: np.ndarray,
    shake: np.ndarray | float = 0.0,
) -> None:
    """Both right hands rise by ``env`` ``(n, 2, T)`` to meet ``below`` metres under the mean
    shoulder height, on the midline, with elbows bent by ``elbow`` ``(n, 1)``."""
    sh = shoulder_height(ctx)
    drop = sh - (sh.mean(axis=1, keepdims=True) - below)
    abd = midline_abd(ctx)
    flex = aim_flex(ctx, drop, elbow, abd)
    for role in (0, 1):
        e = env[:, role]
        _blend(m, role, "r_sh_flex", flex[:, role, None], e)
        m.angles["r_sh_flex"][:, role] += shake * e
        _blend(m, role, "r_sh_abd", abd[:, role, None], e)
        _blend(m, role, "r_fa_abd", abd[:, role, None], e)
        _blend(m, role, "r_elbow", elbow, e)
    m.contact = _contact(ctx, "r_hand", "r_hand")


def shaking_hands(ctx: Context) -> Motion:
    """Both raise their right hands, which meet between them and shake up and down."""
    s = ctx.s
    m = ctx.rest_motion(ctx.knob(0, 0.03, 0.06)[:, 0])
    lag = ctx.knob(1, -0.05, 0.05)
    env = np.stack([plateau(s, 0.05, 0.75, 0.25), plateau(s, 0.05 + lag, 0.75 - lag, 0.25)], 1)
    hold = plateau(s, 0.3, 0.65, 0.1)
    shake = (
        ctx.knob(2, 3.0, 7.0)
        * hold
        * np.sin(2.0 * np.pi * ctx.knob(3, 2.5, 4.0) * ctx.time_s + ctx.knob(4, 0.0, 2.0 * np.pi))
    )
    _hands_meet(ctx, m, env, ctx.knob(5, 0.2, 0.32), ctx.knob(6, 15.0, 35.0), shake)
    m.peak = _peak_at(ctx, 0.3 + np.abs(lag))
    return m


def hugging(ctx: Context) -> Motion:
    """Both step in (the actor more) and put their arms round each other; the taller one's arms
    go over the shorter one's; a partial release at the end."""
    s = ctx.s
    d0, d1 = ctx.knob(0, 0.8, 1.1), ctx.knob(1, 0.3, 0.45)
    m = ctx.rest_motion(d0[:, 0])
    share = ctx.knob(2, 0.55, 0.85)
    close = (d0 - d1) * ramp(s, 0.0, 0.45)
    m.advance[:, 0], m.advance[:, 1] = share * close, (1.0 - share) * close
    env = plateau(s, 0.1, 0.85, 0.3) * (1.0 - 0.5 * ramp(s, 0.85, 1.0))
    taller = ctx.lengths.sum(axis=2)
    over = taller >= taller[:, ::-1]
    for role in (0, 1):
        high = np.where(over[:, role, None], 95.0, 65.0) + ctx.knob(3 + role, -8.0, 8.0)
        for side in SIDES:
            _blend(m, role, f"{side}_sh_flex", high, env)
            _blend(m, role, f"{side}_sh_abd", 40.0, env)
            _blend(m, role, f"{side}_elbow", 35.0, env)
            _blend(m, role, f"{side}_fa_abd", -70.0, env)
        _blend(m, role, "lean", 12.0, env)
        _blend(m, role, "head", 20.0, env)
    return m


def exchanging_object(ctx: Context) -> Motion:
    """The actor holds out an object with the right hand; the partner reaches for it; both
    hands meet (an object's width apart) and go back."""
    s, c = ctx.s, ctx.knob(0, 0.45, 0.6)
    m = ctx.rest_motion(ctx.knob(1, 0.08, 0.16)[:, 0])
    env = np.stack([bump(s, c, ctx.knob(2, 0.38, 0.48)), bump(s, c, ctx.knob(3, 0.25, 0.35))], 1)
    _hands_meet(ctx, m, env, ctx.knob(4, 0.2, 0.35), ctx.knob(5, 15.0, 35.0))
    m.peak = _peak_at(ctx, c)
    return m


def punching(ctx: Context) -> Motion:
    """The actor, arms in guard, throws a fast right punch at the partner's upper body; the
    partner recoils (leans and steps back, head back)."""
    s, c, w = ctx.s, ctx.knob(0, 0.4, 0.6), ctx.knob(1, 0.12, 0.2)
    m = ctx.rest_motion(ctx.knob(2, 0.1, 0.3)[:, 0])
    guard, strike = plateau(s, 0.0, 0.85, 0.15), bump(s, c, w)
    for side in SIDES:
        _blend(m, 0, f"{side}_sh_flex", 35.0, guard)
        _blend(m, 0, f"{side}_sh_abd", 15.0, guard)
        _blend(m, 0, f"{side}_elbow", 115.0, guard)
        _blend(m, 0, f"{side}_fa_abd", -25.0, guard)
    sh = shoulder_height(ctx)
    drop = sh[:, 0] - sh[:, 1] + ctx.knob(3, -0.12, 0.1)[:, 0]
    flex = aim_flex(ctx, drop[:, None], 5.0, -10.0)[:, 0, None]
    for key, target in (("sh_flex", flex), ("sh_abd", -10.0), ("elbow", 5.0), ("fa_abd", -10.0)):
        _blend(m, 0, f"r_{key}", target, strike)
    m.angles["twist"][:, 0] += ctx.knob(4, 15.0, 30.0) * strike
    m.angles["lean"][:, 0] += 8.0 * strike
    hit = bump(s, c + w + 0.1, 0.3)
    _blend(m, 1, "lean", -ctx.knob(5, 10.0, 20.0), hit)
    _blend(m, 1, "head", -ctx.knob(6, 10.0, 25.0), hit)
    m.advance[:, 1] = -ctx.knob(7, 0.05, 0.2) * ramp(s, c, c + 0.3)
    m.contact = _contact(ctx, "r_hand", "neck")
    m.peak = _peak_at(ctx, c)
    return m


#: Class motions in :data:`srbp.datasets.classes.SBU_CLASSES` order.
CLASS_MOTIONS: tuple[Callable[[Context], Motion], ...] = (
    approaching,
    departing,
    kicking,
    pushing,
    shaking_hands,
    hugging,
    exchanging_object,
    punching,
)
#: Number of knob columns a class function may use.
N_KNOBS = 8
#: Typical duration of each class, seconds (SBU clips average about 1.6 s).
CLASS_SECONDS: tuple[float, ...] = (1.9, 1.8, 1.5, 1.5, 1.7, 1.8, 1.8, 1.3)


# ---------------------------------------------------------------------- walking
def add_gait(m: Motion, leg: np.ndarray, fps: float, phase: np.ndarray) -> None:
    """Swing legs and arms in proportion to walking speed, stepping with the distance walked.

    ``leg`` ``(n, 2)`` leg length (hip to ankle), metres; a step is 0.8 of it. ``phase``
    ``(n, 2)`` radians, the gait's starting phase.
    """
    step = 0.8 * leg[:, :, None]
    moved = np.abs(np.diff(m.advance, axis=2, prepend=m.advance[:, :, :1]))
    speed = np.clip(moved * fps / 0.5, 0.0, 1.0)  # 1 from 0.5 m/s on
    gait = np.pi * np.cumsum(moved, axis=2) / step + phase[:, :, None]
    swing, lift = 25.0 * speed * np.sin(gait), 40.0 * speed * np.cos(gait)
    m.angles["l_hip_flex"] += swing
    m.angles["r_hip_flex"] -= swing
    m.angles["l_knee"] += np.maximum(lift, 0.0)
    m.angles["r_knee"] += np.maximum(-lift, 0.0)
    m.angles["l_sh_flex"] -= 0.6 * swing
    m.angles["r_sh_flex"] += 0.6 * swing


# ---------------------------------------------------------------------- kinematics
def _limb(side: float, flex: np.ndarray, abd: np.ndarray) -> np.ndarray:
    """Unit direction of a limb segment: flexion forward from straight down, abduction out."""
    ca = np.cos(abd)
    return np.stack([side * np.sin(abd), -np.cos(flex) * ca, np.sin(flex) * ca], axis=-1)


def _upper(v: np.ndarray, lean: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """Turn body-frame directions ``(..., 3)`` by the upper body's twist, then lean."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    ct, st, cl, sl = np.cos(twist), np.sin(twist), np.cos(lean), np.sin(lean)
    x1, z1 = x * ct + z * st, z * ct - x * st
    return np.stack([x1, y * cl - z1 * sl, y * sl + z1 * cl], axis=-1)


def bone_directions(angles: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Unit direction ``(..., 3)`` of every kinect15 bone from joint angles in degrees."""
    a = {k: np.radians(v) for k, v in angles.items()}
    lean, twist = a["lean"], a["twist"]
    zero = np.zeros_like(lean)
    d = {
        "neck-head": _upper(
            np.stack([zero, np.cos(a["head"]), np.sin(a["head"])], -1), lean, twist
        ),
        "neck-torso": _upper(np.stack([zero, zero - 1.0, zero], -1), lean, zero),
    }
    for name, side in SIDES.items():
        shoulder = [side * np.cos(_SHOULDER_DROP), -np.sin(_SHOULDER_DROP), 0.0]
        d[f"neck-{name}_shoulder"] = _upper(zero[..., None] + shoulder, lean, twist)
        flex = a[f"{name}_sh_flex"]
        d[f"{name}_shoulder-{name}_elbow"] = _upper(
            _limb(side, flex, a[f"{name}_sh_abd"]), lean, twist
        )
        d[f"{name}_elbow-{name}_hand"] = _upper(
            _limb(side, flex + a[f"{name}_elbow"], a[f"{name}_fa_abd"]), lean, twist
        )
        hip = [side * np.sin(_HIP_SPREAD), -np.cos(_HIP_SPREAD), 0.0]
        d[f"torso-{name}_hip"] = np.broadcast_to(np.asarray(hip), (*zero.shape, 3))
        thigh, abd = a[f"{name}_hip_flex"], a[f"{name}_hip_abd"]
        d[f"{name}_hip-{name}_knee"] = _limb(side, thigh, abd)
        d[f"{name}_knee-{name}_foot"] = _limb(side, thigh - a[f"{name}_knee"], abd)
    return d


def forward_kinematics(
    topology: Topology, angles: dict[str, np.ndarray], lengths: np.ndarray
) -> np.ndarray:
    """Joint positions ``(n, 2, T, J, 3)`` in metres in the body frame, neck at the origin.

    ``angles`` ``(n, 2, T)`` degrees per :data:`ANGLE_KEYS`; ``lengths`` ``(n, 2, n_bones)``
    metres in the topology's bone order (whose parents come before their children).
    """
    directions = bone_directions(angles)
    shape = angles["lean"].shape
    pos = np.zeros((*shape, topology.n_joints, 3))
    for b, (name, p, c) in enumerate(
        zip(topology.bone_names, topology.parent_index, topology.child_index, strict=True)
    ):
        pos[..., c, :] = pos[..., p, :] + lengths[:, :, None, b, None] * directions[name]
    return pos
