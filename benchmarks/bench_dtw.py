"""DTW distance matrices: srbp.dtw against dtaidistance, and the tiled path at scale.

1. SBU shape: 282 sequences, lengths 10-46 from a seeded RNG, smooth random-walk features
   (d = 435, Joint Distance size, and d = 36). If ``results/sbu/features/sbu/jd/*.parquet`` exists,
   the real Joint Distance features replace the synthetic d = 435 set (the report says which).
   Times ``srbp.dtw.distance_matrix(n_jobs=THREADS)`` (best of 2 after a warm-up) against
   ``dtaidistance.dtw_ndim.distance_matrix_fast(parallel=True)`` with OMP_NUM_THREADS=THREADS
   (one run), checks the largest relative difference and prints the speed-up.  A stress set
   (d = 435, offset x100, every sequence also present with 1e-7 noise) measures the cost of
   the exact recomputation of cancellation-prone cells.
2. Scale: N = 250, 500, 1000, 2000 sequences of the synthetic dataset (their SRBP limb inter
   features, d = 36, step 0.09 m; lengths 10-46) through the tiled
   Dask path (``compute_matrix_dataset``, tile 256, threaded scheduler, THREADS threads) into a
   scratch directory: seconds, pairs/s, peak RSS above the baseline (psutil, sampled every 10 ms)
   and the growth exponent of time in N.

Prints the figures, writes ``benchmarks/results/dtw.json`` (``dtw_quick.json`` with ``--quick``:
N = 250, 500 and 141 sequences in part 1) and the printed report beside it as ``.txt``.
Run: ``python benchmarks/bench_dtw.py [--quick] [--threads 2]``.  The machine is shared: the
figures are single short runs and noisy.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"
FEATURES = REPO / "results" / "sbu" / "features" / "sbu"  # the README's SBU study


def _threads_arg() -> int:
    if "--threads" in sys.argv:
        return int(sys.argv[sys.argv.index("--threads") + 1])
    return 2


# dtaidistance's OpenMP pool must be sized before it is imported
os.environ.setdefault("OMP_NUM_THREADS", str(_threads_arg()))

import numpy as np  # noqa: E402
import psutil  # noqa: E402
from dtaidistance import dtw_ndim  # noqa: E402

from srbp.dtw import DTW_CODE_VERSION, DTWStats, distance_matrix  # noqa: E402
from srbp.dtw.store import load_feature_sequences  # noqa: E402
from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset  # noqa: E402

LINES: list[str] = []


def say(text: str) -> None:
    """Print and keep for the .txt report."""
    print(text, flush=True)
    LINES.append(text)


def walks(rng: np.random.Generator, n: int, d: int) -> list[np.ndarray]:
    """Feature-like sequences: smooth random walks around an offset, lengths 10-46."""
    base = 1.0 + 0.3 * rng.random(d)
    out = []
    for t in rng.integers(10, 47, size=n):
        steps = rng.normal(scale=0.02, size=(int(t), d))
        out.append(base + 0.1 * rng.normal(size=d) + np.cumsum(steps, axis=0))
    return out


class PeakRSS:
    """Samples the process RSS in a thread; ``peak - baseline`` in MiB."""

    def __init__(self, every: float = 0.01) -> None:
        self.proc = psutil.Process()
        self.every = every
        self.base = self.peak = self.proc.memory_info().rss
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, self.proc.memory_info().rss)
            time.sleep(self.every)

    def __enter__(self) -> PeakRSS:
        self._t.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._t.join()
        self.peak = max(self.peak, self.proc.memory_info().rss)

    @property
    def mib(self) -> float:
        return (self.peak - self.base) / 2**20


def compare(seqs: list[np.ndarray], label: str, threads: int) -> dict:
    """Ours vs dtaidistance on one set of sequences."""
    distance_matrix(seqs[:4], n_jobs=threads)  # numba warm-up (cached compile)
    ours = []
    for _ in range(2):
        stats = DTWStats()
        t0 = time.perf_counter()
        M = distance_matrix(seqs, n_jobs=threads, stats=stats)
        ours.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    R = dtw_ndim.distance_matrix_fast(seqs, parallel=True)
    t_ref = time.perf_counter() - t0
    iu = np.triu_indices(len(seqs), 1)
    rel = float(np.max(np.abs(M[iu] - R[iu]) / R[iu]))
    rec = {
        "data": label,
        "n": len(seqs),
        "d": int(seqs[0].shape[1]),
        "mean_length": float(np.mean([len(s) for s in seqs])),
        "pairs": len(iu[0]),
        "ours_s": min(ours),
        "dtaidistance_s": t_ref,
        "speedup": t_ref / min(ours),
        "max_rel_diff": rel,
        "exact_cell_fraction": stats.exact_cells / stats.cells,
    }
    say(
        f"  {label:<38} N={rec['n']} d={rec['d']:<4} ours {rec['ours_s']:.3f} s, "
        f"dtaidistance {t_ref:.3f} s, speed-up x{rec['speedup']:.1f}, max rel diff {rel:.1e}, "
        f"exact cells {rec['exact_cell_fraction']:.1e}"
    )
    return rec


def synthetic_pool(n: int, threads: int) -> list[np.ndarray]:
    """SRBP limb inter features (36 dims, step 0.09 m) of ``n`` synthetic-dataset sequences."""
    from concurrent.futures import ThreadPoolExecutor

    from srbp.datasets import synthetic
    from srbp.features import srbp
    from srbp.topology import load

    per_set = 8 * 3  # 8 classes x 3 repeats
    cfg = synthetic.SyntheticSettings(n_participants=12, n_sets=-(-n // per_set),
                                    sequences_per_class=3)
    caps = [c for g in synthetic.groups(cfg) for c in synthetic.generate_group(g, cfg)][:n]
    topo = load("kinect15")
    with ThreadPoolExecutor(threads) as ex:
        return list(ex.map(lambda c: srbp(c.positions.astype(np.float64), topo)[0], caps))


def scale_run(sizes: list[int], threads: int, tile: int) -> list[dict]:
    t0 = time.perf_counter()
    pool = synthetic_pool(max(sizes), threads)
    say(f"  features: SRBP limb (36 dims) of {len(pool)} synthetic-dataset sequences "
        f"({time.perf_counter() - t0:.1f} s to extract)")
    out = []
    for n in sizes:
        work = Path(tempfile.mkdtemp(prefix="srbp-bench-dtw-"))
        try:
            ids = [f"seq{i:05d}" for i in range(n)]
            with PeakRSS() as mem:
                t0 = time.perf_counter()
                res = compute_matrix_dataset(
                    ids, pool[:n], work / "m", MatrixKey("bench", "x"), tile_size=tile,
                    n_jobs=threads, progress=False,
                )  # fmt: skip
                dt = time.perf_counter() - t0
            disk = sum(f.stat().st_size for f in (work / "m").glob("*.parquet"))
        finally:
            shutil.rmtree(work, ignore_errors=True)
        rec = {
            "n": n,
            "pairs": res.evaluations,
            "tiles": res.tiles_total,
            "seconds": dt,
            "pairs_per_s": res.evaluations / dt,
            "peak_rss_mib_above_baseline": mem.mib,
            "peak_rss_mib": mem.peak / 2**20,
            "disk_mib": disk / 2**20,
        }
        out.append(rec)
        say(
            f"  N={n:<5} tiles {rec['tiles']:<4} {dt:7.2f} s  {rec['pairs_per_s']:>10,.0f} pairs/s"
            f"  peak RSS {rec['peak_rss_mib']:6.0f} MiB (+{mem.mib:5.1f})"
            f"  on disk {rec['disk_mib']:.1f} MiB"
        )
    if len(out) > 1:
        x = np.log([r["n"] for r in out])
        y = np.log([r["seconds"] for r in out])
        slope = float(np.polyfit(x, y, 1)[0])
        say(f"  time ~ N^{slope:.2f} (pairs grow as N^2)")
        for r in out:
            r["growth_exponent"] = slope
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller run")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--tile-size", type=int, default=256)
    ap.add_argument("--features-root", type=Path, default=FEATURES,
                    help="folder with the real SBU feature sets jd/ and srbp_limb/ (from a "
                    "workflow run); synthetic walks stand in where absent")
    args = ap.parse_args()
    n_sbu = 141 if args.quick else 282
    sizes = [250, 500] if args.quick else [250, 500, 1000, 2000]
    say(f"srbp.dtw benchmark ({DTW_CODE_VERSION}), {args.threads} threads, "
        f"{psutil.cpu_count()} CPUs (shared machine: noisy, single short runs)")  # fmt: skip
    say("1. SBU-shaped distance matrix, ours vs dtaidistance.distance_matrix_fast(parallel=True)")
    rng = np.random.default_rng(282)
    sbu: list[dict] = []
    for fset, d in (("jd", 435), ("srbp_limb", 36)):
        real = sorted((args.features_root / fset).glob("*.parquet"))
        if real:
            _, seqs, excluded = load_feature_sequences(real)
            label = f"real SBU {fset} ({len(real)} files, {len(excluded)} excluded)"
            sbu.append(compare(seqs[:n_sbu], label, args.threads))
        else:
            sbu.append(compare(walks(rng, n_sbu, d), f"synthetic walks (no real {fset} found)",
                               args.threads))  # fmt: skip
    stress = walks(rng, n_sbu // 2, 435)
    stress = [s * 100.0 for s in stress]
    stress += [s + 1e-7 * rng.normal(size=s.shape) for s in stress]
    sbu.append(compare(stress, "near-duplicate stress (exact path)", args.threads))
    say(f"2. tiled path (tile {args.tile_size}, threaded scheduler), d=36, lengths 10-46")
    scale = scale_run(sizes, args.threads, args.tile_size)
    report = {
        "command": "python benchmarks/bench_dtw.py" + (" --quick" if args.quick else ""),
        "threads": args.threads,
        "machine": {"cpus": psutil.cpu_count(), "python": platform.python_version()},
        "note": "shared 2-core machine; single short runs, noisy",
        "sbu_shape": sbu,
        "scale": scale,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    stem = "dtw_quick" if args.quick else "dtw"
    (RESULTS / f"{stem}.json").write_text(json.dumps(report, indent=2) + "\n")
    (RESULTS / f"{stem}.txt").write_text("\n".join(LINES) + "\n")
    print(f"wrote {RESULTS / (stem + '.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
