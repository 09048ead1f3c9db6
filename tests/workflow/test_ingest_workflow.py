"""The ingest stage as a real Snakemake run on copies of real SBU sets."""

from __future__ import annotations

import shutil
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from srbp.quarantine import quarantined_of, read_quarantined
from tests.studies import REPO, Workflow

pytestmark = pytest.mark.slow


def test_bad_group_keeps_others_then_new_group_adds_only_its_jobs(
    workflow: Workflow, mini_release: Path, sbu_root: Path
) -> None:
    workflow.configure(datasets={"sbu": {"root": str(mini_release)}})
    bad = mini_release / "s01s03" / "05" / "001" / "skeleton_pos.txt"
    good_text = bad.read_text()
    bad.write_text(good_text.replace(",", ",x", 1))

    # the bad group is quarantined: a record naming the file and line instead of frames; the
    # run completes, the index holds the other groups and lists the quarantined one
    res = workflow.run("ingest_all", "--keep-going", check=False)
    assert res.returncode == 0, res.stderr[-4000:]
    frames = workflow.path("results/frames/sbu")
    assert sorted(p.name for p in frames.iterdir()) == ["s01s02.parquet", "s01s03.parquet",
                                                        "s02s01.parquet"]
    why = quarantined_of(frames / "s01s03.parquet")
    assert why is not None and why.startswith(f"{bad}:1: value 2 is not a number: 'x"), why
    log = workflow.path("results/logs/ingest/sbu/s01s03.log").read_text()
    assert f"{bad}:1: value 2 is not a number: 'x" in log
    index = pq.read_table(workflow.path("results/index/sbu.parquet")).to_pandas()
    assert sorted(index["group"].unique()) == ["s01s02", "s02s01"]
    assert [(d, g) for d, g, _ in read_quarantined(workflow.path("results"))] == [
        ("sbu", "s01s03")]

    bad.write_text(good_text)  # fixed: retried, because its file changed
    assert workflow.dry_run_jobs("ingest_all") == {"ingest": 1, "index": 1, "ingest_all": 1}
    workflow.run("ingest_all")
    assert workflow.dry_run_jobs("ingest_all") == {}
    index = pq.read_table(workflow.path("results/index/sbu.parquet")).to_pandas()
    assert sorted(index["group"].unique()) == ["s01s02", "s01s03", "s02s01"]
    assert read_quarantined(workflow.path("results")) == []

    shutil.copytree(sbu_root / "s03s04", mini_release / "s03s04")
    assert workflow.dry_run_jobs("ingest_all") == {"ingest": 1, "index": 1, "ingest_all": 1}
    before = {p: p.stat().st_mtime_ns for p in frames.iterdir()}
    workflow.run("ingest_all")
    assert all(p.stat().st_mtime_ns == t for p, t in before.items())
    index = pq.read_table(workflow.path("results/index/sbu.parquet")).to_pandas()
    n_new = len(list((sbu_root / "s03s04").glob("*/*/skeleton_pos.txt")))
    assert (index["group"] == "s03s04").sum() == n_new
    assert set(index.loc[index["group"] == "s03s04", "fold"]) == {1}


def test_scales_with_train_weights_is_a_config_error(workflow: Workflow) -> None:
    """A representation cannot both fix block scales and fit block weights per fold."""
    import yaml

    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    reps = cfg["representations"]
    reps["srbp_paper_trainweighted"]["scales"] = [1.0, 0.5]
    workflow.configure(representations=reps)
    res = workflow.run("-n", check=False)
    assert res.returncode != 0
    assert "'srbp_paper_trainweighted': `scales` cannot be combined with `weights: train`" in (
        res.stderr + res.stdout)


@pytest.mark.parametrize(("section", "change", "message"), [
    ("combinations", {"jd": ["jd", "srbp_paper"]},
     "combination 'jd' has the name of a representation; rename it"),
    ("representations", {"srbp_paper_3cm": {"features": ["jd"]}},
     "representation 'srbp_paper_3cm' is the name the step sweep gives its 0.03 m point"),
    ("features", {"srbp_limb_3cm": {"kind": "jd"}},
     "feature set 'srbp_limb_3cm' is the name the step sweep gives its 0.03 m point"),
])
def test_names_that_collide_are_config_errors(workflow: Workflow, section, change, message):
    """A name that would silently replace another evaluation, representation or feature set."""
    import yaml

    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    block = cfg["evaluation"] if section == "combinations" else cfg
    block[section] = {**block[section], **change}
    workflow.configure(**{k: cfg[k] for k in ("features", "representations", "evaluation")})
    res = workflow.run("-n", check=False)
    assert res.returncode != 0
    assert message in res.stderr + res.stdout
