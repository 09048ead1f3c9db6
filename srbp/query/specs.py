"""Model specs (the input of ``srbp model --spec``) from the workflow's configuration.

An evaluation of the configuration is a representation (``representations.<name>``) or a
combination of them (``evaluation.combinations.<name>``); each representation names its
feature sets (``features.<name>``), optional ``scales`` and ``transforms``; the DTW window is
``dtw.window``. The spec lists, per representation, the feature specs, transforms, scales,
window and the matrix folder. The person-order protocol of a spec is that of the matrices it
names (a model trained on file-order distances must answer with file-order DTW, one trained on
distances minimised over the people's orders with that minimum):

* :func:`model_spec` (from a configuration) names the file-order matrices
  ``<results>/dtw/<dataset>/<representation>``: protocol ``ordered``;
* :func:`plan_model_spec` (from the study plan, what the workflow's ``models`` rule runs) names
  the matrices of the evaluation's protocol: ``jd`` -> ``<results>/dtw/<dataset>/jd``,
  ``ordered``; its people-unordered twin ``jd.unordered`` ->
  ``<results>/dtw/<dataset>/jd.unordered``, with the dataset's ``people`` (``unordered``, or
  its groups of interchangeable persons), so ``srbp query`` then minimises its DTW over the
  query's person orders (:mod:`srbp.dtw.people`) as ``srbp dtw --people`` did.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from srbp.errors import ConfigError
from srbp.layout import Layout

#: person-order protocol of the matrices :func:`model_spec` names
#: (``<results>/dtw/<dataset>/<rep>``: people in file order)
MATRIX_PEOPLE = "ordered"


def split_window(evaluation: str) -> tuple[str, int | None]:
    """``jd.w3`` -> ``("jd", 3)`` (a window sweep point); ``jd`` -> ``("jd", None)``."""
    base, _, w = evaluation.partition(".w")
    return (base, int(w)) if w.isdigit() else (evaluation, None)


def evaluation_representations(config: Mapping[str, Any], evaluation: str) -> list[str]:
    """The representations an evaluation joins (one for a representation's own evaluation)."""
    evaluation = split_window(evaluation)[0]
    combos = config.get("evaluation", {}).get("combinations", {}) or {}
    if evaluation in combos:
        return list(combos[evaluation])
    if evaluation in config.get("representations", {}):
        return [evaluation]
    raise ConfigError(f"evaluation {evaluation!r} is neither a representation nor a "
                      "combination of the configuration")


def persistable(config: Mapping[str, Any], evaluation: str) -> bool:
    """False when a representation of the evaluation has per-fold weights (``weights:
    train``: its distances exist only per outer fold, not for a model of all sequences), or
    the evaluation is not in the configuration (a step-sweep point)."""
    reps = config["representations"]
    try:
        names = evaluation_representations(config, evaluation)
    except ConfigError:
        return False
    return all(reps[r].get("weights", "fixed") != "train" for r in names)


def model_spec(config: Mapping[str, Any], results: str, dataset: str, evaluation: str
               ) -> dict[str, Any]:
    """The ``srbp model --spec`` object of ``evaluation`` on ``dataset``."""
    reps = []
    default = (config.get("dtw") or {}).get("window")
    _, swept = split_window(evaluation)
    window = default if swept is None else swept
    suffix = "" if window in (None, default) else f".w{window}"
    for r in evaluation_representations(config, evaluation):
        entry = config["representations"][r]
        if entry.get("weights", "fixed") == "train":
            raise ConfigError(f"representation {r!r} has weights fitted per fold; it cannot "
                              "be persisted as one model")
        reps.append({
            "name": r,
            "matrix": Layout(results).matrix(dataset, f"{r}{suffix}"),
            "features": [{"name": f, "spec": dict(config["features"][f])}
                         for f in entry["features"]],
            "transforms": entry.get("transforms"),
            "scales": entry.get("scales"),
            "window": window,
        })
    return {"dataset": dataset, "evaluation": evaluation, "people": MATRIX_PEOPLE,
            "representations": reps}


def selection_spec(config: Mapping[str, Any], results: str, dataset: str,
                   candidates: list[str]) -> dict[str, Any]:
    """The ``srbp model --selected`` spec: every persistable candidate's spec by name."""
    specs = {e: model_spec(config, results, dataset, e) for e in candidates
             if persistable(config, e)}
    return {"dataset": dataset, "people": MATRIX_PEOPLE, "candidates": specs}


def plan_people(plan: Any, dataset: str, evaluation: str) -> Any:
    """The ``people`` of a model of a plan's evaluation: ``ordered`` for a file-order
    evaluation, the dataset's ``people`` (``unordered`` or groups) for an ``.unordered`` one."""
    if plan.evaluations[evaluation].people == "ordered":
        return "ordered"
    people = plan.datasets[dataset].spec.people
    return people if isinstance(people, str) else [list(g) for g in people]


def plan_model_spec(plan: Any, dataset: str, evaluation: str) -> dict[str, Any]:
    """:func:`model_spec` from a study plan (:class:`srbp.study.Plan`): its representations,
    feature sets, and the matrix folders of the evaluation's people protocol (``jd``: file
    order; ``jd.unordered``: the ``.unordered`` matrices, people as the dataset says)."""
    ev = plan.evaluations[evaluation]
    config = {
        "features": {k: dict(v) for k, v in plan.features.items()},
        "representations": {k: {"features": list(v["features"]),
                                **{key: list(v[key]) if isinstance(v[key], tuple) else v[key]
                                   for key in ("scales", "transforms", "weights") if key in v}}
                            for k, v in plan.representations.items()},
        "evaluation": {"combinations": {split_window(evaluation)[0]: list(ev.reps)}},
        "dtw": {"window": plan.dtw_window},
        "datasets": {dataset: dict(plan.datasets[dataset].entry)},
    }
    spec = model_spec(config, plan.results, dataset, evaluation)
    window = ev.window if ev.window is not None else plan.dtw_window
    for rep in spec["representations"]:
        rep["window"] = window
        rep["matrix"] = plan.layout.matrix(
            dataset, plan.matrix_name(rep["name"], ev.window, ev.people),
            foldwise=plan.is_foldwise(rep["name"]))
    spec["people"] = plan_people(plan, dataset, evaluation)
    return spec


def plan_persistable(plan: Any, evaluation: str) -> bool:
    """:func:`persistable` for an evaluation of a study plan."""
    ev = plan.evaluations.get(evaluation)
    return ev is not None and all(
        plan.representations[r].get("weights", "fixed") != "train" for r in ev.reps)


def plan_selection_spec(plan: Any, dataset: str, candidates: list[str] | None = None
                        ) -> dict[str, Any]:
    """:func:`selection_spec` from a study plan: every persistable candidate (default: the
    plan's file-order selection candidates), each with the matrices of its protocol."""
    names = plan.selection_candidates if candidates is None else candidates
    cands = {e: plan_model_spec(plan, dataset, e) for e in names if plan_persistable(plan, e)}
    people = {json.dumps(c["people"]) for c in cands.values()}
    return {"dataset": dataset,
            "people": json.loads(people.pop()) if len(people) == 1 else MATRIX_PEOPLE,
            "candidates": cands}
