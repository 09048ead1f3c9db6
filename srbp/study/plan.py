"""The study plan: what the workflow computes, derived from the validated configuration.

:func:`build_plan` turns the configuration (``config/config.yaml`` after schema validation) into
one immutable :class:`Plan`; the workflow (``workflow/rules/*.smk``) only maps the plan to rules.
See :mod:`srbp.study` for the overview and how to extend it.
"""

from __future__ import annotations

import json
import shlex
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from srbp.datasets.registry import DatasetSpec, kind_of
from srbp.errors import ConfigError
from srbp.study import digests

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


def _frozen(value: Any) -> Any:
    """A read-only deep copy of JSON-like ``value`` (mappings become MappingProxyType)."""
    if isinstance(value, Mapping):
        return MappingProxyType({k: _frozen(v) for k, v in value.items()})
    if isinstance(value, list | tuple):
        return tuple(_frozen(v) for v in value)
    return value


def _thawed(value: Any) -> Any:
    """A plain (JSON-serialisable) copy of a value made by :func:`_frozen`."""
    if isinstance(value, Mapping):
        return {k: _thawed(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_thawed(v) for v in value]
    return value


#: suffix of the matrices and evaluations of the people-unordered protocol: ``jd.unordered``,
#: ``jd.unordered.w3`` (matrix), ``jd.unordered.C0.1`` (evaluation of a sweep point)
UNORDERED = ".unordered"
PROTOCOLS = ("ordered", "unordered")


def step_name(step: float) -> str:
    """``0.09 -> '9cm'``, ``0.075 -> '7p5cm'``: the wildcard-safe suffix of a step-sweep point."""
    return f"{step * 100:g}cm".replace(".", "p")


# ---------------------------------------------------------------------------- plan parts
@dataclass(frozen=True)
class DatasetPlan:
    """A dataset in use: its parsed spec, its config entry as given, its capture groups.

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
    """Figure 3's dataset and the representations whose similarity matrices it draws
    (``unordered``: also under the people-unordered protocol, named ``<rep>.unordered``)."""

    dataset: str
    representations: tuple[str, ...]
    unordered: bool = False

    @property
    def names(self) -> tuple[str, ...]:
        """The drawn names: the representations, then their ``.unordered`` twins."""
        twins = tuple(r + UNORDERED for r in self.representations) if self.unordered else ()
        return (*self.representations, *twins)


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
    """Everything the workflow runs, and the paths and arguments of its jobs.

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

    # ------------------------------------------------------------------ evaluated datasets
    def evaluated(self, dataset: str) -> bool:
        """Whether ``dataset`` is evaluated (see :attr:`DatasetPlan.not_evaluated`)."""
        return self.datasets[dataset].not_evaluated is None

    def evaluated_datasets(self) -> list[str]:
        return [d for d in self.datasets if self.evaluated(d)]

    def not_evaluated(self) -> dict[str, str]:
        """Dataset -> why it is not evaluated (the report's line), for datasets in use."""
        return {d: p.not_evaluated for d, p in self.datasets.items()
                if p.not_evaluated is not None}

    def not_evaluated_args(self) -> str:
        """``srbp report --not-evaluated NAME=WHY ...`` (shell-quoted), or ``""``."""
        items = self.not_evaluated()
        if not items:
            return ""
        return "--not-evaluated " + " ".join(shlex.quote(f"{d}={why}")
                                             for d, why in items.items())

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

    def preregistered_file(self, dataset: str) -> str:
        return f"{self.results}/eval/{dataset}/selected_preregistered.json"

    def confusion_names(self, dataset: str) -> list[str]:
        """Evaluations with a confusion-matrix PNG: the main rows, under each protocol."""
        if not self.evaluated(dataset):
            return []
        names = list(self.main) if "ordered" in self.protocols(dataset) else []
        if "unordered" in self.protocols(dataset):
            names += [e + UNORDERED for e in self.main]
        return names

    # ------------------------------------------------------------------ datasets
    def ingest_code(self, dataset: str) -> str:
        """Digest of the code that reads (or generates) and writes ``dataset``'s frames."""
        return self.code.ingest[self.datasets[dataset].kind]

    def group_inputs(self, dataset: str, group: str) -> list[str]:
        """Source files of one group (its ingest job's inputs; empty for generated data)."""
        return [str(p) for p in self.datasets[dataset].spec.group_inputs(group)]

    def ingest_spec_json(self, dataset: str) -> str:
        """The dataset's settings that decide one group's content (the ingest job's spec)."""
        d = self.datasets[dataset]
        content = kind_of(d.kind).group_content(_thawed(d.entry))
        return json.dumps(content, sort_keys=True)

    def dataset_spec_json(self, dataset: str) -> str:
        """The dataset's whole config entry (the index job's spec: groups and folds)."""
        return json.dumps(_thawed(self.datasets[dataset].entry), sort_keys=True)

    # ------------------------------------------------------------------ paths
    def frames_file(self, dataset: str, group: str) -> str:
        return f"{self.results}/frames/{dataset}/{group}.parquet"

    def frames_files(self, dataset: str) -> list[str]:
        return [self.frames_file(dataset, g) for g in self.datasets[dataset].groups]

    def index_file(self, dataset: str) -> str:
        return f"{self.results}/index/{dataset}.parquet"

    def feature_dir(self, dataset: str, fset: str) -> str:
        """Folder of a feature set's per-group files (the output of one features job)."""
        return f"{self.results}/features/{dataset}/{fset}"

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

    def matrix_dir(self, dataset: str, rep: str, window: int | None = None,
                   people: str = "ordered") -> str:
        """Output folder of a matrix (per-fold matrices live under ``dtw_folds/``)."""
        stage = "dtw_folds" if self.is_foldwise(rep) else "dtw"
        return f"{self.results}/{stage}/{dataset}/{self.matrix_name(rep, window, people)}"

    def eval_file(self, dataset: str, evaluation: str, kind: str) -> str:
        """``kind`` = ``metrics`` (JSON) or ``predictions`` (Parquet) of one evaluation."""
        name = {"metrics": "metrics.json", "predictions": "predictions.parquet"}[kind]
        return f"{self.results}/eval/{dataset}/{evaluation}/{name}"

    def selected_file(self, dataset: str) -> str:
        return f"{self.results}/eval/{dataset}/selected.json"

    @property
    def figure3_ratios(self) -> str:
        return f"{self.results}/report/figure3_ratios.json"

    # ------------------------------------------------------------------ features and DTW
    def feature_code(self, fset: str) -> str:
        return self.code.features[self.features[fset]["kind"]]

    def feature_spec_json(self, fset: str) -> str:
        return json.dumps(_thawed(self.features[fset]), sort_keys=True)

    def feature_outputs(self, dataset: str, folder: str) -> list[str]:
        """The per-group files a features job writes into ``folder``."""
        return [f"{folder}/{g}.parquet" for g in self.datasets[dataset].groups]

    def dtw_inputs(self, dataset: str, matrix: str) -> dict[str, str]:
        """``block<k>`` -> the feature folder of the k-th feature set joined by the matrix."""
        rep, _ = self.split_matrix(matrix)
        return {f"block{k}": self.feature_dir(dataset, fset)
                for k, fset in enumerate(self.representations[rep]["features"])}

    def dtw_feature_args(self, dataset: str, matrix: str) -> str:
        """``--features <folder>/*.parquet`` per block (folder shell-quoted, glob not)."""
        return " ".join(f"--features {shlex.quote(folder)}/*.parquet"
                        for folder in self.dtw_inputs(dataset, matrix).values())

    def dtw_options(self, matrix: str, dataset: str | None = None) -> str:
        """``srbp dtw`` options of a matrix: name, scales, transforms, window, and for the
        people-unordered protocol ``--people`` (the dataset's ``people``)."""
        rep, window = self.split_matrix(matrix)
        r = self.representations[rep]
        opts = f"--name {rep}"
        if self.matrix_people(matrix) == "unordered":
            people = (self.datasets[dataset].spec.people_option() if dataset is not None
                      else "unordered")
            opts += f" --people {shlex.quote(people)}"
        if r.get("scales"):
            opts += " --scales " + " ".join(str(s) for s in r["scales"])
        transforms = r.get("transforms")
        if transforms and set(transforms) != {"none"}:
            opts += " --transforms " + " ".join(transforms)
        if window:
            opts += f" --window {window}"
        return opts

    def scheduler_arg(self) -> str:
        return f"--scheduler {shlex.quote(self.dask_scheduler)}" if self.dask_scheduler else ""

    # ------------------------------------------------------------------ evaluations
    def eval_matrices(self, dataset: str, evaluation: str) -> tuple[list[str], str | None]:
        """(shared matrix folders, the per-fold matrix folder or ``None``) of an evaluation."""
        ev = self.evaluations[evaluation]
        shared = [self.matrix_dir(dataset, r, ev.window, ev.people) for r in ev.reps
                  if not self.is_foldwise(r)]
        folds = [self.matrix_dir(dataset, r, ev.window, ev.people) for r in ev.reps
                 if self.is_foldwise(r)]
        return shared, (folds[0] if folds else None)

    def eval_matrix_args(self, dataset: str, evaluation: str) -> str:
        """``--matrix`` for shared matrices, ``--fold-matrices`` for a per-fold one (quoted)."""
        shared, folds = self.eval_matrices(dataset, evaluation)
        args = ("--matrix " + " ".join(shlex.quote(m) for m in shared)) if shared else ""
        return args + (f" --fold-matrices {shlex.quote(folds)}" if folds else "")

    def many_inputs(self, dataset: str, evaluations: list[str] | tuple[str, ...]) -> dict:
        """Index and every matrix folder (once) that the evaluations read."""
        mats: list[str] = []
        for e in evaluations:
            shared, folds = self.eval_matrices(dataset, e)
            mats += [m for m in [*shared, *([folds] if folds else [])] if m not in mats]
        return {"index": self.index_file(dataset), "matrices": mats}

    def many_json(self, dataset: str, evaluations: list[str] | tuple[str, ...]) -> str:
        """``srbp evaluate --many`` JSON (shell-quoted): one entry per evaluation."""
        items = []
        for e in evaluations:
            shared, folds = self.eval_matrices(dataset, e)
            item: dict[str, Any] = {"name": e, "matrix": shared,
                                    "out_predictions": self.eval_file(dataset, e, "predictions"),
                                    "out_metrics": self.eval_file(dataset, e, "metrics")}
            if folds:
                item["fold_matrices"] = folds
            step = self.evaluations[e].step
            if step is not None:
                item["step"] = step
                item["tags"] = {"series": self.step_series}
            items.append(item)
        return shlex.quote(json.dumps(items, sort_keys=True))

    def evaluate_options(self, evaluation: str | None = None) -> str:
        """``srbp evaluate`` options of an evaluation (``None``: one with C by inner CV)."""
        ev = self.evaluations[evaluation] if evaluation else Evaluation("", ())
        cfg = self.evaluation
        opts = "--classifiers " + " ".join(cfg["classifiers"])
        if ev.C is not None:
            opts += f" --C {ev.C} --C-select fixed"
        else:
            opts += " --C-grid " + " ".join(str(c) for c in cfg["C_grid"]) + " --C-select inner_cv"
        if "svm_rbf_dtw" in cfg["classifiers"]:
            opts += " --sigma-grid " + " ".join(str(s) for s in cfg.get("sigma_grid", [1]))
        if ev.step is not None:
            opts += f" --step {ev.step} --tag series={self.step_series}"
        if ev.window is not None:
            opts += f" --tag window={ev.window}"
        return opts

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
        """``(selection file, its candidates)`` of the ``selected`` model: the nested selection
        whose candidates are of the model protocol, ``selected.json`` (file order, or a dataset
        without that protocol), else the pre-registered one (people unordered: on SBU the
        honest best figure's); ``None`` when there is none."""
        if not self.evaluated(dataset):
            return None
        people = self.model_people(dataset)
        cands = self.selection_candidates_of(dataset)
        if cands and all(self.evaluations[c].people == people for c in cands):
            return self.selected_file(dataset), cands
        pre = self.preregistered
        if pre is not None and pre["people"] == people and dataset in self.preregistered_datasets():
            return self.preregistered_file(dataset), list(pre["evaluations"])
        return None

    def model_names(self, dataset: str) -> list[str]:
        """The model folders of ``dataset``: the main evaluations', then ``selected``."""
        return [*self.models_of(dataset)] + (["selected"] if self.model_selection(dataset)
                                             else [])

    def model_dir(self, dataset: str, model: str) -> str:
        return f"{self.results}/models/{dataset}/{model}"

    def model_outputs(self) -> list[str]:
        """Every model folder (of every evaluated dataset)."""
        return [self.model_dir(d, m) for d in self.datasets for m in self.model_names(d)]

    def model_inputs(self, dataset: str, model: str) -> dict[str, Any]:
        """Index and matrices of a model (``selected``: also the selection file, and every
        candidate's matrices, since the winner is known only once the selection ran)."""
        if model == "selected":
            selection, cands = self.model_selection(dataset)
            return {**self.many_inputs(dataset, cands), "selection": selection}
        return self.many_inputs(dataset, [self.models_of(dataset)[model]])

    def model_spec_json(self, dataset: str, model: str) -> str:
        """``srbp model --spec`` (shell-quoted JSON): the evaluation's representations, feature
        sets and matrices of its protocol (:mod:`srbp.query.specs`)."""
        from srbp.query.specs import plan_model_spec, plan_selection_spec

        if model == "selected":
            spec = plan_selection_spec(self, dataset, self.model_selection(dataset)[1])
        else:
            spec = plan_model_spec(self, dataset, self.models_of(dataset)[model])
        return shlex.quote(json.dumps(spec, sort_keys=True))

    # ------------------------------------------------------------------ the inbox (srbp query)
    def query_file(self, dataset: str, library: str) -> str:
        """Answers of the unlabelled ``dataset``'s captures against ``library``."""
        return f"{self.results}/queries/{dataset}/{library}.parquet"

    def query_copy(self, dataset: str, library: str) -> str:
        """The kept copy of the last answers (``srbp query --previous``: Snakemake removes a
        job's output before it runs, so the reusable answers live under ``cache/``)."""
        return f"{self.results}/cache/queries/{dataset}/{library}.parquet"

    def query_outputs(self) -> list[str]:
        return [self.query_file(d, lib) for d, libs in self.inbox.items() for lib in libs]

    def query_inputs(self, dataset: str, library: str) -> dict[str, Any]:
        """The inbox's frames; the library's index, model and the feature folders its model's
        representations read (``selected``: every candidate's)."""
        model = self.inbox_models[library]
        if model == "selected":
            evaluations = self.model_selection(library)[1]
        else:
            evaluations = [self.models_of(library)[model]]
        fsets = dict.fromkeys(f for e in evaluations for r in self.evaluations[e].reps
                              for f in self.representations[r]["features"])
        return {"frames": self.frames_files(dataset), "index": self.index_file(library),
                "model": self.model_dir(library, model),
                "features": [self.feature_dir(library, f) for f in fsets]}

    def query_args(self, dataset: str, library: str) -> str:
        """``srbp query`` options of an inbox job but ``--frames`` and ``--out`` (quoted)."""
        return (f"--library {shlex.quote(self.results)} --dataset {library} "
                f"--model {shlex.quote(self.inbox_models[library])} --k {self.inbox_k} "
                f"--previous {shlex.quote(self.query_copy(dataset, library))} "
                f"--keep-copy {shlex.quote(self.query_copy(dataset, library))}")

    # ------------------------------------------------------------------ report
    def table_evaluations(self, dataset: str | None = None) -> list[str]:
        """Evaluations of Table 1 (all but the C and window sweep points), of ``dataset``'s
        protocols when given."""
        names = self.evaluations_of(dataset) if dataset is not None else list(self.evaluations)
        return [e for e in names if self.evaluations[e].sweep is None]

    def report_inputs(self) -> dict[str, list[str]]:
        ds = self.evaluated_datasets()
        ev = {d: self.evaluations_of(d) for d in ds}
        table = {d: self.table_evaluations(d) for d in ds}
        return {
            "metrics": [self.eval_file(d, e, "metrics") for d in ds for e in table[d]]
            + [self.selected_file(d) for d in ds]
            + [self.preregistered_file(d) for d in self.preregistered_datasets()],
            "predictions": [self.eval_file(d, e, "predictions") for d in ds for e in table[d]],
            "param_sweep": [self.eval_file(d, e, "metrics") for d in ds for e in ev[d]
                            if self.evaluations[e].sweep is not None],
            "sweep": [self.eval_file(d, e, "metrics") for d in ds for e in ev[d]
                      if self.evaluations[e].step is not None],
            "figure3": [self.figure3_ratios] if self.figure3.representations else [],
            "queries": self.query_outputs(),
        }

    def _figure3_entries(self) -> list[tuple[str, str, str]]:
        """(drawn name, representation, protocol) of every Figure 3 entry."""
        out = [(r, r, "ordered") for r in self.figure3.representations]
        if self.figure3.unordered:
            out += [(r + UNORDERED, r, "unordered") for r in self.figure3.representations]
        return out

    def figure3_inputs(self) -> dict[str, list[str] | str]:
        d = self.figure3.dataset
        entries = self._figure3_entries()
        return {
            "index": self.index_file(d),
            "matrices": [self.matrix_dir(d, r, people=p) for _, r, p in entries],
            "features": list(dict.fromkeys(self.feature_dir(d, fs) for _, r, _ in entries
                                           for fs in self.representations[r]["features"])),
        }

    def figure3_args(self) -> str:
        """``srbp figure3`` arguments: index, per drawn name its features and matrix (the
        pose distances of the ``.unordered`` names minimised over the people's orders)."""
        d = self.figure3.dataset
        entries = self._figure3_entries()
        feats = " ".join(
            shlex.quote(f"{n}=" + ",".join(f"{self.feature_dir(d, fs)}/*.parquet"
                                           for fs in self.representations[r]["features"]))
            for n, r, _ in entries)
        mats = " ".join(shlex.quote(f"{n}={self.matrix_dir(d, r, people=p)}")
                        for n, r, p in entries)
        args = (f"--index {shlex.quote(self.index_file(d))} --fig3-features {feats} "
                f"--fig3-matrices {mats}")
        unordered = [n for n, _, p in entries if p == "unordered"]
        if unordered:
            args += " --fig3-unordered " + " ".join(shlex.quote(n) for n in unordered)
        return args

    def main_matrices(self, dataset: str) -> list[str]:
        """The matrix folders of the main representations under ``dataset``'s protocols
        (per-fold ones left out): what a dataset that is not evaluated still gets."""
        out: list[str] = []
        for e in self.main:
            for r in self.evaluations[e].reps:
                for p in self.protocols(dataset):
                    m = self.matrix_dir(dataset, r, people=p)
                    if not self.is_foldwise(r) and m not in out:
                        out.append(m)
        return out

    def main_feature_sets(self) -> list[str]:
        """The feature sets of the main representations (in order, once)."""
        return list(dict.fromkeys(f for e in self.main for r in self.evaluations[e].reps
                                  for f in self.representations[r]["features"]))

    def all_outputs(self) -> list[str]:
        """Targets of the default rule: the summary, every index and every evaluation; for a
        dataset that is not evaluated, the main representations' matrices (labelled) or
        features (unlabelled)."""
        out = [f"{self.results}/report/summary.md"]
        for name in self.datasets:
            if not self.datasets[name].groups and not self.datasets[name].labelled:
                continue  # an empty inbox: nothing arrived yet (logged)
            out.append(self.index_file(name))
            out += [self.eval_file(name, e, "metrics") for e in self.evaluations_of(name)]
            if self.evaluated(name):
                continue
            if self.datasets[name].labelled:
                out += self.main_matrices(name)
            else:
                out += [self.feature_dir(name, f) for f in self.main_feature_sets()]
        out += [self.preregistered_file(d) for d in self.preregistered_datasets()]
        out += self.model_outputs()
        out += self.query_outputs()
        return out


# ---------------------------------------------------------------------------- building it
def _datasets(config: Mapping[str, Any]):
    active: dict[str, DatasetPlan] = {}
    skipped: list[SkippedDataset] = []
    warnings: list[str] = []
    for name, entry in (config.get("datasets") or {}).items():
        entry = dict(entry or {})
        spec = DatasetSpec.from_dict(name, entry)
        if not entry.get("enabled", True):
            skipped.append(SkippedDataset(name, "enabled: false", disabled=True))
            continue
        kind = kind_of(spec.kind)
        # the schema's defaults (as Snakemake's validation sets them for the other keys)
        for key, prop in kind.schema()["properties"].items():
            if "default" in prop:
                entry.setdefault(key, prop["default"])
        why = kind.unavailable(spec)
        if why is not None:
            skipped.append(SkippedDataset(name, why))
            warnings.append(f"dataset {name!r} is not used: {why}")
            continue
        groups = tuple(spec.groups())
        active[name] = DatasetPlan(name=name, kind=spec.kind, spec=spec, entry=_frozen(entry),
                                   groups=groups, not_evaluated=_not_evaluated(spec, groups))
    if not active:
        raise ConfigError("no dataset is enabled in the configuration")
    if all(kind_of(d.kind).embedded for d in active.values()):
        warnings.append(
            f"this run uses the embedded {', '.join(active)} dataset only (no real data "
            "configured); to add SBU, download its release and set datasets.sbu.root in "
            "config/config.yaml (see README)")
    return active, tuple(skipped), tuple(warnings)


def _not_evaluated(spec: DatasetSpec, groups: tuple[str, ...]) -> str | None:
    """Why ``spec`` cannot be evaluated, or ``None``: unlabelled, or (when its kind lists the
    classes of its groups before ingest) no class in two or more folds, or one class only."""
    if not spec.labelled:
        return ("unlabelled (labelled: false): ingested and featurised, answered against the "
                "labelled datasets' models, not evaluated")
    labels = spec.group_labels()
    if labels is None:  # only the ingest can tell
        return None
    folds = spec.fold_map()
    where: dict[str, set[int]] = {}
    for g in groups:
        if folds.get(g) is not None:
            for c in labels.get(g, ()):
                where.setdefault(c, set()).add(folds[g])
    n_groups = sum(folds.get(g) is not None for g in groups)
    if len(where) < 2:
        return (f"fewer than two classes in its {n_groups} group(s) with a fold: no "
                "classification")
    if not any(len(f) >= 2 for f in where.values()):
        return (f"no class is in two or more folds ({n_groups} groups with a fold, "
                f"{len(where)} classes, each class in one fold): cross-group classification "
                "is impossible")
    return None


def _plain(rep: Mapping[str, Any]) -> tuple:
    """A representation's definition up to defaults (no scales, all transforms none, fixed)."""
    transforms = rep.get("transforms")
    return (tuple(rep["features"]), tuple(rep.get("scales") or ()),
            tuple(transforms) if transforms and set(transforms) != {"none"} else (),
            rep.get("weights", "fixed"))


def _step_sweep(config, features, reps):
    """Add the feature sets and representations of the step sweep; step -> representation.

    A sweep point whose feature set equals a configured one reuses it, and one whose
    representation equals a configured one is that representation (no duplicate jobs).
    """
    sweeps = config.get("sweeps") or {}
    steps = sweeps.get("step") or []
    base_rep = sweeps.get("step_representation") or DEFAULTS["step_representation"]
    base_fs = sweeps.get("step_feature_set") or DEFAULTS["step_feature_set"]
    if not steps:
        return {}, base_rep
    if base_rep not in reps:
        raise ConfigError(f"sweeps.step_representation: unknown representation {base_rep!r}")
    if base_fs not in reps[base_rep]["features"]:
        raise ConfigError(f"sweeps.step_feature_set: {base_fs!r} is not a feature set of "
                          f"representation {base_rep!r} (sweeps.step_representation)")
    if features.get(base_fs, {}).get("kind") != "srbp":
        raise ConfigError(f"sweeps.step_feature_set: feature set {base_fs!r} has no step "
                          "(only kind srbp samples its bones)")
    by_spec = {json.dumps(v, sort_keys=True): k for k, v in features.items()}
    template = reps[base_rep]
    sweep: dict[float, str] = {}
    for step in steps:
        spec = {**features[base_fs], "step": float(step)}
        key = json.dumps(spec, sort_keys=True)
        fname = by_spec.get(key)
        if fname is None:
            fname = f"{base_fs}_{step_name(step)}"
            if fname in features:
                raise ConfigError(f"feature set {fname!r} is the name the step sweep gives its "
                                  f"{step} m point; rename it")
            features[fname] = spec
            by_spec[key] = fname
        rep = {"features": [fname if f == base_fs else f for f in template["features"]]}
        for k in ("scales", "transforms"):
            if template.get(k) is not None:
                rep[k] = list(template[k])
        if template.get("weights", "fixed") != "fixed":
            rep["weights"] = template["weights"]
        rname = next((k for k, v in reps.items() if _plain(v) == _plain(rep)), None)
        if rname is None:
            rname = f"{base_rep}_{step_name(step)}"
            if rname in reps:
                raise ConfigError(f"representation {rname!r} is the name the step sweep gives "
                                  f"its {step} m point; rename it")
            reps[rname] = rep
        sweep[float(step)] = rname
    return sweep, base_rep


def _check_representations(features, reps) -> None:
    for rname, rep in reps.items():
        for f in rep["features"]:
            if f not in features:
                raise ConfigError(f"representation {rname!r} names unknown feature set {f!r}")
        for key in ("scales", "transforms"):
            if rep.get(key) is not None and len(rep[key]) != len(rep["features"]):
                raise ConfigError(f"representation {rname!r}: {len(rep[key])} {key} for "
                                  f"{len(rep['features'])} feature sets")
        if rep.get("weights") == "train" and rep.get("scales") is not None:
            raise ConfigError(f"representation {rname!r}: `scales` cannot be combined with "
                              "`weights: train` (the weights fitted per fold replace the scales)")


def _evaluations(config, reps, step_sweep, dtw_window, unordered=False
                 ) -> dict[str, Evaluation]:
    cfg = config["evaluation"]
    sweeps = config.get("sweeps") or {}
    ev: dict[str, dict[str, Any]] = {rep: {"reps": (rep,)} for rep in reps}
    for name, members in (cfg.get("combinations") or {}).items():
        if name in ev:
            raise ConfigError(f"combination {name!r} has the name of a representation; rename it")
        for rep in members:
            if rep not in reps:
                raise ConfigError(f"combination {name!r} names unknown representation {rep!r}")
        ev[name] = {"reps": tuple(members)}
    for step, rep in step_sweep.items():
        ev[rep]["step"] = step
    for name in cfg["main"]:
        if name not in ev:
            raise ConfigError(f"evaluation.main names unknown representation {name!r}")
    for name in cfg["main"]:
        for c in sweeps.get("C") or []:
            ev[f"{name}.C{c:g}"] = {"reps": ev[name]["reps"], "C": float(c), "sweep": "C",
                                    "point": f"C{c:g}"}
        for w in sweeps.get("window") or []:
            if w != dtw_window:
                ev[f"{name}.w{w}"] = {"reps": ev[name]["reps"], "window": int(w),
                                      "sweep": "window", "point": f"w{w}"}
    out = {name: Evaluation(name=name, **v) for name, v in ev.items()}
    for e in out.values():
        if sum(reps[r].get("weights", "fixed") == "train" for r in e.reps) > 1:
            raise ConfigError(f"evaluation {e.name!r}: at most one per-fold representation "
                              "(weights: train) can be joined")
    if unordered:
        for e in list(out.values()):
            twin = unordered_twin(e)
            if twin in out:
                raise ConfigError(f"evaluation {twin!r} is the name of the people-unordered "
                                  f"twin of {e.name!r}; rename it")
            out[twin] = replace(e, name=twin, people="unordered")
    return out


def unordered_twin(e: Evaluation) -> str:
    """The name of ``e``'s people-unordered twin: :data:`UNORDERED` after the base name
    (``jd`` -> ``jd.unordered``, ``jd.C0.1`` -> ``jd.unordered.C0.1``)."""
    if e.point is not None:
        return f"{e.name.removesuffix('.' + e.point)}{UNORDERED}.{e.point}"
    return e.name + UNORDERED


def _preregistered(config, evaluations, datasets) -> Mapping[str, Any] | None:
    """``evaluation.preregistered`` checked: its candidates exist and were run (with C by
    inner CV) under its protocol, its classifiers are configured."""
    pre = (config["evaluation"] or {}).get("preregistered")
    if not pre:
        return None
    people = pre.get("people", "unordered")
    names = []
    for e in pre["evaluations"]:
        if e not in evaluations or evaluations[e].people != "ordered":
            raise ConfigError(f"evaluation.preregistered.evaluations: unknown evaluation {e!r}")
        if evaluations[e].C is not None:
            raise ConfigError(f"evaluation.preregistered.evaluations: {e!r} has a fixed C (no "
                              "inner-CV score to select on)")
        names.append(unordered_twin(evaluations[e]) if people == "unordered" else e)
    for c in pre["classifiers"]:
        if c not in config["evaluation"]["classifiers"]:
            raise ConfigError(f"evaluation.preregistered.classifiers: {c!r} is not among "
                              "evaluation.classifiers")
    if not any(people in d.spec.protocols for d in datasets.values()):
        return None  # no dataset in use runs its protocol
    return _frozen({"people": people, "evaluations": names,
                    "classifiers": list(pre["classifiers"])})


def _figure3(config, datasets, reps) -> Figure3:
    report = config.get("report") or {}
    dataset = report.get("figure3_dataset")
    labelled = [d for d, p in datasets.items() if p.labelled]
    if dataset is None:
        real = [d for d in labelled if not kind_of(datasets[d].kind).embedded]
        dataset = (real or labelled or list(datasets))[0]
    elif dataset not in datasets:
        raise ConfigError(f"report.figure3_dataset: dataset {dataset!r} is not in use "
                          f"(in use: {', '.join(datasets)})")
    elif not datasets[dataset].labelled:
        raise ConfigError(f"report.figure3_dataset: dataset {dataset!r} is unlabelled "
                          "(labelled: false); Figure 3 compares classes")
    names = report.get("figure3_representations")
    if names is None:
        names = [r for r in DEFAULTS["figure3_representations"] if r in reps]
    if not labelled:  # no classes to compare
        names = []
    for r in names:
        if r not in reps:
            raise ConfigError(f"report.figure3_representations: unknown representation {r!r}")
        if reps[r].get("weights", "fixed") == "train":
            raise ConfigError(f"report.figure3_representations: {r!r} has per-fold matrices "
                              "(weights: train); Figure 3 needs one matrix")
    return Figure3(dataset=dataset, representations=tuple(dict.fromkeys(names)),
                   unordered="unordered" in datasets[dataset].spec.protocols)


def _topology_of(d: DatasetPlan) -> tuple[str, str]:
    """``(name, digest)`` of the skeleton of the frames ``d``'s ingest writes."""
    from srbp.topology import load

    topo = d.spec.kind_impl.frames_topology(d.spec) or load("kinect15")
    return topo.name, topo.digest


def _inbox(config, plan: Plan) -> tuple[dict[str, tuple[str, ...]], dict[str, str], list[str]]:
    """The inbox (unlabelled dataset -> libraries), each library's model, warnings.

    A library is an evaluated (labelled) dataset with models whose frames have the inbox's
    skeleton (same topology: e.g. both ``kinect15``, directly or by ``map_to``); an inbox
    whose skeleton no library has is a :class:`ConfigError`.
    """
    cfg = config.get("inbox") or {}
    wanted = cfg.get("libraries")
    with_models = [d for d in plan.datasets if plan.model_names(d)]
    for lib in wanted or []:
        if lib not in with_models:
            raise ConfigError(f"inbox.libraries: {lib!r} is not a dataset in use with models "
                              f"(those with models: {', '.join(with_models) or 'none'})")
    libraries = with_models if wanted is None else list(wanted)
    models: dict[str, str] = {}
    for lib in libraries:
        names = plan.model_names(lib)
        model = cfg.get("model") or ("selected" if "selected" in names else names[0])
        if model not in names:
            raise ConfigError(f"inbox.model: {model!r} is not a model of dataset {lib!r} "
                              f"({', '.join(names)})")
        models[lib] = model
    inbox: dict[str, tuple[str, ...]] = {}
    warnings: list[str] = []
    for name, d in plan.datasets.items():
        if d.labelled:
            continue
        if not d.groups:
            warnings.append(f"dataset {name!r} (unlabelled) has no captures yet")
            continue
        if not libraries:
            warnings.append(f"dataset {name!r} (unlabelled) is answered against no library: "
                            "no labelled dataset with models is in use")
            continue
        topo = _topology_of(d)
        fit = tuple(lib for lib in libraries if _topology_of(plan.datasets[lib]) == topo)
        if not fit:
            have = ", ".join(f"{lib}: {_topology_of(plan.datasets[lib])[0]}" for lib in libraries)
            raise ConfigError(
                f"datasets.{name}: its frames' skeleton {topo[0]!r} is not that of any library "
                f"dataset ({have}); set datasets.{name}.map_to to the library's topology (the "
                "query computes the library's features on the inbox's joints)")
        for lib in libraries:
            if lib not in fit:
                theirs = _topology_of(plan.datasets[lib])[0]
                warnings.append(f"dataset {name!r} is not answered against {lib!r}: other "
                                f"skeleton ({topo[0]} against {theirs})")
        inbox[name] = fit
    return inbox, models, warnings


def _code(kinds) -> CodeDigests:
    return CodeDigests(
        ingest=_frozen({k: digests.code_digest((*digests.INGEST_COMMON, *kind_of(k).sources))
                        for k in kinds}),
        features=_frozen({k: digests.code_digest((*digests.FEATURE_COMMON, *files))
                          for k, files in digests.FEATURE_KIND_FILES.items()}),
        dtw=digests.code_digest(digests.DTW_FILES),
        evaluate=digests.code_digest(digests.EVALUATE_FILES),
        report=digests.code_digest(digests.REPORT_FILES),
        models=digests.code_digest(digests.MODEL_FILES),
        query=digests.code_digest(digests.QUERY_FILES),
    )


def build_plan(config: Mapping[str, Any]) -> Plan:
    """The plan of a validated configuration (see ``workflow/schemas/config.schema.yaml``).

    Lists the capture groups of every dataset in use (SBU: its set folders). Raises a one-line
    :class:`~srbp.errors.ConfigError` naming the key for a collision, an unknown reference or a
    combination that does not fit.
    """
    datasets, skipped, warnings = _datasets(config)
    features = {k: dict(v) for k, v in config["features"].items()}
    reps = {k: dict(v) for k, v in config["representations"].items()}
    step_sweep, step_series = _step_sweep(config, features, reps)
    _check_representations(features, reps)
    dtw = config.get("dtw") or {}
    dtw_window = dtw.get("window")
    unordered = any("unordered" in d.spec.protocols for d in datasets.values())
    evaluations = _evaluations(config, reps, step_sweep, dtw_window, unordered)
    main = tuple(dict.fromkeys(config["evaluation"]["main"]))
    points: dict[str, list[str]] = {}
    points_u: dict[str, list[str]] = {}
    for e, v in evaluations.items():
        if v.point is not None:
            (points_u if v.people == "unordered" else points).setdefault(v.point, []).append(e)
    step_only = tuple(r for r in step_sweep.values() if r not in config["representations"])
    ordered = {e: v for e, v in evaluations.items() if v.people == "ordered"}
    batches = {
        "representations": [e for e, v in ordered.items()
                            if v.sweep is None and e in reps and e not in step_only],
        "combinations": [e for e, v in ordered.items() if v.sweep is None and e not in reps],
    }
    if unordered:
        step_only += tuple(r + UNORDERED for r in step_only)
        batches["representations_unordered"] = [unordered_twin(evaluations[e])
                                                for e in batches["representations"]]
        batches["combinations_unordered"] = [unordered_twin(evaluations[e])
                                             for e in batches["combinations"]]
    plan = Plan(
        results=str(config.get("results", "results")),
        datasets=MappingProxyType(datasets),
        skipped=skipped,
        warnings=warnings,
        features=_frozen(features),
        representations=_frozen(reps),
        step_sweep=MappingProxyType(step_sweep),
        step_series=step_series,
        evaluations=MappingProxyType(evaluations),
        main=main,
        sweep_points=MappingProxyType({p: tuple(es) for p, es in points.items()}),
        step_only=step_only,
        batches=MappingProxyType({b: tuple(es) for b, es in batches.items() if es}),
        selection_candidates=tuple(e for e, v in ordered.items() if v.C is None),
        figure3=_figure3(config, datasets, reps),
        dtw_window=dtw_window,
        dtw_tile_size=(lambda t: t if t == "auto" else int(t))(dtw.get("tile_size", "auto")),
        threads=int(config.get("threads", 1)),
        dask_scheduler=config.get("dask_scheduler"),
        evaluation=_frozen(dict(config["evaluation"])),
        code=_code({d.kind for d in datasets.values()}),
        sweep_points_unordered=MappingProxyType({p: tuple(es) for p, es in points_u.items()}),
        preregistered=_preregistered(config, evaluations, datasets),
    )
    inbox, models, more = _inbox(config, plan)
    return replace(plan, inbox=MappingProxyType(inbox), inbox_models=MappingProxyType(models),
                   inbox_k=int((config.get("inbox") or {}).get("k", 10)),
                   warnings=(*plan.warnings, *more))

