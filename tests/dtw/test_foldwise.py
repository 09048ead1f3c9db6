"""Per-fold DTW matrices with block weights fitted on the training folds only."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srbp import cli
from srbp.dtw import distance_matrix
from srbp.dtw.foldwise import compute_fold_matrices, fold_weights, read_weights
from srbp.dtw.store import read_manifest, read_matrix
from srbp.errors import DTWInputError
from tests.dtw.conftest import printed_summary, walks, write_features

CLASSES = ("a", "b", "c")


def synthetic(seed: int = 0, n_groups: int = 10, n_folds: int = 5):
    """Two blocks (4 and 2 dims, very different scales) over groups x classes x 2 sequences.

    Returns ``(rows, a, b)``: index rows (group g -> fold g % n_folds + 1, group 0 no fold)
    and the two blocks as id -> (T, K) arrays (equal frame counts per id).
    """
    rng = np.random.default_rng(seed)
    rows, a, b = [], {}, {}
    for g in range(n_groups):
        for ci, c in enumerate(CLASSES):
            for r in range(2):
                sid = f"toy/g{g:02d}/{c}/{r}"
                x = walks(rng, 1, 4, lo=6, hi=12)[0] + 0.3 * ci
                a[sid] = x
                b[sid] = 10.0 * rng.normal(size=(len(x), 2)) + 5.0 * ci
                rows.append(
                    {
                        "sequence_id": sid,
                        "dataset": "toy",
                        "label": c,
                        "group": f"g{g:02d}",
                        "fold": None if g == 0 else g % n_folds + 1,
                    }
                )
    return rows, a, b


def write_index(path: Path, rows: list[dict]) -> Path:
    cols = {k: [r[k] for r in rows] for k in ("sequence_id", "dataset", "label", "group")}
    table = pa.table(
        {
            **{k: pa.array(v, pa.string()) for k, v in cols.items()},
            "fold": pa.array([r["fold"] for r in rows], pa.int32()),
        }
    )
    pq.write_table(table, path)
    return path


def _folds(rows: list[dict]) -> dict[str, int | None]:
    return {r["sequence_id"]: r["fold"] for r in rows}


def _poison(block: dict, victims: list[str], seed: int = 5) -> dict:
    rng = np.random.default_rng(seed)
    out = dict(block)
    for sid in victims:
        out[sid] = 100.0 * rng.normal(size=block[sid].shape)
    return out


def test_weights_see_training_sequences_only() -> None:
    rows, a, b = synthetic()
    folds = _folds(rows)
    clean = {f: fold_weights([a, b], folds, f) for f in range(1, 6)}
    for f in range(1, 6):
        victims = [s for s, g in folds.items() if g == f]
        dirty_b = _poison(b, victims)
        dirty = {g: fold_weights([a, dirty_b], folds, g) for g in range(1, 6)}
        assert dirty[f] == clean[f]  # bit-identical: the test fold is never read
        for g in set(range(1, 6)) - {f}:
            assert dirty[g][1] != clean[g][1]  # ... but it is training data of the others
            assert dirty[g][0] == clean[g][0]  # block a untouched
    # sequences without a fold are never training data
    nofold = [s for s, g in folds.items() if g is None]
    assert nofold
    poisoned = _poison(a, nofold)
    assert {f: fold_weights([poisoned, b], folds, f) for f in range(1, 6)} == clean


def test_weights_equalise_block_variances_on_training_frames() -> None:
    rows, a, b = synthetic()
    folds = _folds(rows)
    for f in range(1, 6):
        w = fold_weights([a, b], folds, f)
        train = sorted(s for s, g in folds.items() if g is not None and g != f)
        for block, wb in zip((a, b), w, strict=True):
            frames = np.concatenate([block[s] for s in train]) * wb
            assert frames.var(axis=0).sum() == pytest.approx(1.0, rel=1e-12)
        assert w[1] < w[0]  # the larger block is shrunk


def two_block_study(tmp_path: Path) -> tuple:
    """``(rows, a, b, index, fa, fb)``: :func:`synthetic` of 6 groups, its index file and its
    two blocks' feature files (``rp`` and ``srbp_limb``)."""
    rows, a, b = synthetic(n_groups=6)
    index = write_index(tmp_path / "index.parquet", rows)
    fa = write_features(tmp_path / "a.parquet", a, "rp", "da")
    fb = write_features(tmp_path / "b.parquet", b, "srbp_limb", "db")
    return rows, a, b, index, fa, fb


def test_constant_block_is_an_error() -> None:
    rows, a, b = synthetic()
    flat = {k: np.ones_like(v) for k, v in b.items()}
    with pytest.raises(DTWInputError, match="constant"):
        fold_weights([a, flat], _folds(rows), 1)


def test_fold_matrices_equal_distance_matrix_of_weighted_join(tmp_path: Path) -> None:
    rows, a, b, index, fa, fb = two_block_study(tmp_path)
    out = tmp_path / "folds"
    summary = compute_fold_matrices(index, [[fa], [fb]], out, tile_size=7)
    folds = _folds(rows)
    assert sorted(summary["folds"]) == ["1", "2", "3", "4", "5"]
    assert read_weights(out) == json.loads(json.dumps(summary))
    digests = set()
    for f in range(1, 6):
        info = summary["folds"][str(f)]
        w = fold_weights([a, b], folds, f)
        assert info["weights"] == w
        assert info["n_train_sequences"] == sum(1 for g in folds.values() if g not in (None, f))
        ids, D = read_matrix(out / f"fold{f}")
        assert ids == sorted(a)
        joined = [np.hstack([w[0] * a[s], w[1] * b[s]]) for s in ids]
        np.testing.assert_allclose(D, distance_matrix(joined), rtol=1e-9, atol=1e-12)
        key = read_manifest(out / f"fold{f}")["key"]
        assert key["params_digest"] == info["params_digest"]
        digests.add(key["params_digest"])
    assert len(digests) == 5  # the digest includes the weights


def test_cli_round_trip_and_reuse(tmp_path: Path, capsys) -> None:
    """``srbp dtw-folds`` (its module's entry point, so the test does not depend on the
    subcommand being registered in srbp.cli), then ``srbp evaluate --fold-matrices``."""
    _rows, a, _b, index, fa, fb = two_block_study(tmp_path)
    out = tmp_path / "m"
    args = [
        "--index",
        str(index),
        "--features",
        str(fa),
        "--features",
        str(fb),
        "--out",
        str(out),
        "--quiet",
        "--name",
        "paper_tw",
        "--tile-size",
        "8",
        "--summary",
        str(tmp_path / "s.json"),
    ]
    assert cli.main(["dtw-folds", *args]) == 0
    first = printed_summary(capsys)
    assert first["feature_set"] == "paper_tw" and first["sequences"] == len(a)
    assert first["blocks"] == ["rp", "srbp_limb"] and first["block_columns"] == [4, 2]
    assert json.loads((tmp_path / "s.json").read_text())["folds"] == first["folds"]
    # (each fold matrix's lock file, .fold<f>.lock, is hidden: see srbp.io.lock)
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "_weights.json",
        "fold1",
        "fold2",
        "fold3",
        "fold4",
        "fold5",
    ]
    n = len(a)
    assert all(v["evaluations"] == n * (n - 1) // 2 for v in first["folds"].values())
    # a rerun against the previous output reuses every distance
    out2 = tmp_path / "m2"
    rerun = [*args[:7], str(out2), *args[8:], "--previous", str(out)]
    assert cli.main(["dtw-folds", *rerun]) == 0
    second = printed_summary(capsys)
    assert all(v["evaluations"] == 0 for v in second["folds"].values())
    for f in range(1, 6):
        np.testing.assert_array_equal(
            read_matrix(out / f"fold{f}")[1], read_matrix(out2 / f"fold{f}")[1]
        )
    # and the evaluation reads them per fold
    pred, met = tmp_path / "p.parquet", tmp_path / "m.json"
    assert (
        cli.main(
            [
                "evaluate",
                "--index",
                str(index),
                "--fold-matrices",
                str(out),
                "--name",
                "paper_tw",
                "--classifiers",
                "svm_linear",
                "nn1",
                "--out-predictions",
                str(pred),
                "--out-metrics",
                str(met),
            ]
        )
        == 0
    )
    metrics = json.loads(met.read_text())
    assert metrics["fold_matrices"] == "m"  # relative to the results folder (tmp_path)
    assert metrics["fold_weights"]["folds"]["1"]["weights"] == first["folds"]["1"]["weights"]
    assert set(pq.read_table(pred).column("fold").to_pylist()) == {1, 2, 3, 4, 5}


def test_evaluate_fold_matrices_joined_with_a_shared_matrix(tmp_path: Path) -> None:
    _rows, _a, _b, index, fa, fb = two_block_study(tmp_path)
    out = tmp_path / "m"
    compute_fold_matrices(index, [[fa], [fb]], out)
    met = tmp_path / "m.json"
    argv = ["evaluate", "--index", str(index), "--fold-matrices", str(out),
            "--matrix", str(out / "fold1"), "--name", "x", "--classifiers", "svm_rbf_dtw",
            "--C-grid", "0.1", "1", "--out-predictions", str(tmp_path / "p.parquet"),
            "--out-metrics", str(met)]  # fmt: skip
    assert cli.main(argv) == 0
    metrics = json.loads(met.read_text())
    assert metrics["parameters"]["n_matrices"] == 2
    assert metrics["matrices"] == ["m/fold{f}", "m/fold1"]  # relative to tmp_path
    # a fold directory missing: a one-line error, exit status 2
    import shutil

    shutil.rmtree(out / "fold3")
    assert cli.main(argv) == 2
