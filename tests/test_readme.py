"""The examples of the README and the manual (``docs/``): extracted and run, so that they cannot
drift.

Every ``python`` block runs (in order, one namespace per file) and every ``sh`` block marked
``<!-- run: by hand -->`` runs (with ``bash -e``) in the working folder of a real workflow run
of the default study: :func:`run_readme_examples` is called by
``tests/workflow/test_full_workflow.py`` on its outputs. The ``sh`` blocks marked
``<!-- run: with sbu -->`` need the downloaded data: :func:`run_sbu_examples` runs them from a
folder laid out as the repository's (``config/``, ``results/sbu/`` = a small SBU library,
``../shared/data/`` = the real SBU and CMU files), called by
``tests/query/test_docs_examples.py``. The fast tests here check that the blocks are found and
compile, that every YAML block parses (and its dataset entries validate), that the README
stays short and that nothing narrates history.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
DOCS = REPO / "docs"
RUN_MARK = "<!-- run: by hand -->"
SBU_MARK = "<!-- run: with sbu -->"

_BLOCK = re.compile(r"(?:<!-- run: (?P<mark>by hand|with sbu) -->\n)?```(?P<lang>\w+)\n"
                    r"(?P<body>.*?)```", re.S)


def doc_files() -> list[Path]:
    """The README, then every Markdown page of the manual (sorted)."""
    return [README, *sorted(DOCS.rglob("*.md"))]


#: what the manual includes from elsewhere (the configuration reference is config/README.md)
INCLUDED = [REPO / "config" / "README.md"]


def blocks(path: Path, lang: str, mark: str | None = None) -> list[str]:
    """The fenced blocks of ``lang`` in ``path`` (only those after ``mark`` if given:
    ``"by hand"`` or ``"with sbu"``)."""
    return [m["body"] for m in _BLOCK.finditer(path.read_text())
            if m["lang"] == lang and (mark is None or m["mark"] == mark)]


def readme_blocks(lang: str, marked_only: bool = False) -> list[str]:
    """The README's and the manual's fenced blocks of ``lang`` (only the ``by hand`` ones if
    asked)."""
    return [b for p in doc_files() for b in blocks(p, lang, "by hand" if marked_only else None)]


def _run_sh(body: str, workdir: Path, where: str,
            env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    base = os.environ if env is None else env
    env = {**base, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{base.get('PATH', '')}"}
    res = subprocess.run(["bash", "-e", "-u", "-o", "pipefail", "-c", body], cwd=workdir,
                         capture_output=True, text=True, env=env)
    assert res.returncode == 0, f"{where} failed:\n{body}\n{res.stderr[-3000:]}"
    return res


def run_readme_examples(workdir: Path, env: dict[str, str] | None = None) -> dict:
    """Run the Python blocks and the ``by hand`` shell blocks of the README and the manual in
    ``workdir`` (the shell blocks with ``env``, default this process's environment); returns
    the Python namespaces merged (for checks on what they computed)."""
    for path in doc_files():
        for k, body in enumerate(blocks(path, "sh", "by hand")):
            _run_sh(body, workdir, f"{path.relative_to(REPO)} sh block {k}", env)
    merged: dict = {}
    cwd = Path.cwd()
    os.chdir(workdir)
    try:
        for path in doc_files():
            namespace: dict = {"__name__": "readme"}
            for k, body in enumerate(blocks(path, "python")):
                exec(compile(body, f"{path.relative_to(REPO)} python block {k}", "exec"),
                     namespace)
            merged.update(namespace)
    finally:
        os.chdir(cwd)
    return merged


def run_sbu_examples(workdir: Path) -> dict[str, list[str]]:
    """Run the ``with sbu`` shell blocks in ``workdir`` (laid out as the repository's folder,
    see the module docstring); returns each file's blocks' standard output."""
    return {str(p.relative_to(REPO)): [_run_sh(b, workdir, f"{p.relative_to(REPO)} sh block "
                                                           f"{k}").stdout
                                       for k, b in enumerate(blocks(p, "sh", "with sbu"))]
            for p in doc_files() if blocks(p, "sh", "with sbu")}


def test_the_readme_and_the_manual_have_their_runnable_examples() -> None:
    python = readme_blocks("python")
    assert len(python) >= 2 and any("read_captures" in b for b in python)
    for path in doc_files():
        for k, body in enumerate(blocks(path, "python")):
            compile(body, f"{path.relative_to(REPO)} python block {k}", "exec")
    by_hand = readme_blocks("sh", marked_only=True)
    assert by_hand and all("srbp " in b for b in by_hand)
    with_sbu = [b for p in doc_files() for b in blocks(p, "sh", "with sbu")]
    assert with_sbu and all("srbp query" in b for b in with_sbu)
    # the README's one query is the CMU take against the SBU library, run as written
    readme_sbu = blocks(README, "sh", "with sbu")
    assert any("--capture-spec config/cmu_pairs.yaml:cmu" in b and "--dataset sbu" in b
               for b in readme_sbu)
    # every mark stands right before a block it applies to
    for path in doc_files():
        text = path.read_text()
        for mark in (RUN_MARK, SBU_MARK):
            for m in re.finditer(f"^{re.escape(mark)}$", text, re.M):
                assert text[m.end():].startswith("\n```sh\n"), f"{path}: {mark} before no sh block"


def _yaml_blocks() -> list[tuple[str, str]]:
    return [(f"{p.relative_to(REPO)} yaml block {k}", b) for p in doc_files()
            for k, b in enumerate(blocks(p, "yaml"))]


@pytest.mark.parametrize(("where", "body"), _yaml_blocks(), ids=[w for w, _ in _yaml_blocks()])
def test_every_yaml_block_parses_and_its_datasets_validate(where: str, body: str,
                                                           tmp_path: Path) -> None:
    from srbp.datasets.registry import DatasetSpec
    from srbp.topology import load

    data = yaml.safe_load(body)
    assert isinstance(data, dict), where
    for name, entry in (data.get("datasets") or {}).items():
        DatasetSpec.from_dict(name, entry)  # the kind's settings schema: a typo is an error
    if {"joints", "bones", "limbs", "vertical"} <= set(data):  # a topology file
        (tmp_path / "topology.yaml").write_text(body)
        assert load(tmp_path / "topology.yaml").name == data["name"]


#: history narration that belongs in CHANGELOG.md, not in the manual
HISTORY = re.compile(r"\bsessions?\b|\bissues? ?\d*\b|\b(?:first|second|third|fourth|fifth|"
                     r"sixth) (?:session|run of)|pre-registered third|before this was|"
                     r"superseded|no longer|used to be|previous main|was detected", re.I)


def test_the_readmes_links_lead_to_files_of_the_repository() -> None:
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README.read_text())
    assert any(link.startswith("docs/query/") for link in links)
    for link in links:
        if "://" not in link:
            assert (REPO / link).exists(), link


def test_the_readme_is_short_and_nothing_narrates_history() -> None:
    assert len(README.read_text().splitlines()) <= 200
    for path in [*doc_files(), *INCLUDED]:
        for n, line in enumerate(path.read_text().splitlines(), 1):
            assert not HISTORY.search(line), f"{path.relative_to(REPO)}:{n}: {line}"
