"""Figure 3's files: the pose-level and sequence-level similarity matrices and their ratios.

From the index (the class of each sequence), per-frame feature files (one representative pose
per sequence, :mod:`srbp.report.similarity`) and stored DTW matrices: for each named input
one PNG (``figure3_pose_<name>.png`` / ``figure3_sequence_<name>.png``), and the table of
within/between similarity ratios of all of them (``figure3_ratios.csv``,
``figure3_ratios.json``). Written by ``srbp figure3`` (alone, while the evaluations run) or
``srbp report --fig3-*``; :func:`figure3_listed` lists the files of an earlier one.
"""

from __future__ import annotations

import glob
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from srbp.dtw.store import read_matrix
from srbp.errors import ConfigError
from srbp.io.atomic import write_text_atomic
from srbp.io.paths import recorded_one
from srbp.memory import release_free_memory
from srbp.report import figures, similarity


def safe_name(name: str) -> str:
    """File-name-safe form of a representation or dataset name."""
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", str(name))


def write_csv(df: pd.DataFrame, path: str | Path) -> Path:
    """CSV without the index, atomically."""
    return write_text_atomic(df.to_csv(index=False), path)


@dataclass(frozen=True)
class Figure3Inputs:
    """What Figure 3 is drawn from.

    ``index``: the dataset index Parquet file (labels); ``features``: name -> per-frame
    feature files (comma-separated paths or a glob, one file per capture group) for the
    pose-level matrices; ``matrices``: name -> DTW matrix folder for the sequence-level ones;
    ``pose_choice``: :data:`srbp.report.similarity.POSE_CHOICES`; ``pose_columns``: name ->
    regex of the feature columns a pose uses (default all); ``unordered``: feature names whose
    pose distances are minimised over the permutations of the people.
    """

    index: str | None
    features: Mapping[str, str] = field(default_factory=dict)
    matrices: Mapping[str, str] = field(default_factory=dict)
    pose_choice: str = "middle"
    pose_columns: Mapping[str, str] = field(default_factory=dict)
    unordered: Sequence[str] = ()

    @property
    def wanted(self) -> bool:
        """Whether there is anything to draw."""
        return bool(self.features or self.matrices)


def expand_paths(spec: str) -> list[str]:
    """Comma-separated paths or glob patterns (one feature file per capture group), sorted."""
    out: list[str] = []
    for part in spec.split(","):
        hits = sorted(glob.glob(part)) if glob.has_magic(part) else [part]
        if not hits:
            raise ConfigError(f"no file matches {part!r}")
        out += hits
    return out


def _labels_of(index: pd.DataFrame, ids: Sequence[str]) -> np.ndarray:
    lab = index.set_index("sequence_id")["label"].astype(str)
    missing = [s for s in ids if s not in lab.index]
    if missing:
        raise ConfigError(f"{len(missing)} sequences not in the index, e.g. {missing[:3]}")
    return lab.loc[list(ids)].to_numpy(dtype=object)


def _figure3_one(name: str, level: str, ids: Sequence[str], D: np.ndarray,
                 labels: np.ndarray, out: Path, extra: Mapping[str, Any],
                 positions: np.ndarray | None = None) -> dict[str, Any]:
    """Draw one similarity matrix (``level``: ``pose`` or ``sequence``); its ratios row.

    The items are rows ``positions`` of ``D`` (default all), ``ids[k]`` / ``labels[k]`` that
    of ``D[positions[k]]``. Beyond ``D`` it holds one vector of the n (n - 1) / 2
    off-diagonal distances (the medians) and O(n) per row block
    (:func:`srbp.report.similarity.similarity_image`): the class-ordered matrix, the
    similarities and the ranks are never held whole; above
    :data:`~srbp.report.similarity.IMAGE_ITEMS_MAX` items the image is drawn from cell means.
    """
    order = similarity.order_by_class(ids, labels)
    rows = order if positions is None else np.asarray(positions, dtype=np.int64)[order]
    median_distance = similarity.median_offdiagonal(D, positions)
    scale = similarity.median_offdiagonal(D, rows)
    edges = similarity.image_edges(labels[order])
    drawn = similarity.similarity_image(D, labels[order], rows, scale, edges)
    r = drawn.ratio
    what = "representative pose" if level == "pose" else "whole sequence (DTW)"
    png = figures.plot_similarity(
        drawn.image, labels[order],
        f"{name}: {what}\nwithin/between similarity = {r.ratio:.3f}",
        out / f"figure3_{level}_{safe_name(name)}.png", scale_label=similarity.ROW_RANK_LABEL,
        edges=drawn.edges)
    return {"name": name, "level": level, "n": len(ids), "mean_within": r.mean_within,
            "mean_between": r.mean_between, "ratio": r.ratio,
            "median_distance": median_distance, "png": png.name, **extra}


def _pose_distances(name: str, path: str, inputs: Figure3Inputs
                    ) -> tuple[list[str], np.ndarray, list[str]]:
    """``(ids, D, columns)``: the representative poses' distances of feature set ``name``."""
    ids, X, cols = [], [], None
    for one in expand_paths(path):
        i, x, cols = similarity.representative_poses(one, inputs.pose_choice,
                                                     inputs.pose_columns.get(name))
        ids += i
        X.append(x)
    if len(set(ids)) != len(ids):
        raise ConfigError(f"--fig3-features {name}: a sequence is in several files")
    if name in inputs.unordered:
        return ids, similarity.unordered_pose_distances(np.vstack(X), cols), cols
    return ids, similarity.euclidean_distances(np.vstack(X)), cols


def write_figure3(index: pd.DataFrame, inputs: Figure3Inputs, out: Path) -> pd.DataFrame:
    """Figure 3 pose-level and sequence-level similarity matrices (PNGs), and their ratios.

    Pose distances of the ``features`` entries named in ``unordered`` are minimised over the
    permutations of the people (:func:`srbp.report.similarity.unordered_pose_distances`).
    """
    rows = []
    for name, path in inputs.features.items():
        ids, D, cols = _pose_distances(name, path, inputs)
        rows.append(_figure3_one(name, "pose", ids, D, _labels_of(index, ids), out,
                                 {"pose_choice": inputs.pose_choice, "n_features": len(cols),
                                  "source": recorded_one(path, [out / "x"])}))
        del D  # freed before the next matrix is computed: one (n, n) at a time
        release_free_memory()
    known = set(index["sequence_id"].astype(str))
    for name, path in inputs.matrices.items():
        ids, D = read_matrix(path)
        keep = np.array([i for i, s in enumerate(ids) if s in known], dtype=np.int64)
        ids = [ids[i] for i in keep]
        # the sequences of the index: rows `keep` of D, read in place (no (n, n) copy)
        rows.append(_figure3_one(name, "sequence", ids, D, _labels_of(index, ids), out,
                                 {"pose_choice": None, "n_features": None,
                                  "source": recorded_one(path, [out / "x"])},
                                 None if len(keep) == len(D) else keep))
        del D  # freed before the next matrix is read
        release_free_memory()
    df = pd.DataFrame(rows)
    if not df.empty:
        df["n_features"] = df["n_features"].astype("Int64")
    return df


def figure3_files(inputs: Figure3Inputs, out: Path) -> list[Path]:
    """Figure 3 into folder ``out``: its PNGs, ``figure3_ratios.csv`` and
    ``figure3_ratios.json`` (the paths written)."""
    if not inputs.index:
        raise ConfigError("Figure 3 needs --index (the class of each sequence)")
    index = pq.read_table(inputs.index, columns=["sequence_id", "label"]).to_pandas()
    f3 = write_figure3(index, inputs, out)
    written = [out / n for n in f3["png"]]
    written.append(write_csv(f3, out / "figure3_ratios.csv"))
    written.append(write_text_atomic(
        json.dumps(json.loads(f3.to_json(orient="records")), indent=2) + "\n",
        out / "figure3_ratios.json"))
    return written


def figure3_listed(ratios: str | Path) -> list[Path]:
    """The files of a Figure 3 written by ``srbp figure3``, from its ``figure3_ratios.json``
    (the PNGs it names and the two ratio tables beside it); each must exist."""
    ratios = Path(ratios)
    try:
        rows = json.loads(ratios.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(f"--figure3-ratios {ratios}: cannot read it ({exc})") from None
    if not isinstance(rows, list) or not all(isinstance(r, dict) and "png" in r for r in rows):
        raise ConfigError(f"--figure3-ratios {ratios}: not a figure3_ratios.json (a list of "
                          "rows with a png)")
    files = [ratios.parent / r["png"] for r in rows]
    files += [ratios.with_suffix(".csv"), ratios]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise ConfigError(f"--figure3-ratios {ratios}: missing {', '.join(missing)}")
    return files
