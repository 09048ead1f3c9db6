"""The command-line arguments of a study plan's jobs, as the workflow's shell commands take them.

Each function renders one part of one rule's ``srbp`` command from the plan; every path in
it is shell-quoted (the files themselves: :mod:`srbp.study.targets` and :mod:`srbp.layout`).
"""

from __future__ import annotations

import json
import shlex
from typing import Any

from srbp.datasets.registry import kind_of
from srbp.query.specs import plan_model_spec, plan_selection_spec
from srbp.study.plan import SELECTED, Evaluation, Plan, thawed
from srbp.study.targets import dtw_inputs, eval_file, eval_matrices, matrix_dir


# ---------------------------------------------------------------------------- ingest
def ingest_spec_json(plan: Plan, dataset: str) -> str:
    """The dataset's settings that decide one group's content (the ingest job's spec)."""
    d = plan.datasets[dataset]
    content = kind_of(d.kind).group_content(thawed(d.entry))
    return json.dumps(content, sort_keys=True)


def quarantined_args(plan: Plan, dataset: str) -> str:
    """``--quarantined GROUP=WHY ...`` (shell-quoted) of the dataset's refused group names
    (:attr:`~srbp.study.plan.DatasetPlan.refused`), or ``""``."""
    refused = plan.datasets[dataset].refused
    if not refused:
        return ""
    return "--quarantined " + " ".join(shlex.quote(f"{g}={why}") for g, why in refused.items())


def dataset_spec_json(plan: Plan, dataset: str) -> str:
    """The dataset's whole config entry (the index job's spec: groups and folds)."""
    return json.dumps(thawed(plan.datasets[dataset].entry), sort_keys=True)


# ---------------------------------------------------------------------------- features and DTW
def feature_spec_json(plan: Plan, fset: str) -> str:
    """``srbp features --spec`` of feature set ``fset`` (JSON)."""
    return json.dumps(thawed(plan.features[fset]), sort_keys=True)


def dtw_feature_args(plan: Plan, dataset: str, matrix: str) -> str:
    """``--features <folder>/*.parquet`` per block (folder shell-quoted, glob not)."""
    return " ".join(f"--features {shlex.quote(folder)}/*.parquet"
                    for folder in dtw_inputs(plan, dataset, matrix).values())


def dtw_options(plan: Plan, matrix: str, dataset: str | None = None) -> str:
    """``srbp dtw`` options of a matrix: name, scales, transforms, window, and for the
    people-unordered protocol ``--people`` (the dataset's ``people``)."""
    rep, window = plan.split_matrix(matrix)
    r = plan.representations[rep]
    opts = f"--name {rep}"
    if plan.matrix_people(matrix) == "unordered":
        people = (plan.datasets[dataset].spec.people_option() if dataset is not None
                  else "unordered")
        opts += f" --people {shlex.quote(people)}"
    if r.get("scales"):
        opts += " --scales " + " ".join(str(s) for s in r["scales"])
    transforms = r.get("transforms")
    if transforms and set(transforms) != {"none"}:
        opts += " --transforms " + " ".join(transforms)
    if window:
        opts += f" --window {window}"
    return opts


def scheduler_arg(plan: Plan) -> str:
    """``--scheduler <address>`` of the configured Dask scheduler, or ``""``."""
    return f"--scheduler {shlex.quote(plan.dask_scheduler)}" if plan.dask_scheduler else ""


# ---------------------------------------------------------------------------- evaluations
def eval_matrix_args(plan: Plan, dataset: str, evaluation: str) -> str:
    """``--matrix`` for shared matrices, ``--fold-matrices`` for a per-fold one (quoted)."""
    shared, folds = eval_matrices(plan, dataset, evaluation)
    args = ("--matrix " + " ".join(shlex.quote(m) for m in shared)) if shared else ""
    return args + (f" --fold-matrices {shlex.quote(folds)}" if folds else "")


def many_json(plan: Plan, dataset: str, evaluations: list[str] | tuple[str, ...]) -> str:
    """``srbp evaluate --many`` JSON (shell-quoted): one entry per evaluation."""
    items = []
    for e in evaluations:
        shared, folds = eval_matrices(plan, dataset, e)
        item: dict[str, Any] = {"name": e, "matrix": shared,
                                "out_predictions": eval_file(plan, dataset, e, "predictions"),
                                "out_metrics": eval_file(plan, dataset, e, "metrics")}
        if folds:
            item["fold_matrices"] = folds
        step = plan.evaluations[e].step
        if step is not None:
            item["step"] = step
            item["tags"] = {"series": plan.step_series}
        items.append(item)
    return shlex.quote(json.dumps(items, sort_keys=True))


def evaluate_options(plan: Plan, evaluation: str | None = None) -> str:
    """``srbp evaluate`` options of an evaluation (``None``: one with C by inner CV)."""
    ev = plan.evaluations[evaluation] if evaluation else Evaluation("", ())
    cfg = plan.evaluation
    opts = "--classifiers " + " ".join(cfg["classifiers"])
    if ev.C is not None:
        opts += f" --C {ev.C} --C-select fixed"
    else:
        opts += " --C-grid " + " ".join(str(c) for c in cfg["C_grid"]) + " --C-select inner_cv"
    if "svm_rbf_dtw" in cfg["classifiers"]:
        opts += " --sigma-grid " + " ".join(str(s) for s in cfg.get("sigma_grid", [1]))
    if ev.step is not None:
        opts += f" --step {ev.step} --tag series={plan.step_series}"
    if ev.window is not None:
        opts += f" --tag window={ev.window}"
    return opts


# ---------------------------------------------------------------------------- models, inbox
def model_spec_json(plan: Plan, dataset: str, model: str) -> str:
    """``srbp model --spec`` (shell-quoted JSON): the evaluation's representations, feature
    sets and matrices of its protocol (:mod:`srbp.query.specs`)."""
    if model == SELECTED:
        spec = plan_selection_spec(plan, dataset, plan.model_selection(dataset)[1])
    else:
        spec = plan_model_spec(plan, dataset, plan.models_of(dataset)[model])
    return shlex.quote(json.dumps(spec, sort_keys=True))


def query_args(plan: Plan, dataset: str, library: str) -> str:
    """``srbp query`` options of an inbox job but ``--frames`` and ``--out`` (quoted)."""
    copy = shlex.quote(plan.layout.answers_copy(dataset, library))
    args = (f"--library {shlex.quote(plan.results)} --dataset {library} "
            f"--model {shlex.quote(plan.inbox_models[library])} --k {plan.inbox_k} "
            f"--previous {copy} --keep-copy {copy}")
    refused = quarantined_args(plan, dataset)
    return f"{args} {refused}" if refused else args


# ---------------------------------------------------------------------------- report
def not_evaluated_args(plan: Plan) -> str:
    """``srbp report --not-evaluated NAME=WHY ...`` (shell-quoted), or ``""``."""
    items = plan.not_evaluated()
    if not items:
        return ""
    return "--not-evaluated " + " ".join(shlex.quote(f"{d}={why}") for d, why in items.items())


def figure3_args(plan: Plan) -> str:
    """``srbp figure3`` arguments: index, per drawn name its features and matrix (the
    pose distances of the ``.unordered`` names minimised over the people's orders)."""
    d = plan.figure3.dataset
    entries = plan.figure3_entries()
    feats = " ".join(
        shlex.quote(f"{n}=" + ",".join(f"{plan.layout.features(d, fs)}/*.parquet"
                                       for fs in plan.representations[r]["features"]))
        for n, r, _ in entries)
    mats = " ".join(shlex.quote(f"{n}={matrix_dir(plan, d, r, people=p)}")
                    for n, r, p in entries)
    args = (f"--index {shlex.quote(plan.layout.index(d))} --fig3-features {feats} "
            f"--fig3-matrices {mats}")
    unordered = [n for n, _, p in entries if p == "unordered"]
    if unordered:
        args += " --fig3-unordered " + " ".join(shlex.quote(n) for n in unordered)
    return args
