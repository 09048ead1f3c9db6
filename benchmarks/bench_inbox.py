"""Wall time of the scheduled run with an inbox: one that finds 10 new captures, one that finds
nothing new.

Set-up (not timed): a scratch folder with

- a library: a copy of the SBU release (``--sbu``, default ``../shared/data/sbu_clean``)
  without 10 of its sequences (one per class and set, chosen by a fixed rule below), as dataset
  ``sbu`` with the repository's ``config/config.yaml`` (every sweep, both people protocols; the
  synthetic dataset off): 272 library sequences;
- an inbox: the unlabelled table dataset ``inbox`` (``labelled: false``) over the folder
  ``inbox/``, empty at first (README "Query new captures", the inbox's config);

and one full ``snakemake --cores N`` run (the study, its models; the inbox has nothing yet).

Timed, each a plain ``snakemake --cores N`` as cron or a systemd timer runs it:

1. **10 new captures**: the 10 held-out SBU sequences are copied into ``inbox/<batch>/`` (one
   new batch folder, so not library members: the library never saw them), then the run:
   their ingest, the inbox's index and features, the answers against the ``sbu`` models
   (``query_inbox``: 10 x 272 DTW distances per representation of the model) and the report;
2. **nothing new**: the same command again, ``--repeats`` times (median reported): Snakemake
   finds every output up to date.

Prints the figures (wall times, jobs, per-rule job-seconds of the timed run, the answers'
``new``/``reused`` counts, the held-out sequences' predicted and true classes, the load
average and a calibration loop) and writes ``benchmarks/results/inbox.json``.
Run: ``python benchmarks/bench_inbox.py`` (about 5 min of set-up on an idle 2-core machine).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))
import benchlib  # noqa: E402

TARGET_NOTHING_NEW_S = 5.0
#: the inbox as a table dataset: SBU's comma-separated text files, one capture per folder
INBOX = {
    "kind": "table", "files": "{group}/{sequence}/skeleton_pos.txt", "labelled": False,
    "format": "csv", "header": False, "layout": "wide", "columns": {"frame": 1}, "leading": 1,
    "persons": 2,
    "joints": ["head", "neck", "torso", "l_shoulder", "l_elbow", "l_hand", "r_shoulder",
               "r_elbow", "r_hand", "l_hip", "l_knee", "l_foot", "r_hip", "r_knee", "r_foot"],
    "scale": [-2560, -1920, "10000/7.8125"], "offset": [1280, 960, 0], "units": "mm",
    "fps": 15,
}


def held_out(sbu: Path, n: int = 10) -> list[str]:
    """``n`` sequences ``set/class/seq``: the k-th of class ``k % 8 + 1`` from set number
    ``3k mod 21`` (the first of that class there; the next set when it has none)."""
    sets = sorted(p.name for p in sbu.iterdir() if p.is_dir() and p.name.startswith("s"))
    out = []
    for k in range(n):
        cls = f"{k % 8 + 1:02d}"
        for j in range(len(sets)):
            folder = sbu / sets[(3 * k + j) % len(sets)] / cls
            seqs = sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []
            if seqs and f"{folder.parent.name}/{cls}/{seqs[0]}" not in out:
                out.append(f"{folder.parent.name}/{cls}/{seqs[0]}")
                break
    return out


def snakemake(work: Path, cores: int):
    """Wall seconds and the finished process of a plain ``snakemake --cores N`` in ``work``."""
    return benchlib.run_snakemake(benchlib.snakemake_cmd(work, cores), "bench_inbox")


def set_up(work: Path, sbu: Path, new: list[str], cores: int) -> float:
    """The library (SBU without ``new``), the empty inbox, the config, and the first run
    (not timed as a figure); returns its wall seconds."""
    library, inbox = work / "sbu", work / "inbox"
    shutil.copytree(sbu, library, ignore=lambda d, names: [
        n for n in names if f"{Path(d).relative_to(sbu).as_posix()}/{n}" in new])
    inbox.mkdir()
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    cfg["results"] = "results"  # the scratch folder's results/, read back below
    cfg["datasets"]["synthetic"]["enabled"] = False
    cfg["datasets"]["sbu"]["root"] = str(library)
    cfg["datasets"]["inbox"] = {**INBOX, "root": str(inbox)}
    (work / "config").mkdir()
    (work / "config" / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    print(f"bench_inbox: set-up run in {work} (library without {len(new)} sequences)",
          file=sys.stderr, flush=True)
    return snakemake(work, cores)[0]


def predictions(work: Path, new: list[str]) -> list[dict]:
    """The nearest library sequence and predicted class of each held-out capture."""
    import pandas as pd

    from srbp.datasets.sbu import CLASS_FOLDERS

    answers = pd.read_parquet(work / "results" / "queries" / "inbox" / "sbu.parquet")
    first = answers[answers["rank"] == 1].sort_values("capture")
    truth = {f"inbox/batch001/{s.replace('/', '_')}": CLASS_FOLDERS[s.split("/")[1]]
             for s in new}
    return [{"capture": r.capture, "true_label": truth[r.capture],
             "predicted": r.predicted_label, "nearest": r.sequence_id,
             "distance": round(float(r.distance), 4)} for r in first.itertuples()]


def timed_runs(work: Path, sbu: Path, new: list[str], args: argparse.Namespace) -> dict:
    """The run that finds the 10 new captures, then ``--repeats`` runs that find nothing new,
    with the load average and the calibration loop before and after."""
    for s in new:  # the nightly drop: one new batch folder of 10 captures
        shutil.copytree(sbu / s, work / "inbox" / "batch001" / s.replace("/", "_"))
    calib = [benchlib.calibration_loop()]
    load = [os.getloadavg()]
    stamp = time.time()
    wall_new, res = snakemake(work, args.cores)
    jobs = benchlib.count_jobs(res.stderr)
    per_rule = benchlib.job_seconds(work / "results", since=stamp)
    log = (work / "results" / "logs" / "query_inbox" / "inbox" / "sbu.log").read_text()
    query = json.loads(log.strip().splitlines()[-1])
    preds = predictions(work, new)
    nothing = []
    for _ in range(args.repeats):
        w, res = snakemake(work, args.cores)
        assert "Nothing to be done" in res.stdout + res.stderr, res.stderr[-2000:]
        nothing.append(w)
    load.append(os.getloadavg())
    calib.append(benchlib.calibration_loop())
    return {"wall_new": wall_new, "jobs": jobs, "per_rule": per_rule, "query": query,
            "predictions": preds, "nothing": nothing, "load": load, "calib": calib}


def report_of(run: dict, new: list[str], setup_s: float, cores: int) -> dict:
    """The JSON record of the timed runs."""
    median = statistics.median(run["nothing"])
    preds, load, calib = run["predictions"], run["load"], run["calib"]
    return {
        "command": f"snakemake --cores {cores} (the repository's config, SBU without the "
                   "10 held-out sequences as the library, the inbox dataset of "
                   "benchmarks/bench_inbox.py)",
        "library_sequences": 282 - len(new),
        "held_out": new,
        "setup_run_seconds": round(setup_s, 1),
        "ten_new": {"wall_seconds": round(run["wall_new"], 2), "jobs": run["jobs"],
                    "jobs_total": sum(run["jobs"].values()),
                    "per_rule_job_seconds": run["per_rule"], "query": run["query"],
                    "predictions": preds,
                    "correct": sum(p["true_label"] == p["predicted"] for p in preds)},
        "nothing_new": {"wall_seconds": [round(w, 2) for w in run["nothing"]],
                        "median_seconds": round(median, 2),
                        "target_seconds": TARGET_NOTHING_NEW_S,
                        "target_met": median <= TARGET_NOTHING_NEW_S},
        "load_average_1_5_15": {"before": [round(v, 2) for v in load[0]],
                                "after": [round(v, 2) for v in load[1]]},
        "calibration_loop_s": {"before": calib[0], "after": calib[1],
                               "what": "best of 3 runs of a fixed pure-Python loop (about "
                                       "0.21 s on this machine when idle)"},
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def print_report(report: dict, run: dict) -> None:
    """The figures on the terminal."""
    query, nothing, load, calib = run["query"], run["nothing"], run["load"], run["calib"]
    median = report["nothing_new"]["median_seconds"]
    print(f"10 new captures: {run['wall_new']:.2f} s wall, {report['ten_new']['jobs_total']} "
          f"jobs (answered {query['answered']}, reused {query['reused']}); "
          f"{report['ten_new']['correct']}/10 predicted as their true class")
    print(f"nothing new: {', '.join(f'{w:.2f}' for w in nothing)} s (median {median:.2f} s; "
          f"target <= {TARGET_NOTHING_NEW_S:.0f} s: "
          f"{'met' if report['nothing_new']['target_met'] else 'NOT met'})")
    print(f"load average before {load[0][0]:.2f}, after {load[1][0]:.2f}; calibration loop "
          f"{calib[0]:.3f} / {calib[1]:.3f} s")
    benchlib.print_per_rule(run["per_rule"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sbu", type=Path, default=REPO.parent / "shared" / "data" / "sbu_clean")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3, help="runs that find nothing new")
    ap.add_argument("--keep", action="store_true", help="keep the scratch folder")
    args = ap.parse_args()
    sbu = args.sbu.resolve()
    if not (sbu / "s01s02").is_dir():
        raise SystemExit(f"bench_inbox: no SBU release at {sbu}")
    new = held_out(sbu)
    work = Path(tempfile.mkdtemp(prefix="srbp-bench-inbox-"))
    try:
        setup_s = set_up(work, sbu, new, args.cores)
        run = timed_runs(work, sbu, new, args)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    report = report_of(run, new, setup_s, args.cores)
    benchlib.RESULTS.mkdir(parents=True, exist_ok=True)
    out = benchlib.RESULTS / "inbox.json"
    out.write_text(json.dumps(report, indent=1) + "\n")
    print_report(report, run)
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
