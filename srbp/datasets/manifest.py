"""The dataset manifest: a CSV that lists a dataset's sequences, their labels, groups and files.

One row per sequence, or per labelled segment of a longer recording. Columns (a header line is
required; column order is free; cells are trimmed; blank lines are skipped):

``sequence`` (required)
    the sequence's name, unique within its group; letters, digits, ``_ . -``. The sequence id
    in the frames and index files is ``<dataset>/<group>/<sequence>``.
``group`` (required)
    the capture group: the unit of ingest (one job) and of cross-subject folds (sequences of
    one group are never split between training and test). Letters, digits, ``_ . -``.
``label``
    the class name; required and non-empty in a labelled dataset. A dataset configured with
    ``labelled: false`` (captures to retrieve or classify later) needs no label: its
    sequences get the empty label ``""`` and it is ingested and featurised, not evaluated.
``fold``
    optional cross-validation fold of the row's group (an integer >= 1); every row of a group
    that gives one must give the same.
``file``
    the file holding every person of the sequence; or, instead, one column ``file_<P>`` per
    person ``P`` (``file_A``, ``file_B``, or the person names of the source) for one file per
    person. Paths are relative to the manifest's folder (or to the dataset's ``root``).
``offset_<P>``
    optional, with ``file_<P>``: frame ``k`` of the sequence is frame ``k + offset`` of person
    ``P``'s file (an integer >= 0; default 0), for partners whose recordings are shifted.
``participant_<P>``
    optional: who plays person ``P`` (recorded in the index).
``start``, ``stop``
    optional segment of the recording: frame indices (0-based, counted after the offsets),
    ``start`` included, ``stop`` excluded, as Python slices; empty = the recording's start or
    end. A segment outside its recording is an error when the file is read
    (:meth:`SequenceRow.segment`).
``fps``
    optional frame rate of the row's files (frames per second, > 0), overriding the one the
    file states or the dataset's.
any other column (``leader``, ``notes``, ...)
    per-sequence metadata: kept as text (trimmed) in :attr:`SequenceRow.metadata`, written
    with the sequence's frames and as a column of the dataset index (``srbp index``), where the
    report and the analyses read it. A name one letter or so from a known column (``lable``,
    ``particpant_B``: :func:`difflib.get_close_matches`, cutoff 0.8) is taken for a typo and is
    an error, as is a name with a person suffix of another prefix known here.

A file must lie inside the folder paths start from (the dataset's ``root``, else the
manifest's folder), symlinks resolved: ``../../etc/passwd``, an absolute path elsewhere or a
symlink pointing out of it is an error unless the dataset sets ``allow_outside_root: true``
(:func:`outside_root`).

Numbers are ASCII digits as C reads them: ``1_0`` (which Python's ``int()`` takes as 10) is
not a number.

Errors are :class:`srbp.errors.CaptureError` with the message ``<manifest>:<line>: <what is
wrong>``.
"""

from __future__ import annotations

import csv
import difflib
import math
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from srbp.errors import CaptureError
from srbp.io.source import check_regular, read_source, strict_number

#: Allowed characters of group and sequence names (they become file names and Snakemake
#: wildcard values).
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_.-]+$")

#: Columns without a person suffix.
PLAIN_COLUMNS = ("sequence", "group", "label", "fold", "file", "start", "stop", "fps")
#: Columns with a person suffix: ``<prefix>_<person>``.
PERSON_PREFIXES = ("file", "offset", "participant")
PERSON_COLUMN = re.compile(r"^(file|offset|participant)_(.+)$")


@dataclass(frozen=True)
class PersonFile:
    """One source file of a sequence.

    ``person`` is the person's name in the source (the ``file_<P>`` suffix), or ``None`` when
    the file holds every person of the sequence. ``offset`` is in frames.
    """

    path: Path
    person: str | None = None
    offset: int = 0
    participant: str = ""


@dataclass(frozen=True)
class SequenceRow:
    """One sequence (or segment): a manifest row, or an inline ``sequences:`` entry of a
    dataset (the manifest's columns as keys, :mod:`srbp.datasets.bvh`)."""

    #: the manifest file, or the configuration key of an inline entry
    source: Path | str
    #: the 1-based manifest line (``None`` for an inline entry)
    line: int | None
    #: the sequence's name within its group (the ``sequence`` column)
    name: str
    group: str
    files: tuple[PersonFile, ...]
    label: str
    #: the ``fold`` column: the group's cross-validation fold (>= 1)
    fold: int | None = None
    #: the segment ``start:stop`` in frames after the offsets (``None``: the recording's end)
    start: int | None = None
    stop: int | None = None
    #: frames per second of the row's files, overriding the file's or the dataset's
    fps: float | None = None
    #: the other columns of the row: (name, text) pairs in header order (per-sequence metadata)
    metadata: tuple[tuple[str, str], ...] = ()

    @property
    def where(self) -> str:
        """``<manifest>:<line>`` (or the configuration key), for messages."""
        return f"{self.source}:{self.line}" if self.line is not None else str(self.source)

    def sequence_id(self, dataset: str) -> str:
        """``<dataset>/<group>/<name>``."""
        return f"{dataset}/{self.group}/{self.name}"

    @property
    def persons(self) -> tuple[str, ...]:
        """Source person names of per-person files, in column order (empty for one file)."""
        return tuple(f.person for f in self.files if f.person is not None)

    @property
    def participants(self) -> tuple[str, ...]:
        return tuple(f.participant for f in self.files if f.person is not None)

    def error(self, message: str) -> CaptureError:
        """A :class:`CaptureError` naming this row's manifest line."""
        return CaptureError(self.source, message, line=self.line)

    def segment(self, n_frames: int) -> slice:
        """The row's frames in a recording of ``n_frames`` frames (after offsets).

        Raises :class:`CaptureError` naming the manifest line when the segment does not lie
        inside the recording or is empty.
        """
        start = 0 if self.start is None else self.start
        stop = n_frames if self.stop is None else self.stop
        if stop > n_frames or start >= n_frames:
            raise self.error(
                f"segment {start}..{stop} of sequence {self.name!r} is outside its "
                f"recording ({n_frames} frames: 0..{n_frames})"
            )
        if stop <= start:
            raise self.error(f"segment {start}..{stop} of sequence {self.name!r} is empty")
        return slice(start, stop)


@dataclass
class Manifest:
    """A parsed, validated manifest."""

    path: Path
    rows: list[SequenceRow] = field(default_factory=list)
    labelled: bool = True
    #: group -> the first problem of one of its rows (``strict=False``)
    errors: dict[str, CaptureError] = field(default_factory=dict)

    def check(self, group: str) -> None:
        """Raise the first problem of ``group``'s rows, if any."""
        if group in self.errors:
            raise self.errors[group]

    def groups(self) -> list[str]:
        """Capture groups, sorted (with the groups of rows that have a problem)."""
        return sorted({r.group for r in self.rows} | set(self.errors))

    def rows_of(self, group: str) -> list[SequenceRow]:
        """Rows of one group, in manifest order."""
        return [r for r in self.rows if r.group == group]

    def files_of(self, group: str) -> list[Path]:
        """Distinct source files of one group, sorted (the inputs of its ingest job)."""
        return sorted({f.path for r in self.rows_of(group) for f in r.files})

    def fold_map(self) -> dict[str, int]:
        """Group -> fold, for the groups whose rows give one (and have no problem)."""
        return {r.group: r.fold for r in self.rows
                if r.fold is not None and r.group not in self.errors}

    def labels(self) -> list[str]:
        """Class names used, sorted."""
        return sorted({r.label for r in self.rows})


def outside_root(path: Path, root: Path) -> str | None:
    """Why ``path`` is not inside the folder ``root`` (both with symlinks resolved), else
    ``None``: ``outside the dataset root <root>; set allow_outside_root: true to read it``
    (or ``a link to <real>, outside the dataset root; ...``)."""
    real, base = path.resolve(), root.resolve()
    if real == base or base in real.parents:
        return None
    if str(real) == os.path.normpath(path.absolute()):
        return f"outside the dataset root {base}; set allow_outside_root: true to read it"
    return f"a link to {real}, outside the dataset root; set allow_outside_root: true to read it"


def _int_cell(path: Path, line: int, column: str, text: str, minimum: int) -> int:
    try:
        value = strict_number(text, int)
    except ValueError:
        raise CaptureError(path, f"column {column!r}: {text!r} is not an integer",
                           line=line) from None
    if value < minimum:
        raise CaptureError(path, f"column {column!r}: {value} is below {minimum}", line=line)
    return value


@dataclass
class _Header:
    """The header of a manifest: column name -> index, and the per-person file columns."""

    names: list[str]
    line: int
    col: dict[str, int]
    #: person -> index of its ``file_<person>`` column
    per_person: dict[str, int]
    #: the metadata columns (neither plain nor per-person), in header order
    extra: tuple[str, ...] = ()


def load(
    path: str | Path,
    *,
    base: str | Path | None = None,
    labelled: bool = True,
    persons: Iterable[str] | None = None,
    check_files: bool = True,
    strict: bool = True,
    allow_outside_root: bool = False,
) -> Manifest:
    """Read and validate a manifest CSV.

    ``base`` is the folder relative file paths start from (default: the manifest's folder).
    ``persons``, if given, lists the allowed person names of ``file_<P>`` columns. With
    ``check_files`` every named file must exist. Raises :class:`CaptureError`
    (``<manifest>:<line>: ...``) on the first problem; with ``strict=False`` a problem of a
    row whose group is known is kept for that group instead (:meth:`Manifest.check`), so that
    the other groups can still be read (problems of the header stay errors). A file outside
    the base folder is a row's problem unless ``allow_outside_root``.
    """
    path = Path(path)
    base_dir = Path(base).expanduser() if base is not None else path.parent
    allowed = None if persons is None else [str(p) for p in persons]
    data = read_source(path, "manifest")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CaptureError(path, f"manifest is not UTF-8 text (byte {exc.start})") from exc
    reader = csv.reader(text.splitlines())
    header = _read_header(path, reader, allowed, labelled)
    manifest = Manifest(path=path, labelled=labelled)
    reader_state = _RowState(allow_outside_root=allow_outside_root)
    for row in reader:
        line = reader.line_num
        if not any(c.strip() for c in row):
            continue
        group_cell = row[header.col["group"]].strip() if header.col["group"] < len(row) else ""
        try:
            manifest.rows.append(_read_row(path, row, line, header, reader_state, base_dir,
                                           labelled, check_files))
        except CaptureError as exc:
            if strict or not NAME_PATTERN.match(group_cell):
                raise
            manifest.errors.setdefault(group_cell, exc)
    if not manifest.rows and not manifest.errors:
        raise CaptureError(path, "manifest lists no sequences (only a header)")
    # a group's fold, once given, holds for all of its rows
    folds = manifest.fold_map()
    manifest.rows = [r if r.fold is not None or r.group not in folds
                     else replace(r, fold=folds[r.group]) for r in manifest.rows]
    return manifest


def _read_header(path: Path, reader: Any, allowed: list[str] | None,
                 labelled: bool) -> _Header:
    """The first non-blank line of ``reader``, checked: known, distinct, sufficient columns."""
    for row in reader:
        if any(c.strip() for c in row):
            names, line = [c.strip() for c in row], reader.line_num
            break
    else:
        raise CaptureError(path, "manifest is empty (no header line)")
    seen: set[str] = set()
    extra: list[str] = []
    person_cols: dict[str, dict[str, int]] = {p: {} for p in PERSON_PREFIXES}
    for k, name in enumerate(names):
        if not name:
            raise CaptureError(path, f"column {k + 1} has no name", line=line)
        if name in seen:
            raise CaptureError(path, f"column {name!r} appears twice", line=line)
        seen.add(name)
        m = PERSON_COLUMN.match(name)
        if m:
            prefix, person = m.groups()
            if allowed is not None and person not in allowed:
                raise CaptureError(
                    path, f"column {name!r} names unknown person {person!r} (the dataset's "
                    f"persons are {', '.join(allowed)})", line=line)
            person_cols[prefix][person] = k
        elif name not in PLAIN_COLUMNS:
            _check_metadata_name(path, line, name)
            extra.append(name)
    _check_columns(path, line, seen, person_cols, labelled)
    return _Header(names=names, line=line, col={name: k for k, name in enumerate(names)},
                   per_person=person_cols["file"], extra=tuple(extra))


def _check_metadata_name(path: Path, line: int, name: str) -> None:
    """A metadata column's name must not look like a typo of a known column."""
    stem = name.split("_", 1)[0] if "_" in name else name
    near = (difflib.get_close_matches(name, PLAIN_COLUMNS, n=1, cutoff=0.8)
            or difflib.get_close_matches(stem, PERSON_PREFIXES, n=1, cutoff=0.8))
    if near:
        raise CaptureError(
            path, f"unknown column {name!r} (did you mean {near[0]!r}? known: "
            f"{', '.join(PLAIN_COLUMNS)}, file_<person>, offset_<person>, participant_<person>; "
            "other names are kept as per-sequence metadata)", line=line)


def _check_columns(path: Path, line: int, seen: set[str],
                   person_cols: dict[str, dict[str, int]], labelled: bool) -> None:
    """The required columns are there, and the file columns are one per sequence or person."""
    required = ["sequence", "group"] + (["label"] if labelled else [])
    missing = [c for c in required if c not in seen]
    if missing:
        raise CaptureError(path, f"missing column{'s' * (len(missing) > 1)} "
                           f"{', '.join(map(repr, missing))}", line=line)
    per_person = person_cols["file"]
    if "file" in seen and per_person:
        raise CaptureError(path, "both 'file' and per-person 'file_<person>' columns: give one "
                           "file per sequence or one per person", line=line)
    if "file" not in seen and not per_person:
        raise CaptureError(path, "missing column 'file' (or one 'file_<person>' per person)",
                           line=line)
    for prefix in ("offset", "participant"):
        for person in person_cols[prefix]:
            if person not in per_person:
                raise CaptureError(path, f"column '{prefix}_{person}' without 'file_{person}'",
                                   line=line)


@dataclass
class _RowState:
    """What the rows read so far fix: the line of each (group, sequence), each group's fold."""

    keys: dict[tuple[str, str], int] = field(default_factory=dict)
    #: group -> (fold, line that gave it)
    group_fold: dict[str, tuple[int, int]] = field(default_factory=dict)
    #: the load's setting: files outside the base folder are read (else an error)
    allow_outside_root: bool = False


class _Cells:
    """One data row's trimmed cells, read by column name; errors name the row's line."""

    def __init__(self, path: Path, line: int, row: list[str], header: _Header) -> None:
        if len(row) != len(header.names):
            raise CaptureError(path, f"{len(row)} cells, the header has {len(header.names)}",
                               line=line)
        self.path, self.line, self.col = path, line, header.col
        self.cells = [c.strip() for c in row]

    def __call__(self, name: str) -> str:
        return self.cells[self.col[name]] if name in self.col else ""

    def name(self, column: str) -> str:
        """A group or sequence name: non-empty, letters, digits, ``_ . -``."""
        value = self(column)
        if not value:
            raise CaptureError(self.path, f"column {column!r} is empty", line=self.line)
        if not NAME_PATTERN.match(value):
            raise CaptureError(self.path, f"column {column!r}: {value!r} may hold only letters, "
                               "digits, '_', '.' and '-'", line=self.line)
        return value

    def integer(self, column: str, minimum: int) -> int | None:
        """An integer cell >= ``minimum``, or ``None`` when empty."""
        text = self(column)
        return _int_cell(self.path, self.line, column, text, minimum) if text else None

    def file(self, column: str, base_dir: Path, check_files: bool,
             allow_outside: bool = False) -> Path:
        """A file path (relative to ``base_dir`` and inside it unless ``allow_outside``),
        existing when ``check_files``."""
        value = self(column)
        if not value:
            raise CaptureError(self.path, f"column {column!r} is empty", line=self.line)
        p = Path(value).expanduser()
        p = p if p.is_absolute() else base_dir / p
        why = None if allow_outside else outside_root(p, base_dir)
        if why is not None:
            raise CaptureError(self.path, f"column {column!r}: file {value!r} is {why}",
                               line=self.line)
        if check_files:
            try:
                check_regular(p)
            except (FileNotFoundError, NotADirectoryError):
                raise CaptureError(self.path, f"file {value!r} ({p}) does not exist",
                                   line=self.line) from None
            except OSError as exc:  # a FIFO, a device, a folder
                raise CaptureError(self.path, f"file {value!r} ({p}): {exc.strerror or exc}",
                                   line=self.line) from None
        return p


def _read_row(path: Path, row: list[str], line: int, header: _Header, state: _RowState,
              base_dir: Path, labelled: bool, check_files: bool) -> SequenceRow:
    """One data row of the manifest, checked against the header and the rows before it."""
    cell = _Cells(path, line, row, header)
    sequence, group = cell.name("sequence"), cell.name("group")
    label = cell("label") if labelled else ""
    if labelled and not label:
        raise CaptureError(path, "column 'label' is empty (the dataset is labelled; set "
                           "labelled: false for captures without labels)", line=line)
    key = (group, sequence)
    if key in state.keys:
        raise CaptureError(path, f"sequence {sequence!r} of group {group!r} already listed "
                           f"on line {state.keys[key]}", line=line)
    state.keys[key] = line
    fold = cell.integer("fold", 1)
    if fold is not None:
        if group in state.group_fold and state.group_fold[group][0] != fold:
            first_fold, first_line = state.group_fold[group]
            raise CaptureError(path, f"group {group!r} has fold {fold} here and fold "
                               f"{first_fold} on line {first_line}", line=line)
        state.group_fold.setdefault(group, (fold, line))
    start, stop = cell.integer("start", 0), cell.integer("stop", 1)
    if start is not None and stop is not None and stop <= start:
        raise CaptureError(path, f"segment {start}..{stop} is empty (stop must exceed "
                           "start)", line=line)
    fps = _row_fps(cell)
    return SequenceRow(source=path, name=sequence, group=group, label=label,
                       files=_row_files(cell, header, base_dir, check_files,
                                        state.allow_outside_root), line=line,
                       fold=fold, start=start, stop=stop, fps=fps,
                       metadata=tuple((c, cell(c)) for c in header.extra))


def _row_fps(cell: _Cells) -> float | None:
    """The ``fps`` cell: a positive number of frames per second, or ``None`` when empty."""
    if not cell("fps"):
        return None
    try:
        fps = strict_number(cell("fps"))
    except ValueError:
        fps = math.nan
    if not (math.isfinite(fps) and fps > 0):
        raise CaptureError(cell.path, f"column 'fps': {cell('fps')!r} is not a positive "
                           "number", line=cell.line)
    return fps


def _row_files(cell: _Cells, header: _Header, base_dir: Path,
               check_files: bool, allow_outside: bool) -> tuple[PersonFile, ...]:
    """The row's ``file``, or one ``file_<P>`` (with offset and participant) per person."""
    if "file" in header.col:
        return (PersonFile(path=cell.file("file", base_dir, check_files, allow_outside)),)
    entries = []
    for person in header.per_person:
        offset = cell.integer(f"offset_{person}", 0)
        entries.append(PersonFile(path=cell.file(f"file_{person}", base_dir, check_files,
                                                 allow_outside),
                                  person=person, offset=0 if offset is None else offset,
                                  participant=cell(f"participant_{person}")))
    return tuple(entries)


def resolve_fold_map(
    groups: Iterable[str],
    manifest_folds: dict[str, int] | None = None,
    config_folds: dict[str, int] | None = None,
) -> dict[str, int]:
    """Group -> fold: from the manifest, else from the config's ``folds:``, else one fold per
    group (leave-one-group-out, folds numbered 1.. in sorted group order).

    When the manifest or the config gives any fold, groups without one get none (they are
    ingested but left out of cross-validation, as SBU sets without a fold).
    """
    groups = sorted(set(groups))
    manifest_folds = dict(manifest_folds or {})
    config_folds = dict(config_folds or {})
    if not manifest_folds and not config_folds:
        return {g: k for k, g in enumerate(groups, start=1)}
    return {**config_folds, **manifest_folds}
