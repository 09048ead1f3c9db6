"""Cost of comparing with people unordered: matrix time against people in file order.

On the real SBU feature files of a workflow run (``--features-root``, default
``results/sbu/features/sbu``, the README's SBU study), for each representation of the default
config that the study computes under both protocols (JD, JD velocity, SRBP limb, SRBP body, RP,
the paper's RP + SRBP limb), loads the feature blocks as ``srbp dtw`` does and times the matrix
as the DTW job computes it (``compute_matrix_dataset``, one thread, tile 256, written to a
scratch folder): with people in file order and with people unordered (``--people unordered``:
the minimum over the two person orders, the winner stored). Runs alternate between the two
protocols, best of ``--repeats``; the target is unordered / ordered <= 2.2 for two people. Also
records how often the exchanged order wins and by how much the distances drop.

Prints the figures and writes ``benchmarks/results/people.json``. Run:
``python benchmarks/bench_people.py --features-root <results>/features/sbu``. The machine is
shared: the figures are single short runs; the ratio of interleaved runs is steadier than
either time.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import benchlib

REPO = benchlib.REPO
RESULTS = benchlib.RESULTS
FEATURES = REPO / "results" / "sbu" / "features" / "sbu"  # the README's SBU study
TARGET = 2.2
#: representation -> feature sets joined (as in config/config.yaml)
REPRESENTATIONS = {
    "jd": ["jd"],
    "jd_vel": ["jd_vel"],
    "srbp_limb": ["srbp_limb"],
    "srbp_body": ["srbp_body"],
    "rp": ["rp"],
    "srbp_paper": ["rp", "srbp_limb"],
}


def calibration_loop() -> float:
    """Seconds of this benchmark's fixed pure-Python loop (2 M modulo-adds, best of 3,
    unrounded): the machine's speed at the moment. The ``calibration_loop_s`` of
    ``people.json`` are of this loop, not of bench_workflow's 5 M multiply-adds."""
    return benchlib.calibration_loop(benchlib.modulo_loop, 2_000_000, digits=None)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--features-root", type=Path, default=FEATURES)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()

    import numpy as np

    from srbp.dtw.blocks import load_blocks, people_arguments
    from srbp.dtw.store import read_matrix, read_permutations
    from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset

    calib0 = calibration_loop()
    rows = []
    for rep, fsets in REPRESENTATIONS.items():
        blocks = [sorted((args.features_root / f).glob("*.parquet")) for f in fsets]
        if not all(blocks):
            print(f"{rep}: feature files missing under {args.features_root}; skipped")
            continue
        ids, seqs, _, name, digest = load_blocks(blocks)
        perms, people = people_arguments(blocks, "unordered")
        work = Path(tempfile.mkdtemp(prefix="srbp-bench-people-"))
        times = {"ordered": [], "unordered": []}
        try:
            # warm-up (numba cache load) on a few sequences, both kernels
            for p, key in ((None, MatrixKey(name, digest)),
                           (perms, MatrixKey(name, digest, people=people))):
                compute_matrix_dataset(ids[:6], seqs[:6], work / "warm", key, perms=p,
                                       progress=False)
            for r in range(args.repeats):
                for protocol in ("ordered", "unordered"):
                    p = perms if protocol == "unordered" else None
                    key = MatrixKey(name, digest, people=people if p is not None else None)
                    out = work / f"{protocol}{r}"
                    t0 = time.perf_counter()
                    compute_matrix_dataset(ids, seqs, out, key, n_jobs=args.threads,
                                           progress=False, perms=p)
                    times[protocol].append(time.perf_counter() - t0)
            _, Do = read_matrix(work / "ordered0")
            _, Du = read_matrix(work / "unordered0")
            _, W, _ = read_permutations(work / "unordered0")
        finally:
            shutil.rmtree(work, ignore_errors=True)
        iu = np.triu_indices(len(ids), 1)
        ratio = min(times["unordered"]) / min(times["ordered"])
        row = {
            "representation": rep, "features": fsets, "n": len(ids),
            "d": int(seqs[0].shape[1]), "pairs": len(iu[0]),
            "ordered_s": min(times["ordered"]), "unordered_s": min(times["unordered"]),
            "ordered_runs_s": times["ordered"], "unordered_runs_s": times["unordered"],
            "ratio": ratio, "target": TARGET, "met": ratio <= TARGET,
            "swap_wins_fraction": float((W[iu] == 1).mean()),
            "median_relative_drop": float(np.median(1 - Du[iu] / Do[iu])),
            "never_above_ordered": bool((Du[iu] <= Do[iu] * (1 + 1e-9)).all()),
        }
        rows.append(row)
        print(f"{rep:<11} N={row['n']} d={row['d']:<4} file order {row['ordered_s']:.3f} s, "
              f"unordered {row['unordered_s']:.3f} s: x{ratio:.2f} (target <= {TARGET}); "
              f"exchanged order wins {100 * row['swap_wins_fraction']:.1f} % of pairs",
              flush=True)
    calib1 = calibration_loop()
    report = {
        "command": "python benchmarks/bench_people.py --features-root "
                   f"{args.features_root}" + (f" --threads {args.threads}"
                                              if args.threads != 1 else ""),
        "threads": args.threads,
        "repeats": args.repeats,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "load_average": os.getloadavg()},
        "calibration_loop_s": [calib0, calib1],
        "note": "shared 2-core machine: best of interleaved runs; the ratio is the figure",
        "rows": rows,
        "max_ratio": max((r["ratio"] for r in rows), default=None),
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "people.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"max ratio x{report['max_ratio']:.2f}; wrote {RESULTS / 'people.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
