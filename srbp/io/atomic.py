"""Atomic file writing: a temporary file beside the target, renamed over it when complete.

A failed or interrupted writer never leaves a half-written output under the target's name.
The temporary file is created private (``tempfile.mkstemp``: mode 0600); before the rename it
gets the mode a plain ``open()`` would have given it under the process's umask (0644 under the
usual 022), so that colleagues and Dask workers or cluster jobs of other accounts can read a
shared ``results/``; folders made by :func:`link_tree` likewise get 0777 minus the umask.

Folders are replaced by exchanging the two names in one rename (Linux ``renameat2`` with
``RENAME_EXCHANGE``), so a reader never finds the folder missing; where the file system cannot
exchange, the older folder is moved aside and the new one renamed in its place (a window of
microseconds, which readers such as :func:`srbp.query.model.load` retry over). Concurrent
writers of one folder each succeed (the last to swap wins) and leave no older copy behind.

A write that fails because the disk is full or the file-size limit is reached
(``ENOSPC``, ``EDQUOT``, ``EFBIG``) is re-raised as an :class:`OSError` naming the target file
(or folder), so the command prints one line saying which output could not be written.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from srbp.io.jsonfile import json_safe

#: errors of a full disk or of the file-size limit (``ulimit -f``)
FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
_RENAME_EXCHANGE = 2
#: attempts of a swap that other writers of the same folder keep interrupting
SWAP_ATTEMPTS = 1000


def _full_disk(exc: OSError) -> bool:
    """Whether ``exc`` says the disk is full or the file-size limit is reached (pyarrow's
    errors carry the errno in their text only)."""
    if exc.errno in FULL:
        return True
    text = str(exc)
    return exc.errno is None and any(os.strerror(e) in text for e in FULL)


def _naming(exc: OSError, path: Path) -> OSError:
    """``exc`` as an :class:`OSError` naming ``path`` (the output being written)."""
    code = exc.errno if exc.errno in FULL else next(
        (e for e in FULL if os.strerror(e) in str(exc)), errno.ENOSPC)
    return OSError(code, f"cannot be written: {os.strerror(code)}", str(path))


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
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        if _full_disk(exc):
            raise _naming(exc, path) from None
        raise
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


def _libc_renameat2():  # -> the C function, or None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                   ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


_RENAMEAT2 = _libc_renameat2()
_AT_FDCWD = -100


def exchange(a: str | Path, b: str | Path) -> bool:
    """Exchange the paths ``a`` and ``b`` (both existing) in one rename; ``False`` where the
    system or file system cannot (then nothing happened). Other errors raise ``OSError``."""
    if _RENAMEAT2 is None:
        return False
    rc = _RENAMEAT2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EPERM):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _move_aside_and_rename(src: Path, dst: Path) -> bool:
    """Without an exchange: move ``dst`` aside, rename ``src`` to it, delete the older folder;
    whether ``src`` is in place (``False``: another writer got in first; try again)."""
    old = Path(tempfile.mkdtemp(prefix=f".{dst.name}.old.", dir=dst.parent))
    try:
        with contextlib.suppress(FileNotFoundError):  # another writer moved it first
            os.replace(dst, old)
        try:
            os.rename(src, dst)
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
            return False
        return True
    finally:
        shutil.rmtree(old, ignore_errors=True)


def replace_dir(src: str | Path, dst: str | Path) -> Path:
    """Put the finished folder ``src`` in place as ``dst``, replacing an older ``dst`` whole.

    Both must be on one file system (``src`` beside ``dst``). An older ``dst`` is exchanged
    with ``src`` in one rename (:func:`exchange`; where that is impossible, moved aside under
    a fresh hidden name first), then deleted: readers see either the old folder or the new
    one, never a mixture, and (with the exchange) never no folder. Another writer swapping
    the same ``dst`` meanwhile makes this one retry (at most :data:`SWAP_ATTEMPTS` times);
    the last to swap wins.
    """
    src, dst = Path(src), Path(dst)
    for _ in range(SWAP_ATTEMPTS):
        try:
            os.rename(src, dst)  # no dst (or an empty one): done
            return dst
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
        try:
            if exchange(src, dst):
                shutil.rmtree(src, ignore_errors=True)  # the older folder, now at src
                return dst
        except FileNotFoundError:
            continue  # another writer moved dst meanwhile: rename again
        if _move_aside_and_rename(src, dst):
            return dst
    raise OSError(errno.EBUSY, f"could not be replaced in {SWAP_ATTEMPTS} attempts "
                  "(other writers keep replacing it)", str(dst))


def being_replaced(path: str | Path) -> bool:
    """Whether a writer is at work on folder ``path`` (a hidden ``.<name>.*`` sibling of
    :func:`atomic_dir` or :func:`replace_dir` exists): a reader that found ``path`` missing
    or changing under it should look again."""
    path = Path(path)
    try:
        return any(path.parent.glob(f".{glob_escape(path.name)}.*"))
    except OSError:
        return False


def glob_escape(name: str) -> str:
    """``name`` with the glob characters ``*?[`` taken literally."""
    return "".join(f"[{c}]" if c in "*?[" else c for c in name)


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
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if _full_disk(exc):
            raise _naming(exc, path) from None
        raise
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
