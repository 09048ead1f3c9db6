"""Benchmark of feature extraction on the real SBU frames.

    python benchmarks/bench_features.py            # all 21 sets
    python benchmarks/bench_features.py --quick    # 3 sets, no subprocess jobs

Measures, on the frames Parquet files of the SBU groups (written once to a temporary folder):

- ms per two-person frame of each default feature set (rp, jd, srbp_limb, srbp_body at 0.09 m)
  on one core, everything included (read frames Parquet, compute, write features Parquet);
- the floor: the bare ``scipy.spatial.Delaunay`` calls on the same point sets, in the same run,
  and the ratio SRBP-limb / floor (target <= 1.3); SRBP's own mesh call (Qhull on the points
  moved into general position, ``srbp.features.relations.tetrahedralise``) is below that floor,
  so the time of the bare mesh calls and SRBP-limb / mesh calls are reported too;
- the speed-up of srbp_limb with 2 Dask workers, threaded and process schedulers (target >= 1.7);
- peak RSS of the process;
- whole-SBU wall time of the 4 default feature sets (target < 30 s on 2 cores): in one process
  with 2 threads; as the workflow runs them (one ``srbp features`` process per feature set over
  all groups, 2 threads each); and, for comparison, as one process per (group, feature set) run
  2 at a time (full mode only), the granularity the workflow does not use.

Writes ``benchmarks/results/features.json`` (``features-quick.json`` with ``--quick``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SBU = Path(os.environ.get("SRBP_SBU_ROOT", REPO.parent / "shared" / "data" / "sbu_clean"))
FEATURE_SETS = {
    "rp": {"kind": "rp"},
    "jd": {"kind": "jd"},
    "srbp_limb": {"kind": "srbp", "level": "limb", "pairs": "inter", "step": 0.09},
    "srbp_body": {"kind": "srbp", "level": "body", "pairs": "inter", "step": 0.09},
}


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def write_group_frames(out: Path, groups: list[str]) -> list[Path]:
    from srbp.datasets.sbu import read_group
    from srbp.frames import write_frames
    from srbp.topology import load

    topo = load("kinect15")
    paths = []
    for g in groups:
        p = out / f"{g}.parquet"
        write_frames(read_group(SBU / g), p, topo)
        paths.append(p)
    return paths


def time_extract(frames: list[Path], out: Path, name: str, threads: int, scheduler=None) -> float:
    """Seconds to extract one feature set of all ``frames`` groups in one call (one Dask graph
    over all groups' sequences, as a workflow job does)."""
    from srbp.features.extract import extract_groups

    t0 = time.perf_counter()
    extract_groups(
        [(p, out / f"{name}-{p.name}") for p in frames],
        name,
        FEATURE_SETS[name],
        threads,
        scheduler,
        progress=lambda _msg: None,
    )
    return time.perf_counter() - t0


def workflow_jobs(frames: list[Path], out: Path, threads: int = 2) -> float:
    """Wall seconds of the workflow's granularity: one ``srbp features`` process per feature
    set over all groups, ``threads`` Dask threads each, one after the other."""
    t0 = time.perf_counter()
    for name, spec in FEATURE_SETS.items():
        cmd = [sys.executable, "-m", "srbp.cli", "features", "--frames", *map(str, frames),
               "--out", *(str(out / f"wf-{name}-{p.name}") for p in frames), "--name", name,
               "--spec", json.dumps(spec), "--threads", str(threads)]
        subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def delaunay_floor(frames: list[Path], mesh: bool = False) -> tuple[float, int]:
    """Seconds of the bare Delaunay calls on the SRBP point sets, and the number of calls.

    ``mesh``: time SRBP's own call (:func:`srbp.features.relations.tetrahedralise`) instead of
    ``scipy.spatial.Delaunay`` on the original points.
    """
    from scipy.spatial import Delaunay

    from srbp.features.points import sample_points
    from srbp.features.relations import tetrahedralise
    from srbp.frames import read_captures
    from srbp.topology import load

    topo = load("kinect15")
    sets = []
    for p in frames:
        for c in read_captures(p, topo):
            fp = sample_points(c.positions, topo, 0.09)
            sets += [fp.points[fp.offsets[t] : fp.offsets[t + 1]] for t in range(fp.n_frames)]
    call = tetrahedralise if mesh else Delaunay
    t0 = time.perf_counter()
    for x in sets:
        call(x)
    return time.perf_counter() - t0, len(sets)


def subprocess_jobs(frames: list[Path], out: Path, parallel: int = 2) -> float:
    """Wall seconds of one CLI process per (group, feature set), ``parallel`` at a time."""
    cmds = [
        [
            sys.executable,
            "-m",
            "srbp.cli",
            "features",
            "--frames",
            str(p),
            "--out",
            str(out / f"job-{name}-{p.name}"),
            "--name",
            name,
            "--spec",
            json.dumps(spec),
            "--threads",
            "1",
        ]
        for p in frames
        for name, spec in FEATURE_SETS.items()
    ]
    t0 = time.perf_counter()
    with ThreadPoolExecutor(parallel) as ex:
        codes = list(ex.map(lambda c: subprocess.run(c, capture_output=True).returncode, cmds))
    if any(codes):
        raise RuntimeError(f"{sum(1 for c in codes if c)} feature jobs failed")
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 SBU sets, no subprocess jobs")
    ap.add_argument("--repeat", type=int, default=2, help="best of N for the one-core timings")
    ap.add_argument("--out", type=Path, help="result JSON (default benchmarks/results/...)")
    args = ap.parse_args()
    if not (SBU / "s01s02").is_dir():
        print(f"SBU release not found at {SBU}", file=sys.stderr)
        return 1
    from srbp.datasets import sbu

    groups = sbu.groups(SBU)[:3] if args.quick else sbu.groups(SBU)
    res: dict = {
        "mode": "quick" if args.quick else "full",
        "groups": len(groups),
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
    }
    with tempfile.TemporaryDirectory(prefix="bench-features-") as tmp:
        tmp = Path(tmp)
        frames = write_group_frames(tmp, groups)
        import pyarrow.parquet as pq

        n_frames = sum(pq.read_metadata(p).num_rows for p in frames) // 30
        res["frames"] = n_frames
        time_extract(frames[:1], tmp, "srbp_limb", 1)  # warm imports and caches

        one = {}
        for name in FEATURE_SETS:
            one[name] = min(time_extract(frames, tmp, name, 1) for _ in range(args.repeat))
        floor, n_calls = min(delaunay_floor(frames) for _ in range(args.repeat))
        assert n_calls == n_frames
        res["ms_per_frame_1core"] = {k: 1e3 * v / n_frames for k, v in one.items()}
        res["delaunay_floor_ms_per_frame"] = 1e3 * floor / n_frames
        res["srbp_limb_over_floor"] = one["srbp_limb"] / floor
        res["srbp_body_over_floor"] = one["srbp_body"] / floor
        mesh, _ = min(delaunay_floor(frames, mesh=True) for _ in range(args.repeat))
        res["srbp_mesh_calls_ms_per_frame"] = 1e3 * mesh / n_frames
        res["srbp_limb_over_mesh_calls"] = one["srbp_limb"] / mesh

        two_threads = min(time_extract(frames, tmp, "srbp_limb", 2) for _ in range(args.repeat))
        two_procs = time_extract(frames, tmp, "srbp_limb", 2, "processes")
        res["srbp_limb_2workers"] = {
            "threads_s": two_threads,
            "processes_s": two_procs,
            "speedup_threads": one["srbp_limb"] / two_threads,
            "speedup_processes": one["srbp_limb"] / two_procs,
        }
        t0 = time.perf_counter()
        for name in FEATURE_SETS:
            time_extract(frames, tmp, name, 2)
        res["all_sets_in_process_2threads_s"] = time.perf_counter() - t0
        res["peak_rss_mb"] = peak_rss_mb()
        res["all_sets_workflow_jobs_s"] = workflow_jobs(frames, tmp)
        if not args.quick:
            res["all_sets_subprocess_jobs_j2_s"] = subprocess_jobs(frames, tmp)
            res["subprocess_jobs"] = len(frames) * len(FEATURE_SETS)
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-c", "import srbp.features.extract, scipy.spatial"], check=True
        )
        res["job_startup_s"] = time.perf_counter() - t0

    print(json.dumps(res, indent=2))
    out = args.out or REPO / "benchmarks" / "results" / (
        "features-quick.json" if args.quick else "features.json"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2) + "\n")
    print_summary(res)
    return 0


def print_summary(res: dict) -> None:
    """One line of the main figures on stderr."""
    ms = res["ms_per_frame_1core"]
    print(
        f"{res['frames']} frames | 1 core ms/frame: "
        + ", ".join(f"{k} {v:.3f}" for k, v in ms.items())
        + f" | Delaunay floor {res['delaunay_floor_ms_per_frame']:.3f}"
        + f" | limb/floor {res['srbp_limb_over_floor']:.2f}"
        + f" | mesh calls {res['srbp_mesh_calls_ms_per_frame']:.3f}"
        + f" | limb/mesh {res['srbp_limb_over_mesh_calls']:.2f}"
        + f" | 2 workers x{res['srbp_limb_2workers']['speedup_threads']:.2f} (threads),"
        + f" x{res['srbp_limb_2workers']['speedup_processes']:.2f} (processes)"
        + f" | peak {res['peak_rss_mb']:.0f} MB",
        file=sys.stderr,
    )


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
