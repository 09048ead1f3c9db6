"""Reader of the SBU Kinect Interaction dataset (v2.0 skeleton release, clean and noisy).

Layout of a release folder: ``<set>/<class>/<seq>/skeleton_pos.txt`` with sets named ``sAAsBB``
(participant AA is person A, BB is person B), class folders ``01``..``08`` and sequence folders
``001``, ``002``, ... Each file is comma-separated, one line per frame, 91 values: the frame
number, then 15 joints x (x, y, z) of person A, then the same of person B, with x, y in [0, 1]
and z in [0, 7.8125]. The release converts back to millimetres (Y up, Z depth) with
``X = 1280 - 2560 x``, ``Y = 960 - 1920 y``, ``Z = z * 10000 / 7.8125``; this reader returns
metres. Sampling rate: 15 fps.

Bad input raises :class:`srbp.errors.CaptureError` naming the file and line. The one repair
made (logged and recorded on the capture) is a gap in frame numbers: the frames are kept with
their recorded numbers, so ``time_s`` keeps the true timing. An exact duplicate of the previous
line is dropped as a repair too; a repeated frame number with different values is an error.
"""

from __future__ import annotations

import hashlib
import logging
import math
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from srbp.datasets.classes import SBU_CLASSES
from srbp.datasets.kind import DatasetEntry, DatasetKind
from srbp.errors import CaptureError, ConfigError, shorten
from srbp.frames import Capture
from srbp.io.source import decode_text, read_source

log = logging.getLogger(__name__)

FPS = 15.0
N_JOINTS = 15
N_PERSONS = 2
N_VALUES = 1 + N_PERSONS * N_JOINTS * 3
FILE_NAME = "skeleton_pos.txt"
SET_PATTERN = re.compile(r"^s([0-9][0-9])s([0-9][0-9])$")

#: The release's joint order (HEAD, NECK, TORSO, LEFT_SHOULDER, ...) in kinect15 names.
JOINTS = (
    "head", "neck", "torso", "l_shoulder", "l_elbow", "l_hand", "r_shoulder", "r_elbow",
    "r_hand", "l_hip", "l_knee", "l_foot", "r_hip", "r_knee", "r_foot",
)  # fmt: skip

#: Official 5-fold cross-validation by set (the release's README).
OFFICIAL_FOLDS: dict[int, tuple[str, ...]] = {
    1: ("s01s02", "s03s04", "s05s02", "s06s04"),
    2: ("s02s03", "s02s07", "s03s05", "s05s03"),
    3: ("s01s03", "s01s07", "s07s01", "s07s03"),
    4: ("s02s01", "s02s06", "s03s02", "s03s06"),
    5: ("s04s02", "s04s03", "s04s06", "s06s02", "s06s03"),
}

#: Class folder name -> class name.
CLASS_FOLDERS: dict[str, str] = {f"{k + 1:02d}": name for k, name in enumerate(SBU_CLASSES)}


def fold_map() -> dict[str, int]:
    """Set name -> official fold (1..5)."""
    return {s: f for f, sets in OFFICIAL_FOLDS.items() for s in sets}


def participants(set_name: str) -> tuple[str, str]:
    """``"s01s02" -> ("s01", "s02")``: the participants playing persons A and B."""
    m = SET_PATTERN.match(set_name)
    if not m:
        raise ConfigError(f"{set_name}: not an SBU set name (expected sAAsBB)")
    return f"s{m.group(1)}", f"s{m.group(2)}"


def to_metres(raw: np.ndarray) -> np.ndarray:
    """Normalised release coordinates ``(..., 3)`` to metres (X right, Y up, Z depth)."""
    out = np.empty(raw.shape, dtype=np.float64)
    out[..., 0] = (1280.0 - 2560.0 * raw[..., 0]) / 1000.0
    out[..., 1] = (960.0 - 1920.0 * raw[..., 1]) / 1000.0
    out[..., 2] = (raw[..., 2] * 10000.0 / 7.8125) / 1000.0
    return out


#: frame numbers are stored as int32 (``source_frame``)
FRAME_MAX = 2**31 - 1


def _not_a_number(path: Path, lineno: int, col: int, text: str) -> CaptureError:
    return CaptureError(path, f"value {col} is not a number: {shorten(text.strip())}",
                        line=lineno)


def _parse_values(path: Path, lineno: int, line: str) -> list[float]:
    parts = line.split(",")
    if len(parts) != N_VALUES:
        raise CaptureError(path, f"expected {N_VALUES} comma-separated values, found {len(parts)}",
                           line=lineno)
    if "_" in line:  # Python's float() takes 0.2_1 as 0.21; the format has no digit separators
        col = next(k for k, p in enumerate(parts, start=1) if "_" in p)
        raise _not_a_number(path, lineno, col, parts[col - 1])
    try:
        values = [float(p) for p in parts]
    except ValueError:
        for col, p in enumerate(parts, start=1):
            try:
                float(p)
            except ValueError:
                raise _not_a_number(path, lineno, col, p) from None
        raise
    for col, v in enumerate(values, start=1):
        if not math.isfinite(v):
            raise CaptureError(path, f"value {col} is not finite ({v})", line=lineno)
    if values[0] != int(values[0]):
        raise CaptureError(path, f"frame number {values[0]} is not an integer", line=lineno)
    if not 0 <= values[0] <= FRAME_MAX:
        raise CaptureError(path, f"frame number {values[0]:.0f} is out of range 0..{FRAME_MAX} "
                                 "(stored as a 32-bit integer)", line=lineno)
    return values


def _check_range(path: Path, pos: np.ndarray, raw: np.ndarray, line_of: list[int]) -> None:
    """A finite value that becomes inf in metres or float32 (e.g. 1e39) is an error naming
    its line and value; ``pos`` (T, P, J, 3) float32, ``raw`` the same in release units."""
    bad = ~np.isfinite(pos)
    if bad.any():
        t, p, j, c = (int(k) for k in np.argwhere(bad)[0])
        col = 2 + ((p * N_JOINTS + j) * 3 + c)  # 1-based value number; value 1 is the frame
        raise CaptureError(path, f"value {col} ({raw[t, p, j, c]:g}) is too large in "
                                 "magnitude: it overflows when converted to metres (float32)",
                           line=line_of[t])


def read_file(path: Path) -> tuple[np.ndarray, np.ndarray, str, list[str]]:
    """Parse one ``skeleton_pos.txt``.

    Returns ``(frames, positions, sha256, repairs)``: recorded frame numbers ``(T,)`` int32,
    positions ``(T, 2, 15, 3)`` float32 metres, the file's SHA-256 and the repairs made.
    """
    data = read_source(path)
    if data.startswith(b"\xef\xbb\xbf"):
        raise CaptureError(path, "starts with a UTF-8 byte-order mark (BOM); the format is "
                                 "plain ASCII: save the file without it")
    text = decode_text(path, data, "ascii")
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise CaptureError(path, "file is empty (no frames)")
    rows: list[list[float]] = []
    numbers: list[int] = []
    line_of: list[int] = []  # source line of each kept row
    repairs: list[str] = []
    last = len(lines)
    for lineno, line in enumerate(lines, start=1):
        if not line.strip():
            raise CaptureError(path, "blank line inside the data", line=lineno)
        try:
            values = _parse_values(path, lineno, line)
        except CaptureError as exc:
            if lineno == last and not text.endswith(("\n", "\r")):
                raise CaptureError(
                    path, f"truncated last line (no line end): {exc.reason}", line=lineno
                ) from None
            raise
        number = int(values[0])
        if numbers:
            prev = numbers[-1]
            if number == prev:
                if values[1:] == rows[-1]:
                    repairs.append(f"line {lineno}: exact duplicate of frame {number} dropped")
                    continue
                raise CaptureError(
                    path, f"frame number {number} repeats with different values", line=lineno
                )
            if number < prev:
                raise CaptureError(
                    path, f"frame number {number} goes back (previous {prev})", line=lineno
                )
            if number > prev + 1:
                repairs.append(
                    f"line {lineno}: frame numbers skip from {prev} to {number} "
                    f"({number - prev - 1} missing); kept with recorded times"
                )
        numbers.append(number)
        rows.append(values[1:])
        line_of.append(lineno)
    raw = np.asarray(rows, dtype=np.float64).reshape(len(rows), N_PERSONS, N_JOINTS, 3)
    with np.errstate(over="ignore", invalid="ignore"):
        pos = to_metres(raw).astype(np.float32)
    _check_range(path, pos, raw, line_of)
    return np.asarray(numbers, np.int32), pos, hashlib.sha256(data).hexdigest(), repairs


def iter_sequence_dirs(set_dir: Path) -> Iterator[tuple[str, Path]]:
    """Yield ``(class_folder, sequence_dir)`` of a set folder in sorted order, checking layout."""
    if not set_dir.is_dir():
        raise CaptureError(set_dir, "not a folder")
    found = False
    for class_dir in sorted(set_dir.iterdir()):
        if class_dir.name.startswith("."):
            continue
        if not class_dir.is_dir():
            raise CaptureError(class_dir, "unexpected file in a set folder (expected folders)")
        if class_dir.name not in CLASS_FOLDERS:
            raise CaptureError(
                class_dir,
                f"unknown class folder {class_dir.name!r} (expected one of "
                f"{', '.join(CLASS_FOLDERS)})",
            )
        for seq_dir in sorted(class_dir.iterdir()):
            if seq_dir.name.startswith("."):
                continue
            if not seq_dir.is_dir():
                raise CaptureError(seq_dir, "unexpected file in a class folder")
            if not (seq_dir / FILE_NAME).exists():
                raise CaptureError(seq_dir, f"sequence folder has no {FILE_NAME}")
            found = True
            yield class_dir.name, seq_dir
    if not found:
        raise CaptureError(set_dir, "set folder holds no sequences")


def group_files(set_dir: Path) -> list[Path]:
    """Every ``skeleton_pos.txt`` of a set folder (the inputs of its ingest job)."""
    return sorted(set_dir.glob(f"*/*/{FILE_NAME}"))


def read_group(set_dir: str | Path, dataset: str = "sbu") -> list[Capture]:
    """Read every sequence of one set folder into :class:`Capture` objects (metres, Y up)."""
    set_dir = Path(set_dir)
    group = set_dir.name
    pa_, pb = participants(group) if SET_PATTERN.match(group) else ("A", "B")
    captures = []
    for class_folder, seq_dir in iter_sequence_dirs(set_dir):
        path = seq_dir / FILE_NAME
        frames, pos, digest, repairs = read_file(path)
        for r in repairs:
            log.warning("%s: repaired: %s", path, r)
        cap = Capture(
            sequence_id=f"{dataset}/{group}/{class_folder}/{seq_dir.name}",
            dataset=dataset,
            group=group,
            label=CLASS_FOLDERS[class_folder],
            positions=pos,
            source_frames=frames,
            fps=FPS,
            source=str(path),
            participants=(pa_, pb),
            checksum=digest,
            repairs=repairs,
        )
        captures.append(cap)
    return captures


def read_capture(files: Sequence[Path], name: str) -> Capture:
    """A capture outside a release folder (``srbp query``): one ``skeleton_pos.txt`` (any file
    name) or a sequence folder holding one; sequence id ``query/<name>``, participants A, B."""
    if len(files) != 1:
        raise CaptureError(files[0], f"an SBU capture is one {FILE_NAME} (both people), not "
                                     f"{len(files)} files")
    path = Path(files[0])
    file = path / FILE_NAME if path.is_dir() else path
    if path.is_dir() and not file.exists():
        raise CaptureError(path, f"a capture folder must hold {FILE_NAME}")
    frames, pos, digest, repairs = read_file(file)
    for r in repairs:
        log.warning("%s: repaired: %s", file, r)
    return Capture(sequence_id=f"query/{name}", dataset="query", group="query", label="",
                   positions=pos, source_frames=frames, fps=FPS, source=str(file),
                   participants=("A", "B"), checksum=digest, repairs=repairs)


#: the skipped folders already warned about in this process (each is warned about once)
_WARNED: set[str] = set()


def groups(root: str | Path) -> list[str]:
    """Set folders (``sAAsBB``) of a release folder, sorted.

    Every other folder is skipped with one warning (see :func:`skipped_entries`), once per
    process, so a set folder named ``S05S03`` or ``s05s02_copy`` is never left out silently; a
    regular file (the release's ``README.md``) is skipped with a debug line only.
    """
    root = Path(root)
    check_root(root)
    for name, why in skipped_entries(root):
        path = root / name
        if path.is_dir() and str(path) not in _WARNED:
            _WARNED.add(str(path))
            log.warning("%s: skipped %s", path, why)
        else:
            log.debug("%s: skipped %s", path, why)
    return sorted(p.name for p in root.iterdir() if p.is_dir() and SET_PATTERN.match(p.name))


def check_root(root: Path) -> None:
    """:class:`ConfigError` unless ``root`` is an existing folder (naming what it is instead)."""
    if root.is_dir():
        return
    if root.exists():
        raise ConfigError(f"{root}: SBU release root is a file, not a folder (give the folder "
                          "that holds the set folders sAAsBB)")
    raise ConfigError(f"{root}: SBU release folder does not exist")


def skipped_entries(root: str | Path) -> list[tuple[str, str]]:
    """``(name, why)`` of each entry of a release folder that is not a set folder ``sAAsBB``
    (hidden entries, whose names start with a dot, are ignored)."""
    root = Path(root)
    out = []
    for p in sorted(root.iterdir()):
        if p.name.startswith(".") or (p.is_dir() and SET_PATTERN.match(p.name)):
            continue
        if p.is_dir():
            out.append((p.name, "(not a set folder: the name is not sAAsBB, e.g. s01s02)"))
        else:
            out.append((p.name, "(a file, not a set folder)"))
    return out


# ---------------------------------------------------------------------- the dataset kind
class SBUKind(DatasetKind):
    """Kind ``sbu``: a release folder ``root`` whose set folders are the capture groups."""

    name = "sbu"
    description = "an SBU Kinect Interaction release folder (clean or noisy); groups = sets"
    settings: ClassVar[dict[str, Any]] = {
        "root": {"type": ["string", "null"],
                 "description": "release folder, the one holding s01s02/ ... (used when it "
                                "exists)"},
    }
    sources = ("datasets/sbu.py",)
    #: the file's person order does not say who acts (the actor is A in about half of the
    #: sequences of every class and set): people unordered; the study runs both protocols,
    #: people in file order (the paper's) and unordered
    people = "unordered"
    protocols = ("ordered", "unordered")

    def unavailable(self, spec: DatasetEntry) -> str | None:
        root = spec.options.get("root")
        if root and Path(root).expanduser().is_dir():
            return None
        why = f"folder {root!r} does not exist" if root else f"datasets.{spec.name}.root is not set"
        return (f"{why}. To add it, download the SBU Kinect Interaction release and set "
                f"datasets.{spec.name}.root in config/config.yaml (see README).")

    def groups(self, spec: DatasetEntry) -> list[str]:
        return groups(spec.root)

    def group_inputs(self, spec: DatasetEntry, group: str) -> list[Path]:
        return group_files(spec.root / group)

    def read_group(self, spec: DatasetEntry, group: str) -> list[Capture]:
        return read_group(spec.root / group, dataset=spec.name)

    def fold_map(self, spec: DatasetEntry) -> dict[str, int]:
        return fold_map()

    def read_capture(self, spec: DatasetEntry, files: Sequence[Path], name: str) -> Capture:
        """One sequence's ``skeleton_pos.txt``, or the sequence folder holding it, read by
        :func:`read_file` with every check and repair of the ingest (metres, 15 fps)."""
        return read_capture(files, name)

    def group_labels(self, spec: DatasetEntry) -> dict[str, frozenset[str]]:
        """Set folder -> the classes of its class folders (``01`` .. ``08``)."""
        return {g: frozenset(CLASS_FOLDERS[p.name] for p in (spec.root / g).iterdir()
                             if p.is_dir() and p.name in CLASS_FOLDERS)
                for g in self.groups(spec)}


KIND = SBUKind()
