"""Dataset kind ``table``: skeleton tables in delimited text (comma, tab, whitespace) or Parquet.

A *table dataset* is a folder of files found by a path pattern with named fields, or listed
by a manifest (:mod:`srbp.datasets.manifest`). Each file holds one sequence (every person) or
one person of a sequence, in one of two layouts, ``long`` (one row per frame, person and
joint) or ``wide`` (one row per frame).

Values are converted to metres with the pipeline's +Y up: ``v = raw * scale + offset`` per
axis (``scale`` entries may be fractions ``"a/b"``, computed as ``raw * a / b``), then
``v * units`` (``m``, ``cm``, ``mm``, ``inch`` or metres per unit), then the ``up`` axis
(any signed axis, ``+z``, ``-y``, ...) is turned to +Y by a proper rotation (an exact
permutation of axes with sign changes).

The package, by concern:

:mod:`~srbp.datasets.table.settings`
    the settings' schema and :class:`TableSettings`, their parsed form.
:mod:`~srbp.datasets.table.readers`
    a file's cells: text split here (every error names its line), Parquet read by pyarrow.
:mod:`~srbp.datasets.table.layouts`
    one file's frames from the ``long`` or ``wide`` layout, in metres with +Y up.
:mod:`~srbp.datasets.table.discovery`
    which files form which sequence: the path pattern or the manifest; groups, folds, labels.
:mod:`~srbp.datasets.table.sequences`
    a sequence read from its files (persons aligned, segment cut); a group; a new capture.
:mod:`~srbp.datasets.table.kind`
    :class:`TableKind`, what the registry and the study plan call.

Bad input raises :class:`srbp.errors.CaptureError` naming the file and the line, row or frame;
a configuration that does not fit raises :class:`srbp.errors.ConfigError`.
"""

from srbp.datasets.table.discovery import (
    SequenceSource,
    discover,
    fold_map,
    group_files,
    group_labels,
    groups,
)
from srbp.datasets.table.kind import KIND, TableKind
from srbp.datasets.table.layouts import FileFrames, read_file, to_metres
from srbp.datasets.table.sequences import read_capture, read_group, read_sequence
from srbp.datasets.table.settings import SETTINGS, TableSettings, unit_ratio

__all__ = [
    "KIND", "SETTINGS", "FileFrames", "SequenceSource", "TableKind", "TableSettings", "discover",
    "fold_map", "group_files", "group_labels", "groups", "read_capture", "read_file",
    "read_group", "read_sequence", "to_metres", "unit_ratio",
]
