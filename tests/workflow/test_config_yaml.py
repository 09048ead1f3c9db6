"""Config files are read strictly: a duplicate key or bad YAML is one line with file and line."""

from __future__ import annotations

import pytest

from tests.studies import Workflow

pytestmark = pytest.mark.slow


def test_duplicate_and_invalid_config_yaml_name_file_and_line(workflow: Workflow) -> None:
    workflow.configure()
    cfg = workflow.path("config/config.yaml")
    good = cfg.read_text()
    n = len(good.splitlines())
    cfg.write_text(good + "results: elsewhere\n")
    res = workflow.run("-n", check=False)
    assert res.returncode != 0
    out = res.stdout + res.stderr  # (Snakemake prints a Snakefile's error on stdout)
    assert f"config/config.yaml:{n + 1}: duplicate key 'results' (first at line" in out
    cfg.write_text(good + "threads: [1\n")
    res = workflow.run("-n", check=False)
    assert res.returncode != 0
    assert f"config/config.yaml:{n + 2}:1: not valid YAML" in res.stdout + res.stderr
    extra = workflow.path("more.yaml")  # a --configfile given on the command line
    extra.write_text("threads: 1\nthreads: 2\n")
    cfg.write_text(good)
    res = workflow.run("-n", "--configfile", str(workflow.path("config/config.yaml")),
                       str(extra), check=False)
    assert res.returncode != 0 and f"{extra}:2: duplicate key 'threads'" in res.stdout + res.stderr
