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
        (["srbp"], "mapping"),
    ],
)
def test_bad_specs_are_rejected(bad, message):
    with pytest.raises(ConfigError, match=message):
        FeatureSpec.from_dict(bad)
