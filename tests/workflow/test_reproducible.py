"""Two runs of the synthetic default in fresh folders give the same bytes (real Snakemake runs:
the session's shared :func:`tests.conftest.synthetic_study` and one more, whose results folder
is at another path, absolute, with spaces).

Compared byte for byte: every ``results/eval/**/metrics.json``, ``results/report/table1.csv``,
every model (``results/models/*/*/``: its JSON and arrays) and every Parquet file under
``results/`` (frames, index, features, DTW matrices, predictions). The files that carry
timings (README, "Reproducible outputs") are left out: ``results/benchmarks/``,
``results/logs/``, ``results/report/timings.csv`` and ``results/report/summary.md``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.studies import Study, Workflow

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("synthetic_study")]


def _files(results: Path) -> dict[str, bytes]:
    found = [*results.glob("eval/**/metrics.json"), results / "report" / "table1.csv",
             *results.glob("models/*/*/model.json"), *results.glob("models/*/*/arrays/*.npy"),
             *(p for p in results.rglob("*.parquet") if "cache" not in p.parts)]
    return {p.relative_to(results).as_posix(): p.read_bytes() for p in found}


def test_two_runs_of_the_synthetic_default_are_byte_identical(
        synthetic_study: Study, tmp_path: Path) -> None:
    wf = Workflow(tmp_path / "second")
    results = tmp_path / "other place" / "my results"  # elsewhere, by absolute path, spaces
    wf.configure(results=str(results))  # the repository's default config: the synthetic dataset
    wf.run()
    first, second = _files(synthetic_study.path("results")), _files(results)
    assert len(first) > 100 and set(first) == set(second)
    assert any(k.startswith("eval/") for k in first) and "report/table1.csv" in first
    differ = sorted(k for k in first if first[k] != second[k])
    assert not differ, differ
    for name, data in first.items():
        if name.endswith("metrics.json"):
            text = data.decode()
            assert '"seconds"' not in text and str(tmp_path) not in text, name
            assert str(synthetic_study.workflow.workdir) not in text, name
