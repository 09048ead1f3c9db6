"""Atomic file writing: a temporary file beside the target, renamed over it when complete.

A failed or interrupted writer never leaves a half-written output under the target's name.
The temporary file is created private (``tempfile.mkstemp``: mode 0600); before the rename it
gets the mode a plain ``open()`` would have given it under the process's umask (0644 under the
usual 022), so that colleagues and Dask workers or cluster jobs of other accounts can read a
shared ``results/``; folders made by :func:`link_tree` likewise get 0777 minus the umask.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from srbp.io.jsonfile import json_safe


def current_umask() -> int:
    """The process's umask (from ``/proc/self/status`` on Linux; elsewhere by setting and
    restoring it, which is not atomic with respect to other threads creating files)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def plain_mode(directory: bool = False) -> int:
    """The mode ``open()`` (0666) or ``mkdir()`` (0777) gives a new file or folder under the
    current umask."""
    return (0o777 if directory else 0o666) & ~current_umask()


@contextmanager
def atomic_target(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it to ``path``, else delete it.

    The parent folder is created if needed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        # a file the caller replaced by a hard link (link_file) keeps its source's mode
        if os.path.isfile(tmp) and not os.path.islink(tmp) and os.stat(tmp).st_nlink == 1:
            os.chmod(tmp, plain_mode())
        os.replace(tmp, path)
        if os.path.lexists(tmp):  # two links to one file: the rename did nothing
            os.unlink(tmp)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(text: str, path: str | Path) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns ``path``."""
    with atomic_target(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json_atomic(obj: object, path: str | Path) -> Path:
    """Write ``obj`` as JSON indented by 2 (key order kept) atomically; returns ``path``.

    Non-finite floats are written as ``null`` and NumPy scalars as numbers
    (:func:`srbp.io.jsonfile.json_safe`).
    """
    return write_text_atomic(json.dumps(json_safe(obj), indent=2) + "\n", path)


def _link_or_copy(src: str | Path, dst: str | Path) -> None:
    """Hard-link ``src`` as ``dst``; copy where links are impossible (other file system)."""
    try:
        os.link(src, dst)
    except OSError:
        shutil.copyfile(src, dst)


def link_file(src: str | Path, dst: str | Path) -> Path:
    """Make ``dst`` a hard link (or copy) of ``src``, atomically replacing an older ``dst``."""
    with atomic_target(dst) as tmp:
        tmp.unlink()
        _link_or_copy(src, tmp)
    return Path(dst)


def replace_dir(src: str | Path, dst: str | Path) -> Path:
    """Put the finished folder ``src`` in place as ``dst``, replacing an older ``dst`` whole.

    Both must be on one file system (``src`` beside ``dst``). An older ``dst`` is first moved
    aside under a fresh hidden name, then deleted, so that readers see either the old folder
    or the new one, never a mixture.
    """
    src, dst = Path(src), Path(dst)
    old = None
    if dst.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{dst.name}.old.", dir=dst.parent))
        os.replace(dst, old)
    os.replace(src, dst)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return dst


@contextmanager
def atomic_dir(path: str | Path) -> Iterator[Path]:
    """Yield a new empty folder beside ``path``; on success it replaces ``path`` whole
    (:func:`replace_dir`), else it is deleted. The folder gets the mode ``mkdir()`` gives under
    the umask (not ``mkdtemp``'s private 0700). The parent folder is created if needed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        os.chmod(tmp, plain_mode(directory=True))
        yield tmp
        replace_dir(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def link_tree(src: str | Path, dst: str | Path) -> Path:
    """Make folder ``dst`` a hard-linked (or copied) replica of folder ``src``, swapped in whole.

    Readers see either the old ``dst`` or the new one, never a mixture.
    """
    src, dst = Path(src), Path(dst)
    with atomic_dir(dst) as tmp:
        shutil.copytree(src, tmp, copy_function=_link_or_copy, dirs_exist_ok=True)
    return dst
