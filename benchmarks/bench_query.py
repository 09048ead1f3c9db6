"""``srbp query`` against the SBU library: one capture end to end, warm and in a fresh process.

Needs the results of a workflow run with SBU (``features/sbu/``, ``index/sbu.parquet``,
``models/sbu/<model>/``). Captures: ``--captures`` SBU sequence folders of the release
(seeded choice; they are in the library too, which changes nothing in the work done: features,
DTW to all 282 sequences per representation, the model).

Measured: **warm** = :meth:`srbp.query.engine.Engine.answer` in a process that has loaded the
model and library once (read, features, DTW to every sequence, every classifier of the model),
best of 3 per capture after one warm-up, median over the captures; the library load time;
**fresh process** = wall time of ``srbp query CAPTURE --library ... --dataset sbu --model M``
as a new process (interpreter start, imports, numba cache load, library load, the answer),
best and worst of ``--runs``.

Also recorded: the CPU time (user + system) of each, which a shared machine's load inflates
less than the wall time.

Run: ``python benchmarks/bench_query.py --results /path/to/results [--model selected]
[--captures 5] [--runs 3]``; prints the figures, writes ``benchmarks/results/query.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchlib import calibration_loop  # noqa: E402

OUT = REPO / "benchmarks" / "results" / "query.json"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=REPO / "results")
    ap.add_argument("--sbu", type=Path, default=REPO.parent / "shared" / "data" / "sbu_clean")
    ap.add_argument("--dataset", default="sbu")
    ap.add_argument("--model", default=None)
    ap.add_argument("--captures", type=int, default=5)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()

    from srbp.query.engine import Engine

    seqs = sorted(p.parent for p in args.sbu.glob("s*/*/*/skeleton_pos.txt"))
    rng = np.random.default_rng(11)
    picks = [seqs[i] for i in sorted(rng.choice(len(seqs), args.captures, replace=False))]
    t = time.perf_counter()
    engine = Engine(args.results, args.dataset, args.model)
    load_s = time.perf_counter() - t
    warm, warm_cpu = [], []
    for p in picks:
        engine.answer(p)
        times, cpu = [], []
        for _ in range(3):
            t, c = time.perf_counter(), time.process_time()
            a = engine.answer(p)
            times.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
        warm.append(min(times))
        warm_cpu.append(min(cpu))
        print(f"{p}: {a.predictions[a.primary]['label']}, nearest "
              f"{a.neighbours[0]['sequence_id']}, warm {min(times):.4f} s")
    fresh, fresh_cpu = [], []
    cmd = [str(Path(sys.executable).parent / "srbp"), "query", str(picks[0]), "--library",
           str(args.results), "--dataset", args.dataset]
    if args.model:
        cmd += ["--model", args.model]
    for _ in range(args.runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        fresh.append(time.perf_counter() - t)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        fresh_cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    summary = {
        "benchmark": "bench_query",
        "library_sequences": len(engine.reps[0].ids),
        "model": engine.evaluation,
        "representations": [r.rep.name for r in engine.reps],
        "classifiers": list(engine.model.fitted),
        "library_load_s": round(load_s, 3),
        "warm_answer_s_median": round(statistics.median(warm), 4),
        "warm_answer_s_max": round(max(warm), 4),
        "warm_answer_cpu_s_median": round(statistics.median(warm_cpu), 4),
        "fresh_process_s_best": round(min(fresh), 3),
        "fresh_process_cpu_s_best": round(min(fresh_cpu), 3),
        "fresh_process_s_worst": round(max(fresh), 3),
        "captures": [str(p) for p in picks],
        "calibration_loop_s (about 0.21 at the machine's usual speed)": calibration_loop(),
        "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()],
        "command": "python benchmarks/bench_query.py --results <results with SBU models>",
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
