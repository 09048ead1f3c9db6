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
