"""``srbp query``: which library sequences is a new capture most like, and what is it?

Example::

    srbp query new/001 new/002/skeleton_pos.txt --library results --dataset sbu \\
        [--model jd+jd_vel] [--k 10] [--out answers.parquet|answers.json] [--plot q.png]

For each capture: read it with the ingest's reader of the library dataset's kind and its
settings as the library's index records them (SBU, BVH or a joint table, with the dataset's
units, frame rate, map and resampling; ``--capture-spec`` reads them as another dataset entry;
one file per person joined by ``+``: ``a.bvh+b.bvh``; see :mod:`srbp.query.captures`). A
rejected capture gets the ingest's one-line error, and the others are still answered (exit
status 2 then). Then compute the features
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
    "capture": "the capture as named on the command line (with --frames: its sequence id)",
    "checksum": "SHA-256 of the capture's source file",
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
    p.add_argument("captures", nargs="*", help="capture files (or an SBU sequence folder) in "
                   "the library dataset's format; one file per person joined by '+' "
                   "(a.bvh+b.bvh)")
    p.add_argument("--capture-spec", nargs="+", default=None, metavar="SPEC",
                   help="read the captures as this dataset entry (JSON, YAML or KEY=VALUE, "
                        "with its kind, e.g. '{kind: bvh, topology: cmu31_mb, map_to: "
                        "kinect15, units: cmu, fps_out: 15}') instead of with the library "
                        "dataset's recorded settings")
    p.add_argument("--frames", nargs="+", type=Path, default=[],
                   help="ingested frames files (srbp ingest): every sequence is a capture")
    p.add_argument("--previous", type=Path, default=None,
                   help="an earlier --out Parquet file: captures answered there with the same "
                        "checksum, model and library are copied, not recomputed")
    p.add_argument("--keep-copy", type=Path, default=None,
                   help="also write the Parquet answers here (the next run's --previous)")
    p.add_argument("--library", required=True, type=Path,
                   help="the results folder of the study (holding features/, index/, models/)")
    p.add_argument("--dataset", required=True, help="library dataset name (e.g. sbu)")
    p.add_argument("--model", default=None,
                   help="model (evaluation) name; default: selected, else the first")
    p.add_argument("--k", type=int, default=10, help="neighbours to list (10)")
    p.add_argument("--out", type=Path, default=None, help="write the answers (.json/.parquet)")
    p.add_argument("--plot", type=Path, default=None, help="PNG: poses and DTW alignment")
    p.add_argument("--threads", type=int, default=1, help="numba threads of the DTW (1)")


def answers_frame(answers: list, model: str, classes: list[str]):  # -> pandas.DataFrame
    """One row per capture and neighbour rank (see :data:`ROW_DOCS`) + decision columns."""
    import pandas as pd

    rows = []
    for a in answers:
        prim = a.predictions[a.primary]
        for nb in a.neighbours:
            row = {"capture": a.source, "checksum": a.checksum, "n_frames": a.n_frames,
                   **{k: nb[k] for k in ("rank", "sequence_id", "label", "group", "distance",
                                         "representation", "person_order")},
                   "model": model, "classifier": a.primary, "predicted_label": prim["label"]}
            row.update({f"decision_{c}": prim["decision"][c] for c in classes})
            rows.append(row)
    cols = [*ROW_DOCS, *(f"decision_{c}" for c in classes)]
    df = pd.DataFrame(rows, columns=cols)
    return df.astype({"rank": "int32", "n_frames": "int32", "distance": "float64"})


def answers_table(df, meta: dict[str, Any], classes: list[str]):  # -> pyarrow.Table
    """The Arrow table of :func:`answers_frame`'s rows, documented, with ``meta``."""
    import pyarrow as pa

    from srbp.io.parquet import with_metadata

    docs = dict(ROW_DOCS)
    docs.update({f"decision_{c}": f"primary classifier's one-vs-all decision value of {c}"
                 for c in classes})
    table = pa.Table.from_pandas(df, preserve_index=False)
    return with_metadata(table, {"kind": "query_answers", "classes": classes, **meta}, docs)


def library_digest(engine: Any) -> str:
    """Digest of what an answer depends on besides the capture: model, library ids, k."""
    import hashlib

    blob = json.dumps([engine.model.meta["model_digest"], engine.reps[0].ids, engine.k])
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def reusable(previous: Path | None, digest: str):  # -> pandas.DataFrame | None
    """The rows of an earlier answers file made with the same model, library and k."""
    if previous is None or not previous.exists():
        return None
    import pandas as pd

    from srbp.io.parquet import read_metadata

    try:
        meta = read_metadata(previous)
    except Exception:  # an unreadable earlier file is only a lost shortcut
        log.warning("%s: unreadable; every capture is answered anew", previous)
        return None
    if meta.get("library_digest") != digest:
        log.info("%s: other model, library or k; every capture is answered anew", previous)
        return None
    return pd.read_parquet(previous)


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


def _frames_captures(files: list[Path]) -> list[tuple[str, Any]]:
    """``(sequence id, capture with its checksum)`` of every sequence of ingested frames."""
    from srbp.frames import read_captures
    from srbp.io.parquet import read_metadata

    out = []
    for f in files:
        sums = {s["sequence_id"]: s.get("checksum", "")
                for s in read_metadata(f).get("sequences", [])}
        for cap in read_captures(f):
            cap.checksum = sums.get(cap.sequence_id, "")
            out.append((cap.sequence_id, cap))
    return out


def run(args: argparse.Namespace) -> int:
    """Answer every capture; exit 2 if any was rejected (the others are still answered)."""
    import time

    if args.k < 1:
        raise ConfigError(f"--k must be >= 1, got {args.k}")
    if not args.captures and not args.frames:
        raise ConfigError("name captures (files or folders) or --frames files")
    if args.out is not None and args.out.suffix not in (".json", ".parquet"):
        raise ConfigError(f"--out {args.out}: give a .json or .parquet file")
    if (args.previous is not None or args.keep_copy is not None) and (
            args.out is None or args.out.suffix != ".parquet"):
        raise ConfigError("--previous and --keep-copy need a Parquet --out")
    import numba

    numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))
    from srbp.query.engine import Engine

    capture_spec = None
    if args.capture_spec is not None:
        from srbp.cliutil import parse_spec

        capture_spec = parse_spec(args.capture_spec, "--capture-spec")
    engine = Engine(args.library, args.dataset, args.model, k=args.k,
                    capture_spec=capture_spec)
    digest = library_digest(engine)
    old = reusable(args.previous, digest)
    done = set() if old is None else set(zip(old["capture"], old["checksum"], strict=True))
    answers, failed, reused = [], 0, []
    todo: list[tuple[str, Any]] = [(str(p), None) for p in args.captures]
    todo += _frames_captures(args.frames)
    for name, cap in todo:
        if cap is not None and (name, cap.checksum) in done:
            reused.append(name)
            continue
        try:
            a = (engine.answer(name) if cap is None
                 else engine.answer_capture(cap, name, time.perf_counter()))
        except SrbpError as exc:
            print(f"srbp query: error: {exc}", file=sys.stderr)
            failed += 1
            continue
        answers.append(a)
        print_answer(a)
    classes = engine.model.classes
    if args.out is not None and args.out.suffix == ".json" and answers:
        from srbp.io.atomic import write_json_atomic

        write_json_atomic([a.as_dict() for a in answers], args.out)
    elif args.out is not None:
        import pandas as pd

        from srbp.io.parquet import write_atomic

        df = answers_frame(answers, engine.evaluation, classes)
        if reused:
            df = pd.concat([old[old["capture"].isin(reused)], df], ignore_index=True)
            df = df.sort_values(["capture", "rank"], kind="stable").reset_index(drop=True)
        meta = {"rows": "one per capture and neighbour rank (1 = nearest); the capture's "
                        "predicted label and decision values repeated on each of its rows",
                "model": engine.evaluation, "dataset": args.dataset,
                "model_digest": engine.model.meta["model_digest"],
                "library_digest": digest, "k": args.k,
                "captures": len(answers) + len(reused), "new": len(answers),
                "reused": len(reused), "rejected": failed}
        table = answers_table(df, meta, classes)
        write_atomic(table, args.out)
        if args.keep_copy is not None:
            args.keep_copy.parent.mkdir(parents=True, exist_ok=True)
            write_atomic(table, args.keep_copy)
    if args.plot is not None:
        from srbp.query.plot import plot_answer

        for k, a in enumerate(answers):
            plot_answer(engine, a, plot_path(args.plot, k, len(answers)))
    log.info("query: %d answered, %d reused, %d rejected; model %s; library loaded in %.2f s",
             len(answers), len(reused), failed, engine.evaluation, engine.load_seconds)
    summary = {"answered": len(answers), "reused": len(reused), "rejected": failed,
               "model": engine.evaluation, "out": str(args.out) if args.out else None}
    print(json.dumps(summary))
    return 2 if failed else 0
