"""Helpers to run the real Snakemake workflow in a scratch folder."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
#: the small configuration that runs every rule (`snakemake --directory .test`)
TEST_CONFIG = REPO / ".test" / "config" / "config.yaml"


class Workflow:
    """A scratch working folder with its own ``config/config.yaml`` for the repo's Snakefile."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        (workdir / "config").mkdir(parents=True, exist_ok=True)

    def configure(self, base: Path = REPO / "config" / "config.yaml", **overrides) -> dict:
        """Write ``base`` (default: the repository's config) with top-level ``overrides``."""
        cfg = yaml.safe_load(base.read_text())
        cfg.update(overrides)
        (self.workdir / "config" / "config.yaml").write_text(yaml.safe_dump(cfg))
        return cfg

    def run(self, *args: str, check: bool = True, env: dict[str, str] | None = None,
            snakemake: str | None = None) -> subprocess.CompletedProcess:
        """``snakemake ARGS`` on the repo's Snakefile in the scratch folder (``env``: its
        environment; ``snakemake``: the executable, default the test interpreter's)."""
        beside = Path(sys.executable).parent / "snakemake"
        snakemake = snakemake or (str(beside) if beside.exists() else shutil.which("snakemake"))
        assert snakemake, "snakemake is not on PATH"
        cmd = [snakemake, "-s", str(REPO / "Snakefile"), "--directory", str(self.workdir),
               "--cores", "2", *args]
        res = subprocess.run(cmd, capture_output=True, text=True, env=env)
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


@pytest.fixture
def workflow(tmp_path: Path) -> Workflow:
    return Workflow(tmp_path / "work")
