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
    (:meth:`ManifestRow.segment`).
``fps``
    optional frame rate of the row's files (frames per second, > 0), overriding the one the
    file states or the dataset's.

Errors are :class:`srbp.errors.CaptureError` with the message ``<manifest>:<line>: <what is
wrong>``.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from srbp.errors import CaptureError

#: Allowed characters of group and sequence names (they become file names and Snakemake
#: wildcard values).
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_.-]+$")

#: Columns without a person suffix.
PLAIN_COLUMNS = ("sequence", "group", "label", "fold", "file", "start", "stop", "fps")
#: Columns with a person suffix: ``<prefix>_<person>``.
PERSON_PREFIXES = ("file", "offset", "participant")
_PERSON_COLUMN = re.compile(r"^(file|offset|participant)_(.+)$")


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
class ManifestRow:
    """One sequence (or segment) of the manifest."""

    manifest: Path
    line: int
    sequence: str
    group: str
    label: str
    files: tuple[PersonFile, ...]
    fold: int | None = None
    start: int | None = None
    stop: int | None = None
    fps: float | None = None

    @property
    def where(self) -> str:
        """``<manifest>:<line>``, for messages."""
        return f"{self.manifest}:{self.line}"

    def sequence_id(self, dataset: str) -> str:
        """``<dataset>/<group>/<sequence>``."""
        return f"{dataset}/{self.group}/{self.sequence}"

    @property
    def persons(self) -> tuple[str, ...]:
        """Source person names of per-person files, in column order (empty for one file)."""
        return tuple(f.person for f in self.files if f.person is not None)

    @property
    def participants(self) -> tuple[str, ...]:
        return tuple(f.participant for f in self.files if f.person is not None)

    def error(self, message: str) -> CaptureError:
        """A :class:`CaptureError` naming this row's manifest line."""
        return CaptureError(self.manifest, message, line=self.line)

    def segment(self, n_frames: int) -> slice:
        """The row's frames in a recording of ``n_frames`` frames (after offsets).

        Raises :class:`CaptureError` naming the manifest line when the segment does not lie
        inside the recording or is empty.
        """
        start = 0 if self.start is None else self.start
        stop = n_frames if self.stop is None else self.stop
        if stop > n_frames or start >= n_frames:
            raise self.error(
                f"segment {start}..{stop} of sequence {self.sequence!r} is outside its "
                f"recording ({n_frames} frames: 0..{n_frames})"
            )
        if stop <= start:
            raise self.error(f"segment {start}..{stop} of sequence {self.sequence!r} is empty")
        return slice(start, stop)


@dataclass
class Manifest:
    """A parsed, validated manifest."""

    path: Path
    rows: list[ManifestRow] = field(default_factory=list)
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

    def rows_of(self, group: str) -> list[ManifestRow]:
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


def _int_cell(path: Path, line: int, column: str, text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise CaptureError(path, f"column {column!r}: {text!r} is not an integer",
                           line=line) from None
    if value < minimum:
        raise CaptureError(path, f"column {column!r}: {value} is below {minimum}", line=line)
    return value


def load(
    path: str | Path,
    *,
    base: str | Path | None = None,
    labelled: bool = True,
    persons: Iterable[str] | None = None,
    check_files: bool = True,
    strict: bool = True,
) -> Manifest:
    """Read and validate a manifest CSV.

    ``base`` is the folder relative file paths start from (default: the manifest's folder).
    ``persons``, if given, lists the allowed person names of ``file_<P>`` columns. With
    ``check_files`` every named file must exist. Raises :class:`CaptureError`
    (``<manifest>:<line>: ...``) on the first problem; with ``strict=False`` a problem of a
    row whose group is known is kept for that group instead (:meth:`Manifest.check`), so that
    the other groups can still be read (problems of the header stay errors).
    """
    path = Path(path)
    base_dir = Path(base).expanduser() if base is not None else path.parent
    allowed = None if persons is None else [str(p) for p in persons]
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise CaptureError(path, f"cannot read manifest: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise CaptureError(path, f"manifest is not UTF-8 text (byte {exc.start})") from exc
    reader = csv.reader(text.splitlines())
    header: list[str] | None = None
    header_line = 0
    for row in reader:
        if any(c.strip() for c in row):
            header = [c.strip() for c in row]
            header_line = reader.line_num
            break
    if header is None:
        raise CaptureError(path, "manifest is empty (no header line)")

    # ---- header
    seen: set[str] = set()
    person_cols: dict[str, dict[str, int]] = {p: {} for p in PERSON_PREFIXES}
    for k, name in enumerate(header):
        if not name:
            raise CaptureError(path, f"column {k + 1} has no name", line=header_line)
        if name in seen:
            raise CaptureError(path, f"column {name!r} appears twice", line=header_line)
        seen.add(name)
        m = _PERSON_COLUMN.match(name)
        if m:
            prefix, person = m.groups()
            if allowed is not None and person not in allowed:
                raise CaptureError(
                    path, f"column {name!r} names unknown person {person!r} (the dataset's "
                    f"persons are {', '.join(allowed)})", line=header_line)
            person_cols[prefix][person] = k
        elif name not in PLAIN_COLUMNS:
            raise CaptureError(
                path, f"unknown column {name!r} (known: {', '.join(PLAIN_COLUMNS)}, "
                "file_<person>, offset_<person>, participant_<person>)", line=header_line)
    required = ["sequence", "group"] + (["label"] if labelled else [])
    missing = [c for c in required if c not in seen]
    if missing:
        raise CaptureError(path, f"missing column{'s' * (len(missing) > 1)} "
                           f"{', '.join(map(repr, missing))}", line=header_line)
    per_person = person_cols["file"]
    if "file" in seen and per_person:
        raise CaptureError(path, "both 'file' and per-person 'file_<person>' columns: give one "
                           "file per sequence or one per person", line=header_line)
    if "file" not in seen and not per_person:
        raise CaptureError(path, "missing column 'file' (or one 'file_<person>' per person)",
                           line=header_line)
    for prefix in ("offset", "participant"):
        for person in person_cols[prefix]:
            if person not in per_person:
                raise CaptureError(path, f"column '{prefix}_{person}' without 'file_{person}'",
                                   line=header_line)
    col = {name: k for k, name in enumerate(header)}

    # ---- rows
    manifest = Manifest(path=path, labelled=labelled)
    keys: dict[tuple[str, str], int] = {}
    group_fold: dict[str, tuple[int, int]] = {}
    for row in reader:
        line = reader.line_num
        if not any(c.strip() for c in row):
            continue
        group_cell = row[col["group"]].strip() if col["group"] < len(row) else ""
        try:
            if len(row) != len(header):
                raise CaptureError(path, f"{len(row)} cells, the header has {len(header)}",
                                   line=line)
            cells = [c.strip() for c in row]

            def cell(name: str, cells: list[str] = cells) -> str:
                return cells[col[name]] if name in col else ""

            def name_cell(name: str, line: int = line) -> str:
                value = cell(name)
                if not value:
                    raise CaptureError(path, f"column {name!r} is empty", line=line)
                if not NAME_PATTERN.match(value):
                    raise CaptureError(path, f"column {name!r}: {value!r} may hold only letters, "
                                       "digits, '_', '.' and '-'", line=line)
                return value

            sequence, group = name_cell("sequence"), name_cell("group")
            label = cell("label") if labelled else ""
            if labelled and not label:
                raise CaptureError(path, "column 'label' is empty (the dataset is labelled; set "
                                   "labelled: false for captures without labels)", line=line)
            key = (group, sequence)
            if key in keys:
                raise CaptureError(path, f"sequence {sequence!r} of group {group!r} already listed "
                                   f"on line {keys[key]}", line=line)
            keys[key] = line
            fold = start = stop = None
            fps = None
            if cell("fold"):
                fold = _int_cell(path, line, "fold", cell("fold"), 1)
                if group in group_fold and group_fold[group][0] != fold:
                    first_fold, first_line = group_fold[group]
                    raise CaptureError(path, f"group {group!r} has fold {fold} here and fold "
                                       f"{first_fold} on line {first_line}", line=line)
                group_fold.setdefault(group, (fold, line))
            if cell("start"):
                start = _int_cell(path, line, "start", cell("start"), 0)
            if cell("stop"):
                stop = _int_cell(path, line, "stop", cell("stop"), 1)
            if start is not None and stop is not None and stop <= start:
                raise CaptureError(path, f"segment {start}..{stop} is empty (stop must exceed "
                                   "start)", line=line)
            if cell("fps"):
                try:
                    fps = float(cell("fps"))
                except ValueError:
                    fps = math.nan
                if not (math.isfinite(fps) and fps > 0):
                    raise CaptureError(path, f"column 'fps': {cell('fps')!r} is not a positive "
                                       "number", line=line)

            def resolve(name: str, line: int = line) -> Path:
                value = cell(name)
                if not value:
                    raise CaptureError(path, f"column {name!r} is empty", line=line)
                p = Path(value).expanduser()
                p = p if p.is_absolute() else base_dir / p
                if check_files and not p.is_file():
                    raise CaptureError(path, f"file {value!r} ({p}) does not exist", line=line)
                return p

            if "file" in col:
                files: tuple[PersonFile, ...] = (PersonFile(path=resolve("file")),)
            else:
                entries = []
                for person in per_person:
                    offset = 0
                    oname = f"offset_{person}"
                    if cell(oname):
                        offset = _int_cell(path, line, oname, cell(oname), 0)
                    entries.append(PersonFile(path=resolve(f"file_{person}"), person=person,
                                              offset=offset,
                                              participant=cell(f"participant_{person}")))
                files = tuple(entries)
            manifest.rows.append(ManifestRow(
                manifest=path, line=line, sequence=sequence, group=group, label=label,
                files=files, fold=fold, start=start, stop=stop, fps=fps,
            ))
        except CaptureError as exc:
            if strict or not NAME_PATTERN.match(group_cell):
                raise
            manifest.errors.setdefault(group_cell, exc)
    if not manifest.rows and not manifest.errors:
        raise CaptureError(path, "manifest lists no sequences (only a header)")
    # a group's fold, once given, holds for all of its rows
    folds = manifest.fold_map()
    manifest.rows = [
        r if r.fold is not None or r.group not in folds
        else ManifestRow(**{**r.__dict__, "fold": folds[r.group]})
        for r in manifest.rows
    ]
    return manifest


def resolve_folds(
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
