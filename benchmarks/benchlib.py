"""What the benchmarks share: the calibration loops, Snakemake runs and their job figures, and
bvhio's world positions of a BVH file (the reference of ``bench_bvh.py`` and of
``tests/io/test_bvh.py``).

The benchmarks import it as ``benchlib`` (their folder is on ``sys.path`` when run as scripts;
the others insert it); the tests as ``benchmarks.benchlib``. It imports only the standard
library and numpy at module level.
"""

from __future__ import annotations

import csv
import shutil
import subprocess
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def squares_loop(n: int) -> int:
    """``n`` multiply-adds of a pure-Python loop (the loop of ``bench_workflow.py``)."""
    s = 0
    for i in range(n):
        s += i * i
    return s


def modulo_loop(n: int) -> int:
    """``n`` modulo-adds of a pure-Python loop (the loop of ``bench_people.py``)."""
    s = 0
    for i in range(n):
        s += i % 7
    return s


def calibration_loop(loop: Callable[[int], int] = squares_loop, n: int = 5_000_000,
                     digits: int | None = 3) -> float:
    """Seconds of the fixed CPU-bound ``loop(n)``, best of 3 (rounded to ``digits``; None =
    not rounded): the shared machine's speed at the moment (larger = slower).

    The default, 5 M multiply-adds rounded to ms, is the figure ``calibration_loop_s`` of
    ``bench_workflow``, ``bench_inbox``, ``bench_query``, ``bench_search`` and ``bench_bvh``;
    ``bench_people`` records ``modulo_loop`` over 2 M, unrounded.
    """
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        loop(n)
        best = min(best, time.perf_counter() - t)
    return best if digits is None else round(best, digits)


def snakemake_exe() -> str:
    """The ``snakemake`` beside this interpreter (the venv's, activated or not), else PATH's."""
    beside = Path(sys.executable).parent / "snakemake"
    return str(beside) if beside.exists() else shutil.which("snakemake") or "snakemake"


def snakemake_cmd(work: Path, cores: int, *extra: str, exe: str | None = None) -> list[str]:
    """``snakemake`` (``exe``, default :func:`snakemake_exe`) on the repository's Snakefile in
    the scratch folder ``work``."""
    return [exe or snakemake_exe(), "-s", str(REPO / "Snakefile"), "--directory", str(work),
            "--cores", str(cores), *extra]


def run_snakemake(cmd: list[str], who: str, **kw) -> tuple[float, subprocess.CompletedProcess]:
    """Wall seconds and the finished process of ``cmd``; exits naming ``who`` if it fails."""
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, **kw)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        print(res.stderr[-4000:], file=sys.stderr)
        raise SystemExit(f"{who}: snakemake failed ({res.returncode})")
    return wall, res


def count_jobs(log: str) -> dict[str, int]:
    """Rule -> jobs a Snakemake run executed, from its log (``rule NAME:`` lines)."""
    counts: dict[str, int] = defaultdict(int)
    for line in log.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] in ("rule", "localrule") and parts[1].endswith(":"):
            counts[parts[1][:-1]] += 1
    return dict(sorted(counts.items()))


def job_seconds(results: Path, since: float | None = None) -> dict[str, dict[str, float]]:
    """Rule -> {jobs, job_seconds} from the ``benchmark:`` TSV files under ``results`` (those
    written at or after the epoch time ``since`` when given); job-seconds rounded to 10 ms."""
    out: dict[str, dict[str, float]] = defaultdict(lambda: {"jobs": 0, "job_seconds": 0.0})
    for f in sorted((results / "benchmarks").rglob("*.tsv")):
        if since is not None and f.stat().st_mtime < since:
            continue
        rule = f.relative_to(results / "benchmarks").parts[0]
        with f.open() as fh:
            row = next(csv.DictReader(fh, delimiter="\t"))
        out[rule]["jobs"] += 1
        out[rule]["job_seconds"] += float(row["s"])
    return {k: {"jobs": int(v["jobs"]), "job_seconds": round(v["job_seconds"], 2)}
            for k, v in sorted(out.items())}


def print_per_rule(per_rule: dict[str, dict[str, float]]) -> None:
    """One line per rule: its jobs and job-seconds."""
    for rule, r in per_rule.items():
        print(f"  {rule:24s} {r['jobs']:3d} jobs {r['job_seconds']:7.1f} s")


def bvhio_positions(path: Path) -> tuple[list[str], np.ndarray]:
    """Joint names and world positions (frames, joints, 3; file units) of every joint on every
    frame of a BVH file, by bvhio (``readAsHierarchy``, then ``loadPose`` and
    ``PositionWorld`` per frame; float32 inside)."""
    import bvhio

    root = bvhio.readAsHierarchy(str(path))
    layout = root.layout()
    n = root.getKeyframeRange()[1] + 1
    out = np.empty((n, len(layout), 3))
    for f in range(n):
        root.loadPose(f)
        for k, (joint, _, _) in enumerate(layout):
            out[f, k] = tuple(joint.PositionWorld)
    return [j.Name for j, _, _ in layout], out
