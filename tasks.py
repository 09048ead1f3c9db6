#!/usr/bin/env python3
"""Set-up and entry points that work on a fresh machine with only Python >= 3.11 and pip.

    python3 tasks.py reproduce [snakemake args...]   # venv + install + `snakemake --cores 2`,
                                                     # one line per finished job (srbp.progress)
    python3 tasks.py report [snakemake args...]      # Snakemake's HTML report of the run those
                                                     # arguments name, into its report folder
    python3 tasks.py test [pytest args...]           # venv + ruff, snakefmt, lint, docs, pytest:
                                                     # the full suite (what CI runs)
    python3 tasks.py test --quick [pytest args...]   # venv + ruff + pytest -m "not slow and not
                                                     # corpus": no
                                                     # Snakemake run, Dask cluster or other
                                                     # test of seconds (the edit loop)

pytest runs on ``pytest-xdist`` workers (one per core, at most 4; ``-n 0`` in the arguments
runs it in one process) with ``--dist loadgroup``: a test file, or the tests that read one of
the session's shared studies (``tests/conftest.py``), run on one worker, which builds their
fixtures once; the slow tests are sent first. The Snakemake runs' jobs run ``srbp`` forked
from one process that imported it once (``tests/warm_jobs.py``), except where a test needs the
console script itself.

The virtual environment is ``.venv`` beside this file (``SRBP_VENV`` overrides it); it is
created when missing and re-installed when ``pyproject.toml`` changes. Its commands are
``.venv/bin/snakemake``, ``.venv/bin/srbp`` (or, after ``. .venv/bin/activate``, plain
``snakemake`` and ``srbp``).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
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
    print(f"installing srbp and its dependencies into {VENV} (once; about 2 minutes on a "
          "fresh machine)", flush=True)
    steps = [
        [py, "-m", "pip", "install", "--progress-bar", "off", "--upgrade", "pip"],
        [py, "-m", "pip", "install", "--progress-bar", "off", "-e", f"{ROOT}[test,docs]"],
    ]
    t0 = time.monotonic()
    for cmd in steps:
        if _install_step(cmd, t0) != 0:
            sys.exit("installation failed (pip's output is above)")
    print(f"installed in {time.monotonic() - t0:.0f} s; the commands are {BIN}/snakemake and "
          f"{BIN}/srbp (plain `snakemake`, `srbp` after `. {BIN}/activate`)", flush=True)
    STAMP.write_text(want + "\n")


#: pip output lines worth a line of progress (one per package, then the final summary).
_PROGRESS = ("Collecting ", "Installing collected packages", "Successfully installed",
             "Obtaining ", "Building ")


def _install_step(cmd: list[str], t0: float) -> int:
    """Run one pip command, printing one short line per package it collects (with the time).

    pip's full output is kept and printed if the command fails.
    """
    print("+", " ".join(cmd), flush=True)
    proc = subprocess.Popen(cmd, cwd=ROOT, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    assert proc.stdout is not None
    lines = []
    for line in proc.stdout:
        lines.append(line)
        if line.startswith(_PROGRESS):
            text = line.strip()
            text = text if len(text) <= 100 else text[:97] + "..."
            print(f"  [{time.monotonic() - t0:5.0f} s] {text}", flush=True)
    rc = proc.wait()
    if rc != 0:
        sys.stdout.write("".join(lines))
    return rc


#: options that choose Snakemake's own terminal output: ``reproduce`` then runs plain Snakemake
OWN_OUTPUT = ("--quiet", "-q", "--verbose", "-p", "--printshellcmds", "--logger")


def reproduce(args: list[str]) -> int:
    """The workflow with two cores: one line per finished job and a live count
    (:mod:`srbp.progress`, a Snakemake logger plugin), or plain Snakemake when ``args``
    choose its output."""
    ensure_venv()
    own = any(a.startswith(OWN_OUTPUT) for a in args)
    runner = [str(BIN / "snakemake")] if own else [str(BIN / "python"), "-m", "srbp.progress"]
    return _run([*runner, "--cores", "2", *args], env=_env())


#: prints where the HTML report of the run that Snakemake arguments name goes (srbp.runargs)
_HTML_OF = ("import sys; from srbp.runargs import html_report_of; "
            "print(html_report_of(sys.argv[1:]))")


def report(args: list[str]) -> int:
    """Snakemake's HTML report of the run ``args`` name (its ``--configfile``/``--config``)
    into that run's report folder: ``<results>/report/report.html``."""
    ensure_venv()
    done = subprocess.run([str(BIN / "python"), "-c", _HTML_OF, *args], cwd=ROOT, env=_env(),
                          capture_output=True, text=True)
    if done.returncode != 0:
        sys.stderr.write(done.stderr)
        return done.returncode
    html = done.stdout.strip()
    status = _run([str(BIN / "snakemake"), "--report", html, *args], env=_env())
    if status == 0:
        print(f"HTML report: {html}", flush=True)
    return status


#: the tests ``test --quick`` leaves out (pytest markers ``slow``: the real Snakemake runs and a
#: few tests of seconds each (Dask clusters, concurrent writers, the tslearn comparison, large
#: searches); ``corpus``: the reliability corpus, every bad-input case through the command)
QUICK = ["-m", "not slow and not corpus"]


def _workers(args: list[str]) -> list[str]:
    """pytest-xdist options: one worker per core (at most 4), tests grouped by file or study;
    none when the caller chose (``-n``, ``--numprocesses``, ``--dist``) or on one core."""
    if any(a.startswith(("-n", "--numprocesses", "--dist")) for a in args):
        return []
    n = min(os.cpu_count() or 1, 4)
    return ["-n", str(n), "--dist", "loadgroup", "--no-loadscope-reorder"] if n > 1 else []


def test(args: list[str]) -> int:
    ensure_venv()
    quick = "--quick" in args
    args = [a for a in args if a != "--quick"]
    checks = [[str(BIN / "ruff"), "check", "."]]
    if not quick:
        checks += [[str(BIN / "snakefmt"), "--check", "."], [str(BIN / "snakemake"), "--lint"]]
    for cmd in checks:
        if _run(cmd, env=_env()) != 0:
            return 1
    if not quick and docs_build() != 0:
        return 1
    return _run([str(BIN / "python"), "-m", "pytest", *_workers(args), *(QUICK if quick else []),
                 *args], env=_env())


def docs_build() -> int:
    """``mkdocs build --strict``: the manual under ``docs/`` into ``site/`` (a broken link, a
    missing page or an unresolved API reference fails)."""
    return _run([str(BIN / "mkdocs"), "build", "--strict", "--quiet"], env=_env())


def main() -> int:
    commands = {"reproduce": reproduce, "report": report, "test": test}
    if len(sys.argv) < 2 or sys.argv[1] not in commands:
        print(__doc__)
        return 2
    return commands[sys.argv[1]](sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
