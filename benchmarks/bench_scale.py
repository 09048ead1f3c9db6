"""The study's cost as the dataset grows: NTU-like data at N sequences, the large-dataset
profile, a fitted cost model and its prediction for NTU RGB+D 120's mutual actions.

Data: ``N`` NTU-like ``.skeleton`` files (:mod:`ntu_like`: the synthetic generator's
two-person motion at 30 fps, 40-100 frames, on Kinect v2's 25 joints), read by the ``ntu``
kind (cross-subject protocol, resampled to 15 fps, mapped to kinect15) and run through the
whole workflow with ``profile: main`` (the main and pre-registered rows, people unordered, no
sweeps; ``config/README.md``) by ``snakemake --cores CORES`` in a scratch folder.

Measured per N: the wall time of the run; the job-seconds of each stage (the ``benchmark:``
files of the rules, grouped by :data:`STAGES`) and its jobs; two peak memory figures of the
largest job of each stage; the bytes on disk of the results folder and of the input files.

- ``peak_anon_mib``: the job's own memory, its peak *anonymous* resident memory (``RssAnon``
  of ``/proc/<pid>/status``: the heap, the NumPy arrays, the interpreter), sampled every
  ``--interval`` seconds (0.15) by :mod:`memwatch` in every ``srbp`` process of the run (a
  process's stage: :func:`stage_of_command`; the ``index`` and ``select`` jobs, which have
  no ``benchmark:`` file, count in their stages' peaks). The issue's limit applies to it.
- ``peak_rss_mib``: Snakemake's ``max_rss`` of the ``benchmark:`` files (sampled every few
  seconds), the whole resident set: the anonymous memory *and* the file-backed pages mapped
  into the process (shared libraries, memory-mapped files it reads, and the memory-mapped
  scratch files into which the evaluation, model and Figure 3 jobs put large input matrices
  and training rows). File-backed pages are the kernel's page cache, which writes them back
  and evicts them under pressure: not the job's own memory. Kept beside it for transparency.

A run's ``sampled_memory`` holds, per stage, the sampled processes and their largest peaks of
``RssAnon``, ``VmRSS`` and ``RssShmem`` (pages of tmpfs files and shared memory: memory, not
page cache; 0 when scratch files are on a disk).

Across N, per stage and per figure: the peak memory split into a fixed part, a part linear in
N and a number of N x N float64 arrays (:func:`memory_growth`; the limit of 2 applies to the
anonymous figure, ``nxn_arrays``; ``nxn_arrays_rss`` is max_rss's), and whether N = 5,000 ran
in 45 min.

Cost model (:func:`fit`): per stage, the exponent ``b`` of job-seconds ``t(N) = a * N**b``
by least squares on log-log over every N, and the local exponent between the two largest N
(1 for the per-sequence stages, 2 for DTW's pairs, once fixed costs no longer dominate). The
prediction at ``--predict`` sequences (default 24,000, NTU RGB+D 120's mutual actions) starts
from the largest N with the local exponent. On a ``distributed`` cluster of W workers of one
core each it takes the stages that spread over the cluster (ingest: one job per group;
features: one Dask task per sequence; DTW: one per tile, on the ``dask_scheduler``) as
``t / W``, evaluation and models as ``t / min(W, jobs)`` but at least their longest job (their
jobs run side by side; inside one, a fold's SVMs run in one process; the longest job keeps
its share of the stage measured at the largest N) and the report as ``t`` (its jobs run one
after the other). With it: the wall time for W = 2, 16 and 64, the ``floor_seconds`` no
number of workers goes below (the longest evaluation and model jobs, the report), and
``workers_for_target``, the fewest workers predicted to finish within ``target_seconds`` (one
hour; ``null`` when the floor is above; ``workers_for_target_text`` says it in words).

``--distributed`` checks the DTW part at the largest N: one matrix computed by ``srbp dtw``
in-process (local scheduler, 2 threads) and on a real local ``dask scheduler`` with two
``dask worker`` processes of one thread each: identical matrices, and the throughput ratio
(in-process time / distributed time; 2 single-thread workers against 2 threads, so about 1
when the cluster costs nothing).

Run: ``python benchmarks/bench_scale.py [--n 500 1000 2000 5000] [--cores 2]
[--scratch DIR] [--distributed] [--predict 24000] [--out FILE]``; prints the figures and
writes ``FILE`` (default ``benchmarks/results/scale.json``). Takes the machine for the whole
run (N = 5,000: tens of minutes): time it on a quiet machine. ``--refit FILE [--predict N]
[--out FILE]`` runs nothing: it recomputes the cost model from the runs recorded in ``FILE``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchlib import (
    REPO,
    RESULTS,
    calibration_loop,
    count_jobs,
    snakemake_cmd,
)
from memwatch import run_watched, srbp_subcommand, stage_peaks
from ntu_like import generate

OUT = RESULTS / "scale.json"
#: rule -> stage of the cost model
STAGES = {"ingest": "ingest", "index": "ingest", "features": "features", "dtw": "dtw",
          "dtw_folds": "dtw", "model": "models", "model_selected": "models",
          "report": "report", "figure3": "report"}
#: ``srbp`` subcommand -> the rule that runs it, where the names differ
SUBCOMMAND_RULES = {"dtw-folds": "dtw_folds", "query": "query_inbox"}
#: stages spread over the cluster's workers (the others: see the module docstring)
SPREAD = ("ingest", "features", "dtw")
WORKERS = (2, 16, 64)
#: the wall time the prediction's ``workers_for_target`` is found for (one hour), seconds
TARGET_SECONDS = 3600
#: the issue's limits: at most this many N x N float64 arrays in any job, and N = LIMIT_N in
#: at most LIMIT_SECONDS on 2 cores with the large-dataset profile
MAX_NXN, LIMIT_N, LIMIT_SECONDS = 2, 5000, 45 * 60


def stage_of(rule: str) -> str:
    """The cost-model stage of a Snakemake rule (evaluate* and select*: evaluation)."""
    return STAGES.get(rule, "evaluation" if rule.startswith(("evaluate", "select")) else rule)


def stage_of_command(cmdline: list[str]) -> str:
    """The cost-model stage of an ``srbp`` process from its command line: its subcommand's
    rule's (:data:`SUBCOMMAND_RULES`, else the subcommand itself; ``-`` as ``_``) through
    :func:`stage_of` (``model`` -> models, ``figure3`` and ``report`` -> report, ``select``
    -> evaluation, ``index`` -> ingest; ``summary``, run once at the end, is its own)."""
    sub = srbp_subcommand(cmdline) or "srbp"
    return stage_of(SUBCOMMAND_RULES.get(sub, sub.replace("-", "_")))


def study_config(files: Path, results: Path) -> dict:
    """The configuration of one run: the repository's, with the NTU-like files as its only
    dataset and the large-dataset profile."""
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    cfg.update({"results": str(results), "profile": "main", "threads": 1})
    cfg["datasets"] = {"ntu": {"kind": "ntu", "root": str(files), "protocol": "cross_subject",
                               "fps_out": 15}}
    return cfg


def stage_figures(results: Path, sampled: dict[str, dict[str, float]] | None = None
                  ) -> dict[str, dict[str, float]]:
    """Per stage: jobs, job-seconds and the longest job's seconds (``longest_job_seconds``) of
    the ``benchmark:`` files, the peak ``max_rss`` (MiB) of its largest job
    (``peak_rss_mib``) and, given the sampled peaks of the run
    (:func:`memwatch.stage_peaks`), its largest process's peak anonymous memory
    (``peak_anon_mib``, MiB; 0 for a stage no sample saw)."""
    out: dict[str, dict[str, float]] = {}
    for f in sorted((results / "benchmarks").rglob("*.tsv")):
        rule = f.relative_to(results / "benchmarks").parts[0]
        with f.open() as fh:
            row = next(csv.DictReader(fh, delimiter="\t"))
        s = out.setdefault(stage_of(rule), {"jobs": 0, "job_seconds": 0.0,
                                            "longest_job_seconds": 0.0, "peak_rss_mib": 0.0})
        s["jobs"] += 1
        s["job_seconds"] += float(row["s"])
        s["longest_job_seconds"] = max(s["longest_job_seconds"], float(row["s"]))
        rss = float(row["max_rss"]) if row.get("max_rss") not in (None, "", "-") else 0.0
        s["peak_rss_mib"] = max(s["peak_rss_mib"], rss)
    for stage, s in out.items():
        s["job_seconds"] = round(s["job_seconds"], 2)
        if sampled is not None:
            s["peak_anon_mib"] = sampled.get(stage, {}).get("peak_anon_mib", 0.0)
    return dict(sorted(out.items()))


def folder_bytes(path: Path) -> int:
    """Bytes on disk of the files under ``path``, each hard-linked file once (the caches hold
    hard links of the features and matrices)."""
    seen: dict[tuple[int, int], int] = {}
    for p in path.rglob("*"):
        if p.is_file() and not p.is_symlink():
            st = p.stat()
            seen[(st.st_dev, st.st_ino)] = st.st_size
    return sum(seen.values())


def run_one(n: int, args: argparse.Namespace) -> dict:
    """Generate (once) and run the study at ``n`` sequences; its figures."""
    files = args.scratch / f"ntu-like-{n}"
    t0 = time.perf_counter()
    generate(files, n)
    gen_s = time.perf_counter() - t0
    work = args.scratch / f"run-{n}"
    shutil.rmtree(work, ignore_errors=True)
    (work / "config").mkdir(parents=True)
    cfg = work / "config" / "scale.yaml"
    cfg.write_text(yaml.safe_dump(study_config(files, work / "results")))
    print(f"N = {n}: running the study ({files})", flush=True)
    wall, res, peaks = run_watched(snakemake_cmd(work, args.cores, "--configfile", str(cfg)),
                                   f"N = {n}", stage_of_command, args.interval)
    sampled = stage_peaks(peaks)
    stages = stage_figures(work / "results", sampled)
    row = {"n": n, "wall_seconds": round(wall, 1), "generate_seconds": round(gen_s, 1),
           "jobs": sum(count_jobs(res.stdout + res.stderr).values()),
           "job_seconds_total": round(sum(s["job_seconds"] for s in stages.values()), 1),
           "stages": stages, "sampled_memory": sampled,
           "results_bytes": folder_bytes(work / "results"),
           "input_bytes": folder_bytes(files)}
    row["wall_minutes"] = round(wall / 60, 1)
    row["results_mib"] = round(row["results_bytes"] / 2**20)
    row["input_mib"] = round(row["input_bytes"] / 2**20)
    print(json.dumps({k: v for k, v in row.items() if k not in ("stages", "sampled_memory")}),
          flush=True)
    for name, s in stages.items():
        print(f"  {name:12s} {s['jobs']:3d} jobs {s['job_seconds']:9.1f} job-s "
              f"peak anonymous {s['peak_anon_mib']:8.1f} MiB, max_rss {s['peak_rss_mib']:8.1f} MiB")
    return row


#: the peak memory figures of a stage (:func:`stage_figures`) that :func:`memory_growth` fits
MEMORY_FIGURES = {"anon": "peak_anon_mib", "rss": "peak_rss_mib"}


def quadratic_fit(points: list[tuple[int, float]]) -> dict[str, float]:
    """``m(N) = a + b N + c N^2`` by least squares over ``points`` (N, MiB; at least three
    N, sorted by N): ``fixed_mib`` (a: imports, fixed costs), ``mib_per_1000_sequences`` (b:
    frames, features, per-sequence tables), ``nxn_arrays`` (c / 8 bytes: the number of N x N
    float64 arrays held at the peak) and the peak at the largest N (``peak_mib_at_largest_n``).
    """
    n = np.array([p[0] for p in points], dtype=float)
    mem = np.array([p[1] * 2**20 for p in points])
    (a, b, c), *_ = np.linalg.lstsq(np.stack([np.ones_like(n), n, n * n], axis=1), mem,
                                    rcond=None)
    return {"fixed_mib": round(float(a) / 2**20, 1),
            "mib_per_1000_sequences": round(float(b) * 1000 / 2**20, 1),
            "nxn_arrays": round(float(c) / 8, 2),
            "peak_mib_at_largest_n": round(points[-1][1], 1)}


def memory_growth(rows: list[dict]) -> dict[str, dict]:
    """Per stage: its largest job's peak memory fitted over the runs by :func:`quadratic_fit`
    (at least three N), once per figure of :data:`MEMORY_FIGURES` that every run holds:
    ``anon`` (the peak anonymous memory, the job's own) and ``rss`` (``max_rss``, file-backed
    pages included; see the module docstring). ``nxn_arrays`` is the anonymous figure's
    number of N x N float64 arrays (the limit is 2), ``nxn_arrays_rss`` max_rss's; runs
    recorded before the anonymous memory was sampled give ``rss`` and ``nxn_arrays_rss``
    only."""
    rows = sorted(rows, key=lambda r: r["n"])
    out: dict[str, dict] = {}
    for stage in sorted({s for r in rows for s in r["stages"]}):
        runs = [r for r in rows if stage in r["stages"]]
        if len(runs) < 3:
            continue
        fits = {kind: quadratic_fit([(r["n"], r["stages"][stage][key]) for r in runs])
                for kind, key in MEMORY_FIGURES.items()
                if all(key in r["stages"][stage] for r in runs)}
        flat = {f"nxn_arrays{'' if kind == 'anon' else '_' + kind}": f["nxn_arrays"]
                for kind, f in fits.items()}
        out[stage] = {**flat, **fits}
    return out


def fit(rows: list[dict], predict: int) -> dict:
    """Per stage: the exponent ``b`` of ``t = a N^b`` fitted by least squares on log-log over
    every N (``exponent``), and the local one between the two largest N
    (``exponent_largest``), which extrapolates (fixed per-job costs flatten the curve at small
    N, so the all-N exponent underestimates the growth beyond the largest N); the job-seconds
    predicted at ``predict`` sequences from the largest N's time and the local exponent; and
    the wall time predicted on each of :data:`WORKERS`."""
    model: dict[str, dict] = {}
    for stage in sorted({s for r in rows for s in r["stages"]}):
        runs = [(r["n"], r["stages"][stage]) for r in rows
                if stage in r["stages"] and r["stages"][stage]["job_seconds"] > 0]
        if len(runs) < 2:
            continue
        n = np.array([k for k, _ in runs], dtype=float)
        t = np.array([f["job_seconds"] for _, f in runs], dtype=float)
        b, _ = np.polyfit(np.log(n), np.log(t), 1)
        local = float(np.log(t[-1] / t[-2]) / np.log(n[-1] / n[-2]))
        last = runs[-1][1]
        share = last.get("longest_job_seconds", last["job_seconds"] / last["jobs"]) / t[-1]
        predicted = float(t[-1] * (predict / n[-1]) ** local)
        model[stage] = {"exponent": round(float(b), 3), "exponent_largest": round(local, 3),
                        "points": len(runs), "jobs_at_largest_n": last["jobs"],
                        "longest_job_share": round(share, 3),
                        "predicted_job_seconds": round(predicted, 1),
                        "predicted_longest_job_seconds": round(predicted * share, 1)}
    walls = {str(w): round(predicted_wall(model, w), 1) for w in WORKERS}
    floor = predicted_wall(model, None)
    enough = workers_for(model, TARGET_SECONDS)
    return {"predict_n": predict, "stages": model, "predicted_wall_seconds_by_workers": walls,
            "predicted_wall_hours_by_workers": {w: round(t / 3600, 2) for w, t in walls.items()},
            "floor_seconds": round(floor, 1), "floor_hours": round(floor / 3600, 2),
            "target_seconds": TARGET_SECONDS, "workers_for_target": enough,
            "workers_for_target_text": (f"{enough} workers" if enough is not None else
                                        f"none: the floor is above {TARGET_SECONDS / 3600:g} h")}


def predicted_wall(model: dict[str, dict], workers: int | None) -> float:
    """Predicted wall seconds on ``workers`` one-core workers (``None``: as many as help):
    the :data:`SPREAD` stages' job-seconds / W; evaluation's and models' job-seconds /
    min(W, their jobs), but never less than their longest job (the job-seconds times the
    longest job's share at the largest N: the jobs differ, a combination's model is the
    largest); the report's whole (its jobs run one after the other)."""
    total = 0.0
    for stage, m in model.items():
        t, jobs = m["predicted_job_seconds"], m["jobs_at_largest_n"]
        if stage == "report":
            total += t
        elif stage in SPREAD:
            total += 0.0 if workers is None else t / workers
        else:
            longest = m.get("predicted_longest_job_seconds", t / jobs)
            total += max(longest, t / (jobs if workers is None else min(workers, jobs)))
    return total


def workers_for(model: dict[str, dict], target: float, most: int = 100_000) -> int | None:
    """The fewest workers whose :func:`predicted_wall` is at most ``target`` seconds; ``None``
    when no number of workers (up to ``most``) brings it there."""
    if predicted_wall(model, None) > target:
        return None
    return next((w for w in range(1, most + 1) if predicted_wall(model, w) <= target), None)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def distributed_check(n: int, args: argparse.Namespace) -> dict:
    """One matrix (JD, people unordered) in-process and on a local scheduler with two
    workers: equal, and the throughput ratio (see the module docstring)."""
    from srbp.dtw.store import read_matrix

    results = args.scratch / f"run-{n}" / "results"
    feats = sorted((results / "features" / "ntu" / "jd").glob("*.parquet"))
    exe = str(Path(sys.executable).parent / "srbp")
    base = [exe, "dtw", "--features", *map(str, feats), "--name", "jd", "--people",
            "unordered", "--quiet"]
    tmp = Path(tempfile.mkdtemp(dir=args.scratch))
    t = time.perf_counter()
    subprocess.run([*base, "--threads", "2", "--out", str(tmp / "local")], check=True)
    local_s = time.perf_counter() - t
    port = _free_port()
    bindir = Path(sys.executable).parent
    procs = [subprocess.Popen([str(bindir / "dask"), "scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    address = f"tcp://127.0.0.1:{port}"
    try:
        time.sleep(3)
        for _ in range(2):
            procs.append(subprocess.Popen(
                [str(bindir / "dask"), "worker", address, "--nthreads", "1", "--nworkers", "1",
                 "--no-dashboard", "--memory-limit", "0"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}))
        time.sleep(5)
        t = time.perf_counter()
        subprocess.run([*base, "--scheduler", address, "--out", str(tmp / "cluster")],
                       check=True)
        cluster_s = time.perf_counter() - t
    finally:
        for p in reversed(procs):
            p.terminate()
            p.wait(timeout=30)
    ids_a, a = read_matrix(tmp / "local")
    ids_b, b = read_matrix(tmp / "cluster")
    ids_w, w = read_matrix(results / "dtw" / "ntu" / "jd.unordered")
    return {"n": n, "matrix": "jd.unordered", "in_process_seconds": round(local_s, 2),
            "cluster_seconds": round(cluster_s, 2),
            "throughput_ratio": round(local_s / cluster_s, 3),
            "identical": bool(ids_a == ids_b and np.array_equal(a, b)),
            "identical_to_workflow": bool(ids_a == ids_w and np.array_equal(a, w))}


def refit(path: Path, predict: int, out: Path) -> int:
    """Recompute ``model`` of the results file ``path`` from its ``runs`` (nothing rerun: the
    measured figures stay as recorded) and write the file to ``out``."""
    results = json.loads(path.read_text())
    results["model"] = fit(results["runs"], predict)
    return write_results(results, out)


def write_results(results: dict, out: Path) -> int:
    """Print the cost model of ``results`` and write ``results`` to ``out``; 0."""
    print(json.dumps(results["model"], indent=1))
    out.write_text(json.dumps(results, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, nargs="+", default=[500, 1000, 2000, 5000])
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--scratch", type=Path, default=Path(tempfile.gettempdir()) / "srbp-scale")
    ap.add_argument("--distributed", action="store_true")
    ap.add_argument("--predict", type=int, default=24_000)
    ap.add_argument("--interval", type=float, default=0.15,
                    help="seconds between two samples of the jobs' memory (default 0.15)")
    ap.add_argument("--out", type=Path, default=OUT,
                    help=f"the results file (default {OUT.relative_to(REPO)})")
    ap.add_argument("--refit", type=Path, metavar="FILE",
                    help="run nothing: recompute the cost model of results file FILE from its "
                         "measured runs (with --predict) and write it to --out")
    args = ap.parse_args()
    if args.refit is not None:
        return refit(args.refit, args.predict, args.out)
    args.scratch.mkdir(parents=True, exist_ok=True)
    before = calibration_loop()
    rows = [run_one(n, args) for n in sorted(args.n)]
    out = {"benchmark": "bench_scale", "cores": args.cores, "profile": "main", "runs": rows,
           "model": fit(rows, args.predict),
           "nxn_arrays_held": memory_growth(rows),
           "memory": {"nxn_arrays": "peak anonymous memory (RssAnon, sampled every "
                                    f"{args.interval} s): the limit's figure",
                      "nxn_arrays_rss": "Snakemake's max_rss (file-backed pages included)"},
           "limits": {"nxn_arrays": MAX_NXN, "n": LIMIT_N, "wall_seconds": LIMIT_SECONDS},
           "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    for stage, m in out["nxn_arrays_held"].items():
        for kind, what in (("anon", "anonymous (limit 2)"), ("rss", "max_rss")):
            f = m[kind]  # both: every run of this process sampled the anonymous memory
            print(f"  {stage:12s} peak {what:19s} = {f['fixed_mib']} MiB + "
                  f"{f['mib_per_1000_sequences']} MiB per 1,000 sequences + "
                  f"{f['nxn_arrays']} N x N float64 arrays")
    big = [r for r in rows if r["n"] == LIMIT_N]
    if big:
        met = "met" if big[0]["wall_seconds"] <= LIMIT_SECONDS else "NOT met"
        print(f"N = {LIMIT_N}: {big[0]['wall_seconds']:.0f} s (limit {LIMIT_SECONDS} s: {met})")
    if args.distributed:
        out["distributed"] = distributed_check(max(args.n), args)
        print(json.dumps(out["distributed"]))
    out["calibration_loop_s"] = {"before": before, "after": calibration_loop(),
                                 "what": "best of 3 runs of a fixed pure-Python loop; larger = "
                                         "the machine was slower"}
    return write_results(out, args.out)


if __name__ == "__main__":
    raise SystemExit(main())
