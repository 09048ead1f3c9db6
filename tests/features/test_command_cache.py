"""``srbp features --cache``: a damaged cache entry is logged and recomputed, never reused."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from srbp import cli


def _cached(tmp_path: Path) -> tuple[Path, list[str]]:
    """Frames of one synthetic group, their jd features written to ``tmp_path/a`` and kept in
    the cache ``tmp_path/cache``; ``(cache, the features command without --out)``."""
    frames = tmp_path / "frames" / "p01p02.parquet"
    spec = json.dumps({"seed": 1, "n_sets": 2, "sequences_per_class": 1})
    assert cli.main(["ingest", "--dataset", "synthetic", "--spec", spec, "--group", "p01p02",
                     "--out", str(frames)]) == 0
    cache = tmp_path / "cache"
    args = ["features", "--frames", str(frames), "--kind", "jd", "--name", "jd",
            "--cache", str(cache)]
    assert cli.main([*args, "--out", str(tmp_path / "a" / "p01p02.parquet")]) == 0
    return cache, args


def test_damaged_feature_cache_entry_is_recomputed(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    cache, args = _cached(tmp_path)
    (entry,) = cache.glob("*.parquet")
    good = pq.read_table(tmp_path / "a" / "p01p02.parquet")
    # the entry is replaced by a readable Parquet file with fewer rows than it records
    entry.unlink()
    pq.write_table(good.slice(0, 5), entry)
    caplog.clear()
    assert cli.main([*args, "--out", str(tmp_path / "b" / "p01p02.parquet")]) == 0
    assert any("is damaged" in r.getMessage() and "5 rows" in r.getMessage()
               for r in caplog.records)
    assert pq.read_table(tmp_path / "b" / "p01p02.parquet").equals(good)
    # an entry that is not Parquet at all
    (entry,) = cache.glob("*.parquet")
    entry.unlink()
    entry.write_bytes(b"not parquet")
    caplog.clear()
    assert cli.main([*args, "--out", str(tmp_path / "c" / "p01p02.parquet")]) == 0
    assert any("is damaged" in r.getMessage() and "unreadable" in r.getMessage()
               for r in caplog.records)
    assert pq.read_table(tmp_path / "c" / "p01p02.parquet").equals(good)
    # an intact entry is reused
    caplog.clear()
    caplog.set_level(logging.INFO)
    assert cli.main([*args, "--out", str(tmp_path / "d" / "p01p02.parquet")]) == 0
    assert any("reused" in r.getMessage() for r in caplog.records)


def test_feature_cache_entry_edited_in_place_is_recomputed(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """A cache entry rewritten with other values (same rows, valid Parquet and metadata) does
    not match the digest recorded when it was stored: one log line, recomputed bit-identically;
    an entry without a recorded digest likewise."""
    import pyarrow as pa

    cache, args = _cached(tmp_path)
    (entry,) = cache.glob("*.parquet")
    assert (cache / f"{entry.name}.sha256").is_file()
    good = pq.read_table(tmp_path / "a" / "p01p02.parquet")
    col = good.column_names[-1]
    edited = good.set_column(good.schema.get_field_index(col), col,
                             pa.array(good[col].to_numpy() * 2))
    entry.unlink()  # the output is a hard link of the entry: edit the entry alone
    pq.write_table(edited.replace_schema_metadata(good.schema.metadata), entry)
    caplog.clear()
    assert cli.main([*args, "--out", str(tmp_path / "b" / "p01p02.parquet")]) == 0
    msgs = [r.getMessage() for r in caplog.records if "cache entry" in r.getMessage()]
    assert len(msgs) == 1 and "does not match its recorded digest" in msgs[0]
    assert pq.read_table(tmp_path / "b" / "p01p02.parquet").equals(good)
    (entry,) = cache.glob("*.parquet")
    (cache / f"{entry.name}.sha256").unlink()
    caplog.clear()
    assert cli.main([*args, "--out", str(tmp_path / "c" / "p01p02.parquet")]) == 0
    assert any("does not match its recorded digest" in r.getMessage() for r in caplog.records)
    assert pq.read_table(tmp_path / "c" / "p01p02.parquet").equals(good)
