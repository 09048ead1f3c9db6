"""Shared fixtures: the real SBU release and CMU BVH takes (from ../shared), small copies, and
the studies (real Snakemake runs) that the session builds once for many tests
(:mod:`tests.studies`)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from tests.studies import SMALL, Study, Workflow, shared_study
from tests.warm_jobs import stop_server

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


@pytest.fixture(scope="session")
def small_study(tmp_path_factory: pytest.TempPathFactory) -> Study:
    """The whole workflow on the repository's config with :data:`tests.studies.SMALL` (40
    synthetic sequences), run once per session; read-only (``copy()`` to change it)."""

    def build(wf: Workflow):
        wf.configure(**SMALL)
        return wf.run()

    return shared_study(tmp_path_factory, "small", build)


@pytest.fixture(scope="session")
def small_study_elsewhere(tmp_path_factory: pytest.TempPathFactory) -> Study:
    """:func:`small_study`'s configuration run again, as a new user runs it: its results folder
    outside the working folder (an absolute path with spaces, the only entry of the folder
    ``small elsewhere out``), ``.venv/bin/snakemake`` with the venv neither activated nor on
    ``PATH``, each job running the ``srbp`` console script (``warm=False``); once per session,
    read-only."""

    def build(wf: Workflow):
        results = wf.workdir.parent / "small elsewhere out" / "res with space"
        wf.configure(**SMALL, results=str(results))
        env = {k: v for k, v in os.environ.items() if k != "VIRTUAL_ENV"}
        env["PATH"] = "/usr/bin:/bin"
        return wf.run(env=env, warm=False)

    return shared_study(tmp_path_factory, "small_elsewhere", build)


#: fixtures whose tests run Snakemake (a whole run or a dry run)
SNAKEMAKE_FIXTURES = frozenset({"workflow", "small_study", "small_study_elsewhere"})


def pytest_sessionfinish(session: pytest.Session) -> None:
    """End this process's warm srbp server (:mod:`tests.warm_jobs`), if a run started it."""
    stop_server()


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Every test that runs Snakemake must carry the ``slow`` mark; under pytest-xdist, group
    and order the tests (:func:`_schedule_for_xdist`)."""
    _require_slow_marks(items)
    if os.environ.get("PYTEST_XDIST_WORKER"):
        _schedule_for_xdist(items)


def _require_slow_marks(items: list[pytest.Item]) -> None:
    """Those of ``tests/workflow/`` and those that use :data:`SNAKEMAKE_FIXTURES` run Snakemake:
    without the ``slow`` mark, which ``tasks.py test --quick`` (``-m "not slow"``) leaves out,
    collection stops with their names."""
    unmarked = [item.nodeid for item in items
                if ("tests/workflow/" in item.nodeid
                    or SNAKEMAKE_FIXTURES & set(getattr(item, "fixturenames", ())))
                and item.get_closest_marker("slow") is None]
    if unmarked:
        raise pytest.UsageError("tests that run Snakemake without the slow mark "
                                "(pytestmark = pytest.mark.slow): " + ", ".join(unmarked))


def _schedule_for_xdist(items: list[pytest.Item]) -> None:
    """With ``--dist loadgroup --no-loadscope-reorder`` (``tasks.py test``): a test file is one
    unit of work (its module fixtures are built once), unless its tests carry an
    ``xdist_group`` of their own (the readers of a shared study); the ``slow`` tests come first,
    so that the long units start early and the short ones fill the end."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
