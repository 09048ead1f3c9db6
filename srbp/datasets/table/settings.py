"""The settings of a ``kind: table`` dataset: their schema (:data:`SETTINGS`) and
:class:`TableSettings`, the parsed and checked form the readers take.

A setting that does not fit raises :class:`srbp.errors.ConfigError` naming
``datasets.<name>.<key>``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

from srbp.errors import ConfigError

#: unit name -> metres per unit, as a fraction (so that mm is an exact division by 1000)
UNITS: dict[str, Fraction] = {
    "m": Fraction(1), "cm": Fraction(1, 100), "mm": Fraction(1, 1000),
    "inch": Fraction(254, 10000), "in": Fraction(254, 10000),
}
#: signed up axis -> (source axis index, sign) of each output axis (x, y, z); proper rotations
UP_AXES: dict[str, tuple[tuple[int, float], ...]] = {
    "+y": ((0, 1.0), (1, 1.0), (2, 1.0)),
    "-y": ((0, 1.0), (1, -1.0), (2, -1.0)),
    "+z": ((0, 1.0), (2, 1.0), (1, -1.0)),
    "-z": ((0, 1.0), (2, -1.0), (1, 1.0)),
    "+x": ((1, -1.0), (0, 1.0), (2, 1.0)),
    "-x": ((1, 1.0), (0, -1.0), (2, 1.0)),
}
FORMATS = ("csv", "tsv", "whitespace", "parquet")
_EXTENSIONS = {".csv": "csv", ".tsv": "tsv", ".tab": "tsv", ".parquet": "parquet",
               ".pq": "parquet"}
#: column roles a ``columns:`` entry may name
ROLES = ("frame", "time", "person", "joint", "x", "y", "z", "unit")
AXES = ("x", "y", "z")
PATTERN_FIELDS = ("group", "label", "sequence", "person")
FIELD = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")


def _ratio(value: Any, where: str) -> tuple[float, float]:
    """A number or ``"a/b"`` -> (a, b) with ``raw * a / b`` the scaled value."""
    if isinstance(value, bool):
        raise ConfigError(f"{where}: {value!r} is not a number")
    if isinstance(value, int | float):
        return float(value), 1.0
    if isinstance(value, str):
        parts = value.split("/")
        try:
            nums = [float(p) for p in parts]
        except ValueError:
            nums = []
        if len(nums) == 1:
            return nums[0], 1.0
        if len(nums) == 2 and nums[1] != 0:
            return nums[0], nums[1]
    raise ConfigError(f"{where}: {value!r} is not a number or a fraction 'a/b'")


def unit_ratio(value: Any, where: str) -> tuple[float, float]:
    """A unit name or metres-per-unit factor -> (a, b) with ``v * a / b`` in metres."""
    if isinstance(value, str) and value.strip().lower() in UNITS:
        f = UNITS[value.strip().lower()]
        return float(f.numerator), float(f.denominator)
    if isinstance(value, int | float) and not isinstance(value, bool) and value > 0:
        return float(value), 1.0
    raise ConfigError(f"{where}: unknown unit {value!r} (m, cm, mm, inch or metres per unit)")


@dataclass(frozen=True)
class TableSettings:
    """The settings of a ``kind: table`` dataset (see :data:`SETTINGS` for each one).

    ``units`` and each ``scale`` entry are ``(a, b)`` with ``raw * a / b`` the converted value
    (metres for ``units``); ``offset`` is in source units, added after ``scale``.
    """

    #: the dataset's name (the ``datasets.<name>`` key)
    dataset: str
    root: Path | None = None
    files: str | None = None
    manifest: Path | None = None
    format: str | None = None
    delimiter: str | None = None
    header: bool = True
    skip_rows: int = 0
    layout: str = "wide"
    columns: Mapping[str, str | int] = field(default_factory=dict)
    coordinates: str | None = None
    joints: tuple[str, ...] | None = None
    leading: int = 0
    persons: tuple[str, ...] | None = None
    n_persons: int | None = None
    joint_names: Mapping[str, str] = field(default_factory=dict)
    units: tuple[float, float] = (1.0, 1.0)
    units_set: bool = False
    scale: tuple[tuple[float, float], ...] = ((1.0, 1.0),) * 3
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: str = "+y"
    #: ``left``: the source's axes are left-handed (one horizontal axis is mirrored)
    handedness: str = "right"
    fps: float | None = None
    #: what the time column holds: ``absolute`` times or ``steps`` since the previous row
    time_values: str = "absolute"
    labels: Mapping[str, str] = field(default_factory=dict)
    labelled: bool = True
    #: a manifest row's file may lie outside ``root`` (or the manifest's folder)
    allow_outside_root: bool = False

    @classmethod
    def from_options(cls, dataset: str, options: Mapping[str, Any],
                     captures_only: bool = False) -> TableSettings:
        """Parse a dataset entry's settings; :class:`ConfigError` naming the key.

        ``captures_only``: for reading captures outside the dataset's files (``srbp query``),
        which then need no ``files`` pattern or manifest."""
        o = dict(options)
        w = f"datasets.{dataset}"
        root, files, manifest = _sources(o, w, captures_only)
        layout, fmt, delimiter = _file_format(o, w)
        columns = _columns(o, w)
        persons, n_persons = _persons(o, w)
        joints, coordinates = _coordinates(o, w, layout)
        if files:
            _check_pattern(files, w, labelled=_get(o, "labelled", True))
        scale, offset, up = _geometry(o, w)
        fps = _fps(o, w, columns, manifest, captures_only)
        return cls(
            dataset=dataset, root=root, files=files,
            manifest=Path(manifest).expanduser() if manifest else None,
            format=fmt, delimiter=delimiter, header=bool(_get(o, "header", True)),
            skip_rows=int(_get(o, "skip_rows", 0)), layout=layout, columns=columns,
            coordinates=coordinates, joints=joints, leading=int(_get(o, "leading", 0)),
            persons=persons, n_persons=n_persons,
            joint_names={str(k): str(v) for k, v in _get(o, "joint_names", {}).items()},
            units=unit_ratio(_get(o, "units", "m"), f"{w}.units"), units_set="units" in o,
            scale=tuple(_ratio(v, f"{w}.scale") for v in scale),
            offset=tuple(float(_ratio(v, f"{w}.offset")[0]) for v in offset),
            up=up, handedness=_choice(o, w, "handedness", ("right", "left")),
            fps=float(fps) if fps is not None else None,
            time_values=_time_values(o, w, layout, columns),
            labels={str(k): str(v) for k, v in _get(o, "labels", {}).items()},
            labelled=bool(_get(o, "labelled", True)),
            allow_outside_root=bool(_get(o, "allow_outside_root", False)),
        )

    def format_of(self, path: Path) -> str:
        """The file format of ``path``: the ``format`` setting, else from its extension."""
        if self.format:
            return self.format
        fmt = _EXTENSIONS.get(path.suffix.lower())
        if fmt is None:
            raise ConfigError(f"datasets.{self.dataset}: cannot tell the format of {path.name!r} "
                              f"from its extension; set `format` ({', '.join(FORMATS)})")
        return fmt


def _get(o: Mapping[str, Any], key: str, default: Any = None) -> Any:
    """``o[key]``, or ``default`` when it is absent or null."""
    return o.get(key, default) if o.get(key) is not None else default


def _sources(o: Mapping[str, Any], w: str, captures_only: bool
             ) -> tuple[Path | None, str | None, str | None]:
    """``root``, the ``files`` pattern and the ``manifest``: one of the two lists the files."""
    root = Path(_get(o, "root")).expanduser() if _get(o, "root") else None
    files, manifest = _get(o, "files"), _get(o, "manifest")
    if captures_only:  # the dataset's own files are not listed
        files = manifest = None
    elif files and manifest:
        raise ConfigError(f"{w}: give `files` (a path pattern) or `manifest`, not both")
    if not files and not manifest and not captures_only:
        raise ConfigError(f"{w}: set `files` (a path pattern such as "
                          "'{group}/{label}/{sequence}.csv') or `manifest`")
    if files and root is None:
        raise ConfigError(f"{w}: `files` needs `root`, the folder the pattern starts from")
    return root, files, manifest


def _file_format(o: Mapping[str, Any], w: str) -> tuple[str, str | None, str | None]:
    """``layout``, ``format`` and ``delimiter``."""
    layout = _get(o, "layout", "wide")
    if layout not in ("long", "wide"):
        raise ConfigError(f"{w}.layout: {layout!r} is not long or wide")
    fmt = _get(o, "format")
    if fmt is not None and fmt not in FORMATS:
        raise ConfigError(f"{w}.format: {fmt!r} is not one of {', '.join(FORMATS)}")
    delimiter = _get(o, "delimiter")
    if delimiter is not None and (not isinstance(delimiter, str) or len(delimiter) != 1):
        raise ConfigError(f"{w}.delimiter: {delimiter!r} is not one character")
    return layout, fmt, delimiter


def _columns(o: Mapping[str, Any], w: str) -> dict[str, str | int]:
    """``columns``: role -> column name or 1-based position."""
    columns = dict(_get(o, "columns", {}))
    for role, ref in columns.items():
        if role not in ROLES:
            raise ConfigError(f"{w}.columns: unknown role {role!r} ({', '.join(ROLES)})")
        if isinstance(ref, bool) or not isinstance(ref, str | int) or (
                isinstance(ref, int) and ref < 1):
            raise ConfigError(f"{w}.columns.{role}: {ref!r} is not a column name or a "
                              "1-based position")
    return columns


def _persons(o: Mapping[str, Any], w: str) -> tuple[tuple[str, ...] | None, int | None]:
    """``persons``, a count or the source's person names -> (names or ``None``, count)."""
    persons_opt = _get(o, "persons")
    persons = n_persons = None
    if isinstance(persons_opt, int) and not isinstance(persons_opt, bool):
        if persons_opt < 1:
            raise ConfigError(f"{w}.persons: {persons_opt} is below 1")
        n_persons = persons_opt
    elif isinstance(persons_opt, list) and persons_opt:
        persons = tuple(str(p) for p in persons_opt)
        if len(set(persons)) != len(persons):
            raise ConfigError(f"{w}.persons: a person is listed twice")
        n_persons = len(persons)
    elif persons_opt is not None:
        raise ConfigError(f"{w}.persons: {persons_opt!r} is not a count or a list of names")
    return persons, n_persons


def _coordinates(o: Mapping[str, Any], w: str, layout: str
                 ) -> tuple[tuple[str, ...] | None, str | None]:
    """A wide table's ``joints`` (by position) or ``coordinates`` template, one of the two."""
    joints = tuple(str(j) for j in _get(o, "joints")) if _get(o, "joints") else None
    coordinates = _get(o, "coordinates")
    if layout == "wide" and bool(joints) == bool(coordinates):
        raise ConfigError(f"{w}: a wide table needs `coordinates` (a column-name template "
                          "such as '{person}_{joint}_{axis}') or `joints` (the joints in "
                          "column order), one of the two")
    if coordinates:
        fields = set(FIELD.findall(coordinates))
        if not {"joint", "axis"} <= fields or fields - {"person", "joint", "axis"}:
            raise ConfigError(f"{w}.coordinates: {coordinates!r} must have the fields "
                              "{joint} and {axis}, and may have {person}")
    return joints, coordinates


def _check_pattern(files: str, w: str, labelled: bool) -> None:
    """The ``files`` path pattern names a group (and a label, in a labelled dataset)."""
    fields = FIELD.findall(files)
    unknown = [f for f in fields if f not in PATTERN_FIELDS and not f.startswith("_")]
    if unknown:
        raise ConfigError(f"{w}.files: unknown field(s) {', '.join(unknown)} (group, "
                          "label, sequence, person; other names start with '_')")
    if "group" not in fields:
        raise ConfigError(f"{w}.files: {files!r} has no {{group}} field (or use a "
                          "manifest)")
    if "label" not in fields and labelled:
        raise ConfigError(f"{w}.files: {files!r} has no {{label}} field; use a "
                          "manifest, or set labelled: false")


def _geometry(o: Mapping[str, Any], w: str) -> tuple[list[Any], list[Any], str]:
    """The raw ``scale`` and ``offset`` lists (x, y, z) and the signed ``up`` axis."""
    scale = _get(o, "scale", [1, 1, 1])
    offset = _get(o, "offset", [0, 0, 0])
    for key, val in (("scale", scale), ("offset", offset)):
        if not isinstance(val, list) or len(val) != 3:
            raise ConfigError(f"{w}.{key}: {val!r} is not a list of three values (x, y, z)")
    up = str(_get(o, "up", "+y")).lower()
    up = up if up[0] in "+-" else "+" + up
    if up not in UP_AXES:
        raise ConfigError(f"{w}.up: {_get(o, 'up')!r} is not a signed axis (+x -x +y -y +z -z)")
    return scale, offset, up


def _choice(o: Mapping[str, Any], w: str, key: str, choices: tuple[str, ...]) -> str:
    """A setting that is one of ``choices`` (default the first)."""
    value = _get(o, key, choices[0])
    if value not in choices:
        raise ConfigError(f"{w}.{key}: {value!r} is not {' or '.join(choices)}")
    return str(value)


def _time_values(o: Mapping[str, Any], w: str, layout: str, columns: Mapping[str, Any]) -> str:
    """``time_values``: ``steps`` needs a time column in a wide table (rows in frame order)."""
    value = _choice(o, w, "time_values", ("absolute", "steps"))
    if value == "steps" and ("time" not in columns or layout != "wide"):
        raise ConfigError(f"{w}.time_values: steps needs a time column (columns: {{time: ...}}) "
                          "in a wide table (a long table's rows are in any order)")
    return value


def _fps(o: Mapping[str, Any], w: str, columns: Mapping[str, Any], manifest: str | None,
         captures_only: bool) -> float | None:
    """``fps`` (frames per second), required unless a time column or a manifest gives it."""
    fps = _get(o, "fps")
    if fps is not None and (isinstance(fps, bool) or not isinstance(fps, int | float)
                            or not fps > 0):
        raise ConfigError(f"{w}.fps: {fps!r} is not a positive number")
    if fps is None and "time" not in columns and not manifest and not (
            captures_only and _get(o, "manifest")):
        raise ConfigError(f"{w}: set `fps` or a time column (`columns: {{time: ...}}`)")
    return fps


#: JSON-schema properties of a ``kind: table`` entry's own settings (see the README)
SETTINGS: dict[str, Any] = {
    "root": {"type": ["string", "null"],
             "description": "folder of the files (the path pattern starts here; manifest paths "
                            "too, when set); the dataset is used when it exists"},
    "files": {"type": "string",
              "description": "path pattern with fields {group} {label} {sequence} {person}"},
    "manifest": {"type": "string", "description": "manifest CSV (instead of `files`)"},
    "allow_outside_root": {
        "type": "boolean", "default": False,
        "description": "true = a manifest row's file may lie outside root (or the manifest's "
                       "folder), symlinks resolved; false = such a row is an error"},
    "format": {"enum": list(FORMATS), "description": "default: from the file extension"},
    "delimiter": {"type": "string", "minLength": 1, "maxLength": 1},
    "header": {"type": "boolean", "description": "text files: a header line (default true)"},
    "skip_rows": {"type": "integer", "minimum": 0, "description": "lines before the header"},
    "layout": {"enum": ["long", "wide"]},
    "columns": {"type": "object", "description": "role -> column name or 1-based position",
                "propertyNames": {"enum": list(ROLES)},
                "additionalProperties": {"type": ["string", "integer"]}},
    "coordinates": {"type": "string", "description": "wide: '{person}_{joint}_{axis}' template"},
    "joints": {"type": "array", "items": {"type": "string"},
               "description": "wide by position: the joints in column order"},
    "leading": {"type": "integer", "minimum": 0,
                "description": "wide by position: columns before the coordinates"},
    "persons": {"type": ["integer", "array"], "items": {"type": "string"},
                "description": "a count, or the source's person names (order = A, B, ...)"},
    "joint_names": {"type": "object", "additionalProperties": {"type": "string"},
                    "description": "source joint name -> topology joint name"},
    "units": {"type": ["string", "number"], "description": "m, cm, mm, inch or metres per unit"},
    "scale": {"type": "array", "minItems": 3, "maxItems": 3,
              "items": {"type": ["number", "string"]}},
    "offset": {"type": "array", "minItems": 3, "maxItems": 3, "items": {"type": "number"}},
    "up": {"type": "string", "description": "the source's up axis: +x -x +y -y +z -z"},
    "handedness": {"enum": ["right", "left"],
                   "description": "the source's axes: right-handed (default) or left-handed "
                                  "(mirrored to right-handed: z negated, y when up is ±z)"},
    "fps": {"type": "number", "exclusiveMinimum": 0,
            "description": "frame rate; with a time column the rate its rows are resampled to"},
    "time_values": {"enum": ["absolute", "steps"],
                    "description": "the time column holds each row's time (absolute, "
                                   "default) or the step since the previous row (steps, "
                                   "seconds; wide tables)"},
    "labels": {"type": "object", "additionalProperties": {"type": "string"},
               "description": "label in the path or manifest -> class name"},
    "topology": {"type": "string", "description": "the files' skeleton (default kinect15)"},
    "map_to": {"type": ["string", "null"], "description": "topology (or map) to express it on"},
    "fps_out": {"type": ["number", "null"], "exclusiveMinimum": 0,
                "description": "resample to this frame rate"},
    "max_gap_s": {"type": ["number", "null"], "minimum": 0,
                  "description": "with fps_out: interpolate only between samples at most this "
                                 "many seconds apart (a longer gap gives NaN frames)"},
}

