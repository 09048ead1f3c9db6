"""The results layout: where every file of a study lives under its results folder.

One :class:`Layout` per results folder; each method gives one kind of path, as a string (the
workflow's rules pass Snakemake wildcard patterns such as ``"{dataset}"`` for the parts, so a
rule's output pattern and the path the plan, ``srbp query`` or ``srbp show`` compute for a
concrete dataset are the same text)::

    <results>/
        frames/<dataset>/<group>.parquet        ingested frames, one file per capture group
        index/<dataset>.parquet                 the dataset's sequence index
        features/<dataset>/<fset>/<group>.parquet
        dtw/<dataset>/<matrix>/                 a DTW matrix (srbp.dtw.store)
        dtw_folds/<dataset>/<matrix>/           per-fold matrices (weights: train)
        eval/<dataset>/<evaluation>/metrics.json, predictions.parquet
        eval/<dataset>/selected.json            nested selection (and selected_preregistered)
        models/<dataset>/<model>/               persisted models (srbp.query.model)
        queries/<dataset>/<library>.parquet     the inbox's answers (srbp query)
        cache/dtw/<dataset>/<matrix>/           reusable copies: DTW tiles,
        cache/features/<dataset>/<fset>/        feature groups,
        cache/queries/<dataset>/<library>.parquet   the inbox's last answers,
        cache/query/<dataset>/                  packed query libraries (srbp.query.library_cache)
        report/                                 Table 1, figures, summary (only the
                                                files of the run that wrote it)
        report/report.html                      Snakemake's HTML report (tasks.py report)
        logs/<stage>/<...>.log                  each job's log
        logs/run.json                           the last run's HTML report command
        benchmarks/<stage>/<...>.tsv            each job's Snakemake benchmark
        .srbp-run.lock                          the run lock (srbp.io.lock)

``Layout("results").features("sbu", "jd")`` is ``"results/features/sbu/jd"``. Parts are
joined with ``/`` as given (no normalisation), so the paths are those a shell command names.

Every study has its own results folder (:func:`results_folder`): the config's ``results:``
when it names one, else ``results/<name>``, where the name is the config's ``name:``, else the
stems of the config files given on the command line after the default ``config/config.yaml``
(``--configfile config/config.yaml config/cmu_pairs.yaml`` -> ``results/cmu_pairs``; two
files -> ``results/a+b``), else ``default`` (``results/default``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

#: file names of an evaluation's outputs, by kind
EVALUATION_FILES = {"metrics": "metrics.json", "predictions": "predictions.parquet"}
#: what the run lock guards (its lock file is ``.srbp-run.lock`` beside it: srbp.io.lock)
RUN_LOCK = "srbp-run"
#: the folder that holds each study's default results folder ``results/<name>``
RESULTS_PARENT = "results"
#: the name of the study of the default config file alone
DEFAULT_NAME = "default"
#: the workflow's own config file (relative to the working folder); not part of a name
DEFAULT_CONFIG = "config/config.yaml"
#: the results folder of the default config file alone
DEFAULT_RESULTS = f"{RESULTS_PARENT}/{DEFAULT_NAME}"
#: the Snakemake HTML report's file name in the report folder
HTML_REPORT = "report.html"


def study_name(configfiles: Sequence[str | os.PathLike], workdir: str | os.PathLike = "."
               ) -> str:
    """The name of the study that ``configfiles`` (Snakemake's ``--configfile`` list, in order)
    configure: their stems joined by ``+``, leaving out ``config/config.yaml`` of ``workdir``
    and repeats; ``default`` when nothing is left. A character outside ``[A-Za-z0-9_.+-]``
    becomes ``_``."""
    default = (Path(workdir) / DEFAULT_CONFIG).resolve()
    stems: list[str] = []
    for f in configfiles:
        path = Path(workdir) / f
        stem = re.sub(r"[^A-Za-z0-9_.+-]", "_", path.stem)
        if path.resolve() != default and stem not in stems:
            stems.append(stem)
    return "+".join(stems) or DEFAULT_NAME


def results_folder(config: Mapping[str, object], configfiles: Sequence[str | os.PathLike] = (),
                   workdir: str | os.PathLike = ".") -> str:
    """The study's results folder: ``config["results"]`` when set, else
    ``results/<config["name"]>``, else ``results/<study_name(configfiles)>``."""
    if config.get("results"):
        return str(config["results"])
    name = config.get("name") or study_name(configfiles, workdir)
    return f"{RESULTS_PARENT}/{name}"


@dataclass(frozen=True)
class Layout:
    """The paths under one results folder ``root`` (see the module docstring)."""

    root: str

    def _join(self, *parts: str) -> str:
        return "/".join((str(self.root), *parts))

    # ------------------------------------------------------------------ ingest
    def frames(self, dataset: str, group: str) -> str:
        """Frames file of one capture group."""
        return self._join("frames", dataset, f"{group}.parquet")

    def index(self, dataset: str) -> str:
        """The dataset's sequence index."""
        return self._join("index", f"{dataset}.parquet")

    # ------------------------------------------------------------------ features and DTW
    def feature_sets(self, dataset: str) -> str:
        """Folder of the dataset's feature-set folders."""
        return self._join("features", dataset)

    def features(self, dataset: str, fset: str) -> str:
        """Folder of a feature set's per-group files."""
        return self._join("features", dataset, fset)

    def feature_file(self, dataset: str, fset: str, group: str) -> str:
        """One group's file of a feature set."""
        return f"{self.features(dataset, fset)}/{group}.parquet"

    def matrix(self, dataset: str, name: str, foldwise: bool = False) -> str:
        """Folder of a DTW matrix named ``name`` (``jd``, ``jd.unordered.w3``); ``foldwise``:
        the per-fold matrices of a representation with ``weights: train``."""
        return self._join("dtw_folds" if foldwise else "dtw", dataset, name)

    # ------------------------------------------------------------------ evaluations
    def evaluation(self, dataset: str, evaluation: str, kind: str) -> str:
        """``kind`` (``metrics`` or ``predictions``) of one evaluation."""
        return self._join("eval", dataset, evaluation, EVALUATION_FILES[kind])

    def selection(self, dataset: str, name: str) -> str:
        """A nested selection's file (``selected``, ``selected_preregistered``)."""
        return self._join("eval", dataset, f"{name}.json")

    # ------------------------------------------------------------------ models and queries
    def models(self, dataset: str) -> str:
        """Folder of the dataset's model folders."""
        return self._join("models", dataset)

    def model(self, dataset: str, model: str) -> str:
        """Folder of one persisted model."""
        return self._join("models", dataset, model)

    def queries(self) -> str:
        """Folder of the inbox's answers."""
        return self._join("queries")

    def answers(self, dataset: str, library: str) -> str:
        """Answers of the unlabelled ``dataset``'s captures against ``library``."""
        return self._join("queries", dataset, f"{library}.parquet")

    # ------------------------------------------------------------------ caches
    def dtw_cache(self, dataset: str, matrix: str) -> str:
        """Reusable DTW tiles of a matrix (``srbp dtw --cache``)."""
        return self._join("cache", "dtw", dataset, matrix)

    def features_cache(self, dataset: str, fset: str) -> str:
        """Reusable groups of a feature set (``srbp features --cache``)."""
        return self._join("cache", "features", dataset, fset)

    def answers_copy(self, dataset: str, library: str) -> str:
        """The kept copy of the inbox's last answers (``srbp query --previous``)."""
        return self._join("cache", "queries", dataset, f"{library}.parquet")

    def library_cache(self, dataset: str) -> str:
        """Folder of the packed query libraries of ``dataset``."""
        return self._join("cache", "query", dataset)

    # ------------------------------------------------------------------ report, logs, lock
    def report_dir(self) -> str:
        """Folder of the report's files."""
        return self._join("report")

    def report(self, name: str) -> str:
        """One report file (``summary.md``, ``table1.csv``, ``figure3_ratios.json``, ...)."""
        return self._join("report", name)

    def html_report(self) -> str:
        """Snakemake's HTML report of the study (``snakemake --report``, ``tasks.py report``)."""
        return self._join("report", HTML_REPORT)

    def run_record(self) -> str:
        """The last run's record: the command that builds its HTML report (srbp.runargs)."""
        return self._join("logs", "run.json")

    def logs(self) -> str:
        """Folder of the job logs."""
        return self._join("logs")

    def log(self, stage: str, *parts: str) -> str:
        """Log of a job of ``stage``: ``logs/<stage>/<parts joined by />.log``."""
        return self._join("logs", stage, *parts[:-1], f"{parts[-1]}.log")

    def benchmarks(self) -> str:
        """Folder of the jobs' Snakemake benchmarks."""
        return self._join("benchmarks")

    def benchmark(self, stage: str, *parts: str) -> str:
        """Benchmark of a job of ``stage``: ``benchmarks/<stage>/<parts joined by />.tsv``."""
        return self._join("benchmarks", stage, *parts[:-1], f"{parts[-1]}.tsv")

    def run_lock(self) -> str:
        """What the run's lock guards (:func:`srbp.io.lock.results_lock_target`)."""
        return self._join(RUN_LOCK)
