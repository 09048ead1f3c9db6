"""Which files form which sequence of a table dataset: the path pattern or the manifest.

A *table dataset* is a folder of files found by a path pattern with named fields
(``{group}``, ``{label}``, ``{sequence}``, ``{person}``), or listed by a manifest
(:mod:`srbp.datasets.manifest`). Each file holds one sequence (every person) or one person of
a sequence.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from srbp.datasets import manifest as manifest_mod
from srbp.datasets.table.readers import short_list
from srbp.datasets.table.settings import FIELD, TableSettings
from srbp.errors import CaptureError, ConfigError


@dataclass(frozen=True)
class SequenceSource:
    """One sequence of a table dataset: where its files are and what it is."""

    sequence_id: str
    group: str
    label: str
    files: tuple[manifest_mod.PersonFile, ...]
    row: manifest_mod.SequenceRow | None = None


def _pattern_regex(pattern: str, persons: Sequence[str] | None = None
                   ) -> tuple[re.Pattern[str], str, list[str]]:
    """A path pattern -> (regex over relative POSIX paths, glob, field names in order).

    A field matches the shortest text it can (``{sequence}_{person}`` splits ``a_b_A`` as
    ``a`` / ``b_A``), except ``{person}`` when ``persons`` are given: it then matches one of
    those names only (``a_b`` / ``A``).
    """
    regex, glob, names, pos = "", "", [], 0
    for m in FIELD.finditer(pattern):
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


def load_manifest(cfg: TableSettings) -> manifest_mod.Manifest:
    """The dataset's manifest, a row's problem kept for its group (not raised here)."""
    assert cfg.manifest is not None
    return manifest_mod.load(cfg.manifest, base=cfg.root, labelled=cfg.labelled,
                             persons=cfg.persons, strict=False,
                             allow_outside_root=cfg.allow_outside_root)


def _pattern_files(cfg: TableSettings, group: str | None,
                   refused: dict[str, str] | None = None) -> list[tuple[Path, dict[str, str]]]:
    """Files matching the path pattern (of one group, or all), with their fields; a group
    name that is refused raises, or (``refused`` given) is left out and added to it with
    its one-line error."""
    root = cfg.root
    if root is None or not root.is_dir():
        raise ConfigError(f"datasets.{cfg.dataset}.root: folder {str(root)!r} does not exist")
    pattern = cfg.files or ""
    if group is not None:  # only the group's files: its name in the pattern
        if not manifest_mod.NAME_PATTERN.match(group):
            raise ConfigError(f"datasets.{cfg.dataset}: {group!r} is not a group name")
        pattern = pattern.replace("{group}", group)
    regex, glob, _ = _pattern_regex(pattern)
    # a listed person's name first (``high_five_A`` is high_five / A), else any split (so
    # that a file of an unlisted person is an error, not skipped)
    named = _pattern_regex(pattern, cfg.persons)[0] if cfg.persons else regex
    out = []
    for path in sorted(root.glob(glob)):
        rel = path.relative_to(root).as_posix()
        m = named.match(rel) or regex.match(rel)
        if m and path.exists() and not path.is_dir():  # a FIFO too: refused when read
            fields = m.groupdict()
            if group is not None:
                fields["group"] = group
            elif not manifest_mod.NAME_PATTERN.match(fields["group"]):
                exc = CaptureError(path, f"group {fields['group']!r} (from the path pattern) "
                                   "may hold only letters, digits, '_', '.' and '-'")
                if refused is None:
                    raise exc
                refused.setdefault(fields["group"], str(exc))
                continue
            out.append((path, fields))
    return out


def discover(cfg: TableSettings, group: str) -> list[SequenceSource]:
    """The sequences of one group, from the path pattern or the manifest.

    Problems of this group's files or manifest rows raise :class:`CaptureError`; those of
    other groups do not.
    """
    if cfg.manifest is not None:
        m = load_manifest(cfg)
        m.check(group)
        return [SequenceSource(sequence_id=r.sequence_id(cfg.dataset), group=r.group,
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
        out.append(SequenceSource(sequence_id=f"{cfg.dataset}/{'/'.join(key)}", group=group,
                                  label=label, files=files))
    return out


def _label(cfg: TableSettings, raw_label: str, where: str) -> str:
    if not cfg.labelled:
        return ""
    if cfg.labels:
        if raw_label not in cfg.labels:
            raise CaptureError(where, f"label {raw_label!r} is not in the dataset's labels "
                               f"({short_list(list(cfg.labels))})")
        return cfg.labels[raw_label]
    return raw_label


def group_labels(cfg: TableSettings) -> dict[str, frozenset[str]] | None:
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
            for path, fields in _pattern_files(cfg, None, {}):
                out.setdefault(fields["group"], set()).add(
                    _label(cfg, fields.get("label", ""), str(path)))
    except CaptureError:
        return None  # the group's ingest says what is wrong
    return {g: frozenset(v) for g, v in out.items()}


def groups(cfg: TableSettings) -> list[str]:
    """Capture groups, sorted (from the manifest, or the ``{group}`` field of the files)."""
    if cfg.manifest is not None:
        return load_manifest(cfg).groups()
    return sorted({fields["group"] for _, fields in _pattern_files(cfg, None, {})})


def refused_groups(cfg: TableSettings) -> dict[str, str]:
    """Group names of the path pattern that are refused (left out of :func:`groups`) ->
    their one-line error (none from a manifest: its rows' problems are their group's)."""
    refused: dict[str, str] = {}
    if cfg.manifest is None:
        _pattern_files(cfg, None, refused)
    return refused


def group_files(cfg: TableSettings, group: str) -> list[Path]:
    """Source files of one group (its ingest job's inputs; those that exist). Never raises
    for a problem of the group's content: that is its ingest job's error."""
    if cfg.manifest is not None:
        return [p for p in load_manifest(cfg).files_of(group) if p.is_file()]
    return sorted(path for path, _ in _pattern_files(cfg, group))


def fold_map(cfg: TableSettings, config_folds: Mapping[str, int]) -> dict[str, int]:
    """Group -> fold: manifest, else ``folds:``, else leave-one-group-out."""
    names = groups(cfg)
    manifest_folds = {}
    if cfg.manifest is not None:
        manifest_folds = load_manifest(cfg).fold_map()
        clash = sorted(g for g in manifest_folds if g in config_folds
                       and config_folds[g] != manifest_folds[g])
        if clash:
            g = clash[0]
            raise ConfigError(f"datasets.{cfg.dataset}.folds: group {g!r} has fold "
                              f"{config_folds[g]} here but {manifest_folds[g]} in the manifest "
                              f"{cfg.manifest}")
    return manifest_mod.resolve_fold_map(names, manifest_folds, dict(config_folds))

