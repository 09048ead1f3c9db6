"""Atomic writing and linked replicas."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from srbp.io import atomic
from srbp.io.atomic import atomic_dir, atomic_target, link_file, link_tree, write_text_atomic


def test_failed_writer_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "out.txt"
    with pytest.raises(RuntimeError), atomic_target(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert not target.exists()
    assert list(target.parent.iterdir()) == []


def test_write_replaces_whole_file(tmp_path: Path) -> None:
    target = write_text_atomic("one\n", tmp_path / "a.txt")
    write_text_atomic("two\n", target)
    assert target.read_text() == "two\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_link_file_shares_the_inode_and_replaces(tmp_path: Path) -> None:
    src = write_text_atomic("data", tmp_path / "src.txt")
    dst = write_text_atomic("old", tmp_path / "c" / "dst.txt")
    link_file(src, dst)
    assert dst.read_text() == "data" and dst.stat().st_ino == src.stat().st_ino
    src.unlink()  # the replica survives the deletion of its source (Snakemake deletes outputs)
    assert dst.read_text() == "data"
    dst2 = link_file(dst, tmp_path / "d.txt")
    link_file(dst, dst2)  # linking a file onto a link of itself leaves no temporary behind
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c", "d.txt"]
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["dst.txt"]


def test_link_tree_swaps_the_whole_folder(tmp_path: Path) -> None:
    src = tmp_path / "m"
    (src / "x").mkdir(parents=True)
    write_text_atomic("1", src / "a.parquet")
    write_text_atomic("2", src / "x" / "b.parquet")
    cache = tmp_path / "cache" / "m"
    write_text_atomic("stale", cache / "old.parquet")
    link_tree(src, cache)
    assert sorted(p.relative_to(cache).as_posix() for p in cache.rglob("*.parquet")) == [
        "a.parquet", "x/b.parquet",
    ]
    assert sorted(p.name for p in cache.parent.iterdir()) == ["m"]


def test_atomic_dir_replaces_whole_or_not_at_all(tmp_path: Path) -> None:
    out = tmp_path / "models" / "m"
    with atomic_dir(out) as tmp:
        (tmp / "model.json").write_text("1")
        assert not out.exists()
    assert (out / "model.json").read_text() == "1"
    with pytest.raises(RuntimeError), atomic_dir(out) as tmp:
        (tmp / "model.json").write_text("half")
        raise RuntimeError("writer failed")
    assert (out / "model.json").read_text() == "1"  # the old folder, untouched
    with atomic_dir(out) as tmp:
        (tmp / "other.json").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == ["other.json"]  # replaced whole
    assert sorted(p.name for p in out.parent.iterdir()) == ["m"]  # no temporary left


MODES = """
import json, os, sys
import pyarrow as pa
from srbp.io.atomic import (atomic_dir, current_umask, link_tree, write_json_atomic,
                            write_text_atomic)
from srbp.io.parquet import write_atomic
os.umask(int(sys.argv[2], 8))
root = sys.argv[1]
paths = [str(write_text_atomic("x", f"{root}/a.md")), str(write_json_atomic({}, f"{root}/b.json")),
         str(write_atomic(pa.table({"v": [1]}), f"{root}/c.parquet"))]
link_tree(root, root + "-copy")
with atomic_dir(root + "-model-copy") as tmp:
    pass
paths += [root + "-copy", root + "-copy/c.parquet", root + "-model-copy"]
with open(f"{root}/plain", "w"):
    pass
print(json.dumps({"umask": current_umask(), "modes": {p: os.stat(p).st_mode & 0o777 for p in paths},
                  "plain": os.stat(f"{root}/plain").st_mode & 0o777}))
"""


@pytest.mark.parametrize("umask, file_mode, dir_mode", [("022", 0o644, 0o755),
                                                        ("077", 0o600, 0o700)])
def test_atomic_writes_get_the_mode_of_a_plain_open(
    tmp_path: Path, umask: str, file_mode: int, dir_mode: int
) -> None:
    import json
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-c", MODES, str(tmp_path / "out"), umask],
                         capture_output=True, text=True, check=True)
    got = json.loads(res.stdout)
    assert got["umask"] == int(umask, 8) and got["plain"] == file_mode
    for path, mode in got["modes"].items():
        want = dir_mode if path.endswith("-copy") else file_mode  # folders: -copy
        assert mode == want, (path, oct(mode))


_WRITER = """
import sys
from pathlib import Path
from srbp.io.atomic import atomic_dir
target, tag, n = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
for k in range(n):
    with atomic_dir(target) as tmp:
        for j in range(3):
            (tmp / f"{j}.txt").write_text(f"{tag} {k}")
"""


def _python(code: str, *args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", code, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_two_writers_of_one_folder_both_succeed_and_leave_no_old_copy(tmp_path: Path) -> None:
    """Two processes replacing one folder 300 times each: every write succeeds, a reader
    never finds the folder (or one of its files) missing once it exists, and no hidden older
    copy is left behind."""
    target = tmp_path / "model"
    procs = [_python(_WRITER, str(target), tag, "300") for tag in ("a", "b")]
    seen = 0
    while any(p.poll() is None for p in procs):
        if seen == 0 and not target.exists():
            continue
        assert target.is_dir()
        assert all((target / f"{j}.txt").read_text() for j in range(3))
        seen += 1
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err[-2000:]
    assert sorted(f.name for f in tmp_path.iterdir()) == ["model"]  # no .model.* left
    assert len({f.read_text() for f in target.iterdir()}) == 1  # one writer's last write
    assert seen > 0


def test_replace_dir_without_exchange_still_replaces(tmp_path: Path, monkeypatch) -> None:
    """Where the file system cannot exchange two names, the older folder is moved aside."""
    monkeypatch.setattr(atomic, "_RENAMEAT2", None)
    target = tmp_path / "m"
    for k in range(3):
        with atomic_dir(target) as tmp:
            (tmp / "x").write_text(str(k))
    assert (target / "x").read_text() == "2"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["m"]


_FULL = """
import resource, sys
from srbp.cli import main
resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
sys.exit(main(sys.argv[1:]))
"""


def test_a_full_disk_is_one_line_naming_the_output(tmp_path: Path) -> None:
    """The file-size limit (``ulimit -f``: EFBIG) reached while writing an output: exit 2 and
    one line naming the file, no temporary file left."""
    import json

    target = tmp_path / "out" / "frames.parquet"
    spec = json.dumps({"seed": 1, "n_sets": 2, "sequences_per_class": 1})
    p = _python(_FULL, "ingest", "--dataset", "synthetic", "--spec", spec, "--group", "p01p02",
                "--out", str(target))
    _, err = p.communicate(timeout=120)
    lines = [ln for ln in err.splitlines() if ": error: " in ln]
    assert p.returncode == 2 and len(lines) == 1, err[-2000:]
    assert "Traceback" not in err
    assert lines[0].endswith(f": error: {target}: cannot be written: File too large"), lines
    assert not target.exists() and not list(target.parent.glob(".*"))
