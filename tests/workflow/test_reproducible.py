"""Two runs of one synthetic configuration in fresh folders give the same bytes (real Snakemake
runs: the session's shared :func:`tests.conftest.small_study` and
:func:`tests.conftest.small_study_elsewhere`, its configuration again in another working folder
with its results folder at another path, absolute, with spaces; the first run's jobs are warm
(forked, :mod:`tests.warm_jobs`), the second's each run the ``srbp`` console script, so the
comparison also shows that a warm run writes what a plain one does).

The configuration runs every rule on 40 sequences: every feature set, representation and
combination of the repository's config, two step-sweep points, a C and a window sweep point,
the models and the selection. Compared byte for byte: every ``eval/**/metrics.json``,
``report/table1.csv``, every model (``models/*/*/``: its JSON and arrays) and every Parquet
file of the results folder (frames, index, features, DTW matrices, predictions). The files
that carry timings (README, "Reproducible outputs") are left out: ``benchmarks/``, ``logs/``,
``report/timings.csv`` and ``report/summary.md``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.studies import Study

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("small_study_elsewhere")]


def _files(results: Path) -> dict[str, bytes]:
    found = [*results.glob("eval/**/metrics.json"), results / "report" / "table1.csv",
             *results.glob("models/*/*/model.json"), *results.glob("models/*/*/arrays/*.npy"),
             *(p for p in results.rglob("*.parquet") if "cache" not in p.parts)]
    return {p.relative_to(results).as_posix(): p.read_bytes() for p in found}


def test_two_runs_of_one_synthetic_config_are_byte_identical(
        small_study_elsewhere: Study, small_study: Study, tmp_path: Path) -> None:
    # (small_study_elsewhere first: under xdist this worker builds it while another builds
    # small_study for the tests of test_full_workflow.py)
    first, second = _files(small_study.results), _files(small_study_elsewhere.results)
    assert small_study_elsewhere.results.is_absolute() and " " in str(
        small_study_elsewhere.results)
    assert len(first) > 100 and set(first) == set(second)
    assert any(k.startswith("eval/") for k in first) and "report/table1.csv" in first
    differ = sorted(k for k in first if first[k] != second[k])
    assert not differ, differ
    for name, data in first.items():
        if name.endswith("metrics.json"):
            text = data.decode()
            assert '"seconds"' not in text and str(tmp_path) not in text, name
            assert str(small_study.workflow.workdir) not in text, name
            assert str(small_study_elsewhere.results) not in text, name
            assert str(small_study_elsewhere.workflow.workdir) not in text, name
