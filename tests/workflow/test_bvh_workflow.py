"""The CMU BVH takes (``config/cmu_pairs.yaml``) through the real Snakemake workflow: one bad
file stops only its group (``--keep-going``), then every group's frames, the index and
features. (The whole study on them: ``benchmarks/bench_workflow.py --configfile``.)"""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml

from srbp.frames import read_captures
from srbp.quarantine import quarantined_of
from tests.studies import REPO, Workflow

pytestmark = pytest.mark.slow


def test_cmu_takes_keep_going_then_frames_index_features(
    workflow: Workflow, cmu_root: Path, tmp_path: Path
) -> None:
    takes = tmp_path / "cmu"
    takes.mkdir()
    for f in cmu_root.glob("*.bvh"):
        (takes / f.name).write_bytes(f.read_bytes())
    bad = takes / "23_07.bvh"
    good = bad.read_bytes()
    bad.write_bytes(good.replace(b"Frames: 304", b"Frames: 305"))
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    extra = yaml.safe_load((REPO / "config" / "cmu_pairs.yaml").read_text())["datasets"]
    cfg["datasets"]["synthetic"]["enabled"] = False
    cfg["datasets"]["cmu"] = {**extra["cmu"], "root": str(takes)}
    workflow.configure(datasets=cfg["datasets"])

    # the bad take's group is quarantined (its ingest writes a quarantine record naming the
    # file and line); the run completes and the other groups are ingested
    res = workflow.run("ingest_all", "--keep-going", check=False)
    assert res.returncode == 0, res.stderr[-4000:]
    frames = workflow.path("results/frames/cmu")
    assert sorted(p.name for p in frames.iterdir()) == ["s18s19.parquet", "s20s21.parquet",
                                                        "s22s23.parquet"]
    error = (f"{bad}:186: 'Frames: 305' but the MOTION section holds 304 frame lines")
    assert quarantined_of(frames / "s22s23.parquet") == error
    assert quarantined_of(frames / "s20s21.parquet") is None
    log = workflow.path("results/logs/ingest/cmu/s22s23.log").read_text()
    assert f"quarantined (no frames; retried when its files change): {error}" in log, log

    bad.write_bytes(good)
    workflow.run("ingest_all", "results/features/cmu/jd", "results/features/cmu/srbp_limb")
    index = pq.read_table(workflow.path("results/index/cmu.parquet")).to_pandas()
    assert list(index["sequence_id"]) == ["cmu/s18s19/handshake", "cmu/s20s21/high_five",
                                          "cmu/s22s23/comforting"]
    assert list(index["n_frames"]) == [38, 29, 38]
    assert list(index["fold"]) == [1, 2, 3]
    assert list(index["participants"]) == ["s18,s19", "s20,s21", "s22,s23"]
    cap = next(read_captures(frames / "s20s21.parquet"))
    assert cap.positions.shape == (29, 2, 15, 3) and cap.fps == 15
    jd = pq.read_table(workflow.path("results/features/cmu/jd/s20s21.parquet"))
    assert jd.num_rows == 29 and jd.num_columns == 2 + 30 * 29 // 2
