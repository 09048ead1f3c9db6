"""Reader of skeleton tables: delimited text (comma, tab, whitespace) and Parquet.

A *table dataset* is a folder of files found by a path pattern with named fields, or listed
by a manifest (:mod:`srbp.datasets.manifest`). Each file holds one sequence (every person) or
one person of a sequence, in one of two layouts:

``long``
    one row per (frame, person, joint), with columns for the frame number (or the time), the
    person (optional in a one-person file), the joint and x, y, z.
``wide``
    one row per frame: optional leading columns (frame number, time, anything else), then the
    coordinates as column groups, named by a template (``{person}_{joint}_{axis}``) or by
    position (``joints:`` in order, ``persons:`` of them, x y z each, after ``leading``
    columns).

Values are converted to metres with the pipeline's +Y up: ``v = raw * scale + offset`` per
axis (``scale`` entries may be fractions ``"a/b"``, computed as ``raw * a / b``), then
``v * units`` (``m``, ``cm``, ``mm``, ``inch`` or metres per unit), then the ``up`` axis
(any signed axis, ``+z``, ``-y``, ...) is turned to +Y by a proper rotation (an exact
permutation of axes with sign changes).

Text files are split by this module rather than by ``pyarrow.csv``, because pyarrow's parser
reports neither the line of a row with the wrong number of values (``InvalidRow.number`` is
``None``) nor blank lines (they become rows of nulls), and every error must name its line.
No quoting: a delimiter inside a value is not supported. Parquet files are read with pyarrow;
their errors name the row (1-based).

Bad input raises :class:`srbp.errors.CaptureError` naming the file and the line, row or frame;
a configuration that does not fit raises :class:`srbp.errors.ConfigError`.
"""

from __future__ import annotations

import hashlib
import logging
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from srbp.datasets import manifest as manifest_mod
from srbp.datasets.kind import DatasetKind
from srbp.errors import CaptureError, ConfigError
from srbp.frames import Capture

if TYPE_CHECKING:
    from srbp.datasets.registry import DatasetSpec

log = logging.getLogger(__name__)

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
_FIELD = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")


# ---------------------------------------------------------------------- configuration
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
class TableConfig:
    """The settings of a ``kind: table`` dataset (see :data:`SETTINGS` for each one)."""

    name: str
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
    fps: float | None = None
    labels: Mapping[str, str] = field(default_factory=dict)
    labelled: bool = True

    @classmethod
    def from_options(cls, name: str, options: Mapping[str, Any],
                     captures_only: bool = False) -> TableConfig:
        """Parse a dataset entry's settings; :class:`ConfigError` naming the key.

        ``captures_only``: for reading captures outside the dataset's files (``srbp query``),
        which then need no ``files`` pattern or manifest."""
        o = dict(options)
        w = f"datasets.{name}"

        def get(key, default=None):
            return o.get(key, default) if o.get(key) is not None else default

        root = Path(get("root")).expanduser() if get("root") else None
        files, manifest = get("files"), get("manifest")
        if captures_only:  # the dataset's own files are not listed
            files = manifest = None
        elif files and manifest:
            raise ConfigError(f"{w}: give `files` (a path pattern) or `manifest`, not both")
        if not files and not manifest and not captures_only:
            raise ConfigError(f"{w}: set `files` (a path pattern such as "
                              "'{group}/{label}/{sequence}.csv') or `manifest`")
        if files and root is None:
            raise ConfigError(f"{w}: `files` needs `root`, the folder the pattern starts from")
        layout = get("layout", "wide")
        if layout not in ("long", "wide"):
            raise ConfigError(f"{w}.layout: {layout!r} is not long or wide")
        fmt = get("format")
        if fmt is not None and fmt not in FORMATS:
            raise ConfigError(f"{w}.format: {fmt!r} is not one of {', '.join(FORMATS)}")
        delimiter = get("delimiter")
        if delimiter is not None and (not isinstance(delimiter, str) or len(delimiter) != 1):
            raise ConfigError(f"{w}.delimiter: {delimiter!r} is not one character")
        columns = dict(get("columns", {}))
        for role, ref in columns.items():
            if role not in ROLES:
                raise ConfigError(f"{w}.columns: unknown role {role!r} ({', '.join(ROLES)})")
            if isinstance(ref, bool) or not isinstance(ref, str | int) or (
                    isinstance(ref, int) and ref < 1):
                raise ConfigError(f"{w}.columns.{role}: {ref!r} is not a column name or a "
                                  "1-based position")
        persons_opt = get("persons")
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
        joints = tuple(str(j) for j in get("joints")) if get("joints") else None
        coordinates = get("coordinates")
        if layout == "wide" and bool(joints) == bool(coordinates):
            raise ConfigError(f"{w}: a wide table needs `coordinates` (a column-name template "
                              "such as '{person}_{joint}_{axis}') or `joints` (the joints in "
                              "column order), one of the two")
        if coordinates:
            fields = set(_FIELD.findall(coordinates))
            if not {"joint", "axis"} <= fields or fields - {"person", "joint", "axis"}:
                raise ConfigError(f"{w}.coordinates: {coordinates!r} must have the fields "
                                  "{joint} and {axis}, and may have {person}")
        if files:
            fields = _FIELD.findall(files)
            unknown = [f for f in fields if f not in PATTERN_FIELDS and not f.startswith("_")]
            if unknown:
                raise ConfigError(f"{w}.files: unknown field(s) {', '.join(unknown)} (group, "
                                  "label, sequence, person; other names start with '_')")
            if "group" not in fields:
                raise ConfigError(f"{w}.files: {files!r} has no {{group}} field (or use a "
                                  "manifest)")
            if "label" not in fields and get("labelled", True):
                raise ConfigError(f"{w}.files: {files!r} has no {{label}} field; use a "
                                  "manifest, or set labelled: false")
        scale = get("scale", [1, 1, 1])
        offset = get("offset", [0, 0, 0])
        for key, val in (("scale", scale), ("offset", offset)):
            if not isinstance(val, list) or len(val) != 3:
                raise ConfigError(f"{w}.{key}: {val!r} is not a list of three values (x, y, z)")
        up = str(get("up", "+y")).lower()
        up = up if up[0] in "+-" else "+" + up
        if up not in UP_AXES:
            raise ConfigError(f"{w}.up: {get('up')!r} is not a signed axis (+x -x +y -y +z -z)")
        fps = get("fps")
        if fps is not None and (isinstance(fps, bool) or not isinstance(fps, int | float)
                                or not fps > 0):
            raise ConfigError(f"{w}.fps: {fps!r} is not a positive number")
        if fps is None and "time" not in columns and not manifest and not (
                captures_only and get("manifest")):
            raise ConfigError(f"{w}: set `fps` or a time column (`columns: {{time: ...}}`)")
        return cls(
            name=name, root=root, files=files,
            manifest=Path(manifest).expanduser() if manifest else None,
            format=fmt, delimiter=delimiter, header=bool(get("header", True)),
            skip_rows=int(get("skip_rows", 0)), layout=layout, columns=columns,
            coordinates=coordinates, joints=joints, leading=int(get("leading", 0)),
            persons=persons, n_persons=n_persons,
            joint_names={str(k): str(v) for k, v in get("joint_names", {}).items()},
            units=unit_ratio(get("units", "m"), f"{w}.units"), units_set="units" in o,
            scale=tuple(_ratio(v, f"{w}.scale") for v in scale),
            offset=tuple(float(_ratio(v, f"{w}.offset")[0]) for v in offset),
            up=up, fps=float(fps) if fps is not None else None,
            labels={str(k): str(v) for k, v in get("labels", {}).items()},
            labelled=bool(get("labelled", True)),
        )

    def format_of(self, path: Path) -> str:
        if self.format:
            return self.format
        fmt = _EXTENSIONS.get(path.suffix.lower())
        if fmt is None:
            raise ConfigError(f"datasets.{self.name}: cannot tell the format of {path.name!r} "
                              f"from its extension; set `format` ({', '.join(FORMATS)})")
        return fmt


# ---------------------------------------------------------------------- raw tables
@dataclass
class RawTable:
    """A file's columns as text cells (text files) or Arrow-converted values (Parquet).

    ``names`` are the header's names, or ``"1"``, ``"2"``, ... without a header; ``lines``
    the 1-based line (text) or row (Parquet) of each data row.
    """

    path: Path
    names: list[str]
    cells: list[list[Any]]
    lines: np.ndarray
    parquet: bool = False

    def error(self, row: int | None, message: str) -> CaptureError:
        """An error at data row ``row`` (0-based; ``None`` = the whole file)."""
        if row is None:
            return CaptureError(self.path, message)
        if self.parquet:
            return CaptureError(self.path, f"row {int(self.lines[row])}: {message}")
        return CaptureError(self.path, message, line=int(self.lines[row]))

    @property
    def n_rows(self) -> int:
        return len(self.lines)

    def column_index(self, ref: str | int, role: str) -> int:
        if isinstance(ref, int):
            if ref > len(self.names):
                raise self.error(None, f"column {ref} ({role}) does not exist: the file has "
                                 f"{len(self.names)} columns")
            return ref - 1
        if ref not in self.names:
            raise self.error(None, f"missing column {ref!r} ({role}); columns: "
                             f"{_short(self.names)}")
        return self.names.index(ref)

    def floats(self, k: int, what: str) -> np.ndarray:
        """Column ``k`` as finite float64 values; the first bad cell is an error."""
        col = self.cells[k]
        if self.parquet and isinstance(col, np.ndarray) and col.dtype.kind == "f":
            out = col.astype(np.float64)
        else:
            try:
                out = np.array([float(c) for c in col], dtype=np.float64)
            except (TypeError, ValueError):
                for r, c in enumerate(col):
                    try:
                        float(c)
                    except (TypeError, ValueError):
                        text = "empty" if c is None or c == "" else repr(c)
                        raise self.error(r, f"{what} (column {self.names[k]!r}) is not a "
                                         f"number: {text}") from None
                raise
        bad = np.flatnonzero(~np.isfinite(out))
        if bad.size:
            r = int(bad[0])
            raise self.error(r, f"{what} (column {self.names[k]!r}) is not finite ({out[r]})")
        return out

    def float_block(self, columns: Sequence[int], what: str) -> dict[int, np.ndarray]:
        """Several columns as finite float64 values (one conversion for text files)."""
        if not self.parquet and columns:
            try:
                block = np.array([self.cells[k] for k in columns], dtype=np.str_).astype(
                    np.float64)
            except ValueError:
                block = None
            if block is not None and np.isfinite(block).all():
                return {k: block[i] for i, k in enumerate(columns)}
        return {k: self.floats(k, what) for k in columns}

    def strings(self, k: int) -> list[str]:
        return ["" if c is None else str(c).strip() for c in self.cells[k]]


def _short(names: Sequence[str], n: int = 8) -> str:
    return ", ".join(names[:n]) + (f", … ({len(names)} in all)" if len(names) > n else "")


def read_text(path: Path, delimiter: str | None, header: bool, skip_rows: int) -> RawTable:
    """Split a delimited text file (``delimiter=None``: runs of whitespace) into cells.

    Every data line must have as many values as the first one (or the header).
    """
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CaptureError(path, f"cannot read file: {exc.strerror or exc}") from exc
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CaptureError(path, f"not a text file (byte {exc.start} is not UTF-8)") from exc
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    first = skip_rows
    names: list[str] | None = None
    if header:
        if len(lines) <= first:
            raise CaptureError(path, "file is empty (no header line)")
        names = _split(lines[first], delimiter)
        names = [n.strip() for n in names]
        first += 1
    if len(lines) <= first:
        raise CaptureError(path, "file is empty (no frames)")
    rows: list[list[str]] = []
    width = len(names) if names is not None else None
    last = len(lines)
    for k in range(first, len(lines)):
        line = lines[k]
        if not line.strip():
            raise CaptureError(path, "blank line inside the data", line=k + 1)
        parts = _split(line, delimiter)
        if width is None:
            width = len(parts)
        if len(parts) != width:
            src = "the header has" if names is not None else "the first data line has"
            trunc = ("truncated last line (no line end): " if k + 1 == last
                     and not text.endswith(("\n", "\r")) else "")
            raise CaptureError(path, f"{trunc}{len(parts)} values, {src} {width}", line=k + 1)
        rows.append(parts)
    if names is None:
        names = [str(k + 1) for k in range(width or 0)]
    cells = [list(c) for c in zip(*rows, strict=True)]
    numbers = np.arange(first + 1, len(lines) + 1, dtype=np.int64)
    return RawTable(path=path, names=names, cells=cells, lines=numbers)


def _split(line: str, delimiter: str | None) -> list[str]:
    return line.split() if delimiter is None else line.split(delimiter)


def read_parquet(path: Path) -> RawTable:
    """A Parquet file's columns (numeric columns as NumPy arrays, others as Python values)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        # pyarrow repeats the path ("Could not open Parquet input source '<path>': ..."): the
        # message names it once, and stays one short line
        why = re.sub(r"^Could not open Parquet input source '.*?': ", "", str(exc).strip())
        why = why.splitlines()[0] if why else type(exc).__name__
        why = why if len(why) <= 120 else why[:117] + "..."
        raise CaptureError(path, f"cannot read as Parquet: {why}") from exc
    if table.num_rows == 0:
        raise CaptureError(path, "file is empty (no frames)")
    cells: list[list[Any]] = []
    for col in table.columns:
        typ = col.type
        if pa.types.is_floating(typ) or pa.types.is_integer(typ):
            if col.null_count:
                cells.append(col.to_pylist())
            else:
                cells.append(col.to_numpy().astype(np.float64))
        else:
            if pa.types.is_dictionary(typ):
                col = col.cast(typ.value_type)
            cells.append(col.to_pylist())
    return RawTable(path=path, names=list(table.column_names), cells=cells,
                    lines=np.arange(1, table.num_rows + 1), parquet=True)


def read_raw(path: Path, cfg: TableConfig) -> RawTable:
    fmt = cfg.format_of(path)
    if fmt == "parquet":
        return read_parquet(path)
    delimiter = cfg.delimiter
    if delimiter is None:
        delimiter = {"csv": ",", "tsv": "\t", "whitespace": None}[fmt]
    return read_text(path, delimiter, cfg.header, cfg.skip_rows)


# ---------------------------------------------------------------------- one file
@dataclass
class FileFrames:
    """What one file holds: recorded frame numbers ``(T,)``, positions ``(T, P, J, 3)`` in
    metres with +Y up (topology joint order), the source person names, fps, repairs."""

    path: Path
    numbers: np.ndarray
    positions: np.ndarray
    persons: tuple[str, ...]
    fps: float | None
    checksum: str
    repairs: list[str]


def _frame_numbers(raw: RawTable, k: int) -> np.ndarray:
    values = raw.floats(k, "frame number")
    bad = np.flatnonzero(values != np.round(values))
    if bad.size:
        r = int(bad[0])
        raise raw.error(r, f"frame number {values[r]} is not an integer")
    top = np.iinfo(np.int32).max
    bad = np.flatnonzero((values < 0) | (values > top))
    if bad.size:
        r = int(bad[0])
        raise raw.error(r, f"frame number {_fmt(values[r])} is out of range 0..{top}")
    return values.astype(np.int64)


def _unit(raw: RawTable, cfg: TableConfig) -> tuple[float, float]:
    """The file's unit: from its unit column (every row the same) or the config."""
    if "unit" not in cfg.columns:
        return cfg.units
    k = raw.column_index(cfg.columns["unit"], "unit")
    values = raw.strings(k)
    first = values[0]
    for r, v in enumerate(values):
        if v != first:
            raise raw.error(r, f"mixed units in column {raw.names[k]!r}: {v!r} here, "
                            f"{first!r} on line {int(raw.lines[0])}")
    try:
        ratio = unit_ratio(first, "unit")
    except ConfigError:
        raise raw.error(0, f"unknown unit {first!r} in column {raw.names[k]!r} (m, cm, mm, "
                        "inch)") from None
    if cfg.units_set and ratio != cfg.units:
        raise raw.error(0, f"the file's unit {first!r} contradicts the dataset's `units`")
    return ratio


def to_metres(values: np.ndarray, cfg: TableConfig, unit: tuple[float, float]) -> np.ndarray:
    """Source coordinates ``(..., 3)`` -> metres, +Y up (float64)."""
    out = np.empty(values.shape, np.float64)
    for a in range(3):
        num, den = cfg.scale[a]
        v = values[..., a]
        if (num, den) != (1.0, 1.0):
            v = v * num / den
        if cfg.offset[a] != 0.0:
            v = v + cfg.offset[a]
        if unit != (1.0, 1.0):
            v = v * unit[0] / unit[1]
        out[..., a] = v
    if cfg.up == "+y":
        return out
    turned = np.empty_like(out)
    for a, (src, sign) in enumerate(UP_AXES[cfg.up]):
        turned[..., a] = out[..., src] * sign
    return turned


class _JointMap:
    """Source joint name -> topology joint index."""

    def __init__(self, cfg: TableConfig, topo_joints: Sequence[str],
                 required: Sequence[str] | None = None) -> None:
        self.topo = list(topo_joints)
        self.index = {j: k for k, j in enumerate(self.topo)}
        self.rename = cfg.joint_names
        need = set(self.topo if required is None else required)
        #: topology joint index -> whether the file must have it (else NaN when absent)
        self.required = [j in need for j in self.topo]

    def __call__(self, name: str) -> int | None:
        return self.index.get(self.rename.get(name, name))


def _wide_columns(raw: RawTable, cfg: TableConfig, jmap: _JointMap,
                  person_hint: str | None) -> tuple[list[str], np.ndarray]:
    """Source persons and an index array ``(P, J, 3)`` of the coordinate columns."""
    J = len(jmap.topo)
    if cfg.joints is not None:
        P = 1 if person_hint is not None else (cfg.n_persons or 1)
        persons = ([person_hint] if person_hint is not None
                   else list(cfg.persons or [chr(ord("A") + p) for p in range(P)]))
        n_src = len(cfg.joints)
        expected = cfg.leading + P * n_src * 3
        if len(raw.names) != expected:
            raise raw.error(0, f"{len(raw.names)} values a row, expected {expected} "
                            f"({cfg.leading} leading + {P} person(s) x {n_src} joints x 3)")
        cols = np.full((P, J, 3), -1, np.int64)
        for j, name in enumerate(cfg.joints):
            t = jmap(name)
            if t is not None:
                for p in range(P):
                    base = cfg.leading + (p * n_src + j) * 3
                    cols[p, t] = (base, base + 1, base + 2)
        missing = [jmap.topo[t] for t in range(J) if cols[0, t, 0] < 0 and jmap.required[t]]
        if missing:
            raise ConfigError(f"datasets.{cfg.name}.joints: no column for topology joint(s) "
                              f"{', '.join(missing)} (rename with joint_names)")
        return persons, cols
    template = cfg.coordinates or ""
    regex = re.escape(template)
    known = sorted({*jmap.topo, *jmap.rename}, key=len, reverse=True)
    groups = {"person": ("|".join(map(re.escape, cfg.persons)) if cfg.persons else ".+?"),
              "joint": "|".join(map(re.escape, known)), "axis": "[xyzXYZ]"}
    for f, rx_f in groups.items():
        regex = regex.replace(re.escape("{" + f + "}"), f"(?P<{f}>{rx_f})", 1)
    rx = re.compile(f"^{regex}$")
    found: dict[tuple[str, int, int], int] = {}
    person_order: list[str] = []
    for k, name in enumerate(raw.names):
        m = rx.match(name)
        if not m:
            continue
        axis = m.group("axis").lower()
        if axis not in AXES:
            continue
        t = jmap(m.group("joint"))
        if t is None:
            continue
        person = m.groupdict().get("person") or (person_hint or "A")
        if person not in person_order:
            person_order.append(person)
        found[(person, t, AXES.index(axis))] = k
    if cfg.persons is not None and person_hint is None:
        unknown = [p for p in person_order if p not in cfg.persons]
        if unknown:
            raise raw.error(None, f"unknown person {unknown[0]!r} in the column names "
                            f"(the dataset's persons are {', '.join(cfg.persons)})")
        person_order = list(cfg.persons)
    elif "{person}" in template:
        person_order = sorted(person_order)
    if not person_order:
        raise raw.error(None, f"no column matches the template {template!r} with a joint of "
                        f"the topology; columns: {_short(raw.names)}")
    cols = np.full((len(person_order), J, 3), -1, np.int64)
    for p, person in enumerate(person_order):
        for t in range(J):
            for a in range(3):
                k = found.get((person, t, a))
                if k is None and not jmap.required[t]:
                    continue
                if k is None:
                    want = template.replace("{person}", person).replace(
                        "{joint}", jmap.topo[t]).replace("{axis}", AXES[a])
                    raise raw.error(None, f"missing column {want!r} (joint {jmap.topo[t]!r}, "
                                    f"axis {AXES[a]}, person {person!r})")
                cols[p, t, a] = k
    return person_order, cols


def _frames_of(raw: RawTable, cfg: TableConfig, fps: float | None) -> tuple[np.ndarray,
                                                                             float | None]:
    """Per-row recorded frame numbers (int64) and the fps, from the frame or time column."""
    if "frame" in cfg.columns:
        return _frame_numbers(raw, raw.column_index(cfg.columns["frame"], "frame")), fps
    if "time" in cfg.columns:
        k = raw.column_index(cfg.columns["time"], "time")
        t = raw.floats(k, "time")
        return t, fps
    return np.arange(raw.n_rows, dtype=np.int64), fps


def _times_to_numbers(raw: RawTable, rows: np.ndarray, t: np.ndarray,
                      fps: float | None) -> tuple[np.ndarray, float]:
    """Distinct sorted times -> frame numbers at ``fps``.

    Default fps: 1 / the median time step, snapped to the nearest integer when within 0.1 %
    of it (times are often written with few decimals).
    """
    dt = np.diff(t)
    if fps is None:
        if t.size < 2:
            raise raw.error(None, "one frame only: the frame rate cannot be told from the "
                            "time column; set fps")
        fps = float(1.0 / np.median(dt))
        if abs(fps - round(fps)) < 1e-3 * fps:  # times written with few decimals
            fps = float(round(fps))
    numbers = np.round((t - t[0]) * fps).astype(np.int64)
    same = np.flatnonzero(np.diff(numbers) == 0)
    if same.size:
        r = int(rows[same[0] + 1])
        raise raw.error(r, f"time {t[same[0] + 1]} s is less than one frame (1/{fps:g} s) "
                        f"after the previous frame's {t[same[0]]} s")
    return numbers, fps


def _check_order(raw: RawTable, rows: np.ndarray, numbers: np.ndarray, values: np.ndarray,
                 repairs: list[str]) -> np.ndarray:
    """Keep-mask of wide rows: increasing frame numbers, exact duplicates dropped (repair)."""
    keep = np.ones(numbers.size, bool)
    prev_row = 0
    for r in range(1, numbers.size):
        a, b = numbers[prev_row], numbers[r]
        if b == a:
            if np.array_equal(values[r], values[prev_row]):
                keep[r] = False
                repairs.append(f"line {int(raw.lines[rows[r]])}: exact duplicate of frame {b} "
                               "dropped")
                continue
            raise raw.error(int(rows[r]), f"frame number {b} repeats with different values")
        if b < a:
            raise raw.error(int(rows[r]), f"frame number {b} goes back (previous {a})")
        if b > a + 1:
            repairs.append(f"line {int(raw.lines[rows[r]])}: frame numbers skip from {a} to "
                           f"{b} ({b - a - 1} missing); kept with recorded times")
        prev_row = r
    return keep


def read_wide(raw: RawTable, cfg: TableConfig, jmap: _JointMap, person_hint: str | None,
              fps: float | None) -> tuple[np.ndarray, np.ndarray, list[str], float | None,
                                          list[str]]:
    persons, cols = _wide_columns(raw, cfg, jmap, person_hint)
    P, J = cols.shape[:2]
    flat = cols.reshape(-1)
    needed = sorted(set(flat.tolist()) - {-1})
    values = raw.float_block(needed, "coordinate")
    values[-1] = np.full(raw.n_rows, np.nan)  # a joint the output does not need, absent
    pos = np.stack([values[k] for k in flat], axis=1).reshape(raw.n_rows, P, J, 3)
    numbers, fps = _frames_of(raw, cfg, fps)
    rows = np.arange(raw.n_rows)
    if "time" in cfg.columns and "frame" not in cfg.columns:
        bad = np.flatnonzero(np.diff(numbers) <= 0)
        if bad.size:
            r = int(bad[0]) + 1
            raise raw.error(r, f"time {numbers[r]} s does not increase (previous "
                            f"{numbers[r - 1]} s)")
        numbers, fps = _times_to_numbers(raw, rows, numbers, fps)
    repairs: list[str] = []
    # compare duplicates on every value of the row (as the SBU reader does)
    keep = _check_order(raw, rows, numbers, _row_values(raw, needed, values), repairs)
    return numbers[keep], pos[keep], persons, fps, repairs


def _row_values(raw: RawTable, needed: list[int], values: dict[int, np.ndarray]) -> np.ndarray:
    return np.stack([values[k] for k in needed], axis=1)


def read_long(raw: RawTable, cfg: TableConfig, jmap: _JointMap, person_hint: str | None,
              fps: float | None) -> tuple[np.ndarray, np.ndarray, list[str], float | None,
                                          list[str]]:
    c = cfg.columns
    jk = raw.column_index(c.get("joint", "joint"), "joint")
    xyz = [raw.floats(raw.column_index(c.get(a, a), a), a) for a in AXES]
    has_person = "person" in c or ("person" in raw.names and person_hint is None)
    if has_person:
        pk = raw.column_index(c.get("person", "person"), "person")
        pvals = raw.strings(pk)
    else:
        pvals = [person_hint or "A"] * raw.n_rows
    if person_hint is not None and has_person:
        other = next((r for r, p in enumerate(pvals) if p != pvals[0]), None)
        if other is not None:
            raise raw.error(other, f"person {pvals[other]!r} in a file of one person "
                            f"({pvals[0]!r} on line {int(raw.lines[0])})")
        pvals = [person_hint] * raw.n_rows
    if cfg.persons is not None and person_hint is None:
        persons = list(cfg.persons)
        pidx = {p: k for k, p in enumerate(persons)}
        for r, p in enumerate(pvals):
            if p not in pidx:
                raise raw.error(r, f"unknown person {p!r} (the dataset's persons are "
                                f"{', '.join(persons)})")
    else:
        persons = sorted(set(pvals))
        pidx = {p: k for k, p in enumerate(persons)}
    p_of = np.array([pidx[p] for p in pvals], np.int64)
    jnames = raw.strings(jk)
    j_of = np.array([-1 if (t := jmap(n)) is None else t for n in jnames], np.int64)
    if "frame" in c or "frame" in raw.names:
        fk = raw.column_index(c.get("frame", "frame"), "frame")
        fnum = _frame_numbers(raw, fk)
        time_col = False
    elif "time" in c:
        fnum = raw.floats(raw.column_index(c["time"], "time"), "time")
        time_col = True
    else:
        raise raw.error(None, "missing column 'frame' (a long table needs a frame or time "
                        "column; name it in `columns`)")
    use = np.flatnonzero(j_of >= 0)
    uniq, inverse = np.unique(fnum[use], return_inverse=True)
    if time_col:
        first_rows = use[np.unique(inverse, return_index=True)[1]]
        numbers, fps = _times_to_numbers(raw, first_rows, uniq, fps)
    else:
        numbers = uniq.astype(np.int64)
    T, P, J = uniq.size, len(persons), len(jmap.topo)
    key = (inverse * P + p_of[use]) * J + j_of[use]
    order = np.argsort(key, kind="stable")
    dup = np.flatnonzero(np.diff(key[order]) == 0)
    if dup.size:
        r0, r1 = int(use[order[dup[0]]]), int(use[order[dup[0] + 1]])
        raise raw.error(r1, f"frame {_fmt(fnum[r1])}, person {pvals[r1]!r}, joint "
                        f"{jnames[r1]!r} repeats line {int(raw.lines[r0])}")
    pos = np.full((T, P, J, 3), np.nan, np.float64)
    flat = pos.reshape(-1, 3)
    flat[key] = np.stack([x[use] for x in xyz], axis=1)
    have = np.zeros(T * P * J, bool)
    have[key] = True
    have |= np.tile(~np.array(jmap.required, bool), T * P)
    if not have.all():
        miss = int(np.flatnonzero(~have)[0])
        t, rest = divmod(miss, P * J)
        p, j = divmod(rest, J)
        raise raw.error(None, f"frame {_fmt(uniq[t])} has no row for joint "
                        f"{jmap.topo[j]!r} of person {persons[p]!r}")
    repairs: list[str] = []
    if numbers.size > 1:
        steps = np.diff(numbers)
        for k in np.flatnonzero(steps > 1)[:20]:
            repairs.append(f"frame numbers skip from {numbers[k]} to {numbers[k + 1]} "
                           f"({steps[k] - 1} missing); kept with recorded times")
    return numbers, pos, persons, fps, repairs


def _fmt(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:g}"


def read_file(path: Path, cfg: TableConfig, topo_joints: Sequence[str],
              person: str | None = None, fps: float | None = None,
              required: Sequence[str] | None = None) -> FileFrames:
    """Read one table file: every person in it, or the one person ``person`` of the sequence.

    Positions come back in metres, +Y up, in the order of ``topo_joints``.
    """
    raw = read_raw(path, cfg)
    jmap = _JointMap(cfg, topo_joints, required)
    unit = _unit(raw, cfg)
    fps = fps if fps is not None else cfg.fps
    reader = read_long if cfg.layout == "long" else read_wide
    numbers, pos, persons, fps, repairs = reader(raw, cfg, jmap, person, fps)
    with np.errstate(over="ignore", invalid="ignore"):
        pos_m = to_metres(pos, cfg, unit).astype(np.float32)
    bad = np.argwhere(~np.isfinite(pos_m) & np.array(jmap.required)[None, None, :, None])
    if bad.size:
        t, p, j, a = bad[0]
        raise CaptureError(path, f"frame {numbers[t]}: {'xyz'[a]} of joint {topo_joints[j]!r} "
                           f"of person {persons[p]!r} ({pos[t, p, j, a]:g} source units) is "
                           "too large in magnitude in metres")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    return FileFrames(path=path, numbers=numbers, positions=pos_m, persons=tuple(persons),
                      fps=fps, checksum=digest, repairs=repairs)


# ---------------------------------------------------------------------- sequences
@dataclass(frozen=True)
class SequenceSource:
    """One sequence of a table dataset: where its files are and what it is."""

    sequence_id: str
    group: str
    label: str
    files: tuple[manifest_mod.PersonFile, ...]
    row: manifest_mod.ManifestRow | None = None


def _pattern_regex(pattern: str, persons: Sequence[str] | None = None
                   ) -> tuple[re.Pattern[str], str, list[str]]:
    """A path pattern -> (regex over relative POSIX paths, glob, field names in order).

    A field matches the shortest text it can (``{sequence}_{person}`` splits ``a_b_A`` as
    ``a`` / ``b_A``), except ``{person}`` when ``persons`` are given: it then matches one of
    those names only (``a_b`` / ``A``).
    """
    regex, glob, names, pos = "", "", [], 0
    for m in _FIELD.finditer(pattern):
        lit = pattern[pos:m.start()]
        regex += re.escape(lit)
        glob += lit
        name = m.group(1)
        if name in names:
            regex += f"(?P={name})"
        elif name == "person" and persons:
            regex += f"(?P<person>{'|'.join(re.escape(q) for q in persons)})"
            names.append(name)
        else:
            regex += f"(?P<{name}>[^/]+?)"
            names.append(name)
        glob += "*"
        pos = m.end()
    regex += re.escape(pattern[pos:])
    glob += pattern[pos:]
    return re.compile(f"^{regex}$"), glob, names


def load_manifest(cfg: TableConfig) -> manifest_mod.Manifest:
    """The dataset's manifest, a row's problem kept for its group (not raised here)."""
    assert cfg.manifest is not None
    return manifest_mod.load(cfg.manifest, base=cfg.root, labelled=cfg.labelled,
                             persons=cfg.persons, strict=False)


def _pattern_files(cfg: TableConfig, group: str | None) -> list[tuple[Path, dict[str, str]]]:
    """Files matching the path pattern (of one group, or all), with their fields."""
    root = cfg.root
    if root is None or not root.is_dir():
        raise ConfigError(f"datasets.{cfg.name}.root: folder {str(root)!r} does not exist")
    pattern = cfg.files or ""
    if group is not None:  # only the group's files: its name in the pattern
        if not manifest_mod.NAME_PATTERN.match(group):
            raise ConfigError(f"datasets.{cfg.name}: {group!r} is not a group name")
        pattern = pattern.replace("{group}", group)
    regex, glob, _ = _pattern_regex(pattern)
    # a listed person's name first (``high_five_A`` is high_five / A), else any split (so
    # that a file of an unlisted person is an error, not skipped)
    named = _pattern_regex(pattern, cfg.persons)[0] if cfg.persons else regex
    out = []
    for path in sorted(root.glob(glob)):
        rel = path.relative_to(root).as_posix()
        m = named.match(rel) or regex.match(rel)
        if m and path.is_file():
            fields = m.groupdict()
            if group is not None:
                fields["group"] = group
            elif not manifest_mod.NAME_PATTERN.match(fields["group"]):
                raise CaptureError(path, f"group {fields['group']!r} (from the path pattern) "
                                   "may hold only letters, digits, '_', '.' and '-'")
            out.append((path, fields))
    return out


def discover(cfg: TableConfig, group: str) -> list[SequenceSource]:
    """The sequences of one group, from the path pattern or the manifest.

    Problems of this group's files or manifest rows raise :class:`CaptureError`; those of
    other groups do not.
    """
    if cfg.manifest is not None:
        m = load_manifest(cfg)
        m.check(group)
        return [SequenceSource(sequence_id=r.sequence_id(cfg.name), group=r.group,
                               label=_label(cfg, r.label, r.where), files=r.files, row=r)
                for r in m.rows_of(group)]
    names = _pattern_regex(cfg.files or "")[2]
    per_seq: dict[tuple[str, ...], dict[str, Any]] = {}
    for path, fields in _pattern_files(cfg, group):
        key = tuple(fields[n] for n in names if n != "person")
        entry = per_seq.setdefault(key, {"fields": fields, "files": {}})
        person = fields.get("person")
        if person is not None and cfg.persons is not None and person not in cfg.persons:
            raise CaptureError(path, f"unknown person {person!r} in the file name (the "
                               f"dataset's persons are {', '.join(cfg.persons)})")
        entry["files"][person] = path
    out = []
    for key, entry in per_seq.items():
        fields, files_by_person = entry["fields"], entry["files"]
        first = next(iter(files_by_person.values()))
        label = _label(cfg, fields.get("label", ""), str(first))
        if "person" in names:
            persons = list(cfg.persons) if cfg.persons else sorted(files_by_person)
            missing = [p for p in persons if p not in files_by_person]
            if missing:
                raise CaptureError(first, f"sequence {'/'.join(key)} has no file for person "
                                   f"{missing[0]!r} (pattern {cfg.files!r})")
            files = tuple(manifest_mod.PersonFile(path=files_by_person[p], person=p)
                          for p in persons)
        else:
            files = (manifest_mod.PersonFile(path=files_by_person[None]),)
        out.append(SequenceSource(sequence_id=f"{cfg.name}/{'/'.join(key)}", group=group,
                                  label=label, files=files))
    return out


def _label(cfg: TableConfig, raw_label: str, where: str) -> str:
    if not cfg.labelled:
        return ""
    if cfg.labels:
        if raw_label not in cfg.labels:
            raise CaptureError(where, f"label {raw_label!r} is not in the dataset's labels "
                               f"({_short(list(cfg.labels))})")
        return cfg.labels[raw_label]
    return raw_label


def group_labels(cfg: TableConfig) -> dict[str, frozenset[str]] | None:
    """Group -> its class names, from the manifest or the path pattern's ``{label}`` field
    (``None`` when a group's label cannot be read without its files: a row with a problem, a
    label missing from ``labels``)."""
    out: dict[str, set[str]] = {}
    try:
        if cfg.manifest is not None:
            m = load_manifest(cfg)
            if m.errors:
                return None
            for r in m.rows:
                out.setdefault(r.group, set()).add(_label(cfg, r.label, r.where))
        else:
            for path, fields in _pattern_files(cfg, None):
                out.setdefault(fields["group"], set()).add(
                    _label(cfg, fields.get("label", ""), str(path)))
    except CaptureError:
        return None  # the group's ingest says what is wrong
    return {g: frozenset(v) for g, v in out.items()}


def list_groups(cfg: TableConfig) -> list[str]:
    """Capture groups, sorted (from the manifest, or the ``{group}`` field of the files)."""
    if cfg.manifest is not None:
        return load_manifest(cfg).groups()
    return sorted({fields["group"] for _, fields in _pattern_files(cfg, None)})


def group_files(cfg: TableConfig, group: str) -> list[Path]:
    """Source files of one group (its ingest job's inputs; those that exist). Never raises
    for a problem of the group's content: that is its ingest job's error."""
    if cfg.manifest is not None:
        m = load_manifest(cfg)
        return sorted({f.path for r in m.rows_of(group) for f in r.files if f.path.is_file()})
    return sorted(path for path, _ in _pattern_files(cfg, group))


def read_sequence(src: SequenceSource, cfg: TableConfig, topo_joints: Sequence[str],
                  cache: dict | None = None, required: Sequence[str] | None = None) -> Capture:
    """Read, align (per-person offsets) and cut (segment) one sequence."""
    cache = {} if cache is None else cache
    row_fps = src.row.fps if src.row is not None else None
    parts: list[FileFrames] = []
    for f in src.files:
        key = (f.path, f.person)
        if key not in cache:
            cache[key] = read_file(f.path, cfg, topo_joints, person=f.person, fps=row_fps,
                                   required=required)
        parts.append(cache[key])
    fps_values = {p.fps for p in parts}
    fps = next(iter(fps_values))
    if len(fps_values) > 1:
        raise CaptureError(parts[1].path, f"frame rate {parts[1].fps:g} differs from the "
                           f"{parts[0].fps:g} of {parts[0].path} (same sequence)")
    if fps is None:
        where = src.row.where if src.row is not None else str(parts[0].path)
        raise CaptureError(where, "no frame rate: set the dataset's fps, a time column or the "
                           "manifest's fps")
    repairs = [f"{p.path.name}: {r}" if len(parts) > 1 else r for p in parts for r in p.repairs]
    if len(parts) == 1:
        numbers, pos = parts[0].numbers, parts[0].positions
    else:
        offsets = [f.offset for f in src.files]
        lengths = [p.numbers.size - o for p, o in zip(parts, offsets, strict=True)]
        for p, o, f in zip(parts, offsets, src.files, strict=True):
            if p.numbers.size <= o:
                where = src.row.where if src.row is not None else str(p.path)
                raise CaptureError(where, f"person {f.person!r}: offset {o} leaves no frame of "
                                   f"{p.path} ({p.numbers.size} frames)")
        n = min(lengths)
        if len(set(lengths)) > 1:
            log.info("%s: persons' files give %s frames after offsets; keeping the %d all "
                     "have", src.sequence_id, lengths, n)
        numbers = parts[0].numbers[offsets[0]:offsets[0] + n]
        pos = np.concatenate([p.positions[o:o + n] for p, o in zip(parts, offsets,
                                                                    strict=True)], axis=1)
    if src.row is not None and (src.row.start is not None or src.row.stop is not None):
        seg = src.row.segment(numbers.size)
        numbers, pos = numbers[seg], pos[seg]
    participants = tuple(
        (f.participant or f.person or "") for f in src.files) if src.files[0].person else ()
    checksum = (parts[0].checksum if len(parts) == 1 else hashlib.sha256(
        "\n".join(p.checksum for p in parts).encode()).hexdigest())
    return Capture(
        sequence_id=src.sequence_id, dataset=cfg.name, group=src.group, label=src.label,
        positions=pos, source_frames=numbers.astype(np.int32), fps=float(fps),
        source="; ".join(str(p.path) for p in parts), participants=participants,
        checksum=checksum, repairs=repairs,
    )


def read_group(cfg: TableConfig, group: str, topo_joints: Sequence[str],
               required: Sequence[str] | None = None) -> list[Capture]:
    """Every sequence of one group, sorted by sequence id; persons must agree in number.

    Positions are in the order of ``topo_joints``; a joint not in ``required`` (default: all)
    may be absent from the files (its positions are then NaN: a topology map does not read it).
    """
    sources = sorted(discover(cfg, group), key=lambda s: s.sequence_id)
    if not sources:
        raise ConfigError(f"datasets.{cfg.name}: no sequence of group {group!r}")
    cache: dict = {}
    caps = []
    for src in sources:
        cap = read_sequence(src, cfg, topo_joints, cache, required)
        for r in cap.repairs:
            log.warning("%s: repaired: %s", cap.source, r)
        if caps and cap.n_persons != caps[0].n_persons:
            raise CaptureError(cap.source.split("; ")[0],
                               f"{cap.n_persons} person(s), but {caps[0].sequence_id} of the "
                               f"same group has {caps[0].n_persons}")
        caps.append(cap)
    return caps


def folds(cfg: TableConfig, config_folds: Mapping[str, int]) -> dict[str, int]:
    """Group -> fold: manifest, else ``folds:``, else leave-one-group-out."""
    groups = list_groups(cfg)
    manifest_folds = {}
    if cfg.manifest is not None:
        manifest_folds = load_manifest(cfg).fold_map()
        clash = sorted(g for g in manifest_folds if g in config_folds
                       and config_folds[g] != manifest_folds[g])
        if clash:
            g = clash[0]
            raise ConfigError(f"datasets.{cfg.name}.folds: group {g!r} has fold "
                              f"{config_folds[g]} here but {manifest_folds[g]} in the manifest "
                              f"{cfg.manifest}")
    return manifest_mod.resolve_folds(groups, manifest_folds, dict(config_folds))


# ---------------------------------------------------------------------- the dataset kind
#: JSON-schema properties of a ``kind: table`` entry's own settings (see the README)
SETTINGS: dict[str, Any] = {
    "root": {"type": ["string", "null"],
             "description": "folder of the files (the path pattern starts here; manifest paths "
                            "too, when set); the dataset is used when it exists"},
    "files": {"type": "string",
              "description": "path pattern with fields {group} {label} {sequence} {person}"},
    "manifest": {"type": "string", "description": "manifest CSV (instead of `files`)"},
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
    "fps": {"type": "number", "exclusiveMinimum": 0},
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


class TableKind(DatasetKind):
    """Kind ``table``: delimited text or Parquet files found by a path pattern or manifest."""

    name = "table"
    description = "joint tables (CSV, TSV, whitespace, Parquet; long or wide)"
    settings: ClassVar[dict[str, Any]] = SETTINGS
    #: it reads through the skeleton settings (map_to, fps_out), like kind bvh
    sources = ("datasets/table.py", "datasets/manifest.py", "datasets/skeleton.py",
               "topology_map.py", "resample.py", "topologies/maps/*.yaml")

    @staticmethod
    def config(spec: DatasetSpec) -> TableConfig:
        own = {k: v for k, v in spec.options.items() if k in SETTINGS}
        # ``labelled`` is a setting of every kind (srbp.datasets.kind.COMMON_SETTINGS)
        return TableConfig.from_options(spec.name, {**own, "labelled": spec.labelled})

    def unavailable(self, spec: DatasetSpec) -> str | None:
        root, manifest = spec.options.get("root"), spec.options.get("manifest")
        if root and not Path(root).expanduser().is_dir():
            return f"folder {root!r} does not exist"
        if manifest and not Path(manifest).expanduser().is_file():
            return f"manifest {manifest!r} does not exist"
        if not root and not manifest:
            return f"neither datasets.{spec.name}.root nor .manifest is set"
        return None

    def groups(self, spec: DatasetSpec) -> list[str]:
        return list_groups(self.config(spec))

    def group_inputs(self, spec: DatasetSpec, group: str) -> list[Path]:
        return group_files(self.config(spec), group)

    def read_group(self, spec: DatasetSpec, group: str) -> list[Capture]:
        from srbp.datasets.skeleton import SkeletonOptions

        opts = SkeletonOptions.from_options(spec.name, spec.options)
        caps = read_group(self.config(spec), group, opts.topology.joints,
                          required=opts.required_joints)
        return [opts.apply(c, where=c.source) for c in caps]

    def folds(self, spec: DatasetSpec) -> dict[str, int]:
        return folds(self.config(spec), spec.folds)

    def group_labels(self, spec: DatasetSpec) -> dict[str, frozenset[str]] | None:
        return group_labels(self.config(spec))

    def frames_topology(self, spec: DatasetSpec):
        from srbp.datasets.skeleton import SkeletonOptions

        return SkeletonOptions.from_options(spec.name, spec.options).output_topology

    def read_capture(self, spec: DatasetSpec, files: Sequence[Path], name: str) -> Capture:
        """One table file holding every person, or one file per person (the dataset's
        ``persons`` names in order, else A, B, ...), read as :func:`read_sequence` reads a
        sequence of the dataset (layout, columns, units, scale/offset, up axis, fps or time
        column), then mapped and resampled as the dataset's ``map_to`` / ``fps_out`` say."""
        from srbp.datasets.skeleton import SkeletonOptions

        own = {k: v for k, v in spec.options.items() if k in SETTINGS}
        cfg = TableConfig.from_options(spec.name, own, captures_only=True)
        opts = SkeletonOptions.from_options(spec.name, spec.options)
        return read_capture(cfg, opts, files, name)


def read_capture(cfg: TableConfig, opts: Any, files: Sequence[Path], name: str) -> Capture:
    """A capture outside the dataset's files (see :meth:`TableKind.read_capture`); ``opts``
    is the dataset's :class:`~srbp.datasets.skeleton.SkeletonOptions`."""
    from dataclasses import replace

    from srbp.features._names import default_person_ids

    files = [Path(f) for f in files]
    if len(files) == 1:
        people: tuple[manifest_mod.PersonFile, ...] = (manifest_mod.PersonFile(path=files[0]),)
    else:
        names = list(cfg.persons) if cfg.persons else list(default_person_ids(len(files)))
        if len(names) != len(files):
            raise ConfigError(f"capture {name!r}: {len(files)} person files, the dataset "
                              f"{cfg.name!r} has {len(names)} persons ({', '.join(names)})")
        people = tuple(manifest_mod.PersonFile(path=f, person=p)
                       for f, p in zip(files, names, strict=True))
    src = SequenceSource(sequence_id=f"query/{name}", group="query", label="", files=people)
    cap = read_sequence(src, cfg, opts.topology.joints, required=opts.required_joints)
    for r in cap.repairs:
        log.warning("%s: repaired: %s", cap.source, r)
    cap = opts.apply(cap, where=cap.source)
    return replace(cap, dataset="query", repairs=list(cap.repairs))


KIND = TableKind()
