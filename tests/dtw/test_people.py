"""People unordered: column permutations from feature names, and the permutation-invariant DTW.

The mapping is proved on real SBU feature files: the features of the captures with their people
exchanged (positions permuted, features recomputed) must equal the stored features with their
columns permuted. The DTW is checked against brute force over permutations with dtaidistance.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from dtaidistance import dtw_ndim

from srbp.datasets.sbu import read_group
from srbp.dtw import cross_distances, distance_matrix
from srbp.dtw.people import (
    PeopleSpec,
    column_permutation,
    inverse_indices,
    person_permutations,
    persons_of,
    representation_permutations,
)
from srbp.errors import DTWInputError
from srbp.features.extract import extract_group
from srbp.features.featuresets import FeatureSpec, compute
from srbp.features.jd import jd_columns
from srbp.features.relations import srbp_columns
from srbp.frames import read_captures, write_frames
from srbp.topology import load
from tests.dtw.conftest import walks

KINECT = load("kinect15")
SPECS = {
    "rp": {"kind": "rp"},
    "jd": {"kind": "jd"},
    "jd_vel": {"kind": "jd", "velocity": True},
    "srbp_limb": {"kind": "srbp", "level": "limb", "pairs": "inter"},
    "srbp_body": {"kind": "srbp", "level": "body", "pairs": "inter"},
    "srbp_limb_all": {"kind": "srbp", "level": "limb", "pairs": "all"},
    "srbp_body_intra": {"kind": "srbp", "level": "body", "pairs": "intra"},
}


# ----------------------------------------------------------------------------- names
def test_inter_pair_is_reordered_under_the_swap() -> None:
    cols = srbp_columns(KINECT, ("A", "B"), "limb", "inter")
    perm = column_permutation(cols, ("A", "B"), ("B", "A"))
    # A.r_arm~B.head takes the reference's B.r_arm~A.head, stored as A.head~B.r_arm
    assert cols[perm[cols.index("A.r_arm~B.head")]] == "A.head~B.r_arm"
    assert cols[perm[cols.index("A.head~B.head")]] == "A.head~B.head"
    jd = jd_columns(KINECT, ("A", "B"))
    p = column_permutation(jd, ("A", "B"), ("B", "A"))
    assert jd[p[jd.index("A.head~B.neck")]] == "A.neck~B.head"
    assert jd[p[jd.index("A.head~A.neck")]] == "B.head~B.neck"
    assert jd[p[jd.index("B.l_hand~B.r_foot")]] == "A.l_hand~A.r_foot"
    vel = [f"d({c})" for c in jd]
    assert np.array_equal(column_permutation(vel, ("A", "B"), ("B", "A")), p)
    rp = [f"{q}.neck-head.{a}" for q in "AB" for a in "xyz"]
    assert [rp[i] for i in column_permutation(rp, ("A", "B"), ("B", "A"))] == [
        "B.neck-head.x", "B.neck-head.y", "B.neck-head.z",
        "A.neck-head.x", "A.neck-head.y", "A.neck-head.z"]  # fmt: skip


def test_person_permutations_and_groups() -> None:
    assert person_permutations(("A", "B")) == [("A", "B"), ("B", "A")]
    assert person_permutations(("A", "B"), None) == [("A", "B")]
    three = person_permutations(("A", "B", "C"))
    assert len(three) == 6 and three[0] == ("A", "B", "C")
    assert set(three) == set(itertools.permutations("ABC"))
    grouped = person_permutations(("A", "B", "C"), PeopleSpec.parse([["A", "B"], ["C"]]))
    assert grouped == [("A", "B", "C"), ("B", "A", "C")]
    assert PeopleSpec.parse("ordered") is None
    with pytest.raises(DTWInputError):
        PeopleSpec.parse("sideways")
    with pytest.raises(DTWInputError):
        PeopleSpec.parse([["A", "B"], ["B"]])


def test_three_people_permutations_form_a_group() -> None:
    cols = jd_columns(KINECT, ("A", "B", "C"))
    perms, _, persons = representation_permutations([cols])
    assert persons == ("A", "B", "C") and perms.shape == (6, len(cols))
    inv = inverse_indices(perms)
    for k, p in enumerate(perms):
        assert np.array_equal(p[perms[inv[k]]], np.arange(len(cols)))
    # composition closes: every product of two rows is a row
    rows = {tuple(p) for p in perms.tolist()}
    for a in perms:
        for b in perms:
            assert tuple(a[b].tolist()) in rows


def test_joined_blocks_are_permuted_within_themselves() -> None:
    rp = [f"{q}.neck-head.x" for q in "AB"]
    jd = ["A.head~B.head", "A.head~A.neck", "B.head~B.neck"]
    perms, _, _ = representation_permutations([rp, jd, [f"d({c})" for c in jd]])
    assert perms[1].tolist() == [1, 0, 2, 4, 3, 5, 7, 6]


def test_missing_counterpart_is_a_clear_error() -> None:
    with pytest.raises(DTWInputError, match="no counterpart"):
        column_permutation(["A.head~B.neck", "A.head~A.neck"], ("A", "B"), ("B", "A"))
    with pytest.raises(DTWInputError, match="different people"):
        representation_permutations([["A.x.x", "B.x.x"], ["A.x.x"]])
    assert persons_of(["d(A.head~C.neck)", "B.neck-head.x"]) == ("A", "B", "C")


# ----------------------------------------------------------------------------- real features
@pytest.fixture(scope="module")
def sbu_features(tmp_path_factory: pytest.TempPathFactory, sbu_root: Path):
    """Real SBU set s01s02: its frames file and one feature file per feature set."""
    root = tmp_path_factory.mktemp("people")
    caps = read_group(sbu_root / "s01s02")
    frames = write_frames(caps, root / "s01s02.parquet", KINECT)
    files = {}
    for name, spec in SPECS.items():
        files[name] = root / f"{name}.parquet"
        extract_group(frames, files[name], name, spec)
    return frames, files


def _read(path: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    t = pq.read_table(path).to_pandas()
    cols = [c for c in t.columns if c not in ("sequence_id", "frame")]
    out = {sid: g.sort_values("frame")[cols].to_numpy(np.float64)
           for sid, g in t.groupby("sequence_id", observed=True)}
    return cols, out


@pytest.mark.parametrize("name", sorted(SPECS))
def test_permuted_columns_equal_features_of_exchanged_people(sbu_features, name) -> None:
    frames, files = sbu_features
    cols, stored = _read(files[name])
    perms, roles, persons = representation_permutations([cols])
    assert roles == [("A", "B"), ("B", "A")] and persons == ("A", "B")
    spec = FeatureSpec.from_dict(SPECS[name])
    inter = np.array([len({s.split(".")[0] for s in c.strip("d()").split("~")}) == 2
                      for c in cols])
    per_person = not any("~" in c for c in cols)
    agree, n_frames = np.zeros(len(cols)), 0
    for cap in read_captures(frames):
        swapped = cap.positions[:, ::-1].astype(np.float64)  # person A <-> person B
        recomputed, rcols, _ = compute(spec, swapped, KINECT, cap.persons)
        assert rcols == cols
        permuted = stored[cap.sequence_id][:, perms[1]]
        close = np.isclose(permuted, recomputed, rtol=1e-9, atol=1e-12)
        if per_person or name.startswith("jd"):
            assert close.all(), f"{cap.sequence_id}: {np.array(cols)[~close.all(0)][:3]}"
        else:
            # inter-person SRBP is exact; intra-person SRBP depends on the tie-break among
            # equally valid tetrahedralisations of collinear points (see srbp.features
            # .relations), which the person order moves in some frames
            assert close[:, inter].all(), cap.sequence_id
        agree += close.sum(axis=0)
        n_frames += len(close)
    assert agree.min() / n_frames > 0.6, f"{name}: a column agrees in too few frames"
    # the identity mapping would not do (the test can fail)
    ident_ok = np.isclose(
        np.vstack([stored[c.sequence_id] for c in read_captures(frames)]),
        np.vstack([compute(spec, c.positions[:, ::-1].astype(np.float64), KINECT,
                           c.persons)[0] for c in read_captures(frames)]),
        rtol=1e-9, atol=1e-12).all(axis=0)
    assert not ident_ok.all()


# ----------------------------------------------------------------------------- exact DTW
def _brute(queries, refs, perms, window=None, symmetric=False):
    D = np.full((len(queries), len(refs)), np.inf)
    W = np.zeros(D.shape, dtype=int)
    for i, a in enumerate(queries):
        for j, b in enumerate(refs):
            for k, p in enumerate(perms):
                v = dtw_ndim.distance_fast(a, np.ascontiguousarray(b[:, p]), window=window)
                if v < D[i, j]:
                    D[i, j], W[i, j] = v, k
    if symmetric:
        np.fill_diagonal(D, 0.0)
        np.fill_diagonal(W, 0)
    return D, W


@pytest.mark.parametrize("window", [None, 4])
def test_unordered_matrix_equals_brute_force_two_people(window) -> None:
    rng = np.random.default_rng(3)
    cols = srbp_columns(KINECT, ("A", "B"), "limb", "all")
    perms, _, _ = representation_permutations([cols])
    seqs = walks(rng, 14, len(cols), lo=6, hi=30)
    # a few references that are exact people-swaps of others (the swap must win, distance 0)
    seqs[5] = np.ascontiguousarray(seqs[2][:, perms[1]])
    D, W = distance_matrix(seqs, window=window, perms=perms, return_permutation=True)
    B, BW = _brute(seqs, seqs, perms, window, symmetric=True)
    rel = np.abs(D - B) / np.maximum(B, 1e-300)
    assert rel[B > 0].max() <= 1e-9
    assert D[2, 5] == pytest.approx(0.0, abs=1e-6) and W[2, 5] == 1 and W[5, 2] == 1
    swap_only, _ = _brute(seqs, seqs, perms[1:], window)
    ident_only, _ = _brute(seqs, seqs, perms[:1], window)
    clear = np.abs(swap_only - ident_only) > 1e-9 * B  # no near-tie
    np.fill_diagonal(clear, True)
    assert np.array_equal(W[clear], BW[clear])
    assert np.array_equal(D, D.T)
    ordered = distance_matrix(seqs, window=window)
    assert (ordered * (1 + 1e-12) >= D).all()
    assert (W == 1).any() and (W == 0).any()


def test_unordered_cross_distances_three_people_and_groups() -> None:
    rng = np.random.default_rng(5)
    cols = srbp_columns(KINECT, ("A", "B", "C"), "limb", "all")
    for people in (PeopleSpec(), PeopleSpec.parse([["A", "C"]])):
        perms, roles, _ = representation_permutations([cols], people)
        q = walks(rng, 4, len(cols), lo=5, hi=14)
        r = walks(rng, 6, len(cols), lo=5, hi=14)
        C, CW = cross_distances(q, r, perms=perms, return_permutation=True)
        B, BW = _brute(q, r, perms)
        assert np.max(np.abs(C - B) / B) <= 1e-9
        assert np.array_equal(CW, BW)
    assert len(roles) == 2


def test_perm_argument_checks() -> None:
    seqs = [np.ones((3, 2)), np.zeros((4, 2))]
    with pytest.raises(DTWInputError, match="identity"):
        distance_matrix(seqs, perms=np.array([[1, 0]]))
    with pytest.raises(DTWInputError):
        distance_matrix(seqs, perms=np.array([[0, 1], [0, 0]]))
    with pytest.raises(ValueError):
        distance_matrix(seqs, return_permutation=True)
