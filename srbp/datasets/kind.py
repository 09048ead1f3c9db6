"""What a dataset kind declares: its settings, its capture groups, and the code that reads them.

A *kind* is a capture format or generator (``sbu``, ``synthetic``, ``bvh``, ``table``). Each
kind is one module (or package) that defines a subclass of :class:`DatasetKind` and an
instance ``KIND``; the registry (:mod:`srbp.datasets.registry`) maps the kind's name to that
module. Everything the study plan (:mod:`srbp.study`) and the workflow need to know about a
kind is declared here, in one place:

``settings``
    the JSON-schema ``properties`` of the kind's own settings of a ``datasets.<name>`` entry
    (the common ones, ``kind``, ``enabled`` and ``folds``, are :data:`COMMON_SETTINGS`); an
    entry with another key, or a value of the wrong type, is a one-line ``ConfigError``.
``layout_settings``
    the settings that decide *which* groups exist or their folds, not what a group holds;
    every other setting (and ``kind``) is passed to the group's ingest job, so changing it
    reruns every group's ingest, and changing a layout setting reruns only the index.
``sources``
    the package files (globs relative to ``srbp/``) that read or generate its frames: their
    digest keys its ingest jobs, so an edit there reruns the ingest of this kind only.
``groups`` / ``group_inputs`` / ``read_group`` / ``fold_map``
    list the groups (sorted), the source files of one group (its ingest job's inputs; empty
    for generated data), read one group into :class:`~srbp.frames.Capture` objects, and give
    the dataset's own group -> fold split.
``group_labels``
    group -> the classes its sequences hold, when the kind can list them cheaply and
    deterministically before ingest (from folder names, a manifest, the configuration);
    ``None`` when only the ingest can tell. The plan leaves out of the evaluations a dataset
    where no class is in two or more folds (cross-group classification is impossible).
``frames_topology``
    the topology of the frames the kind writes, when it is not the ingest's default
    (``kinect15``): a capture format whose skeleton the config names.
``unavailable``
    ``None`` when the dataset can be used, else the reason it is skipped (e.g. its folder does
    not exist); a skipped dataset is logged, not an error.
``read_capture``
    one capture outside the dataset's layout (a new file for ``srbp query``), read by the
    kind's own reader with the dataset's settings and written on :meth:`frames_topology`; a
    kind without a file format of its own says so.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar, Protocol

from srbp.errors import ConfigError
from srbp.frames import Capture
from srbp.topology import Topology


class DatasetEntry(Protocol):
    """What a kind reads of one configured dataset
    (:class:`srbp.datasets.registry.DatasetSpec` is one)."""

    name: str
    #: the kind's own settings of the ``datasets.<name>`` entry
    options: dict[str, Any]
    #: the configured ``folds:`` (group -> fold), overriding or extending the kind's split
    folds: dict[str, int]
    labelled: bool

    @property
    def root(self) -> Path:
        """The ``root`` setting (kinds that read a folder)."""
        ...

#: settings every kind takes (JSON-schema ``properties``)
COMMON_SETTINGS: Mapping[str, Any] = {
    "kind": {"type": "string", "description": "dataset kind (default: the dataset's name)"},
    "enabled": {"type": "boolean", "default": True,
                "description": "false = leave the dataset out of the run"},
    "folds": {
        "type": "object",
        "description": "group -> fold, overriding or extending the dataset's own split",
        "additionalProperties": {"type": "integer", "minimum": 1},
    },
    "people": {
        "description": "ordered = roles fixed (person A of one file is person A of every "
                       "other); unordered = roles interchangeable (compare under every "
                       "permutation of the people, keep the smaller DTW distance); or groups "
                       "of interchangeable person labels. Default: the kind's (unordered for "
                       "sbu and synthetic)",
        "oneOf": [
            {"type": "string", "enum": ["ordered", "unordered"]},
            {"type": "array", "minItems": 1,
             "items": {"type": "array", "minItems": 1, "items": {"type": "string"}}},
        ],
    },
    "labelled": {
        "type": "boolean",
        "description": "false = captures without labels (new captures to retrieve and "
                       "classify: the inbox): ingested, not evaluated, answered against the "
                       "labelled datasets' models. Default true",
    },
    "protocols": {
        "type": "array", "minItems": 1, "uniqueItems": True,
        "items": {"type": "string", "enum": ["ordered", "unordered"]},
        "description": "the people protocols the study runs on this dataset: ordered = people "
                       "in file order (as the paper), unordered = the minimum over the "
                       "people's permutations (needs people unordered). Default: the kind's "
                       "(sbu both, synthetic ordered)",
    },
}
#: common settings that never decide a group's content
COMMON_LAYOUT_SETTINGS = ("enabled", "folds", "people", "protocols")


class DatasetKind:
    """Base class of a dataset kind; subclasses set the class attributes and the methods."""

    name: ClassVar[str]
    description: ClassVar[str]
    settings: ClassVar[Mapping[str, Any]]
    layout_settings: ClassVar[tuple[str, ...]] = ()
    sources: ClassVar[tuple[str, ...]]
    #: data generated inside the package (no download): a run with only such datasets says so
    embedded: ClassVar[bool] = False
    #: the person order of the kind's data (:mod:`srbp.dtw.people`) when ``people`` is unset
    people: ClassVar[str] = "unordered"
    #: the people protocols the study runs when ``protocols`` is unset and people are
    #: unordered (people ordered: ``("ordered",)``); a kind opts into both (SBU does)
    protocols: ClassVar[tuple[str, ...]] = ("ordered",)

    def schema(self) -> dict[str, Any]:
        """JSON schema of one ``datasets.<name>`` entry of this kind (common + own settings)."""
        return {"type": "object", "properties": {**COMMON_SETTINGS, **self.settings},
                "additionalProperties": False}

    def group_content(self, entry: Mapping[str, Any]) -> dict[str, Any]:
        """The settings of ``entry`` that decide a group's content (the ingest job's spec)."""
        skip = set(COMMON_LAYOUT_SETTINGS) | set(self.layout_settings)
        return {k: v for k, v in entry.items() if k not in skip}

    def unavailable(self, spec: DatasetEntry) -> str | None:
        """Why the dataset cannot be used in this run (it is then skipped), or ``None``."""
        return None

    def groups(self, spec: DatasetEntry) -> list[str]:
        raise NotImplementedError

    def refused_groups(self, spec: DatasetEntry) -> dict[str, str]:
        """Group names found but refused (not in :meth:`groups`) -> their one-line error;
        the study quarantines them and runs the other groups."""
        return {}

    def group_inputs(self, spec: DatasetEntry, group: str) -> list[Path]:
        return []

    def read_group(self, spec: DatasetEntry, group: str) -> list[Capture]:
        raise NotImplementedError

    def fold_map(self, spec: DatasetEntry) -> dict[str, int]:
        """Group -> fold, the dataset's own split (empty: none)."""
        return {}

    def group_labels(self, spec: DatasetEntry) -> Mapping[str, frozenset[str]] | None:
        """Group -> the class names of its sequences, known before ingest; ``None``: unknown
        (the evaluations then run)."""
        return None

    def frames_topology(self, spec: DatasetEntry) -> Topology | None:
        """The topology of the frames this kind writes (e.g. its ``map_to`` target); ``None``:
        the ingest's default (``srbp ingest --topology``, kinect15)."""
        return None

    def capture_topology(self, spec: DatasetEntry) -> Topology | None:
        """The topology of :meth:`read_capture`'s captures (default :meth:`frames_topology`);
        checks the settings that reading captures needs (a one-line ``ConfigError``)."""
        return self.frames_topology(spec)

    def read_capture(self, spec: DatasetEntry, files: Sequence[Path], name: str) -> Capture:
        """One capture outside the dataset's layout (``srbp query``), read with ``spec``'s
        settings: ``files`` is one file (or folder) holding every person, or one file per
        person (persons ``A``, ``B``, ... in that order, or the dataset's person names);
        ``name`` is what the capture is called (its sequence id is ``query/<name>``).

        The capture comes back as the kind's ingest would write it (units, frame rate, map,
        resampling), on :meth:`frames_topology` (default kinect15). Raises the kind's one-line
        :class:`~srbp.errors.CaptureError` for a file its reader rejects, and a
        :class:`~srbp.errors.ConfigError` when the kind has no file format.
        """
        raise ConfigError(f"dataset kind {self.name!r} has no capture file format of its own "
                          "(give srbp query --capture-spec with the kind of the captures)")
