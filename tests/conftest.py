"""Shared fixtures: the real SBU release (from ../shared) and small release copies for tests."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SBU_ROOT = Path(os.environ.get("SRBP_SBU_ROOT", REPO.parent / "shared" / "data" / "sbu_clean"))
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


@pytest.fixture(scope="session")
def sbu_root() -> Path:
    """The real SBU clean release. Skipped when absent, except in CI where that is a failure."""
    if not (SBU_ROOT / "s01s02").is_dir():
        if IN_CI:
            pytest.fail(f"CI=true but the SBU release is missing at {SBU_ROOT}")
        pytest.skip(f"SBU release not found at {SBU_ROOT}")
    return SBU_ROOT


@pytest.fixture
def mini_release(tmp_path: Path, sbu_root: Path) -> Path:
    """A copy of three real SBU sets (s01s02, s01s03, s02s01) to corrupt in tests."""
    root = tmp_path / "sbu"
    for s in ("s01s02", "s01s03", "s02s01"):
        shutil.copytree(sbu_root / s, root / s)
    return root


CMU_ROOT = Path(os.environ.get("SRBP_CMU_ROOT", REPO.parent / "shared" / "data" / "cmu_pairs"))


@pytest.fixture(scope="session")
def cmu_root() -> Path:
    """The real CMU two-person BVH takes. Skipped when absent, except in CI (a failure there)."""
    if not (CMU_ROOT / "18_01.bvh").is_file():
        if IN_CI:
            pytest.fail(f"CI=true but the CMU takes are missing at {CMU_ROOT}")
        pytest.skip(f"CMU takes not found at {CMU_ROOT}")
    return CMU_ROOT
