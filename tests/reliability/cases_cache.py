"""Corpus cases of the caches srbp reuses across runs: each entry edited in place.

Every cache entry carries the SHA-256 it was written with and is checked when read; an entry
that does not match (edited, truncated, or without its digest) is not used: one
``<path>: repaired: ...`` line names it and the command recomputes it (exit 0, the output
written). Three kinds: the feature cache (``srbp features --cache``), the DTW cache
(``srbp dtw --cache``: a stored matrix reused as the previous one) and the resumed tiles of an
interrupted DTW run (``<out>.partial/``; the test runs the command with ``--out`` under
``<scratch>/out/``, so the damage is staged there). The query library's packed copy is tested
in ``tests/query/test_query_command.py`` (it needs a trained model). See
:mod:`tests.reliability.corpus`.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from srbp.cli import main
from tests.reliability.corpus import Format, Where, case

GROUP = "p01p02"


def _frames(root: Path) -> Path:
    frames = root / "frames" / f"{GROUP}.parquet"
    spec = json.dumps({"seed": 1, "n_sets": 2, "sequences_per_class": 1})
    assert main(["ingest", "--dataset", "synthetic", "--spec", spec, "--group", GROUP,
                 "--out", str(frames)]) == 0
    return frames


def _features_argv(root: Path, out: Path) -> list[str]:
    return ["features", "--frames", str(root / "frames" / f"{GROUP}.parquet"), "--kind", "jd",
            "--name", "jd", "--cache", str(root / "cache"), "--out", str(out)]


def build_features(scratch: Path) -> Path:
    """Frames of one synthetic group and its jd features, stored in the cache ``root/cache``."""
    root = scratch / "lib"
    _frames(root)
    assert main(_features_argv(root, root / "first" / f"{GROUP}.parquet")) == 0
    return root


FEATURES = Format("feature-cache", build_features, _features_argv, output=f"{GROUP}.parquet")


def _halve(path: Path, column: str) -> None:
    """Rewrite the Parquet file ``path`` (a fresh inode) with ``column`` halved, metadata kept."""
    t = pq.read_table(path)
    t = t.set_column(t.schema.get_field_index(column), column, pa.array(t[column].to_numpy() / 2))
    path.unlink()
    pq.write_table(t.replace_schema_metadata(t.schema.metadata), path)


def _entry(root: Path) -> Path:
    (entry,) = (root / "cache").glob("*.parquet")
    return entry


@case(FEATURES, "entry-edited", expect=r"does not match its recorded digest", repaired=True)
def _(root: Path) -> Where:
    entry = _entry(root)
    _halve(entry, pq.read_schema(entry).names[-1])
    return Where(entry)


@case(FEATURES, "entry-truncated", expect=r"unreadable", repaired=True)
def _(root: Path) -> Where:
    entry = _entry(root)
    data = entry.read_bytes()
    entry.unlink()
    entry.write_bytes(data[: len(data) // 2])
    return Where(entry)


@case(FEATURES, "entry-without-digest", expect=r"does not match its recorded digest",
      repaired=True)
def _(root: Path) -> Where:
    entry = _entry(root)
    entry.with_name(entry.name + ".sha256").unlink()
    return Where(entry)


def _dtw_argv(root: Path, out: Path, cache: bool = True) -> list[str]:
    argv = ["dtw", "--features", str(root / "features" / f"{GROUP}.parquet"), "--name", "jd",
            "--tile-size", "2", "--quiet", "--out", str(out.parent)]
    return [*argv, "--cache", str(root / "cache")] if cache else argv


def build_dtw(scratch: Path) -> Path:
    """jd features of one synthetic group and their matrix, kept in the DTW cache
    ``root/cache``."""
    root = scratch / "lib"
    frames = _frames(root)
    assert main(["features", "--frames", str(frames), "--kind", "jd", "--name", "jd",
                 "--out", str(root / "features" / f"{GROUP}.parquet")]) == 0
    assert main(_dtw_argv(root, root / "first" / "m" / "_manifest.json")) == 0
    return root


DTW_CACHE = Format("dtw-cache", build_dtw, _dtw_argv, output="m/_manifest.json")


@case(DTW_CACHE, "distances-halved", expect=r"stored matrix is damaged \(part \S+ does not "
      r"match the digest", repaired=True)
def _(root: Path) -> Where:
    part = sorted((root / "cache").glob("*.parquet"))[0]
    _halve(part, "distance")
    return Where(root / "cache")


@case(DTW_CACHE, "manifest-without-digests", expect=r"records no digest of its parts",
      repaired=True)
def _(root: Path) -> Where:
    man = root / "cache" / "_manifest.json"
    data = json.loads(man.read_text())
    del data["part_sha256"]
    man.unlink()
    man.write_text(json.dumps(data))
    return Where(root / "cache")


def build_partial(scratch: Path) -> Path:
    """A finished matrix (``root/first/m``) and, staged for ``<scratch>/out/m``, one of its
    tiles sealed with its digest, as an interrupted run leaves it."""
    root = build_dtw(scratch)
    staging = scratch / "out" / "m.partial"
    staging.mkdir(parents=True)
    full = root / "full"
    assert main(_dtw_argv(root, full / "_manifest.json", cache=False)) == 0
    digests = json.loads((full / "_manifest.json").read_text())["part_sha256"]
    tile = sorted(full.glob("tile-*.parquet"))[0]
    shutil.copyfile(tile, staging / tile.name)
    (staging / f"{tile.name}.sha256").write_text(digests[tile.name] + "\n")
    return root


def _partial_argv(root: Path, out: Path) -> list[str]:
    return _dtw_argv(root, out, cache=False)


PARTIAL = Format("dtw-partial", build_partial, _partial_argv, output="m/_manifest.json")


def _staged(root: Path) -> Path:
    (tile,) = (root.parent / "out" / "m.partial").glob("tile-*.parquet")
    return tile


@case(PARTIAL, "tile-edited", expect=r"does not match its recorded digest", repaired=True)
def _(root: Path) -> Where:
    tile = _staged(root)
    _halve(tile, "distance")
    return Where(tile)


@case(PARTIAL, "tile-truncated", expect=r"does not match its recorded digest", repaired=True)
def _(root: Path) -> Where:
    tile = _staged(root)
    data = tile.read_bytes()
    tile.write_bytes(data[: len(data) // 2])
    return Where(tile)
