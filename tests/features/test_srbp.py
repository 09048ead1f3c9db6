"""SRBP: hand-computed meshes, brute force, invariances, degenerate frames, columns."""

import itertools

import numpy as np
import pytest
from scipy.spatial import Delaunay

from srbp.errors import InputError
from srbp.features import sample_points, srbp
from srbp.features.relations import SrbpStats, tetrahedralise

from .scenes import KINECT, chain_through_midpoints, chain_topology, random_rotation, scene

CHAIN = chain_topology()


def brute_force(pos, topology, step, level, pairs):
    """Independent per-frame reference for the edge stage: Python loops over the simplices of
    the package's mesh (:func:`tetrahedralise`, checked against plain Qhull below)."""
    T, P = pos.shape[:2]
    fp = sample_points(pos, topology, step)
    names = topology.bone_names if level == "body" else topology.limb_names
    part = np.arange(topology.n_bones) if level == "body" else topology.limb_of_bone
    Q = len(names)
    wanted = []
    if pairs in ("inter", "all"):
        wanted += [
            ((x, i), (y, j))
            for x in range(P)
            for y in range(x + 1, P)
            for i in range(Q)
            for j in range(Q)
        ]
    if pairs in ("intra", "all"):
        wanted += [((x, i), (x, j)) for x in range(P) for i in range(Q) for j in range(i + 1, Q)]
    out = np.zeros((T, len(wanted)))
    for t in range(T):
        pts = fp.points[fp.offsets[t] : fp.offsets[t + 1]]
        gb = fp.bone[fp.offsets[t] : fp.offsets[t + 1]]
        owner = [(int(b) // topology.n_bones, int(part[b % topology.n_bones])) for b in gb]
        edges = set()
        for simplex in tetrahedralise(pts)[0]:
            for a, b in itertools.combinations(sorted(simplex), 2):
                edges.add((a, b))
        acc: dict = {}
        for a, b in edges:
            key = frozenset((owner[a], owner[b]))
            acc[key] = acc.get(key, 0.0) + 1.0 / max(np.linalg.norm(pts[a] - pts[b]), 0.001)
        count: dict = {}
        for o in owner:
            count[o] = count.get(o, 0) + 1
        for k, (u, v) in enumerate(wanted):
            out[t, k] = acc.get(frozenset((u, v)), 0.0) / (count[u] + count[v])
    return out


def moment_curve_scene():
    """Two chain people whose 6 bone midpoints lie on the moment curve (t, t^2, t^3).

    Points on the moment curve are in convex position and *neighbourly*: every pair is a hull
    edge, so the Delaunay mesh of the 6 feature points is the complete graph K6.
    """
    ts = np.array([-1.0, -0.6, -0.2, 0.3, 0.7, 1.1])
    mids = np.stack([ts, ts**2, ts**3], axis=1)
    a = chain_through_midpoints([-1.2, 0.5, 0.0], mids[:3])
    b = chain_through_midpoints([0.1, 0.3, 0.2], mids[3:])
    return np.stack([a, b])[None], mids  # (1, 2, 4, 3)


def test_moment_curve_mesh_is_complete_graph():
    pos, mids = moment_curve_scene()
    fp = sample_points(pos, CHAIN, step=10.0)
    np.testing.assert_allclose(fp.points, mids, atol=1e-12)  # one point per bone, at midpoints
    edges = {
        tuple(sorted(e))
        for s in Delaunay(fp.points).simplices
        for e in itertools.combinations(s, 2)
    }
    assert edges == set(itertools.combinations(range(6), 2))


def test_moment_curve_hand_computed_values():
    pos, m = moment_curve_scene()

    def inv(i, j):
        return 1.0 / np.linalg.norm(m[i] - m[j])

    body, cols = srbp(pos, CHAIN, step=10.0, level="body", pairs="inter")
    assert cols[0] == "A.a-b~B.a-b" and len(cols) == 9
    np.testing.assert_allclose(
        body[0], [inv(i, 3 + j) / 2 for i in range(3) for j in range(3)], rtol=1e-12
    )
    limb, cols = srbp(pos, CHAIN, step=10.0, level="limb", pairs="all")
    assert cols == [
        "A.top~B.top",
        "A.top~B.rest",
        "A.rest~B.top",
        "A.rest~B.rest",
        "A.top~A.rest",
        "B.top~B.rest",
    ]
    expected = [
        inv(0, 3) / 2,
        (inv(0, 4) + inv(0, 5)) / 3,
        (inv(1, 3) + inv(2, 3)) / 3,
        (inv(1, 4) + inv(1, 5) + inv(2, 4) + inv(2, 5)) / 4,
        (inv(0, 1) + inv(0, 2)) / 3,  # the edge 1-2 is inside "rest": not a relation
        (inv(3, 4) + inv(3, 5)) / 3,
    ]
    np.testing.assert_allclose(limb[0], expected, rtol=1e-12)


@pytest.mark.parametrize(
    ("level", "pairs"), [("limb", "inter"), ("body", "all"), ("limb", "intra")]
)
def test_matches_brute_force_on_skeletons(level, pairs):
    pos = scene(np.random.default_rng(7), n_frames=3)
    got, _ = srbp(pos, KINECT, 0.09, level, pairs)
    want = brute_force(pos, KINECT, 0.09, level, pairs)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)
    assert (got > 0).any() and (got == 0).any()  # a real mesh: some parts touch, some do not


def test_column_counts():
    pos = scene(np.random.default_rng(8), n_frames=2)
    assert srbp(pos, KINECT, level="limb", pairs="inter")[0].shape == (2, 36)
    assert srbp(pos, KINECT, level="body", pairs="inter")[0].shape == (2, 196)
    v, cols = srbp(pos, KINECT, level="limb", pairs="intra")
    assert v.shape == (2, 30) and cols[0] == "A.head~A.torso" and cols[15] == "B.head~B.torso"
    v, cols = srbp(pos, KINECT, level="limb", pairs="all")
    assert v.shape == (2, 66) and cols[:2] == ["A.head~B.head", "A.head~B.torso"]
    assert "A.r_arm~B.head" in cols
    _, cols = srbp(pos, KINECT, level="body")
    assert cols[4] == "A.neck-head~B.l_elbow-l_hand"


def test_three_people():
    pos = scene(np.random.default_rng(9), n_frames=2, n_persons=3)
    v, cols = srbp(pos, KINECT)
    assert v.shape == (2, 3 * 36)
    assert cols[36] == "A.head~C.head" and cols[72] == "B.head~C.head"
    np.testing.assert_allclose(v, brute_force(pos, KINECT, 0.09, "limb", "inter"), rtol=1e-12)


def test_invariant_to_rigid_motion_of_scene():
    """Inter-person relations do not change under a rigid motion of the whole scene.

    (Intra-person relations of bones that share a joint can: the collinear feature points make
    Qhull's triangulation of those neighbourhoods a rounding-dependent tie; see relations.py.)
    """
    rng = np.random.default_rng(10)
    pos = scene(rng, n_frames=4)
    moved = pos @ random_rotation(rng).T + np.array([3.0, -1.0, 7.5])
    for level in ("limb", "body"):
        a, _ = srbp(pos, KINECT, level=level, pairs="inter")
        b, _ = srbp(moved, KINECT, level=level, pairs="inter")
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)
        assert (a > 0).sum() > 10


@pytest.mark.parametrize(("s", "pairs"), [(2.0, "all"), (0.37, "inter")])
def test_scales_as_inverse_of_scene_scale(s, pairs):
    """Scaling the scene by s with step scaled by s keeps the mesh: SRBP scales as 1/s.

    s = 2 scales every float exactly, so even the rounding-dependent intra ties are kept.
    """
    pos = scene(np.random.default_rng(11), n_frames=3)
    a, _ = srbp(pos, KINECT, step=0.09, level="body", pairs=pairs)
    b, _ = srbp(pos * s, KINECT, step=0.09 * s, level="body", pairs=pairs)
    np.testing.assert_allclose(b, a / s, rtol=1e-9, atol=1e-12)
    # the step matters: keeping it fixed changes the point counts and the values
    c, _ = srbp(pos * s, KINECT, step=0.09, level="body", pairs=pairs)
    assert not np.allclose(c, a / s)


def test_coplanar_frame_is_joggled():
    pos = scene(np.random.default_rng(12), n_frames=2)
    pos[1, :, :, 2] = 2.0  # every joint of frame 1 in the plane z = 2
    stats = SrbpStats()
    values, _ = srbp(pos, KINECT, stats=stats)
    assert stats.joggled == [1] and stats.failed == []
    assert np.isfinite(values).all() and (values[1] > 0).any()


def test_nan_input_gives_nan_row():
    pos = scene(np.random.default_rng(13), n_frames=3)
    pos[2, 1, 7, 0] = np.nan
    stats = SrbpStats()
    values, _ = srbp(pos, KINECT, stats=stats)
    assert stats.failed == [2]
    assert np.isnan(values[2]).all() and np.isfinite(values[:2]).all()


def test_too_few_points_gives_nan():
    one_bone = chain_topology()
    pos = np.zeros((1, 1, 4, 3))
    pos[0, 0, :, 0] = [0.0, 0.05, 0.1, 0.15]  # 3 points, collinear: cannot be joggled to 3D
    stats = SrbpStats()
    values, _ = srbp(pos, one_bone, step=1.0, pairs="intra", stats=stats)
    assert stats.failed == [0] and np.isnan(values).all()


def test_deterministic():
    pos = scene(np.random.default_rng(14), n_frames=4)
    a, _ = srbp(pos, KINECT, level="body")
    b, _ = srbp(pos.copy(), KINECT, level="body")
    assert np.array_equal(a, b)


def test_bad_arguments():
    pos = scene(np.random.default_rng(15), n_frames=1)
    with pytest.raises(InputError, match="level"):
        srbp(pos, KINECT, level="joint")
    with pytest.raises(InputError, match="pairs"):
        srbp(pos, KINECT, pairs="cross")
    with pytest.raises(InputError, match="step"):
        srbp(pos, KINECT, step=0.0)


def test_perturbed_mesh_is_qhulls_delaunay_in_general_position():
    rng = np.random.default_rng(11)
    for n in (5, 40, 300):
        pts = rng.normal(size=(n, 3))
        got, joggled = tetrahedralise(pts)
        want = Delaunay(pts).simplices
        assert not joggled
        assert {tuple(sorted(s)) for s in got} == {tuple(sorted(s)) for s in want}


def test_perturbed_mesh_is_deterministic_and_keeps_inter_person_relations():
    pos = scene(np.random.default_rng(12), n_frames=6)
    fp = sample_points(pos, KINECT, 0.05)
    pts = fp.points[fp.offsets[0] : fp.offsets[1]]
    np.testing.assert_array_equal(tetrahedralise(pts)[0], tetrahedralise(pts.copy())[0])
    got, _ = srbp(pos, KINECT, 0.05, "body", "inter")
    plain = brute_force_plain_qhull(pos, KINECT, 0.05)
    np.testing.assert_allclose(got, plain, rtol=1e-12, atol=0)


def brute_force_plain_qhull(pos, topology, step):
    """Body-level inter-person values from unperturbed Qhull meshes."""
    T, P = pos.shape[:2]
    fp = sample_points(pos, topology, step)
    B = topology.n_bones
    out = np.zeros((T, B * B))
    for t in range(T):
        pts = fp.points[fp.offsets[t] : fp.offsets[t + 1]]
        gb = fp.bone[fp.offsets[t] : fp.offsets[t + 1]]
        n = np.bincount(gb, minlength=P * B)
        edges = {tuple(sorted(e)) for s in Delaunay(pts).simplices
                 for e in itertools.combinations(s, 2)}
        for a, b in edges:
            x, y = sorted((int(gb[a]), int(gb[b])))
            if x < B <= y:
                w = 1.0 / max(np.linalg.norm(pts[a] - pts[b]), 0.001)
                out[t, x * B + (y - B)] += w / (n[x] + n[y])
    return out


def test_perturbation_pattern_depends_on_the_index_only():
    from srbp.features import relations

    small = relations.perturbation_pattern(7).copy()
    big = relations.perturbation_pattern(5000)  # grows the cache
    np.testing.assert_array_equal(big[:7], small)
    fresh = np.random.default_rng(relations._PERTURBATION_SEED).uniform(-1.0, 1.0, (7, 3))
    np.testing.assert_array_equal(small, fresh)
    assert np.abs(big).max() < 1.0
