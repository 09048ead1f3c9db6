"""One table file's frames: the ``long`` and ``wide`` layouts, units and axes.

``long``
    one row per (frame, person, joint), with columns for the frame number (or the time), the
    person (optional in a one-person file), the joint and x, y, z.
``wide``
    one row per frame: optional leading columns (frame number, time, anything else), then the
    coordinates as column groups, named by a template (``{person}_{joint}_{axis}``) or by
    position (``joints:`` in order, ``persons:`` of them, x y z each, after ``leading``
    columns).

Values are converted to metres with the pipeline's +Y up (:func:`to_metres`).
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srbp.datasets.table.readers import RawTable, read_raw, short_list
from srbp.datasets.table.settings import AXES, UP_AXES, TableSettings, unit_ratio
from srbp.datasets.table.times import FrameGrid, column_times, frame_grid, frame_rate
from srbp.errors import CaptureError, ConfigError
from srbp.io.source import read_source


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


def _unit(raw: RawTable, cfg: TableSettings) -> tuple[float, float]:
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


def to_metres(values: np.ndarray, cfg: TableSettings, unit: tuple[float, float]) -> np.ndarray:
    """Source coordinates ``(..., 3)`` -> metres, +Y up (float64): scale, offset, unit, then
    (``handedness: left``) the source's z axis negated (its y when the up axis is ±z: the
    last horizontal axis) to make the axes right-handed, then the up axis turned to +Y."""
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
    if cfg.handedness == "left":
        out[..., 1 if cfg.up[1] == "z" else 2] *= -1.0
    if cfg.up == "+y":
        return out
    turned = np.empty_like(out)
    for a, (src, sign) in enumerate(UP_AXES[cfg.up]):
        turned[..., a] = out[..., src] * sign
    return turned


class _JointMap:
    """Source joint name -> topology joint index."""

    def __init__(self, cfg: TableSettings, topo_joints: Sequence[str],
                 required: Sequence[str] | None = None) -> None:
        self.topo = list(topo_joints)
        self.index = {j: k for k, j in enumerate(self.topo)}
        self.rename = cfg.joint_names
        need = set(self.topo if required is None else required)
        #: topology joint index -> whether the file must have it (else NaN when absent)
        self.required = [j in need for j in self.topo]

    def __call__(self, name: str) -> int | None:
        return self.index.get(self.rename.get(name, name))


def _wide_columns(raw: RawTable, cfg: TableSettings, jmap: _JointMap,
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
            raise ConfigError(f"datasets.{cfg.dataset}.joints: no column for topology joint(s) "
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
                        f"the topology; columns: {short_list(raw.names)}")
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


def _time_grid(raw: RawTable, cfg: TableSettings, times: np.ndarray,
               fps: float | None) -> FrameGrid:
    """The frames of rows at ``times`` at ``fps`` (default: told from the times)
    (:mod:`srbp.datasets.table.times`)."""
    return frame_grid(times, fps if fps is not None else frame_rate(raw, times))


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


def read_wide(raw: RawTable, cfg: TableSettings, jmap: _JointMap, person_hint: str | None,
              fps: float | None) -> tuple[np.ndarray, np.ndarray, list[str], float | None,
                                          list[str]]:
    persons, cols = _wide_columns(raw, cfg, jmap, person_hint)
    P, J = cols.shape[:2]
    flat = cols.reshape(-1)
    needed = sorted(set(flat.tolist()) - {-1})
    values = raw.float_block(needed, "coordinate")
    values[-1] = np.full(raw.n_rows, np.nan)  # a joint the output does not need, absent
    pos = np.stack([values[k] for k in flat], axis=1).reshape(raw.n_rows, P, J, 3)
    rows = np.arange(raw.n_rows)
    if "frame" in cfg.columns:
        numbers = _frame_numbers(raw, raw.column_index(cfg.columns["frame"], "frame"))
    elif "time" in cfg.columns:
        times = column_times(raw, raw.column_index(cfg.columns["time"], "time"),
                             cfg.time_values == "steps")
        grid = _time_grid(raw, cfg, times, fps)
        numbers, fps = grid.numbers, grid.fps
        if not grid.exact:  # jittery times: resampled onto the grid
            return numbers, grid.apply(pos), persons, fps, grid.repairs
    else:
        numbers = np.arange(raw.n_rows, dtype=np.int64)
    repairs: list[str] = []
    # compare duplicates on every value of the row (as the SBU reader does)
    keep = _check_order(raw, rows, numbers, _row_values(raw, needed, values), repairs)
    return numbers[keep], pos[keep], persons, fps, repairs


def _row_values(raw: RawTable, needed: list[int], values: dict[int, np.ndarray]) -> np.ndarray:
    return np.stack([values[k] for k in needed], axis=1)


def read_long(raw: RawTable, cfg: TableSettings, jmap: _JointMap, person_hint: str | None,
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
    grid = _time_grid(raw, cfg, uniq, fps) if time_col else None
    if grid is not None:
        numbers, fps = grid.numbers, grid.fps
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
    if grid is not None and not grid.exact:  # jittery times: resampled onto the grid
        return numbers, grid.apply(pos), persons, fps, grid.repairs
    repairs: list[str] = []
    if numbers.size > 1:
        steps = np.diff(numbers)
        for k in np.flatnonzero(steps > 1)[:20]:
            repairs.append(f"frame numbers skip from {numbers[k]} to {numbers[k + 1]} "
                           f"({steps[k] - 1} missing); kept with recorded times")
    return numbers, pos, persons, fps, repairs


def _fmt(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:g}"


def read_file(path: Path, cfg: TableSettings, topo_joints: Sequence[str],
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
    digest = hashlib.sha256(read_source(path)).hexdigest()
    return FileFrames(path=path, numbers=numbers, positions=pos_m, persons=tuple(persons),
                      fps=fps, checksum=digest, repairs=repairs)

