"""SRBP variants on the real SBU release: where does the gap to the paper's Table 1 come from?

Runs the real ``srbp`` CLI (ingest, index, features, dtw, evaluate, select) in a scratch folder
on variants the paper's text leaves open, prints one line per evaluation and writes every
figure to ``benchmarks/results/srbp_variants.json``:

    python benchmarks/srbp_variants.py [--sbu ../shared/data/sbu_clean] [--work /tmp/srbp_variants]

Variants (see ``workflow/report/notes.md`` for the discussion):

* block balance of the per-frame join RP + SRBP limb (``srbp dtw --scales 1 s``), and each block
  scaled to unit mean frame norm or to unit total variance (one global constant per block,
  computed from the features of all sequences without labels);
* SRBP limb pairs ``all`` (inter + intra) instead of ``inter``;
* SRBP computed on the release's raw normalised coordinates (x, y in [0, 1], z in [0, 7.8125])
  instead of metres: the frames are converted back with the inverse of the release's formula;
* conn's distance floor at 1 cm / 2 cm instead of 1 mm (a monkeypatch of
  ``srbp.features.relations.MIN_EDGE_M`` in the ``srbp features`` process; the repository's
  code is unchanged);
* DTW window, fixed C against inner-CV C;
* per-frame join against distance-space join of RP and SRBP limb (``srbp evaluate --matrix
  A B``), and distance-space combinations with JD.

Also: the heavy-tail statistics of SRBP limb per class, and the nested selection
(``srbp select``) over fixed candidate sets. Test-fold accuracies of single variants are
evidence, not results: only the nested selection is an honest headline figure.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
C_GRID = ["0.01", "0.1", "1", "10", "100"]
CLASSIFIERS = ["svm_linear", "nn1", "svm_rbf_dtw"]
STEPS = (0.03, 0.05, 0.07, 0.11, 0.13, 0.15)
SRBP_LIMB = {"kind": "srbp", "level": "limb", "pairs": "inter", "step": 0.09}

# feature set -> (spec, frames variant "m" | "raw", conn floor in metres or None)
FEATURES: dict[str, tuple[dict, str, float | None]] = {
    "rp": ({"kind": "rp"}, "m", None),
    "jd": ({"kind": "jd"}, "m", None),
    "srbp_limb": (SRBP_LIMB, "m", None),
    "srbp_body": ({**SRBP_LIMB, "level": "body"}, "m", None),
    "srbp_limb_all": ({**SRBP_LIMB, "pairs": "all"}, "m", None),
    "srbp_limb_floor1cm": (SRBP_LIMB, "m", 0.01),
    "srbp_limb_floor2cm": (SRBP_LIMB, "m", 0.02),
    "srbp_limb_raw": (SRBP_LIMB, "raw", None),  # step 0.09 raw units
    "srbp_limb_raw_s045": ({**SRBP_LIMB, "step": 0.045}, "raw", None),  # ~9 cm along y
    "rp_raw": ({"kind": "rp"}, "raw", None),
    "srbp_limb_floor5cm": (SRBP_LIMB, "m", 0.05),
    # the workflow's step sweep (Figure 2)
    **{f"srbp_limb_{round(100 * st)}cm": ({**SRBP_LIMB, "step": st}, "m", None)
       for st in STEPS},
}

# feature sets derived from computed ones by a label-free transform of the values:
# "z" = every column divided by its standard deviation over all frames, "log" = log(1 + v)
DERIVED: dict[str, tuple[str, str]] = {
    "rp_z": ("rp", "z"),
    "srbp_limb_z": ("srbp_limb", "z"),
    "srbp_limb_log": ("srbp_limb", "log"),
}

# the per-frame block-balance sweep: SRBP limb multiplied by s in RP + SRBP limb
BALANCE = [0.25, 0.5, 2.0, 4.0]


def representations(norms: dict[str, dict[str, float]]) -> dict[str, dict]:
    """DTW matrices: name -> blocks, scales, window."""
    r: dict[str, dict] = {
        "rp": {"blocks": ["rp"]},
        "jd": {"blocks": ["jd"]},
        "srbp_limb": {"blocks": ["srbp_limb"]},
        "srbp_body": {"blocks": ["srbp_body"]},
        "srbp_limb_all": {"blocks": ["srbp_limb_all"]},
        "srbp_limb_floor1cm": {"blocks": ["srbp_limb_floor1cm"]},
        "srbp_limb_floor2cm": {"blocks": ["srbp_limb_floor2cm"]},
        "srbp_paper": {"blocks": ["rp", "srbp_limb"]},
        "srbp_paper_all": {"blocks": ["rp", "srbp_limb_all"]},
        "srbp_paper_floor1cm": {"blocks": ["rp", "srbp_limb_floor1cm"]},
        "srbp_paper_floor2cm": {"blocks": ["rp", "srbp_limb_floor2cm"]},
        "srbp_paper_raw": {"blocks": ["rp", "srbp_limb_raw"]},
        "srbp_paper_raw_s045": {"blocks": ["rp", "srbp_limb_raw_s045"]},
        "srbp_paper_raw_rpraw": {"blocks": ["rp_raw", "srbp_limb_raw"]},
        "srbp_limb_raw": {"blocks": ["srbp_limb_raw"]},
        "srbp_paper_floor5cm": {"blocks": ["rp", "srbp_limb_floor5cm"]},
        "srbp_paper_z": {"blocks": ["rp_z", "srbp_limb_z"]},
        "srbp_limb_log": {"blocks": ["srbp_limb_log"]},
        "srbp_paper_log": {"blocks": ["rp", "srbp_limb_log"]},
        **{f"srbp_paper_{round(100 * st)}cm": {"blocks": ["rp", f"srbp_limb_{round(100 * st)}cm"]}
           for st in STEPS},
    }
    r["srbp_paper_log.w3"] = {"blocks": ["rp", "srbp_limb_log"], "window": 3}
    # task B: windowed (3 frames) versions of the distance-space components
    for name in ("srbp_body", "srbp_limb", "rp"):
        r[f"{name}.w3"] = {"blocks": [name], "window": 3}
    for s in BALANCE:
        r[f"srbp_paper.x{s:g}"] = {"blocks": ["rp", "srbp_limb"], "scales": [1.0, s]}
    for kind in ("norm", "var"):
        key = "mean_frame_norm" if kind == "norm" else "sqrt_total_variance"
        r[f"srbp_paper.unit{kind}"] = {
            "blocks": ["rp", "srbp_limb"],
            "scales": [1.0 / norms["rp"][key], 1.0 / norms["srbp_limb"][key]],
        }
        r[f"srbp_paper_floor2cm.unit{kind}"] = {
            "blocks": ["rp", "srbp_limb_floor2cm"],
            "scales": [1.0 / norms["rp"][key], 1.0 / norms["srbp_limb_floor2cm"][key]],
        }
        r[f"srbp_paper.unit{kind}.w3"] = {**r[f"srbp_paper.unit{kind}"], "window": 3}
    # the step sweep with the blocks balanced (unit total variance): step without block weight
    for st in STEPS:
        f = f"srbp_limb_{round(100 * st)}cm"
        r[f"srbp_paper_{round(100 * st)}cm.unitvar"] = {
            "blocks": ["rp", f],
            "scales": [1.0 / norms["rp"]["sqrt_total_variance"],
                       1.0 / norms[f]["sqrt_total_variance"]],
        }
    for w in (3, 6, 10):
        r[f"srbp_paper.w{w}"] = {"blocks": ["rp", "srbp_limb"], "window": w}
        r[f"jd.w{w}"] = {"blocks": ["jd"], "window": w}
    return r


# evaluations: name -> matrices (several = distance-space join) [, fixed C]
EVALUATIONS: dict[str, dict] = {
    **{n: {"matrices": [n]} for n in (
        "rp", "jd", "srbp_limb", "srbp_body", "srbp_limb_all", "srbp_limb_floor1cm",
        "srbp_limb_floor2cm", "srbp_paper", "srbp_paper_all", "srbp_paper_floor1cm",
        "srbp_paper_floor2cm", "srbp_paper_raw", "srbp_paper_raw_s045", "srbp_paper_raw_rpraw",
        "srbp_limb_raw", "srbp_paper.unitnorm", "srbp_paper.unitvar",
        "srbp_paper_floor2cm.unitnorm", "srbp_paper_floor2cm.unitvar",
        *[f"srbp_paper.x{s:g}" for s in BALANCE],
        *[f"srbp_paper.w{w}" for w in (3, 6, 10)], *[f"jd.w{w}" for w in (3, 6, 10)])},
    **{f"srbp_paper.C{c}": {"matrices": ["srbp_paper"], "C": c} for c in ("0.1", "1", "10")},
    # distance-space joins
    "rp+srbp_limb": {"matrices": ["rp", "srbp_limb"]},
    "rp+srbp_limb_floor2cm": {"matrices": ["rp", "srbp_limb_floor2cm"]},
    "rp+srbp_body": {"matrices": ["rp", "srbp_body"]},
    "jd+srbp_paper": {"matrices": ["jd", "srbp_paper"]},
    "jd+srbp_limb": {"matrices": ["jd", "srbp_limb"]},
    "jd+rp+srbp_limb": {"matrices": ["jd", "rp", "srbp_limb"]},
    "jd+srbp_paper.unitnorm": {"matrices": ["jd", "srbp_paper.unitnorm"]},
    "jd+srbp_paper_floor2cm": {"matrices": ["jd", "srbp_paper_floor2cm"]},
    "jd+srbp_body": {"matrices": ["jd", "srbp_body"]},
    "jd+rp+srbp_body": {"matrices": ["jd", "rp", "srbp_body"]},
    "jd+rp+srbp_limb+srbp_body": {"matrices": ["jd", "rp", "srbp_limb", "srbp_body"]},
    "jd.w3+srbp_paper.w3": {"matrices": ["jd.w3", "srbp_paper.w3"]},
    "srbp_paper_floor5cm": {"matrices": ["srbp_paper_floor5cm"]},
    "srbp_paper_z": {"matrices": ["srbp_paper_z"]},
    "srbp_limb_log": {"matrices": ["srbp_limb_log"]},
    "srbp_paper_log": {"matrices": ["srbp_paper_log"]},
    # the workflow's other candidates: step sweep, windowed JD + SRBP (paper)
    **{f"srbp_paper_{round(100 * st)}cm": {"matrices": [f"srbp_paper_{round(100 * st)}cm"]}
       for st in STEPS},
    "jd+srbp_paper.w6": {"matrices": ["jd.w6", "srbp_paper.w6"]},
    **{f"srbp_paper_{round(100 * st)}cm.unitvar": {
        "matrices": [f"srbp_paper_{round(100 * st)}cm.unitvar"]} for st in STEPS},
}
# task B candidates, fixed before their test folds were looked at: windowed (w3) distance-space
# combinations of JD with the SRBP-based matrices
TASK_B = {
    "jd.w3+srbp_paper.unitnorm.w3": {"matrices": ["jd.w3", "srbp_paper.unitnorm.w3"]},
    "jd.w3+srbp_paper.unitvar.w3": {"matrices": ["jd.w3", "srbp_paper.unitvar.w3"]},
    "jd.w3+srbp_body.w3": {"matrices": ["jd.w3", "srbp_body.w3"]},
    "jd.w3+srbp_limb.w3": {"matrices": ["jd.w3", "srbp_limb.w3"]},
    "jd.w3+srbp_body.w3+srbp_paper.unitvar.w3": {
        "matrices": ["jd.w3", "srbp_body.w3", "srbp_paper.unitvar.w3"]},
    "jd+srbp_paper.unitvar": {"matrices": ["jd", "srbp_paper.unitvar"]},
}
EVALUATIONS.update(TASK_B)
# exploratory, added after the task-A figures were seen: JD with the other SRBP transforms
TASK_B2 = {
    "jd+srbp_paper_log": {"matrices": ["jd", "srbp_paper_log"]},
    "jd+srbp_paper_z": {"matrices": ["jd", "srbp_paper_z"]},
    "jd.w3+srbp_paper_log.w3": {"matrices": ["jd.w3", "srbp_paper_log.w3"]},
}
EVALUATIONS.update(TASK_B2)

# Candidate sets of the nested selection, fixed by rule (not by test accuracy):
#  - "workflow": the evaluations of the current workflow config (what its `srbp select` sees);
#  - "workflow+B": those and the task-B candidates;
#  - "main+B": the paper's three rows (jd, srbp_paper, jd+srbp_paper, windows 3 and 6 as in
#    the workflow) and the task-B candidates, i.e. without the weak single representations;
#  - "workflow+B+B2": and the exploratory task-B2 candidates;
#  - "all": every inner-CV evaluation this script computes.
WORKFLOW_SET = ["jd", "srbp_paper", "jd+srbp_paper", "rp", "srbp_limb", "srbp_body",
                "srbp_paper.w3", "srbp_paper.w6", "jd.w3", "jd.w6", "jd.w3+srbp_paper.w3",
                "jd+srbp_paper.w6", *[f"srbp_paper_{round(100 * st)}cm" for st in STEPS]]
MAIN_SET = ["jd", "srbp_paper", "jd+srbp_paper", "jd.w3", "jd.w6", "srbp_paper.w3",
            "srbp_paper.w6", "jd.w3+srbp_paper.w3", "jd+srbp_paper.w6"]


def run(cmd: list[str], log: Path) -> None:
    """Run one command; on failure print its log and stop."""
    with open(log, "a") as fh:
        fh.write("$ " + " ".join(cmd) + "\n")
        fh.flush()
        res = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT)
    if res.returncode != 0:
        sys.stderr.write(log.read_text()[-4000:])
        raise SystemExit(f"failed ({res.returncode}): {' '.join(cmd)}")


def srbp_cmd(floor: float | None = None) -> list[str]:
    """The ``srbp`` command, optionally with conn's floor monkeypatched (in this process only)."""
    if floor is None:
        return [sys.executable, "-m", "srbp.cli"]
    code = ("import sys, srbp.features.relations as r; r.MIN_EDGE_M = float(sys.argv.pop(1)); "
            "from srbp.cli import main; sys.exit(main(sys.argv[1:]))")
    return [sys.executable, "-c", code, str(floor)]


def to_raw(src: Path, dst: Path) -> None:
    """Frames in the release's normalised units: the inverse of X = 1280 - 2560 x (mm), etc."""
    t = pq.read_table(src)
    x = (1.28 - t["x"].to_numpy().astype(np.float64)) / 2.56
    y = (0.96 - t["y"].to_numpy().astype(np.float64)) / 1.92
    z = t["z"].to_numpy().astype(np.float64) / 1.28
    for name, v in (("x", x), ("y", y), ("z", z)):
        i = t.schema.get_field_index(name)
        t = t.set_column(i, t.schema.field(name), pa.array(v.astype(np.float32)))
    pq.write_table(t, dst)


def derive(src: list[Path], dst: list[Path], how: str) -> None:
    """Write transformed copies of a feature set (same schema and metadata)."""
    tables = [pq.read_table(f) for f in src]
    cols = [c for c in tables[0].column_names if c not in ("sequence_id", "frame")]
    scale = {}
    if how == "z":
        X = np.vstack([np.column_stack([t[c].to_numpy() for c in cols]) for t in tables])
        sd = np.nanstd(X, axis=0)
        scale = {c: (1.0 / v if v > 0 else 1.0) for c, v in zip(cols, sd, strict=True)}
    for t, out in zip(tables, dst, strict=True):
        for c in cols:
            v = t[c].to_numpy().astype(np.float64)
            v = v * scale[c] if how == "z" else np.log1p(v)
            t = t.set_column(t.schema.get_field_index(c), t.schema.field(c), pa.array(v))
        out.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(t, out)


def block_norms(files: list[Path]) -> dict[str, float]:
    """Global (label-free) scale statistics of one feature set over all frames."""
    df = pd.concat([pd.read_parquet(f) for f in files])
    X = df.drop(columns=["sequence_id", "frame"]).to_numpy(dtype=np.float64)
    X = X[np.isfinite(X).all(axis=1)]
    return {
        "n_frames": len(X),
        "dims": int(X.shape[1]),
        "mean_frame_norm": float(np.linalg.norm(X, axis=1).mean()),
        "sqrt_total_variance": float(np.sqrt(X.var(axis=0).sum())),
    }


def tail_stats(files: list[Path], index: pd.DataFrame) -> dict:
    """Per class: distribution of SRBP limb values (per-frame max) and the share of variance
    that the top 1 % of frames (by frame norm) carry."""
    df = pd.concat([pd.read_parquet(f) for f in files])
    cols = [c for c in df.columns if c not in ("sequence_id", "frame")]
    df = df.merge(index[["sequence_id", "label"]], on="sequence_id")
    X = df[cols].to_numpy(dtype=np.float64)
    ok = np.isfinite(X).all(axis=1)
    X, labels = X[ok], df["label"].to_numpy()[ok]
    fmax = X.max(axis=1)
    norm = np.linalg.norm(X, axis=1)
    dev2 = ((X - X.mean(axis=0)) ** 2).sum(axis=1)
    top = norm >= np.quantile(norm, 0.99)
    out = {
        "all": {
            "frames": len(X),
            "value_p50": float(np.median(X)), "value_p99": float(np.quantile(X, 0.99)),
            "value_max": float(X.max()),
            "frame_max_p50": float(np.median(fmax)),
            "frame_max_p99": float(np.quantile(fmax, 0.99)),
            "variance_share_top1pct_frames": float(dev2[top].sum() / dev2.sum()),
        },
        "per_class": {},
    }
    for lab in sorted(set(labels)):
        m = labels == lab
        out["per_class"][lab] = {
            "frames": int(m.sum()),
            "frame_max_p50": float(np.median(fmax[m])),
            "frame_max_p90": float(np.quantile(fmax[m], 0.9)),
            "frame_max_max": float(fmax[m].max()),
            "frame_norm_mean": float(norm[m].mean()),
            "share_of_top1pct_frames": float(top[m].sum() / top.sum()),
            "frames_with_value_over_20": float((fmax[m] > 20).mean()),
        }
    return out


def summarise(metrics_file: Path) -> dict:
    """Per classifier: mean test accuracy of the 5 folds, per fold, C, and the inner-CV score."""
    m = json.loads(metrics_file.read_text())
    out = {}
    for clf, b in m["classifiers"].items():
        row = {
            "accuracy_mean_of_folds": b["accuracy_mean_of_folds"],
            "accuracy_per_fold": b["accuracy_per_fold"],
        }
        if b.get("C_per_fold"):
            row["C_per_fold"] = b["C_per_fold"]
        if b.get("inner_cv_mean_accuracy"):
            best = [max(v.values()) for v in b["inner_cv_mean_accuracy"].values()]
            row["inner_cv_best_mean"] = float(np.mean(best))
        out[clf] = row
    if m.get("retrieval"):
        out["retrieval_mAP"] = m["retrieval"].get("mAP", m["retrieval"].get("map"))
    return out


def ingest(work: Path, sbu: Path, groups: list[str], log: Path) -> Path:
    """Frames (metres) of every group and their raw-unit copies, and the index; returns the
    index's path (steps whose output exists are skipped)."""
    srbp = srbp_cmd()
    spec = json.dumps({"kind": "sbu", "root": str(sbu)})
    frames = {}
    for g in groups:
        f = work / "frames" / f"{g}.parquet"
        if not f.exists():
            run([*srbp, "ingest", "--dataset", "sbu", "--spec", spec, "--group", g,
                 "--out", str(f)], log)
        frames[g] = f
        r = work / "frames_raw" / f"{g}.parquet"
        if not r.exists():
            to_raw(f, r)
    index = work / "index.parquet"
    if not index.exists():
        run([*srbp, "index", "--dataset", "sbu", "--spec", spec, "--frames",
             *map(str, frames.values()), "--out", str(index)], log)
    return index


def features(work: Path, groups: list[str], threads: int, log: Path) -> dict[str, list[Path]]:
    """Every feature set of :data:`FEATURES` and :data:`DERIVED`: name -> its files, one a
    group (sets whose files exist are skipped)."""
    feat_files: dict[str, list[Path]] = {}
    for name, (fspec, units, floor) in FEATURES.items():
        outs = [work / "features" / name / f"{g}.parquet" for g in groups]
        if not all(o.exists() for o in outs):
            src = [work / ("frames" if units == "m" else "frames_raw") / f"{g}.parquet"
                   for g in groups]
            run([*srbp_cmd(floor), "features", "--frames", *map(str, src), "--out",
                 *map(str, outs), "--name", name, "--spec", json.dumps(fspec),
                 "--threads", str(threads), "--scheduler", "threads"], log)
        feat_files[name] = outs
    for name, (src_name, how) in DERIVED.items():
        outs = [work / "features" / name / f"{g}.parquet" for g in groups]
        if not all(o.exists() for o in outs):
            derive(feat_files[src_name], outs, how)
        feat_files[name] = outs
    return feat_files


def matrices(work: Path, reps: dict[str, dict], feat_files: dict[str, list[Path]],
             threads: int, log: Path) -> None:
    """The DTW matrix of every representation (those with a manifest are skipped)."""
    for name, r in reps.items():
        out = work / "dtw" / name
        if (out / "_manifest.json").exists():
            continue
        cmd = [*srbp_cmd(), "dtw"]
        for b in r["blocks"]:
            cmd += ["--features", *map(str, feat_files[b])]
        if "scales" in r:
            cmd += ["--scales", *[repr(float(s)) for s in r["scales"]]]
        if r.get("window"):
            cmd += ["--window", str(r["window"])]
        run([*cmd, "--name", name, "--out", str(out), "--threads", str(threads),
             "--quiet"], log)


def evaluations(work: Path, index: Path, reps: dict[str, dict], log: Path) -> dict[str, dict]:
    """Every evaluation of :data:`EVALUATIONS` (run unless its metrics exist), summarised and
    printed one line each."""
    results = {}
    for name, ev in EVALUATIONS.items():
        d = work / "eval" / name
        d.mkdir(exist_ok=True)
        mfile = d / "metrics.json"
        if not mfile.exists():
            cmd = [*srbp_cmd(), "evaluate", "--index", str(index), "--matrix",
                   *[str(work / "dtw" / m) for m in ev["matrices"]], "--name", name,
                   "--classifiers", *CLASSIFIERS]
            cmd += ["--C", ev["C"], "--C-select", "fixed"] if "C" in ev else ["--C-grid", *C_GRID]
            run([*cmd, "--out-predictions", str(d / "predictions.parquet"),
                 "--out-metrics", str(mfile)], log)
        s = summarise(mfile)
        results[name] = {"matrices": ev["matrices"],
                         "representations": {m: reps[m] for m in ev["matrices"]},
                         "C": ev.get("C", "inner_cv"), **s}
        lin, rbf = s["svm_linear"], s["svm_rbf_dtw"]
        print(f"{name:34s} svm_linear {100 * lin['accuracy_mean_of_folds']:6.2f}"
              f" (inner {100 * lin.get('inner_cv_best_mean', float('nan')):6.2f})"
              f"  svm_rbf_dtw {100 * rbf['accuracy_mean_of_folds']:6.2f}"
              f" (inner {100 * rbf.get('inner_cv_best_mean', float('nan')):6.2f})"
              f"  nn1 {100 * s['nn1']['accuracy_mean_of_folds']:6.2f}", flush=True)
    return results


def selections(work: Path, log: Path) -> dict[str, dict]:
    """The nested selection (``srbp select``) over each fixed candidate set, printed."""
    out_sets = {}
    inner = [n for n, ev in EVALUATIONS.items() if "C" not in ev]
    sets = (("workflow", WORKFLOW_SET), ("workflow+B", WORKFLOW_SET + list(TASK_B)),
            ("main+B", MAIN_SET + list(TASK_B)),
            ("workflow+B+B2", WORKFLOW_SET + list(TASK_B) + list(TASK_B2)), ("all", inner))
    for set_name, members in sets:
        out = work / "eval" / f"selected_{set_name}.json"
        run([*srbp_cmd(), "select", "--metrics",
             *[str(work / "eval" / n / "metrics.json") for n in members], "--out", str(out)], log)
        b = json.loads(out.read_text())["classifiers"]["selected_by_inner_cv"]
        out_sets[set_name] = {
            "candidates": members,
            "accuracy_mean_of_folds": b["accuracy_mean_of_folds"],
            "accuracy_per_fold": b["accuracy_per_fold"],
            "choice_per_fold": b["choice_per_fold"],
            "inner_score_per_fold": b["inner_score_per_fold"],
        }
        print(f"nested selection [{set_name}, {len(members)} evaluations x 2 SVMs]: "
              f"{100 * b['accuracy_mean_of_folds']:.2f}", flush=True)
    return out_sets


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sbu", default=str(REPO.parent / "shared" / "data" / "sbu_clean"))
    ap.add_argument("--work", default="/tmp/srbp_variants")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default=str(HERE / "results" / "srbp_variants.json"))
    args = ap.parse_args(argv)
    sbu = Path(args.sbu).resolve()
    if not sbu.is_dir():
        raise SystemExit(f"no SBU release at {sbu} (give --sbu)")
    work = Path(args.work)
    for d in ("frames", "frames_raw", "features", "dtw", "eval", "logs"):
        (work / d).mkdir(parents=True, exist_ok=True)
    log = work / "logs" / "run.log"
    t0 = time.time()
    groups = sorted(p.name for p in sbu.iterdir() if p.is_dir() and p.name.startswith("s"))
    index = ingest(work, sbu, groups, log)
    print(f"ingest: {len(groups)} groups ({time.time() - t0:.0f} s)", flush=True)
    feat_files = features(work, groups, args.threads, log)
    print(f"features: {len(FEATURES)} sets ({time.time() - t0:.0f} s)", flush=True)

    idx = pd.read_parquet(index)
    norms = {n: block_norms(feat_files[n]) for n in (
        "rp", "srbp_limb", "srbp_limb_floor2cm", "jd", "srbp_limb_raw",
        *[f"srbp_limb_{round(100 * st)}cm" for st in STEPS])}
    tails = {n: tail_stats(feat_files[n], idx) for n in ("srbp_limb", "srbp_limb_floor2cm")}
    reps = representations(norms)
    matrices(work, reps, feat_files, args.threads, log)
    print(f"dtw: {len(reps)} matrices ({time.time() - t0:.0f} s)", flush=True)
    results = evaluations(work, index, reps, log)
    selected = selections(work, log)

    doc = {
        "what": "SRBP variants on SBU clean, svm_linear/svm_rbf_dtw/nn1, official 5 folds; "
                "accuracy_mean_of_folds = mean test accuracy of the 5 folds; inner_cv_best_mean "
                "= mean over outer folds of the best inner-CV accuracy (training folds only)",
        "paper_table1_set1": {"jd": 0.8889, "srbp_only": 0.9217, "jd_and_srbp": 0.9390},
        "sbu": str(sbu),
        "work": str(work),
        "C_grid": [float(c) for c in C_GRID],
        "block_norms": norms,
        "srbp_limb_tails": tails,
        "evaluations": results,
        "nested_selection": selected,
        "seconds": round(time.time() - t0, 1),
        "host_cpus": os.cpu_count(),
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {args.out} ({time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
