"""Dataset kind ``bvh``: motion-capture takes in Biovision Hierarchy files (one per person, or
one file with a ``ROOT`` per person), read with :mod:`srbp.io.bvh`.

A ``datasets.<name>`` entry of kind ``bvh`` says where the files are, what skeleton they use,
their units and quirks, and which files form which sequence (inline or in a manifest)::

    cmu:
      kind: bvh
      root: ../shared/data/cmu_pairs     # file names below are relative to it
      topology: [cmu31_mb, cmu31_amc]    # each file gets the first whose joints it has
      map_to: kinect15                   # express every person on this topology
      units: cmu                         # m, cm, mm, inch, cmu (1/0.45 inch) or metres/unit
      drop_frames: [0]                   # file frames left out (an inserted T-pose)
      fps_out: 15                        # resample every sequence to this rate
      files:                             # per-file quirks, overriding the settings above
        18_01.bvh: {fps: 120, drop_frames: []}   # states 30 fps; holds no T-pose
      sequences:                         # or  manifest: cmu.csv  (same columns)
        - {sequence: handshake, group: s18s19, label: handshake,
           file_A: 18_01.bvh, file_B: 19_01.bvh}

Per sequence (an entry of ``sequences`` or a row of the manifest,
:mod:`srbp.datasets.manifest`): ``sequence`` and ``group`` (required), ``label`` (required
unless ``labelled: false``), ``fold``, either ``file`` (one file, one person per ``ROOT``, in
file order) or ``file_<P>`` per person ``P`` (one file per person, one ``ROOT`` each),
``offset_<P>`` (frame ``k`` of the sequence is frame ``k + offset`` of person ``P``'s file,
counted after ``drop_frames``), ``participant_<P>``, ``start`` / ``stop`` (a segment, frames
after offsets, ``stop`` excluded) and ``fps``.

Reading one file: parse, drop the configured frames, forward kinematics, scale to metres,
match its joints (names compared after any ``namespace:`` prefix) to the topology (without
``topology``: recognised, :func:`~srbp.datasets.skeleton.recognise_topology`), map them to
``map_to``. Then the people of a sequence are aligned by frame index (with their offsets):
the sequence holds the frames every person has (a person with fewer frames than their offset
needs is an error; frames beyond the shortest person are cut and the cut is recorded as a
repair). Then the segment, then ``fps_out``. Frame rate: per file ``files.<f>.fps``, else the
row's ``fps``, else the dataset's ``fps``, else the file's ``Frame Time``, which must then lie
in :data:`FRAME_TIME_RANGE` (1e-5..10 s); every person of a sequence must have the same (a
stated frame time is read to 1e-4: ``.0083333`` is 120 fps). Positions must fit float32 metres:
a value whose positions overflow is an error naming its line (and frame). A sequence's file
must lie inside ``root`` (or the manifest's folder), symlinks resolved, unless
``allow_outside_root: true``.

Every problem with a file is a one-line :class:`~srbp.errors.CaptureError` naming the file
and line (or frame); a setting that cannot work is a :class:`~srbp.errors.ConfigError` naming
``datasets.<name>.<key>``.
"""

from __future__ import annotations

import hashlib
import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from srbp.datasets import manifest as manifest_mod
from srbp.datasets.kind import COMMON_SETTINGS, DatasetEntry, DatasetKind
from srbp.datasets.manifest import NAME_PATTERN, PersonFile, SequenceRow
from srbp.datasets.skeleton import SkeletonSettings, recognise_topology, recognised_output
from srbp.errors import CaptureError, ConfigError, TopologyError
from srbp.frames import Capture, default_person_ids
from srbp.io import bvh as bvh_io
from srbp.resample import resample_capture
from srbp.topology import Topology

log = logging.getLogger(__name__)

#: Length units of a BVH file: name -> metres per file unit.
UNITS: dict[str, float] = {
    "m": 1.0,
    "cm": 0.01,
    "mm": 0.001,
    "inch": 0.0254,
    "cmu": 0.0254 / 0.45,  # CMU skeleton unit: 1/0.45 inch = 5.644 cm
}

#: Settings of a ``bvh`` dataset entry (JSON schema ``properties``).
SETTINGS: dict[str, Any] = {
    "root": {"type": ["string", "null"],
             "description": "folder of the BVH files (and of a relative manifest)"},
    "topology": {
        "anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"},
                                       "minItems": 1}],
        "description": "skeleton of the files: a topology name or YAML file, or a list of "
                       "them (each file gets the first whose joints it has); unset (with "
                       "map_to): recognised per file among the built-in topologies"},
    "map_to": {"type": ["string", "null"],
               "description": "target topology (or map file) every person is expressed on"},
    "units": {"type": ["string", "number"],
              "description": "file units: m, cm, mm, inch, cmu, or metres per unit"},
    "fps": {"type": ["number", "null"], "exclusiveMinimum": 0,
            "description": "frame rate overriding the files' Frame Time (frames per second)"},
    "fps_out": {"type": ["number", "null"], "exclusiveMinimum": 0,
                "description": "resample every sequence to this frame rate"},
    "max_gap_s": {"type": ["number", "null"], "minimum": 0,
                  "description": "with fps_out: interpolate only between samples at most "
                                 "this many seconds apart (a longer gap gives NaN frames)"},
    "drop_frames": {"type": "array", "items": {"type": "integer", "minimum": 0},
                    "description": "file frame indices left out of every file (a T-pose)"},
    "files": {"type": "object", "description": "per-file settings: fps, drop_frames",
              "additionalProperties": {
                  "type": "object", "additionalProperties": False,
                  "properties": {"fps": {"type": "number", "exclusiveMinimum": 0},
                                 "drop_frames": {"type": "array",
                                                 "items": {"type": "integer", "minimum": 0}}}}},
    "sequences": {"type": "array", "items": {"type": "object"},
                  "description": "the sequences (manifest columns as keys)"},
    "manifest": {"type": ["string", "null"],
                 "description": "CSV manifest of the sequences (instead of sequences)"},
    "allow_outside_root": {
        "type": "boolean", "default": False,
        "description": "true = a sequence's file may lie outside root (or the manifest's "
                       "folder), symlinks resolved; false = such a file is an error"},
}


# --------------------------------------------------------------------------- sequences
def _take_from_entry(entry: Mapping[str, Any], k: int, base: Path, where: str,
                     labelled: bool) -> SequenceRow:
    """One ``sequences`` entry (the manifest's columns as keys), checked."""
    at = f"{where}[{k}]"
    if not isinstance(entry, Mapping):
        raise ConfigError(f"{at}: a sequence must be a mapping of manifest columns")
    persons: dict[str, dict[str, Any]] = {}
    for key, value in entry.items():
        m = manifest_mod.PERSON_COLUMN.match(str(key))
        if m:
            persons.setdefault(m.group(2), {})[m.group(1)] = value
        elif key not in manifest_mod.PLAIN_COLUMNS:
            raise ConfigError(f"{at}: unknown key {key!r} (sequence, group, label, fold, file "
                              "or file_<P>, offset_<P>, participant_<P>, start, stop, fps)")
    for key in ("sequence", "group"):
        value = str(entry.get(key) or "")
        if not NAME_PATTERN.match(value):
            raise ConfigError(f"{at}: {key} {value!r} must be letters, digits, '_', '.', '-'")
    label = str(entry.get("label") or "")
    if labelled and not label:
        raise ConfigError(f"{at}: no label (set labelled: false for an unlabelled dataset)")

    def integer(name: str, value: Any, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise ConfigError(f"{at}: {name} must be an integer >= {minimum}, not {value!r}")
        return value

    if "file" in entry and persons:
        raise ConfigError(f"{at}: give either 'file' (all people in one file) or file_<P>")
    if "file" in entry:
        files: tuple[PersonFile, ...] = (PersonFile(base / str(entry["file"])),)
    else:
        if not persons:
            raise ConfigError(f"{at}: no file: give 'file' or one file_<P> per person")
        srcs = []
        for p, cols in persons.items():
            if "file" not in cols:
                raise ConfigError(f"{at}: person {p!r} has offset/participant but no file_{p}")
            srcs.append(PersonFile(base / str(cols["file"]), p,
                                   integer(f"offset_{p}", cols.get("offset", 0), 0),
                                   str(cols.get("participant", ""))))
        files = tuple(srcs)
    fps = entry.get("fps")
    if fps is not None and not (isinstance(fps, int | float) and fps > 0):
        raise ConfigError(f"{at}: fps must be a number > 0, not {fps!r}")
    start, stop = entry.get("start"), entry.get("stop")
    return SequenceRow(
        source=at, line=None, name=str(entry["sequence"]), group=str(entry["group"]),
        files=files, label=label,
        fold=None if entry.get("fold") is None else integer("fold", entry["fold"], 1),
        start=None if start is None else integer("start", start, 0),
        stop=None if stop is None else integer("stop", stop, 1),
        fps=None if fps is None else float(fps),
    )


# --------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class BvhSettings:
    """The validated settings of one ``bvh`` dataset (see the module docstring)."""

    dataset: str
    root: Path | None
    topologies: tuple[str, ...]
    map_to: str | None
    metres_per_unit: float
    fps: float | None
    fps_out: float | None
    drop_frames: tuple[int, ...]
    files: Mapping[str, Mapping[str, Any]]
    sequences: tuple[Mapping[str, Any], ...] | None
    manifest: Path | None
    labelled: bool = True
    max_gap_s: float | None = None
    #: a sequence's file may lie outside ``root`` (or the manifest's folder)
    allow_outside_root: bool = False
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_options(cls, dataset: str, options: Mapping[str, Any],
                     captures_only: bool = False) -> BvhSettings:
        """Validated settings of a dataset entry; ``captures_only``: for reading captures
        outside the dataset's sequences (``srbp query``), which then need not be listed."""
        key = f"datasets.{dataset}"
        unknown = set(options) - set(SETTINGS) - set(COMMON_SETTINGS)
        if unknown:
            raise ConfigError(f"{key}: unknown setting(s) {', '.join(sorted(unknown))} for "
                              f"kind bvh (takes {', '.join(SETTINGS)})")
        root = options.get("root")
        topo = options.get("topology")
        if not topo and options.get("map_to") is None:
            raise ConfigError(f"{key}.topology: name the files' skeleton (e.g. cmu31_mb), or "
                              "set map_to (each file's is then recognised from its joints)")
        topologies = tuple(str(t) for t in ([topo] if isinstance(topo, str) else topo or ()))
        units = options.get("units")
        if units is None:
            raise ConfigError(f"{key}.units: say the files' length unit ({', '.join(UNITS)} or "
                              "metres per unit); BVH files do not state it")
        if isinstance(units, str):
            if units not in UNITS:
                raise ConfigError(f"{key}.units: unknown unit {units!r} ({', '.join(UNITS)} or "
                                  "a number of metres per unit)")
            scale = UNITS[units]
        elif isinstance(units, int | float) and not isinstance(units, bool) and units > 0:
            scale = float(units)
        else:
            raise ConfigError(f"{key}.units: {units!r} is neither a unit name nor a number > 0")
        for name in ("fps", "fps_out"):
            v = options.get(name)
            if v is not None and not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"{key}.{name}: must be a number > 0, not {v!r}")
        drops = cls._drops(options.get("drop_frames", []), f"{key}.drop_frames")
        files = dict(options.get("files") or {})
        for fname, fset in files.items():
            if not isinstance(fset, Mapping) or set(fset) - {"fps", "drop_frames"}:
                raise ConfigError(f"{key}.files.{fname}: takes fps and drop_frames only")
            if "drop_frames" in fset:
                cls._drops(fset["drop_frames"], f"{key}.files.{fname}.drop_frames")
            if "fps" in fset and not (isinstance(fset["fps"], int | float) and fset["fps"] > 0):
                raise ConfigError(f"{key}.files.{fname}.fps: must be a number > 0")
        gap = options.get("max_gap_s")
        if gap is not None and not (isinstance(gap, int | float) and not isinstance(gap, bool)
                                    and math.isfinite(gap) and gap >= 0):
            raise ConfigError(f"{key}.max_gap_s: must be a number of seconds >= 0, not {gap!r}")
        if gap is not None and options.get("fps_out") is None:
            raise ConfigError(f"{key}.max_gap_s: applies to resampling; set fps_out too")
        seqs, manifest = options.get("sequences"), options.get("manifest")
        if captures_only:  # the dataset's own sequences are not read
            seqs = manifest = None
        elif (seqs is None) == (manifest is None):
            raise ConfigError(f"{key}: give the sequences either inline (sequences:) or in a "
                              "manifest (manifest: file.csv), not both or neither")
        if seqs is not None and (not isinstance(seqs, list) or not seqs):
            raise ConfigError(f"{key}.sequences: must be a non-empty list")
        root_path = Path(str(root)).expanduser() if root else None
        man = None
        if manifest is not None:
            man = Path(str(manifest)).expanduser()
            if not man.is_absolute() and root_path is not None and not man.exists():
                man = root_path / man
        return cls(
            dataset=dataset, root=root_path, topologies=topologies,
            map_to=None if options.get("map_to") is None else str(options["map_to"]),
            metres_per_unit=scale, fps=options.get("fps"), fps_out=options.get("fps_out"),
            drop_frames=drops, files=files,
            sequences=None if seqs is None else tuple(seqs), manifest=man,
            labelled=bool(options.get("labelled", True)),
            max_gap_s=None if gap is None else float(gap),
            allow_outside_root=bool(options.get("allow_outside_root", False)),
        )

    @staticmethod
    def _drops(value: Any, key: str) -> tuple[int, ...]:
        if not isinstance(value, list) or not all(
                isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value):
            raise ConfigError(f"{key}: must be a list of frame indices (integers >= 0)")
        return tuple(sorted(set(value)))

    # ------------------------------------------------------------------ paths
    @property
    def base(self) -> Path:
        """Folder that relative file names start from: ``root``, else the manifest's folder."""
        if self.root is not None:
            return self.root
        if self.manifest is not None:
            return self.manifest.parent
        return Path(".")

    @property
    def files_inside(self) -> Path | None:
        """The folder every sequence's file must lie in (``root``, else the manifest's), or
        ``None``: anywhere (``allow_outside_root``, or inline sequences without a ``root``)."""
        if self.allow_outside_root or (self.root is None and self.manifest is None):
            return None
        return self.base

    def unavailable(self) -> str | None:
        """Why the dataset cannot be used (its folder or manifest is absent), else ``None``."""
        if self.root is not None and not self.root.is_dir():
            return f"folder {str(self.root)!r} does not exist"
        if self.manifest is not None and not self.manifest.is_file():
            return f"manifest {str(self.manifest)!r} does not exist"
        return None

    # ------------------------------------------------------------------ sequences
    @cached_property
    def takes(self) -> tuple[SequenceRow, ...]:
        """Every sequence (take), in configuration (or manifest) order; checked."""
        where = f"datasets.{self.dataset}.sequences"
        if self.sequences is not None:
            takes = [_take_from_entry(e, k, self.base, where, self.labelled)
                     for k, e in enumerate(self.sequences)]
        else:  # files outside the root: an error of their group (read_group), not of all
            takes = manifest_mod.load(self.manifest, base=self.base, labelled=self.labelled,
                                      check_files=True, allow_outside_root=True).rows
        seen: dict[tuple[str, str], str] = {}
        for t in takes:
            key = (t.group, t.name)
            if key in seen:
                raise ConfigError(f"{t.where}: sequence {t.name!r} of group {t.group!r} is "
                                  f"defined twice (also {seen[key]})")
            seen[key] = t.where
        return tuple(takes)

    def groups(self) -> list[str]:
        return sorted({t.group for t in self.takes})

    def takes_of(self, group: str) -> list[SequenceRow]:
        takes = [t for t in self.takes if t.group == group]
        if not takes:
            raise ConfigError(f"datasets.{self.dataset}: no group {group!r} (groups: "
                              f"{', '.join(self.groups())})")
        return takes

    def group_files(self, group: str) -> list[Path]:
        return sorted({f.path for t in self.takes_of(group) for f in t.files})

    def fold_map(self) -> dict[str, int]:
        """Group -> fold: from the sequences' ``fold``, else leave-one-group-out."""
        given: dict[str, int] = {}
        for t in self.takes:
            if t.fold is None:
                continue
            if given.setdefault(t.group, t.fold) != t.fold:
                raise ConfigError(f"{t.where}: fold {t.fold} of group {t.group!r} differs from "
                                  f"fold {given[t.group]} given to it before")
        if given:
            return given
        return {g: k for k, g in enumerate(self.groups(), start=1)}

    # ------------------------------------------------------------------ per file
    def file_setting(self, path: Path, name: str) -> Any:
        for key in (path.name, str(path)):
            entry = self.files.get(key)
            if entry is not None and name in entry:
                return entry[name]
        try:
            rel = str(path.relative_to(self.base))
        except ValueError:
            rel = None
        if rel is not None and rel in self.files and name in self.files[rel]:
            return self.files[rel][name]
        return None

    def drops_of(self, path: Path) -> tuple[int, ...]:
        own = self.file_setting(path, "drop_frames")
        return self.drop_frames if own is None else tuple(sorted(set(own)))

    # ------------------------------------------------------------------ skeletons
    def skeleton(self, topology: str):
        """:class:`srbp.datasets.skeleton.SkeletonSettings` of one of the files' topologies
        (with this dataset's ``map_to``; resampling is done here, per sequence)."""
        key = ("skeleton", topology)
        if key not in self._cache:
            self._cache[key] = SkeletonSettings.from_options(
                self.dataset, {"topology": topology, "map_to": self.map_to})
        return self._cache[key]

    @property
    def output_topology(self) -> Topology:
        """The topology of the frames written: ``map_to``'s target, else the files' one."""
        if not self.topologies:  # recognised per file (map_to is then set)
            return recognised_output(self.dataset, str(self.map_to))
        outs = {t: self.skeleton(t).output_topology for t in self.topologies}
        if len({o.digest for o in outs.values()}) > 1:
            listing = ", ".join(f"{t} -> {o.name}" for t, o in outs.items())
            raise ConfigError(f"datasets.{self.dataset}.map_to: the topologies give different "
                              f"skeletons ({listing}); name one target in map_to")
        return outs[self.topologies[0]]


# --------------------------------------------------------------------------- reading
def _bare(name: str) -> str:
    """A joint name without its ``namespace:`` prefix (``Char1:Hips`` -> ``Hips``)."""
    return name.rsplit(":", 1)[-1]


def _person_joints(settings: BvhSettings, parsed: bvh_io.BvhFile, root: int,
                   path: Path) -> tuple[Any, list[str], list[int]]:
    """The skeleton options whose joints this person's hierarchy has (the first in
    ``topology``), the joint names it reads and the matching nodes of the file."""
    nodes = [k for k in parsed.subtree(root) if not parsed.joints[k].end_site]
    by_name = {_bare(parsed.joints[k].name): k for k in nodes}
    if not settings.topologies:
        try:
            opts = recognise_topology(settings.dataset, by_name, settings.map_to)
        except TopologyError as exc:
            raise CaptureError(path, f"ROOT {parsed.joints[root].name!r}: {exc}",
                               line=parsed.joints[root].line) from None
        return opts, list(opts.required_joints), [by_name[j] for j in opts.required_joints]
    lacking: list[str] = []
    for tname in settings.topologies:
        opts = settings.skeleton(tname)
        needed = list(opts.required_joints)
        missing = [j for j in needed if j not in by_name]
        if not missing:
            return opts, needed, [by_name[j] for j in needed]
        shown = ", ".join(repr(j) for j in missing[:6]) + (
            f" and {len(missing) - 6} more" if len(missing) > 6 else "")
        needs = f"map {opts.map.name}" if opts.map is not None else f"topology {tname}"
        lacking.append(f"{needs} needs {shown}")
    raise CaptureError(
        path, f"the hierarchy of ROOT {parsed.joints[root].name!r} lacks joints: "
        f"{'; '.join(lacking)}", line=parsed.joints[root].line)


def stated_fps(frame_time: float) -> float:
    """Frames per second of a ``Frame Time``, snapped to a whole number within 1e-4.

    Files write the frame time with few digits (``.0083333`` for 1/120 s, ``0.033333`` for
    1/30 s); 29.97 fps (``0.0333667``) stays 29.97.
    """
    fps = 1.0 / frame_time
    whole = round(fps)
    return float(whole) if whole > 0 and abs(fps - whole) <= 1e-4 * fps else fps


#: The shortest and longest ``Frame Time`` a file may state when no ``fps`` is configured,
#: seconds (100 000 down to 0.1 frames per second); outside them set ``fps``.
FRAME_TIME_RANGE = (1e-5, 10.0)

#: The largest magnitude of a coordinate in metres: frames are stored as float32.
FLOAT32_MAX = float(np.finfo(np.float32).max)


def _checked_frame_time(parsed: bvh_io.BvhFile) -> float:
    """The file's stated ``Frame Time`` when it lies in :data:`FRAME_TIME_RANGE`, else a
    :class:`CaptureError` naming its line."""
    lo, hi = FRAME_TIME_RANGE
    if not lo <= parsed.frame_time <= hi:
        raise CaptureError(parsed.path, f"Frame Time {parsed.frame_time:g} s is outside "
                           f"{lo:g}..{hi:g} s (set fps in the dataset config)",
                           line=parsed.first_frame_line - 1)
    return parsed.frame_time


def _check_range(parsed: bvh_io.BvhFile, pos: np.ndarray, nodes: Sequence[int],
                 keep: np.ndarray) -> None:
    """``pos`` ``(T, len(nodes) or J_out, 3)`` float64 metres must fit float32; else a
    :class:`CaptureError` naming the largest OFFSET or position value of the first bad
    frame on the chain of the first bad joint (its line and, for a MOTION value, its frame)."""
    ok = np.abs(pos) <= FLOAT32_MAX  # False for inf and NaN too
    if ok.all():
        return
    t, k = (int(v) for v in np.argwhere(~ok)[0][:2])
    frame = int(keep[t])
    node = nodes[k] if k < len(nodes) else nodes[-1]
    chain = []
    while node >= 0:
        chain.append(parsed.joints[node])
        node = parsed.joints[node].parent
    best: tuple[float, str, int] = (-1.0, f"frame {frame}: a position", parsed.first_frame_line
                                    + frame)
    for j in chain:
        for v in j.offset:
            if abs(v) > best[0]:
                best = (abs(v), f"OFFSET of joint {j.name!r} ({v:g} file units)",
                        j.offset_line or j.line)
        for c, ch in enumerate(j.channels):
            v = float(parsed.values[frame, j.first_channel + c])
            if ch.endswith("position") and abs(v) > best[0]:
                best = (abs(v), f"frame {frame}: value {j.first_channel + c + 1} "
                        f"({j.name}.{ch} = {v:g})", parsed.first_frame_line + frame)
    raise CaptureError(parsed.path, f"{best[1]} is too large in magnitude: the positions "
                       "overflow float32 metres", line=best[2])


@dataclass
class _Person:
    positions: np.ndarray  # (T, J_out, 3) metres on the output topology
    frames: np.ndarray     # (T,) file frame numbers kept
    fps: float
    path: Path
    checksum: str
    person: str | None
    offset: int = 0
    participant: str = ""


def read_file(settings: BvhSettings, path: Path, take: SequenceRow) -> list[_Person]:
    """Every person (``ROOT``) of one file, on the output topology, metres, frames dropped."""
    parsed = bvh_io.parse(path)
    drops = settings.drops_of(path)
    n = parsed.n_frames
    bad = [d for d in drops if d >= n]
    if bad:
        raise CaptureError(path, f"drop_frames names frame {bad[0]} but the file holds {n} "
                           f"frames (0..{n - 1})", line=parsed.first_frame_line)
    keep = np.setdiff1d(np.arange(n), np.asarray(drops, dtype=np.int64))
    if keep.size == 0:
        raise CaptureError(path, f"no frames left after drop_frames {list(drops)}")
    fps = settings.file_setting(path, "fps") or take.fps or settings.fps
    if fps is None:
        fps = stated_fps(_checked_frame_time(parsed))
    with np.errstate(over="ignore", invalid="ignore"):  # checked below, naming the value
        world = bvh_io.forward_kinematics(parsed.joints, parsed.values[keep], end_sites=True)
        world *= settings.metres_per_unit
    _ = settings.output_topology  # every topology must map to one target
    out = []
    for root in parsed.roots:
        opts, names, nodes = _person_joints(settings, parsed, root, path)
        pos = world[:, nodes]  # world holds every node, end sites too, in file order
        _check_range(parsed, pos, nodes, keep)
        if opts.map is not None:
            with np.errstate(over="ignore", invalid="ignore"):
                pos = opts.map.apply(pos, joints=names, where=str(path))
            _check_range(parsed, pos, nodes, keep)
        out.append(_Person(pos, keep.astype(np.int32), float(fps), path, parsed.sha256, None))
    return out


def read_take(settings: BvhSettings, take: SequenceRow) -> Capture:
    """One sequence: its people aligned by frame index, segment cut, resampled."""
    people: list[_Person] = []
    if len(take.files) == 1 and take.files[0].person is None:
        src = take.files[0]
        people = read_file(settings, src.path, take)
        names = None
    else:
        for src in take.files:
            got = read_file(settings, src.path, take)
            if len(got) != 1:
                raise CaptureError(
                    src.path, f"holds {len(got)} ROOT hierarchies; a per-person file (file_"
                    f"{src.person} of {take.where}) must hold one person")
            p = got[0]
            p.person, p.offset, p.participant = src.person, src.offset, src.participant
            people.append(p)
        names = tuple(str(p.person) for p in people)
    rates = {p.fps for p in people}
    if len(rates) > 1:
        listing = ", ".join(f"{p.path.name} {p.fps:g} fps" for p in people)
        raise CaptureError(people[0].path, f"the people of sequence {take.name!r} have "
                           f"different frame rates ({listing}); set fps per file")
    for p in people:
        if p.offset >= p.frames.size:
            raise CaptureError(
                p.path, f"partner file too short: offset {p.offset} of person {p.person} in "
                f"sequence {take.name!r} ({take.where}) needs at least {p.offset + 1} "
                f"frames, the file has {p.frames.size} after drop_frames",
                line=None)
    length = min(p.frames.size - p.offset for p in people)
    repairs = []
    for p in people:
        extra = p.frames.size - p.offset - length
        if extra:
            repairs.append(f"{p.path.name}: last {extra} frame(s) beyond the shortest "
                           "partner's recording left out")
    pos = np.stack([p.positions[p.offset:p.offset + length] for p in people], axis=1)
    # the first person's file numbering is the sequence's source frame numbers
    first = people[0]
    src_frames = first.frames[first.offset:first.offset + length]
    if take.start is not None or take.stop is not None:
        start = take.start or 0
        stop = length if take.stop is None else take.stop
        if stop > length or start >= length or stop <= start:
            raise CaptureError(first.path, f"segment {start}..{stop} of sequence "
                               f"{take.name!r} ({take.where}) is outside its recording "
                               f"(0..{length} after offsets)")
        pos, src_frames = pos[start:stop], src_frames[start:stop]
    if not np.isfinite(pos).all():
        t = int(np.flatnonzero(~np.isfinite(pos).reshape(len(pos), -1).all(axis=1))[0])
        raise CaptureError(first.path, f"frame {int(src_frames[t])}: non-finite position "
                           "after forward kinematics")
    checksum = _combined_checksum([p.checksum for p in people])
    participants = tuple(p.participant or p.path.stem for p in people)
    cap = Capture(
        sequence_id=take.sequence_id(settings.dataset), dataset=settings.dataset,
        group=take.group, label=take.label, positions=pos, source_frames=src_frames,
        fps=first.fps, source=";".join(sorted({str(p.path) for p in people})),
        persons=names or (), participants=participants, checksum=checksum, repairs=repairs,
        metadata=dict(take.metadata),
    )
    if settings.fps_out is not None and settings.fps_out != cap.fps:
        cap = resample_capture(cap, settings.fps_out, settings.max_gap_s)
    return cap


def _combined_checksum(digests: Sequence[str]) -> str:
    if len(digests) == 1:
        return digests[0]
    return hashlib.sha256("".join(digests).encode()).hexdigest()


def read_group(settings: BvhSettings, group: str) -> list[Capture]:
    """Every sequence of one group (configuration order); a file outside the dataset's root
    (or the manifest's folder) is an error unless ``allow_outside_root``."""
    caps = []
    inside = settings.files_inside
    for take in settings.takes_of(group):
        for f in take.files if inside is not None else ():
            why = manifest_mod.outside_root(f.path, inside)
            if why is not None:
                raise CaptureError(f.path, f"file of sequence {take.name!r} is {why}")
        cap = read_take(settings, take)
        for r in cap.repairs:
            log.warning("%s: repaired: %s", take.where, r)
        caps.append(cap)
    return caps


# --------------------------------------------------------------------------- the kind
class BVHKind(DatasetKind):
    """Kind ``bvh``: BVH takes listed inline (``sequences``) or in a manifest; groups are the
    sequences' ``group`` values."""

    name = "bvh"
    description = ("BVH motion-capture takes: one file per person, or one ROOT per person in "
                   "one file; sequences inline or in a manifest")
    settings: ClassVar[dict[str, Any]] = SETTINGS
    sources = ("datasets/bvh.py", "io/bvh.py", "datasets/manifest.py", "datasets/skeleton.py",
               "topology_map.py", "resample.py", "topologies/maps/*.yaml")

    @staticmethod
    def _settings(spec: DatasetEntry) -> BvhSettings:
        # ``labelled`` is a setting of every kind (srbp.datasets.kind.COMMON_SETTINGS)
        return BvhSettings.from_options(spec.name, {**spec.options, "labelled": spec.labelled})

    def unavailable(self, spec: DatasetEntry) -> str | None:
        why = self._settings(spec).unavailable()
        return None if why is None else (f"{why}. To use it, put the BVH files there or set "
                                         f"datasets.{spec.name}.root (see README, 'Your own "
                                         "captures').")

    def groups(self, spec: DatasetEntry) -> list[str]:
        return self._settings(spec).groups()

    def group_inputs(self, spec: DatasetEntry, group: str) -> list[Path]:
        s = self._settings(spec)
        return s.group_files(group) + ([s.manifest] if s.manifest is not None else [])

    def read_group(self, spec: DatasetEntry, group: str) -> list[Capture]:
        return read_group(self._settings(spec), group)

    def fold_map(self, spec: DatasetEntry) -> dict[str, int]:
        return self._settings(spec).fold_map()

    def group_labels(self, spec: DatasetEntry) -> dict[str, frozenset[str]]:
        out: dict[str, set[str]] = {}
        for t in self._settings(spec).takes:
            out.setdefault(t.group, set()).add(t.label)
        return {g: frozenset(v) for g, v in out.items()}

    def frames_topology(self, spec: DatasetEntry) -> Topology:
        return self._settings(spec).output_topology

    def capture_topology(self, spec: DatasetEntry) -> Topology:
        return BvhSettings.from_options(spec.name, spec.options,
                                        captures_only=True).output_topology

    def read_capture(self, spec: DatasetEntry, files: Sequence[Path], name: str) -> Capture:
        """One take: a file with a ``ROOT`` per person, or one file per person (persons A, B,
        ... in order), read as :func:`read_take` reads a listed sequence, with this dataset's
        units, ``drop_frames``, per-file ``files`` settings (matched by file name), ``fps``,
        ``map_to`` and ``fps_out``."""
        return read_capture(BvhSettings.from_options(spec.name, spec.options,
                                                     captures_only=True), files, name)


def read_capture(settings: BvhSettings, files: Sequence[Path], name: str) -> Capture:
    """A capture outside the dataset's sequences (see :meth:`BVHKind.read_capture`)."""
    files = [Path(f) for f in files]
    if len(files) == 1:
        sources: tuple[PersonFile, ...] = (PersonFile(files[0]),)
    else:
        sources = tuple(PersonFile(f, p) for f, p in
                        zip(files, default_person_ids(len(files)), strict=True))
    take = SequenceRow(source=f"capture {name!r}", line=None, name=name, group="query",
                       files=sources, label="")
    cap = read_take(settings, take)
    for r in cap.repairs:
        log.warning("%s: repaired: %s", cap.source, r)
    return replace(cap, sequence_id=f"query/{name}", dataset="query",
                   repairs=list(cap.repairs))


KIND = BVHKind()
