"""``srbp run``: the scheduled command, the workflow run so that no crash needs a person.

    srbp run [--snakemake EXE] [SNAKEMAKE ARGUMENTS ...]
    srbp run --cores 2 --configfile config/config.yaml my-inbox.yaml

Runs ``snakemake --rerun-incomplete ARGUMENTS`` in the working folder (``--directory`` among the
arguments, else the current folder; one line per finished job, :mod:`srbp.progress`), after
three checks:

0. **The config files are read by srbp's bounded YAML loader first** (``config/config.yaml``
   and every ``--configfile``): a duplicate key, a syntax error, an alias bomb or a FIFO is one
   line, exit 2, before Snakemake (which parses a ``--configfile`` itself) sees it.
1. **A live run is refused.** When a results folder that a run in this working folder used
   (recorded in ``.snakemake/srbp-results.json`` when each run starts) is locked by a live
   process (its run lock, :mod:`srbp.io.lock`), ``srbp run`` prints one line naming it (pid,
   host, start) and exits 4, touching nothing.
2. **A dead run's Snakemake lock is removed.** When no live process holds those folders but
   ``.snakemake/locks/`` holds lock files, they were left by a run that died (``kill -9``, the
   OOM killer, a power loss): ``snakemake --unlock`` with the same arguments removes them, and
   ``--rerun-incomplete`` reruns the jobs whose outputs the dead run left incomplete. (A run
   that starts between the check and the run is still refused by the results folder's lock.)

At the end it prints one line per capture group quarantined in the last run's results folder
(:mod:`srbp.quarantine`). Exit status: 0, every job done and nothing quarantined; 3, every job
done and some capture groups quarantined (Snakemake itself exits 0); 4, refused (another run
is live); else Snakemake's own (1: a job failed; a later run retries it).
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from srbp.cliutil import subcommand
from srbp.runargs import config_files, snakemake_executable, working_folder

#: exit status when some capture groups were quarantined (every other job done)
QUARANTINED = 3
#: exit status when another run is live on a results folder of this working folder
REFUSED = 4


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``run`` subcommand (every argument it does not know goes to Snakemake)."""
    p = subcommand(subparsers, "run", "the scheduled workflow run: refuses a live run, "
                   "recovers from a dead one, exit 3 when capture groups were quarantined",
                   __doc__)
    p.add_argument("--snakemake", default=None, metavar="EXE",
                   help="the snakemake executable (default: this Python's Snakemake, one "
                        "line per finished job (srbp.progress), else the one on PATH)")
    p.set_defaults(passthrough=[])


def snakemake_runner(given: str | None = None) -> list[str]:
    """The command that runs Snakemake: ``given``; else this interpreter's Snakemake with the
    one-line-per-job terminal (``python -m srbp.progress``); else the ``snakemake`` on
    ``PATH``."""
    if given:
        return [given]
    if importlib.util.find_spec("snakemake") is not None:
        return [sys.executable, "-m", "srbp.progress"]
    return [snakemake_executable()]


def check_config_files(args: Sequence[str], workdir: Path) -> str | None:
    """The one-line error of the first config file that the bounded loader
    (:func:`srbp.io.yamlfile.load_yaml`: duplicate keys, syntax, alias bombs, FIFOs) refuses,
    or ``None``. Checked before Snakemake, which reads a ``--configfile`` itself and would hang
    on a bomb of nested mappings there."""
    from srbp.errors import ConfigError
    from srbp.io.yamlfile import load_yaml

    for path in config_files(args, workdir):
        if path.exists() or path.is_symlink():
            try:
                load_yaml(path, "configuration file")
            except ConfigError as exc:
                return str(exc)
    return None


def live_holder(workdir: Path) -> tuple[str, str] | None:
    """``(results folder, holder)`` of a live run on a results folder that runs in
    ``workdir`` recorded, or ``None``."""
    from srbp.io.lock import remembered_results, results_lock_holder

    for results in remembered_results(workdir):
        holder = results_lock_holder(results)
        if holder is not None:
            return results, holder
    return None


def stale_locks(workdir: Path) -> list[Path]:
    """Snakemake's lock files in ``workdir`` (stale when no live run holds its results)."""
    folder = workdir / ".snakemake" / "locks"
    return sorted(folder.glob("*.lock")) if folder.is_dir() else []


def run(args: argparse.Namespace) -> int:
    """Check, unlock if stale, run Snakemake; the exit status of the module docstring."""
    from srbp.io.lock import remembered_results
    from srbp.quarantine import quarantine_lines, read_quarantined

    snakemake = snakemake_runner(args.snakemake)
    extra = list(args.passthrough)
    workdir = working_folder(extra)
    bad = check_config_files(extra, workdir)
    if bad is not None:
        print(f"srbp run: error: {bad}", file=sys.stderr)
        return 2
    live = live_holder(workdir)
    if live is not None:
        print(f"srbp run: refused: {live[0]}: results folder is in use by a live run "
              f"({live[1]}); nothing done", file=sys.stderr)
        return REFUSED
    locks = stale_locks(workdir)
    if locks:
        print(f"srbp run: {len(locks)} Snakemake lock file(s) in {workdir / '.snakemake'} and "
              "no live run: left by a run that died; unlocking", file=sys.stderr, flush=True)
        done = subprocess.run([*snakemake, *extra, "--unlock"], check=False)
        if done.returncode != 0:
            return done.returncode
    status = subprocess.run([*snakemake, "--rerun-incomplete", *extra], check=False).returncode
    if status != 0:
        return status
    last = remembered_results(workdir, last=True)
    found = read_quarantined(last[0]) if last else []
    if found:
        print(f"srbp run: {len(found)} capture group(s) quarantined (every other job done; "
              "each retried when its files change):", file=sys.stderr)
        for line in quarantine_lines(found, "  "):
            print(line, file=sys.stderr)
        return QUARANTINED
    return 0
