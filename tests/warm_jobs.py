"""The ``srbp`` jobs of a test's Snakemake run, each forked from one process that imported
srbp and its heavy dependencies once (a "warm" run).

A workflow job is ``srbp STAGE ARGS > LOG 2>&1`` in ``bash -c``; as a new interpreter it
pays about a second of CPU to import NumPy, pandas, pyarrow, numba, Dask and scikit-learn and
to load numba's cache before work that takes milliseconds on the tests' small studies. In a
warm run (:func:`warm_srbp`), ``BASH_ENV`` makes every job's ``bash`` define ``srbp`` as a
function that runs :data:`SHIM`: the shim sends its arguments, working folder, environment,
umask and standard streams (the file descriptors themselves) to this module's server over a
Unix socket and exits with the status the server reports. The server forks a handler per
request, which forks the worker that runs ``srbp.cli.main(argv)`` as the ``srbp`` console
script would (``sys.argv``, the environment and working folder of the job, its streams, exit
status from the return value or ``SystemExit``, ``atexit`` handlers run) and reports its exit
status; if the shim goes away (Snakemake killed the job), the handler kills the worker.

The server never runs a command itself, so every job starts from the same freshly imported
state. One server serves the test process (an xdist worker) from its first warm run to its end
(:func:`stop_server`, called at the end of the session; the server also ends with its parent).
Its jobs share one string hash seed where separate processes each draw their own:
``tests/workflow/test_reproducible.py`` compares a warm run with a cold one (the console script
in every job) byte for byte, which also shows that a warm run writes what a plain one does.
BLAS threads follow the job's ``OPENBLAS_NUM_THREADS`` (which Snakemake sets to the job's
threads). The tests that check how jobs find ``srbp`` or that kill a run's process group run
cold (``Workflow.run(warm=False)``).
"""

from __future__ import annotations

import atexit
import contextlib
import importlib
import json
import os
import select
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Iterator
from pathlib import Path

HERE = Path(__file__).resolve()
#: the client run by each job (stdlib only, started with ``python -I -S``)
SHIM = HERE.with_name("warm_shim.py")
#: imported by the server before it forks: what the stages import lazily
PRELOAD = (
    "numpy", "pandas", "pyarrow", "pyarrow.parquet", "pyarrow.compute", "pyarrow.dataset",
    "yaml", "jsonschema", "numba", "numba.np.arraymath", "dask", "dask.array",
    "dask.threaded", "threadpoolctl", "scipy.stats", "sklearn.svm", "sklearn.preprocessing",
    "sklearn.model_selection", "matplotlib", "matplotlib.pyplot",
)
#: the thread variables Snakemake sets for a job (to its threads) and the server starts with
THREAD_VARS = ("OMP_NUM_THREADS", "GOTO_NUM_THREADS", "OPENBLAS_NUM_THREADS",
               "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
_HEADER = struct.Struct("!Q")


def _recv_exactly(conn: socket.socket, n: int) -> bytes:
    chunks, got = [], 0
    while got < n:
        chunk = conn.recv(min(n - got, 1 << 20))
        if not chunk:
            raise EOFError("the shim closed the connection")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _worker(req: dict, fds: list[int]) -> None:
    """Run one ``srbp`` command in this (forked) process; never returns."""
    code = 1
    try:
        for target, fd in enumerate(fds):
            os.dup2(fd, target)
            os.close(fd)
        os.chdir(req["cwd"])
        os.umask(req["umask"])
        os.environ.clear()
        os.environ.update(req["env"])
        threads = os.environ.get("OPENBLAS_NUM_THREADS", "1")
        if threads != "1" and threads.isdigit():
            from threadpoolctl import threadpool_limits

            threadpool_limits(int(threads))
        code = run_cli(req["script"], req["argv"])
    finally:
        os._exit(code)


def run_cli(script: str, argv: list[str]) -> int:
    """``srbp ARGV`` in this process as the console script ``script`` runs it: ``sys.argv``,
    the exit status from the return value or ``SystemExit``, a traceback and status 1 for an
    uncaught exception, ``atexit`` handlers run and the streams flushed (the caller then
    leaves with ``os._exit``)."""
    import srbp.cli

    sys.argv = [script, *argv]
    try:
        code = srbp.cli.main(argv)
    except SystemExit as exc:
        code = exc.code
    except BaseException:
        traceback.print_exc()
        code = 1
    if code is None:
        code = 0
    elif not isinstance(code, int):
        print(code, file=sys.stderr)
        code = 1
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    return code


def _handle(conn: socket.socket) -> None:
    """One request: fork the worker, report its exit status (or kill it if the shim left)."""
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)
    msg, fds, _, _ = socket.recv_fds(conn, _HEADER.size, 3)
    req = json.loads(_recv_exactly(conn, _HEADER.unpack(msg)[0]))
    pid = os.fork()
    if pid == 0:
        conn.close()
        _worker(req, fds)
    for fd in fds:
        os.close(fd)
    pidfd = os.pidfd_open(pid)
    while True:
        ready, _, _ = select.select([conn, pidfd], [], [])
        if pidfd in ready:
            break
        if not conn.recv(1):  # the shim is gone: so is the job
            os.kill(pid, signal.SIGKILL)
            break
    _, status = os.waitpid(pid, 0)
    with contextlib.suppress(OSError):
        conn.sendall(struct.pack("!i", os.waitstatus_to_exitcode(status)))


def _load_dtw_kernels() -> None:
    """Call the DTW kernels once on three tiny sequences (ordered and unordered, with and
    without a window), so that numba's cached machine code is loaded before the fork."""
    import numpy as np

    from srbp.dtw.matrix import cross_distances, distance_matrix

    rng = np.random.default_rng(0)
    seqs = [rng.random((n, 4)) for n in (5, 6, 7)]
    perms = np.array([[0, 1, 2, 3], [2, 3, 0, 1]])
    for window in (None, 2):
        distance_matrix(seqs, window=window)
        distance_matrix(seqs, window=window, perms=perms, return_permutation=True)
        cross_distances(seqs[:1], seqs, window=window)


def serve(path: str) -> None:
    """Import :data:`PRELOAD` and srbp's stages, then fork a handler per connection."""
    with contextlib.suppress(OSError, AttributeError):  # Linux: end with the test process
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    import matplotlib

    matplotlib.use("Agg")
    for name in PRELOAD:
        importlib.import_module(name)
    import srbp.cli

    for module, _ in srbp.cli.STAGES.values():
        importlib.import_module(module)
    _load_dtw_kernels()
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path + ".tmp")
    server.listen(64)
    os.rename(path + ".tmp", path)  # ready: the socket appears once the imports are done
    handlers: set[int] = set()
    stopping = False

    def reap(*_) -> None:  # waited for, so that their CPU time counts as this process's
        for pid in list(handlers):
            if os.waitpid(pid, os.WNOHANG)[0]:
                handlers.discard(pid)

    def stop(*_) -> None:
        nonlocal stopping
        stopping = True
        server.close()

    signal.signal(signal.SIGCHLD, reap)
    signal.signal(signal.SIGTERM, stop)
    sys.stdout.flush()
    sys.stderr.flush()
    while not stopping:
        try:
            conn, _ = server.accept()
        except OSError:
            break
        pid = os.fork()
        if pid == 0:
            server.close()
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            try:
                _handle(conn)
            finally:
                os._exit(0)
        handlers.add(pid)
        conn.close()
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)
    for pid in handlers:
        os.waitpid(pid, 0)


class _Server:
    """The server of this process (one per test session or xdist worker), started on first
    use and ended at exit."""

    proc: subprocess.Popen | None = None
    rc = ""

    @classmethod
    def bashrc(cls) -> str:
        """``BASH_ENV`` file defining the ``srbp`` function (starts the server if needed)."""
        if cls.proc is None or cls.proc.poll() is not None:
            tmp = tempfile.mkdtemp(prefix="srbp-warm-")
            sock = os.path.join(tmp, "server.sock")
            script = str(Path(sys.executable).parent / "srbp")
            cls.rc = os.path.join(tmp, "bashrc")
            with open(cls.rc, "w") as f:
                f.write(f"srbp() {{ {sys.executable} -I -S {SHIM} {sock} {script} \"$@\"; }}\n")
            env = {**os.environ, **dict.fromkeys(THREAD_VARS, "1")}
            cls.proc = subprocess.Popen([sys.executable, str(HERE), sock], env=env,
                                        stdin=subprocess.DEVNULL, start_new_session=True)
            atexit.register(cls.stop, cls.proc, tmp)
            deadline = time.monotonic() + 120
            while not os.path.exists(sock):
                if cls.proc.poll() is not None:
                    raise RuntimeError(f"the warm srbp server ended ({cls.proc.returncode})")
                if time.monotonic() > deadline:
                    raise RuntimeError("the warm srbp server did not start in 120 s")
                time.sleep(0.05)
        return cls.rc

    @staticmethod
    def stop(proc: subprocess.Popen, tmp: str) -> None:
        if proc.poll() is not None:
            return
        proc.terminate()  # it waits for its handlers (their CPU time counts as its own)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # anything left
        shutil.rmtree(tmp, ignore_errors=True)


def stop_server() -> None:
    """End this process's server, if it runs (its jobs have ended with their runs)."""
    if _Server.proc is not None:
        _Server.stop(_Server.proc, os.path.dirname(_Server.rc))
        _Server.proc = None


@contextlib.contextmanager
def warm_srbp(env: dict[str, str] | None = None) -> Iterator[dict[str, str]]:
    """Yields the environment (``env``, default this process's, with ``BASH_ENV`` set) under
    which a run's jobs are forked from this process's server (started on first use, ended at
    exit)."""
    yield {**(os.environ if env is None else env), "BASH_ENV": _Server.bashrc()}


if __name__ == "__main__":
    serve(sys.argv[1])
