"""Code digests: which package source files key which stage's jobs.

Each rule of the workflow carries the digest of the source files of its stage as a parameter,
so that Snakemake reruns a job whose code changed, and only those jobs. Paths are globs
relative to the installed ``srbp/`` package folder; the digest hashes each file's path
(``srbp/...``) and bytes.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]

#: files every ingest reads or writes with, whatever the dataset kind
INGEST_COMMON = ("datasets/classes.py", "datasets/kind.py", "datasets/registry.py", "frames.py",
                 "ingest.py", "io/*.py", "topology.py", "topologies/*.yaml")
#: files every feature kind shares
FEATURE_COMMON = ("features/__init__.py", "features/extract.py",
                  "features/featuresets.py", "frames.py", "io/*.py", "topology.py")
#: feature kind -> its own files
FEATURE_KIND_FILES = {"rp": ("features/rp.py",), "jd": ("features/jd.py",),
                      "srbp": ("features/points.py", "features/relations.py")}
DTW_FILES = ("dtw/*.py",)
EVALUATE_FILES = ("evaluate/*.py", "dtw/store.py", "io/*.py", "errors.py")
#: srbp report and srbp figure3: the report's code and the metrics files' reader
REPORT_FILES = ("report/*.py", "evaluate/metrics.py")
#: srbp model: the classifier code (the evaluation's), the model format and its specs
MODEL_FILES = (*EVALUATE_FILES, "query/model.py", "query/model_command.py", "query/specs.py",
               "query/training.py", "query/unknown.py")
#: srbp query (the inbox): reading frames, the features, the search, the model's decisions
QUERY_FILES = ("query/*.py", *FEATURE_COMMON, *(f for fs in FEATURE_KIND_FILES.values()
                                                 for f in fs), *DTW_FILES, *EVALUATE_FILES)


def code_digest(parts: Iterable[str], package: Path = PACKAGE) -> str:
    """16 hex digits of SHA-256 over the files matching ``parts`` (globs under ``package``)."""
    h = hashlib.sha256()
    root = package.parent
    for part in parts:
        for path in sorted(package.glob(part)):
            h.update(path.relative_to(root).as_posix().encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]
