"""Feature extraction of one capture group: frames Parquet in, features Parquet out, with Dask.

Output format (one file per group and feature set, written atomically):

- ``sequence_id``: dictionary<int32, string>, as in the frames file;
- ``frame``: int32, 0-based frame index within the sequence;
- one float64 column per feature, named as the feature functions name them;
- rows of a sequence are contiguous and ordered by frame; sequences in frames-file order;
- schema metadata ``srbp`` (JSON): ``feature_set``, ``kind``, ``params``, ``params_digest``,
  ``code_version``, ``topology``, ``topology_digest``, ``persons``, ``n_sequences``,
  ``n_frames``, ``n_nan_frames``, ``nan_frames`` ({sequence_id: [frame, ...]}), ``frames_file``,
  ``package_version``; each field's metadata ``description`` gives its meaning and unit.

Parallelism: one Dask task per sequence. ``threads == 1`` without ``scheduler`` runs the tasks in
the calling thread (no Dask start-up). Otherwise the local *threaded* scheduler with exactly
``threads`` workers is the default: Qhull and numpy release the GIL for most of the work
(see ``benchmarks/bench_features.py``). ``scheduler="processes"`` uses Dask's local process pool;
an address such as ``"tcp://host:8786"`` runs the tasks on that distributed cluster.
BLAS pools are limited to one thread per worker so workers do not oversubscribe the cores.
"""

from __future__ import annotations

import logging
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from srbp.errors import InputError, SrbpError
from srbp.features.featuresets import FeatureSpec, as_spec, compute, params_digest
from srbp.features.relations import check_people
from srbp.frames import read_captures
from srbp.io.parquet import read_metadata, with_metadata, write_atomic
from srbp.io.paths import recorded_one
from srbp.parallel import LOCAL_SCHEDULERS, connect, describe_client, local_get
from srbp.topology import Topology, builtin_names, from_dict, load

log = logging.getLogger(__name__)

_BLAS_LIMITED = False


@dataclass(frozen=True)
class ExtractResult:
    """Summary of one :func:`extract_group` run."""

    path: Path
    feature_set: str
    n_sequences: int
    n_frames: int
    n_features: int
    n_nan_frames: int
    seconds: float
    scheduler: str

    def to_dict(self) -> dict[str, Any]:
        return {**self.__dict__, "path": str(self.path)}


def _limit_blas() -> None:
    """Limit BLAS/OpenMP pools to one thread, once per process (workers call it too)."""
    global _BLAS_LIMITED
    if not _BLAS_LIMITED:
        from threadpoolctl import threadpool_limits  # slow to import: once, when first needed

        threadpool_limits(1)
        _BLAS_LIMITED = True


def _canonical(topology: Topology) -> Topology:
    """The built-in topology with the same content, if any, else ``topology``.

    The frames metadata is JSON with sorted keys, which reorders the ``limbs`` mapping (and so
    the limb-group column order) without changing the digest; the built-in keeps file order.
    """
    for name in builtin_names():
        builtin = load(name)
        if builtin.digest == topology.digest:
            return builtin
    return topology


def sequence_features(
    spec: FeatureSpec, positions: np.ndarray, topology: Topology, persons: Sequence[str]
) -> tuple[np.ndarray, list[str], list[int]]:
    """One task: :func:`~srbp.features.featuresets.compute` with BLAS limited to one thread."""
    _limit_blas()
    return compute(spec, positions, topology, persons)


def _run_local(
    tasks: list[tuple], threads: int, scheduler: str | None, report: Callable[[int], None]
) -> list[tuple]:
    if threads == 1 and scheduler is None:
        out = []
        for args in tasks:
            out.append(sequence_features(*args))
            report(len(out))
        return out
    import dask
    from dask.callbacks import Callback

    done = [0]

    def posttask(key, result, dsk, state, worker_id) -> None:
        name = key[0] if isinstance(key, tuple) else key
        if str(name).startswith("srbp-features-"):
            done[0] += 1
            report(done[0])

    delayed = [
        dask.delayed(sequence_features, pure=False)(*args, dask_key_name=f"srbp-features-{i}")
        for i, args in enumerate(tasks)
    ]
    with Callback(posttask=posttask):
        return list(dask.compute(*delayed, scheduler=local_get(scheduler), num_workers=threads))



def _run_distributed(
    tasks: list[tuple], address: str, report: Callable[[int], None],
    say: Callable[[str], None] = log.info,
) -> list[tuple]:
    from distributed import as_completed

    run = uuid.uuid4().hex  # unique per call: jobs sharing a cluster never share a task key
    with connect(address) as client:
        say(f"features: {len(tasks)} sequences on {describe_client(client)}")
        futures = [
            client.submit(sequence_features, *args, key=f"srbp-features-{i}-{run}")
            for i, args in enumerate(tasks)
        ]
        for k, _ in enumerate(as_completed(futures), start=1):
            report(k)
        return client.gather(futures)


def _table(captures: list, results: list[tuple], spec: FeatureSpec) -> pa.Table:
    columns = results[0][1]
    for cap, (_, cols, _) in zip(captures, results, strict=True):
        if cols != columns:
            raise SrbpError(
                f"{cap.sequence_id}: its features have other columns than the group's first "
                f"sequence (persons {cap.persons}); a group must hold one cast of people"
            )
    values = np.concatenate([r[0] for r in results], axis=0)
    lengths = [len(r[0]) for r in results]
    seq = pa.DictionaryArray.from_arrays(
        pa.array(np.repeat(np.arange(len(captures), dtype=np.int32), lengths)),
        pa.array([c.sequence_id for c in captures], type=pa.string()),
    )
    frame = pa.array(np.concatenate([np.arange(n, dtype=np.int32) for n in lengths]))
    by_column = np.ascontiguousarray(values.T)
    arrays = [seq, frame, *(pa.array(by_column[k]) for k in range(by_column.shape[0]))]
    return pa.Table.from_arrays(arrays, names=["sequence_id", "frame", *columns])


def extract_group(frames_path: str | Path, out_path: str | Path, name: str,
                  spec: FeatureSpec | Mapping[str, Any], **options: Any) -> ExtractResult:
    """Compute feature set ``name`` (``spec``) for every sequence of the frames file
    ``frames_path`` into ``out_path``: :func:`extract_groups` for one group; ``options`` are
    its ``threads``, ``scheduler``, ``topology`` and ``progress``."""
    return extract_groups([(frames_path, out_path)], name, spec, **options)[0]


def _group_topology(frames_path: str | Path, topology: Topology | None) -> Topology:
    if topology is not None:
        return topology
    meta = read_metadata(frames_path)
    if "topology" not in meta:
        raise SrbpError(f"{frames_path}: no topology in the metadata; is it a frames file?")
    return _canonical(from_dict(meta["topology"], source=f"{frames_path}:metadata"))


def extract_groups(
    pairs: Sequence[tuple[str | Path, str | Path]],
    name: str,
    spec: FeatureSpec | Mapping[str, Any],
    threads: int = 1,
    scheduler: str | None = None,
    topology: Topology | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[ExtractResult]:
    """Compute feature set ``name`` (``spec``) for every sequence of several groups, in one
    Dask graph.

    The sequences of all groups are one pool of tasks, so the workers stay busy across group
    boundaries (a small group alone leaves a worker idle at its end); the groups' files are
    written when every sequence is done, so the job holds every sequence's positions and
    features until then (memory linear in the frames: about 150 MiB per 1,000 NTU-like
    sequences, ``benchmarks/bench_scale.py``).

    Parameters
    ----------
    pairs:
        ``(frames_path, out_path)`` of each group: a frames Parquet file of one capture group
        (:func:`srbp.frames.write_frames`) and the features Parquet file to write (atomically;
        format in the module docstring).
    name:
        the feature set's name (config key), stored in the metadata.
    spec:
        a :class:`FeatureSpec` or its config dict.
    threads:
        Dask workers of the local scheduler (exactly this many).
    scheduler:
        ``None`` (local threads), ``"threads"``, ``"processes"``, ``"synchronous"``, or the
        address of a distributed scheduler (``distributed.Client(address)``).
    topology:
        defaults to the topology stored in each frames file.
    progress:
        called with a progress line; defaults to ``logging`` at INFO (stderr under the CLI).
    """
    t0 = time.perf_counter()
    spec = as_spec(spec)
    if threads < 1:
        raise InputError(f"threads must be >= 1, not {threads}")
    say = progress or log.info
    groups, tasks = _group_tasks(pairs, name, spec, topology)
    n = len(tasks)
    where = Path(pairs[0][0]).name if len(pairs) == 1 else f"{len(pairs)} groups"
    step = max(1, n // 10)

    def report(k: int) -> None:
        if k == n or k % step == 0:
            say(f"features {name}: {k}/{n} sequences of {where}")

    local = scheduler is None or scheduler in LOCAL_SCHEDULERS
    if local:
        _limit_blas()
        results = _run_local(tasks, threads, scheduler, report)
        used = "inline" if threads == 1 and scheduler is None else f"{scheduler or 'threads'}"
        used += f" x{threads}"
    else:
        results = _run_distributed(tasks, scheduler, report, say)
        used = f"distributed {scheduler}"
    compute_s = time.perf_counter() - t0
    out = []
    for frames_path, out_path, topo, captures, first in groups:
        t1 = time.perf_counter()
        res = _write_group(frames_path, out_path, name, spec, topo, captures,
                           results[first : first + len(captures)])
        seconds = compute_s * len(captures) / n + time.perf_counter() - t1
        say(
            f"features {name}: {res.n_sequences} sequences, {res.n_frames} frames, "
            f"{res.n_features} features, {res.n_nan_frames} NaN frames ({used}) -> {res.path}"
        )
        out.append(ExtractResult(res.path, name, res.n_sequences, res.n_frames, res.n_features,
                                 res.n_nan_frames, seconds, used))
    say(f"features {name}: {n} sequences in {len(pairs)} group(s), "
        f"{time.perf_counter() - t0:.2f} s ({used})")
    return out


def _group_tasks(pairs: Sequence[tuple[str | Path, str | Path]], name: str, spec: FeatureSpec,
                 topology: Topology | None) -> tuple[list[tuple], list[tuple]]:
    """Each group's ``(frames_path, out_path, topology, captures, first task)`` and the tasks
    (one a sequence) of all groups, in order; the groups' people checked against ``spec``."""
    groups = []
    tasks: list[tuple] = []
    for frames_path, out_path in pairs:
        topo = _group_topology(frames_path, topology)
        captures = list(read_captures(frames_path, topo))
        if not captures:
            raise SrbpError(f"{frames_path}: no sequences")
        if spec.kind == "srbp":
            few = min(captures, key=lambda c: c.n_persons)
            check_people(few.n_persons, spec.pairs, f"{frames_path}: {few.sequence_id}: "
                         f"feature set {name}")
        groups.append((frames_path, out_path, topo, captures, len(tasks)))
        tasks += [(spec, c.positions, topo, c.persons) for c in captures]
    return groups, tasks


def _write_group(
    frames_path: str | Path,
    out_path: str | Path,
    name: str,
    spec: FeatureSpec,
    topology: Topology,
    captures: list,
    results: list[tuple],
) -> ExtractResult:
    """Write one group's features file (atomically) from its sequences' task results."""
    n = len(captures)
    nan_frames = {c.sequence_id: r[2] for c, r in zip(captures, results, strict=True) if r[2]}
    n_nan = sum(len(v) for v in nan_frames.values())
    for sid, frames in nan_frames.items():
        log.warning("features %s: %s: %d NaN frame(s): %s", name, sid, len(frames), frames[:20])
    table = _table(captures, results, spec)
    n_frames = table.num_rows
    meta = {
        "kind": spec.kind,
        "feature_set": name,
        "params": spec.params,
        "params_digest": params_digest(spec),
        "code_version": spec.code_version,
        "topology": topology.name,
        "topology_digest": topology.digest,
        "persons": list(captures[0].persons),
        "n_sequences": n,
        "n_frames": n_frames,
        "n_nan_frames": n_nan,
        "nan_frames": nan_frames,
        "frames_file": recorded_one(frames_path, [out_path]),  # relative: see srbp.io.paths
    }
    docs = {
        "sequence_id": "unique sequence id '<dataset>/<group>/<class>/<seq>'",
        "frame": "0-based frame index within the sequence (int32)",
    }
    unit = spec.unit
    docs.update({c: f"{spec.kind} {c}: {unit}" for c in table.column_names[2:]})
    out = write_atomic(with_metadata(table, meta, docs), out_path)
    return ExtractResult(out, name, n, n_frames, table.num_columns - 2, n_nan, 0.0, "")
