"""Evaluation with people unordered: no leakage through the permutation-invariant DTW, and the
protocol recorded in the metrics (never mixed within one evaluation)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srbp import cli
from srbp.dtw import distance_matrix
from srbp.dtw.people import people_protocol
from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset
from srbp.evaluate.classifiers import CLASSIFIERS, run_fold
from srbp.evaluate.protocol import fold_splits, make_problem
from tests.evaluate.test_eval_leakage import GRID, _fitted

# SRBP-like inter and intra columns of two people with two parts each
COLS = ["A.p~B.p", "A.p~B.q", "A.q~B.p", "A.q~B.q", "A.p~A.q", "B.p~B.q"]
PERMS, PEOPLE = people_protocol([COLS], "unordered")
CLASSES = ("a", "b", "c")


def _sequences(seed: int = 0, n_groups: int = 10):
    """Index and sequences whose class shows in a person-specific pattern, the acting person
    (A or B) drawn at random: only the unordered comparison sees the class reliably."""
    rng = np.random.default_rng(seed)
    rows, seqs = [], []
    for g in range(n_groups):
        for ci, c in enumerate(CLASSES):
            for r in range(2):
                t = int(rng.integers(8, 16))
                x = 0.3 * rng.normal(size=(t, len(COLS)))
                x[:, 4] += np.sin(np.linspace(0, (ci + 1) * np.pi, t))
                if rng.random() < 0.5:
                    x = x[:, PERMS[1]]
                rows.append({"sequence_id": f"g{g:02d}_{c}_{r}", "dataset": "toy", "label": c,
                             "group": f"g{g:02d}", "fold": g % 5 + 1})
                seqs.append(x)
    return pd.DataFrame(rows), seqs


def _assert_close(a, b) -> None:
    """Recursive equality, floats to 1e-9 relative."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _assert_close(a[k], b[k])
    elif isinstance(a, list | tuple | np.ndarray) and not np.isscalar(a):
        if isinstance(a, np.ndarray) and a.dtype.kind in "fc":
            np.testing.assert_allclose(a, b, rtol=1e-9)
        else:
            assert len(a) == len(b)
            for x, y in zip(a, b, strict=True):
                _assert_close(x, y)
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=1e-9)
    else:
        assert a == b


def _problem(index, seqs):
    D = distance_matrix(seqs, perms=PERMS)
    return make_problem(index, [(list(index["sequence_id"]), D)])


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_poisoned_test_features_change_no_fitted_statistic(name) -> None:
    index, seqs = _sequences()
    clean = _problem(index, seqs)
    rng = np.random.default_rng(9)
    for split in fold_splits(clean.folds):
        dirty_seqs = [s + (rng.normal(scale=5.0, size=s.shape) if i in set(split.test) else 0)
                      for i, s in enumerate(seqs)]
        dirty = _problem(index, dirty_seqs)
        tr = np.ix_(split.train, split.train)
        # equal up to the kernel's exactness (5e-11 relative): the frames are centred on the
        # mean of all frames before the BLAS products, a numerical device that changes the
        # rounding, not the distance (as with people in file order)
        np.testing.assert_allclose(clean.matrices[0][tr], dirty.matrices[0][tr], rtol=1e-10)
        a = run_fold(name, clean, split, C=1.0, C_grid=GRID, C_select="inner_cv",
                     sigma_grid=[0.5, 1.0, 2.0])
        b = run_fold(name, dirty, split, C=1.0, C_grid=GRID, C_select="inner_cv",
                     sigma_grid=[0.5, 1.0, 2.0])
        assert a.C == b.C
        _assert_close(_fitted(a.record), _fitted(b.record))


def test_control_poisoned_training_features_are_detected() -> None:
    index, seqs = _sequences()
    clean = _problem(index, seqs)
    split = fold_splits(clean.folds)[0]
    victims = set(split.train[:12].tolist())
    rng = np.random.default_rng(2)
    dirty = _problem(index, [s + (rng.normal(scale=5.0, size=s.shape) if i in victims else 0)
                             for i, s in enumerate(seqs)])
    a = run_fold("svm_linear", clean, split, C_grid=GRID, C_select="inner_cv")
    b = run_fold("svm_linear", dirty, split, C_grid=GRID, C_select="inner_cv")
    assert _fitted(a.record) != _fitted(b.record)


def test_unordered_beats_ordered_when_roles_are_random() -> None:
    index, seqs = _sequences(seed=1)
    un = _problem(index, seqs)
    ordered = make_problem(index, [(list(index["sequence_id"]), distance_matrix(seqs))])
    acc = {}
    for label, prob in (("unordered", un), ("ordered", ordered)):
        hits = sum(int((run_fold("nn1", prob, s).predicted == prob.label_codes()[s.test]).sum())
                   for s in fold_splits(prob.folds))
        acc[label] = hits
    assert acc["unordered"] > acc["ordered"]


def _write_inputs(tmp: Path):
    index, seqs = _sequences()
    index["fold"] = index["fold"].astype("Int32")
    pq.write_table(pa.Table.from_pandas(index, preserve_index=False), tmp / "index.parquet")
    ids = list(index["sequence_id"])
    compute_matrix_dataset(ids, seqs, tmp / "u", MatrixKey("x", "d", people=PEOPLE),
                           perms=PERMS, progress=False)
    compute_matrix_dataset(ids, seqs, tmp / "o", MatrixKey("x", "d"), progress=False)
    return index


def _evaluate(tmp: Path, name: str, *matrices: Path) -> int:
    return cli.main(["evaluate", "--index", str(tmp / "index.parquet"), "--matrix",
                     *map(str, matrices), "--name", name, "--classifiers", "svm_linear", "nn1",
                     "--C-grid", "0.1", "1", "--C-select", "inner_cv",
                     "--out-predictions", str(tmp / name / "p.parquet"),
                     "--out-metrics", str(tmp / name / "m.json")])


def test_metrics_record_the_protocol_and_never_mix_it(tmp_path: Path, capsys) -> None:
    _write_inputs(tmp_path)
    assert _evaluate(tmp_path, "x.unordered", tmp_path / "u") == 0
    assert _evaluate(tmp_path, "x", tmp_path / "o") == 0
    mu = json.loads((tmp_path / "x.unordered" / "m.json").read_text())
    mo = json.loads((tmp_path / "x" / "m.json").read_text())
    assert mu["people"] == "unordered" and "people" not in mo
    assert _evaluate(tmp_path, "mixed", tmp_path / "u", tmp_path / "o") == 2
    assert "mix people protocols" in capsys.readouterr().err
    assert not (tmp_path / "mixed").exists()
