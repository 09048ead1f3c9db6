"""``srbp dtw``: joined feature blocks and the reuse cache across runs."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from srbp import cli
from srbp.dtw import distance_matrix
from srbp.dtw.blocks import load_blocks
from srbp.dtw.store import read_matrix
from tests.dtw.conftest import printed_summary, run_joined, two_blocks, write_features


def _blocks(tmp_path: Path) -> tuple[Path, Path, dict, dict]:
    return two_blocks(tmp_path, 7, lambda rng, t: rng.normal(size=(t, 3)))


def test_blocks_join_frame_by_frame_with_scales(tmp_path: Path) -> None:
    fa, fb, a, b = _blocks(tmp_path)
    ids, seqs, excluded, name, digest = load_blocks([[fa], [fb]], [1.0, 2.0])
    assert name == "rp+srbp" and not excluded and ids == sorted(a)
    for sid, x in zip(ids, seqs, strict=True):
        np.testing.assert_array_equal(x, np.hstack([a[sid], 2.0 * b[sid]]))
    _, _, _, _, digest_other = load_blocks([[fa], [fb]], [1.0, 1.0])
    assert digest != digest_other


def test_blocks_need_equal_frame_counts(tmp_path: Path) -> None:
    fa, _, a, _ = _blocks(tmp_path)
    short = {k: v[:-1] for k, v in a.items()}
    fc = write_features(tmp_path / "c.parquet", short, "x", "dc")
    with pytest.raises(ValueError, match="different frame counts"):
        load_blocks([[fa], [fc]])


def test_cli_joined_matrix_and_cache_reuse(tmp_path: Path, capsys) -> None:
    fa, fb, a, b = _blocks(tmp_path)
    out, _cache, args, first = run_joined(tmp_path, capsys, fa, fb)
    assert first["evaluations"] == 15 and first["feature_set"] == "paper"
    ids, D = read_matrix(out)
    joined = [np.hstack([a[s], b[s]]) for s in ids]
    np.testing.assert_allclose(D, distance_matrix(joined), rtol=1e-9)
    # Snakemake deletes the output before rerunning: the cache still serves the old pairs
    shutil.rmtree(out)
    assert cli.main(args) == 0
    second = printed_summary(capsys)
    assert second["evaluations"] == 0 and second["pairs_reused"] > 0
    np.testing.assert_array_equal(read_matrix(out)[1], D)
