"""Corpus cases of persisted models (``srbp query``): a model edited with its digests recomputed.

The digests of ``model.json`` and its arrays only catch an edit made without recomputing them;
these cases recompute them (:func:`tests.query.model_edits.resigned`), so only the checks of
what the model holds (keys, shapes, finiteness, index ranges, plain array names) can refuse
it: one ``srbp query: error: <model.json>: ...`` line, exit 2, no answers written. The library
(synthetic, four groups: frames, index, JD features and matrix, the model ``jd``) is built once
per process and copied for each case. See :mod:`tests.reliability.corpus`.
"""

from __future__ import annotations

import atexit
import shutil
import tempfile
from pathlib import Path

import numpy as np

from tests.query.model_edits import resigned
from tests.reliability.corpus import Format, Where, case

DATASET = "synthetic"
ENTRY = {"kind": "synthetic", "seed": 1, "n_sets": 4, "sequences_per_class": 1}
GROUPS = ["p01p02", "p01p03", "p01p07", "p02p01"]
_BUILT: list[Path] = []


def build(scratch: Path) -> Path:
    """A copy of the library's results folder under ``scratch``."""
    if not _BUILT:
        from tests.query.test_query_formats import build_library

        tmp = Path(tempfile.mkdtemp(prefix="srbp-corpus-model-"))
        atexit.register(shutil.rmtree, tmp, True)
        _BUILT.append(build_library(tmp / "results", DATASET, ENTRY, GROUPS))
    root = scratch / "results"
    shutil.copytree(_BUILT[0], root)
    return root


def command(root: Path, out: Path) -> list[str]:
    return ["query", "--library", str(root), "--dataset", DATASET, "--model", "jd", "--k", "2",
            "--frames", str(root / "frames" / DATASET / f"{GROUPS[0]}.parquet"),
            "--out", str(out)]


MODEL = Format("model", build, command, output="answers.parquet")


def _model(root: Path) -> Path:
    return root / "models" / DATASET / "jd"


def _array_edit(fname: str, change):
    def damage(root: Path) -> Where:
        path = _model(root)
        a = np.load(path / "arrays" / fname, allow_pickle=False)
        resigned(path, arrays={fname: change(a)})
        return Where(path / "model.json")
    return damage


def _meta_edit(change):
    def damage(root: Path) -> Where:
        resigned(_model(root), edit_meta=change)
        return Where(_model(root) / "model.json")
    return damage


def _rename_xtr(name: str):
    def change(meta: dict) -> None:
        meta["classifiers"]["svm_linear"]["arrays"]["xtr"] = name
        meta["arrays"][name] = meta["arrays"]["svm_linear.xtr.npy"]
    return change


case(MODEL, "nan-intercepts", r"svm_linear: intercepts: holds NaN")(
    _array_edit("svm_linear.intercepts.npy", lambda a: a * np.nan))
case(MODEL, "xtr-one-column-short", r"svm_linear: xtr: shape \(32, 31\)")(
    _array_edit("svm_linear.xtr.npy", lambda a: a[:, :-1]))
case(MODEL, "support-index-outside", r"svm_rbf_dtw: support_0 outside 0\.\.31")(
    _array_edit("svm_rbf_dtw.support_0.npy", lambda a: a + 1000))
case(MODEL, "codes-outside-classes", r"nn1: codes outside 0\.\.7")(
    _array_edit("nn1.codes.npy", lambda a: a + 100))
case(MODEL, "no-code-key", r"malformed model \(KeyError: missing key 'code'\)")(
    _meta_edit(lambda m: m.pop("code")))
case(MODEL, "array-name-parent", r"array name '\.\./\.\.' is not a plain file name")(
    _meta_edit(_rename_xtr("../..")))
case(MODEL, "array-name-absolute", r"array name '/etc/passwd' is not a plain file name")(
    _meta_edit(_rename_xtr("/etc/passwd")))
