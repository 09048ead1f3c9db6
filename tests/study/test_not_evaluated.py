"""Datasets without classification in the study plan: unlabelled (``labelled: false``), or no
class in two or more folds (the CMU takes). They are ingested and featurised (a labelled one
also gets its main matrices and Figure 3), but get no evaluation, selection or model, and the
report gets one line saying why."""

from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import pytest
import yaml

from srbp.datasets.registry import DatasetSpec
from srbp.errors import ConfigError
from srbp.study import build_plan, jobs, targets

REPO = Path(__file__).resolve().parents[2]
BASE = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
# an explicit results folder (the config's default is results/<study name>: srbp.layout)
BASE["results"] = "results"
CMU = yaml.safe_load((REPO / "config" / "cmu_pairs.yaml").read_text())["datasets"]["cmu"]
#: an SBU sequence folder as a table (README "Your own captures"), without labels
SBU_TABLE = {
    "kind": "table", "format": "csv", "header": False, "layout": "wide",
    "columns": {"frame": 1}, "leading": 1, "persons": 2,
    "joints": ["head", "neck", "torso", "l_shoulder", "l_elbow", "l_hand", "r_shoulder",
               "r_elbow", "r_hand", "l_hip", "l_knee", "l_foot", "r_hip", "r_knee", "r_foot"],
    "scale": [-2560, -1920, "10000/7.8125"], "offset": [1280, 960, 0], "units": "mm",
    "fps": 15,
}


def config(datasets: dict, **overrides) -> dict:
    cfg = copy.deepcopy(BASE)
    cfg["datasets"] = datasets
    cfg.update(overrides)
    return cfg


def no_eval_outputs(plan, dataset: str) -> None:
    """Nothing of ``dataset`` is an evaluation, selection or confusion output or input."""
    files = targets.all_outputs(plan) + [p for v in targets.report_inputs(plan).values()
                                         for p in v]
    assert not [t for t in files if f"/eval/{dataset}/" in t]
    assert plan.evaluations_of(dataset) == [] and plan.selection_candidates_of(dataset) == []
    assert plan.confusion_names(dataset) == [] and dataset not in plan.preregistered_datasets()


def inbox(tmp_path: Path, sbu_root: Path) -> Path:
    """Four real SBU sequences as captures in two groups (batches) of an inbox folder:
    ``<batch>/<capture>/skeleton_pos.txt``."""
    root = tmp_path / "inbox"
    for batch, seqs in (("b1", ["s01s02/01/001", "s01s02/04/001"]),
                        ("b2", ["s03s04/04/001", "s03s04/06/001"])):
        for s in seqs:
            shutil.copytree(sbu_root / s, root / batch / s.replace("/", "_"))
    return root


def test_cmu_takes_are_ingested_with_matrices_and_figure3_but_not_evaluated(cmu_root):
    plan = build_plan(config({"cmu": {**CMU, "root": str(cmu_root)}}))
    why = plan.datasets["cmu"].not_evaluated
    assert why is not None and "no class is in two or more folds" in why
    assert "3 groups with a fold, 3 classes" in why
    no_eval_outputs(plan, "cmu")
    outs = targets.all_outputs(plan)
    for rep in ("jd", "srbp_paper"):  # the matrices of main: jd, srbp_paper, jd+srbp_paper
        assert f"results/dtw/cmu/{rep}" in outs
    assert not [o for o in outs if "trainweighted" in o]
    assert plan.figure3.dataset == "cmu" and targets.report_inputs(plan)["figure3"]
    report = targets.report_inputs(plan)
    assert report["metrics"] == [] and report["sweep"] == []
    assert jobs.not_evaluated_args(plan).startswith("--not-evaluated 'cmu=no class is in two")


def test_unlabelled_dataset_is_featurised_not_evaluated(tmp_path, sbu_root):
    root = inbox(tmp_path, sbu_root)
    datasets = {"synthetic": BASE["datasets"]["synthetic"],
                "new": {**SBU_TABLE, "root": str(root), "labelled": False,
                        "files": "{group}/{sequence}/skeleton_pos.txt"}}
    plan = build_plan(config(datasets))
    assert plan.datasets["new"].groups == ("b1", "b2") and not plan.datasets["new"].labelled
    assert plan.datasets["new"].not_evaluated.startswith("unlabelled (labelled: false)")
    assert plan.evaluated("synthetic") and plan.evaluated_datasets() == ["synthetic"]
    no_eval_outputs(plan, "new")
    outs = targets.all_outputs(plan)
    assert [o for o in outs if "/new/" in o or o.endswith("/new.parquet")] == [
        "results/index/new.parquet", "results/features/new/jd", "results/features/new/rp",
        "results/features/new/srbp_limb", "results/queries/new/synthetic.parquet"]
    # the inbox: answered against the labelled dataset's selected model
    assert dict(plan.inbox) == {"new": ("synthetic",)}
    assert plan.inbox_models["synthetic"] == "selected"
    inputs = targets.query_inputs(plan, "new", "synthetic")
    assert inputs["model"] == "results/models/synthetic/selected"
    assert inputs["frames"] == ["results/frames/new/b1.parquet", "results/frames/new/b2.parquet"]
    assert "--previous results/cache/queries/new/synthetic.parquet" in jobs.query_args(
        plan, "new", "synthetic")
    assert targets.report_inputs(plan)["queries"] == ["results/queries/new/synthetic.parquet"]
    assert plan.figure3.dataset == "synthetic"  # never the unlabelled one
    assert "eval/synthetic/jd/metrics.json" in " ".join(targets.report_inputs(plan)["metrics"])
    # the labels are not read: the ingest spec says so, and the frames get label ""
    assert '"labelled": false' in jobs.ingest_spec_json(plan, "new")
    spec = DatasetSpec.from_dict("new", json.loads(jobs.dataset_spec_json(plan, "new")))
    assert {c.label for c in spec.read_group("b1")} == {""}
    with pytest.raises(ConfigError, match=r"unlabelled .* Figure 3 compares classes"):
        build_plan(config(datasets, report={**BASE["report"], "figure3_dataset": "new"}))


def test_labelled_kind_sbu_can_be_unlabelled(mini_release):
    spec = DatasetSpec.from_dict("inbox", {"kind": "sbu", "root": str(mini_release),
                                           "labelled": False})
    caps = spec.read_group("s01s02")
    assert caps and {c.label for c in caps} == {""}
    labelled = DatasetSpec.from_dict("sbu", {"root": str(mini_release)})
    assert len({c.label for c in labelled.read_group("s01s02")}) > 1
    assert labelled.group_labels()["s01s02"] == {c.label for c in labelled.read_group("s01s02")}


def test_each_class_in_one_group_is_not_evaluated_two_groups_of_a_class_is(tmp_path, sbu_root):
    root = tmp_path / "lab"
    # group g1 holds pushing only, g2 hugging only: no class in two folds
    for group, cls, seq in (("g1", "04", "s01s02/04/001"), ("g2", "06", "s03s04/06/001")):
        shutil.copytree(sbu_root / seq, root / group / cls / "001")
    entry = {**SBU_TABLE, "root": str(root), "files": "{group}/{label}/{sequence}/skeleton_pos.txt"}
    plan = build_plan(config({"lab": entry}))
    assert "no class is in two or more folds (2 groups with a fold, 2 classes" in (
        plan.datasets["lab"].not_evaluated)
    no_eval_outputs(plan, "lab")
    assert "results/dtw/lab/jd" in targets.all_outputs(plan)
    # pushing in both groups: cross-group classification is possible
    shutil.copytree(sbu_root / "s03s04/04/001", root / "g2" / "04" / "001")
    plan = build_plan(config({"lab": entry}))
    assert plan.evaluated("lab") and plan.evaluations_of("lab")
    # one class only
    shutil.rmtree(root / "g2" / "06")
    shutil.rmtree(root / "g1")
    plan = build_plan(config({"lab": entry}))
    assert "fewer than two classes" in plan.datasets["lab"].not_evaluated


def test_sbu_and_synthetic_are_evaluated_as_before(sbu_root):
    plan = build_plan(config({"synthetic": BASE["datasets"]["synthetic"],
                              "sbu": {**BASE["datasets"]["sbu"], "root": str(sbu_root)}}))
    assert plan.evaluated_datasets() == ["synthetic", "sbu"] and plan.not_evaluated() == {}
    assert jobs.not_evaluated_args(plan) == ""
    labels = plan.datasets["sbu"].spec.group_labels()
    assert len(labels) == 21 and all(len(v) >= 6 for v in labels.values())


def test_inbox_settings_and_skeleton_checks(tmp_path, sbu_root):
    root = inbox(tmp_path, sbu_root)
    entry = {**SBU_TABLE, "root": str(root), "labelled": False,
             "files": "{group}/{sequence}/skeleton_pos.txt"}
    synthetic = BASE["datasets"]["synthetic"]
    plan = build_plan(config({"synthetic": synthetic, "new": entry},
                             inbox={"k": 4, "model": "jd"}))
    assert plan.inbox_k == 4 and plan.inbox_models == {"synthetic": "jd"}
    assert "--model jd --k 4" in jobs.query_args(plan, "new", "synthetic")
    assert targets.query_inputs(plan, "new", "synthetic")["features"] == [
        "results/features/synthetic/jd"]
    with pytest.raises(ConfigError, match=r"inbox\.model: 'nope' is not a model"):
        build_plan(config({"synthetic": synthetic, "new": entry}, inbox={"model": "nope"}))
    with pytest.raises(ConfigError, match=r"inbox\.libraries: 'sbu' is not a dataset in use"):
        build_plan(config({"synthetic": synthetic, "new": entry}, inbox={"libraries": ["sbu"]}))
    # another skeleton than the library's: one line naming both
    other = {**entry, "topology": "kinect25"}
    with pytest.raises(ConfigError, match=r"skeleton 'kinect25' is not that of any library "
                                          r"dataset \(synthetic: kinect15\)"):
        build_plan(config({"synthetic": synthetic, "new": other}))
    # an empty inbox folder: nothing to answer, logged
    empty = tmp_path / "empty"
    empty.mkdir()
    plan = build_plan(config({"synthetic": synthetic, "new": {**entry, "root": str(empty)}}))
    assert dict(plan.inbox) == {} and "(unlabelled) has no captures yet" in " ".join(
        plan.warnings)
    assert not [o for o in targets.all_outputs(plan) if "new" in o]
