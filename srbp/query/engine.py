"""Answering new captures against a library: features, DTW to the library, the model.

:class:`Engine` loads once what every answer needs (the persisted model, checked; the library's
feature sequences of each representation, checked against the model's digests; the index) and
then answers captures one by one (:meth:`Engine.answer`): read (the reader of the library
dataset's kind, with its recorded settings or ``capture_spec``: :mod:`srbp.query.captures`),
features (the library's feature code, topology and settings), the DTW of :mod:`srbp.dtw`
(minimised over person orderings when the model's ``people`` protocol is ``unordered``), the
k nearest sequences by the first representation's distance, and every classifier's decision
values from the distances to the training sequences (:meth:`srbp.query.model.Model.decide`).

Two codes, one distance:

* **Distances**: every distance reported or given to the model (to every training sequence
  and to the k neighbours) comes from the matrix code (:func:`srbp.dtw.matrix.cross_distances`
  against the training sequences in library order, prepared once per library:
  :func:`srbp.dtw.matrix.prepare_references`, centred on the library's frame mean, as the
  library's matrix was), so the model sees the distances it was trained on: for a capture that
  is a library sequence they are the library matrix's row, bit for bit for most entries (on
  SBU's 282 sequences, JD and SRBP paper: 99.8 %) and within 2 ulp for the others (measured:
  1 ulp; BLAS rounds a dot product according to the shape of the product it is part of, and
  the matrix's blocks hold other sequences beside the capture's).
* **Ranking**: when the library is the model's training set, the k nearest are the k
  smallest of those distances (ties: smaller library index first). When the library holds
  more sequences (a large library, a model trained on part of it), they come from
  :func:`srbp.query.search.topk`, the exact top k with LB_Kim / LB_Keogh bounds and early
  abandoning (the fast path that ``benchmarks/bench_search.py`` measures), started from the
  k-th training distance as a bound: its local costs come from the frames' differences, so
  its ranking is the brute-force ranking of those costs exactly, and its person ordering the
  first that reaches the minimum. The two codes' local costs agree to ~1e-10 relative, so the
  ranking and the reported distances can disagree only between sequences whose distances tie
  to that precision.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq

from srbp.dtw.blocks import join_sequences, load_blocks
from srbp.dtw.matrix import References, cross_distances, prepare_references
from srbp.dtw.people import PeopleSpec, inverse_indices, representation_permutations, roles_label
from srbp.dtw.store import feature_metadata
from srbp.dtw.transforms import apply_transforms
from srbp.errors import ConfigError
from srbp.features.extract import _group_topology
from srbp.io.atomic import being_replaced
from srbp.io.parquet import read_metadata
from srbp.layout import Layout
from srbp.query import library_cache
from srbp.query import model as qm
from srbp.query.captures import (
    at_library_rate,
    capture_dataset,
    capture_topology,
    featurise,
    library_dataset,
    library_rates,
    read_capture,
)
from srbp.query.retarget import library_bone_lengths, retarget
from srbp.query.search import Library, topk
from srbp.query.unknown import assess
from srbp.topology import builtin_names
from srbp.topology import load as load_topology

log = logging.getLogger(__name__)


@dataclass
class LibraryRep:
    """One representation's library: ids (sorted), packed sequences (float64), feature-set
    columns, the person orderings and the library's frame mean (d,), the centre of its
    matrix's products."""

    rep: qm.Representation
    ids: list[str]
    library: Library
    columns: list[list[str]]
    perms: np.ndarray  # (P, d) column permutations of the query
    roles: list[tuple[str, ...]]
    persons: tuple[str, ...]
    center: np.ndarray = field(init=False, repr=False)
    #: the training sequences prepared for the matrix code (:meth:`prepare`)
    training: References | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self.center = self.library.frames.mean(axis=0)

    def prepare(self, train_pos: np.ndarray) -> None:
        """Centre and arrange the training sequences ``train_pos`` (library indices, in
        library order) once for :func:`srbp.dtw.matrix.cross_distances`."""
        seqs = [self.library.sequence(int(i)) for i in train_pos]
        self.training = prepare_references(seqs, self.center,
                                           self.perms if len(self.perms) > 1 else None)


@dataclass
class Answer:
    """The answer for one capture. ``distances[r]`` / ``orderings[r]`` (n,): per library
    sequence, the DTW distance of representation ``r`` and the index of the query's column
    permutation that gave it, computed for the training sequences and the neighbours (NaN /
    -1 elsewhere: every sequence when the library is the training set)."""

    source: str
    n_frames: int
    neighbours: list[dict[str, Any]]
    predictions: dict[str, dict[str, Any]]
    primary: str
    seconds: float
    distances: list[np.ndarray] = field(default_factory=list, repr=False)
    orderings: list[np.ndarray] = field(default_factory=list, repr=False)
    features: Any = field(default=None, repr=False)
    query_seqs: list[np.ndarray] = field(default_factory=list, repr=False)
    checksum: str = ""
    #: whether the model knows (:func:`srbp.query.unknown.assess`): ``answer``,
    #: ``inside_library``, ``nn_distance`` / ``nn_distance_percentile`` (representation ->
    #: value), ``probability`` (of the predicted class, None without a calibration), ``why``
    known: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"capture": self.source, "checksum": self.checksum, "n_frames": self.n_frames,
                "primary": self.primary,
                "prediction": self.predictions[self.primary]["label"],
                "predictions": self.predictions, "neighbours": self.neighbours,
                "seconds": round(self.seconds, 4), **self.known}


def models_available(results: Path, dataset: str) -> list[str]:
    """Model folders of ``dataset`` under ``results/models``."""
    root = Path(Layout(str(results)).models(dataset))
    return sorted(p.name for p in root.glob("*") if (p / qm.MODEL_FILE).exists())


def _feature_files(results: Path, dataset: str, name: str) -> list[Path]:
    folder = Path(Layout(str(results)).features(dataset, name))
    files = sorted(folder.glob("*.parquet"))
    if not files:
        raise ConfigError(f"{folder}: no feature files of "
                          f"the library (run the workflow for dataset {dataset})")
    return files


class Engine:
    """Everything :meth:`answer` needs, loaded once (see the module docstring)."""

    def __init__(self, results: str | Path, dataset: str, evaluation: str | None = None,
                 k: int = 10, capture_spec: Mapping[str, Any] | None = None,
                 retarget: bool = False) -> None:
        """``capture_spec``: a dataset entry (with ``kind``) to read captures with instead of
        the library dataset's recorded settings; ``retarget``: set each capture's bone lengths
        to the library's mean skeleton before its features (:mod:`srbp.query.retarget`)."""
        t0 = time.perf_counter()
        self.results = Path(results)
        self.layout = Layout(str(results))
        self.dataset = dataset
        self.k = int(k)
        have = models_available(self.results, dataset)
        if evaluation is None:
            if not have:
                raise ConfigError(f"{Path(self.layout.models(dataset))}: no model (run the "
                                  "workflow's models rule, or srbp model)")
            evaluation = "selected" if "selected" in have else have[0]
        elif evaluation not in have and not being_replaced(self.layout.model(dataset,
                                                                          evaluation)):
            raise ConfigError(f"{Path(self.layout.model(dataset, evaluation))}: no such "
                              f"model; available: {', '.join(have) or 'none'}")
        self.model = qm.load(Path(self.layout.model(dataset, evaluation)))
        self.evaluation = evaluation
        files = {f.name: _feature_files(self.results, dataset, f.name)
                 for rep in self.model.representations for f in rep.features}
        self.feature_sets = [(f.name, f.spec) for r in self.model.representations
                             for f in r.features]
        self.topology = self._topology(files[self.feature_sets[0][0]][0])
        self.reader = self._reader(capture_spec)
        table = pq.read_table(Path(self.layout.index(dataset)),
                              columns=["sequence_id", "label", "group", "frames_file"])
        cols = table.to_pydict()
        self.index = {sid: {"label": lab, "group": grp, "frames_file": ff}
                      for sid, lab, grp, ff in zip(cols["sequence_id"], cols["label"],
                                                   cols["group"], cols["frames_file"],
                                                   strict=True)}
        #: frame rates of the library's frames (fps; empty: unknown); captures must have one
        self.rates = library_rates(self.results, dataset, [r["group"] for r in
                                                           self.index.values()])
        self.reps: list[LibraryRep] = []
        for rep in self.model.representations:
            ids, library, columns, metas = self._library(rep, files)
            qm.check_library(self.model, metas, where=str(Path(self.layout.feature_sets(dataset))),
                             only=[f.name for f in rep.features])
            perms, roles, persons = self._perms(columns)
            self.reps.append(LibraryRep(rep, ids, library, columns, perms, roles, persons))
        ids0 = self.reps[0].ids
        if any(r.ids != ids0 for r in self.reps):
            raise ConfigError("the library's representations hold different sequences")
        pos = {s: i for i, s in enumerate(ids0)}
        missing = [s for s in self.model.training_ids if s not in pos]
        if missing:
            raise qm.ModelError(f"the library lacks {len(missing)} of the model's training "
                                f"sequences (e.g. {missing[0]}); retrain the model")
        #: library indices of the model's training sequences, in the model's order / sorted
        self.train_pos = np.array([pos[s] for s in self.model.training_ids], dtype=np.int64)
        self.train_lib = np.sort(self.train_pos)
        for r in self.reps:
            r.prepare(self.train_lib)
        #: the library's mean bone lengths (n_bones,) metres, with ``retarget``; else None
        self.bones = (library_bone_lengths(self.results, dataset, self.index,
                                           self.model.training_ids, self.topology)
                      if retarget else None)
        self.load_seconds = time.perf_counter() - t0

    def _library(self, rep: qm.Representation, files: dict[str, list[Path]]
                 ) -> tuple[list[str], Any, list[list[str]], dict]:
        """``(ids, search library, columns per feature set, feature metadata)`` of one
        representation's library: from the packed copy (:mod:`srbp.query.library_cache`) when
        its feature files are unchanged, else read from them (and the copy written)."""
        blocks = [files[f.name] for f in rep.features]
        folder = Path(self.layout.library_cache(self.dataset))
        key = library_cache.cache_key(rep.to_dict(), blocks)
        hit = library_cache.load(folder, rep.name, key)
        if hit is not None:
            info, a = hit
            lib = Library(a["frames"], a["offsets"], info["ids"], a["seq_min"], a["seq_max"])
            return info["ids"], lib, info["columns"], info["metas"]
        metas = {f.name: feature_metadata(files[f.name]) for f in rep.features}
        ids, seqs, _, _, _ = load_blocks(blocks, list(rep.scales), list(rep.transforms))
        columns = [[c for c in pq.read_schema(files[f.name][0]).names
                    if c not in ("sequence_id", "frame")] for f in rep.features]
        packed = Library.from_sequences(seqs, ids, dtype=np.float64)
        library_cache.store(folder, rep.name, key, {"ids": ids, "columns": columns,
                                                    "metas": metas},
                            {"frames": packed.frames, "offsets": packed.offsets,
                             "seq_min": packed.seq_min, "seq_max": packed.seq_max})
        return ids, packed, columns, metas

    def _reader(self, capture_spec: Mapping[str, Any] | None):  # -> DatasetSpec
        """The dataset (kind, settings) captures are read as; its skeleton must be the
        library's."""
        if capture_spec is None:
            spec, what = library_dataset(self.results, self.dataset), "the library's settings"
        else:
            spec, what = capture_dataset(self.dataset, capture_spec), "--capture-spec"
        topo = capture_topology(spec)
        if topo is not None and topo.digest != self.topology.digest:
            raise ConfigError(f"captures read with {what} (kind {spec.kind}) are on topology "
                              f"{topo.name}, the library {self.dataset!r} on "
                              f"{self.topology.name} (set map_to)")
        return spec

    @staticmethod
    def _topology(path: Path):
        """The library's topology: the built-in one its features name (same digest), else the
        one stored in its frames file."""
        meta = read_metadata(path)
        name = meta.get("topology")
        if name in builtin_names():
            topo = load_topology(name)
            if topo.digest == meta.get("topology_digest"):
                return topo
        frames = meta.get("frames_file")
        if frames and Path(frames).exists():
            return _group_topology(frames, None)
        raise ConfigError(f"{path}: cannot find the library's topology {name!r}")

    def _perms(self, cols: list[list[str]]) -> tuple[np.ndarray, list, tuple]:
        d = sum(len(c) for c in cols)
        if self.model.meta.get("people", "ordered") == "ordered":
            return np.arange(d, dtype=np.int64)[None, :], [("as recorded",)], ()
        perms, roles, persons = representation_permutations(
            cols, PeopleSpec.parse(self.model.meta["people"]))
        # the query is permuted, the library is not: querying with pi equals comparing with the
        # library permuted by pi^-1, so the ordering reported is the inverse's roles
        inv = inverse_indices(perms)
        return perms, [roles[inv[p]] for p in range(len(perms))], persons

    def ordering_label(self, rep: LibraryRep, p: int) -> str:
        """Text of permutation ``p``: ``as recorded`` or ``A=B,B=A`` (query = library)."""
        if not rep.persons or p == 0:
            return "as recorded"
        return roles_label(rep.persons, rep.roles[p])

    def answer(self, path: str | Path) -> Answer:
        """Read, featurise, search and classify one capture (raises on a rejected capture)."""
        t0 = time.perf_counter()
        return self.answer_capture(read_capture(path, self.reader, self.rates), str(path),
                                   t0)

    def answer_capture(self, cap: Any, name: str, t0: float | None = None) -> Answer:
        """Featurise, search and classify one :class:`~srbp.frames.Capture` named ``name``."""
        t0 = time.perf_counter() if t0 is None else t0
        cap = at_library_rate(cap, self.rates, self.reader, self.dataset)
        if self.bones is not None:
            cap = retarget(cap, self.topology, self.bones)
        feats = featurise(cap, self.feature_sets, self.topology)
        qseqs = [self._query_sequence(r, feats, cap.source) for r in self.reps]
        dists, which = zip(*[self._distances(r, q) for r, q in zip(self.reps, qseqs,
                                                                   strict=True)], strict=True)
        near, perm = self._nearest(qseqs[0], dists[0], which[0])
        for r, q, d, w in zip(self.reps, qseqs, dists, which, strict=True):
            self._add_neighbours(r, q, near, d, w)
        which[0][near] = perm
        neighbours = [self._neighbour(rank, int(i), float(dists[0][i]), int(p))
                      for rank, (i, p) in enumerate(zip(near, perm, strict=True), start=1)]
        blocks = [d[self.train_pos][None, :] for d in dists]
        preds, names = self._predictions(blocks)
        return Answer(name, cap.n_frames, neighbours, preds, names[0],
                      time.perf_counter() - t0, list(dists), list(which), feats, qseqs,
                      checksum=cap.checksum, known=self._known(blocks, preds[names[0]]))

    def _query_sequence(self, r: LibraryRep, feats: Any, source: str) -> np.ndarray:
        """The capture's joined ``(T, d)`` sequence of representation ``r`` (the library's
        transforms and scales)."""
        blocks = [[feats.blocks[f.name]] for f in r.rep.features]
        if [feats.columns[f.name] for f in r.rep.features] != r.columns:
            raise ConfigError(f"{source}: its features have other columns than the "
                              f"library's {r.rep.name} (other people or topology?)")
        blocks = apply_transforms(blocks, list(r.rep.transforms),
                                  [f.name for f in r.rep.features], [source])
        return join_sequences(blocks, list(r.rep.scales))[0]

    def _distances(self, r: LibraryRep, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(distance (n,), query permutation (n,))`` of ``q`` to the training sequences by
        the matrix code (see the module docstring); NaN / -1 at the other library
        sequences."""
        n = r.library.n
        dist = np.full(n, np.nan)
        which = np.full(n, -1, dtype=np.int64)
        self._fill(r, q, r.training, self.train_lib, dist, which)
        return dist, which

    @staticmethod
    def _fill(r: LibraryRep, q: np.ndarray, refs: References, at: np.ndarray,
              dist: np.ndarray, which: np.ndarray) -> None:
        """``dist[at]`` / ``which[at]``: the matrix code's distances of ``q`` to the prepared
        library sequences ``refs`` (library indices ``at``) and the query permutation of each
        (the winner permutes the reference: the query permuted by its inverse)."""
        if refs.perms is None:
            dist[at] = cross_distances([q], refs, r.rep.window)[0]
            which[at] = 0
            return
        D, W = cross_distances([q], refs, r.rep.window, return_permutation=True)
        dist[at] = D[0]
        which[at] = inverse_indices(r.perms)[W[0].astype(np.int64)]

    def _nearest(self, q: np.ndarray, dist: np.ndarray, which: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """``(library indices (k,), query permutations (k,))`` of the k nearest sequences of
        the first representation: when the library is the training set, its k smallest
        matrix-code distances (ties: smaller index); else :func:`srbp.query.search.topk`
        bounded by the training distances (:meth:`_bound`)."""
        rep0 = self.reps[0]
        if len(self.train_lib) == rep0.library.n:
            order = np.lexsort((np.arange(len(dist)), dist))[: self.k]
            return order.astype(np.int64), which[order]
        near = topk(rep0.library, q, self.k, rep0.rep.window, list(rep0.perms),
                    bound=self._bound(dist))
        return near.index, near.perm

    def _bound(self, dist: np.ndarray) -> float | None:
        """An upper bound on the k-th distance of the search (feature units): the k-th
        smallest distance to a training sequence, widened by 1e-6 relative for the two codes'
        rounding (the search abandons above it from the start; its result is the same); None
        when there are fewer than k training sequences."""
        known = dist[self.train_lib]
        if len(known) < self.k:
            return None
        return float(np.partition(known, self.k - 1)[self.k - 1]) * (1.0 + 1e-6) + 1e-12

    def _add_neighbours(self, r: LibraryRep, q: np.ndarray, near: np.ndarray,
                        dist: np.ndarray, which: np.ndarray) -> None:
        """Fill in ``dist`` / ``which`` for the neighbours ``near`` that are not training
        sequences (the matrix code, against those sequences only)."""
        extra = np.setdiff1d(near, self.train_lib).astype(np.int64)
        if len(extra):
            refs = prepare_references([r.library.sequence(int(i)) for i in extra], r.center,
                                      r.perms if len(r.perms) > 1 else None)
            self._fill(r, q, refs, extra, dist, which)

    def _neighbour(self, rank: int, i: int, distance: float, p: int) -> dict[str, Any]:
        """The listing of library sequence ``i`` (of the first representation) at ``rank``."""
        rep0 = self.reps[0]
        sid = rep0.ids[i]
        row = self.index.get(sid)
        return {
            "rank": rank, "sequence_id": sid,
            "label": None if row is None else str(row["label"]),
            "group": None if row is None else str(row["group"]),
            "distance": distance, "representation": rep0.rep.name,
            "person_order": self.ordering_label(rep0, p),
        }

    def _predictions(self, blocks: list[np.ndarray]
                     ) -> tuple[dict[str, dict[str, Any]], list[str]]:
        """Every classifier's label and decision values from the distance ``blocks`` (one
        ``(1, n_train)`` per representation); the classifiers' names, the primary first."""
        preds = {}
        classes = self.model.classes
        names = [self.model.meta["primary"]] + [n for n in self.model.fitted
                                                if n != self.model.meta["primary"]]
        for clf in names:
            dec, pred = self.model.decide(blocks, clf)
            preds[clf] = {"label": classes[int(pred[0])],
                          "decision": {c: float(v) for c, v in zip(classes, dec[0],
                                                                   strict=True)}}
            prob = self.model.probabilities(dec, clf)
            preds[clf]["probabilities"] = (None if prob is None else dict(
                zip(classes, (float(p) for p in prob[0]), strict=True)))
        return preds, names

    def _known(self, blocks: list[np.ndarray], pred: dict[str, Any]) -> dict[str, Any]:
        """:attr:`Answer.known` of a capture: its distance rows ``blocks`` to the training
        sequences and its primary prediction ``pred``."""
        names = [r.rep.name for r in self.reps]
        d, pct = self.model.nn_percentiles(blocks)
        prob = None if pred["probabilities"] is None else pred["probabilities"][pred["label"]]
        verdict = assess(pred["label"], prob, pct, self.model.meta["unknown"])
        return {"answer": verdict["answer"], "inside_library": verdict["inside_library"],
                "nn_distance": dict(zip(names, d, strict=True)),
                "nn_distance_percentile": dict(zip(names, pct, strict=True)),
                "probability": prob, "why": verdict["why"],
                "retargeted": self.bones is not None}
