"""``benchmarks/memwatch.py``: the ``/proc/<pid>/status`` fields, the ``srbp`` command lines,
the per-stage peaks, and one poll of a real ``srbp``-named process holding a known array."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarks.memwatch import (
    MIB,
    MemWatch,
    ProcessPeak,
    parse_status,
    srbp_subcommand,
    stage_peaks,
)

#: a real ``/proc/<pid>/status`` (its memory lines, and the ones around them)
STATUS = """Name:\tsrbp
Umask:\t0022
State:\tR (running)
Pid:\t4242
VmPeak:\t 1861244 kB
VmSize:\t 1796740 kB
VmHWM:\t  412968 kB
VmRSS:\t  398208 kB
RssAnon:\t  301056 kB
RssFile:\t   97152 kB
RssShmem:\t       0 kB
VmData:\t  512000 kB
VmSwap:\t       0 kB
Threads:\t3
"""


def test_the_status_memory_fields_are_read_in_bytes() -> None:
    assert parse_status(STATUS) == {"VmRSS": 398208 * 1024, "RssAnon": 301056 * 1024,
                                    "RssFile": 97152 * 1024, "RssShmem": 0, "VmSwap": 0}
    # VmRSS is the sum of the three resident kinds
    s = parse_status(STATUS)
    assert s["VmRSS"] == s["RssAnon"] + s["RssFile"] + s["RssShmem"]


def test_a_zombie_status_has_no_memory_fields() -> None:
    assert parse_status("Name:\tsrbp\nState:\tZ (zombie)\nPid:\t7\nThreads:\t1\n") == {}
    assert parse_status("") == {}


@pytest.mark.parametrize(("cmdline", "sub"), [
    # the console script through its interpreter (how the kernel runs a #! script)
    (["/venv/bin/python", "/venv/bin/srbp", "evaluate", "--index", "i.parquet"], "evaluate"),
    (["/usr/bin/python3.11", "-u", "/venv/bin/srbp", "dtw-folds", "--out", "x"], "dtw-folds"),
    (["python3", "-X", "dev", "/venv/bin/srbp", "figure3"], "figure3"),
    (["/venv/bin/srbp", "--quiet", "model", "--spec", "{}"], "model"),
    (["srbp", "report"], "report"),
    (["python", "-m", "srbp", "select", "--metrics", "m.json"], "select"),
    (["python", "-msrbp", "ingest"], "ingest"),
    (["srbp", "--help"], None),
    (["srbp"], None),
    # not srbp commands: the shell that runs one, another module or script, an inline program
    (["/bin/bash", "-c", "set -euo pipefail; srbp evaluate --index x > log 2>&1"], None),
    (["python", "-m", "snakemake", "--cores", "2"], None),
    (["/venv/bin/python", "/venv/bin/snakemake", "-s", "Snakefile"], None),
    (["python", "-c", "import srbp"], None),
    (["python", "/venv/bin/srbp-other", "dtw"], None),
    ([], None),
])
def test_srbp_commands_and_their_subcommand(cmdline: list[str], sub: str | None) -> None:
    assert srbp_subcommand(cmdline) == sub


def test_stage_peaks_take_each_stages_largest_process_per_figure() -> None:
    a = ProcessPeak(1, "evaluate", "evaluation", anon=300 * MIB, rss=400 * MIB, samples=5)
    b = ProcessPeak(2, "select", "evaluation", anon=100 * MIB, rss=500 * MIB, samples=2)
    c = ProcessPeak(3, "dtw", "dtw", anon=MIB // 2, rss=MIB, shmem=MIB, samples=1)
    never = ProcessPeak(4, "model", "models")  # exited before its first read
    assert stage_peaks([a, b, c, never]) == {
        "dtw": {"processes": 1, "peak_anon_mib": 0.5, "peak_vmrss_mib": 1.0,
                "peak_shmem_mib": 1.0},
        "evaluation": {"processes": 2, "peak_anon_mib": 300.0, "peak_vmrss_mib": 500.0,
                       "peak_shmem_mib": 0.0}}
    peak = ProcessPeak(5, "dtw", "dtw")
    peak.update(parse_status(STATUS))
    peak.update({"RssAnon": 1, "VmRSS": 2})
    assert (peak.anon, peak.rss, peak.samples) == (301056 * 1024, 398208 * 1024, 2)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="Linux /proc only")
def test_a_poll_reads_the_anonymous_memory_of_an_srbp_child(tmp_path: Path) -> None:
    """A child run as ``python .../srbp evaluate`` holding a 1,000 x 1,000 float64 array
    (7.6 MiB, touched) is seen with at least that much anonymous memory; a child that is not
    an srbp command is not seen."""
    script = tmp_path / "srbp"
    script.write_text("import sys\nimport numpy as np\na = np.ones((1000, 1000))\n"
                      "print('ready', flush=True)\nsys.stdin.read()\n")
    other = tmp_path / "other"
    other.write_text(script.read_text())
    procs = [subprocess.Popen([sys.executable, str(p), "evaluate", "--x"], text=True,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE)
             for p in (script, other)]
    try:
        for p in procs:
            assert p.stdout.readline() == "ready\n"
        watch = MemWatch(os.getpid(), lambda cmdline: "evaluation")
        watch.poll()
        watch.poll()
    finally:
        for p in procs:
            p.communicate("")
    peaks = [p for p in watch.peaks if p.pid == procs[0].pid]
    assert len(peaks) == 1 and not [p for p in watch.peaks if p.pid == procs[1].pid]
    (peak,) = peaks
    assert (peak.command, peak.stage, peak.samples) == ("evaluate", "evaluation", 2)
    assert 8 * 1000 * 1000 <= peak.anon <= peak.rss
