"""``srbp model``: train one evaluation's classifiers on every labelled sequence and persist them.

Example (what the workflow's ``models`` rule runs)::

    srbp model --index results/index/sbu.parquet --spec @spec.json \\
        --out results/models/sbu/jd --C-grid 0.01 0.1 1 10 100 --sigma-grid 0.5 1 2

``--spec`` (JSON, or ``@FILE``): ``{"dataset", "evaluation", "people": "ordered" |
"unordered", "representations": [{"name", "matrix": DTW matrix folder, "features": [{"name",
"spec": feature-set config}], "transforms", "scales", "window"}]}``; the matrix's stored
digest must be the one these feature sets, transforms and scales give (else the spec does not
describe the matrix and the command refuses).

``--selected selected.json`` (output of ``srbp select``): the spec then maps evaluation names
to such specs (``{"dataset", "people", "candidates": {name: {"people", "representations":
[...]}}}``; a candidate's ``people``, when given, is the model's)
and the model is the nested selection's winner: the candidate (evaluation / classifier) chosen
in the most outer folds (ties: the higher sum of its inner-CV scores in those folds, then name
order), retrained on every labelled sequence, its classifier the model's primary one.

C and the RBF width multiplier are chosen by the same leave-one-fold-out inner CV over the
folds as ``srbp evaluate`` (:func:`srbp.query.model.fit`). Sequences without a fold are not
trained on (the inner CV cannot place them).
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from collections import Counter
from collections.abc import Collection
from pathlib import Path
from typing import Any

from srbp.errors import ConfigError

log = logging.getLogger(__name__)


def _json_arg(text: str) -> Any:
    if text.startswith("@"):
        try:
            text = Path(text[1:]).read_text()
        except OSError as exc:
            raise argparse.ArgumentTypeError(f"{text[1:]}: {exc.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not JSON ({exc})") from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``model`` subcommand."""
    from srbp.evaluate.classifiers import CLASSIFIERS

    p = subparsers.add_parser("model", help="train and persist one evaluation's classifiers",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--index", required=True, help="dataset index Parquet file")
    p.add_argument("--spec", required=True, type=_json_arg, metavar="JSON",
                   help="what to train on (JSON or @FILE; see srbp.query.model_command)")
    p.add_argument("--selected", default=None,
                   help="selected.json of srbp select: train the nested selection's winner")
    p.add_argument("--out", required=True, type=Path, help="model folder to write")
    p.add_argument("--classifiers", nargs="+", default=["svm_linear", "svm_rbf_dtw", "nn1"],
                   choices=CLASSIFIERS)
    p.add_argument("--primary", default=None,
                   help="classifier whose prediction srbp query reports (default: the first)")
    p.add_argument("--C-grid", dest="C_grid", type=float, nargs="+", default=None,
                   help="candidate C values (inner CV); default: the fixed --C")
    p.add_argument("--C", type=float, default=1.0, help="fixed C without --C-grid")
    p.add_argument("--C-select", dest="C_select", choices=("fixed", "inner_cv"), default=None,
                   help="fixed (--C) or inner_cv (over --C-grid); default: inner_cv when "
                        "--C-grid is given (the options of srbp evaluate)")
    p.add_argument("--sigma-grid", dest="sigma_grid", type=float, nargs="+", default=None,
                   help="svm_rbf_dtw width multipliers (inner CV), default 1")


def winner(selected: dict[str, Any], allowed: Collection[str] | None = None
           ) -> tuple[str, str, dict[str, Any]]:
    """``(evaluation, classifier, why)`` of the nested selection's most chosen candidate.

    ``allowed``: the evaluations that can be persisted; the most chosen of those wins (the
    record says when the overall winner could not be, e.g. per-fold block weights).
    """
    from srbp.evaluate.selection import SELECTED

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


def _check_matrix(rep: Any, path: str, people: Any = "ordered") -> None:
    """The matrix at ``path`` is what ``rep`` gives, under the spec's people protocol."""
    from srbp.dtw.store import read_manifest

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


def run(args: argparse.Namespace) -> int:
    """Train, write the model folder, print a JSON summary line."""
    import numpy as np
    import pyarrow.parquet as pq

    from srbp.evaluate.command import drop_excluded, excluded_sequences, read_matrix
    from srbp.evaluate.protocol import make_problem
    from srbp.query import model as qm

    t0 = time.perf_counter()
    C_select = args.C_select or ("inner_cv" if args.C_grid else "fixed")
    if C_select == "inner_cv" and not args.C_grid:
        raise ConfigError("--C-select inner_cv needs --C-grid")
    spec = args.spec
    if not isinstance(spec, dict):
        raise ConfigError("--spec must be a JSON object")
    classifiers = list(args.classifiers)
    primary = args.primary
    extra: dict[str, Any] = {}
    if args.selected:
        selected = json.loads(Path(args.selected).read_text())
        cands = spec.get("candidates", {})
        evaluation, classifier, why = winner(selected, set(cands))
        if evaluation not in cands:
            raise ConfigError(f"{args.selected}: winner {evaluation} is not among the spec's "
                              "candidates")
        reps_spec = cands[evaluation]["representations"]
        people = cands[evaluation].get("people", spec.get("people", "ordered"))
        classifiers, primary = [classifier], classifier
        extra = {"selection": {"evaluation": evaluation, "classifier": classifier, **why,
                               "selected_file": str(args.selected)}}
        name = "selected"
    else:
        reps_spec = spec.get("representations")
        people = spec.get("people", "ordered")
        name = spec.get("evaluation")
        if not reps_spec or not name:
            raise ConfigError("--spec needs evaluation and representations")
    reps = [qm.Representation.from_dict(r) for r in reps_spec]
    for rep, r in zip(reps, reps_spec, strict=True):
        _check_matrix(rep, r["matrix"], people)
    index = pq.read_table(args.index).to_pandas()
    # sequences the DTW stage left out (no valid frame) are not trained on, as in srbp evaluate
    index = drop_excluded(index, excluded_sequences([r["matrix"] for r in reps_spec]), name)
    problem = make_problem(index, [read_matrix(r["matrix"]) for r in reps_spec])
    fitted = qm.fit(problem, classifiers, C_grid=args.C_grid if C_select == "inner_cv" else None,
                    sigma_grid=args.sigma_grid, C=args.C)
    model = qm.build(problem, fitted, reps, spec.get("dataset", problem.dataset), name,
                    people=people, primary=primary, extra=extra)
    qm.save(model, args.out)
    summary = {"out": str(args.out), "evaluation": name, "classifiers": classifiers,
               "primary": model.meta["primary"], "n_train": len(model.training_ids),
               "C": {n: f.params.get("C") for n, f in fitted.items()},
               "sigma_scale": {n: f.params["sigma_scale"] for n, f in fitted.items()
                               if "sigma_scale" in f.params},
               "seconds": round(time.perf_counter() - t0, 3)}
    if "selection" in extra:
        summary["selection"] = {k: extra["selection"][k] for k in ("evaluation", "classifier")}
    log.info("model %s: %d training sequences, %s", name, len(model.training_ids),
             ", ".join(f"{n} C={f.params.get('C')}" for n, f in fitted.items()))
    print(json.dumps(summary, default=lambda x: x.item() if isinstance(x, np.generic) else x))
    return 0
