"""Helpers to run the real Snakemake workflow in a scratch folder."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]


class Workflow:
    """A scratch working folder with its own ``config/config.yaml`` for the repo's Snakefile."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        (workdir / "config").mkdir(parents=True, exist_ok=True)

    def configure(self, **overrides) -> dict:
        cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
        cfg.update(overrides)
        (self.workdir / "config" / "config.yaml").write_text(yaml.safe_dump(cfg))
        return cfg

    def run(self, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        snakemake = shutil.which("snakemake")
        assert snakemake, "snakemake is not on PATH"
        cmd = [snakemake, "-s", str(REPO / "Snakefile"), "--directory", str(self.workdir),
               "--cores", "2", *args]
        res = subprocess.run(cmd, capture_output=True, text=True)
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

    def path(self, rel: str) -> Path:
        return self.workdir / rel


@pytest.fixture
def workflow(tmp_path: Path) -> Workflow:
    return Workflow(tmp_path / "work")
