"""Datasets by kind: how to list a dataset's capture groups, read one group, and give its folds.

A dataset entry of the configuration (``datasets.<name>``) names its ``kind``:

``sbu``
    an SBU Kinect Interaction release folder (``root``), clean or noisy; groups are set folders.
``synthetic``
    the embedded procedural generator (:mod:`srbp.datasets.synthetic`); groups are its sets.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from srbp.errors import ConfigError
from srbp.frames import Capture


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

    @classmethod
    def from_dict(cls, name: str, entry: dict[str, Any]) -> DatasetSpec:
        entry = dict(entry)
        kind = entry.pop("kind", name if name in ("sbu", "synthetic") else None)
        if kind not in ("sbu", "synthetic"):
            raise ConfigError(f"dataset {name!r}: unknown kind {kind!r} (sbu or synthetic)")
        folds = {str(k): int(v) for k, v in (entry.pop("folds", None) or {}).items()}
        entry.pop("enabled", None)
        return cls(name=name, kind=kind, options=entry, folds=folds)

    # ------------------------------------------------------------------ groups
    def groups(self) -> list[str]:
        """Capture groups, sorted."""
        if self.kind == "sbu":
            from srbp.datasets import sbu

            return sbu.list_groups(self.root)
        from srbp.datasets import synthetic

        return synthetic.groups(self.synthetic_config)

    def group_inputs(self, group: str) -> list[Path]:
        """Source files of a group (the inputs of its ingest job); empty for generated data."""
        if self.kind == "sbu":
            from srbp.datasets import sbu

            return sbu.group_files(self.root / group)
        return []

    def read_group(self, group: str) -> list[Capture]:
        """All captures of one group."""
        if self.kind == "sbu":
            from srbp.datasets import sbu

            return sbu.read_group(self.root / group, dataset=self.name)
        from srbp.datasets import synthetic

        return synthetic.generate_group(group, self.synthetic_config)

    def fold_map(self) -> dict[str, int]:
        """Group -> fold; the dataset's own split, updated by the configured ``folds``."""
        if self.kind == "sbu":
            from srbp.datasets import sbu

            base = sbu.fold_of_set()
        else:
            from srbp.datasets import synthetic

            base = synthetic.folds(self.synthetic_config)
        return {**base, **self.folds}

    # ------------------------------------------------------------------ kind settings
    @property
    def root(self) -> Path:
        root = self.options.get("root")
        if not root:
            raise ConfigError(f"dataset {self.name!r}: 'root' is not set")
        return Path(root).expanduser()

    @property
    def synthetic_config(self):
        from srbp.datasets.synthetic import SyntheticConfig

        return SyntheticConfig.from_dict(self.options)
