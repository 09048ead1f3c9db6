"""What an evaluation reads: stored DTW matrices, their people protocol, the sequences they
left out, and the per-fold matrix folders of ``srbp dtw-folds``.

Used by ``srbp evaluate`` (:mod:`srbp.evaluate.evaluation`) and ``srbp model``
(:mod:`srbp.query.training`), so that both train on the same sequences.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from srbp.dtw import store
from srbp.errors import ConfigError
from srbp.folds import outer_folds

log = logging.getLogger(__name__)


def read_matrix(path: str | Path) -> tuple[list[str], np.ndarray]:
    """``(ids, D)`` of a stored matrix (:func:`srbp.dtw.store.read_matrix`): ids as ``str``,
    D (N, N) float64 distances."""
    ids, D = store.read_matrix(path)
    return [str(s) for s in ids], np.asarray(D, dtype=np.float64)


def fold_matrix_dirs(directory: str | Path, index: pd.DataFrame) -> dict[int, Path]:
    """Outer fold -> ``directory/fold<f>`` for the test fold of every outer split of ``index``
    (:func:`srbp.folds.outer_folds`; all must exist)."""
    folds = outer_folds(int(f) for f in index["fold"].dropna())
    out = {f: Path(directory) / f"fold{f}" for f in folds}
    missing = [str(p) for p in out.values() if not p.exists()]
    if missing:
        raise ConfigError(f"--fold-matrices {directory}: missing {', '.join(missing)}")
    return out


def matrices_people(paths: Sequence[str | Path]) -> str:
    """``"ordered"`` or ``"unordered"``: the people protocol shared by the matrices (from their
    manifests, :func:`srbp.dtw.store.matrix_people`); a mix stops with one line naming them."""
    found = {str(p): store.matrix_people(p) for p in paths}
    kinds = set(found.values())
    if len(kinds) > 1:
        raise ConfigError("the matrices of one evaluation mix people protocols: "
                          + ", ".join(f"{p} ({k})" for p, k in found.items()))
    return kinds.pop() if kinds else "ordered"


def excluded_sequences(matrices: Sequence[str | Path]) -> dict[str, str]:
    """Sequences the matrices left out (id -> reason, from their manifests; the reasons of
    several matrices joined with ``"; "``), sorted by id."""
    out: dict[str, list[str]] = {}
    for m in matrices:
        for sid, why in store.read_excluded(m).items():
            reasons = out.setdefault(str(sid), [])
            if why not in reasons:
                reasons.append(why)
    return {sid: "; ".join(reasons) for sid, reasons in sorted(out.items())}


def drop_excluded(index: pd.DataFrame, excluded: Mapping[str, str], name: str) -> pd.DataFrame:
    """``index`` without the sequences of ``excluded`` (each one logged with its reason)."""
    if not excluded:
        return index
    drop = index["sequence_id"].astype(str).isin(set(excluded))
    for sid in sorted(index.loc[drop, "sequence_id"].astype(str)):
        log.warning("%s: sequence %s left out of the evaluation: %s", name, sid, excluded[sid])
    return index.loc[~drop].reset_index(drop=True)
