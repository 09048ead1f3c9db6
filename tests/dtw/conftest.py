"""Sequence generators for the DTW tests (deterministic, seeded)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa

from srbp.io.parquet import with_metadata, write_atomic


def white(rng: np.random.Generator, n: int, d: int, lo: int, hi: int) -> list[np.ndarray]:
    """``n`` sequences of i.i.d. normal frames, lengths uniform in [lo, hi]."""
    return [rng.normal(size=(int(t), d)) for t in rng.integers(lo, hi + 1, size=n)]


def walks(
    rng: np.random.Generator, n: int, d: int, lo: int = 10, hi: int = 46, offset: float = 1.0
) -> list[np.ndarray]:
    """Feature-like sequences: smooth random walks (integrated noise, smoothed) around a
    per-dimension offset, like joint distances in metres (offset ~1, motion ~0.1)."""
    base = offset * (1.0 + 0.3 * rng.random(d))
    out = []
    for t in rng.integers(lo, hi + 1, size=n):
        steps = rng.normal(scale=0.02, size=(int(t) + 4, d))
        kernel = np.ones(5) / 5.0
        smooth = np.stack([np.convolve(steps[:, k], kernel, "valid") for k in range(d)], 1)
        out.append(base + 0.1 * rng.normal(size=d) + np.cumsum(smooth, axis=0))
    return out


def write_features(
    path: Path,
    seqs: dict[str, np.ndarray],
    feature_set: str = "jd",
    digest: str = "d1",
    dictionary: bool = False,
    shuffle_frames: bool = False,
    columns: list[str] | None = None,
) -> Path:
    """Write sequences in the feature Parquet format (sequence_id, frame, f0..f{K-1}, or the
    names ``columns``)."""
    ids, frames, rows = [], [], []
    for sid, x in seqs.items():
        f = np.arange(len(x), dtype=np.int32)
        if shuffle_frames:
            f = f[::-1]
        ids += [sid] * len(x)
        frames.append(f)
        rows.append(x[f])
    X = np.concatenate(rows)
    sid_arr = pa.array(ids, pa.string())
    if dictionary:
        sid_arr = sid_arr.dictionary_encode()
    cols = {"sequence_id": sid_arr, "frame": pa.array(np.concatenate(frames), pa.int32())}
    for k in range(X.shape[1]):
        cols[columns[k] if columns else f"f{k}"] = pa.array(X[:, k], pa.float64())
    table = with_metadata(pa.table(cols), {"feature_set": feature_set, "params_digest": digest})
    return write_atomic(table, path)


def two_blocks(tmp_path: Path, seed: int, make_b) -> tuple[Path, Path, dict, dict]:
    """Feature files of two blocks over the same 6 sequences: ``a`` random walks (rp, 4 dims)
    and ``b = make_b(rng, T)`` (srbp, (T, 3)); returns the two paths and the two id -> array
    dicts."""
    rng = np.random.default_rng(seed)
    a = walks(rng, 6, 4)
    b = [make_b(rng, len(x)) for x in a]
    ids = [f"g/{k:02d}" for k in range(6)]
    fa = write_features(tmp_path / "a.parquet", dict(zip(ids, a, strict=True)), "rp", "da")
    fb = write_features(tmp_path / "b.parquet", dict(zip(ids, b, strict=True)), "srbp", "db")
    return fa, fb, dict(zip(ids, a, strict=True)), dict(zip(ids, b, strict=True))


def joined_dtw_args(fa: Path, fb: Path, out: Path, cache: Path) -> list[str]:
    """``srbp dtw`` arguments that join the two blocks of :func:`two_blocks` as ``paper``."""
    return ["dtw", "--features", str(fa), "--features", str(fb), "--out", str(out),
            "--cache", str(cache), "--quiet", "--name", "paper"]


def run_joined(tmp_path: Path, capsys, fa: Path, fb: Path) -> tuple[Path, Path, list[str], dict]:
    """Run :func:`joined_dtw_args` into ``tmp_path / "m"`` (cache ``tmp_path / "cache"``):
    ``(out, cache, args, printed summary)``."""
    from srbp import cli

    out, cache = tmp_path / "m", tmp_path / "cache"
    args = joined_dtw_args(fa, fb, out, cache)
    assert cli.main(args) == 0
    return out, cache, args, printed_summary(capsys)


def printed_summary(capsys) -> dict:
    """The JSON summary that ``srbp dtw`` / ``dtw-folds`` print as their last stdout line."""
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])
