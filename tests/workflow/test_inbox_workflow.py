"""The inbox and the datasets without classification, through real Snakemake runs.

1. A small SBU library (three real sets, people unordered) with models, and an inbox of real
   SBU captures from other sets as an unlabelled table dataset: every run answers the new
   captures only (the earlier answers are copied), the report lists them and says how many
   were new.
2. The CMU BVH takes (``config/cmu_pairs.yaml``: three groups, each its own class): frames,
   features, matrices and Figure 3, no evaluation, and a report line saying why.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
import yaml

from srbp.io.parquet import read_metadata
from tests.studies import REPO, Workflow
from tests.study.test_not_evaluated import SBU_TABLE

pytestmark = [pytest.mark.slow, pytest.mark.sbu]

LIBRARY_SETS = ("s01s02", "s01s03", "s02s01")  # official folds 1, 3, 4
BATCHES = {"b1": ["s03s04/04/001", "s03s04/06/001"], "b2": ["s05s02/01/001", "s05s02/08/001"],
           "b3": ["s06s04/02/001", "s06s04/05/001"]}


def _add_batch(inbox: Path, sbu_root: Path, batch: str) -> None:
    for s in BATCHES[batch]:
        shutil.copytree(sbu_root / s, inbox / batch / s.replace("/", "_"))


def _last_json(path: Path) -> dict:
    return json.loads(path.read_text().strip().splitlines()[-1])


def test_inbox_answers_only_new_captures_and_the_report_lists_them(
    workflow: Workflow, sbu_root: Path
) -> None:
    lib, inbox = workflow.workdir / "sbu", workflow.workdir / "inbox"
    for s in LIBRARY_SETS:
        shutil.copytree(sbu_root / s, lib / s)
    _add_batch(inbox, sbu_root, "b1")
    _add_batch(inbox, sbu_root, "b2")
    workflow.configure(
        datasets={"synthetic": {"enabled": False},
                  "sbu": {"root": str(lib), "protocols": ["unordered"]},
                  "inbox": {**SBU_TABLE, "root": str(inbox), "labelled": False,
                            "files": "{group}/{sequence}/skeleton_pos.txt"}},
        features={"jd": {"kind": "jd"}, "rp": {"kind": "rp"}},
        representations={"jd": {"features": ["jd"]}, "rp": {"features": ["rp"]}},
        evaluation={"classifiers": ["svm_linear", "nn1"], "C_grid": [0.1, 1], "main": ["jd"],
                    "combinations": {"jd+rp": ["jd", "rp"]}},
        sweeps={"step": [], "C": [], "window": []},
        report={"figure3_representations": ["jd"]},
        inbox={"k": 3},
    )
    workflow.run()
    res = workflow.path("results")
    assert not (res / "eval" / "inbox").exists()
    jd = json.loads((res / "models" / "sbu" / "jd" / "model.json").read_text())
    assert jd["people"] == "unordered" and jd["evaluation"] == "jd.unordered"
    selected = json.loads((res / "models" / "sbu" / "selected" / "model.json").read_text())
    assert selected["selection"]["evaluation"] in ("jd.unordered", "rp.unordered",
                                                   "jd+rp.unordered")
    answers = res / "queries" / "inbox" / "sbu.parquet"
    first = pd.read_parquet(answers)
    assert len(first) == 4 * 3 and sorted(first["rank"].unique()) == [1, 2, 3]
    assert first["capture"].str.startswith("inbox/b").all()
    assert set(first["sequence_id"].str.split("/").str[1]) <= set(LIBRARY_SETS)
    meta = read_metadata(answers)
    assert (meta["new"], meta["reused"], meta["captures"], meta["model"]) == (4, 0, 4, "selected")
    summary = (res / "report" / "summary.md").read_text()
    assert "## Inbox: new captures answered against the library" in summary
    assert "`inbox` against `sbu` (model `selected`, 3 neighbours each" in summary
    assert "4 captures, 4 new when it was last written" in summary
    assert "Dataset `inbox`: not evaluated: unlabelled (labelled: false)" in summary
    assert workflow.dry_run_jobs() == {}

    # a new batch arrives: its ingest, the inbox's index and features, the answers, the report
    _add_batch(inbox, sbu_root, "b3")
    assert workflow.dry_run_jobs() == {"ingest": 1, "index": 1, "features": 1,
                                       "query_inbox": 1, "report": 1, "all": 1}
    workflow.run()
    done = _last_json(res / "logs" / "query_inbox" / "inbox" / "sbu.log")
    assert (done["answered"], done["reused"], done["rejected"]) == (2, 4, 0)
    second = pd.read_parquet(answers)
    assert len(second) == 6 * 3 and read_metadata(answers)["new"] == 2
    old = second[second["capture"].isin(first["capture"])].reset_index(drop=True)
    pd.testing.assert_frame_equal(old, first.sort_values(["capture", "rank"], ignore_index=True))
    assert "6 captures, 2 new when it was last written" in (
        res / "report" / "summary.md").read_text()
    assert workflow.dry_run_jobs() == {}


def test_cmu_takes_run_without_classification_and_the_report_says_why(
    workflow: Workflow, cmu_root: Path
) -> None:
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    extra = yaml.safe_load((REPO / "config" / "cmu_pairs.yaml").read_text())["datasets"]
    cfg["datasets"]["synthetic"]["enabled"] = False
    cfg["datasets"]["cmu"] = {**extra["cmu"], "root": str(cmu_root)}
    workflow.configure(datasets=cfg["datasets"])
    workflow.run()
    res = workflow.path("results")
    assert not (res / "eval").exists() and not (res / "models").exists()
    for rep in ("jd", "srbp_paper"):
        assert (res / "dtw" / "cmu" / rep / "_manifest.json").is_file(), rep
    assert (res / "report" / "figure3_sequence_jd.png").is_file()
    why = ("Dataset `cmu`: not evaluated: no class is in two or more folds (3 groups with a "
           "fold, 3 classes, each class in one fold): cross-group classification is impossible")
    assert why in (res / "report" / "summary.md").read_text()
    table1 = (res / "report" / "table1.md").read_text()
    assert why in table1 and "0.00" not in table1
    assert workflow.dry_run_jobs() == {}
