"""Answering new captures against a library: features, exact DTW to every sequence, the model.

:class:`Engine` loads once what every answer needs (the persisted model, checked; the library's
feature sequences of each representation, checked against the model's digests; the index) and
then answers captures one by one (:meth:`Engine.answer`): read (the reader of the library
dataset's kind, with its recorded settings or ``capture_spec``: :mod:`srbp.query.captures`),
features (the library's feature code, topology and settings), exact DTW to every library
sequence of each representation (:func:`srbp.query.search.all_distances`, the distance of
:mod:`srbp.dtw`; minimised over person orderings when the model's ``people`` protocol is
``unordered``), the k nearest sequences by the first representation's distance, and every
classifier's decision values from the distances to the training sequences
(:meth:`srbp.query.model.Model.decide`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from srbp.errors import ConfigError
from srbp.layout import Layout
from srbp.query import model as qm

log = logging.getLogger(__name__)


@dataclass
class LibraryRep:
    """One representation's library: ids (sorted), packed sequences, feature-set columns."""

    rep: qm.Representation
    ids: list[str]
    library: Any  # srbp.query.search.Library
    columns: list[list[str]]
    perms: np.ndarray  # (P, d) column permutations of the query
    roles: list[tuple[str, ...]]
    persons: tuple[str, ...]


@dataclass
class Answer:
    """The answer for one capture."""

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

    def as_dict(self) -> dict[str, Any]:
        return {"capture": self.source, "checksum": self.checksum, "n_frames": self.n_frames,
                "primary": self.primary,
                "prediction": self.predictions[self.primary]["label"],
                "predictions": self.predictions, "neighbours": self.neighbours,
                "seconds": round(self.seconds, 4)}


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
                 k: int = 10, capture_spec: Mapping[str, Any] | None = None) -> None:
        """``capture_spec``: a dataset entry (with ``kind``) to read captures with instead of
        the library dataset's recorded settings."""
        import pyarrow.parquet as pq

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
        elif evaluation not in have:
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
        self.train_pos = np.array([pos[s] for s in self.model.training_ids], dtype=np.int64)
        self.load_seconds = time.perf_counter() - t0

    def _library(self, rep: qm.Representation, files: dict[str, list[Path]]
                 ) -> tuple[list[str], Any, list[list[str]], dict]:
        """``(ids, search library, columns per feature set, feature metadata)`` of one
        representation's library: from the packed copy (:mod:`srbp.query.library_cache`) when
        its feature files are unchanged, else read from them (and the copy written)."""
        import pyarrow.parquet as pq

        from srbp.dtw.command import load_blocks
        from srbp.dtw.store import feature_metadata
        from srbp.query import library_cache
        from srbp.query.search import Library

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
        from srbp.query.captures import capture_dataset, capture_topology, library_dataset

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
        from srbp.features.extract import _group_topology
        from srbp.io.parquet import read_metadata
        from srbp.topology import builtin_names, load

        meta = read_metadata(path)
        name = meta.get("topology")
        if name in builtin_names():
            topo = load(name)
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
        from srbp.dtw.people import (  # the person-order module (people: unordered)
            PeopleSpec,
            inverse_indices,
            representation_permutations,
        )

        perms, roles, persons = representation_permutations(
            cols, PeopleSpec.parse(self.model.meta["people"]))
        # the query is permuted, the library is not: querying with pi equals comparing with the
        # library permuted by pi^-1, so the ordering reported is the inverse's roles
        inv = inverse_indices(perms)
        return perms, [roles[inv[p]] for p in range(len(perms))], persons

    def ordering_label(self, rep: LibraryRep, p: int) -> str:
        """Text of permutation ``p``: ``as recorded`` or ``A=B,B=A`` (query = library)."""
        if not rep.persons:
            return "as recorded"
        if p == 0:
            return "as recorded"
        return ",".join(f"{a}={b}" for a, b in zip(rep.persons, rep.roles[p], strict=True))

    def answer(self, path: str | Path) -> Answer:
        """Read, featurise, search and classify one capture (raises on a rejected capture)."""
        from srbp.query.captures import read_capture

        t0 = time.perf_counter()
        return self.answer_capture(read_capture(path, self.reader), str(path), t0)

    def answer_capture(self, cap: Any, name: str, t0: float | None = None) -> Answer:
        """Featurise, search and classify one :class:`~srbp.frames.Capture` named ``name``."""
        from srbp.dtw.command import join_sequences
        from srbp.dtw.transforms import apply_transforms
        from srbp.query.captures import featurise
        from srbp.query.search import all_distances

        t0 = time.perf_counter() if t0 is None else t0
        feats = featurise(cap, self.feature_sets, self.topology)
        dists, which, qseqs = [], [], []
        for r in self.reps:
            blocks = [[feats.blocks[f.name]] for f in r.rep.features]
            if [feats.columns[f.name] for f in r.rep.features] != r.columns:
                raise ConfigError(f"{cap.source}: its features have other columns than the "
                                  f"library's {r.rep.name} (other people or topology?)")
            blocks = apply_transforms(blocks, list(r.rep.transforms),
                                      [f.name for f in r.rep.features], [cap.source])
            q = join_sequences(blocks, list(r.rep.scales))[0]
            d, w = all_distances(r.library, q, r.rep.window, list(r.perms))
            dists.append(d)
            which.append(w)
            qseqs.append(q)
        order = np.lexsort((np.arange(len(dists[0])), dists[0]))[: self.k]
        rep0 = self.reps[0]
        neighbours = []
        for rank, i in enumerate(order, start=1):
            sid = rep0.ids[i]
            row = self.index.get(sid)
            neighbours.append({
                "rank": rank, "sequence_id": sid,
                "label": None if row is None else str(row["label"]),
                "group": None if row is None else str(row["group"]),
                "distance": float(dists[0][i]), "representation": rep0.rep.name,
                "person_order": self.ordering_label(rep0, int(which[0][i])),
            })
        blocks = [d[self.train_pos][None, :] for d in dists]
        preds = {}
        classes = self.model.classes
        names = [self.model.meta["primary"]] + [n for n in self.model.fitted
                                                if n != self.model.meta["primary"]]
        for clf in names:
            dec, pred = self.model.decide(blocks, clf)
            preds[clf] = {"label": classes[int(pred[0])],
                           "decision": {c: float(v) for c, v in zip(classes, dec[0],
                                                                    strict=True)}}
        return Answer(name, cap.n_frames, neighbours, preds, names[0],
                      time.perf_counter() - t0, dists, which, feats, qseqs,
                      checksum=cap.checksum)
