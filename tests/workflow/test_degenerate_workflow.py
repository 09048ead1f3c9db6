"""Degenerate sequences excluded by DTW do not stop the evaluations (a real Snakemake run).

Two real SBU sequences are made degenerate: in one, all 30 joints sit at one point in every
frame; in the other, person B's 15 joints do. Their RP features have no valid frame (every
bone has length 0), so every matrix built on RP leaves them out (with the reason, in its
manifest); the evaluations of those matrices run on the sequences they have, record the left
out ones, and the report names them.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from tests.studies import Workflow

pytestmark = [pytest.mark.slow, pytest.mark.sbu]

SETS = ("s01s02", "s02s03", "s01s03")  # official folds 1, 2 and 3
ALL_AT_ONE_POINT = "sbu/s01s02/01/001"
B_AT_ONE_POINT = "sbu/s02s03/04/001"


def _degenerate(path: Path, joints: slice) -> None:
    """Put the given joints (of 30: A's 0..14, B's 15..29) at their first joint's place."""
    out = []
    for line in path.read_text().splitlines():
        v = line.split(",")
        xyz = [v[1 + 3 * j: 4 + 3 * j] for j in range(30)]
        first = xyz[joints.start]
        for j in range(30)[joints]:
            xyz[j] = first
        out.append(",".join([v[0]] + [c for p in xyz for c in p]))
    path.write_text("\n".join(out) + "\n")


def test_degenerate_sequences_are_left_out_named_and_the_report_written(
    workflow: Workflow, sbu_root: Path
) -> None:
    root = workflow.workdir / "sbu_release"
    for s in SETS:
        shutil.copytree(sbu_root / s, root / s)
    _degenerate(root / "s01s02/01/001/skeleton_pos.txt", slice(0, 30))
    _degenerate(root / "s02s03/04/001/skeleton_pos.txt", slice(15, 30))
    (root / "S05S03").mkdir()  # not a set folder name: skipped, with a line on Snakemake's log
    workflow.configure(
        datasets={"sbu": {"root": str(root)}, "synthetic": {"enabled": False}},
        sweeps={"step": [0.09], "C": [1.0], "window": []},
    )
    res = workflow.run("--keep-going", check=False)
    assert res.returncode == 0, res.stderr[-6000:]
    run_log = "".join(p.read_text() for p in workflow.path(".snakemake/log").glob("*.log"))
    assert f"{root / 'S05S03'}: skipped (not a set folder" in run_log
    ev = workflow.path("results/eval/sbu")
    jd = json.loads((ev / "jd" / "metrics.json").read_text())
    assert jd["excluded_sequences"] == {}  # JD of coincident joints is finite (zeros)
    paper = json.loads((ev / "srbp_paper" / "metrics.json").read_text())
    left_out = paper["excluded_sequences"]
    assert sorted(left_out) == [ALL_AT_ONE_POINT, B_AT_ONE_POINT]
    assert all("no valid frame" in why for why in left_out.values())
    assert paper["n_sequences"] == jd["n_sequences"] - 2
    combo = json.loads((ev / "jd+srbp_paper" / "metrics.json").read_text())
    assert sorted(combo["excluded_sequences"]) == sorted(left_out)
    report = workflow.path("results/report")
    assert (report / "table1.csv").is_file()
    table = pd.read_csv(report / "table1.csv")
    assert {"jd", "srbp_paper"} <= set(table["representation"])
    summary = (report / "summary.md").read_text()
    assert ALL_AT_ONE_POINT in summary and B_AT_ONE_POINT in summary
    assert "no valid frame" in summary
