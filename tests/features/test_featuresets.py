"""Feature-set specs, digests and code versions."""

import pytest

from srbp.errors import ConfigError
from srbp.features import featuresets as fs
from srbp.features.featuresets import FeatureSpec, params_digest


def test_spec_defaults_and_round_trip():
    spec = FeatureSpec.from_dict({"kind": "srbp"})
    assert spec.params == {"level": "limb", "pairs": "inter", "step": 0.09}
    assert FeatureSpec.from_dict(spec.to_dict()) == spec
    assert FeatureSpec.from_dict({"kind": "rp"}).params == {}


def test_digest_is_stable_and_depends_on_parameters():
    d = params_digest({"kind": "srbp", "level": "limb", "pairs": "inter", "step": 0.09})
    assert d == params_digest({"kind": "srbp"})  # defaults spelled out or not
    assert d == params_digest({"step": 0.09, "pairs": "inter", "kind": "srbp", "level": "limb"})
    assert len(d) == 16 and int(d, 16) >= 0
    others = {
        params_digest({"kind": "srbp", "step": 0.1}),
        params_digest({"kind": "srbp", "level": "body"}),
        params_digest({"kind": "srbp", "pairs": "all"}),
        params_digest({"kind": "rp"}),
        params_digest({"kind": "jd"}),
    }
    assert d not in others and len(others) == 5


def test_digest_changes_with_code_version(monkeypatch):
    before = {k: params_digest({"kind": k}) for k in ("rp", "jd", "srbp")}
    monkeypatch.setitem(fs.CODE_VERSION, "jd", "2")
    after = {k: params_digest({"kind": k}) for k in ("rp", "jd", "srbp")}
    assert after["jd"] != before["jd"]
    assert after["rp"] == before["rp"] and after["srbp"] == before["srbp"]


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ({"kind": "hog"}, "kind"),
        ({"kind": "rp", "step": 0.1}, "takes no step"),
        ({"kind": "srbp", "step": 0}, "step"),
        ({"kind": "srbp", "step": "9cm"}, "step"),
        ({"kind": "srbp", "level": "joint"}, "level"),
        ({"kind": "srbp", "pairs": "both"}, "pairs"),
        ({"kind": "jd", "velocity": "yes"}, "velocity must be true or false"),
        (["srbp"], "mapping"),
    ],
)
def test_bad_specs_are_rejected(bad, message):
    with pytest.raises(ConfigError, match=message):
        FeatureSpec.from_dict(bad)


def test_velocity_spec_digest_and_round_trip():
    plain = params_digest({"kind": "jd"})
    # the digests of plain sets are those of earlier versions (cached outputs stay valid)
    assert plain == "6426c0b832411be0"
    assert params_digest({"kind": "srbp"}) == "01dd49d7125ada7c"
    assert params_digest({"kind": "jd", "velocity": False}) == plain
    vel = FeatureSpec.from_dict({"kind": "jd", "velocity": True})
    assert vel.params == {"velocity": True} and params_digest(vel) != plain
    assert FeatureSpec.from_dict(vel.to_dict()) == vel
    assert vel.unit.endswith("per frame (rate of change)")


def test_velocity_values_are_central_differences_of_the_kind():
    import numpy as np

    from srbp.features.featuresets import compute, velocity
    from srbp.topology import load

    topo = load("kinect15")
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(6, 2, len(topo.joints), 3))
    base, cols, _ = compute(FeatureSpec.from_dict({"kind": "jd"}), pos, topo)
    vel, vcols, nan = compute(FeatureSpec.from_dict({"kind": "jd", "velocity": True}), pos, topo)
    assert vcols == [f"d({c})" for c in cols] and nan == []
    np.testing.assert_allclose(vel[1:-1], (base[2:] - base[:-2]) / 2)
    np.testing.assert_allclose(vel[0], base[1] - base[0])
    np.testing.assert_allclose(vel[-1], base[-1] - base[-2])
    ramp = np.arange(5.0)[:, None] * np.array([[0.5, -2.0]])
    np.testing.assert_allclose(velocity(ramp), np.tile([0.5, -2.0], (5, 1)))
    assert velocity(np.ones((1, 3))).tolist() == [[0.0, 0.0, 0.0]]
    with_nan = ramp.copy()
    with_nan[2] = np.nan
    assert np.isnan(velocity(with_nan)).any(axis=1).tolist() == [False, True, False, True, False]
