"""BVH ingest speed: srbp's reader (parse + vectorised forward kinematics) against bvhio.

On the six real CMU takes of ``../shared/data/cmu_pairs`` (or ``--cmu DIR``), in process,
measures the frames per second of

1. ``srbp.io.bvh.parse(path).positions()``: every joint's world position on every frame;
2. ``bvhio.readAsHierarchy(path)`` followed by ``loadPose(f)`` and ``PositionWorld`` of every
   joint on every frame (bvhio's way to world positions);

each the best of ``--repeat`` passes over all six files (imports excluded), and the largest
difference between the two (metres, 1 unit = 5.644 cm), with the calibration loop of
``bench_workflow.py`` before and after (the shared machine's speed drifts). Prints the
figures and writes them to ``benchmarks/results/bvh.json``. Run: ``python benchmarks/bench_bvh.py``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np

from srbp.io import bvh

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchlib import bvhio_positions, calibration_loop

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "benchmarks" / "results" / "bvh.json"
TAKES = ("18_01", "19_01", "20_11", "21_11", "22_07", "23_07")
CMU_UNIT_M = 0.0254 / 0.45


def ours(path: Path) -> np.ndarray:
    return bvh.parse(path).positions()


def with_bvhio(path: Path) -> np.ndarray:
    return bvhio_positions(path)[1]


def best_pass(fn, paths: list[Path], repeat: int) -> tuple[float, list[np.ndarray]]:
    best, result = float("inf"), []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = [fn(p) for p in paths]
        best = min(best, time.perf_counter() - t0)
    return best, result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cmu", type=Path, default=REPO.parent / "shared" / "data" / "cmu_pairs")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    paths = [args.cmu / f"{t}.bvh" for t in TAKES]
    ours(paths[0])
    with_bvhio(paths[0])  # warm both
    calib = [calibration_loop()]
    t_ours, pos_ours = best_pass(ours, paths, args.repeat)
    t_lib, pos_lib = best_pass(with_bvhio, paths, args.repeat)
    calib.append(calibration_loop())
    frames = sum(p.shape[0] for p in pos_ours)
    diff = max(float(np.abs(a - b).max()) for a, b in zip(pos_ours, pos_lib, strict=True))
    result = {
        "files": [p.name for p in paths],
        "frames": frames,
        "joints": int(pos_ours[0].shape[1]),
        "srbp_seconds": round(t_ours, 4),
        "srbp_frames_per_second": round(frames / t_ours),
        "bvhio_version": metadata.version("bvhio"),
        "bvhio_seconds": round(t_lib, 4),
        "bvhio_frames_per_second": round(frames / t_lib),
        "speedup": round(t_lib / t_ours, 1),
        "max_difference_m": float(f"{diff * CMU_UNIT_M:.3g}"),
        "repeat": args.repeat,
        "calibration_loop_s": {"before": calib[0], "after": calib[1]},
        "command": "python benchmarks/bench_bvh.py",
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
