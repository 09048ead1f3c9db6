"""The peak anonymous memory of every ``srbp`` job of a running Snakemake workflow.

Snakemake's ``benchmark:`` files give a job's ``max_rss``: its resident set, sampled every few
seconds, file-backed pages included (``RssFile``: the shared libraries and the pages of every
memory-mapped file, read matrices and scratch files alike, which are the kernel's page cache:
it writes them back and evicts them under pressure). What a job holds of its own is its
*anonymous* memory: the heap, the NumPy arrays and the interpreter, ``RssAnon`` of
``/proc/<pid>/status`` (``VmRSS = RssAnon + RssFile + RssShmem``; ``RssShmem``, pages of
tmpfs files and shared memory, is memory too, and kept apart).

:class:`MemWatch` polls, from a background thread every ``interval`` seconds (default 0.15),
a root process (the ``snakemake`` of a run) and every descendant of it (``psutil.Process(pid)
.children(recursive=True)``); each one whose command line is an ``srbp`` command (the ``srbp``
console script, or ``python -m srbp``: :func:`srbp_subcommand`) is attributed, once, to a stage
by a caller's function of its command line, and its ``/proc/<pid>/status`` read
(:func:`parse_status`): per process the largest ``RssAnon``, ``VmRSS`` and ``RssShmem`` seen
(a process that exits between the listing and the read is skipped). Dask's worker threads are
in the job's process; a job's child processes (Dask's ``processes`` scheduler, not used by the
workflow) are not counted. A peak shorter than the interval can be missed, so the figures are
lower bounds of the true peaks, as ``max_rss`` is.

Linux only (``/proc``); imports the standard library and psutil (a Snakemake dependency).
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import psutil

#: the fields of ``/proc/<pid>/status`` a sample keeps (kB in the file, bytes here)
FIELDS = ("RssAnon", "VmRSS", "RssFile", "RssShmem", "VmSwap")
MIB = 2**20


def parse_status(text: str) -> dict[str, int]:
    """The memory fields (:data:`FIELDS`) of a ``/proc/<pid>/status`` text, in bytes.

    Each is a line ``Name:<tabs or spaces>VALUE kB``; a field absent from the text (a kernel
    without it, or a zombie process, which has no memory lines) is absent from the result.
    """
    out: dict[str, int] = {}
    for line in text.splitlines():
        name, sep, value = line.partition(":")
        if sep and name in FIELDS:
            parts = value.split()
            if parts and parts[0].isdigit():
                unit = parts[1].lower() if len(parts) > 1 else "b"
                out[name] = int(parts[0]) * (1024 if unit == "kb" else 1)
    return out


#: interpreter options that take the next argument (``python -X dev srbp ...``)
_PY_OPTION_ARG = ("-X", "-W", "-Q")


def srbp_subcommand(cmdline: list[str]) -> str | None:
    """The ``srbp`` subcommand a command line runs, or None if it is not an ``srbp`` command.

    ``srbp`` commands: ``[.../]srbp SUB ...`` (the console script run directly),
    ``[.../]python[3[.x]] [OPTIONS] [.../]srbp SUB ...`` (the console script through its
    interpreter, as the kernel runs a ``#!`` script) and ``python [OPTIONS] -m srbp SUB ...``.
    ``SUB`` is the first argument after ``srbp`` that is not an option (None if there is
    none: ``srbp --help``). A shell whose ``-c`` text contains ``srbp SUB`` is not an ``srbp``
    command.
    """
    if not cmdline:
        return None
    exe = os.path.basename(cmdline[0])
    rest: list[str] | None = None
    if exe == "srbp":
        rest = cmdline[1:]
    elif exe.startswith("python"):
        i = 1
        while i < len(cmdline):
            arg = cmdline[i]
            if arg == "-m" or (arg.startswith("-m") and len(arg) > 2):
                module = cmdline[i + 1] if arg == "-m" and i + 1 < len(cmdline) else arg[2:]
                rest = cmdline[i + 2:] if arg == "-m" else cmdline[i + 1:]
                if module != "srbp":
                    return None
                break
            if arg == "-c":
                return None
            if arg in _PY_OPTION_ARG:
                i += 2
                continue
            if arg.startswith("-"):
                i += 1
                continue
            if os.path.basename(arg) != "srbp":
                return None
            rest = cmdline[i + 1:]
            break
    if rest is None:
        return None
    return next((a for a in rest if not a.startswith("-")), None)


@dataclass
class ProcessPeak:
    """The largest memory figures seen of one process (bytes) over its ``samples`` reads."""

    pid: int
    command: str
    stage: str
    anon: int = 0
    rss: int = 0
    shmem: int = 0
    samples: int = 0

    def update(self, status: dict[str, int]) -> None:
        """Take one sample (:func:`parse_status`'s fields) into the peaks."""
        self.anon = max(self.anon, status.get("RssAnon", 0))
        self.rss = max(self.rss, status.get("VmRSS", 0))
        self.shmem = max(self.shmem, status.get("RssShmem", 0))
        self.samples += 1


def stage_peaks(peaks: list[ProcessPeak]) -> dict[str, dict[str, float]]:
    """Per stage: its sampled processes, and the peak anonymous memory, resident set and
    shared memory (MiB, 2 decimals) of its largest process by each figure."""
    out: dict[str, dict[str, float]] = {}
    for p in peaks:
        if not p.samples:
            continue
        s = out.setdefault(p.stage, {"processes": 0, "peak_anon_mib": 0.0,
                                     "peak_vmrss_mib": 0.0, "peak_shmem_mib": 0.0})
        s["processes"] += 1
        s["peak_anon_mib"] = max(s["peak_anon_mib"], round(p.anon / MIB, 2))
        s["peak_vmrss_mib"] = max(s["peak_vmrss_mib"], round(p.rss / MIB, 2))
        s["peak_shmem_mib"] = max(s["peak_shmem_mib"], round(p.shmem / MIB, 2))
    return dict(sorted(out.items()))


class MemWatch:
    """Poll ``root`` (a pid) and its ``srbp`` descendants for their memory (module docstring).

    ``stage(cmdline)`` names the stage of an ``srbp`` process from its command line.
    ``interval`` is in seconds. Use as a context manager around the run, or call
    :meth:`poll` directly; :attr:`peaks` holds one :class:`ProcessPeak` per process seen.
    """

    def __init__(self, root: int, stage: Callable[[list[str]], str],
                 interval: float = 0.15, proc: Path = Path("/proc")) -> None:
        self.root, self.stage, self.interval, self.proc = root, stage, interval, proc
        #: (pid, create time) -> the peaks of an ``srbp`` process
        self._seen: dict[tuple[int, float], ProcessPeak] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def peaks(self) -> list[ProcessPeak]:
        """One entry per ``srbp`` process seen, in the order first seen."""
        return list(self._seen.values())

    def poll(self) -> None:
        """One sample of the root and every current descendant that is an ``srbp`` command."""
        try:
            root = psutil.Process(self.root)
            processes = [root, *root.children(recursive=True)]
        except psutil.Error:
            return
        for child in processes:
            try:
                key = (child.pid, child.create_time())
                peak = self._seen.get(key)
                if peak is None:
                    # not yet an srbp command: asked again at every poll, since a shell's
                    # process becomes the job's when it execs (same pid, same start time)
                    cmdline = child.cmdline()
                    sub = srbp_subcommand(cmdline)
                    if sub is None:
                        continue
                    peak = self._seen[key] = ProcessPeak(child.pid, sub, self.stage(cmdline))
                status = parse_status((self.proc / str(child.pid) / "status").read_text())
                if "RssAnon" in status:
                    peak.update(status)
            except (psutil.Error, OSError):
                continue  # exited between the listing and the read

    def _loop(self) -> None:
        while not self._stop.wait(self.interval):
            self.poll()

    def __enter__(self) -> MemWatch:
        self._thread = threading.Thread(target=self._loop, name="memwatch", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()


def run_watched(cmd: list[str], who: str, stage: Callable[[list[str]], str],
                interval: float = 0.15, **kw) -> tuple[float, subprocess.CompletedProcess,
                                                       list[ProcessPeak]]:
    """Run ``cmd`` (output captured, as text) under a :class:`MemWatch`: its wall seconds,
    the finished process and the peaks of its ``srbp`` descendants; exits naming ``who`` if
    it fails (as ``benchlib.run_snakemake``)."""
    t0 = time.perf_counter()
    with (subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           **kw) as proc,
          MemWatch(proc.pid, stage, interval) as watch):
        out, err = proc.communicate()
    wall = time.perf_counter() - t0
    res = subprocess.CompletedProcess(cmd, proc.returncode, out, err)
    if res.returncode != 0:
        print(res.stderr[-4000:], file=sys.stderr)
        raise SystemExit(f"{who}: snakemake failed ({res.returncode})")
    return wall, res, watch.peaks
