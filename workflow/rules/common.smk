# Shared helpers: datasets in use, their groups, code digests that make a code change rerun
# the jobs it affects.

import hashlib
import json
import logging
from pathlib import Path

from srbp.datasets.registry import DatasetSpec

RESULTS = config["results"]
REPO = Path(workflow.basedir)
LOG = logging.getLogger("srbp.workflow")


def _active_datasets():
    """Configured datasets that are usable: synthetic when enabled, SBU when its root exists."""
    active, skipped = {}, []
    for name, entry in config["datasets"].items():
        if not entry.get("enabled", True):
            continue
        spec = DatasetSpec.from_dict(name, entry)
        if spec.kind == "sbu":
            root = entry.get("root")
            if not root or not Path(root).expanduser().is_dir():
                skipped.append((name, root))
                continue
        active[name] = spec
    return active, skipped


DATASETS, _SKIPPED = _active_datasets()
GROUPS = {name: spec.groups() for name, spec in DATASETS.items()}

for _name, _root in _SKIPPED:
    LOG.warning(
        "dataset %r is not used: %s. To add it, download the SBU Kinect Interaction release "
        "and set datasets.%s.root in config/config.yaml (or pass --config with it).",
        _name,
        f"folder {_root!r} does not exist" if _root else "datasets.%s.root is not set" % _name,
        _name,
    )
if set(DATASETS) == {"synthetic"}:
    LOG.warning("this run uses the embedded synthetic dataset only (no real data configured)")
if not DATASETS:
    raise ValueError("no dataset is enabled in the configuration")

wildcard_constraints:
    dataset="[A-Za-z0-9_]+",
    group="[A-Za-z0-9_.-]+",
    fset="[A-Za-z0-9_]+",


def code_digest(*parts):
    """Hash of package source files (paths relative to srbp/, globs allowed)."""
    h = hashlib.sha256()
    for part in parts:
        for path in sorted((REPO / "srbp").glob(part)):
            h.update(path.relative_to(REPO).as_posix().encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


_INGEST_COMMON = ("datasets/classes.py", "datasets/registry.py", "frames.py", "ingest.py",
                  "io/*.py", "topology.py", "topologies/*.yaml")
#: dataset kind -> digest of the code that reads (or generates) and writes its frames
INGEST_CODE = {
    "sbu": code_digest(*_INGEST_COMMON, "datasets/sbu.py"),
    "synthetic": code_digest(*_INGEST_COMMON, "datasets/synthetic*.py", "datasets/sbu.py"),
}


def ingest_code(wildcards):
    return INGEST_CODE[DATASETS[wildcards.dataset].kind]


def dataset_spec_json(wildcards):
    entry = dict(config["datasets"][wildcards.dataset])
    return json.dumps(entry, sort_keys=True)


def frames_files(dataset):
    return expand(f"{RESULTS}/frames/{dataset}/{{group}}.parquet", group=GROUPS[dataset])


def all_outputs():
    out = []
    for name in DATASETS:
        out.append(f"{RESULTS}/index/{name}.parquet")
    return out
