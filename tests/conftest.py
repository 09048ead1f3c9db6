"""Shared fixtures: the real SBU release and CMU BVH takes (from ../shared), small copies."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SBU_ROOT = Path(os.environ.get("SRBP_SBU_ROOT", REPO.parent / "shared" / "data" / "sbu_clean"))
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
CMU_ROOT = Path(os.environ.get("SRBP_CMU_ROOT", REPO.parent / "shared" / "data" / "cmu_pairs"))
#: The six real CMU two-person BVH takes (see ../shared/data/cmu_pairs/README.md).
CMU_TAKES = ("18_01", "19_01", "20_11", "21_11", "22_07", "23_07")


@pytest.fixture(scope="session")
def sbu_root() -> Path:
    """The real SBU clean release. Skipped when absent, except in CI where that is a failure."""
    if not (SBU_ROOT / "s01s02").is_dir():
        if IN_CI:
            pytest.fail(f"CI=true but the SBU release is missing at {SBU_ROOT}")
        pytest.skip(f"SBU release not found at {SBU_ROOT}")
    return SBU_ROOT


@pytest.fixture(scope="session")
def cmu_root() -> Path:
    """The real CMU BVH takes. Skipped when absent, except in CI where that is a failure."""
    if not all((CMU_ROOT / f"{t}.bvh").is_file() for t in CMU_TAKES):
        if IN_CI:
            pytest.fail(f"CI=true but the CMU BVH takes are missing at {CMU_ROOT}")
        pytest.skip(f"CMU BVH takes not found at {CMU_ROOT}")
    return CMU_ROOT


@pytest.fixture
def mini_release(tmp_path: Path, sbu_root: Path) -> Path:
    """A copy of three real SBU sets (s01s02, s01s03, s02s01) to corrupt in tests."""
    root = tmp_path / "sbu"
    for s in ("s01s02", "s01s03", "s02s01"):
        shutil.copytree(sbu_root / s, root / s)
    return root
