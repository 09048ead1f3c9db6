"""Wall time of the whole workflow, from raw captures to the report, as a user runs it.

Runs ``snakemake --cores N`` (default 2) with the repository's ``config/config.yaml`` in a
scratch folder (nothing is reused from an earlier run) and reports:

- the wall time, against the issue's target (synthetic default: < 1 min; SBU with every
  sweep: < 5 min);
- per rule: the number of jobs and the sum of their run times from Snakemake's ``benchmark:``
  files (job-seconds; with 2 cores, wall >= job-seconds / 2).

``--sbu DIR`` configures SBU (``datasets.sbu.root``) and disables the synthetic dataset;
``--configfile FILE`` merges a second config file's ``datasets`` (e.g. ``config/cmu_pairs.yaml``,
the CMU BVH takes, which also disables the synthetic dataset; a relative ``root`` is taken
from the repository);
``--set KEY=VALUE`` overrides a top-level config value (``--set threads=2``) and
``--synthetic KEY=VALUE`` a value of the synthetic dataset (``--synthetic n_sets=21``).
The numba cache of the DTW kernel is the installed package's, as on a user's second run;
``--cold-numba`` points ``NUMBA_CACHE_DIR`` at an empty folder instead, so every DTW job
compiles its kernels as on the very first run after an install (written to
``workflow_<dataset>_cold.json``).

The machine is a shared VM whose speed drifts (the same CPU-bound loop has taken 0.42 s and
0.64 s on it within an hour): a fixed pure-Python loop is timed before and after the run and
recorded beside the wall time (``calibration_loop_s``), so that runs can be compared.

Prints the figures and writes them to ``benchmarks/results/workflow_<dataset>.json``.
Run: ``python benchmarks/bench_workflow.py``,
``python benchmarks/bench_workflow.py --sbu ../shared/data/sbu_clean`` and
``python benchmarks/bench_workflow.py --configfile config/cmu_pairs.yaml``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
# calibration_loop is also imported from here (bench_search.py)
from benchlib import (
    RESULTS,
    calibration_loop,
    count_jobs,
    job_seconds,
    print_per_rule,
    run_snakemake,
    snakemake_cmd,
)

REPO = Path(__file__).resolve().parents[1]
TARGET_S = {"synthetic": 60.0, "sbu": 300.0}
__all__ = ["calibration_loop", "main"]


def _value(text: str):
    return yaml.safe_load(text)


def _arguments() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sbu", type=Path, help="SBU release folder (then synthetic is off)")
    ap.add_argument("--configfile", type=Path,
                    help="a second config file whose datasets are merged in")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--synthetic", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--keep", action="store_true", help="keep the scratch folder")
    ap.add_argument("--snakemake-args", default="", help="extra Snakemake arguments, one string")
    ap.add_argument("--cold-numba", action="store_true",
                    help="empty numba cache (first run after an install)")
    return ap.parse_args()


def study_config(args: argparse.Namespace) -> tuple[dict, str]:
    """The repository's config with the command line's changes, and the dataset's name."""
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    cfg["results"] = "results"  # the scratch folder's results/, read back below
    for item in args.set:
        key, _, val = item.partition("=")
        cfg[key] = _value(val)
    for item in args.synthetic:
        key, _, val = item.partition("=")
        cfg["datasets"]["synthetic"][key] = _value(val)
    dataset = "synthetic"
    if args.sbu is not None:
        dataset = "sbu"
        cfg["datasets"]["synthetic"]["enabled"] = False
        cfg["datasets"]["sbu"]["root"] = str(args.sbu.resolve())
    if args.configfile is not None:
        extra = yaml.safe_load(args.configfile.read_text()) or {}
        for name, entry in (extra.get("datasets") or {}).items():
            entry = dict(entry)
            root = entry.get("root")
            if root and not Path(root).is_absolute():
                entry["root"] = str((REPO / root).resolve())
            cfg["datasets"][name] = {**cfg["datasets"].get(name, {}), **entry}
        used = [n for n, e in extra.get("datasets", {}).items() if e.get("enabled", True)]
        dataset = "_".join(used) or dataset
    return cfg, dataset


def timed_run(cfg: dict, dataset: str, args: argparse.Namespace) -> dict:
    """One ``snakemake`` run of ``cfg`` in a fresh scratch folder: wall seconds, the
    calibration loop before and after, jobs per rule and job-seconds per rule."""
    work = Path(tempfile.mkdtemp(prefix="srbp-bench-workflow-"))
    try:
        (work / "config").mkdir()
        (work / "config" / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
        cmd = snakemake_cmd(work, args.cores, *args.snakemake_args.split(),
                            exe=shutil.which("snakemake") or "snakemake")  # the PATH's
        print(f"bench_workflow: {dataset}: {' '.join(cmd)}", file=sys.stderr, flush=True)
        env = dict(os.environ)
        if args.cold_numba:
            env["NUMBA_CACHE_DIR"] = str(work / "numba-cache")
        calib = [calibration_loop()]
        wall, res = run_snakemake(cmd, "bench_workflow", env=env)
        calib.append(calibration_loop())
        return {"wall": wall, "calib": calib, "per_rule": job_seconds(work / "results"),
                "jobs": count_jobs(res.stderr)}
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)


def report_of(run: dict, cfg: dict, dataset: str, args: argparse.Namespace) -> dict:
    """The JSON record of one timed run."""
    wall, calib, per_rule, jobs = run["wall"], run["calib"], run["per_rule"], run["jobs"]
    target = TARGET_S.get(dataset)
    return {
        "dataset": dataset,
        "command": f"snakemake --cores {args.cores} (fresh results/)",
        "overrides": {"set": args.set, "synthetic": args.synthetic,
                      "snakemake_args": args.snakemake_args},
        "numba_cache": "empty (first run)" if args.cold_numba else "the installed package's",
        "threads": cfg["threads"],
        "synthetic": cfg["datasets"]["synthetic"] if dataset == "synthetic" else None,
        "wall_seconds": round(wall, 1),
        "target_seconds": target,
        "target_met": None if target is None else wall < target,
        "jobs": jobs,
        "jobs_total": sum(jobs.values()),
        "per_rule": per_rule,
        "job_seconds_total": round(sum(r["job_seconds"] for r in per_rule.values()), 1),
        "calibration_loop_s": {"before": calib[0], "after": calib[1],
                               "what": "best of 3 runs of a fixed pure-Python loop; larger "
                                       "= the machine was slower"},
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def main() -> int:
    args = _arguments()
    cfg, dataset = study_config(args)
    run = timed_run(cfg, dataset, args)
    report = report_of(run, cfg, dataset, args)
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / f"workflow_{dataset}{'_cold' if args.cold_numba else ''}.json"
    out.write_text(json.dumps(report, indent=1) + "\n")
    target, calib = report["target_seconds"], run["calib"]
    verdict = "no target" if target is None else (
        f"target < {target:.0f} s: {'met' if report['target_met'] else 'NOT met'}")
    print(f"{dataset}: {run['wall']:.1f} s wall for {report['jobs_total']} jobs ({verdict}); "
          f"job-seconds {report['job_seconds_total']}; calibration loop {calib[0]:.3f} s "
          f"before, {calib[1]:.3f} s after")
    print_per_rule(run["per_rule"])
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
