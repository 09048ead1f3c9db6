"""Fixtures of the workflow tests: a scratch :class:`~tests.studies.Workflow` per test."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.studies import Workflow


@pytest.fixture
def workflow(tmp_path: Path) -> Workflow:
    return Workflow(tmp_path / "work")
