"""Reliability cases of the unattended run, without Snakemake (the workflow runs:
``tests/workflow/test_unattended.py``).

* every kind of ingest error of the corpus (one case per capture format) quarantines its group
  under ``srbp ingest --quarantine`` (what the workflow runs): exit status 0, the output is the
  group's quarantine record holding the one-line error, no frames;
* a refused group name (spaces, shell metacharacters) is quarantined by the study plan instead
  of stopping it, and the index lists every quarantined group with its error;
* ``srbp run`` refuses a live run on the results folder (exit 4, touching nothing), removes a
  dead run's Snakemake lock (``--unlock``) before it runs ``--rerun-incomplete``, and exits 3
  when groups were quarantined.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from srbp.ingest import build_index
from srbp.io.lock import RUNS_RECORD, remember_results
from srbp.io.parquet import read_metadata
from srbp.quarantine import quarantined_of, read_quarantined
from srbp.study import build_plan, jobs, targets
from tests.reliability.corpus import Case, all_cases
from tests.study.test_not_evaluated import BASE, SBU_TABLE, config

#: the reliability corpus: the full suite runs it, ``tasks.py test --quick`` does not
pytestmark = pytest.mark.corpus

#: the capture formats of the corpus (their command is ``srbp ingest`` of one group)
CAPTURE_FORMATS = ("bvh", "sbu", "table-long", "table-wide", "table-manifest", "table-parquet",
                   "table-per-person")
#: the first error case of each capture format
FIRST_ERRORS: dict[str, Case] = {}
for _c in all_cases():
    if not (_c.repaired or _c.quarantined) and _c.format.name in CAPTURE_FORMATS:
        FIRST_ERRORS.setdefault(_c.format.name, _c)


def _srbp(*argv: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "srbp.cli", *argv], capture_output=True,
                          text=True, timeout=120, **kw)


@pytest.mark.parametrize("case", list(FIRST_ERRORS.values()), ids=list(FIRST_ERRORS))
def test_an_ingest_error_quarantines_the_group(case: Case, tmp_path: Path) -> None:
    root = case.format.build(tmp_path)
    where = case.damage(root)
    out = tmp_path / "out" / case.format.output
    res = _srbp(*case.format.command(root, out), "--quarantine")
    assert res.returncode == 0, res.stderr[-2000:]
    assert "Traceback" not in res.stderr and ": error: " not in res.stderr
    why = quarantined_of(out)
    assert why is not None and "\n" not in why and str(where.path) in why, why
    assert re.search(case.expect, why), why
    assert pq.read_metadata(out).num_rows == 0 and read_metadata(out)["sequences"] == []
    assert json.loads(res.stdout.strip().splitlines()[-1])["quarantined"] == why


def _capture(path: Path, seed: int = 0) -> None:
    """A headerless wide SBU-like table (frame, 2 persons x 15 joints x 3 values)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    pos = np.round(np.random.default_rng(seed).uniform(0.2, 0.8, (12, 90)), 5)
    path.write_text("".join(",".join([str(t + 1), *map(str, row)]) + "\n"
                            for t, row in enumerate(pos)))


def test_refused_group_names_are_quarantined_not_fatal(tmp_path: Path) -> None:
    box = tmp_path / "box"
    names = ["day5", "day1 (copy)", "x$(touch pwned)", "ok-2.b"]
    for k, g in enumerate(names):
        _capture(box / g / "c1" / "skeleton_pos.txt", k)
    datasets = {"synthetic": BASE["datasets"]["synthetic"],
                "box": {**SBU_TABLE, "root": str(box), "labelled": False,
                        "files": "{group}/{sequence}/skeleton_pos.txt"}}
    plan = build_plan(config(datasets))  # no error: the other groups and datasets run
    d = plan.datasets["box"]
    assert d.groups == ("day5", "ok-2.b")
    assert sorted(d.refused) == ["day1 (copy)", "x$(touch pwned)"]
    assert all("may hold only letters" in why and "\n" not in why for why in d.refused.values())
    assert any("'day1 (copy)' is quarantined" in w for w in plan.warnings)
    assert targets.frames_files(plan, "box") == ["results/frames/box/day5.parquet",
                                                "results/frames/box/ok-2.b.parquet"]
    assert "--quarantined 'day1 (copy)=" in jobs.quarantined_args(plan, "box")
    assert "--quarantined 'day1 (copy)=" in jobs.query_args(plan, "box", "synthetic")
    assert "results/index/box.parquet" in targets.report_inputs(plan)["indexes"]
    assert not (tmp_path / "pwned").exists()

    # the index of the dataset lists the refused names and the quarantine records
    spec = json.dumps({**datasets["box"]})
    frames = tmp_path / "results" / "frames" / "box"
    for g in ("day5", "ok-2.b"):
        res = _srbp("ingest", "--dataset", "box", "--spec", spec, "--group", g, "--quarantine",
                    "--out", str(frames / f"{g}.parquet"))
        assert res.returncode == 0, res.stderr[-2000:]
    bad = box / "ok-2.b" / "c1" / "skeleton_pos.txt"
    bad.write_text(bad.read_text().replace(",", ",inf,", 1))
    res = _srbp("ingest", "--dataset", "box", "--spec", spec, "--group", "ok-2.b",
                "--quarantine", "--out", str(frames / "ok-2.b.parquet"))
    assert res.returncode == 0 and "quarantined" in res.stderr, res.stderr[-2000:]
    index = tmp_path / "results" / "index" / "box.parquet"
    n = build_index(sorted(frames.glob("*.parquet")), {}, index, plan.datasets["box"].spec,
                    dict(d.refused))
    assert n == 1
    assert sorted(read_metadata(index)["quarantined"]) == ["day1 (copy)", "ok-2.b",
                                                          "x$(touch pwned)"]
    found = read_quarantined(tmp_path / "results")
    assert [(ds, g) for ds, g, _ in found] == [("box", "day1 (copy)"), ("box", "ok-2.b"),
                                             ("box", "x$(touch pwned)")]
    assert str(bad) in dict((g, w) for _, g, w in found)["ok-2.b"]


FAKE_SNAKEMAKE = """#!{python}
import json, sys

with open({calls!r}, "a") as f:
    f.write(json.dumps(sys.argv[1:]) + "\\n")
"""


def _fake_snakemake(tmp_path: Path) -> tuple[Path, Path]:
    calls = tmp_path / "calls.jsonl"
    exe = tmp_path / "snakemake"
    exe.write_text(FAKE_SNAKEMAKE.format(python=sys.executable, calls=str(calls)))
    exe.chmod(0o755)
    return exe, calls


def test_srbp_run_refuses_a_live_run_and_unlocks_a_dead_ones(tmp_path: Path) -> None:
    work, results = tmp_path / "work", tmp_path / "work" / "my results"
    (work / ".snakemake" / "locks").mkdir(parents=True)
    (work / ".snakemake" / "locks" / "0.input.lock").write_text("x\n")
    remember_results(results, work)
    assert json.loads((work / RUNS_RECORD).read_text())["last"] == str(results.absolute())
    exe, calls = _fake_snakemake(tmp_path)
    args = ("run", "--snakemake", str(exe), "--directory", str(work), "--cores", "2")

    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from srbp.io.lock import hold_results_lock; "
         "hold_results_lock(sys.argv[1]); print('held', flush=True); time.sleep(120)",
         str(results)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        live = _srbp(*args)
        assert live.returncode == 4, live.stderr
        assert f"pid {holder.pid}" in live.stderr and "refused" in live.stderr
        assert not calls.exists()  # nothing run, the lock left alone
    finally:
        holder.kill()
        holder.wait()

    dead = _srbp(*args)  # the holder died: its Snakemake lock is stale
    assert dead.returncode == 0, dead.stderr
    ran = [json.loads(line) for line in calls.read_text().splitlines()]
    assert ran == [["--directory", str(work), "--cores", "2", "--unlock"],
                   ["--rerun-incomplete", "--directory", str(work), "--cores", "2"]]
    assert "left by a run that died" in dead.stderr

    # quarantined groups in the last run's results: exit 3, one line each
    (work / ".snakemake" / "locks" / "0.input.lock").unlink()
    frames = results / "frames" / "box" / "g1.parquet"
    from srbp.datasets.registry import DatasetSpec
    from srbp.ingest import write_quarantine

    spec = DatasetSpec.from_dict("box", {**SBU_TABLE, "root": str(tmp_path), "files": "x"})
    write_quarantine(spec, "g1", frames, "/data/g1/a.txt:3: coordinate is not finite (nan)")
    build_index([frames], {}, results / "index" / "box.parquet", spec)
    done = _srbp(*args)
    assert done.returncode == 3, done.stderr
    assert "box/g1: /data/g1/a.txt:3: coordinate is not finite (nan)" in done.stderr
    summary = _srbp("summary", "--results", str(results))
    assert "Quarantined capture groups (1" in summary.stdout
    assert "box/g1: /data/g1/a.txt:3" in summary.stdout
