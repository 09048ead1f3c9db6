"""Answering a list of captures (``srbp query``): reuse, printing, the answers files, plots.

:func:`answer_captures` answers every capture with an :class:`~srbp.query.engine.Engine`
(copying the rows of an earlier answers file for a capture it answered with the same model,
library and ``k``), prints each answer, writes them (``.json``: a list of answers;
``.parquet``: one row per capture and neighbour rank, the columns :data:`ROW_DOCS`) and draws
them (:func:`srbp.query.plot.plot_answer`). A rejected capture is reported on one line and
the others are still answered.
"""

from __future__ import annotations

import hashlib
import json
import logging
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import pandas as pd
import pyarrow as pa

from srbp.errors import SrbpError
from srbp.frames import read_captures
from srbp.io.atomic import write_json_atomic
from srbp.io.parquet import read_metadata, with_metadata, write_atomic
from srbp.quarantine import quarantined_of
from srbp.query.engine import Answer, Engine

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
#: columns after the decision columns: whether the model knows (:mod:`srbp.query.unknown`)
KNOWN_DOCS: dict[str, str] = {
    "answer": "the predicted class, or 'unknown' (outside the library, or not confident)",
    "inside_library": "the capture's nearest-neighbour distance is within the model's "
                      "percentile threshold of the library's own, for every representation",
    "nn_distance_percentile": "the largest over the representations of the percentile of "
                              "the capture's nearest-neighbour distance among the library's "
                              "leave-one-fold-out nearest-neighbour distances (0-100)",
    "probability": "the calibrated probability of the predicted class (null: no calibration)",
}


@dataclass
class Outputs:
    """Where :func:`answer_captures` writes: ``out`` (``.json`` or ``.parquet``), a copy of
    the Parquet answers (``keep_copy``), the plots (``plot``: ``q.png``, ``q-2.png``, ...)."""

    out: Path | None = None
    keep_copy: Path | None = None
    plot: Path | None = None


@dataclass
class Answered:
    """What :func:`answer_captures` did: the new answers, the captures whose earlier rows
    were reused, how many captures were rejected."""

    answers: list[Answer]
    reused: list[str]
    rejected: int
    #: capture groups left out (quarantined at ingest, or refused names) -> the one-line error
    quarantined: dict[str, str] = field(default_factory=dict)


def answers_frame(answers: list[Answer], model: str, classes: list[str]) -> pd.DataFrame:
    """One row per capture and neighbour rank (see :data:`ROW_DOCS`) + decision columns."""
    rows = []
    for a in answers:
        prim = a.predictions[a.primary]
        for nb in a.neighbours:
            row = {"capture": a.source, "checksum": a.checksum, "n_frames": a.n_frames,
                   **{k: nb[k] for k in ("rank", "sequence_id", "label", "group", "distance",
                                         "representation", "person_order")},
                   "model": model, "classifier": a.primary, "predicted_label": prim["label"]}
            row.update({f"decision_{c}": prim["decision"][c] for c in classes})
            row.update(_known_columns(a, classes))
            rows.append(row)
    cols = [*ROW_DOCS, *(f"decision_{c}" for c in classes), *KNOWN_DOCS,
            *(f"probability_{c}" for c in classes)]
    df = pd.DataFrame(rows, columns=cols)
    return df.astype({"rank": "int32", "n_frames": "int32", "distance": "float64",
                      "inside_library": "bool", "nn_distance_percentile": "float64",
                      "probability": "float64",
                      **{f"probability_{c}": "float64" for c in classes}})


def _known_columns(a: Answer, classes: list[str]) -> dict[str, Any]:
    """The :data:`KNOWN_DOCS` and ``probability_<class>`` columns of answer ``a``."""
    probs = a.predictions[a.primary].get("probabilities") or {}
    pct = list(a.known["nn_distance_percentile"].values())
    return {"answer": a.known["answer"], "inside_library": a.known["inside_library"],
            "nn_distance_percentile": max(pct) if pct else float("nan"),
            "probability": a.known["probability"],
            **{f"probability_{c}": probs.get(c) for c in classes}}


def answers_table(df: pd.DataFrame, meta: dict[str, Any], classes: list[str]) -> pa.Table:
    """The Arrow table of :func:`answers_frame`'s rows, documented, with ``meta``."""
    docs = dict(ROW_DOCS)
    docs.update({f"decision_{c}": f"primary classifier's one-vs-all decision value of {c}"
                 for c in classes})
    docs.update(KNOWN_DOCS)
    docs.update({f"probability_{c}": f"primary classifier's calibrated probability of {c}"
                 for c in classes})
    table = pa.Table.from_pandas(df, preserve_index=False)
    return with_metadata(table, {"kind": "query_answers", "classes": classes, **meta}, docs)


def library_digest(engine: Engine) -> str:
    """Digest of what an answer depends on besides the capture: model, library ids, k (and
    the mean skeleton captures are retargeted to)."""
    key = [engine.model.meta["model_digest"], engine.reps[0].ids, engine.k]
    if engine.bones is not None:  # retargeted captures: other answers
        key.append(engine.bones.tolist())
    blob = json.dumps(key)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def reusable(previous: Path | None, digest: str) -> pd.DataFrame | None:
    """The rows of an earlier answers file made with the same model, library and k."""
    if previous is None or not previous.exists():
        return None
    try:
        meta = read_metadata(previous)
    except Exception:  # an unreadable earlier file is only a lost shortcut
        log.warning("%s: unreadable; every capture is answered anew", previous)
        return None
    if meta.get("library_digest") != digest:
        log.info("%s: other model, library or k; every capture is answered anew", previous)
        return None
    return pd.read_parquet(previous)


def print_answer(a: Answer, out: TextIO | None = None) -> None:
    """The human-readable answer of one capture (on ``out``, default stdout)."""
    out = out or sys.stdout
    prim = a.predictions[a.primary]
    print(f"{a.source} ({a.n_frames} frames): {prim['label']} ({a.primary})", file=out)
    print("  decision: " + ", ".join(f"{c} {v:+.3f}" for c, v in sorted(
        prim["decision"].items(), key=lambda kv: -kv[1])), file=out)
    if prim.get("probabilities"):
        print("  probability: " + ", ".join(f"{c} {v:.3f}" for c, v in sorted(
            prim["probabilities"].items(), key=lambda kv: -kv[1])), file=out)
    others = [f"{n}: {p['label']}" for n, p in a.predictions.items() if n != a.primary]
    if others:
        print("  other classifiers: " + ", ".join(others), file=out)
    print(f"  answer: {known_line(a.known)}", file=out)
    print(f"  {'rank':>4}  {'distance':>10}  {'label':<18} {'group':<8} {'person order':<12} "
          "sequence", file=out)
    for nb in a.neighbours:
        print(f"  {nb['rank']:>4}  {nb['distance']:>10.4f}  {nb['label'] or '':<18} "
              f"{nb['group'] or '':<8} {nb['person_order']:<12} {nb['sequence_id']}", file=out)


def known_line(known: dict[str, Any]) -> str:
    """The answer and why (one line): ``pushing (inside the library: nearest-neighbour
    distance at percentile 12.1 jd, ...)`` or ``unknown: outside the library (...); ...``."""
    pct = ", ".join(f"{v:.1f} {r}" for r, v in known["nn_distance_percentile"].items())
    if known["why"]:
        return (f"{known['answer']}: {'; '.join(known['why'])}; nearest-neighbour distance "
                f"at percentile {pct}")
    return (f"{known['answer']} (inside the library: nearest-neighbour distance at "
            f"percentile {pct})")


def plot_path(base: Path, k: int, n: int) -> Path:
    """``base`` for one capture; ``base``, ``base-2``, ... for several."""
    return base if n == 1 or k == 0 else base.with_name(f"{base.stem}-{k + 1}{base.suffix}")


def frames_captures(files: list[Path]) -> list[tuple[str, Any]]:
    """``(sequence id, capture with its checksum)`` of every sequence of ingested frames."""
    out = []
    for f in files:
        sums = {s["sequence_id"]: s.get("checksum", "")
                for s in read_metadata(f).get("sequences", [])}
        for cap in read_captures(f):
            cap.checksum = sums.get(cap.sequence_id, "")
            out.append((cap.sequence_id, cap))
    return out


def _answer_all(engine: Engine, todo: list[tuple[str, Any]], done: set[tuple[str, str]]
                ) -> Answered:
    """Answer each ``(name, capture or None)`` (``None``: read the file ``name``), printing
    each answer; a capture in ``done`` (name, checksum) is reused, a rejected one reported."""
    answers, reused, failed = [], [], 0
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
    return Answered(answers, reused, failed)


def _write_parquet(engine: Engine, done: Answered, old: pd.DataFrame | None, digest: str,
                   outs: Outputs) -> None:
    """The Parquet answers (new rows, and the reused rows of ``old``) to ``outs.out`` and
    ``outs.keep_copy``."""
    classes = engine.model.classes
    df = answers_frame(done.answers, engine.evaluation, classes)
    if done.reused:
        df = pd.concat([old[old["capture"].isin(done.reused)], df], ignore_index=True)
        df = df.sort_values(["capture", "rank"], kind="stable").reset_index(drop=True)
    meta = {"rows": "one per capture and neighbour rank (1 = nearest); the capture's "
                    "predicted label and decision values repeated on each of its rows",
            "model": engine.evaluation, "dataset": engine.dataset,
            "model_digest": engine.model.meta["model_digest"],
            "library_digest": digest, "k": engine.k,
            "unknown": {k: engine.model.meta["unknown"][k]
                        for k in ("max_nn_percentile", "min_probability")},
            "retargeted": engine.bones is not None,
            "captures": len(done.answers) + len(done.reused), "new": len(done.answers),
            "reused": len(done.reused), "rejected": done.rejected,
            "quarantined": dict(sorted(done.quarantined.items()))}
    table = answers_table(df, meta, classes)
    write_atomic(table, outs.out)
    if outs.keep_copy is not None:
        outs.keep_copy.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(table, outs.keep_copy)


def quarantined_groups(frames: list[Path], refused: dict[str, str] | None = None
                       ) -> dict[str, str]:
    """Group -> one-line error of the capture groups left out: ``refused`` (names the study
    refused) and each of ``frames`` that is a quarantine record (:func:`quarantined_of`)."""
    out = dict(refused or {})
    for f in frames:
        why = quarantined_of(f)
        if why is not None:
            out[read_metadata(f).get("group", str(f))] = why
    for group, why in sorted(out.items()):
        log.warning("group %s quarantined (its captures are not answered): %s", group, why)
    return out


def answer_captures(engine: Engine, captures: list[str], frames: list[Path], outs: Outputs,
                    previous: Path | None = None, refused: dict[str, str] | None = None
                    ) -> Answered:
    """Answer the capture files ``captures`` and every sequence of the frames files
    ``frames`` (see the module docstring), write and draw the answers as ``outs`` says; the
    groups quarantined (``refused``, and the quarantine records among ``frames``) are listed
    in the Parquet answers' metadata (``quarantined``)."""
    digest = library_digest(engine)
    old = reusable(previous, digest)
    seen = set() if old is None else set(zip(old["capture"], old["checksum"], strict=True))
    todo: list[tuple[str, Any]] = [(str(p), None) for p in captures]
    done = _answer_all(engine, todo + frames_captures(frames), seen)
    done.quarantined = quarantined_groups(frames, refused)
    if outs.out is not None and outs.out.suffix == ".json" and done.answers:
        write_json_atomic([a.as_dict() for a in done.answers], outs.out)
    elif outs.out is not None:
        _write_parquet(engine, done, old, digest, outs)
    if outs.plot is not None:
        from srbp.query.plot import plot_answer  # matplotlib

        for k, a in enumerate(done.answers):
            plot_answer(engine, a, plot_path(outs.plot, k, len(done.answers)))
    log.info("query: %d answered, %d reused, %d rejected; model %s; library loaded in %.2f s",
             len(done.answers), len(done.reused), done.rejected, engine.evaluation,
             engine.load_seconds)
    return done
