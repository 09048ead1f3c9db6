"""Figure 3 at scale: memory bound (tracemalloc) and the numbers of the row-block computation.

The bound (issue 22): no stage holds more than two N x N float64 arrays at once. Measured
here on Figure 3's computation (ratios and drawing, :func:`srbp.report.figure3.write_figure3`)
for N = 1,500 sequences of 8 classes: the DTW matrix is handed over in memory (the reading is
the DTW store's, :func:`srbp.dtw.store.read_matrix`) and the pose features are read from a
Parquet file as ``srbp figure3`` reads them. The peak of traced allocations above what is held
before the call (the matrix, the index) must be at most two N x N float64 arrays plus
:data:`EXTRA_PER_ITEM` float64 values per sequence (the row blocks of
:data:`srbp.report.similarity.ROW_BLOCK` rows and the pose features, O(N)). Modules loaded and
caches filled on first use are not data: one smaller run goes first.
"""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srbp.report import figure3
from srbp.report.figure3 import Figure3Inputs, write_figure3

N = 1500
#: float64 values per sequence allowed beyond the two N x N arrays
EXTRA_PER_ITEM = 512
#: the warm-up run: above srbp.report.similarity.IMAGE_ITEMS_MAX (500), drawn from cells too
WARM_N = 600
JOINTS = ["j0", "j1", "j2", "j3", "j4", "j5"]
COLUMNS = ([f"{p}.{a}~{p}.{b}" for p in "AB" for i, a in enumerate(JOINTS) for b in JOINTS[i + 1:]]
           + [f"A.{a}~B.{b}" for a in JOINTS for b in JOINTS])


def synthetic(n: int, folder: Path, seed: int = 22
              ) -> tuple[list[str], np.ndarray, Figure3Inputs, pd.DataFrame]:
    """``(ids, D, inputs, index)``: n sequences of 8 classes, a symmetric (n, n) distance
    matrix with a zero diagonal (farther between classes), and a feature file of 3 frames a
    sequence (joint-distance-like columns of people A and B) in ``folder``."""
    rng = np.random.default_rng(seed)
    ids = [f"s{i:05d}" for i in range(n)]
    code = rng.integers(0, 8, n)
    D = rng.random((n, n)) * 10.0
    D += D.T
    D += 4.0 * (code[:, None] != code[None, :])
    np.fill_diagonal(D, 0.0)
    frames = 3
    X = rng.random((n * frames, len(COLUMNS))) + 0.2 * np.repeat(code, frames)[:, None]
    feat = folder / "features.parquet"
    pq.write_table(pa.table({"sequence_id": np.repeat(ids, frames),
                             "frame": np.tile(np.arange(frames, dtype=np.int32), n),
                             **{c: X[:, k] for k, c in enumerate(COLUMNS)}}), feat)
    index = pd.DataFrame({"sequence_id": ids, "label": [f"class{k}" for k in code]})
    inputs = Figure3Inputs(None, features={"pose": str(feat), "pose_unordered": str(feat)},
                           matrices={"dtw": "in memory"}, unordered=("pose_unordered",))
    return ids, D, inputs, index


def peak_above_inputs(n: int, folder: Path, monkeypatch: pytest.MonkeyPatch) -> float:
    """Peak traced bytes of :func:`write_figure3` on :func:`synthetic` (n) above what is held
    before it."""
    ids, D, inputs, index = synthetic(n, folder)
    monkeypatch.setattr(figure3, "read_matrix", lambda path: (list(ids), D))
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        write_figure3(index, inputs, folder)
        return tracemalloc.get_traced_memory()[1] - before
    finally:
        tracemalloc.stop()


def test_figure3_holds_at_most_two_n_by_n_arrays(tmp_path, monkeypatch):
    warm = tmp_path / "warm"
    warm.mkdir()
    peak_above_inputs(WARM_N, warm, monkeypatch)  # first use: modules, caches
    peak = peak_above_inputs(N, tmp_path, monkeypatch)
    unit = N * N * 8
    bound = 2 * unit + EXTRA_PER_ITEM * N * 8
    print(f"Figure 3, N = {N}: peak {peak / unit:.3f} N x N float64 arrays above the inputs "
          f"(bound {bound / unit:.3f})")
    assert peak <= bound, (f"peak {peak / unit:.2f} N x N float64 arrays, bound "
                           f"{bound / unit:.2f}")
    for level, name in (("pose", "pose"), ("pose", "pose_unordered"), ("sequence", "dtw")):
        assert (tmp_path / f"figure3_{level}_{name}.png").stat().st_size > 10_000
