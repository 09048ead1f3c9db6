"""The embedded synthetic dataset: structure, determinism, kinematics and class signal."""

from __future__ import annotations

import re
from collections import Counter, defaultdict

import numpy as np
import pytest

from srbp.datasets import sbu
from srbp.datasets import synthetic as syn
from srbp.datasets.classes import SBU_CLASSES
from srbp.errors import ConfigError
from srbp.frames import Capture, captures_to_table
from srbp.topology import load

TOPO = load("kinect15")
J = TOPO.joint_index
HANDS = [J("l_hand"), J("r_hand")]


@pytest.fixture(scope="module")
def clean() -> list[Capture]:
    """Every sequence of the default dataset, without joint noise."""
    cfg = syn.SyntheticSettings(noise_m=0.0)
    return [c for g in syn.groups(cfg) for c in syn.generate_group(g, cfg)]


def _root(c: Capture) -> np.ndarray:
    """``(T, 2, 3)`` mid-hip of each person."""
    return c.positions[:, :, TOPO.root_index].astype(np.float64).mean(axis=2)


def _apart(c: Capture) -> np.ndarray:
    """``(T,)`` horizontal distance between the two roots (X, Z; Y is up)."""
    r = _root(c)
    return np.linalg.norm((r[:, 0] - r[:, 1])[:, [0, 2]], axis=1)


def _hand_gap(c: Capture) -> float:
    """Smallest distance between a hand of A and a hand of B over the sequence."""
    p = c.positions.astype(np.float64)
    a, b = p[:, 0, HANDS], p[:, 1, HANDS]
    return float(np.linalg.norm(a[:, :, None] - b[:, None], axis=-1).min())


# ---------------------------------------------------------------------- sets and folds
def test_default_sets_mimic_sbu() -> None:
    cfg = syn.SyntheticSettings()
    groups = syn.groups(cfg)
    assert len(groups) == 21
    assert groups == sorted(groups)
    assert {g.replace("p", "s") for g in groups} == set(sbu.fold_map())
    for g in groups:
        a, b = re.fullmatch(r"(p\d\d)(p\d\d)", g).groups()
        assert a != b


def test_more_participants_and_sets() -> None:
    assert len(syn.groups(syn.SyntheticSettings(n_participants=9))) == 72  # all ordered pairs
    assert len(syn.groups(syn.SyntheticSettings(n_participants=3))) == 5  # SBU's among p01..p03
    cfg = syn.SyntheticSettings(n_participants=8, n_sets=50)
    groups = syn.groups(cfg)
    assert len(groups) == len(set(groups)) == 50
    # the default sets come first in the fixed order
    assert set(syn.groups(syn.SyntheticSettings())) <= set(groups)
    with pytest.raises(ConfigError, match="n_sets"):
        syn.SyntheticSettings(n_participants=7, n_sets=43)


@pytest.mark.parametrize("n_sets", [None, 5, 12, 50])
def test_folds_cover_every_group_once_balanced(n_sets: int | None) -> None:
    cfg = syn.SyntheticSettings(n_participants=8, n_sets=n_sets)
    fold = syn.fold_map(cfg)
    assert sorted(fold) == syn.groups(cfg)
    sizes = Counter(fold.values())
    assert set(sizes) == {1, 2, 3, 4, 5}
    assert max(sizes.values()) - min(sizes.values()) <= 1


def test_folds_are_deterministic_and_stable_when_sets_are_added() -> None:
    small, large = syn.SyntheticSettings(), syn.SyntheticSettings(n_participants=9, n_sets=60)
    assert syn.fold_map(small) == syn.fold_map(syn.SyntheticSettings())
    assert Counter(syn.fold_map(small).values()) == {1: 5, 2: 4, 3: 4, 4: 4, 5: 4}
    big = syn.fold_map(large)
    assert all(big[g] == f for g, f in syn.fold_map(small).items())


def test_participant_sizes() -> None:
    sizes = syn.participant_sizes(syn.SyntheticSettings())
    assert list(sizes) == [f"p{k:02d}" for k in range(1, 8)]
    assert all(1.5 <= h <= 1.95 for h in sizes.values())
    assert len(set(sizes.values())) == 7
    more = syn.participant_sizes(syn.SyntheticSettings(n_participants=40))
    assert all(more[p] == h for p, h in sizes.items())
    assert all(1.5 <= h <= 1.95 for h in more.values())
    assert syn.participant_sizes(syn.SyntheticSettings(seed=1)) != sizes


# ---------------------------------------------------------------------- config
def test_settings_from_options() -> None:
    assert syn.SyntheticSettings.from_options({}) == syn.SyntheticSettings()
    assert syn.SyntheticSettings.from_options(None) == syn.SyntheticSettings()
    cfg = syn.SyntheticSettings.from_options({"seed": 3, "noise_m": 0, "n_sets": None})
    assert cfg == syn.SyntheticSettings(seed=3, noise_m=0.0)
    with pytest.raises(ConfigError, match="unknown setting"):
        syn.SyntheticSettings.from_options({"seeed": 1})
    with pytest.raises(ConfigError, match="must be a number"):
        syn.SyntheticSettings.from_options({"seed": "x"})
    for bad in (
        {"min_frames": 30, "max_frames": 20},
        {"noise_m": -1},
        {"n_participants": 1},
        {"sequences_per_class": 0},
        {"fps": 0},
    ):
        with pytest.raises(ConfigError):
            syn.SyntheticSettings.from_options(bad)


@pytest.mark.parametrize("group", ["p01p01", "p00p02", "s01s02", "p1p2", "p01p02x", ""])
def test_malformed_group_is_a_config_error(group: str) -> None:
    with pytest.raises(ConfigError, match="unknown group"):
        syn.generate_group(group, syn.SyntheticSettings())


def test_group_content_does_not_depend_on_the_listing() -> None:
    """p01p08 is not among the 21 default sets, yet generates as it does with 8 participants."""
    small = syn.SyntheticSettings()
    large = syn.SyntheticSettings(n_participants=8)
    assert "p01p08" not in syn.groups(small) and "p01p08" in syn.groups(large)
    a, b = syn.generate_group("p01p08", small), syn.generate_group("p01p08", large)
    assert [c.sequence_id for c in a] == [c.sequence_id for c in b]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.positions, y.positions)


# ---------------------------------------------------------------------- determinism
def test_same_config_gives_identical_positions() -> None:
    cfg = syn.SyntheticSettings(sequences_per_class=2)
    first, again = syn.generate_group("p05p03", cfg), syn.generate_group("p05p03", cfg)
    for a, b in zip(first, again, strict=True):
        assert a.sequence_id == b.sequence_id
        assert a.positions.tobytes() == b.positions.tobytes()
        assert a.checksum == b.checksum
    other_seed = syn.generate_group("p05p03", syn.SyntheticSettings(seed=1, sequences_per_class=2))
    assert not np.array_equal(first[0].positions[:5], other_seed[0].positions[:5])


def test_group_does_not_depend_on_other_groups() -> None:
    alone = syn.generate_group("p02p06", syn.SyntheticSettings())
    among = syn.generate_group("p02p06", syn.SyntheticSettings(n_participants=12, n_sets=100))
    assert [c.checksum for c in alone] == [c.checksum for c in among]
    for a, b in zip(alone, among, strict=True):
        assert np.array_equal(a.positions, b.positions)


def test_adding_repeats_keeps_existing_sequences() -> None:
    one = syn.generate_group("p07p01", syn.SyntheticSettings())
    three = {
        c.sequence_id: c
        for c in syn.generate_group("p07p01", syn.SyntheticSettings(sequences_per_class=3))
    }
    for c in one:
        np.testing.assert_allclose(c.positions, three[c.sequence_id].positions, atol=1e-6)


# ---------------------------------------------------------------------- content
def test_captures_of_a_group() -> None:
    cfg = syn.SyntheticSettings(seed=4, sequences_per_class=2)
    caps = syn.generate_group("p03p04", cfg)
    assert len(caps) == 16
    assert [c.label for c in caps] == [name for name in SBU_CLASSES for _ in range(2)]
    assert caps[0].sequence_id == "synthetic/p03p04/01/001"
    assert caps[3].sequence_id == "synthetic/p03p04/02/002"
    assert len({c.sequence_id for c in caps}) == 16
    for c in caps:
        assert c.dataset == "synthetic" and c.group == "p03p04"
        assert c.source == "synthetic:seed=4"
        assert c.persons == ("A", "B") and c.participants == ("p03", "p04")
        assert c.positions.dtype == np.float32 and c.positions.shape[1:] == (2, 15, 3)
        assert np.isfinite(c.positions).all()
        assert c.fps == 15.0
        np.testing.assert_array_equal(c.source_frames, np.arange(1, c.n_frames + 1))
    table = captures_to_table(caps, TOPO)
    assert table.num_rows == sum(c.n_frames for c in caps) * 2 * 15


def test_all_classes_present_with_frame_counts_in_range(clean: list[Capture]) -> None:
    assert len(clean) == 168
    assert Counter(c.label for c in clean) == {name: 21 for name in SBU_CLASSES}
    frames = [c.n_frames for c in clean]
    assert min(frames) >= 10 and max(frames) <= 46
    assert len(set(frames)) > 10  # durations vary
    cfg = syn.SyntheticSettings(min_frames=20, max_frames=24, fps=30.0, sequences_per_class=3)
    caps = syn.generate_group("p01p02", cfg)
    assert all(20 <= c.n_frames <= 24 for c in caps)
    assert all(c.fps == 30.0 for c in caps)


def test_either_person_acts(clean: list[Capture]) -> None:
    moved = Counter()
    for c in clean:
        if c.label == "approaching":
            r = _root(c)
            walked = np.linalg.norm((r[-1] - r[0])[:, [0, 2]], axis=1)
            moved[int(np.argmax(walked))] += 1
    assert moved[0] > 0 and moved[1] > 0


def test_bone_lengths_constant_per_person_and_plausible(clean: list[Capture]) -> None:
    lengths: dict[str, list[np.ndarray]] = defaultdict(list)
    for c in clean:
        p = c.positions.astype(np.float64)
        bones = np.linalg.norm(p[:, :, TOPO.child_index] - p[:, :, TOPO.parent_index], axis=-1)
        for k, who in enumerate(c.participants):
            lengths[who].append(bones[:, k])
    assert sorted(lengths) == [f"p{k:02d}" for k in range(1, 8)]
    medians = []
    for who, parts in lengths.items():
        b = np.concatenate(parts)  # every frame of every sequence the participant plays in
        assert b.std(axis=0).max() < 1e-5, who
        medians.append(np.median(b, axis=0))
    median = dict(zip(TOPO.bone_names, np.median(medians, axis=0), strict=True))
    assert 0.15 <= median["neck-head"] <= 0.30
    assert 0.35 <= median["l_hip-l_knee"] <= 0.50
    assert 0.35 <= median["r_knee-r_foot"] <= 0.50
    assert 0.22 <= median["r_shoulder-r_elbow"] <= 0.36
    # different participants have different bodies
    assert len({round(float(m[9]), 4) for m in medians}) == 7


def test_noise_is_gaussian_with_the_configured_size() -> None:
    quiet = syn.generate_group("p04p06", syn.SyntheticSettings(noise_m=0.0))
    noisy = syn.generate_group("p04p06", syn.SyntheticSettings(noise_m=0.02))
    diff = np.concatenate(
        [(b.positions - a.positions).ravel() for a, b in zip(quiet, noisy, strict=True)]
    )
    assert abs(diff.std() - 0.02) < 0.001 and abs(diff.mean()) < 0.001
    p = noisy[0].positions.astype(np.float64)
    bones = np.linalg.norm(p[:, :, TOPO.child_index] - p[:, :, TOPO.parent_index], axis=-1)
    assert bones.std(axis=0).max() < 0.05  # about sqrt(2) x noise


def test_people_stand_apart_upright_on_a_floor(clean: list[Capture]) -> None:
    for c in clean:
        assert _apart(c)[0] > 0.3, c.sequence_id
        p = c.positions
        feet = p[:, :, [J("l_foot"), J("r_foot")], 1].min(axis=2)
        assert np.ptp(feet) < 1e-4  # the lower ankle stays on the floor
        assert (p[:, :, J("head"), 1] > p[:, :, J("torso"), 1]).all()
        assert (p[:, :, :, 2] > 0.5).all()  # in front of the sensor


def test_class_signal(clean: list[Capture]) -> None:
    by_class: dict[str, list[Capture]] = defaultdict(list)
    for c in clean:
        by_class[c.label].append(c)
    for c in by_class["approaching"]:
        d = _apart(c)
        assert d[-1] < d[0] - 0.4, c.sequence_id
    for c in by_class["departing"]:
        d = _apart(c)
        assert d[-1] > d[0] + 0.4, c.sequence_id
    for c in by_class["hugging"]:
        assert _apart(c).min() < 0.5, c.sequence_id
    gap = {k: np.median([_hand_gap(c) for c in v]) for k, v in by_class.items()}
    assert gap["shaking_hands"] < 0.1
    assert gap["exchanging_object"] < 0.2
    for k in ("approaching", "departing", "kicking", "pushing", "punching"):
        assert gap[k] > max(gap["shaking_hands"], gap["exchanging_object"]) + 0.05, k
    # the actor's extremity comes close to the partner in kicking / punching / pushing
    for label, joints in (
        ("kicking", ["l_foot", "r_foot"]),
        ("punching", ["r_hand"]),
        ("pushing", ["l_hand", "r_hand"]),
    ):
        near = []
        for c in by_class[label]:
            p = c.positions.astype(np.float64)
            ext = p[:, :, [J(j) for j in joints]]  # (T, 2, k, 3)
            target = p[:, ::-1, [J("neck"), J("torso"), J("l_hip"), J("r_hip")]]
            dist = np.linalg.norm(
                ext[:, :, :, None, [0, 2]] - target[:, :, None, :, [0, 2]], axis=-1
            )
            near.append(dist.min())
        assert np.median(near) < 0.4, label


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_scale_smoke() -> None:
    cfg = syn.SyntheticSettings(n_participants=8, n_sets=50, sequences_per_class=20)
    groups = syn.groups(cfg)
    counts = [len(syn.generate_group(g, cfg)) for g in groups]
    assert len(groups) == 50 and sum(counts) == 50 * 20 * 8
