"""Snakemake's command line as srbp reads it: the executable, the working folder, the config
files, the results folder a run names, and the command that builds its HTML report.

``srbp run`` checks the config files a run will read; ``tasks.py report`` builds the HTML
report of the run its arguments name into that run's report folder
(:func:`html_report_of`); the workflow records, when a run starts, the command that builds
its HTML report as it works from the folder the run was started in (:func:`report_command`,
:func:`write_run_record`), and ``srbp summary`` prints it.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from srbp.layout import DEFAULT_CONFIG, Layout, results_folder


def snakemake_executable(given: str | None = None) -> str:
    """``given``, else the ``snakemake`` beside the running interpreter, else on ``PATH``."""
    if given:
        return given
    beside = Path(sys.executable).parent / "snakemake"
    found = str(beside) if beside.exists() else shutil.which("snakemake")
    if not found:
        from srbp.errors import ConfigError

        raise ConfigError("snakemake is not installed beside this Python nor on PATH "
                          "(give --snakemake)")
    return found


def working_folder(args: Sequence[str]) -> Path:
    """The folder Snakemake runs in: ``--directory``/``-d`` among ``args``, else the current."""
    for k, a in enumerate(args):
        if a in ("--directory", "-d") and k + 1 < len(args):
            return Path(args[k + 1])
        if a.startswith("--directory="):
            return Path(a.split("=", 1)[1])
    return Path(".")


def _option_values(args: Sequence[str], names: tuple[str, ...]) -> list[str]:
    """The values of the options ``names`` (each taking one or more values) among ``args``."""
    values, taking = [], False
    for a in args:
        if a in names:
            taking = True
        elif a.startswith(tuple(f"{n}=" for n in names)):
            values.append(a.split("=", 1)[1])
            taking = False
        elif a.startswith("-"):
            taking = False
        elif taking:
            values.append(a)
    return values


def config_files(args: Sequence[str], workdir: Path) -> list[Path]:
    """The YAML files Snakemake will read: ``config/config.yaml`` of ``workdir`` and every
    ``--configfile``/``--configfiles`` argument (relative to ``workdir``)."""
    given = _option_values(args, ("--configfile", "--configfiles"))
    return [workdir / DEFAULT_CONFIG, *(workdir / f for f in given)]


def config_overrides(args: Sequence[str]) -> dict[str, str]:
    """The ``--config KEY=VALUE`` pairs among ``args`` (values as written)."""
    pairs = (v.split("=", 1) for v in _option_values(args, ("--config", "-C")) if "=" in v)
    return {k: v for k, v in pairs}


def results_of(args: Sequence[str]) -> str:
    """The results folder of the run that the Snakemake arguments ``args`` name, as the
    workflow computes it (:func:`srbp.layout.results_folder`; relative to its working folder):
    ``results`` and ``name`` of the last config file that sets them, or of ``--config``."""
    from srbp.io.yamlfile import load_yaml

    workdir = working_folder(args)
    files = config_files(args, workdir)
    top: dict[str, object] = {}
    for path in files:
        if path.is_file():
            data = load_yaml(path, "configuration file")
            if isinstance(data, Mapping):
                top.update({k: data[k] for k in ("results", "name") if k in data})
    for key, value in config_overrides(args).items():
        if key in ("results", "name"):
            top[key] = None if value in ("", "null", "None") else value
    return results_folder(top, files[1:], workdir)


def html_report_of(args: Sequence[str]) -> str:
    """Where the HTML report of the run ``args`` name goes: its report folder's
    ``report.html`` (relative, or absolute when ``args`` name another working folder)."""
    html = Path(Layout(results_of(args)).html_report())
    workdir = working_folder(args)
    if html.is_absolute() or workdir == Path("."):
        return str(html)
    return str((workdir / html).absolute())


def _shown(path: str | os.PathLike, start: Path) -> str:
    """``path`` relative to ``start`` when it lies inside it, else absolute."""
    path = Path(path).absolute()
    try:
        return str(path.relative_to(start))
    except ValueError:
        return str(path)


def report_command(results: str, snakefile: str | os.PathLike,
                   configfiles: Sequence[str | os.PathLike], config: Mapping[str, object],
                   started_in: str | os.PathLike | None = None) -> str:
    """The shell command that builds the HTML report of this run into its report folder, as it
    works when typed in ``started_in`` (the folder the run was started in; default: the
    current shell's ``$PWD``): the Snakemake beside this interpreter by its path from there
    (``.venv/bin/snakemake``, whether or not the venv is on that shell's ``PATH``), ``-s`` /
    ``-d`` when the Snakefile or the working folder are not that folder's, and the run's
    ``--configfile`` and ``--config`` arguments."""
    here = Path.cwd().absolute()
    start = Path(started_in or os.environ.get("PWD") or here).absolute()
    # by its path, never as a bare `snakemake`: this process's PATH has the venv first (the
    # jobs' srbp, srbp.study.put_srbp_on_path), the shell it was started from need not
    shown_exe = _shown(snakemake_executable(), start)
    if os.sep not in shown_exe:
        shown_exe = f".{os.sep}{shown_exe}"
    cmd = [shown_exe]
    if Path(snakefile).resolve() != (start / "Snakefile").resolve():
        cmd += ["-s", _shown(snakefile, start)]
    if here.resolve() != start.resolve():
        cmd += ["-d", _shown(here, start)]
    html = Layout(results).html_report()
    cmd += ["--report", html if here.resolve() == start.resolve() else str(Path(html).absolute())]
    if configfiles:
        cmd += ["--configfile", *(_shown(f, start) for f in configfiles)]
    if config:
        cmd += ["--config", *(f"{k}={v if isinstance(v, str) else json.dumps(v)}"
                              for k, v in config.items())]
    return shlex.join(cmd)


def write_run_record(results: str, command: str) -> None:
    """Record in the results folder the command that builds this run's HTML report
    (:meth:`srbp.layout.Layout.run_record`), for ``srbp summary``."""
    from srbp.io.atomic import write_text_atomic

    path = Path(Layout(results).run_record())
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(json.dumps({"report_command": command}, indent=1) + "\n", path)


def recorded_report_command(results: str | os.PathLike) -> str | None:
    """The command :func:`write_run_record` recorded in ``results``, or ``None``."""
    try:
        data = json.loads(Path(Layout(str(results)).run_record()).read_text())
    except (OSError, ValueError):
        return None
    command = data.get("report_command") if isinstance(data, dict) else None
    return command if isinstance(command, str) else None
