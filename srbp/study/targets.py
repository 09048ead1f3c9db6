"""The files of a study plan's jobs: the Snakemake inputs and outputs of each rule.

Every path is the plan's :class:`~srbp.layout.Layout`'s; this module decides which files a job
reads and writes (the matrices an evaluation joins, the feature folders a query reads, the
default target's list), :mod:`srbp.study.jobs` the command-line arguments naming them.
"""

from __future__ import annotations

from typing import Any

from srbp.study.plan import PREREGISTERED, SELECTED, Plan


# ---------------------------------------------------------------------------- ingest
def frames_files(plan: Plan, dataset: str) -> list[str]:
    """The frames files of every capture group of ``dataset``."""
    return [plan.layout.frames(dataset, g) for g in plan.datasets[dataset].groups]


def group_inputs(plan: Plan, dataset: str, group: str) -> list[str]:
    """Source files of one group (its ingest job's inputs; empty for generated data)."""
    return [str(p) for p in plan.datasets[dataset].spec.group_inputs(group)]


# ---------------------------------------------------------------------------- features and DTW
def feature_outputs(plan: Plan, dataset: str, folder: str) -> list[str]:
    """The per-group files a features job writes into ``folder``."""
    return [f"{folder}/{g}.parquet" for g in plan.datasets[dataset].groups]


def matrix_dir(plan: Plan, dataset: str, rep: str, window: int | None = None,
               people: str = "ordered") -> str:
    """Output folder of a matrix (per-fold matrices live under ``dtw_folds/``)."""
    return plan.layout.matrix(dataset, plan.matrix_name(rep, window, people),
                              foldwise=plan.is_foldwise(rep))


def dtw_inputs(plan: Plan, dataset: str, matrix: str) -> dict[str, str]:
    """``block<k>`` -> the feature folder of the k-th feature set joined by the matrix."""
    rep, _ = plan.split_matrix(matrix)
    return {f"block{k}": plan.layout.features(dataset, fset)
            for k, fset in enumerate(plan.representations[rep]["features"])}


# ---------------------------------------------------------------------------- evaluations
def eval_file(plan: Plan, dataset: str, evaluation: str, kind: str) -> str:
    """``kind`` = ``metrics`` (JSON) or ``predictions`` (Parquet) of one evaluation."""
    return plan.layout.evaluation(dataset, evaluation, kind)


def eval_matrices(plan: Plan, dataset: str, evaluation: str) -> tuple[list[str], str | None]:
    """(shared matrix folders, the per-fold matrix folder or ``None``) of an evaluation."""
    ev = plan.evaluations[evaluation]
    shared = [matrix_dir(plan, dataset, r, ev.window, ev.people) for r in ev.reps
              if not plan.is_foldwise(r)]
    folds = [matrix_dir(plan, dataset, r, ev.window, ev.people) for r in ev.reps
             if plan.is_foldwise(r)]
    return shared, (folds[0] if folds else None)


def many_inputs(plan: Plan, dataset: str, evaluations: list[str] | tuple[str, ...]
                ) -> dict[str, Any]:
    """Index and every matrix folder (once) that the evaluations read."""
    mats: list[str] = []
    for e in evaluations:
        shared, folds = eval_matrices(plan, dataset, e)
        mats += [m for m in [*shared, *([folds] if folds else [])] if m not in mats]
    return {"index": plan.layout.index(dataset), "matrices": mats}


def preregistered_file(plan: Plan, dataset: str) -> str:
    """The pre-registered nested selection of ``dataset``."""
    return plan.layout.selection(dataset, PREREGISTERED)


def selected_file(plan: Plan, dataset: str) -> str:
    """The nested selection of ``dataset`` (``selected.json``)."""
    return plan.layout.selection(dataset, SELECTED)


# ---------------------------------------------------------------------------- models
def model_outputs(plan: Plan) -> list[str]:
    """Every model folder (of every evaluated dataset)."""
    return [plan.layout.model(d, m) for d in plan.datasets for m in plan.model_names(d)]


def model_inputs(plan: Plan, dataset: str, model: str) -> dict[str, Any]:
    """Index and matrices of a model (``selected``: also the selection file, and every
    candidate's matrices, since the winner is known only once the selection ran)."""
    inputs = many_inputs(plan, dataset, plan.model_evaluations(dataset, model))
    if model == SELECTED:
        inputs["selection"] = plan.layout.selection(dataset, plan.model_selection(dataset)[0])
    return inputs


# ---------------------------------------------------------------------------- the inbox
def query_outputs(plan: Plan) -> list[str]:
    """The answers of every inbox dataset against each of its libraries."""
    return [plan.layout.answers(d, lib) for d, libs in plan.inbox.items() for lib in libs]


def query_inputs(plan: Plan, dataset: str, library: str) -> dict[str, Any]:
    """The inbox's frames; the library's index, model and the feature folders its model's
    representations read (``selected``: every candidate's)."""
    model = plan.inbox_models[library]
    fsets = plan.feature_sets_of(plan.model_evaluations(library, model))
    return {"frames": frames_files(plan, dataset), "index": plan.layout.index(library),
            "model": plan.layout.model(library, model),
            "features": [plan.layout.features(library, f) for f in fsets]}


# ---------------------------------------------------------------------------- report
def figure3_ratios(plan: Plan) -> str:
    """Figure 3's between/within-class ratios (JSON)."""
    return plan.layout.report("figure3_ratios.json")


def report_inputs(plan: Plan) -> dict[str, list[str]]:
    """The report's inputs by kind (``metrics``, ``predictions``, ``param_sweep``, ``sweep``,
    ``figure3``, ``queries``, ``indexes``: the groups they list as quarantined)."""
    ds = plan.evaluated_datasets()
    ev = {d: plan.evaluations_of(d) for d in ds}
    table = {d: plan.table_evaluations(d) for d in ds}
    return {
        "metrics": [eval_file(plan, d, e, "metrics") for d in ds for e in table[d]]
        + [selected_file(plan, d) for d in ds]
        + [preregistered_file(plan, d) for d in plan.preregistered_datasets()],
        "predictions": [eval_file(plan, d, e, "predictions") for d in ds for e in table[d]],
        "param_sweep": [eval_file(plan, d, e, "metrics") for d in ds for e in ev[d]
                        if plan.evaluations[e].sweep is not None],
        "sweep": [eval_file(plan, d, e, "metrics") for d in ds for e in ev[d]
                  if plan.evaluations[e].step is not None],
        "figure3": [figure3_ratios(plan)] if plan.figure3.representations else [],
        "queries": query_outputs(plan),
        "indexes": index_outputs(plan),
    }


def figure3_inputs(plan: Plan) -> dict[str, list[str] | str]:
    """Figure 3's index, matrices and feature folders."""
    d = plan.figure3.dataset
    entries = plan.figure3_entries()
    return {
        "index": plan.layout.index(d),
        "matrices": [matrix_dir(plan, d, r, people=p) for _, r, p in entries],
        "features": list(dict.fromkeys(plan.layout.features(d, fs) for _, r, _ in entries
                                       for fs in plan.representations[r]["features"])),
    }


# ---------------------------------------------------------------------------- the default target
def main_matrices(plan: Plan, dataset: str) -> list[str]:
    """The matrix folders of the main representations under ``dataset``'s protocols
    (per-fold ones left out): what a dataset that is not evaluated still gets."""
    out: list[str] = []
    for e in plan.main:
        for r in plan.evaluations[e].reps:
            for p in plan.protocols(dataset):
                m = matrix_dir(plan, dataset, r, people=p)
                if not plan.is_foldwise(r) and m not in out:
                    out.append(m)
    return out


def index_outputs(plan: Plan) -> list[str]:
    """The index of every dataset in use but an empty inbox (nothing arrived yet)."""
    return [plan.layout.index(name) for name, d in plan.datasets.items()
            if d.groups or d.labelled]


def all_outputs(plan: Plan) -> list[str]:
    """Targets of the default rule: the summary, every index and every evaluation; for a
    dataset that is not evaluated, the main representations' matrices (labelled) or
    features (unlabelled)."""
    out = [plan.layout.report("summary.md")]
    indexes = index_outputs(plan)
    for name in plan.datasets:
        if plan.layout.index(name) not in indexes:
            continue  # an empty inbox: nothing arrived yet (logged)
        out.append(plan.layout.index(name))
        out += [eval_file(plan, name, e, "metrics") for e in plan.evaluations_of(name)]
        if plan.evaluated(name):
            continue
        if plan.datasets[name].labelled:
            out += main_matrices(plan, name)
        else:
            out += [plan.layout.features(name, f) for f in plan.main_feature_sets()]
    out += [preregistered_file(plan, d) for d in plan.preregistered_datasets()]
    out += model_outputs(plan)
    out += query_outputs(plan)
    return out
