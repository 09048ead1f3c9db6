"""Per-block value transforms before DTW: applied, keyed in the digest, validated."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from srbp import cli
from srbp.dtw import distance_matrix
from srbp.dtw.blocks import join_digest, load_blocks
from srbp.dtw.foldwise import compute_fold_matrices, fold_weights
from srbp.dtw.store import read_manifest, read_matrix
from srbp.dtw.transforms import TRANSFORMS, apply_transforms, check_transforms
from srbp.errors import DTWInputError
from tests.dtw.conftest import printed_summary, run_joined, two_blocks, write_features
from tests.dtw.test_foldwise import _folds, synthetic, write_index


def _blocks(tmp_path: Path) -> tuple[Path, Path, dict, dict]:
    """Block a (RP-like, signed) and block b (SRBP-like: >= 0, heavy-tailed)."""
    return two_blocks(tmp_path, 11, lambda rng, t: rng.exponential(scale=2.0, size=(t, 3)) ** 2)


def test_transform_is_applied_before_the_scale_and_the_join(tmp_path: Path) -> None:
    fa, fb, a, b = _blocks(tmp_path)
    ids, seqs, _, name, _ = load_blocks([[fa], [fb]], [1.0, 3.0], ["none", "log1p"])
    assert name == "rp+srbp"
    for sid, x in zip(ids, seqs, strict=True):
        np.testing.assert_array_equal(x, np.hstack([a[sid], 3.0 * np.log1p(b[sid])]))


def test_transform_is_keyed_in_the_digest(tmp_path: Path) -> None:
    fa, fb, _, _ = _blocks(tmp_path)
    plain = load_blocks([[fa], [fb]])[4]
    # all `none` = no transforms: the digest of earlier versions (their caches stay valid)
    assert load_blocks([[fa], [fb]], None, ["none", "none"])[4] == plain
    logged = load_blocks([[fa], [fb]], None, ["none", "log1p"])[4]
    assert logged != plain
    assert load_blocks([[fa], [fb]], None, ["log1p", "none"])[4] not in (plain, logged)
    # a lone block: its own digest without a transform, another one with
    assert load_blocks([[fb]])[4] == "db"
    assert load_blocks([[fb]], None, ["log1p"])[4] != "db"
    metas = [{"params_digest": "da"}, {"params_digest": "db"}]
    assert join_digest(metas, [1.0, 1.0], ["none", "log1p"]) == logged


def test_cache_is_never_reused_across_transforms(tmp_path: Path, capsys) -> None:
    fa, fb, a, b = _blocks(tmp_path)
    out, _cache, base, first = run_joined(tmp_path, capsys, fa, fb)
    assert first["transforms"] == ["none", "none"]
    shutil.rmtree(out)  # as Snakemake does before a rerun; the cache holds the plain matrix
    assert cli.main([*base, "--transforms", "none", "log1p"]) == 0
    second = printed_summary(capsys)
    assert second["transforms"] == ["none", "log1p"]
    assert second["pairs_reused"] == 0 and second["evaluations"] == 15
    assert second["params_digest"] != first["params_digest"]
    assert read_manifest(out)["key"]["params_digest"] == second["params_digest"]
    ids, D = read_matrix(out)
    expected = distance_matrix([np.hstack([a[s], np.log1p(b[s])]) for s in ids])
    np.testing.assert_allclose(D, expected, rtol=1e-9)
    # and back: the cache now holds the log1p matrix, the plain one is recomputed
    shutil.rmtree(out)
    assert cli.main(base) == 0
    third = printed_summary(capsys)
    assert third["pairs_reused"] == 0 and third["params_digest"] == first["params_digest"]


def test_unknown_transform_is_a_one_line_error_naming_it(tmp_path: Path, capsys) -> None:
    fa, fb, _, _ = _blocks(tmp_path)
    for cmd in (["dtw"], ["dtw-folds", "--index", str(tmp_path / "index.parquet")]):
        rc = cli.main([*cmd, "--features", str(fa), "--features", str(fb),
                       "--out", str(tmp_path / "m"), "--quiet", "--transforms", "none", "log2"])
        err = capsys.readouterr().err.strip()
        assert rc == 2
        assert len(err.splitlines()) == 1
        assert "unknown transform 'log2'" in err and "block 2" in err
        assert "none, log1p" in err
        assert not (tmp_path / "m").exists()


def test_transform_count_and_domain_are_checked(tmp_path: Path) -> None:
    fa, fb, a, _ = _blocks(tmp_path)
    with pytest.raises(DTWInputError, match="1 --transforms for 2 --features blocks"):
        load_blocks([[fa], [fb]], None, ["log1p"])
    low = {k: v - 5.0 for k, v in a.items()}  # values below -1: log1p is undefined there
    fl = write_features(tmp_path / "low.parquet", low, "low", "dl")
    with pytest.raises(DTWInputError, match=r"log1p needs values > -1; block 1 \(low\)"):
        load_blocks([[fl]], None, ["log1p"])
    assert check_transforms(None, 3) == ["none"] * 3
    assert set(TRANSFORMS) == {"none", "log1p"}
    same = [[np.ones((2, 2))]]
    assert apply_transforms(same, ["none"])[0][0] is same[0][0]


def test_per_fold_weights_are_fitted_on_the_transformed_block(tmp_path: Path) -> None:
    rows, a, b = synthetic(n_groups=6)
    b = {k: np.abs(v) for k, v in b.items()}
    index = write_index(tmp_path / "index.parquet", rows)
    fa = write_features(tmp_path / "a.parquet", a, "rp", "da")
    fb = write_features(tmp_path / "b.parquet", b, "srbp_limb", "db")
    plain = compute_fold_matrices(index, [[fa], [fb]], tmp_path / "plain")
    logged = compute_fold_matrices(index, [[fa], [fb]], tmp_path / "log",
                                   transforms=["none", "log1p"])
    assert logged["transforms"] == ["none", "log1p"]
    assert plain["transforms"] == ["none", "none"]
    lb = {k: np.log1p(v) for k, v in b.items()}
    folds = _folds(rows)
    for f, entry in logged["folds"].items():
        w = fold_weights([a, lb], folds, int(f))
        assert entry["weights"] == pytest.approx(w, rel=1e-12)
        assert entry["params_digest"] != plain["folds"][f]["params_digest"]
    ids, D = read_matrix(tmp_path / "log" / "fold2")
    w = logged["folds"]["2"]["weights"]
    expected = distance_matrix([np.hstack([w[0] * a[s], w[1] * lb[s]]) for s in ids])
    np.testing.assert_allclose(D, expected, rtol=1e-9)
