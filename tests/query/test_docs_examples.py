"""The manual's and the README's examples that need the downloaded data (``<!-- run: with sbu
-->``), run as written from a folder laid out as the repository's: ``config/`` the repository's,
``results/sbu/`` the small SBU library of :func:`tests.query.conftest.library` with a model
``selected`` (people unordered, as the SBU study's), and ``../shared/data/`` the real SBU
release and CMU takes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from srbp.cli import main
from tests.query.conftest import rep
from tests.studies import REPO
from tests.test_readme import run_sbu_examples

pytestmark = pytest.mark.slow


def test_the_examples_with_sbu_run_as_written(library: Path, sbu_root: Path, cmu_root: Path,
                                              tmp_path: Path) -> None:
    work = tmp_path / "srbp"
    (work / "results").mkdir(parents=True)
    (work / "config").symlink_to(REPO / "config")
    lib = work / "results" / "sbu"  # the library's folders, and its models with `selected`
    lib.mkdir()
    for part in library.iterdir():
        if part.name != "models":
            (lib / part.name).symlink_to(part)
    (lib / "models" / "sbu").mkdir(parents=True)
    for model in (library / "models" / "sbu").iterdir():
        (lib / "models" / "sbu" / model.name).symlink_to(model)
    spec = {"dataset": "sbu", "evaluation": "selected", "people": "unordered",
            "representations": [rep("jd", ["jd"], library / "dtw" / "sbu" / "jd.unordered")]}
    assert main(["model", "--index", str(library / "index" / "sbu.parquet"), "--spec",
                 json.dumps(spec), "--out", str(lib / "models" / "sbu" / "selected"),
                 "--C-grid", "0.1", "1", "10", "--sigma-grid", "0.5", "1", "2"]) == 0
    data = tmp_path / "shared" / "data"
    data.mkdir(parents=True)
    (data / "sbu_clean").symlink_to(sbu_root)
    (data / "cmu_pairs").symlink_to(cmu_root)
    out = run_sbu_examples(work)
    printed = "\n".join(text for texts in out.values() for text in texts)
    assert "README.md" in out and "docs/query/index.md" in out
    # the CMU handshake: 303 frames at 120 fps read at the library's 15 fps, SBU neighbours
    assert "18_01.bvh+../shared/data/cmu_pairs/19_01.bvh (38 frames): " in printed
    assert " sbu/s0" in printed
    # the SBU capture with its people exchanged is matched with the people exchanged
    assert "swapped/001 (36 frames): " in printed and "A=B,B=A" in printed
