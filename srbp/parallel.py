"""Local Dask schedulers for the work inside one job (Snakemake spreads the jobs)."""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

#: Names of the local schedulers a job can use instead of a ``distributed`` address.
LOCAL_SCHEDULERS = ("threads", "processes", "synchronous")

#: A ``distributed`` scheduler address: an optional protocol (``tcp``, ``tls``, ``ucx``, ``ws``,
#: ``wss``), a host name, IPv4 address or bracketed IPv6 address, an optional port 1..65535
#: (``tcp://10.0.0.5:8786``, ``sched.lan``, ``tls://[::1]:8786``), or the ``inproc://`` address
#: of a scheduler in this process (a ``LocalCluster(processes=False)``). Nothing else: no spaces,
#: ``;`` or quotes. ``workflow/schemas/config.schema.yaml`` checks ``dask_scheduler`` with the
#: same pattern.
ADDRESS_PATTERN = re.compile(
    r"^(?:(?:(?:tcp|tls|ucx|ws|wss)://)?"
    r"(?:[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?|\[[0-9A-Fa-f:.]+\])"
    r"(?::(?:[1-9][0-9]{0,3}|[1-5][0-9]{4}|6[0-4][0-9]{3}|65[0-4][0-9]{2}|655[0-2][0-9]"
    r"|6553[0-5]))?"
    r"|inproc://[0-9A-Za-z.:]+/[0-9]+/[0-9]+)$"  # a scheduler in this process (LocalCluster)
)


def check_address(address: str, what: str = "scheduler address") -> str:
    """``address`` when it is a scheduler address (:data:`ADDRESS_PATTERN`), else a one-line
    :class:`~srbp.errors.ConfigError` naming it."""
    from srbp.errors import ConfigError

    if not isinstance(address, str) or not ADDRESS_PATTERN.match(address):
        raise ConfigError(f"{what} {address!r} is not a scheduler address: "
                          "[tcp://]host[:port], e.g. tcp://10.0.0.5:8786")
    return address


def scheduler_address(text: str) -> str:
    """``argparse`` type of an option that takes a ``distributed`` scheduler address."""
    import argparse

    from srbp.errors import ConfigError

    try:
        return check_address(text, "")
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc).strip()) from None


def scheduler_choice(text: str) -> str:
    """``argparse`` type of an option that takes a local scheduler's name
    (:data:`LOCAL_SCHEDULERS`) or a ``distributed`` address."""
    return text if text in LOCAL_SCHEDULERS else scheduler_address(text)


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

    An ``address`` that is not one (:data:`ADDRESS_PATTERN`) is a
    :class:`~srbp.errors.ConfigError`. Waits at most ``timeout`` seconds (default
    :func:`scheduler_timeout`) for the scheduler to answer and for a worker to join; otherwise
    raises :class:`~srbp.errors.SchedulerError`, one line naming the scheduler (instead of
    waiting for ever on a cluster without workers).
    """
    from distributed import Client

    from srbp.errors import SchedulerError

    check_address(address)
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
