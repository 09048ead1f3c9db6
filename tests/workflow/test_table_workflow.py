"""A `kind: table` dataset through the real Snakemake workflow: a three-person table made of
real SBU people, one bad group with --keep-going, then RP, JD and SRBP features."""

from __future__ import annotations

import shutil
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml

from srbp.quarantine import quarantined_of
from tests.datasets.test_table_three_persons import (
    SOURCES,
    three_person_sequences,
    write_trio_table,
)
from tests.studies import REPO, Workflow

pytestmark = [pytest.mark.slow, pytest.mark.sbu]


def test_three_person_table_dataset_keep_going_then_features(
    workflow: Workflow, sbu_root: Path, tmp_path: Path
) -> None:
    seqs = three_person_sequences(sbu_root)
    data = tmp_path / "trio"
    entry = {"kind": "table", **write_trio_table(data, seqs)}
    # a third group, a copy of the first, then damaged: a NaN coordinate on line 4
    shutil.copytree(data / "grp1", data / "grp3")
    bad = next((data / "grp3").rglob("*.csv"))
    good_text = bad.read_text()
    lines = good_text.splitlines()
    parts = lines[3].split(",")
    parts[5] = "nan"
    lines[3] = ",".join(parts)
    bad.write_text("\n".join(lines) + "\n")
    datasets = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["datasets"]
    datasets["synthetic"]["enabled"] = False
    workflow.configure(datasets={**datasets, "trio": entry})

    # the damaged group is quarantined (a record naming file and line); the run completes
    res = workflow.run("ingest_all", "--keep-going", check=False)
    assert res.returncode == 0, res.stderr[-4000:]
    frames = workflow.path("results/frames/trio")
    assert sorted(p.name for p in frames.iterdir()) == ["grp1.parquet", "grp2.parquet",
                                                        "grp3.parquet"]
    error = f"{bad}:4: coordinate (column 'p1:neck:x') is not finite (nan)"
    assert quarantined_of(frames / "grp3.parquet") == error
    log = workflow.path("results/logs/ingest/trio/grp3.log").read_text()
    assert f"quarantined (no frames; retried when its files change): {error}" in log, log

    bad.write_text(good_text)
    targets = [f"results/features/trio/{f}" for f in ("rp", "jd", "srbp_limb")]
    workflow.run("ingest_all", *targets)
    index = pq.read_table(workflow.path("results/index/trio.parquet")).to_pandas()
    assert sorted(index["group"]) == ["grp1", "grp2", "grp3"]
    assert set(index["n_persons"]) == {3}
    assert dict(zip(index["group"], index["fold"], strict=True)) == {
        "grp1": 1, "grp2": 2, "grp3": 3}                     # leave-one-group-out
    n_frames = {name: len(pos) for name, pos in seqs.items()}
    assert len(SOURCES) == 2
    for fset, n_cols in (("rp", 3 * 14 * 3), ("jd", 45 * 44 // 2), ("srbp_limb", 3 * 36)):
        table = pq.read_table(workflow.path(f"results/features/trio/{fset}/grp2.parquet"))
        assert table.num_columns == 2 + n_cols, fset
        assert table.num_rows == n_frames["t2"]
