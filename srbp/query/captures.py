"""New captures for ``srbp query``: read with the ingest's readers, featurised like the library.

A capture is named by a path: one file (or, for SBU, a sequence folder) holding every person,
or one file per person joined by ``+`` (``18_01.bvh+19_01.bvh``: persons A, B in that order;
a path that exists as written is one file, ``+`` and all). It is read by the reader of the
library dataset's kind (:meth:`srbp.datasets.kind.DatasetKind.read_capture`) with the library
dataset's settings, as its ingest read the library's own files:

``sbu`` (and ``synthetic``, whose sequences are SBU-shaped)
    an SBU ``skeleton_pos.txt`` or its sequence folder (:func:`srbp.datasets.sbu.read_file`).
``bvh``
    BVH files: the dataset's units, ``drop_frames``, per-file ``files`` settings (matched by
    file name), ``fps``, ``map_to`` and ``fps_out`` (:func:`srbp.datasets.bvh.read_take`).
``table``
    a joint table: the dataset's format, layout, columns, persons, units, scale/offset, up
    axis, fps or time column, ``map_to``, ``fps_out``, ``max_gap_s``
    (:func:`srbp.datasets.table.read_sequence`).

The settings are those the library's index records (``dataset_kind``, ``dataset_settings``
in its metadata, written by ``srbp index`` from the dataset's config entry:
:func:`library_dataset`), or a ``--capture-spec`` given to ``srbp query``
(:func:`capture_spec`): words merged in order, each a YAML file holding a dataset entry,
``CONFIG.yaml:DATASET`` (the entry ``datasets.DATASET`` of a workflow configuration, its
``kind`` defaulting to the dataset's name as in the workflow: ``config/cmu_pairs.yaml:cmu``),
or JSON, YAML or ``KEY=VALUE`` text (``fps_out=15``). Relative paths in an entry (``root``, a
``topology`` or ``map_to`` file) are read from the current folder, as the workflow reads its
configuration from the folder it runs in. A rejected file raises the reader's one-line
:class:`~srbp.errors.CaptureError` (file, line or frame, what is wrong); a capture in another
format than the settings read (a BVH file for an SBU library: :func:`sniff_kind`) is refused
in one line suggesting ``--capture-spec`` with an example; a capture whose skeleton differs
from the library's is a :class:`ConfigError`.

Frame rate: a capture must have the library's rate (the ``fps`` its frames files record,
:func:`library_rates`). One recorded at another rate is resampled to it when the settings the
captures are read with resample to that rate (``fps_out``), else refused in one line naming
both rates (:func:`at_library_rate`); the same for ingested frames (``srbp query --frames``,
the inbox).

Features are computed by the feature code of the library
(:func:`srbp.features.featuresets.compute`, with the library's topology), NaN frames
interpolated as the DTW stage does, then transformed, scaled and joined as each
representation of the model says.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from srbp.datasets.registry import DatasetSpec
from srbp.dtw.store import _fill_nan
from srbp.errors import CaptureError, ConfigError
from srbp.features.featuresets import FeatureSpec, compute
from srbp.frames import Capture
from srbp.io.parquet import read_metadata
from srbp.layout import Layout
from srbp.topology import Topology

#: what an index's metadata records of its dataset, read to read captures like the library's
#: (``srbp index`` writes them: :func:`srbp.ingest.build_index`)
INDEX_KEYS = ("dataset_kind", "dataset_settings")


@dataclass
class Featurised:
    """One capture's features: ``blocks[name]`` (T, K) float64 per feature set (NaN frames
    interpolated), ``columns[name]`` the column names, ``capture`` the capture itself."""

    capture: Capture
    blocks: dict[str, np.ndarray]
    columns: dict[str, list[str]]


def capture_files(name: str | Path) -> list[Path]:
    """The files of a capture argument: itself when it exists (or has no ``+``), else its
    ``+``-separated parts (one file per person)."""
    text = str(name)
    path = Path(text)
    if path.exists() or "+" not in text:
        return [path]
    return [Path(part) for part in text.split("+")]


def library_dataset(results: str | Path, dataset: str) -> DatasetSpec:
    """The library dataset as its index records it (kind and settings).

    The index's metadata must hold :data:`INDEX_KEYS` (``srbp index`` writes them); an index
    without them is of another format: a one-line :class:`ConfigError` asking for a rerun of
    ``srbp index`` or a ``--capture-spec``.
    """
    index = Path(Layout(str(results)).index(dataset))
    if not index.is_file():
        raise ConfigError(f"{index}: no index of the library dataset {dataset!r} (run the "
                          "workflow for it)")
    meta = read_metadata(index)
    missing = [k for k in INDEX_KEYS if k not in meta]
    if missing:
        raise ConfigError(f"{index}: an index of another format (no {', '.join(missing)} in its "
                          f"metadata) does not record the settings of dataset {dataset!r}: "
                          "rerun the workflow (or srbp index), or give --capture-spec")
    return DatasetSpec.from_dict(dataset, {"kind": meta["dataset_kind"],
                                           **(meta["dataset_settings"] or {})})


def capture_spec(words: Sequence[str]) -> dict[str, Any]:
    """The dataset entry of a ``--capture-spec`` (see the module docstring): each word a YAML
    file of a dataset entry, ``CONFIG.yaml:DATASET``, or JSON / YAML / ``KEY=VALUE`` text
    (:func:`srbp.cliutil.parse_spec`), merged in order. Raises a one-line ConfigError."""
    from srbp.cliutil import parse_spec

    out: dict[str, Any] = {}
    for word in words:
        entry = _spec_file(word)
        out.update(parse_spec([word], "--capture-spec") if entry is None else entry)
    return out


def _spec_file(word: str) -> dict[str, Any] | None:
    """The dataset entry a ``--capture-spec`` word names as a file (``None``: not a file)."""
    from srbp.io.yamlfile import load_yaml

    text = word.strip()
    if not text or text.startswith(("{", "[")) or "\n" in text:
        return None
    path, name = Path(text), None
    if not path.is_file():
        head, sep, tail = text.rpartition(":")
        if not (sep and tail and Path(head).is_file()):
            if text.endswith((".yaml", ".yml", ".json")):
                raise ConfigError(f"--capture-spec {text}: no such file")
            return None
        path, name = Path(head), tail
    data = load_yaml(path, "--capture-spec file")
    if not isinstance(data, Mapping):
        raise ConfigError(f"--capture-spec {text}: {path} holds no mapping (a dataset entry, "
                          "or a configuration with datasets:)")
    datasets = data.get("datasets")
    names = ", ".join(datasets) if isinstance(datasets, Mapping) else ""
    if name is None:
        if names:
            raise ConfigError(f"--capture-spec {text}: a configuration; name one of its "
                              f"datasets ({names}): --capture-spec {path}:NAME")
        return dict(data)
    if not isinstance(datasets, Mapping) or not isinstance(datasets.get(name), Mapping):
        raise ConfigError(f"--capture-spec {text}: {path} has no dataset {name!r} "
                          f"(datasets: {names or 'none'})")
    return {"kind": name, **datasets[name]}  # the kind defaults to the name, as in a config


def capture_dataset(name: str, spec: Mapping[str, Any]) -> DatasetSpec:
    """A ``--capture-spec`` (a dataset entry with its ``kind``) as a dataset named ``name``."""
    if "kind" not in spec:
        raise ConfigError("--capture-spec: name the captures' kind (kind: sbu, bvh or table)")
    return DatasetSpec.from_dict(name, dict(spec))


def capture_topology(spec: DatasetSpec) -> Topology | None:
    """The skeleton ``spec``'s captures are read on (``None``: the ingest's default)."""
    return spec.kind_impl.capture_topology(spec)


def read_capture(path: str | Path, spec: DatasetSpec | None = None,
                 rates: Sequence[float] = ()) -> Capture:
    """Read one capture (see the module docstring) with ``spec``'s reader and settings
    (default: an SBU capture); raises :class:`CaptureError`, also for a capture in another
    format (``rates``: the library's frame rates, for the example the message gives)."""
    if spec is None:
        spec = DatasetSpec.from_dict("query", {"kind": "sbu"})
    files = capture_files(path)
    for f in files:
        if not f.exists():
            raise CaptureError(f, "no such file or folder")
    check_format(files, spec, rates)
    return spec.kind_impl.read_capture(spec, files, "+".join(f.name for f in files))


#: what :func:`sniff_kind` calls each format, and what the settings of that kind read
FORMATS = {"bvh": "a BVH file", "table": "a joint table",
           "sbu": "an SBU skeleton_pos.txt or its folder"}
_TABLE_SUFFIXES = (".csv", ".tsv", ".tab", ".parquet", ".pq")


def sniff_kind(path: Path) -> str | None:
    """The kind whose format ``path`` has, told from its name and first bytes: ``bvh`` (a
    file starting with ``HIERARCHY``), ``table`` (``.csv``, ``.tsv``, ``.tab``, ``.parquet``,
    ``.pq``), ``sbu`` (a folder or a ``skeleton_pos.txt``); ``None``: cannot tell."""
    if path.is_dir() or path.name == "skeleton_pos.txt":
        return "sbu"
    if not path.is_file():
        return None
    with open(path, "rb") as fh:
        head = fh.read(64)
    if head.lstrip(b"\xef\xbb\xbf \t\r\n").upper().startswith(b"HIERARCHY"):
        return "bvh"
    return "table" if path.suffix.lower() in _TABLE_SUFFIXES else None


def check_format(files: Sequence[Path], spec: DatasetSpec, rates: Sequence[float] = ()) -> None:
    """Refuse captures whose files are all of one other kind than ``spec``'s (synthetic reads
    SBU files): a :class:`CaptureError` suggesting ``--capture-spec`` with an example."""
    found = {sniff_kind(Path(f)) for f in files}
    own = "sbu" if spec.kind == "synthetic" else spec.kind
    if own == "sbu" and len(files) > 1 and not found & {"bvh", "table"}:
        raise CaptureError(files[0], f"an SBU capture is one skeleton_pos.txt (both people), "
                           f"not {len(files)} files; captures in another format need "
                           "--capture-spec (e.g. --capture-spec config/cmu_pairs.yaml:cmu for "
                           "CMU BVH takes, from the repository's folder)")
    if len(found) != 1 or None in found or own in found:
        return
    (kind,) = found
    topo = capture_topology(spec)
    example = f"kind={kind}"
    if kind == "bvh":
        rate = f", fps_out: {rates[0]:g}" if len(rates) == 1 else ""
        example = (f"'{{kind: bvh, units: cmu, map_to: {topo.name if topo else 'kinect15'}"
                   f"{rate}}}' (CMU takes: --capture-spec config/cmu_pairs.yaml:cmu, from the "
                   "repository's folder)")
    elif kind == "table":
        example = "CONFIG.yaml:DATASET (a table dataset's entry) or kind=table with its settings"
    raise CaptureError(files[0], f"{FORMATS[kind]}, but the library's settings read kind "
                       f"{spec.kind} ({FORMATS.get(own, own)}); read it with --capture-spec, "
                       f"e.g. --capture-spec {example}")


def library_rates(results: str | Path, dataset: str, groups: Sequence[str]) -> list[float]:
    """The frame rates (frames per second) the library's frames files of ``groups`` record
    (sorted; files that are absent or record none are skipped)."""
    layout = Layout(str(results))
    rates: set[float] = set()
    for group in sorted(set(groups)):
        path = Path(layout.frames(dataset, group))
        if path.is_file():
            rates.update(float(r) for r in read_metadata(path).get("fps") or []
                         if isinstance(r, int | float) and np.isfinite(r))
    return sorted(rates)


def _same_rate(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b))


def at_library_rate(capture: Capture, rates: Sequence[float], spec: DatasetSpec,
                    library: str) -> Capture:
    """``capture`` at the library's frame rate: as it is when its ``fps`` is one of ``rates``
    (or ``rates`` is empty: unknown), resampled when ``spec``'s ``fps_out`` is the library's
    single rate, else a :class:`CaptureError` naming both rates."""
    if not rates or any(_same_rate(capture.fps, r) for r in rates):
        return capture
    fps_out = spec.options.get("fps_out")
    if fps_out is not None and len(rates) == 1 and _same_rate(float(fps_out), rates[0]):
        from srbp.resample import resample_capture

        return resample_capture(capture, rates[0], spec.options.get("max_gap_s"))
    want = " or ".join(f"{r:g}" for r in rates)
    raise CaptureError(capture.source, f"recorded at {capture.fps:g} fps, the library "
                                       f"{library!r} at {want} fps (set fps_out: {rates[0]:g} "
                                       "in the captures' settings to resample)")


def featurise(capture: Capture, feature_sets: Sequence[tuple[str, dict]],
              topology: Topology) -> Featurised:
    """Compute each ``(name, spec)`` feature set of ``capture`` as the features stage does."""
    blocks, columns = {}, {}
    for name, spec in feature_sets:
        if name in blocks:
            continue
        values, cols, _ = compute(FeatureSpec.from_dict(spec), capture.positions, topology,
                                  capture.persons)
        valid = np.isfinite(values).all(axis=1)
        if not valid.any():
            raise CaptureError(capture.source, f"feature set {name}: no frame with finite "
                                               "features")
        if not valid.all():
            values = _fill_nan(values, np.arange(len(values), dtype=np.float64))
        blocks[name] = values
        columns[name] = cols
    return Featurised(capture, blocks, columns)
