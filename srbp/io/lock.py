"""Advisory locks between processes that write the same output (``fcntl.flock``).

Two kinds of writers share a folder and must not interleave:

* two ``srbp dtw`` processes with one ``--out`` (or one ``--cache``): each holds the lock of its
  output while it builds and swaps it in, and a second writer **waits** for the first
  (:func:`exclusive` with ``wait=True``), then writes a complete matrix of its own;
* two Snakemake runs on one results folder (Snakemake's own lock is per working directory):
  the workflow takes the results folder's lock for the whole run without waiting
  (:func:`hold_results_lock`) and a second run is **refused** with one line naming the holder,
  since Snakemake deletes a job's outputs before it runs and so would delete what the first run
  is reading.

A lock is a hidden file beside what it guards (``.<name>.lock``; a results folder's run lock is
inside the folder, ``<results>/.srbp-run.lock``, so that a run writes nothing outside its
results folder) holding the holder's pid,
host, working directory and start time (for the messages). The kernel releases a lock when
its process ends, however it ends (a SIGKILL too), so a stale file never blocks anyone; lock
files are never deleted (deleting one while another process waits on it would let a third
take a second, different lock). ``flock`` works across processes of one machine and, on
Linux, over NFS (emulated with byte-range locks).

``srbp run`` (the scheduled command) tells a dead run from a live one by the results folder's
lock: each run records its results folder in its working folder (:func:`remember_results`),
and :func:`results_lock_holder` tries that folder's lock without keeping it.
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from srbp.errors import SrbpError
from srbp.layout import Layout

log = logging.getLogger(__name__)


class LockHeldError(SrbpError):
    """The lock is held by another process and the caller does not wait."""


def lock_path(target: str | Path) -> Path:
    """The lock file guarding ``target``: ``<parent>/.<name>.lock``."""
    target = Path(target).absolute()
    return target.with_name(f".{target.name}.lock")


def _holder(fh: IO[str]) -> str:
    """Who holds the lock, as written in the lock file (``"unknown"`` when unreadable)."""
    try:
        fh.seek(0)
        info = json.loads(fh.read() or "{}")
    except (OSError, ValueError):
        return "unknown process"
    if not info:
        return "unknown process"
    return (f"pid {info.get('pid')} on {info.get('host')}, started {info.get('started')}, "
            f"working directory {info.get('cwd')}")


def _acquire(target: str | Path, wait: bool, what: str) -> IO[str]:
    path = lock_path(target)
    path.parent.mkdir(parents=True, exist_ok=True)
    fh = open(path, "a+", encoding="utf-8")  # noqa: SIM115 (kept open while held)
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fh)
            if not wait:
                raise LockHeldError(f"{target}: {what} is in use by another process ({holder})"
                               ) from None
            log.warning("%s: waiting for another writer of this %s (%s)", target, what, holder)
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
            log.info("%s: lock acquired after waiting", target)
        fh.seek(0)
        fh.truncate()
        fh.write(json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                             "cwd": os.getcwd(),
                             "started": time.strftime("%Y-%m-%d %H:%M:%S %Z")}))
        fh.flush()
    except BaseException:
        fh.close()
        raise
    return fh


@contextmanager
def exclusive(target: str | Path, wait: bool = True, what: str = "output") -> Iterator[Path]:
    """Hold the lock of ``target`` for the ``with`` block; yields the lock file's path.

    ``wait=False`` raises :class:`LockHeldError` (naming the holder) instead of waiting. Not
    re-entrant: a process that already holds the lock of ``target`` must not take it again.
    """
    fh = _acquire(target, wait, what)
    try:
        yield lock_path(target)
    finally:
        fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
        fh.close()


def results_lock_target(results: str | Path) -> Path:
    """What a run's lock of ``results`` guards: ``<results>/srbp-run`` (lock file
    ``<results>/.srbp-run.lock``, inside the results folder)."""
    return Path(Layout(str(results)).run_lock())


#: lock files this process holds until it exits (see :func:`hold_results_lock`)
_HELD: dict[str, IO[str]] = {}


def hold_results_lock(results: str | Path) -> Path:
    """Take the lock of a results folder until this process exits; refuse if it is held.

    Raises :class:`LockHeldError` with a one-line message naming the other run. Taking it again in
    the same process is a no-op.
    """
    key = str(Path(results).absolute())
    if key not in _HELD:
        try:
            _HELD[key] = _acquire(results_lock_target(results), wait=False,
                                  what="results folder")
        except LockHeldError as exc:
            raise LockHeldError(f"{exc}; another workflow is writing this results folder: wait for "
                           "it to finish, or give this run its own `results:` folder") from None
    return lock_path(results_lock_target(results))


def results_lock_holder(results: str | Path) -> str | None:
    """Who holds the run lock of ``results`` (pid, host, start, working directory), or
    ``None`` when no live process does (the lock is only tried, never kept)."""
    path = lock_path(results_lock_target(results))
    if not path.is_file():
        return None
    with open(path, "a+", encoding="utf-8") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return _holder(fh)
        fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
    return None


#: where a workflow run records its results folder in its working folder (for ``srbp run``)
RUNS_RECORD = ".snakemake/srbp-results.json"


def remember_results(results: str | Path, workdir: str | Path = ".") -> None:
    """Record ``results`` (absolute) as the last results folder of a run in ``workdir``
    (:data:`RUNS_RECORD`: ``last`` and every folder seen), for :func:`remembered_results`."""
    record = Path(workdir) / RUNS_RECORD
    seen = remembered_results(workdir)
    path = str(Path(results).absolute())
    data = {"last": path, "all": sorted({*seen, path})}
    record.parent.mkdir(parents=True, exist_ok=True)
    tmp = record.with_name(f".{record.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data))
    os.replace(tmp, record)


def remembered_results(workdir: str | Path = ".", last: bool = False) -> list[str]:
    """The results folders that runs in ``workdir`` recorded (``last``: only the latest);
    empty when none did or the record is unreadable."""
    try:
        data = json.loads((Path(workdir) / RUNS_RECORD).read_text())
    except (OSError, ValueError):
        return []
    if not isinstance(data, dict):
        return []
    if last:
        return [data["last"]] if isinstance(data.get("last"), str) else []
    return [p for p in data.get("all", []) if isinstance(p, str)]

