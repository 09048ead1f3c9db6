#!/usr/bin/env python3
"""Set-up and entry points that work on a fresh machine with only Python >= 3.11 and pip.

    python3 tasks.py reproduce [snakemake args...]   # venv + install + `snakemake --cores 2`
    python3 tasks.py test [pytest args...]           # venv + ruff + snakefmt + lint + pytest

The virtual environment is ``.venv`` beside this file (``SRBP_VENV`` overrides it); it is
created when missing and re-installed when ``pyproject.toml`` changes.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = Path(os.environ.get("SRBP_VENV", ROOT / ".venv"))
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
STAMP = VENV / ".srbp-installed"


def _run(cmd: list[str], **kw) -> int:
    print("+", " ".join(cmd), flush=True)
    return subprocess.call(cmd, cwd=ROOT, **kw)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(VENV)
    return env


def ensure_venv() -> None:
    """Create the venv and install the package with its test extras, once per pyproject."""
    want = hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()
    if STAMP.exists() and STAMP.read_text().strip() == want:
        return
    if not (BIN / "python").exists():
        print(f"creating virtual environment {VENV}", flush=True)
        venv.create(VENV, with_pip=True)
    py = str(BIN / "python")
    steps = [
        [py, "-m", "pip", "install", "--quiet", "--upgrade", "pip"],
        [py, "-m", "pip", "install", "--quiet", "-e", f"{ROOT}[test]"],
    ]
    for cmd in steps:
        if _run(cmd, env=_env()) != 0:
            sys.exit("installation failed")
    STAMP.write_text(want + "\n")


def reproduce(args: list[str]) -> int:
    ensure_venv()
    return _run([str(BIN / "snakemake"), "--cores", "2", *args], env=_env())


def test(args: list[str]) -> int:
    ensure_venv()
    for cmd in (
        [str(BIN / "ruff"), "check", "."],
        [str(BIN / "snakefmt"), "--check", "."],
        [str(BIN / "snakemake"), "--lint"],
    ):
        if _run(cmd, env=_env()) != 0:
            return 1
    return _run([str(BIN / "python"), "-m", "pytest", *args], env=_env())


def main() -> int:
    commands = {"reproduce": reproduce, "test": test}
    if len(sys.argv) < 2 or sys.argv[1] not in commands:
        print(__doc__)
        return 2
    return commands[sys.argv[1]](sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
