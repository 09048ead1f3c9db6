"""``docs/hooks/benchmarks.py``: a page's figures from ``benchmarks/results/*.json``, with
alternatives for a figure an older results file lacks."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

import pytest

HOOK = Path(__file__).resolve().parents[1] / "docs" / "hooks" / "benchmarks.py"


@pytest.fixture
def hook(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    spec = importlib.util.spec_from_file_location("docs_hook_benchmarks", HOOK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, "RESULTS", tmp_path)
    (tmp_path / "old.json").write_text(json.dumps({"m": {"dtw": {"nxn_arrays": -0.66}}}))
    (tmp_path / "new.json").write_text(json.dumps(
        {"m": {"dtw": {"nxn_arrays": 0.5, "rss": {"nxn_arrays": -0.7}}}, "runs": [{"n": 5}]}))
    return module


def test_a_key_with_its_format(hook: ModuleType) -> None:
    assert hook.bench_value("new.json", "m.dtw.rss.nxn_arrays", ".1f") == "-0.7"
    assert hook.bench_value("new.json", "runs.0.n") == "5"


def test_the_first_alternative_the_file_holds_else_the_quoted_text(hook: ModuleType) -> None:
    key = "m.dtw.rss.nxn_arrays|m.dtw.nxn_arrays"
    assert hook.bench_value("new.json", key, ".1f") == "-0.7"
    assert hook.bench_value("old.json", key, ".1f") == "-0.7"
    assert hook.bench_value("new.json", 'm.dtw.rss.nxn_arrays|"—"', ".1f") == "-0.7"
    assert hook.bench_value("old.json", 'm.dtw.rss.nxn_arrays|"—"', ".1f") == "—"
    assert hook.bench_value("old.json", 'runs.0.n|"—"') == "—"


def test_a_key_the_file_lacks_without_a_text_stops_the_build(hook: ModuleType) -> None:
    with pytest.raises(KeyError):
        hook.bench_value("old.json", "m.dtw.rss.nxn_arrays")
    with pytest.raises(KeyError):
        hook.bench_value("old.json", "m.dtw.rss.nxn_arrays|m.dtw.anon.nxn_arrays")

    class Page:
        class file:  # noqa: N801 (MkDocs's page.file.src_path)
            src_path = "measured.md"

    md = ('{{ bench old.json m.dtw.rss.nxn_arrays|"—" .1f }} and '
          "{{ bench old.json m.dtw.nxn_arrays }}")
    assert hook.on_page_markdown(md, Page()) == "— and -0.66"
    with pytest.raises(ValueError, match=r"measured\.md"):
        hook.on_page_markdown("{{ bench old.json m.x }}", Page())
