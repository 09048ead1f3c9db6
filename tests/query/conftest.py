"""A small real library: three SBU sets ingested, JD and RP features, DTW matrices, by the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from srbp.cli import main

SETS = ("s01s02", "s01s03", "s02s01")  # folds 1, 3 and 4


def rep(name: str, features: list[str], matrix: Path) -> dict:
    return {"name": name, "matrix": str(matrix),
            "features": [{"name": f, "spec": {"kind": f}} for f in features]}


@pytest.fixture(scope="session")
def library(tmp_path_factory, sbu_root: Path) -> Path:
    """``results/`` of a mini study on the real SBU sets :data:`SETS` (features jd and rp,
    matrices jd, rp and jd.unordered, index) plus the models ``jd``, ``jd+rp`` (people in file
    order) and ``jd.unordered`` (people unordered)."""
    res = tmp_path_factory.mktemp("lib") / "results"
    spec = json.dumps({"kind": "sbu", "root": str(sbu_root)})
    frames = []
    for s in SETS:
        out = res / "frames" / "sbu" / f"{s}.parquet"
        assert main(["ingest", "--dataset", "sbu", "--spec", spec, "--group", s,
                     "--out", str(out)]) == 0
        frames.append(str(out))
    assert main(["index", "--dataset", "sbu", "--spec", spec, "--frames", *frames,
                 "--out", str(res / "index" / "sbu.parquet")]) == 0
    for f in ("jd", "rp"):
        outs = [str(res / "features" / "sbu" / f / f"{s}.parquet") for s in SETS]
        assert main(["features", "--frames", *frames, "--out", *outs, "--name", f,
                     "--kind", f]) == 0
        assert main(["dtw", "--features", *outs, "--name", f, "--quiet",
                     "--out", str(res / "dtw" / "sbu" / f)]) == 0
    # people unordered (SBU's protocol): JD minimised over the two people's orders
    jd_files = [str(res / "features" / "sbu" / "jd" / f"{s}.parquet") for s in SETS]
    assert main(["dtw", "--features", *jd_files, "--name", "jd", "--people", "unordered",
                 "--quiet", "--out", str(res / "dtw" / "sbu" / "jd.unordered")]) == 0
    reps = {f: rep(f, [f], res / "dtw" / "sbu" / f) for f in ("jd", "rp")}
    reps["jd.unordered"] = rep("jd", ["jd"], res / "dtw" / "sbu" / "jd.unordered")
    for name, rs, people in (("jd", [reps["jd"]], "ordered"),
                             ("jd+rp", [reps["jd"], reps["rp"]], "ordered"),
                             ("jd.unordered", [reps["jd.unordered"]], "unordered")):
        model_spec = {"dataset": "sbu", "evaluation": name, "people": people,
                      "representations": rs}
        assert main(["model", "--index", str(res / "index" / "sbu.parquet"),
                     "--spec", json.dumps(model_spec), "--out", str(res / "models" / "sbu" / name),
                     "--C-grid", "0.1", "1", "10", "--sigma-grid", "0.5", "1", "2"]) == 0
    return res
