"""The study plan (srbp.study) on the repository's configuration and variants, no Snakemake."""

from __future__ import annotations

import copy
import json
import shlex
from pathlib import Path

import pytest
import yaml

from srbp.errors import ConfigError
from srbp.study import build_plan, jobs, step_name, targets

REPO = Path(__file__).resolve().parents[2]
BASE = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
# an explicit results folder (the config's default is results/<study name>: srbp.layout)
BASE["results"] = "results"


def config(**overrides) -> dict:
    cfg = copy.deepcopy(BASE)
    for key, value in overrides.items():
        cfg[key] = value
    return cfg


def fails(cfg: dict, message: str) -> None:
    """build_plan(cfg) raises a one-line ConfigError containing ``message``."""
    with pytest.raises(ConfigError) as err:
        build_plan(cfg)
    assert message in str(err.value) and "\n" not in str(err.value)


def with_sweeps(**sweeps) -> dict:
    return config(sweeps={**BASE["sweeps"], **sweeps})


def test_default_datasets_skipped_with_reason_and_embedded_warning() -> None:
    plan = build_plan(BASE)
    assert list(plan.datasets) == ["synthetic"]
    assert plan.datasets["synthetic"].groups[:2] == ("p01p02", "p01p03")
    assert len(plan.datasets["synthetic"].groups) == 10
    assert [(s.name, s.disabled) for s in plan.skipped] == [("sbu", False), ("sbu_noisy", False)]
    assert "datasets.sbu.root is not set" in plan.skipped[0].reason
    assert any(w.startswith("dataset 'sbu_noisy' is not used: datasets.sbu_noisy.root is not "
                            "set. To add it") for w in plan.warnings)
    assert any("this run uses the embedded synthetic dataset only" in w for w in plan.warnings)


def test_sbu_with_missing_folder_is_skipped_and_a_real_one_used(tmp_path: Path) -> None:
    datasets = {"synthetic": {"enabled": False}, "sbu": {"root": str(tmp_path / "nowhere")}}
    fails(config(datasets=datasets),
          "no dataset is enabled")
    (tmp_path / "rel" / "s01s02").mkdir(parents=True)
    (tmp_path / "rel" / "notaset").mkdir()
    datasets["sbu_noisy"] = {"kind": "sbu", "root": str(tmp_path / "rel")}
    plan = build_plan(config(datasets=datasets))
    assert list(plan.datasets) == ["sbu_noisy"]
    assert plan.datasets["sbu_noisy"].groups == ("s01s02",)
    assert plan.skipped[0].disabled and plan.skipped[0].name == "synthetic"
    assert f"folder {str(tmp_path / 'nowhere')!r} does not exist" in plan.skipped[1].reason
    assert not any("embedded" in w for w in plan.warnings)
    assert plan.figure3.dataset == "sbu_noisy"


@pytest.mark.parametrize(("entry", "message"), [
    ({"kind": "sbu", "rot": "/x"}, "datasets.d: unknown setting(s) rot for kind 'sbu'"),
    ({"kind": "synthetic", "n_sets": "ten"}, "datasets.d.n_sets: 'ten' is not of type"),
    ({"kind": "synthetic", "folds": {"p01p02": 0}}, "datasets.d.folds.p01p02: 0 is less than"),
    ({"kind": "motion"}, "datasets.d: unknown kind 'motion'"),
    ({}, "datasets.d: unknown kind None"),
])
def test_bad_dataset_entries_are_one_line_config_errors(entry, message) -> None:
    with pytest.raises(ConfigError) as err:
        build_plan(config(datasets={"d": entry}))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_step_sweep_names_reuse_and_series() -> None:
    plan = build_plan(BASE)
    assert step_name(0.09) == "9cm" and step_name(0.075) == "7p5cm"
    assert plan.step_sweep[0.09] == "srbp_paper"  # equal to the configured representation
    assert plan.step_sweep[0.03] == "srbp_paper_3cm"
    assert plan.representations["srbp_paper_3cm"]["features"] == ("rp", "srbp_limb_3cm")
    assert plan.features["srbp_limb_3cm"]["step"] == 0.03
    assert "srbp_limb_9cm" not in plan.features and "srbp_paper_9cm" not in plan.representations
    assert plan.step_series == "srbp_paper"
    assert plan.evaluations["srbp_paper"].step == 0.09
    assert "srbp_paper" not in plan.step_only and "srbp_paper_3cm" in plan.step_only
    assert "--step 0.03 --tag series=srbp_paper" in jobs.evaluate_options(plan, "srbp_paper_3cm")
    items = json.loads(shlex.split(jobs.many_json(plan, "synthetic", ["srbp_paper"]))[0])
    assert items[0]["step"] == 0.09 and items[0]["tags"] == {"series": "srbp_paper"}


def test_an_equal_configured_feature_set_is_reused_by_the_sweep() -> None:
    feats = {**BASE["features"], "fine": {"kind": "srbp", "level": "limb", "pairs": "inter",
                                          "step": 0.05}}
    plan = build_plan(config(features=feats))
    assert plan.step_sweep[0.05] == "srbp_paper_5cm"
    assert plan.representations["srbp_paper_5cm"]["features"] == ("rp", "fine")
    assert "srbp_limb_5cm" not in plan.features


def test_the_sweep_base_comes_from_the_config() -> None:
    cfg = with_sweeps(step=[0.05, 0.09], step_representation="srbp_body",
                      step_feature_set="srbp_body")
    plan = build_plan(cfg)
    assert plan.step_sweep == {0.05: "srbp_body_5cm", 0.09: "srbp_body"}
    assert plan.features["srbp_body_5cm"] == {**BASE["features"]["srbp_body"], "step": 0.05}
    assert plan.step_series == "srbp_body"
    fails(with_sweeps(step_representation="jd"),
          "sweeps.step_feature_set: 'srbp_limb' is not a feature")
    fails(with_sweeps(step_representation="jd", step_feature_set="jd"),
          "sweeps.step_feature_set: feature set 'jd' has no step")
    fails(with_sweeps(step_representation="nope"),
          "sweeps.step_representation: unknown representation")


@pytest.mark.parametrize(("section", "change", "message"), [
    ("combinations", {"jd": ["jd", "srbp_paper"]},
     "combination 'jd' has the name of a representation; rename it"),
    ("combinations", {"x": ["jd", "nope"]}, "combination 'x' names unknown representation"),
    ("representations", {"srbp_paper_3cm": {"features": ["jd"]}},
     "representation 'srbp_paper_3cm' is the name the step sweep gives its 0.03 m point"),
    ("representations", {"r": {"features": ["nope"]}},
     "representation 'r' names unknown feature set 'nope'"),
    ("representations", {"r": {"features": ["jd"], "scales": [1, 2]}},
     "representation 'r': 2 scales for 1 feature sets"),
    ("representations", {"r": {"features": ["rp", "jd"], "scales": [1, 2], "weights": "train"}},
     "'r': `scales` cannot be combined with `weights: train`"),
    ("features", {"srbp_limb_3cm": {"kind": "jd"}},
     "feature set 'srbp_limb_3cm' is the name the step sweep gives its 0.03 m point"),
    ("main", ["nope"], "evaluation.main names unknown representation 'nope'"),
])
def test_collisions_and_unknown_references_are_config_errors(section, change, message) -> None:
    cfg = config()
    if section in ("combinations", "main"):
        block = cfg["evaluation"]
        block[section] = change if section == "main" else {**block[section], **change}
    else:
        cfg[section] = {**cfg[section], **change}
    with pytest.raises(ConfigError) as err:
        build_plan(cfg)
    assert message in str(err.value)


def test_two_per_fold_representations_cannot_be_joined() -> None:
    cfg = config()
    cfg["representations"]["tw2"] = {"features": ["jd", "rp"], "weights": "train"}
    cfg["evaluation"]["combinations"]["bad"] = ["srbp_paper_trainweighted", "tw2"]
    fails(cfg,
          "'bad': at most one per-fold representation")


def test_batches_sweep_points_and_selection_candidates() -> None:
    plan = build_plan(BASE)
    reps = list(BASE["representations"])
    assert plan.batches["representations"] == tuple(reps)
    assert plan.batches["combinations"] == tuple(BASE["evaluation"]["combinations"])
    assert sorted(plan.sweep_points) == ["C0.1", "C1", "C10", "w3", "w6"]
    assert plan.sweep_points["C1"] == ("jd.C1", "srbp_paper.C1", "jd+srbp_paper.C1")
    assert plan.evaluations["jd.w3"].window == 3 and plan.evaluations["jd.C10"].C == 10.0
    assert "jd.w3" in plan.selection_candidates and "jd.C1" not in plan.selection_candidates
    assert "srbp_paper_3cm" in plan.selection_candidates
    assert "--C 1.0 --C-select fixed" in jobs.evaluate_options(plan, "jd.C1")
    assert "--tag window=6" in jobs.evaluate_options(plan, "jd.w6")
    # the window equal to the default window is the main evaluation itself
    plan6 = build_plan(config(dtw={**BASE["dtw"], "window": 6}))
    assert "w6" not in plan6.sweep_points and plan6.matrix_name("jd", 6) == "jd"
    assert plan6.matrix_name("jd", 3) == "jd.w3" and plan6.split_matrix("jd") == ("jd", 6)
    # foldwise matrices live under dtw_folds/
    shared, folds = targets.eval_matrices(plan, "synthetic", "jd+srbp_paper_trainweighted")
    assert shared == ["results/dtw/synthetic/jd"]
    assert folds == "results/dtw_folds/synthetic/srbp_paper_trainweighted"


def _jobs(plan) -> set[tuple[str, str]]:
    """(kind, name) of every job-defining entity of the plan (one dataset)."""
    out = {("features", f) for f in plan.features}
    out |= {("matrix", r) for r in plan.representations}
    out |= {("step-only", r) for r in plan.step_only}
    out |= {("point", p) for p in plan.sweep_points}
    out |= {("batch", f"{b}:{','.join(es)}") for b, es in plan.batches.items()}
    return out


def test_what_a_new_sweep_value_or_representation_adds() -> None:
    base = _jobs(build_plan(BASE))
    steps = [*BASE["sweeps"]["step"], 0.12]
    assert _jobs(build_plan(with_sweeps(step=steps))) - base == {
        ("features", "srbp_limb_12cm"), ("matrix", "srbp_paper_12cm"),
        ("step-only", "srbp_paper_12cm")}
    assert _jobs(build_plan(with_sweeps(C=[0.1, 1, 10, 100]))) - base == {("point", "C100")}
    reps = {**BASE["representations"], "jd_copy": {"features": ["jd"]}}
    added = _jobs(build_plan(config(representations=reps))) - base
    assert {k for k, _ in added} == {"matrix", "batch"}
    assert ("matrix", "jd_copy") in added
    assert all(not n.startswith("combinations:") for k, n in added if k == "batch")


def test_empty_sweeps_give_no_sweep_work() -> None:
    plan = build_plan(with_sweeps(step=[], C=[], window=[]))
    assert plan.step_sweep == {} and plan.sweep_points == {} and plan.step_only == ()
    report = targets.report_inputs(plan)
    assert report["sweep"] == [] and report["param_sweep"] == []
    assert plan.evaluations["srbp_paper"].step is None


def test_figure3_from_the_config() -> None:
    plan = build_plan(BASE)
    assert plan.figure3.dataset == "synthetic"
    assert plan.figure3.representations == ("jd", "srbp_body", "srbp_limb")
    plan = build_plan(config(report={"figure3_representations": ["rp"]}))
    assert plan.figure3.representations == ("rp",)
    assert "rp=results/features/synthetic/rp/*.parquet" in jobs.figure3_args(plan)
    fails(config(report={"figure3_representations": ["nope"]}),
          "report.figure3_representations: unknown")
    fails(config(report={"figure3_dataset": "sbu"}),
          "report.figure3_dataset: dataset 'sbu' is not in use")


def test_paths_with_spaces_are_quoted_in_every_argument() -> None:
    plan = build_plan(config(results="/tmp/res with space"))
    assert plan.layout.features("synthetic", "jd") == "/tmp/res with space/features/synthetic/jd"
    args = shlex.split(jobs.dtw_feature_args(plan, "synthetic", "srbp_paper"))
    assert args == ["--features", "/tmp/res with space/features/synthetic/rp/*.parquet",
                    "--features", "/tmp/res with space/features/synthetic/srbp_limb/*.parquet"]
    args = shlex.split(jobs.eval_matrix_args(plan, "synthetic", "jd+srbp_paper_trainweighted"))
    assert args == ["--matrix", "/tmp/res with space/dtw/synthetic/jd", "--fold-matrices",
                    "/tmp/res with space/dtw_folds/synthetic/srbp_paper_trainweighted"]
    items = json.loads(shlex.split(jobs.many_json(plan, "synthetic", ["jd"]))[0])
    assert items[0]["out_metrics"] == "/tmp/res with space/eval/synthetic/jd/metrics.json"
    fig3 = shlex.split(jobs.figure3_args(plan))
    assert fig3[1] == "/tmp/res with space/index/synthetic.parquet"
    assert "jd=/tmp/res with space/dtw/synthetic/jd" in fig3


def test_ingest_spec_holds_only_group_content_and_digests_are_per_kind() -> None:
    plan = build_plan(BASE)
    spec = json.loads(jobs.ingest_spec_json(plan, "synthetic"))
    assert spec == {"seed": 0, "sequences_per_class": 1, "noise_m": 0.015}
    grown = config(datasets={**BASE["datasets"],
                             "synthetic": {**BASE["datasets"]["synthetic"], "n_sets": 12}})
    plan12 = build_plan(grown)
    assert jobs.ingest_spec_json(plan12, "synthetic") == jobs.ingest_spec_json(plan, "synthetic")
    assert jobs.dataset_spec_json(plan12, "synthetic") != jobs.dataset_spec_json(plan, "synthetic")
    assert len(plan12.datasets["synthetic"].groups) == 12
    assert set(plan.code.ingest) == {"synthetic"}
    assert plan.feature_code("jd") == plan.feature_code("jd_vel") != plan.feature_code("rp")
    assert len({plan.code.dtw, plan.code.evaluate, plan.code.report}) == 3


def test_the_plan_is_immutable() -> None:
    plan = build_plan(BASE)
    with pytest.raises(TypeError):
        plan.features["x"] = {}  # type: ignore[index]
    with pytest.raises(TypeError):
        plan.representations["jd"]["features"] += ("rp",)  # type: ignore[index]
    with pytest.raises(AttributeError):
        plan.results = "elsewhere"  # type: ignore[misc]


# ---------------------------------------------------------------------------- people protocols
def _both(protocols=("ordered", "unordered"), **synthetic) -> dict:
    return config(datasets={"synthetic": {**BASE["datasets"]["synthetic"],
                                          "protocols": list(protocols), **synthetic}})


def test_people_protocols_default_and_twins() -> None:
    plan = build_plan(BASE)
    assert plan.protocols("synthetic") == ("ordered",)
    assert plan.datasets["synthetic"].spec.people == "unordered"
    assert not any(v.people == "unordered" for v in plan.evaluations.values())
    assert plan.preregistered is None  # no dataset runs its protocol
    plan = build_plan(_both())
    ev = plan.evaluations
    assert ev["jd.unordered"].people == "unordered" and ev["jd.unordered"].reps == ("jd",)
    assert ev["jd.unordered.C1"].C == 1.0 and ev["jd.unordered.w3"].window == 3
    assert plan.sweep_points_unordered["C1"] == (
        "jd.unordered.C1", "srbp_paper.unordered.C1", "jd+srbp_paper.unordered.C1")
    assert "srbp_paper_3cm.unordered" in plan.step_only
    assert plan.batches["combinations_unordered"][0] == "jd+srbp_paper.unordered"
    # the matrices: named apart, `--people` passed, the shared folder of both protocols absent
    assert targets.eval_matrices(plan, "synthetic", "jd+srbp_paper.unordered.w3")[0] == [
        "results/dtw/synthetic/jd.unordered.w3", "results/dtw/synthetic/srbp_paper.unordered.w3"]
    assert plan.split_matrix("jd.unordered.w3") == ("jd", 3)
    assert plan.matrix_people("jd.unordered") == "unordered"
    assert "--people unordered" in jobs.dtw_options(plan, "jd.unordered", "synthetic")
    assert "--people" not in jobs.dtw_options(plan, "jd", "synthetic")
    assert targets.eval_matrices(plan, "synthetic", "srbp_paper_trainweighted.unordered")[1] == (
        "results/dtw_folds/synthetic/srbp_paper_trainweighted.unordered")
    # the ordered study is today's: same evaluations, same selection candidates
    ordered = build_plan(BASE)
    assert [e for e, v in ev.items() if v.people == "ordered"] == list(ordered.evaluations)
    assert plan.selection_candidates == ordered.selection_candidates
    # the pre-registered candidate set, under its protocol
    assert plan.preregistered["evaluations"] == (
        "jd.unordered", "srbp_paper.unordered", "jd+srbp_paper.unordered", "jd+jd_vel.unordered")
    assert plan.preregistered_datasets() == ["synthetic"]
    # Figure 3 and the confusion matrices under both protocols
    assert plan.figure3.names[-1] == "srbp_limb.unordered"
    assert "--fig3-unordered jd.unordered srbp_body.unordered srbp_limb.unordered" in (
        jobs.figure3_args(plan))
    assert plan.confusion_names("synthetic")[-1] == "jd+srbp_paper.unordered"
    assert targets.preregistered_file(plan, "synthetic") in targets.all_outputs(plan)


def test_unordered_only_and_people_groups() -> None:
    plan = build_plan(_both(["unordered"], people=[["A", "B"]]))
    assert plan.evaluations_of("synthetic")[0] == "jd.unordered"
    assert all(e.endswith(".unordered") or ".unordered." in e
               for e in plan.selection_candidates_of("synthetic"))
    assert "--people A,B" in jobs.dtw_options(plan, "jd.unordered", "synthetic")
    assert plan.confusion_names("synthetic") == [e + ".unordered" for e in plan.main]
    # Figure 3 draws the protocol run only: no file-order entry, no file-order matrix
    assert plan.figure3.names == tuple(r + ".unordered" for r in plan.figure3.representations)
    assert all(proto == "unordered" for _, _, proto in plan.figure3_entries())
    assert "results/dtw/synthetic/jd" not in targets.figure3_inputs(plan)["matrices"]


def test_people_errors() -> None:
    fails(_both(people="ordered"), "protocols: unordered needs people unordered")
    fails(_both(people="sideways"), "datasets.synthetic.people")
    pre = {**BASE["evaluation"]["preregistered"], "evaluations": ["jd", "nothing"]}
    fails(config(datasets=_both()["datasets"],
                 evaluation={**BASE["evaluation"], "preregistered": pre}),
          "unknown evaluation 'nothing'")


def test_profile_main_keeps_the_main_rows_one_protocol_no_sweeps(tmp_path: Path) -> None:
    """``profile: main`` (the large-dataset profile): the main and pre-registered rows, the
    representations and feature sets they need, one person-order protocol, no sweeps;
    ``profile: full`` is the configuration as written."""
    sbu = tmp_path / "sbu"
    (sbu / "s01s02" / "01" / "001").mkdir(parents=True)
    datasets = {**BASE["datasets"], "sbu": {**BASE["datasets"]["sbu"], "root": str(sbu)}}
    full = build_plan(config(datasets=datasets))
    assert build_plan(config(datasets=datasets, profile="full")) == full
    plan = build_plan(config(datasets=datasets, profile="main"))
    pre = BASE["evaluation"]["preregistered"]["evaluations"]
    rows = set(BASE["evaluation"]["main"]) | set(pre)
    # (each representation kept is evaluated on its own too: jd_vel, a member of jd+jd_vel)
    assert {e for e, v in plan.evaluations.items() if v.people == "ordered"} == rows | {"jd_vel"}
    assert set(plan.representations) == {"jd", "srbp_paper", "jd_vel"}
    assert set(plan.features) == {"jd", "rp", "srbp_limb", "jd_vel"}
    assert not plan.step_sweep and not plan.sweep_points and not plan.sweep_points_unordered
    # SBU runs both protocols when full; the one its `people` names under the profile
    assert full.datasets["sbu"].spec.protocols == ("ordered", "unordered")
    assert plan.datasets["sbu"].spec.protocols == ("unordered",)
    # a dataset configured with one protocol keeps it
    assert plan.datasets["synthetic"].spec.protocols == full.datasets["synthetic"].spec.protocols
    assert plan.figure3.representations == ("jd",)
    assert set(plan.preregistered["evaluations"]) == {f"{e}.unordered" for e in pre}
    assert len(plan.evaluations) < len(full.evaluations) / 4
    fails(config(datasets=datasets, profile="main",
                 evaluation={**BASE["evaluation"], "main": ["jd", "nope"]}),
          "evaluation.main names unknown representation 'nope'")
