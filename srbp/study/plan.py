"""The study plan: what the workflow computes, as frozen data.

:func:`srbp.study.build.build_plan` turns the configuration (``config/config.yaml`` after schema
validation) into one immutable :class:`Plan`: datasets, groups, feature sets, representations,
evaluations, sweeps, the nested selection, models, the inbox, Figure 3's settings and the code
digests, with the questions the workflow asks of them (which evaluations a dataset runs, which
models it gets). Where each file lives is :mod:`srbp.layout` (:attr:`Plan.layout`); the
Snakemake inputs and outputs are :mod:`srbp.study.targets`, the command-line arguments of each
job :mod:`srbp.study.jobs`. See :mod:`srbp.study` for the overview and how to extend it.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from srbp.datasets.registry import DatasetSpec
from srbp.layout import Layout

#: defaults of the configuration keys that name parts of the study (the config may override)
DEFAULTS: Mapping[str, Any] = MappingProxyType({
    # the step sweep varies `step` of this feature set inside this representation; the
    # representation's name is also Figure 2's series
    "step_representation": "srbp_paper",
    "step_feature_set": "srbp_limb",
    # Figure 3's representations, those of them that are configured (an explicit list must
    # name configured representations)
    "figure3_representations": ("jd", "srbp_body", "srbp_limb"),
})


def frozen(value: Any) -> Any:
    """A read-only deep copy of JSON-like ``value`` (mappings become MappingProxyType)."""
    if isinstance(value, Mapping):
        return MappingProxyType({k: frozen(v) for k, v in value.items()})
    if isinstance(value, list | tuple):
        return tuple(frozen(v) for v in value)
    return value


def thawed(value: Any) -> Any:
    """A plain (JSON-serialisable) copy of a value made by :func:`frozen`."""
    if isinstance(value, Mapping):
        return {k: thawed(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [thawed(v) for v in value]
    return value


#: what a capture group's name may hold (the workflow's ``{group}`` wildcard): letters, digits,
#: ``_``, ``.`` and ``-`` (so no shell metacharacter, space or path separator)
GROUP_NAME = re.compile(r"[A-Za-z0-9_.-]+")

#: suffix of the matrices and evaluations of the people-unordered protocol: ``jd.unordered``,
#: ``jd.unordered.w3`` (matrix), ``jd.unordered.C0.1`` (evaluation of a sweep point)
UNORDERED = ".unordered"
PROTOCOLS = ("ordered", "unordered")
#: the names of the nested selections (``eval/<dataset>/<name>.json``): over the candidates
#: of the model protocol, and over the pre-registered candidate set
SELECTED = "selected"
PREREGISTERED = "selected_preregistered"


def step_name(step: float) -> str:
    """``0.09 -> '9cm'``, ``0.075 -> '7p5cm'``: the wildcard-safe suffix of a step-sweep point."""
    return f"{step * 100:g}cm".replace(".", "p")


# ---------------------------------------------------------------------------- plan parts
@dataclass(frozen=True)
class DatasetPlan:
    """A dataset in use: its parsed spec, its config entry as given, its capture groups (those
    whose names are refused in :attr:`refused` instead, see :data:`GROUP_NAME`).

    ``not_evaluated``: ``None`` for a dataset that is evaluated, else why it gets no
    evaluations (no classification, no selection, no models, none of their outputs): it is
    unlabelled (``labelled: false``), or no class is in two or more folds (cross-group
    classification is impossible; known from the kind's listing,
    :meth:`~srbp.datasets.kind.DatasetKind.group_labels`). It is still ingested; a labelled
    one still gets the DTW matrices of the main representations (and Figure 3), an unlabelled
    one its features (and its answers against the labelled datasets' models).
    """

    name: str
    kind: str
    spec: DatasetSpec
    entry: Mapping[str, Any]
    groups: tuple[str, ...]
    not_evaluated: str | None = None
    #: group names found but refused (quarantined: no job, listed with their one-line error
    #: in the index's metadata, the inbox's answers and the report) -> the error
    refused: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def labelled(self) -> bool:
        return self.spec.labelled


@dataclass(frozen=True)
class SkippedDataset:
    """A configured dataset left out of this run, and why (``enabled: false`` or unavailable)."""

    name: str
    reason: str
    disabled: bool = False


@dataclass(frozen=True)
class Evaluation:
    """One evaluation (one ``eval/<dataset>/<name>/`` folder).

    ``reps``: representations joined in distance space; ``window``: DTW window (``None`` = the
    configured default); ``C``: a fixed C (``None`` = chosen by inner CV from the grid);
    ``step``: the sampling step of a step-sweep point; ``sweep``/``point``: the C or window
    sweep (``"C"``/``"window"``) and its point (``"C0.1"``, ``"w3"``); ``people``: the people
    protocol, ``ordered`` (people in file order) or ``unordered`` (every evaluation has an
    unordered twin named with :data:`UNORDERED` after its base, ``jd.unordered.C0.1``).
    """

    name: str
    reps: tuple[str, ...]
    window: int | None = None
    C: float | None = None
    step: float | None = None
    sweep: str | None = None
    point: str | None = None
    people: str = "ordered"


@dataclass(frozen=True)
class Figure3:
    """Figure 3's dataset and the representations whose similarity matrices it draws, under
    each person-order protocol the study runs on that dataset (``protocols``: ``ordered``,
    people in file order, drawn as ``<rep>``; ``unordered``, drawn as ``<rep>.unordered``)."""

    dataset: str
    representations: tuple[str, ...]
    protocols: tuple[str, ...] = ("ordered",)

    @property
    def entries(self) -> tuple[tuple[str, str, str], ...]:
        """(drawn name, representation, protocol) of every drawing: the representations under
        file order, then their ``.unordered`` twins."""
        return tuple((r if p == "ordered" else r + UNORDERED, r, p)
                     for p in PROTOCOLS if p in self.protocols
                     for r in self.representations)

    @property
    def names(self) -> tuple[str, ...]:
        """The drawn names, in :attr:`entries` order."""
        return tuple(name for name, _, _ in self.entries)


@dataclass(frozen=True)
class CodeDigests:
    """Digests of the source files of each stage (see :mod:`srbp.study.digests`)."""

    ingest: Mapping[str, str]  # dataset kind -> digest
    features: Mapping[str, str]  # feature kind -> digest
    dtw: str
    evaluate: str
    report: str
    models: str = ""  # srbp model: the classifier code and the model format
    query: str = ""  # srbp query: reading, features, search, the model's decisions


# ---------------------------------------------------------------------------- the plan
@dataclass(frozen=True)
class Plan:
    """Everything the workflow runs (paths: :attr:`layout`; job arguments: :mod:`srbp.study.jobs`).

    Mappings are read-only and ordered as the configuration orders them (the order of a batch's
    evaluations is the order of its command line).
    """

    results: str
    datasets: Mapping[str, DatasetPlan]
    skipped: tuple[SkippedDataset, ...]
    #: messages for the run's log (skipped datasets, embedded data only)
    warnings: tuple[str, ...]
    #: feature-set name -> definition (configured ones, then the step sweep's)
    features: Mapping[str, Mapping[str, Any]]
    #: representation name -> definition (``features``, optional ``scales``, ``transforms``,
    #: ``weights``; configured ones, then the step sweep's)
    representations: Mapping[str, Mapping[str, Any]]
    #: step (m) -> the representation evaluated at that step
    step_sweep: Mapping[float, str]
    #: Figure 2's series name (the step sweep's base representation)
    step_series: str
    evaluations: Mapping[str, Evaluation]
    #: the rows of Table 1 (and the representations of the C and window sweeps)
    main: tuple[str, ...]
    #: C / window sweep point (``C0.1``, ``w3``) -> its evaluations, one job per point
    sweep_points: Mapping[str, tuple[str, ...]]
    #: representations that exist only as points of the step sweep (one job each)
    step_only: tuple[str, ...]
    #: batch name (``representations``, ``combinations``) -> its evaluations (one job each)
    batches: Mapping[str, tuple[str, ...]]
    #: candidates of the nested selection: every evaluation whose C is chosen by inner CV
    #: (people in file order; a dataset without that protocol uses their unordered twins)
    selection_candidates: tuple[str, ...]
    figure3: Figure3
    dtw_window: int | None
    dtw_tile_size: int | str  # sequences per tile side, or "auto" (srbp.dtw.tiles)
    threads: int
    dask_scheduler: str | None
    evaluation: Mapping[str, Any] = field(repr=False)
    code: CodeDigests = field(repr=False)
    #: C / window sweep point -> its people-unordered evaluations (``jd.unordered.C0.1``)
    sweep_points_unordered: Mapping[str, tuple[str, ...]] = field(
        default_factory=lambda: MappingProxyType({}))
    #: the pre-registered candidate set of the honest best figure (``evaluation.preregistered``):
    #: its evaluations (protocol applied) and classifiers; ``None`` when not configured
    preregistered: Mapping[str, Any] | None = None
    #: the inbox: unlabelled dataset -> the labelled datasets (libraries) it is answered
    #: against; ``k`` neighbours; ``model`` per library (``inbox.*`` of the configuration)
    inbox: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType({}))
    inbox_k: int = 10
    inbox_models: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def layout(self) -> Layout:
        """The paths of the study's files (:class:`srbp.layout.Layout` of :attr:`results`)."""
        return Layout(self.results)

    # ------------------------------------------------------------------ evaluated datasets
    def evaluated(self, dataset: str) -> bool:
        """Whether ``dataset`` is evaluated (see :attr:`DatasetPlan.not_evaluated`)."""
        return self.datasets[dataset].not_evaluated is None

    def evaluated_datasets(self) -> list[str]:
        """The datasets in use that are evaluated, in configuration order."""
        return [d for d in self.datasets if self.evaluated(d)]

    def not_evaluated(self) -> dict[str, str]:
        """Dataset -> why it is not evaluated (the report's line), for datasets in use."""
        return {d: p.not_evaluated for d, p in self.datasets.items()
                if p.not_evaluated is not None}

    # ------------------------------------------------------------------ people protocols
    def protocols(self, dataset: str) -> tuple[str, ...]:
        """The people protocols the study runs on ``dataset`` (``datasets.<name>.protocols``)."""
        return tuple(self.datasets[dataset].spec.protocols)

    def evaluations_of(self, dataset: str) -> list[str]:
        """The evaluations run on ``dataset``: those of its protocols (none when it is not
        evaluated)."""
        if not self.evaluated(dataset):
            return []
        prot = self.protocols(dataset)
        return [e for e, v in self.evaluations.items() if v.people in prot]

    def selection_candidates_of(self, dataset: str) -> list[str]:
        """Candidates of ``selected.json``: the file-order ones, or (a dataset without that
        protocol) their unordered twins; none when the dataset is not evaluated."""
        if not self.evaluated(dataset):
            return []
        if "ordered" in self.protocols(dataset):
            return list(self.selection_candidates)
        return [unordered_twin(self.evaluations[e]) for e in self.selection_candidates]

    def preregistered_datasets(self) -> list[str]:
        """Datasets that run the protocol of the pre-registered candidate set."""
        if self.preregistered is None:
            return []
        return [d for d in self.evaluated_datasets()
                if self.preregistered["people"] in self.protocols(d)]

    def confusion_names(self, dataset: str) -> list[str]:
        """Evaluations with a confusion-matrix PNG: the main rows, under each protocol."""
        if not self.evaluated(dataset):
            return []
        names = list(self.main) if "ordered" in self.protocols(dataset) else []
        if "unordered" in self.protocols(dataset):
            names += [e + UNORDERED for e in self.main]
        return names

    def table_evaluations(self, dataset: str | None = None) -> list[str]:
        """Evaluations of Table 1 (all but the C and window sweep points), of ``dataset``'s
        protocols when given."""
        names = self.evaluations_of(dataset) if dataset is not None else list(self.evaluations)
        return [e for e in names if self.evaluations[e].sweep is None]

    # ------------------------------------------------------------------ code digests
    def ingest_code(self, dataset: str) -> str:
        """Digest of the code that reads (or generates) and writes ``dataset``'s frames."""
        return self.code.ingest[self.datasets[dataset].kind]

    def feature_code(self, fset: str) -> str:
        """Digest of the code of feature set ``fset``'s kind."""
        return self.code.features[self.features[fset]["kind"]]

    # ------------------------------------------------------------------ matrices
    def is_foldwise(self, rep: str) -> bool:
        """A representation whose block weights are fitted per fold (one matrix per fold)."""
        return self.representations[rep].get("weights", "fixed") == "train"

    def matrix_name(self, rep: str, window: int | None = None, people: str = "ordered") -> str:
        """Folder name of a matrix: the representation, plus ``.unordered`` for the
        people-unordered protocol and ``.w<window>`` off the default window."""
        name = rep + (UNORDERED if people == "unordered" else "")
        return name if window in (None, self.dtw_window) else f"{name}.w{window}"

    def split_matrix(self, name: str) -> tuple[str, int | None]:
        """``'jd.w6' -> ('jd', 6)``; ``'jd' -> ('jd', the configured default window)``;
        ``'jd.unordered.w6' -> ('jd', 6)`` (the protocol: :meth:`matrix_people`)."""
        rep, _, window = name.partition(".w")
        return rep.removesuffix(UNORDERED), int(window) if window else self.dtw_window

    @staticmethod
    def matrix_people(name: str) -> str:
        """The people protocol of a matrix folder name (``jd.unordered.w3`` -> unordered)."""
        return "unordered" if UNORDERED in name else "ordered"

    def main_feature_sets(self) -> list[str]:
        """The feature sets of the main representations (in order, once)."""
        return self.feature_sets_of(self.main)

    def feature_sets_of(self, evaluations: list[str] | tuple[str, ...]) -> list[str]:
        """The feature sets the evaluations' representations read (in order, once)."""
        return list(dict.fromkeys(f for e in evaluations for r in self.evaluations[e].reps
                                  for f in self.representations[r]["features"]))

    # ------------------------------------------------------------------ models
    def model_people(self, dataset: str) -> str:
        """The people protocol of ``dataset``'s models: ``unordered`` when the study runs that
        protocol on it (its people are unordered: SBU), else ``ordered`` (file order)."""
        return "unordered" if "unordered" in self.protocols(dataset) else "ordered"

    def models_of(self, dataset: str) -> dict[str, str]:
        """Model name (its folder) -> the evaluation it persists: each evaluation of
        ``evaluation.main`` under the model protocol (``jd`` -> ``jd.unordered`` on SBU), those
        without per-fold matrices; none for a dataset that is not evaluated."""
        if not self.evaluated(dataset):
            return {}
        out = {}
        for e in self.main:
            name = (e if self.model_people(dataset) == "ordered"
                    else unordered_twin(self.evaluations[e]))
            if not any(self.is_foldwise(r) for r in self.evaluations[name].reps):
                out[e] = name
        return out

    def model_selection(self, dataset: str) -> tuple[str, list[str]] | None:
        """``(selection name, its candidates)`` of the ``selected`` model: the nested selection
        whose candidates are of the model protocol, ``selected`` (file order, or a dataset
        without that protocol), else ``selected_preregistered`` (people unordered: on SBU the
        honest best figure's); ``None`` when there is none. The file of a selection:
        :meth:`srbp.layout.Layout.selection`."""
        if not self.evaluated(dataset):
            return None
        people = self.model_people(dataset)
        cands = self.selection_candidates_of(dataset)
        if cands and all(self.evaluations[c].people == people for c in cands):
            return SELECTED, cands
        pre = self.preregistered
        if pre is not None and pre["people"] == people and dataset in self.preregistered_datasets():
            return PREREGISTERED, list(pre["evaluations"])
        return None

    def model_names(self, dataset: str) -> list[str]:
        """The model folders of ``dataset``: the main evaluations', then ``selected``."""
        return [*self.models_of(dataset)] + ([SELECTED] if self.model_selection(dataset)
                                             else [])

    def model_evaluations(self, dataset: str, model: str) -> list[str]:
        """The evaluations a model is trained from: its own, or (``selected``) every candidate
        of its selection (the winner is known only once the selection ran)."""
        if model == SELECTED:
            return self.model_selection(dataset)[1]
        return [self.models_of(dataset)[model]]

    # ------------------------------------------------------------------ Figure 3
    def figure3_entries(self) -> list[tuple[str, str, str]]:
        """(drawn name, representation, protocol) of every Figure 3 entry."""
        return list(self.figure3.entries)


def unordered_twin(e: Evaluation) -> str:
    """The name of ``e``'s people-unordered twin: :data:`UNORDERED` after the base name
    (``jd`` -> ``jd.unordered``, ``jd.C0.1`` -> ``jd.unordered.C0.1``)."""
    if e.point is not None:
        return f"{e.name.removesuffix('.' + e.point)}{UNORDERED}.{e.point}"
    return e.name + UNORDERED
