"""Real Snakemake runs for the tests: a scratch working folder (:class:`Workflow`) and the
studies that a test session builds once and many tests read (:func:`shared_study`).

A shared study lives in the session's base temporary folder (the one shared by every
``pytest-xdist`` worker), built under a file lock by the first worker that needs it and read by
the others; it is read-only: a test that changes its configuration or reruns it works on
:meth:`Study.copy` (the working folder copied with its times and Snakemake's metadata, so that
Snakemake finds the copy up to date). The tests that read one study carry the same
``xdist_group`` mark, so that ``--dist loadgroup`` runs them on one worker.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from srbp.io.lock import exclusive
from srbp.layout import Layout, results_folder
from tests.warm_jobs import warm_srbp

REPO = Path(__file__).resolve().parents[1]
#: the small configuration that runs every rule (`snakemake --directory .test`)
TEST_CONFIG = REPO / ".test" / "config" / "config.yaml"
#: the overrides of the repository's config that make :func:`tests.conftest.small_study`: 40
#: synthetic sequences, two steps, one fixed C, one window
SMALL = {
    "datasets": {"synthetic": {"seed": 3, "n_sets": 5, "sequences_per_class": 1}},
    "sweeps": {"step": [0.09, 0.15], "C": [1.0], "window": [4]},
}


class Workflow:
    """A scratch working folder with its own ``config/config.yaml`` for the repo's Snakefile."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        (workdir / "config").mkdir(parents=True, exist_ok=True)

    def configure(self, base: Path = REPO / "config" / "config.yaml", **overrides) -> dict:
        """Write ``base`` (default: the repository's config) with top-level ``overrides``;
        its results folder is ``results/`` unless ``results`` is among them (``None``: the
        config's default, ``results/<study name>``: srbp.layout.results_folder)."""
        cfg = yaml.safe_load(base.read_text())
        cfg["results"] = cfg.get("results") or "results"
        cfg.update(overrides)
        (self.workdir / "config" / "config.yaml").write_text(yaml.safe_dump(cfg))
        return cfg

    def run(self, *args: str, check: bool = True, env: dict[str, str] | None = None,
            snakemake: str | None = None, warm: bool = True) -> subprocess.CompletedProcess:
        """``snakemake ARGS`` on the repo's Snakefile in the scratch folder (``env``: its
        environment; ``snakemake``: the executable, default the test interpreter's; ``warm``:
        the jobs' ``srbp`` commands are forked from one process that imported srbp once,
        :mod:`tests.warm_jobs`; ``warm=False`` runs the console script in each job)."""
        beside = Path(sys.executable).parent / "snakemake"
        snakemake = snakemake or (str(beside) if beside.exists() else shutil.which("snakemake"))
        assert snakemake, "snakemake is not on PATH"
        cmd = [snakemake, "-s", str(REPO / "Snakefile"), "--directory", str(self.workdir),
               "--cores", "2", *args]
        dry = any(a in ("-n", "--dry-run", "--dryrun", "--report") for a in args)
        with warm_srbp(env) if warm and not dry else nullcontext(env) as run_env:
            res = subprocess.run(cmd, capture_output=True, text=True, env=run_env)
        if check and res.returncode != 0:
            raise AssertionError(f"snakemake failed ({res.returncode}):\n{res.stderr[-6000:]}")
        return res

    def dry_run_jobs(self, *targets: str) -> dict[str, int]:
        """Rule name -> number of jobs a dry run would execute (empty when up to date)."""
        res = self.run(*targets, "-n", "--quiet", "rules")
        counts: dict[str, int] = {}
        in_table = False
        for line in res.stdout.splitlines():
            parts = line.split()
            if parts[:2] == ["job", "count"]:
                in_table = True
                continue
            if not parts:
                in_table = False
            if in_table and len(parts) == 2 and parts[1].isdigit() and parts[0] != "total":
                counts[parts[0]] = int(parts[1])
        return counts

    @staticmethod
    def job_counts(log: str) -> dict[str, int]:
        """Rule name -> jobs a real run executed, from its log (``rule NAME:`` lines)."""
        counts: dict[str, int] = {}
        for line in log.splitlines():
            parts = line.split()
            if len(parts) == 2 and parts[0] in ("rule", "localrule") and parts[1].endswith(":"):
                counts[parts[1][:-1]] = counts.get(parts[1][:-1], 0) + 1
        return counts

    def path(self, rel: str) -> Path:
        return self.workdir / rel

    @property
    def results(self) -> Path:
        """The results folder of its config (:func:`srbp.layout.results_folder`; a relative one
        is in the working folder)."""
        cfg = yaml.safe_load((self.workdir / "config" / "config.yaml").read_text())
        # an absolute path replaces the working folder
        return self.workdir / results_folder(cfg, (), self.workdir)

    @property
    def layout(self) -> Layout:
        """:class:`srbp.layout.Layout` of :attr:`results`."""
        return Layout(str(self.results))


@dataclass(frozen=True)
class Study:
    """A finished run shared by the session: its working folder and its terminal output."""

    workflow: Workflow
    stdout: str
    stderr: str

    def path(self, rel: str) -> Path:
        return self.workflow.path(rel)

    @property
    def results(self) -> Path:
        return self.workflow.results

    @property
    def layout(self) -> Layout:
        return self.workflow.layout

    def copy(self, dest: Path) -> Workflow:
        """A scratch copy of the working folder (times kept: up to date for Snakemake) to
        change or rerun."""
        shutil.copytree(self.workflow.workdir, dest, symlinks=True)
        return Workflow(dest)


def session_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The session's base temporary folder, shared by every xdist worker of the session."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def shared_study(tmp_path_factory: pytest.TempPathFactory, name: str,
                 build: Callable[[Workflow], subprocess.CompletedProcess]) -> Study:
    """The study ``name`` of this session: ``build(Workflow)`` (configure, then run) once, in
    ``<session root>/studies/<name>``, under a file lock; later calls (any worker) read it."""
    root = session_root(tmp_path_factory) / "studies"
    root.mkdir(parents=True, exist_ok=True)
    work, done = root / name, root / f"{name}.terminal.json"
    with exclusive(work, what="shared study"):
        if not done.exists():
            if work.exists():  # an earlier attempt that failed
                shutil.rmtree(work)
            res = build(Workflow(work))
            done.write_text(json.dumps({"stdout": res.stdout, "stderr": res.stderr}))
    terminal = json.loads(done.read_text())
    return Study(Workflow(work), terminal["stdout"], terminal["stderr"])
