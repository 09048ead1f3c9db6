"""The registry of dataset kinds, and one configured dataset (:class:`DatasetSpec`).

A dataset entry of the configuration (``datasets.<name>``) names its ``kind`` (default: the
dataset's name when that is a kind):

``sbu``
    an SBU Kinect Interaction release folder (``root``), clean or noisy; groups are set folders
    (:mod:`srbp.datasets.sbu`).
``synthetic``
    the embedded procedural generator; groups are its sets (:mod:`srbp.datasets.synthetic`).
``bvh``
    Biovision Hierarchy motion-capture takes (one file per person or one ``ROOT`` per person);
    groups are the sequences' ``group`` values (:mod:`srbp.datasets.bvh`).
``table``
    joint tables (delimited text or Parquet, long or wide) found by a path pattern or listed
    by a manifest; groups come from the ``{group}`` field or the manifest
    (:mod:`srbp.datasets.table`).

``ntu``
    NTU RGB+D / NTU RGB+D 120 ``.skeleton`` files; groups are setup and performer (or
    camera), folds the published train/test split (:mod:`srbp.datasets.ntu`).

**Adding a kind**: write one module (or package) that defines a
:class:`~srbp.datasets.kind.DatasetKind` subclass and an instance ``KIND`` (its settings'
schema, layout settings, source files, and how it lists and reads its groups; see
:mod:`srbp.datasets.kind`), then add one entry to :data:`KINDS` below. Nothing under
``workflow/`` changes: the study plan (:mod:`srbp.study`) validates the entries, lists the
groups and keys the ingest jobs through the kind.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from srbp.datasets.kind import DatasetKind
from srbp.errors import ConfigError
from srbp.frames import Capture

#: kind name -> the module that defines its ``KIND`` (imported on first use)
KINDS: dict[str, str] = {
    "sbu": "srbp.datasets.sbu",
    "synthetic": "srbp.datasets.synthetic",
    "bvh": "srbp.datasets.bvh",
    "table": "srbp.datasets.table",
    "ntu": "srbp.datasets.ntu",
}


@cache
def kind_of(name: str) -> DatasetKind:
    """The registered kind ``name``; :class:`ConfigError` for an unknown one."""
    if name not in KINDS:
        raise ConfigError(f"unknown dataset kind {name!r} (known: {', '.join(KINDS)})")
    kind = importlib.import_module(KINDS[name]).KIND
    if kind.name != name:
        raise ConfigError(f"{KINDS[name]}.KIND is kind {kind.name!r}, registered as {name!r}")
    return kind


def check_entry(name: str, entry: dict[str, Any], kind: DatasetKind) -> None:
    """Validate one ``datasets.<name>`` entry against its kind's schema (one-line error)."""
    import jsonschema  # about 0.1 s to import: only when an entry is checked

    schema = kind.schema()
    unknown = sorted(set(entry) - set(schema["properties"]))
    if unknown:
        raise ConfigError(
            f"datasets.{name}: unknown setting(s) {', '.join(unknown)} for kind {kind.name!r} "
            f"(known: {', '.join(schema['properties'])})")
    validator = jsonschema.Draft202012Validator(schema)
    error = next(iter(sorted(validator.iter_errors(entry), key=lambda e: list(e.path))), None)
    if error is not None:
        where = ".".join(str(p) for p in error.path)
        raise ConfigError(f"datasets.{name}{'.' + where if where else ''}: {error.message}")


@dataclass(frozen=True)
class DatasetSpec:
    """One configured dataset.

    ``options`` holds the kind-specific settings (``root`` for SBU, generator settings for
    synthetic); ``folds`` optionally overrides or extends the fold of each group.
    """

    name: str
    kind: str
    options: dict[str, Any] = field(default_factory=dict)
    folds: dict[str, int] = field(default_factory=dict)
    #: ``ordered``, ``unordered`` or groups of interchangeable person labels
    #: (:mod:`srbp.dtw.people`); default the kind's ``people``
    people: Any = "unordered"
    #: the people protocols the study runs on this dataset (``ordered`` = people in file
    #: order, ``unordered``); default the kind's ``protocols`` when people are unordered
    protocols: tuple[str, ...] = ("ordered",)
    #: ``False``: captures without labels (every label is ``""``; not evaluated)
    labelled: bool = True

    @classmethod
    def from_dict(cls, name: str, entry: dict[str, Any]) -> DatasetSpec:
        """Parse and validate a config entry (:class:`ConfigError` naming the key)."""
        entry = dict(entry)
        kind_name = entry.get("kind", name if name in KINDS else None)
        if kind_name not in KINDS:
            raise ConfigError(f"datasets.{name}: unknown kind {kind_name!r} "
                              f"({' or '.join(KINDS)}; set `kind:`)")
        check_entry(name, entry, kind_of(kind_name))
        entry.pop("kind", None)
        folds = {str(k): int(v) for k, v in (entry.pop("folds", None) or {}).items()}
        entry.pop("enabled", None)
        labelled = bool(entry.pop("labelled", True))
        kind = kind_of(kind_name)
        people = entry.pop("people", kind.people)
        default = kind.protocols if people != "ordered" else ("ordered",)
        protocols = tuple(entry.pop("protocols", None) or default)
        if "unordered" in protocols and people == "ordered":
            raise ConfigError(f"datasets.{name}.protocols: unordered needs people unordered "
                              "(or groups of interchangeable people)")
        return cls(name=name, kind=kind_name, options=entry, folds=folds, people=people,
                   protocols=protocols, labelled=labelled)

    def people_option(self) -> str:
        """``srbp dtw --people`` value of the unordered protocol: ``unordered`` or groups
        ``A,B/C,D``."""
        if isinstance(self.people, str):
            return self.people
        return "/".join(",".join(g) for g in self.people)

    @property
    def kind_impl(self) -> DatasetKind:
        return kind_of(self.kind)

    def groups(self) -> list[str]:
        """Capture groups, sorted."""
        return self.kind_impl.groups(self)

    def refused_groups(self) -> dict[str, str]:
        """Group names found but refused -> their one-line error (see :meth:`groups`)."""
        return self.kind_impl.refused_groups(self)

    def group_inputs(self, group: str) -> list[Path]:
        """Source files of a group (the inputs of its ingest job); empty for generated data."""
        return self.kind_impl.group_inputs(self, group)

    def read_group(self, group: str) -> list[Capture]:
        """All captures of one group (an unlabelled dataset's with label ``""``)."""
        captures = self.kind_impl.read_group(self, group)
        if not self.labelled:
            for c in captures:
                c.label = ""
        return captures

    def group_labels(self) -> dict[str, frozenset[str]] | None:
        """Group -> its classes, when the kind knows them before ingest (else ``None``)."""
        labels = self.kind_impl.group_labels(self)
        return None if labels is None else {g: frozenset(v) for g, v in labels.items()}

    def fold_map(self) -> dict[str, int]:
        """Group -> fold; the dataset's own split, updated by the configured ``folds``."""
        return {**self.kind_impl.fold_map(self), **self.folds}

    @property
    def root(self) -> Path:
        """The ``root`` setting (kinds that read a folder); :class:`ConfigError` when unset."""
        root = self.options.get("root")
        if not root:
            raise ConfigError(f"dataset {self.name!r}: 'root' is not set")
        return Path(root).expanduser()
