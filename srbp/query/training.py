"""Training a model from a spec (what ``srbp model`` runs): the spec's matrices checked against
its representations, the classifiers fitted on every labelled sequence, the folder written.

A spec (:mod:`srbp.query.specs`) names, per representation, its feature sets, transforms,
scales, window and DTW matrix folder; with a selection file of ``srbp select`` it maps
candidate evaluations to such specs, and the model is the nested selection's winner
(:func:`winner`). Sequences the DTW stage left out (no valid frame) are not trained on, as in
``srbp evaluate`` (:mod:`srbp.evaluate.inputs`).
"""

from __future__ import annotations

import json
import logging
import time
from collections import Counter
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq

from srbp.dtw.store import read_manifest
from srbp.errors import ConfigError
from srbp.evaluate.inputs import drop_excluded, excluded_sequences, read_matrix
from srbp.evaluate.protocol import make_problem
from srbp.evaluate.selection import SELECTED
from srbp.io.paths import recorded_one
from srbp.query import model as qm

log = logging.getLogger(__name__)


def winner(selected: dict[str, Any], allowed: Collection[str] | None = None
           ) -> tuple[str, str, dict[str, Any]]:
    """``(evaluation, classifier, why)`` of the nested selection's most chosen candidate.

    ``allowed``: the evaluations that can be persisted; the most chosen of those wins (the
    record says when the overall winner could not be, e.g. per-fold block weights).
    """
    block = selected["classifiers"][SELECTED]
    choice = block["choice_per_fold"]
    score = block["inner_score_per_fold"]
    count = Counter(choice.values())
    total: Counter = Counter()
    for f, c in choice.items():
        total[c] += score[f]

    def key(c: str) -> tuple:
        return (-count[c], -total[c], c)

    overall = min(count, key=key)
    ok = [c for c in count if allowed is None or c.rsplit("/", 1)[0] in allowed]
    if not ok:
        raise ConfigError(f"no candidate chosen by the nested selection can be persisted "
                          f"(chosen: {', '.join(sorted(count))})")
    best = min(ok, key=key)
    evaluation, classifier = best.rsplit("/", 1)
    why = {"rule": "chosen in the most outer folds (ties: sum of inner scores, then name)",
           "folds_chosen": count[best], "choice_per_fold": choice}
    if best != overall:
        why["overall_winner_not_persistable"] = overall
    return evaluation, classifier, why


def check_matrix(rep: qm.Representation, path: str, people: Any = "ordered") -> None:
    """The matrix at ``path`` is what ``rep`` gives, under the spec's people protocol."""
    key = read_manifest(path)["key"]
    file_order = not key.get("people")
    if file_order != (people == "ordered"):
        raise ConfigError(
            f"{path}: a matrix with people {'in file order' if file_order else 'unordered'}, "
            f"but the spec's people is {people!r} (a model answers with the DTW of its "
            "matrices: name the <representation>.unordered matrices for people unordered)")
    if key["params_digest"] != rep.digest() or key.get("window") != rep.window:
        raise ConfigError(
            f"{path}: matrix digest {key['params_digest']} (window {key.get('window')}) is not "
            f"what representation {rep.name} gives ({rep.digest()}, window {rep.window}); the "
            "spec does not describe this matrix")


@dataclass(frozen=True)
class Job:
    """What one model trains: its name, the spec's representation entries, the people
    protocol, the classifiers (``None``: the command's), the primary one, and extra keys of
    ``model.json`` (the selection's record)."""

    name: str
    representations: list[dict[str, Any]]
    people: Any
    classifiers: list[str] | None = None
    primary: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def job_of(spec: Any, selected: str | Path | None = None, out: str | Path | None = None) -> Job:
    """The :class:`Job` of a ``--spec`` object; with ``selected`` (a ``selected.json``), that
    of the selection's winner among the spec's candidates (its file recorded relative to the
    results folder of the model folder ``out``: :mod:`srbp.io.paths`)."""
    if not isinstance(spec, dict):
        raise ConfigError("--spec must be a JSON object")
    if not selected:
        reps_spec = spec.get("representations")
        name = spec.get("evaluation")
        if not reps_spec or not name:
            raise ConfigError("--spec needs evaluation and representations")
        return Job(name, reps_spec, spec.get("people", "ordered"))
    cands = spec.get("candidates", {})
    evaluation, classifier, why = winner(json.loads(Path(selected).read_text()), set(cands))
    if evaluation not in cands:
        raise ConfigError(f"{selected}: winner {evaluation} is not among the spec's candidates")
    selected_as_recorded = (str(selected) if out is None
                            else recorded_one(selected, [Path(out) / "model.json"]))
    return Job("selected", cands[evaluation]["representations"],
               cands[evaluation].get("people", spec.get("people", "ordered")),
               [classifier], classifier,
               {"selection": {"evaluation": evaluation, "classifier": classifier, **why,
                              "selected_file": selected_as_recorded}})


def train(index: str | Path, spec: Mapping[str, Any], job: Job, out: str | Path,
          classifiers: Sequence[str], primary: str | None = None,
          C_grid: Sequence[float] | None = None, sigma_grid: Sequence[float] | None = None,
          C: float = 1.0, thresholds: Mapping[str, float] | None = None) -> dict[str, Any]:
    """Train ``job`` on the sequences of ``index`` and write the model folder ``out``.

    ``classifiers`` and ``primary`` apply unless the job names its own; C from ``C_grid`` by
    inner CV (else the fixed ``C``), the RBF width multiplier from ``sigma_grid``
    (:func:`srbp.query.model.fit`); ``thresholds``: ``max_nn_percentile`` and
    ``min_probability`` of an ``unknown`` answer (default: :mod:`srbp.query.unknown`'s).
    Returns the summary ``srbp model`` prints.
    """
    t0 = time.perf_counter()
    classifiers = list(job.classifiers or classifiers)
    primary = job.primary or primary
    reps = [qm.Representation.from_dict(r) for r in job.representations]
    for rep, r in zip(reps, job.representations, strict=True):
        check_matrix(rep, r["matrix"], job.people)
    matrices = [r["matrix"] for r in job.representations]
    table = pq.read_table(index).to_pandas()
    table = drop_excluded(table, excluded_sequences(matrices), job.name)
    problem = make_problem(table, [read_matrix(m) for m in matrices])
    fitted = qm.fit(problem, classifiers, C_grid=C_grid, sigma_grid=sigma_grid, C=C)
    model = qm.build(problem, fitted, reps, spec.get("dataset", problem.dataset), job.name,
                     people=job.people, primary=primary, extra=job.extra,
                     **dict(thresholds or {}))
    qm.save(model, out)
    summary = {"out": str(out), "evaluation": job.name, "classifiers": classifiers,
               "primary": model.meta["primary"], "n_train": len(model.training_ids),
               "C": {n: f.params.get("C") for n, f in fitted.items()},
               "sigma_scale": {n: f.params["sigma_scale"] for n, f in fitted.items()
                               if "sigma_scale" in f.params},
               "unknown": {k: model.meta["unknown"][k]
                           for k in ("max_nn_percentile", "min_probability")},
               "seconds": round(time.perf_counter() - t0, 3)}
    if "selection" in job.extra:
        summary["selection"] = {k: job.extra["selection"][k] for k in ("evaluation", "classifier")}
    log.info("model %s: %d training sequences, %s", job.name, len(model.training_ids),
             ", ".join(f"{n} C={f.params.get('C')}" for n, f in fitted.items()))
    return summary
