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


# ---------------------------------------------------------------- features and representations
def _step_name(step):
    """0.09 -> '9cm', 0.075 -> '7p5cm' (a wildcard-safe sweep suffix)."""
    return f"{step * 100:g}cm".replace(".", "p")


def _features_and_representations():
    """Configured feature sets and representations, plus those the step sweep needs.

    A sweep point whose feature set equals a configured one reuses it (no duplicate jobs).
    """
    features = {k: dict(v) for k, v in config["features"].items()}
    reps = {k: dict(v) for k, v in config["representations"].items()}
    by_spec = {json.dumps(v, sort_keys=True): k for k, v in features.items()}
    base = dict(features.get("srbp_limb", {"kind": "srbp", "level": "limb", "pairs": "inter"}))
    sweep = {}
    for step in config.get("sweeps", {}).get("step", []):
        spec = {**base, "step": float(step)}
        key = json.dumps(spec, sort_keys=True)
        fname = by_spec.get(key)
        if fname is None:
            fname = f"srbp_limb_{_step_name(step)}"
            features[fname] = spec
            by_spec[key] = fname
        rep_feats = ["rp", fname] if "rp" in features else [fname]
        rname = next((k for k, v in reps.items() if v["features"] == rep_feats
                      and not v.get("scales")), None)
        if rname is None:
            rname = f"srbp_paper_{_step_name(step)}"
            reps[rname] = {"features": rep_feats}
        sweep[float(step)] = rname
    for rname, rep in reps.items():
        for f in rep["features"]:
            if f not in features:
                raise ValueError(f"representation {rname!r} names unknown feature set {f!r}")
    return features, reps, sweep


FEATURES, REPRESENTATIONS, STEP_SWEEP = _features_and_representations()
_FEATURE_COMMON = ("features/__init__.py", "features/_names.py", "features/extract.py",
                   "features/featuresets.py", "frames.py", "io/*.py", "topology.py")
_FEATURE_KIND_FILES = {"rp": ("features/rp.py",), "jd": ("features/jd.py",),
                       "srbp": ("features/points.py", "features/relations.py")}
FEATURE_CODE = {kind: code_digest(*_FEATURE_COMMON, *files)
                for kind, files in _FEATURE_KIND_FILES.items()}
DTW_CODE = code_digest("dtw/*.py")


def feature_files(dataset, fset):
    return expand(f"{RESULTS}/features/{dataset}/{fset}/{{group}}.parquet", group=GROUPS[dataset])


def dtw_inputs(wildcards):
    return {
        f"block{k}": feature_files(wildcards.dataset, fset)
        for k, fset in enumerate(REPRESENTATIONS[wildcards.rep]["features"])
    }


def dtw_feature_args(wildcards, input):
    return " ".join(
        "--features " + " ".join(input[f"block{k}"])
        for k in range(len(REPRESENTATIONS[wildcards.rep]["features"]))
    )


def dtw_scales(wildcards):
    scales = REPRESENTATIONS[wildcards.rep].get("scales")
    return "--scales " + " ".join(str(s) for s in scales) if scales else ""


def scheduler_arg():
    return f"--scheduler {config['dask_scheduler']}" if config.get("dask_scheduler") else ""


def dataset_spec_json(wildcards):
    entry = dict(config["datasets"][wildcards.dataset])
    return json.dumps(entry, sort_keys=True)


def frames_files(dataset):
    return expand(f"{RESULTS}/frames/{dataset}/{{group}}.parquet", group=GROUPS[dataset])


def all_outputs():
    out = []
    for name in DATASETS:
        out.append(f"{RESULTS}/index/{name}.parquet")
        for rep in REPRESENTATIONS:
            out.append(f"{RESULTS}/dtw/{name}/{rep}")
    return out
