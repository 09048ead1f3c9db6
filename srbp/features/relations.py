"""Spatial Relations of Human Body Parts, SRBP (paper Eqs. 2-5).

Per frame:

1. feature points are sampled on every bone (:mod:`srbp.features.points`);
2. the points of all people are tetrahedralised together (3D Delaunay, ``scipy.spatial.Delaunay``
   with its default Qhull options ``Qbb Qc Qz Q12``, triangulated ``Qt``, on the points moved by
   at most 1e-9 of the frame's extent into general position, see :func:`tetrahedralise`); the
   mesh edges are the unique unordered vertex pairs of its tetrahedra;
3. ``conn(a, b) = 1 / max(|a - b|, 0.001 m)`` for a mesh edge;
4. for parts ``i, j`` (bones at level ``body``, limb groups at level ``limb``) the value is the
   sum of ``conn`` over the edges with one end in ``i`` and the other in ``j``, divided by
   ``n_i + n_j``, their numbers of feature points in that frame. Unit: 1/m per point.

Scale: scaling the whole scene by ``s`` together with ``step`` keeps the points' layout and the
mesh, multiplies every edge length by ``s`` and so every value by ``1 / s`` (while no edge is
shorter than the 1 mm floor). A rigid motion of the scene changes nothing (up to rounding) -
with one caveat: the feature points of a bone are collinear and those of two bones sharing a joint
coplanar, so the input is degenerate by construction and its Delaunay tetrahedralisation is not
unique. The fixed nanometre-scale perturbation of :func:`tetrahedralise` picks one (and spares
Qhull its facet merging); the perturbation is fixed in world coordinates, so under a rigid motion
the choice can differ, which can add or drop edges *within* one person's neighbouring bones.
Inter-person relations are, in practice, not affected; intra-person relations of bones sharing a
joint may change under a rigid motion.

Degenerate frames (fewer than 5 points, all coplanar, ...) are retried with joggled input
(Qhull ``QJ``); if that fails too, or the frame has non-finite input, its row is NaN. Points
that Qhull leaves out of the triangulation (exact duplicates, "coplanar" points) have no edges.

The edge stage is vectorised over all frames of a sequence: the only per-frame Python work is the
Delaunay call itself.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from srbp.errors import ConfigError, InputError
from srbp.features.points import DEFAULT_STEP, FeaturePoints, sample_points
from srbp.frames import person_labels
from srbp.topology import Topology

log = logging.getLogger(__name__)

LEVELS = ("limb", "body")
PAIRS = ("inter", "intra", "all")
#: conn's distance floor, metres: two points closer than this count as this far apart.
MIN_EDGE_M = 0.001
#: Largest offset of a point before tetrahedralisation, relative to the frame's extent
#: (see :func:`tetrahedralise`).
PERTURBATION = 1e-9
_PERTURBATION_SEED = 0x5EB9
#: Bitmap budget (booleans) of the vectorised edge de-duplication, per chunk of frames.
_BITMAP_BUDGET = 1 << 23
# the 6 edges of a tetrahedron (vertex slots)
_EDGE_A = np.array([0, 0, 0, 1, 1, 2])
_EDGE_B = np.array([1, 2, 3, 2, 3, 3])


@dataclass
class SrbpStats:
    """Bookkeeping of one :func:`srbp` call (its ``stats`` argument)."""

    n_frames: int = 0
    joggled: list[int] = field(default_factory=list)  # frames that needed Qhull QJ
    failed: list[int] = field(default_factory=list)  # frames left NaN (input or Qhull)


def part_names(topology: Topology, level: str) -> tuple[str, ...]:
    """The parts of one person: bone names (``body``) or limb-group names (``limb``)."""
    if level == "body":
        return topology.bone_names
    if level == "limb":
        return topology.limb_names
    raise InputError(f"level must be one of {LEVELS}, not {level!r}")


def part_of_bone(topology: Topology, level: str) -> np.ndarray:
    """``(n_bones,)`` int64: part index of each bone at ``level`` (-1: in no limb group)."""
    if level == "body":
        return np.arange(topology.n_bones, dtype=np.int64)
    part_names(topology, level)  # validates level
    return topology.limb_of_bone


def part_pairs(n_persons: int, n_parts: int, pairs: str) -> np.ndarray:
    """``(K, 2)`` int64 global part indices (``person * n_parts + part``) of the output columns.

    Order: ``inter`` = for every person pair X < Y, parts i of X (outer) by parts j of Y (inner);
    ``intra`` = for every person X, pairs i < j of X's parts, row-major; ``all`` = inter, intra.
    """
    if pairs not in PAIRS:
        raise InputError(f"pairs must be one of {PAIRS}, not {pairs!r}")
    out: list[tuple[int, int]] = []
    if pairs in ("inter", "all"):
        for x in range(n_persons):
            for y in range(x + 1, n_persons):
                out += [
                    (x * n_parts + i, y * n_parts + j)
                    for i in range(n_parts)
                    for j in range(n_parts)
                ]
    if pairs in ("intra", "all"):
        for x in range(n_persons):
            out += [
                (x * n_parts + i, x * n_parts + j)
                for i in range(n_parts)
                for j in range(i + 1, n_parts)
            ]
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def check_people(n_persons: int, pairs: str, where: str = "") -> None:
    """Raise :class:`~srbp.errors.ConfigError` when ``pairs`` needs more people than there are.

    ``inter`` relates parts of different people, so it needs at least two; ``intra`` and ``all``
    work for one person (``all`` is then ``intra``).
    """
    if pairs == "inter" and n_persons < 2:
        prefix = f"{where}: " if where else ""
        raise ConfigError(
            f"{prefix}SRBP pairs: inter relates the parts of different people, but the "
            f"sequence has {n_persons} person; use pairs: intra (or all) for one person"
        )


def srbp_columns(
    topology: Topology, persons: Sequence[str], level: str = "limb", pairs: str = "inter"
) -> list[str]:
    """``A.r_arm~B.head``-style names of the columns, in :func:`part_pairs` order."""
    names = part_names(topology, level)
    flat = [f"{p}.{n}" for p in persons for n in names]
    return [f"{flat[a]}~{flat[b]}" for a, b in part_pairs(len(persons), len(names), pairs)]


def tetrahedralise(points: np.ndarray) -> tuple[np.ndarray | None, bool]:
    """Delaunay tetrahedra of ``(N, 3)`` points: ``((S, 4) int32 or None, joggled)``.

    The points are first moved by a fixed pseudo-random offset of at most
    :data:`PERTURBATION` times the frame's extent (a few nanometres on a two-person scene;
    the pattern depends only on the point's index, so a frame always gets the same one). The
    feature points are collinear per bone by construction, and on such input Qhull spends
    most of its time merging degenerate facets; in general position it does not, which makes
    this call 1.3-1.6 times faster (``benchmarks/bench_features.py``). The result is a
    Delaunay tetrahedralisation of the perturbed points, hence one of those of the original
    ones wherever the original is not degenerate; edge lengths are always measured on the
    original points. On all 6,822 SBU frames it changed the inter-person SRBP values of
    1-3 frames (a single cell each) against unperturbed Qhull, and intra-person values of
    degenerate neighbouring bones (11-26 % of frames), where the tetrahedralisation is not
    unique anyway (see the module docstring).

    Points that do not span 3D (all on a plane or a line) are not perturbed: Qhull's defaults
    fail on them and ``QJ`` (joggled input) is used, as it is when Qhull fails otherwise.
    """
    from scipy.spatial import Delaunay, QhullError

    if _spans_3d(points):
        extent = float(np.ptp(points, axis=0).max())
        offset = perturbation_pattern(len(points))
        try:
            return Delaunay(points + (PERTURBATION * extent) * offset).simplices, False
        except (QhullError, ValueError):
            pass
    try:
        return Delaunay(points).simplices, False
    except (QhullError, ValueError):
        pass
    try:
        return Delaunay(points, qhull_options="QJ").simplices, True
    except (QhullError, ValueError):
        return None, True


_PATTERN = np.empty((0, 3))


def perturbation_pattern(n: int) -> np.ndarray:
    """``(n, 3)`` offsets in [-1, 1): the first ``n`` rows of one fixed pseudo-random stream.

    Kept in a module cache that only grows (a row never changes), so the pattern of a point
    depends on its index alone, whatever was computed before, in any thread.
    """
    global _PATTERN
    if len(_PATTERN) < n:
        size = max(1024, 1 << (n - 1).bit_length())
        _PATTERN = np.random.default_rng(_PERTURBATION_SEED).uniform(-1.0, 1.0, (size, 3))
    return _PATTERN[:n]


def _spans_3d(points: np.ndarray) -> bool:
    """True when ``(N, 3)`` finite points are not all (to 1e-9 relative) on a plane or line."""
    if len(points) < 4 or not np.isfinite(points).all():
        return False
    sv = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return bool(sv[0] > 0.0 and sv[-1] > PERTURBATION * sv[0])


def _unique_edges(
    simplices: list[np.ndarray], frames: np.ndarray, n_max: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unique edges ``(frame, a, b)`` (local indices, a < b) of the tetrahedra of many frames.

    Each tetrahedron's vertices are sorted so that its 6 slot pairs are already ordered; then
    duplicates are removed with a bitmap over ``(frame, a, b)``. Frames are taken in chunks so
    the bitmap stays within ``_BITMAP_BUDGET`` booleans. Output is sorted by (frame, a, b).
    """
    nn = n_max * n_max
    chunk = max(1, _BITMAP_BUDGET // max(nn, 1))
    itype = np.int32 if chunk * nn < 2**31 else np.int64
    out_t, out_a, out_b = [], [], []
    for c0 in range(0, len(simplices), chunk):
        simp = simplices[c0 : c0 + chunk]
        s = np.concatenate(simp).astype(itype, copy=False)
        s.sort(axis=1)
        base = np.arange(len(simp), dtype=itype) * itype(nn)
        base = np.repeat(base, [len(x) for x in simp])[:, None]
        code = (s[:, _EDGE_A] * itype(n_max) + s[:, _EDGE_B] + base).ravel()
        seen = np.zeros(len(simp) * nn, dtype=bool)
        seen[code] = True
        t, rest = np.divmod(np.flatnonzero(seen), nn)
        a, b = np.divmod(rest, n_max)
        out_t.append(frames[c0 : c0 + chunk][t])
        out_a.append(a)
        out_b.append(b)
    return np.concatenate(out_t), np.concatenate(out_a), np.concatenate(out_b)


def relation_sums(
    fp: FeaturePoints,
    simplices: list[np.ndarray],
    frames: np.ndarray,
    part_of_point: np.ndarray,
    column_of_pair: np.ndarray,
) -> np.ndarray:
    """``(T, K)`` sums of conn over the mesh edges joining each column's two parts.

    ``simplices[k]`` are the tetrahedra of frame ``frames[k]`` (local point indices);
    ``part_of_point`` maps a point to its global part (-1: none); ``column_of_pair[i, j]`` is the
    output column of the unordered part pair ``i < j`` (-1: not an output).
    """
    T = fp.n_frames
    K = int(column_of_pair.max()) + 1 if column_of_pair.size else 0
    out = np.zeros((T, K))
    if not simplices or K == 0:
        return out
    n_max = int(np.diff(fp.offsets).max())
    t, a, b = _unique_edges(simplices, frames, n_max)
    ga, gb = fp.offsets[t] + a, fp.offsets[t] + b
    qa, qb = part_of_point[ga], part_of_point[gb]
    col = column_of_pair[np.minimum(qa, qb), np.maximum(qa, qb)]
    keep = (qa >= 0) & (qb >= 0) & (col >= 0)
    t, ga, gb, col = t[keep], ga[keep], gb[keep], col[keep]
    d = fp.points[ga] - fp.points[gb]
    length = np.sqrt(np.einsum("ki,ki->k", d, d))
    w = 1.0 / np.maximum(length, MIN_EDGE_M)
    out += np.bincount(t * K + col, weights=w, minlength=T * K).reshape(T, K)
    return out


def _tetrahedralise_frames(fp: FeaturePoints, stats: SrbpStats
                           ) -> tuple[list[np.ndarray], np.ndarray]:
    """The tetrahedra of every valid frame's feature points (local point indices) and the
    frames they belong to; frames that fail are recorded in ``stats``."""
    simplices: list[np.ndarray] = []
    done: list[int] = []
    for t in range(fp.n_frames):
        if not fp.valid[t]:
            stats.failed.append(t)
            continue
        simp, joggled = tetrahedralise(fp.points[fp.offsets[t] : fp.offsets[t + 1]])
        if joggled:
            stats.joggled.append(t)
        if simp is None:
            stats.failed.append(t)
            continue
        simplices.append(simp)
        done.append(t)
    return simplices, np.array(done, dtype=np.int64)


def srbp(
    pos: np.ndarray,
    topology: Topology,
    step: float = DEFAULT_STEP,
    level: str = "limb",
    pairs: str = "inter",
    persons: Sequence[str] | None = None,
    stats: SrbpStats | None = None,
) -> tuple[np.ndarray, list[str]]:
    """SRBP features of every frame.

    Parameters
    ----------
    pos:
        ``(T, P, J, 3)`` joint positions, metres, all people in one world frame.
    topology:
        the skeleton (bones, limb groups).
    step:
        feature-point spacing along a bone, metres (``n = max(1, ceil(L / step))`` per bone).
    level:
        ``"limb"`` (parts = limb groups) or ``"body"`` (parts = bones).
    pairs:
        ``"inter"`` (parts of different people), ``"intra"`` (distinct parts of one person) or
        ``"all"`` (inter, then intra); see :func:`part_pairs` for the order.
    persons:
        ``P`` person labels for the column names (default ``A, B, ...``).
    stats:
        if given, filled with the frames that were joggled or left NaN (:class:`SrbpStats`).

    Any number of people ``P >= 1``: ``inter`` has one block of columns per person pair
    X < Y (A~B, A~C, B~C for three), ``intra`` one block per person; ``inter`` with one person
    raises :class:`~srbp.errors.ConfigError` (see :func:`check_people`).

    Returns
    -------
    values:
        ``(T, K)`` float64, 1/m per point (sum of inverse edge lengths over the number of feature
        points of the two parts); NaN rows for frames that could not be tetrahedralised.
    columns:
        ``K`` names ``"<person>.<part>~<person>.<part>"``: two people give 36 (limb, inter),
        196 (body, inter), 15 per person (limb, intra); ``h`` people ``36 * h * (h - 1) / 2``
        (limb, inter) with kinect15.
    """
    if np.ndim(pos) == 4:
        check_people(np.shape(pos)[1], pairs)
    fp = sample_points(pos, topology, step)
    T, P, B = fp.counts.shape
    labels = person_labels(P, persons)
    names = part_names(topology, level)
    Q = len(names)
    pob = part_of_bone(topology, level)
    gpart = np.where(pob[None, :] >= 0, np.arange(P)[:, None] * Q + pob[None, :], -1).ravel()
    part_of_point = gpart[fp.bone]
    pp = part_pairs(P, Q, pairs)
    column_of_pair = np.full((P * Q, P * Q), -1, dtype=np.int64)
    column_of_pair[np.minimum(pp[:, 0], pp[:, 1]), np.maximum(pp[:, 0], pp[:, 1])] = np.arange(
        len(pp)
    )
    # points per part per frame: (T, P * Q)
    onehot = np.zeros((P * B, P * Q))
    has = gpart >= 0
    onehot[np.flatnonzero(has), gpart[has]] = 1.0
    n_part = fp.counts.reshape(T, P * B).astype(np.float64) @ onehot

    stats = SrbpStats() if stats is None else stats
    stats.n_frames = T
    simplices, done = _tetrahedralise_frames(fp, stats)
    sums = relation_sums(fp, simplices, done, part_of_point, column_of_pair)
    with np.errstate(invalid="ignore", divide="ignore"):
        values = sums / (n_part[:, pp[:, 0]] + n_part[:, pp[:, 1]])
    values[stats.failed] = np.nan
    if stats.joggled:
        log.debug("SRBP: %d frame(s) tetrahedralised with joggled input", len(stats.joggled))
    return values, srbp_columns(topology, labels, level, pairs)
