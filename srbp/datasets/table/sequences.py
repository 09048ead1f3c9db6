"""Reading a table dataset's sequences: per-person files aligned, segments cut."""

from __future__ import annotations

import hashlib
import logging
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from srbp.datasets import manifest as manifest_mod
from srbp.datasets.skeleton import SkeletonSettings
from srbp.datasets.table.discovery import SequenceSource, discover
from srbp.datasets.table.layouts import FileFrames, read_file
from srbp.datasets.table.settings import TableSettings
from srbp.errors import CaptureError, ConfigError
from srbp.frames import Capture, default_person_ids

log = logging.getLogger(__name__)


def read_sequence(src: SequenceSource, cfg: TableSettings, topo_joints: Sequence[str],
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
        sequence_id=src.sequence_id, dataset=cfg.dataset, group=src.group, label=src.label,
        positions=pos, source_frames=numbers.astype(np.int32), fps=float(fps),
        source="; ".join(str(p.path) for p in parts), participants=participants,
        checksum=checksum, repairs=repairs,
        metadata=dict(src.row.metadata) if src.row is not None else {},
    )


def read_group(cfg: TableSettings, group: str, topo_joints: Sequence[str],
               required: Sequence[str] | None = None) -> list[Capture]:
    """Every sequence of one group, sorted by sequence id; persons must agree in number.

    Positions are in the order of ``topo_joints``; a joint not in ``required`` (default: all)
    may be absent from the files (its positions are then NaN: a topology map does not read it).
    """
    sources = sorted(discover(cfg, group), key=lambda s: s.sequence_id)
    if not sources:
        raise ConfigError(f"datasets.{cfg.dataset}: no sequence of group {group!r}")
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


def read_capture(cfg: TableSettings, skeleton: SkeletonSettings, files: Sequence[Path],
                 name: str) -> Capture:
    """A capture outside the dataset's files (see
    :meth:`~srbp.datasets.table.kind.TableKind.read_capture`), on the dataset's skeleton."""
    files = [Path(f) for f in files]
    if len(files) == 1:
        people: tuple[manifest_mod.PersonFile, ...] = (manifest_mod.PersonFile(path=files[0]),)
    else:
        names = list(cfg.persons) if cfg.persons else list(default_person_ids(len(files)))
        if len(names) != len(files):
            raise ConfigError(f"capture {name!r}: {len(files)} person files, the dataset "
                              f"{cfg.dataset!r} has {len(names)} persons ({', '.join(names)})")
        people = tuple(manifest_mod.PersonFile(path=f, person=p)
                       for f, p in zip(files, names, strict=True))
    src = SequenceSource(sequence_id=f"query/{name}", group="query", label="", files=people)
    cap = read_sequence(src, cfg, skeleton.topology.joints,
                        required=skeleton.required_joints)
    for r in cap.repairs:
        log.warning("%s: repaired: %s", cap.source, r)
    cap = skeleton.apply(cap, where=cap.source)
    return replace(cap, dataset="query", repairs=list(cap.repairs))

