"""Dataset kind ``table``: what the registry and the study plan call."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

import srbp.datasets.table.discovery as discovery
from srbp.datasets.kind import DatasetEntry, DatasetKind
from srbp.datasets.skeleton import SkeletonSettings
from srbp.datasets.table.sequences import read_capture, read_group
from srbp.datasets.table.settings import SETTINGS, TableSettings
from srbp.frames import Capture
from srbp.topology import Topology


class TableKind(DatasetKind):
    """Kind ``table``: delimited text or Parquet files found by a path pattern or manifest."""

    name = "table"
    description = "joint tables (CSV, TSV, whitespace, Parquet; long or wide)"
    settings: ClassVar[dict[str, Any]] = SETTINGS
    #: it reads through the skeleton settings (map_to, fps_out), like kind bvh
    sources = ("datasets/table/*.py", "datasets/manifest.py", "datasets/skeleton.py",
               "topology_map.py", "resample.py", "topologies/maps/*.yaml")

    @staticmethod
    def table_settings(spec: DatasetEntry, captures_only: bool = False) -> TableSettings:
        """The entry's table settings (``captures_only``: for :meth:`read_capture`)."""
        own = {k: v for k, v in spec.options.items() if k in SETTINGS}
        if captures_only:
            return TableSettings.from_options(spec.name, own, captures_only=True)
        # ``labelled`` is a setting of every kind (srbp.datasets.kind.COMMON_SETTINGS)
        return TableSettings.from_options(spec.name, {**own, "labelled": spec.labelled})

    def unavailable(self, spec: DatasetEntry) -> str | None:
        root, manifest = spec.options.get("root"), spec.options.get("manifest")
        if root and not Path(root).expanduser().is_dir():
            return f"folder {root!r} does not exist"
        if manifest and not Path(manifest).expanduser().is_file():
            return f"manifest {manifest!r} does not exist"
        if not root and not manifest:
            return f"neither datasets.{spec.name}.root nor .manifest is set"
        return None

    def groups(self, spec: DatasetEntry) -> list[str]:
        return discovery.groups(self.table_settings(spec))

    def refused_groups(self, spec: DatasetEntry) -> dict[str, str]:
        return discovery.refused_groups(self.table_settings(spec))

    def group_inputs(self, spec: DatasetEntry, group: str) -> list[Path]:
        return discovery.group_files(self.table_settings(spec), group)

    def read_group(self, spec: DatasetEntry, group: str) -> list[Capture]:
        skeleton = SkeletonSettings.from_options(spec.name, spec.options)
        caps = read_group(self.table_settings(spec), group, skeleton.topology.joints,
                          required=skeleton.required_joints)
        return [skeleton.apply(c, where=c.source) for c in caps]

    def fold_map(self, spec: DatasetEntry) -> dict[str, int]:
        return discovery.fold_map(self.table_settings(spec), spec.folds)

    def group_labels(self, spec: DatasetEntry) -> dict[str, frozenset[str]] | None:
        return discovery.group_labels(self.table_settings(spec))

    def frames_topology(self, spec: DatasetEntry) -> Topology:
        return SkeletonSettings.from_options(spec.name, spec.options).output_topology

    def read_capture(self, spec: DatasetEntry, files: Sequence[Path], name: str) -> Capture:
        """One table file holding every person, or one file per person (the dataset's
        ``persons`` names in order, else A, B, ...), read as
        :func:`~srbp.datasets.table.sequences.read_sequence` reads a sequence of the dataset
        (layout, columns, units, scale/offset, up axis, fps or time column), then mapped and
        resampled as the dataset's ``map_to`` / ``fps_out`` say."""
        skeleton = SkeletonSettings.from_options(spec.name, spec.options)
        return read_capture(self.table_settings(spec, captures_only=True), skeleton, files,
                            name)


KIND = TableKind()
