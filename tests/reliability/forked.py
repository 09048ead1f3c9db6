"""``srbp`` commands, each in a process of its own forked from one that imported srbp once.

The corpus runs a few hundred commands; as ``python -m srbp.cli ...`` each one pays an
interpreter start and the import of pyarrow and pandas (about 0.7 s of CPU for a command that
then takes milliseconds). :class:`ForkedCli` starts one server process that imports
``srbp.cli`` and the given modules, then forks a child per command: the child runs
``srbp.cli.main(argv)`` as ``python -m srbp.cli`` would (``sys.argv``, exit status from the
return value or ``SystemExit``, a traceback and status 1 for an uncaught exception, ``atexit``
handlers run), with its stdout and stderr in files and stdin from ``/dev/null``; the result is
a :class:`subprocess.CompletedProcess` as ``subprocess.run(..., capture_output=True,
text=True)`` gives. The server never runs a command itself, so every child starts from the
same freshly imported state.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

_SERVER = r"""
import importlib, json, os, signal, sys

sys.path.insert(0, sys.argv[1])
from tests.warm_jobs import run_cli

for name in sys.argv[2:]:
    importlib.import_module(name)
import srbp.cli

def child(req):
    code = 1
    try:
        signal.alarm(req["timeout"])
        for fd, path, flags in ((1, req["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
                                (2, req["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
                                (0, os.devnull, os.O_RDONLY)):
            new = os.open(path, flags, 0o644)
            os.dup2(new, fd)
            os.close(new)
        code = run_cli(srbp.cli.__file__, req["argv"])
    finally:
        os._exit(code)

for line in sys.stdin:
    req = json.loads(line)
    pid = os.fork()
    if pid == 0:
        child(req)
    _, status = os.waitpid(pid, 0)
    sys.stdout.write(json.dumps({"returncode": os.waitstatus_to_exitcode(status)}) + "\n")
    sys.stdout.flush()
"""


class ForkedCli:
    """A server process that forks one child per ``srbp`` command (see the module's text).

    ``preload``: modules the server imports besides ``srbp.cli`` (what the commands import
    lazily), so that no child imports them again.
    """

    def __init__(self, preload: tuple[str, ...] = ()) -> None:
        self._proc = subprocess.Popen([sys.executable, "-c", _SERVER, str(REPO), *preload],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self._tmp = tempfile.TemporaryDirectory(prefix="srbp-forked-cli-")

    def run(self, argv: list[str], timeout: int = 120) -> subprocess.CompletedProcess:
        """``srbp ARGV`` in a forked child; killed by SIGALRM after ``timeout`` seconds."""
        out, err = Path(self._tmp.name) / "stdout", Path(self._tmp.name) / "stderr"
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._proc.stdin.write(json.dumps({"argv": argv, "timeout": timeout, "stdout": str(out),
                                           "stderr": str(err)}) + "\n")
        self._proc.stdin.flush()
        reply = self._proc.stdout.readline()
        if not reply:
            raise RuntimeError(f"the srbp fork server ended (status {self._proc.wait()})")
        return subprocess.CompletedProcess(["srbp", *argv], json.loads(reply)["returncode"],
                                           out.read_text(), err.read_text())

    def close(self) -> None:
        """End the server (it exits at the end of its input)."""
        if self._proc.stdin is not None:
            self._proc.stdin.close()
        self._proc.wait(timeout=30)
        self._tmp.cleanup()
