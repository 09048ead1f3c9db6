"""The README's examples: extracted from README.md and run, so that they cannot drift.

Every ``python`` block runs (in order, in one namespace) and every ``sh`` block marked
``<!-- run: by hand -->`` runs (with ``bash -e``) in the working folder of a real workflow run:
:func:`run_readme_examples` is called by ``tests/workflow/test_full_workflow.py`` on its
outputs. The fast tests here check that the blocks are found and compile.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
RUN_MARK = "<!-- run: by hand -->"

_BLOCK = re.compile(r"(?P<mark><!-- run: by hand -->\n)?```(?P<lang>\w+)\n(?P<body>.*?)```",
                    re.S)


def readme_blocks(lang: str, marked_only: bool = False) -> list[str]:
    """The README's fenced blocks of ``lang`` (only those after the run mark if asked)."""
    text = README.read_text()
    return [m["body"] for m in _BLOCK.finditer(text)
            if m["lang"] == lang and (m["mark"] or not marked_only)]


def run_readme_examples(workdir: Path, env: dict[str, str] | None = None) -> dict:
    """Run the README's Python blocks and marked shell blocks in ``workdir`` (the shell blocks
    with ``env``, default this process's environment); returns the Python namespace (for
    checks on what the examples computed)."""
    base = os.environ if env is None else env
    env = {**base, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{base.get('PATH', '')}"}
    for k, body in enumerate(readme_blocks("sh", marked_only=True)):
        res = subprocess.run(["bash", "-e", "-u", "-o", "pipefail", "-c", body], cwd=workdir,
                             capture_output=True, text=True, env=env)
        assert res.returncode == 0, f"README sh block {k} failed:\n{body}\n{res.stderr[-3000:]}"
    namespace: dict = {"__name__": "readme"}
    cwd = Path.cwd()
    os.chdir(workdir)
    try:
        for k, body in enumerate(readme_blocks("python")):
            exec(compile(body, f"README.md python block {k}", "exec"), namespace)
    finally:
        os.chdir(cwd)
    return namespace


def test_the_readme_has_its_runnable_examples() -> None:
    python = readme_blocks("python")
    assert len(python) >= 2 and any("read_captures" in b for b in python)
    for k, body in enumerate(python):
        compile(body, f"README.md python block {k}", "exec")
    by_hand = readme_blocks("sh", marked_only=True)
    assert by_hand and all("srbp " in b for b in by_hand)
    assert RUN_MARK in README.read_text()
