"""Local Dask schedulers for the work inside one job (Snakemake spreads the jobs)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: Names of the local schedulers a job can use instead of a ``distributed`` address.
LOCAL_SCHEDULERS = ("threads", "processes", "synchronous")


def local_get(name: str | None) -> Callable[..., Any]:
    """The ``get`` function of a local Dask scheduler (``None`` = ``"threads"``).

    Passing the function rather than its name keeps ``dask.compute`` from importing
    ``distributed`` to look for a default client (about 0.25 s per job).
    """
    name = name or "threads"
    if name == "threads":
        import dask.threaded

        return dask.threaded.get
    if name == "processes":
        import dask.multiprocessing

        return dask.multiprocessing.get
    if name == "synchronous":
        import dask.local

        return dask.local.get_sync
    raise ValueError(f"local scheduler must be one of {LOCAL_SCHEDULERS}, not {name!r}")


#: Seconds a job waits for a ``distributed`` scheduler to answer and for its first worker
#: (``SRBP_SCHEDULER_TIMEOUT`` overrides it).
SCHEDULER_TIMEOUT_S = 60.0


def scheduler_timeout() -> float:
    """The bounded wait for a scheduler and its first worker, seconds."""
    import os

    from srbp.errors import ConfigError

    text = os.environ.get("SRBP_SCHEDULER_TIMEOUT")
    if not text:
        return SCHEDULER_TIMEOUT_S
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"SRBP_SCHEDULER_TIMEOUT={text!r}: not a number of seconds") from None
    if value <= 0:
        raise ConfigError(f"SRBP_SCHEDULER_TIMEOUT={text!r}: must be > 0")
    return value


def connect(address: str, timeout: float | None = None) -> Any:
    """A ``distributed.Client`` on ``address`` that has at least one worker.

    Waits at most ``timeout`` seconds (default :func:`scheduler_timeout`) for the scheduler to
    answer and for a worker to join; otherwise raises :class:`~srbp.errors.SchedulerError`, one
    line naming the scheduler (instead of waiting for ever on a cluster without workers).
    """
    from distributed import Client

    from srbp.errors import SchedulerError

    timeout = scheduler_timeout() if timeout is None else timeout
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(
            f"scheduler {address}: no answer within {timeout:g} s ({type(exc).__name__}); "
            "is `dask scheduler` running there?"
        ) from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError):
        client.close()
        raise SchedulerError(
            f"scheduler {address}: no worker joined within {timeout:g} s; start one with "
            f"`dask worker {address}` (SRBP_SCHEDULER_TIMEOUT sets the wait)"
        ) from None
    return client


def describe_client(client: Any) -> str:
    """``distributed tcp://host:8786 (2 workers, 4 threads)`` for the logs."""
    threads = client.nthreads()
    return (f"distributed {client.scheduler.address} ({len(threads)} worker(s), "
            f"{sum(threads.values())} thread(s))")
