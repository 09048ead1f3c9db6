"""The plan's models (rule ``model``): the main evaluations and the selection's winner, per
evaluated dataset, under the dataset's people protocol."""

from __future__ import annotations

import copy
import json
import shlex
from pathlib import Path

import yaml

from srbp.study import build_plan, jobs, targets

REPO = Path(__file__).resolve().parents[2]
BASE = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
# an explicit results folder (the config's default is results/<study name>: srbp.layout)
BASE["results"] = "results"


def spec(plan, dataset: str, model: str) -> dict:
    return json.loads(shlex.split(jobs.model_spec_json(plan, dataset, model))[0])


def test_synthetic_models_are_file_order_with_the_selection_winner() -> None:
    plan = build_plan(BASE)
    assert plan.model_people("synthetic") == "ordered"
    assert plan.models_of("synthetic") == {e: e for e in ("jd", "srbp_paper", "jd+srbp_paper")}
    selection, cands = plan.model_selection("synthetic")
    selection = plan.layout.selection("synthetic", selection)
    assert selection == "results/eval/synthetic/selected.json"
    assert cands == list(plan.selection_candidates)
    assert plan.model_names("synthetic") == ["jd", "srbp_paper", "jd+srbp_paper", "selected"]
    outs = targets.all_outputs(plan)
    for m in plan.model_names("synthetic"):
        assert f"results/models/synthetic/{m}" in outs
    s = spec(plan, "synthetic", "jd+srbp_paper")
    assert s["people"] == "ordered" and s["evaluation"] == "jd+srbp_paper"
    assert [r["matrix"] for r in s["representations"]] == [
        "results/dtw/synthetic/jd", "results/dtw/synthetic/srbp_paper"]
    inputs = targets.model_inputs(plan, "synthetic", "selected")
    assert inputs["selection"] == selection and "results/dtw/synthetic/jd" in inputs["matrices"]
    sel = spec(plan, "synthetic", "selected")
    # per-fold block weights cannot be persisted: not a candidate of the model
    assert "srbp_paper_trainweighted" not in sel["candidates"] and "jd" in sel["candidates"]
    assert plan.code.models and plan.code.models != plan.code.evaluate


def test_sbu_models_use_the_unordered_matrices_and_the_preregistered_winner(sbu_root) -> None:
    cfg = copy.deepcopy(BASE)
    cfg["datasets"]["sbu"]["root"] = str(sbu_root)
    plan = build_plan(cfg)
    assert plan.model_people("sbu") == "unordered"
    assert plan.models_of("sbu") == {"jd": "jd.unordered", "srbp_paper": "srbp_paper.unordered",
                                     "jd+srbp_paper": "jd+srbp_paper.unordered"}
    s = spec(plan, "sbu", "jd+srbp_paper")
    assert s["people"] == "unordered" and s["evaluation"] == "jd+srbp_paper.unordered"
    assert [r["matrix"] for r in s["representations"]] == [
        "results/dtw/sbu/jd.unordered", "results/dtw/sbu/srbp_paper.unordered"]
    selection, cands = plan.model_selection("sbu")
    assert plan.layout.selection("sbu", selection) == "results/eval/sbu/selected_preregistered.json"
    assert cands == ["jd.unordered", "srbp_paper.unordered", "jd+srbp_paper.unordered",
                     "jd+jd_vel.unordered"]
    sel = spec(plan, "sbu", "selected")
    assert sel["people"] == "unordered" and set(sel["candidates"]) == set(cands)
    assert sel["candidates"]["jd+jd_vel.unordered"]["representations"][1]["matrix"] == (
        "results/dtw/sbu/jd_vel.unordered")
    # the synthetic dataset beside it keeps file-order models
    assert plan.models_of("synthetic")["jd"] == "jd"
