"""Where the ``srbp`` command of the running interpreter lives (for the workflow's jobs)."""

from __future__ import annotations

import os
import shutil
import sys
import sysconfig
from pathlib import Path

from srbp.errors import ConfigError


def srbp_scripts_dir() -> str:
    """The folder of the ``srbp`` command installed with the running interpreter.

    The workflow puts it first on its jobs' ``PATH``, so that ``.venv/bin/snakemake`` runs the
    venv's ``srbp`` without the venv being activated. Looks in the environment's scripts folder,
    the interpreter's own folder and the user scheme's scripts folder, in this order.
    """
    candidates = [sysconfig.get_path("scripts"), str(Path(sys.executable).parent)]
    user_scheme = f"{os.name}_user"
    if user_scheme in sysconfig.get_scheme_names():
        candidates.append(sysconfig.get_path("scripts", user_scheme))
    for folder in candidates:
        if folder and shutil.which("srbp", path=folder):
            return folder
    raise ConfigError(f"the srbp command is not installed beside {sys.executable} (looked in "
                      f"{', '.join(c for c in candidates if c)}); run `pip install -e .` there")


def put_srbp_on_path() -> str:
    """Put :func:`srbp_scripts_dir` first on this process's ``PATH`` (its jobs inherit it)."""
    folder = srbp_scripts_dir()
    parts = os.environ.get("PATH", "").split(os.pathsep)
    if parts[:1] != [folder]:
        os.environ["PATH"] = os.pathsep.join([folder, *[p for p in parts if p]])
    return folder
