# Shared helpers: datasets in use, their groups, code digests that make a code change rerun
# the jobs it affects.

import hashlib
import json
import os
import re
import shlex
from pathlib import Path

from srbp.datasets.registry import DatasetSpec

RESULTS = config["results"]
REPO = Path(workflow.basedir)
# Snakemake's own logger: these messages also go to the run's log in .snakemake/log/
from snakemake.logging import logger as LOG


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
    _why = f"folder {_root!r} does not exist" if _root else f"datasets.{_name}.root is not set"
    LOG.warning(
        f"dataset {_name!r} is not used: {_why}. To add it, download the SBU Kinect "
        f"Interaction release and set datasets.{_name}.root in config/config.yaml (see README)."
    )
if set(DATASETS) == {"synthetic"}:
    LOG.warning(
        "this run uses the embedded synthetic dataset only (no real data configured); to add "
        "SBU, download its release and set datasets.sbu.root in config/config.yaml (see README)"
    )
if not DATASETS:
    raise ValueError("no dataset is enabled in the configuration")

wildcard_constraints:
    dataset="[A-Za-z0-9_]+",
    group="[A-Za-z0-9_.-]+",
    fset="[A-Za-z0-9_]+",
    matrix=r"[A-Za-z0-9_]+(\.w[0-9]+)?",
    evaluation=r"[A-Za-z0-9_+]+(\.[A-Za-z0-9.]+)?",
    point=r"C[0-9.e+-]+|w[0-9]+",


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
            if fname in features:
                raise ValueError(f"feature set {fname!r} is the name the step sweep gives its "
                                 f"{step} m point; rename it")
            features[fname] = spec
            by_spec[key] = fname
        rep_feats = ["rp", fname] if "rp" in features else [fname]
        rname = next((k for k, v in reps.items() if v["features"] == rep_feats
                      and not v.get("scales") and v.get("weights", "fixed") == "fixed"
                      and set(v.get("transforms") or ["none"]) == {"none"}), None)
        if rname is None:
            rname = f"srbp_paper_{_step_name(step)}"
            if rname in reps:
                raise ValueError(f"representation {rname!r} is the name the step sweep gives "
                                 f"its {step} m point; rename it")
            reps[rname] = {"features": rep_feats}
        sweep[float(step)] = rname
    for rname, rep in reps.items():
        for f in rep["features"]:
            if f not in features:
                raise ValueError(f"representation {rname!r} names unknown feature set {f!r}")
        for key in ("scales", "transforms"):
            if rep.get(key) is not None and len(rep[key]) != len(rep["features"]):
                raise ValueError(f"representation {rname!r}: {len(rep[key])} {key} for "
                                 f"{len(rep['features'])} feature sets")
        if rep.get("weights") == "train" and rep.get("scales") is not None:
            raise ValueError(f"representation {rname!r}: `scales` cannot be combined with "
                             "`weights: train` (the weights fitted per fold replace the scales)")
    return features, reps, sweep


FEATURES, REPRESENTATIONS, STEP_SWEEP = _features_and_representations()
_FEATURE_COMMON = ("features/__init__.py", "features/_names.py", "features/extract.py",
                   "features/featuresets.py", "frames.py", "io/*.py", "topology.py")
_FEATURE_KIND_FILES = {"rp": ("features/rp.py",), "jd": ("features/jd.py",),
                       "srbp": ("features/points.py", "features/relations.py")}
FEATURE_CODE = {kind: code_digest(*_FEATURE_COMMON, *files)
                for kind, files in _FEATURE_KIND_FILES.items()}
DTW_CODE = code_digest("dtw/*.py")


def feature_dir(dataset, fset):
    """Folder of a feature set's per-group files (the output of one features job)."""
    return f"{RESULTS}/features/{dataset}/{fset}"


# ---------------------------------------------------------------- DTW matrices
DTW_WINDOW = config["dtw"].get("window")


def is_foldwise(rep):
    """A representation whose block weights are fitted per fold (one matrix per fold)."""
    return REPRESENTATIONS[rep].get("weights", "fixed") == "train"


def matrix_dir(dataset, rep, window=None):
    """Output folder of a representation's matrix (per-fold matrices live under dtw_folds/)."""
    stage = "dtw_folds" if is_foldwise(rep) else "dtw"
    return f"{RESULTS}/{stage}/{dataset}/{matrix_name(rep, window)}"


def matrix_name(rep, window=None):
    """Folder name of a matrix: the representation, plus `.w<window>` off the default window."""
    return rep if window in (None, DTW_WINDOW) else f"{rep}.w{window}"


def split_matrix(name):
    """`jd.w6` -> ('jd', 6); `jd` -> ('jd', the configured default window)."""
    rep, _, window = name.partition(".w")
    return rep, int(window) if window else DTW_WINDOW


def dtw_inputs(wildcards):
    rep, _ = split_matrix(wildcards.matrix)
    return {
        f"block{k}": feature_dir(wildcards.dataset, fset)
        for k, fset in enumerate(REPRESENTATIONS[rep]["features"])
    }


def dtw_feature_args(wildcards, input):
    rep, _ = split_matrix(wildcards.matrix)
    return " ".join(
        f"--features {input[f'block{k}']}/*.parquet"
        for k in range(len(REPRESENTATIONS[rep]["features"]))
    )


def dtw_options(wildcards):
    rep, window = split_matrix(wildcards.matrix)
    scales = REPRESENTATIONS[rep].get("scales")
    opts = f"--name {rep}"
    if scales:
        opts += " --scales " + " ".join(str(s) for s in scales)
    transforms = REPRESENTATIONS[rep].get("transforms")
    if transforms and set(transforms) != {"none"}:
        opts += " --transforms " + " ".join(transforms)
    if window:
        opts += f" --window {window}"
    return opts


# ---------------------------------------------------------------- evaluations
def _evaluations():
    """Evaluation name -> what it evaluates.

    `reps`: representations joined in distance space; `window`: DTW window; `C`: fixed C
    (None = inner-CV choice from the grid); `step`: the sampling step of a step-sweep point;
    `point`: the C / window sweep point it belongs to (`C0.1`, `w3`).
    """
    ev = {rep: {"reps": [rep]} for rep in REPRESENTATIONS}
    for name, reps in config["evaluation"].get("combinations", {}).items():
        if name in ev:
            raise ValueError(f"combination {name!r} has the name of a representation; rename it")
        for rep in reps:
            if rep not in REPRESENTATIONS:
                raise ValueError(f"combination {name!r} names unknown representation {rep!r}")
        ev[name] = {"reps": list(reps)}
    for step, rep in STEP_SWEEP.items():
        ev[rep]["step"] = step
    for name in config["evaluation"]["main"]:
        if name not in ev:
            raise ValueError(f"evaluation.main names unknown representation {name!r}")
    for name in config["evaluation"]["main"]:
        for c in config["sweeps"].get("C", []):
            ev[f"{name}.C{c:g}"] = {"reps": ev[name]["reps"], "C": float(c), "sweep": "C",
                                    "point": f"C{c:g}"}
        for w in config["sweeps"].get("window", []):
            if w != DTW_WINDOW:
                ev[f"{name}.w{w}"] = {"reps": ev[name]["reps"], "window": int(w),
                                      "sweep": "window", "point": f"w{w}"}
    return ev


EVALUATIONS = _evaluations()
MAIN = list(dict.fromkeys(config["evaluation"]["main"]))
#: C and window sweep points -> their evaluations (every main representation at that point);
#: one job per point (rule evaluate_sweep)
SWEEP_POINTS = {}
for _e, _v in EVALUATIONS.items():
    if "point" in _v:
        SWEEP_POINTS.setdefault(_v["point"], []).append(_e)
#: representations that exist only as points of the step sweep: one evaluate job each, so a
#: new step value runs only its own chain
STEP_ONLY = [r for r in STEP_SWEEP.values() if r not in config["representations"]]
#: the other evaluations with C chosen by inner CV run in two jobs per dataset (rules
#: evaluate_representations, evaluate_combinations): one scikit-learn start-up (about 1 s)
#: for each batch instead of each evaluation; a new representation or combination reruns its
#: batch
BATCHES = {
    "representations": [e for e, v in EVALUATIONS.items()
                        if "sweep" not in v and e in REPRESENTATIONS and e not in STEP_ONLY],
    "combinations": [e for e, v in EVALUATIONS.items()
                     if "sweep" not in v and e not in REPRESENTATIONS],
}
BATCHES = {b: names for b, names in BATCHES.items() if names}
#: `evaluate` rule's evaluations (a regex matching exactly them; none: matches nothing)
SINGLE_EVALUATIONS = "|".join(re.escape(e) for e in STEP_ONLY) or "(?!)"
#: candidates of the nested selection: every evaluation whose C is chosen by inner CV
SELECTION_CANDIDATES = [e for e, v in EVALUATIONS.items() if v.get("C") is None]
#: name of the Figure 2 line (the step sweep evaluates the paper's representation)
STEP_SERIES = "srbp_paper"
EVAL_CODE = code_digest("evaluate/*.py", "dtw/store.py", "io/*.py", "errors.py")
REPORT_CODE = code_digest("report/*.py")


def _eval_matrices(dataset, evaluation):
    """(shared matrix folders, per-fold matrix folder or None) of one evaluation."""
    ev = EVALUATIONS[evaluation]
    shared = [matrix_dir(dataset, r, ev.get("window")) for r in ev["reps"] if not is_foldwise(r)]
    folds = [matrix_dir(dataset, r, ev.get("window")) for r in ev["reps"] if is_foldwise(r)]
    if len(folds) > 1:
        raise ValueError(f"{evaluation}: at most one per-fold representation")
    return shared, (folds[0] if folds else None)


def eval_inputs(wildcards):
    return many_inputs(wildcards.dataset, [wildcards.evaluation])


def eval_matrix_args(wildcards, input):
    """`--matrix` for shared matrices, `--fold-matrices` for a per-fold one."""
    shared, folds = _eval_matrices(wildcards.dataset, wildcards.evaluation)
    args = f"--matrix {' '.join(shared)}" if shared else ""
    return args + (f" --fold-matrices {folds}" if folds else "")


def _options(ev):
    """`srbp evaluate` options of an evaluation (shared by every evaluation of a sweep point)."""
    cfg = config["evaluation"]
    opts = "--classifiers " + " ".join(cfg["classifiers"])
    if ev.get("C") is not None:
        opts += f" --C {ev['C']} --C-select fixed"
    else:
        opts += " --C-grid " + " ".join(str(c) for c in cfg["C_grid"]) + " --C-select inner_cv"
    if "svm_rbf_dtw" in cfg["classifiers"]:
        opts += " --sigma-grid " + " ".join(str(s) for s in cfg.get("sigma_grid", [1]))
    if ev.get("step") is not None:
        opts += f" --step {ev['step']} --tag series={STEP_SERIES}"
    if ev.get("window") is not None:
        opts += f" --tag window={ev['window']}"
    return opts


def eval_options(wildcards):
    return _options(EVALUATIONS[wildcards.evaluation])


def sweep_outputs(kind):
    """Output pattern of a sweep-point job: `kind` of every main representation at {point}."""
    return [eval_file("{dataset}", f"{name}.{{point}}", kind) for name in MAIN]


def batch_outputs(batch, kind):
    """Output pattern of a batch job: `kind` of every evaluation of BATCHES[batch]."""
    return [eval_file("{dataset}", e, kind) for e in BATCHES[batch]]


def many_inputs(dataset, evaluations):
    """Index and every matrix folder (once) that the evaluations read."""
    mats = []
    for e in evaluations:
        shared, folds = _eval_matrices(dataset, e)
        mats += [m for m in shared + ([folds] if folds else []) if m not in mats]
    return {"index": f"{RESULTS}/index/{dataset}.parquet", "matrices": mats}


def many_json(dataset, evaluations):
    """`--many` JSON (shell-quoted): one entry per evaluation, with its own step tags."""
    items = []
    for e in evaluations:
        shared, folds = _eval_matrices(dataset, e)
        item = {"name": e, "matrix": shared,
                "out_predictions": eval_file(dataset, e, "predictions"),
                "out_metrics": eval_file(dataset, e, "metrics")}
        if folds:
            item["fold_matrices"] = folds
        if EVALUATIONS[e].get("step") is not None:
            item["step"] = EVALUATIONS[e]["step"]
            item["tags"] = {"series": STEP_SERIES}
        items.append(item)
    return shlex.quote(json.dumps(items, sort_keys=True))


def sweep_inputs(wildcards):
    return many_inputs(wildcards.dataset, SWEEP_POINTS[wildcards.point])


def sweep_many(wildcards):
    return many_json(wildcards.dataset, SWEEP_POINTS[wildcards.point])


def sweep_options(wildcards):
    return _options(EVALUATIONS[SWEEP_POINTS[wildcards.point][0]])


def eval_file(dataset, evaluation, kind):
    name = {"metrics": "metrics.json", "predictions": "predictions.parquet"}[kind]
    return f"{RESULTS}/eval/{dataset}/{evaluation}/{name}"


# ---------------------------------------------------------------- report
def report_inputs(wildcards=None):
    table = [e for e, v in EVALUATIONS.items() if "sweep" not in v]
    return {
        "metrics": [eval_file(d, e, "metrics") for d in DATASETS for e in table]
        + [f"{RESULTS}/eval/{d}/selected.json" for d in DATASETS],
        "predictions": [eval_file(d, e, "predictions") for d in DATASETS for e in table],
        "param_sweep": [eval_file(d, e, "metrics") for d in DATASETS
                        for e, v in EVALUATIONS.items() if "sweep" in v],
        "sweep": [eval_file(d, r, "metrics")
                  for d in DATASETS for r in STEP_SWEEP.values()],
        "figure3": [FIGURE3_RATIOS] if FIGURE3_REPS else [],
    }


def figure3_inputs(wildcards=None):
    return {
        "index": f"{RESULTS}/index/{FIGURE3_DATASET}.parquet",
        "matrices": [matrix_dir(FIGURE3_DATASET, r) for r in FIGURE3_REPS],
        "features": [feature_dir(FIGURE3_DATASET, fs) for r in FIGURE3_REPS
                     for fs in REPRESENTATIONS[r]["features"]],
    }


FIGURE3_DATASET = config.get("report", {}).get("figure3_dataset") or (
    "sbu" if "sbu" in DATASETS else next(iter(DATASETS))
)
FIGURE3_REPS = [r for r in ("jd", "srbp_body", "srbp_limb") if r in REPRESENTATIONS]
FIGURE3_RATIOS = f"{RESULTS}/report/figure3_ratios.json"


def figure3_args(wildcards, input):
    d = FIGURE3_DATASET
    feats = " ".join(
        f"{r}=" + ",".join(f"'{feature_dir(d, fs)}/*.parquet'"
                           for fs in REPRESENTATIONS[r]["features"])
        for r in FIGURE3_REPS
    )
    mats = " ".join(f"{r}={m}" for r, m in zip(FIGURE3_REPS, input.matrices, strict=True))
    return f"--index {input.index} --fig3-features {feats} --fig3-matrices {mats}"


def scheduler_arg():
    return f"--scheduler {config['dask_scheduler']}" if config.get("dask_scheduler") else ""


#: settings that decide which groups exist or their folds, not what a group holds
_NOT_GROUP_CONTENT = {"synthetic": ("n_sets", "n_participants", "folds", "enabled"),
                      "sbu": ("folds", "enabled")}


def ingest_spec_json(wildcards):
    """The dataset's settings that decide one group's content (the ingest job's parameter)."""
    spec = DATASETS[wildcards.dataset]
    entry = {k: v for k, v in config["datasets"][wildcards.dataset].items()
             if k not in _NOT_GROUP_CONTENT[spec.kind]}
    return json.dumps(entry, sort_keys=True)


def dataset_spec_json(wildcards):
    entry = dict(config["datasets"][wildcards.dataset])
    return json.dumps(entry, sort_keys=True)


def frames_files(dataset):
    return expand(f"{RESULTS}/frames/{dataset}/{{group}}.parquet", group=GROUPS[dataset])


def all_outputs():
    out = [f"{RESULTS}/report/summary.md"]
    for name in DATASETS:
        out.append(f"{RESULTS}/index/{name}.parquet")
        out += [eval_file(name, e, "metrics") for e in EVALUATIONS]
    return out
