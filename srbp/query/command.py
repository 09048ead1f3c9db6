"""``srbp query``: which library sequences is a new capture most like, and what is it?

Example::

    srbp query new/001 new/002/skeleton_pos.txt --library results --dataset sbu \\
        [--model jd+jd_vel] [--k 10] [--out answers.parquet|answers.json] [--plot q.png]

For each capture: read it with the ingest's reader (a rejected capture gets the ingest's
one-line error, and the others are still answered; exit status 2 then), compute the features
of the model's representations with the library dataset's settings, exact DTW to every library
sequence (minimised over person orderings when the library's dataset has ``people:
unordered``), and print the ``k`` nearest sequences (id, label, group, distance, which person
ordering matched) and the model's predicted class with its decision values (the model:
``results/models/<dataset>/<model>/``, default ``selected`` when present, else the first;
see :mod:`srbp.query.model`). ``--out`` writes the same (``.json``: a list of answers;
``.parquet``: one row per capture and neighbour rank, documented columns); ``--plot`` draws the
query's representative pose beside its nearest neighbours' and the DTW alignment with the
nearest (one file per capture: ``q.png``, or ``q-2.png``, ... with several captures).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Any

from srbp.errors import ConfigError, SrbpError

log = logging.getLogger(__name__)

ROW_DOCS: dict[str, str] = {
    "capture": "the capture as named on the command line",
    "n_frames": "frames of the capture",
    "rank": "neighbour rank, 1 = nearest",
    "sequence_id": "library sequence",
    "label": "its class",
    "group": "its capture group",
    "distance": "DTW distance of the capture to it (units of the representation's features)",
    "representation": "the representation the neighbours are ranked by",
    "person_order": "person ordering of the capture that gave the distance ('as recorded', "
                    "or query person = library person)",
    "model": "the model (evaluation) that classified the capture",
    "classifier": "the model's primary classifier",
    "predicted_label": "its predicted class of the capture",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``query`` subcommand."""
    p = subparsers.add_parser("query", help="nearest library sequences and predicted class "
                              "of new captures", description=__doc__.split("\n\n")[0])
    p.add_argument("captures", nargs="+", help="capture files or folders (SBU skeleton_pos.txt "
                   "or its sequence folder)")
    p.add_argument("--library", required=True, type=Path,
                   help="the results folder of the study (holding features/, index/, models/)")
    p.add_argument("--dataset", required=True, help="library dataset name (e.g. sbu)")
    p.add_argument("--model", default=None,
                   help="model (evaluation) name; default: selected, else the first")
    p.add_argument("--k", type=int, default=10, help="neighbours to list (10)")
    p.add_argument("--out", type=Path, default=None, help="write the answers (.json/.parquet)")
    p.add_argument("--plot", type=Path, default=None, help="PNG: poses and DTW alignment")
    p.add_argument("--threads", type=int, default=1, help="numba threads of the DTW (1)")


def answers_table(answers: list, model: str, classes: list[str]):  # -> pyarrow.Table
    """One row per capture and neighbour rank (see :data:`ROW_DOCS`) + decision columns."""
    import pyarrow as pa

    from srbp.io.parquet import with_metadata

    rows: dict[str, list] = {k: [] for k in ROW_DOCS}
    dec: dict[str, list] = {c: [] for c in classes}
    for a in answers:
        prim = a.predictions[a.primary]
        for nb in a.neighbours:
            for k in ("rank", "sequence_id", "label", "group", "distance", "representation",
                      "person_order"):
                rows[k].append(nb[k])
            rows["capture"].append(a.source)
            rows["n_frames"].append(a.n_frames)
            rows["model"].append(model)
            rows["classifier"].append(a.primary)
            rows["predicted_label"].append(prim["label"])
            for c in classes:
                dec[c].append(prim["decision"][c])
    types = {"rank": pa.int32(), "n_frames": pa.int32(), "distance": pa.float64()}
    arrays = {k: pa.array(v, type=types.get(k, pa.string())) for k, v in rows.items()}
    arrays.update({f"decision_{c}": pa.array(v, type=pa.float64()) for c, v in dec.items()})
    docs = dict(ROW_DOCS)
    docs.update({f"decision_{c}": f"primary classifier's one-vs-all decision value of {c}"
                 for c in classes})
    return with_metadata(pa.table(arrays), {"kind": "query_answers", "model": model,
                                            "classes": classes}, docs)


def write_answers(path: Path, answers: list, model: str, classes: list[str]) -> None:
    """``--out``: JSON (a list of answers) or Parquet (:func:`answers_table`), atomically."""
    if path.suffix == ".json":
        from srbp.io.atomic import write_json_atomic

        write_json_atomic([a.as_dict() for a in answers], path)
    elif path.suffix == ".parquet":
        from srbp.io.parquet import write_atomic

        write_atomic(answers_table(answers, model, classes), path)
    else:
        raise ConfigError(f"--out {path}: give a .json or .parquet file")


def print_answer(a: Any, out: Any = None) -> None:
    """The human-readable answer of one capture (on ``out``, default stdout)."""
    out = out or sys.stdout
    prim = a.predictions[a.primary]
    print(f"{a.source} ({a.n_frames} frames): {prim['label']} ({a.primary})", file=out)
    print("  decision: " + ", ".join(f"{c} {v:+.3f}" for c, v in sorted(
        prim["decision"].items(), key=lambda kv: -kv[1])), file=out)
    others = [f"{n}: {p['label']}" for n, p in a.predictions.items() if n != a.primary]
    if others:
        print("  other classifiers: " + ", ".join(others), file=out)
    print(f"  {'rank':>4}  {'distance':>10}  {'label':<18} {'group':<8} {'person order':<12} "
          "sequence", file=out)
    for nb in a.neighbours:
        print(f"  {nb['rank']:>4}  {nb['distance']:>10.4f}  {nb['label'] or '':<18} "
              f"{nb['group'] or '':<8} {nb['person_order']:<12} {nb['sequence_id']}", file=out)


def plot_path(base: Path, k: int, n: int) -> Path:
    """``base`` for one capture; ``base``, ``base-2``, ... for several."""
    return base if n == 1 or k == 0 else base.with_name(f"{base.stem}-{k + 1}{base.suffix}")


def run(args: argparse.Namespace) -> int:
    """Answer every capture; exit 2 if any was rejected (the others are still answered)."""
    if args.k < 1:
        raise ConfigError(f"--k must be >= 1, got {args.k}")
    if args.out is not None and args.out.suffix not in (".json", ".parquet"):
        raise ConfigError(f"--out {args.out}: give a .json or .parquet file")
    import numba

    numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))
    from srbp.query.engine import Engine

    engine = Engine(args.library, args.dataset, args.model, k=args.k)
    answers, failed = [], 0
    for path in args.captures:
        try:
            a = engine.answer(path)
        except SrbpError as exc:
            print(f"srbp query: error: {exc}", file=sys.stderr)
            failed += 1
            continue
        answers.append(a)
        print_answer(a)
    if args.out is not None and answers:
        write_answers(args.out, answers, engine.evaluation, engine.model.classes)
    if args.plot is not None:
        from srbp.query.plot import plot_answer

        for k, a in enumerate(answers):
            plot_answer(engine, a, plot_path(args.plot, k, len(answers)))
    log.info("query: %d answered, %d rejected; model %s; library loaded in %.2f s",
             len(answers), failed, engine.evaluation, engine.load_seconds)
    summary = {"answered": len(answers), "rejected": failed, "model": engine.evaluation,
               "out": str(args.out) if args.out else None}
    print(json.dumps(summary))
    return 2 if failed else 0
