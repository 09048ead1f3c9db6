"""Ingest of the real SBU release, and Snakemake's per-job overhead.

Measures, on ``../shared/data/sbu_clean`` (or ``--sbu DIR``):

1. in-process ingest: reading every set and writing its frames Parquet file, seconds;
2. one ``srbp ingest`` process for one set, seconds (interpreter start + imports + work);
3. a real ``snakemake --cores 1`` run of the ingest stage (21 ingest jobs + 1 index job) in a
   scratch folder, seconds; per-job overhead = (wall - in-process work) / jobs;
4. the same with ``--cores 2``.

Prints the figures and writes them to ``benchmarks/results/ingest.json``.
Run: ``python benchmarks/bench_ingest.py``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from srbp.datasets.registry import DatasetSpec
from srbp.ingest import ingest_group

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "benchmarks" / "results" / "ingest.json"


def _snakemake_run(sbu: Path, cores: int) -> float:
    work = Path(tempfile.mkdtemp(prefix="srbp-bench-ingest-"))
    try:
        (work / "config").mkdir()
        cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
        cfg["datasets"] = {"sbu": {"root": str(sbu)}}
        cfg["results"] = "results"
        (work / "config" / "config.yaml").write_text(yaml.safe_dump(cfg))
        cmd = ["snakemake", "ingest_all", "-s", str(REPO / "Snakefile"), "--directory",
               str(work), "--cores", str(cores), "--quiet"]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        return time.perf_counter() - t0
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sbu", type=Path, default=REPO.parent / "shared" / "data" / "sbu_clean")
    args = ap.parse_args()
    spec = DatasetSpec.from_dict("sbu", {"root": str(args.sbu)})
    groups = spec.groups()
    tmp = Path(tempfile.mkdtemp(prefix="srbp-bench-"))
    try:
        ingest_group(spec, groups[0], tmp / "warm.parquet")  # warm imports and caches
        t0 = time.perf_counter()
        per_group = [ingest_group(spec, g, tmp / f"{g}.parquet") for g in groups]
        in_process = time.perf_counter() - t0
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "srbp.cli", "ingest", "--dataset", "sbu", "--spec",
             json.dumps({"root": str(args.sbu)}), "--group", groups[0], "--out",
             str(tmp / "cli.parquet")],
            check=True, capture_output=True,
        )
        one_process = time.perf_counter() - t0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    jobs = len(groups) + 1
    sm1 = _snakemake_run(args.sbu, 1)
    sm2 = _snakemake_run(args.sbu, 2)
    result = {
        "dataset": str(args.sbu),
        "groups": len(groups),
        "sequences": sum(s["sequences"] for s in per_group),
        "frames": sum(s["frames"] for s in per_group),
        "ingest_in_process_s": round(in_process, 3),
        "ingest_per_group_ms": round(1000 * in_process / len(groups), 2),
        "one_cli_process_s": round(one_process, 3),
        "snakemake_jobs": jobs,
        "snakemake_cores1_wall_s": round(sm1, 2),
        "snakemake_cores2_wall_s": round(sm2, 2),
        "snakemake_overhead_per_job_s_cores1": round((sm1 - in_process) / jobs, 3),
    }
    for k, v in result.items():
        print(f"{k:40s} {v}")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written to {OUT.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
