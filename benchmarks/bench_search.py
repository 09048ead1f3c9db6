"""Exact top-k DTW search at library scale (``srbp.query.search.topk``) against brute force,
and ``srbp query``'s top 10 through the engine and the CLI against the same size of library.

Library: N generated sequences of SBU's shape. Each is a real SBU SRBP-limb feature sequence
(``<results>/features/sbu/srbp_limb/*.parquet``, d = 36, inter-person limb pairs; 282
sequences) re-timed to a random length of 10-46 frames by a random monotone warp, scaled by a
random factor in [0.8, 1.25] and perturbed by Gaussian noise of 10 % of each column's standard
deviation (seeded): sequences with SBU's value distribution and class structure, without
featurising 200,000 captures. Stored as float32.

Queries: ``--queries`` real SBU sequences (seeded choice), each with 5 % noise; person order
swapped as a second column permutation (A <-> B: the 36 limb pairs A.x~B.y become B.x~A.y,
i.e. the transposed 6 x 6 limb grid), so each query is searched as the person-order invariant
distance (the minimum over both orderings), 2 x N DTW pairs.

Measured, on ``--threads`` numba threads: per query, the warm time of ``topk`` (best of 3 after
one warm-up call), the share of DTW computations the bounds pruned (not started) and of full
DTWs avoided (pruned or abandoned early); for the first ``--brute`` queries the brute-force
time (``tests/query/reference_dtw.py``: every DTW computed, same threads) and a check that both
give the same top k (indices and distances equal); the library's memory (frames, offsets,
ranges); and, on 2,000 sequences, float32 against float64 storage (relative difference of the
top-k distances). CPU times (all threads) are recorded too: a shared machine's load inflates
them less than wall times.

**Through srbp query** (unless ``--no-engine``): a results folder in ``--scratch`` holding the
real SBU SRBP-limb features plus ``--engine-n`` minus 282 generated sequences (float64, as the
engine keeps them, in feature files of 10,000 sequences with the real files' metadata), the
real index, and a model ``srbp_limb`` (people unordered) trained by ``srbp model`` on the real
282 sequences' matrix (``<results>/dtw/sbu/srbp_limb.unordered``, computed by ``srbp dtw`` if
absent). Measured: the engine's first load (feature files read, the packed copy written) and
its load from the packed copy; **warm** = :meth:`srbp.query.engine.Engine.answer` of a real
SBU capture (best of 3 after one warm-up: read, features, the matrix code's distances to the
training sequences, ``topk`` over the library bounded by them, the matrix code's distances to
the neighbours outside the training set, the model), for each of
``--captures`` captures; and **CLI** = the wall time of ``srbp query CAPTURE --library ...
--dataset sbu --model srbp_limb --k 10 --threads T`` as a new process, best of ``--runs``
(interpreter start, imports, numba cache and library copy loads, the answer).

Run: ``python benchmarks/bench_search.py --results /path/to/results [--n 200000]
[--threads 2] [--queries 5] [--brute 2] [--engine-n N] [--captures 3] [--runs 3]
[--scratch DIR] [--sbu DIR]``; prints the figures and writes
``benchmarks/results/search.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(1, str(REPO))  # the brute-force reference, imported as the tests import it
from bench_workflow import calibration_loop  # noqa: E402

OUT = REPO / "benchmarks" / "results" / "search.json"


def generate(real: list[np.ndarray], n: int, seed: int = 20261216) -> list[np.ndarray]:
    """``n`` re-timed, scaled, noisy copies of the ``real`` sequences (see the docstring)."""
    rng = np.random.default_rng(seed)
    sd = np.concatenate(real).std(axis=0)
    out = []
    for _ in range(n):
        base = real[int(rng.integers(len(real)))]
        T = int(rng.integers(10, 47))
        steps = rng.gamma(4.0, 1.0, T)
        t = np.cumsum(steps) - steps[0]
        t = t / t[-1] * (len(base) - 1) if t[-1] > 0 else np.zeros(T)
        i0 = np.minimum(np.floor(t).astype(np.int64), len(base) - 1)
        i1 = np.minimum(i0 + 1, len(base) - 1)
        frac = (t - i0)[:, None]
        x = base[i0] * (1.0 - frac) + base[i1] * frac  # linear interpolation of every column
        x = x * rng.uniform(0.8, 1.25) + rng.normal(0.0, 1.0, x.shape) * (0.1 * sd)
        out.append(x)
    return out


def swap_persons(columns: list[str]) -> np.ndarray:
    """Column permutation that exchanges persons A and B in ``A.x~B.y`` names."""
    pos = {c: i for i, c in enumerate(columns)}
    perm = []
    for c in columns:
        a, b = c.split("~")
        x, y = a.split(".", 1)[1], b.split(".", 1)[1]
        perm.append(pos[f"A.{y}~B.{x}"])
    return np.asarray(perm, dtype=np.int64)


def search_rows(args: argparse.Namespace, lib, ids: list[str], real: list[np.ndarray],
                perms: list[np.ndarray]) -> tuple[list[dict], float, list[np.ndarray]]:
    """Per query: ``topk``'s warm time and work counts, and brute force for the first
    ``args.brute``; the first call's time (compile or cache load); the queries."""
    from srbp.query.search import topk
    from tests.query.reference_dtw import all_distances

    rng = np.random.default_rng(7)
    picks = rng.choice(len(real), size=args.queries, replace=False)
    sd = np.concatenate(real).std(axis=0)
    queries = [real[i] + rng.normal(0.0, 1.0, real[i].shape) * (0.05 * sd) for i in picks]
    t = time.perf_counter()
    topk(lib, queries[0], args.k, perms=perms)
    first_s = time.perf_counter() - t
    rows = []
    for qi, (i, q) in enumerate(zip(picks, queries, strict=True)):
        times, cpu = [], []
        for _ in range(3 if qi else 2):
            t, c = time.perf_counter(), time.process_time()
            res = topk(lib, q, args.k, perms=perms)
            times.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
        row = {"query": ids[i], "frames": len(q), "warm_s": round(min(times), 4),
               "warm_cpu_s_all_threads": round(min(cpu), 4),
               **{k: (round(v, 4) if isinstance(v, float) else v)
                  for k, v in res.stats.items() if k != "seconds"}}
        if qi < args.brute:
            t = time.perf_counter()
            d, _which = all_distances(lib, q, perms=perms)
            row["brute_force_s"] = round(time.perf_counter() - t, 3)
            order = np.lexsort((np.arange(lib.n), d))[: args.k]
            row["equal_to_brute_force"] = bool(
                np.array_equal(order, res.index) and np.array_equal(d[order], res.distance))
        rows.append(row)
        print(json.dumps(row))
    return rows, first_s, queries


def write_features(path: Path, ids: list[str], seqs: list[np.ndarray], columns: list[str],
                   metadata: dict) -> None:
    """One feature Parquet file of ``seqs`` (``sequence_id``, ``frame``, the columns) with the
    schema metadata of a real one."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    frames = np.concatenate(seqs)
    table = pa.table({
        "sequence_id": np.repeat(np.array(ids, dtype=object), [len(x) for x in seqs]),
        "frame": np.concatenate([np.arange(len(x), dtype=np.int64) for x in seqs]),
        **{c: frames[:, k] for k, c in enumerate(columns)},
    })
    pq.write_table(table.replace_schema_metadata(metadata), path)


def engine_library(results: Path, real: list[np.ndarray], n: int, scratch: Path) -> Path:
    """The results folder of the engine benchmark (see the module docstring), built once."""
    import pyarrow.parquet as pq

    from srbp.query.model import ModelError, load

    lib = scratch / f"library-{n}" / "results"
    model = lib / "models" / "sbu" / "srbp_limb"
    if (model / "model.json").exists():
        try:
            load(model)
            return lib
        except ModelError as err:  # written by an older srbp: trained again below
            print(f"retraining the library's model ({err})")
            shutil.rmtree(model)
    feats = lib / "features" / "sbu" / "srbp_limb"
    if (lib / "index" / "sbu.parquet").exists() and any(feats.glob("zz-generated-*.parquet")):
        return _train(lib, results, scratch, model)
    feats.mkdir(parents=True, exist_ok=True)
    (lib / "index").mkdir(parents=True, exist_ok=True)
    shutil.copy(results / "index" / "sbu.parquet", lib / "index" / "sbu.parquet")
    files = sorted((results / "features" / "sbu" / "srbp_limb").glob("*.parquet"))
    for f in files:
        shutil.copy(f, feats / f.name)
    schema = pq.read_schema(files[0])
    columns = [c for c in schema.names if c not in ("sequence_id", "frame")]
    n_gen = max(0, n - len(real))
    for k, start in enumerate(range(0, n_gen, 10_000)):
        m = min(10_000, n_gen - start)
        write_features(feats / f"zz-generated-{k:03d}.parquet",
                       [f"generated/{start + i:06d}" for i in range(m)],
                       generate(real, m, seed=1000 + k), columns, schema.metadata)
    return _train(lib, results, scratch, model)


def _train(lib: Path, results: Path, scratch: Path, model: Path) -> Path:
    """``srbp model`` of the real 282 sequences' matrix (computed by ``srbp dtw`` if
    ``results`` has none) into ``model``; returns ``lib``."""
    from srbp.cli import main as cli

    matrix = results / "dtw" / "sbu" / "srbp_limb.unordered"
    if not (matrix / "_manifest.json").exists():
        files = sorted((results / "features" / "sbu" / "srbp_limb").glob("*.parquet"))
        matrix = scratch / "srbp_limb.unordered"
        assert cli(["dtw", "--features", *map(str, files), "--name", "srbp_limb", "--people",
                    "unordered", "--quiet", "--out", str(matrix)]) == 0
    spec = {"dataset": "sbu", "evaluation": "srbp_limb", "people": "unordered",
            "representations": [{"name": "srbp_limb", "matrix": str(matrix), "features": [
                {"name": "srbp_limb", "spec": {"kind": "srbp", "level": "limb",
                                               "pairs": "inter", "step": 0.09}}]}]}
    assert cli(["model", "--index", str(lib / "index" / "sbu.parquet"), "--spec",
                json.dumps(spec), "--out", str(model), "--C-grid", "0.1", "1", "10",
                "--sigma-grid", "0.5", "1", "2"]) == 0
    return lib


def engine_figures(args: argparse.Namespace, real: list[np.ndarray]) -> dict:
    """``srbp query``'s top 10 through the engine and the CLI (see the module docstring)."""
    from srbp.query.engine import Engine

    lib = engine_library(args.results, real, args.engine_n, args.scratch)
    sbu = sorted(p.parent for p in args.sbu.glob("s*/*/*/skeleton_pos.txt"))
    rng = np.random.default_rng(13)
    caps = [sbu[i] for i in sorted(rng.choice(len(sbu), args.captures, replace=False))]
    t = time.perf_counter()
    engine = Engine(lib, "sbu", "srbp_limb", k=args.k)
    first_load_s = time.perf_counter() - t
    t = time.perf_counter()
    engine = Engine(lib, "sbu", "srbp_limb", k=args.k)
    load_s = time.perf_counter() - t
    warm = []
    for cap in caps:
        engine.answer(cap)
        times = []
        for _ in range(3):
            t = time.perf_counter()
            a = engine.answer(cap)
            times.append(time.perf_counter() - t)
        warm.append({"capture": str(cap.relative_to(args.sbu)), "warm_s": round(min(times), 4),
                     "nearest": a.neighbours[0]["sequence_id"],
                     "prediction": a.predictions[a.primary]["label"]})
        print(json.dumps(warm[-1]))
    cmd = [sys.executable, "-m", "srbp", "query", str(caps[0]), "--library", str(lib),
           "--dataset", "sbu", "--model", "srbp_limb", "--k", str(args.k), "--threads",
           str(args.threads)]
    cli = []
    for _ in range(args.runs + 1):  # the first run may compile or write caches
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env={**os.environ,
                                                                        "PYTHONPATH": str(REPO)})
        cli.append(time.perf_counter() - t)
    return {"library_sequences": engine.reps[0].library.n,
            "training_sequences": len(engine.train_pos), "folder": str(lib),
            "engine_first_load_s": round(first_load_s, 2),
            "engine_load_from_packed_copy_s": round(load_s, 3),
            "warm_answer_s_median": float(np.median([w["warm_s"] for w in warm])),
            "warm_answer_s_max": float(np.max([w["warm_s"] for w in warm])),
            "cli_first_s": round(cli[0], 3), "cli_best_s": round(min(cli[1:]), 3),
            "cli_worst_s": round(max(cli[1:]), 3), "answers": warm,
            "command": " ".join(cmd[1:])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=REPO / "results")
    ap.add_argument("--sbu", type=Path, default=REPO.parent / "shared" / "data" / "sbu_clean")
    ap.add_argument("--n", type=int, default=200_000)
    ap.add_argument("--k", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--queries", type=int, default=5)
    ap.add_argument("--brute", type=int, default=2)
    ap.add_argument("--engine-n", type=int, default=None, help="library size of the srbp "
                    "query part (default: --n)")
    ap.add_argument("--captures", type=int, default=3)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--scratch", type=Path, default=Path(tempfile.gettempdir())
                    / "srbp-bench-search")
    ap.add_argument("--no-engine", action="store_true")
    args = ap.parse_args()
    args.engine_n = args.engine_n or args.n

    import numba
    import pyarrow.parquet as pq

    from srbp.dtw.store import load_feature_sequences
    from srbp.query.search import Library, topk

    numba.set_num_threads(args.threads)
    files = sorted((args.results / "features" / "sbu" / "srbp_limb").glob("*.parquet"))
    if not files:
        raise SystemExit(f"no SBU srbp_limb features under {args.results}")
    ids, real, _ = load_feature_sequences(files)
    columns = [c for c in pq.read_schema(files[0]).names if c not in ("sequence_id", "frame")]
    perms = [np.arange(len(columns)), swap_persons(columns)]
    t0 = time.perf_counter()
    seqs = generate(real, args.n)
    lib = Library.from_sequences(seqs, dtype=np.float32)
    del seqs
    gen_s = time.perf_counter() - t0
    lengths = lib.lengths()
    print(f"library: {lib.n} sequences, d = {lib.dim}, {int(lengths.sum())} frames "
          f"(lengths {lengths.min()}-{lengths.max()}), {lib.nbytes / 2**20:.1f} MiB float32 "
          f"(generated in {gen_s:.1f} s)")
    rows, first_s, queries = search_rows(args, lib, ids, real, perms)
    # float32 against float64 storage on a smaller library
    small = generate(real, 2000, seed=5)
    r64 = topk(Library.from_sequences(small, dtype=np.float64), queries[0], args.k, perms=perms)
    r32 = topk(Library.from_sequences(small, dtype=np.float32), queries[0], args.k, perms=perms)
    rel = float(np.max(np.abs(r32.distance - r64.distance) / r64.distance))
    warm = [r["warm_s"] for r in rows]
    summary = {
        "benchmark": "bench_search",
        "n_sequences": lib.n, "dim": lib.dim, "frames": int(lengths.sum()), "k": args.k,
        "permutations": len(perms), "threads": args.threads,
        "library_mib_float32": round(lib.nbytes / 2**20, 1),
        "first_call_s_incl_compile_or_cache_load": round(first_s, 3),
        "warm_s_median": float(np.median(warm)), "warm_s_max": float(np.max(warm)),
        "share_dtw_pruned_median": float(np.median([r["share_dtw_pruned"] for r in rows])),
        "share_full_dtw_avoided_median": float(np.median(
            [r["share_full_dtw_avoided"] for r in rows])),
        "brute_force_s": [r["brute_force_s"] for r in rows if "brute_force_s" in r],
        "all_equal_to_brute_force": all(r.get("equal_to_brute_force", True) for r in rows),
        "float32_vs_float64_max_rel_diff": rel,
        "float32_vs_float64_same_top_k": bool(np.array_equal(r32.index, r64.index)),
        "queries": rows,
    }
    del lib
    if not args.no_engine:
        summary["srbp_query"] = engine_figures(args, real)
    summary.update({
        "machine": {"python": platform.python_version(), "cpus": numba.config.NUMBA_NUM_THREADS,
                    "numba": numba.__version__},
        "calibration_loop_s (about 0.21 at the machine's usual speed)": calibration_loop(),
        "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()],
        "command": "python benchmarks/bench_search.py --results <results with SBU features>",
    })
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps({k: v for k, v in summary.items() if k != "queries"}, indent=1))


if __name__ == "__main__":
    main()
