"""Topology maps: express a dataset recorded on one skeleton on another (e.g. CMU or Kinect v2
on ``kinect15``, so that it can be compared with SBU).

A map defines every joint of a *target* topology as one joint of a *source* topology or as the
mean of several (positions averaged coordinate by coordinate, equal weights). It is a YAML file::

    # my_rig-to-kinect15.yaml
    source: my_rig          # a built-in topology name, or a topology file (relative to this file)
    target: kinect15        # likewise
    joints:                 # every target joint, in any order
      head: Head
      neck: [Neck, Neck1]   # the mean of several source joints
      ...

Built-in maps live in ``srbp/topologies/maps/<source>-to-<target>.yaml``: ``cmu31_mb``,
``cmu31_amc`` and ``kinect25`` to ``kinect15``. :func:`load_map` finds them by name; a
topology maps to itself with the identity map. A dataset config names its target with
``datasets.<name>.map_to`` (a topology name or a map file).

A map is checked when loaded: every target joint defined, every source joint known to the source
topology; a problem is one :class:`~srbp.errors.ConfigError` line that names the map and every
joint at fault. :meth:`TopologyMap.source_indices` checks a reader's joint list the same way.

Python API::

    m = load_map("cmu31_mb", "kinect15")
    k15 = m.apply(pos)            # (T, P, 31, 3) -> (T, P, 15, 3), same units
    m.target                      # the kinect15 Topology
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from srbp.errors import ConfigError, InputError, TopologyError
from srbp.io.yamlfile import load_yaml, parse_yaml
from srbp.topology import Topology, builtin_names
from srbp.topology import load as load_topology

#: Folder of the built-in maps, inside the package.
MAPS_FOLDER = "topologies/maps"


def _names(items: Iterable[str], limit: int = 12) -> str:
    """``'a', 'b', 'c'`` (at most ``limit`` names, then ``and N more``)."""
    items = list(items)
    shown = ", ".join(repr(s) for s in items[:limit])
    return shown + (f" and {len(items) - limit} more" if len(items) > limit else "")


@dataclass(frozen=True)
class TopologyMap:
    """A validated map from a source skeleton to a target topology.

    Attributes
    ----------
    name:
        identifier, ``"<source>-to-<target>"`` unless the file names it.
    source:
        the source :class:`~srbp.topology.Topology` (its joint order is the default input
        layout of :meth:`apply`).
    target:
        the target :class:`~srbp.topology.Topology`; outputs follow its joint order.
    definition:
        per target joint (target order), the source joints whose mean it is (one or more).
    origin:
        where the map came from (``builtin:<name>``, a file path, ``identity`` or ``<dict>``).
    """

    name: str
    source: Topology
    target: Topology
    definition: tuple[tuple[str, ...], ...]
    origin: str = field(default="", compare=False)

    # ------------------------------------------------------------------ names
    @property
    def source_joints(self) -> tuple[str, ...]:
        """The source joints the map reads, in first-use order (a reader must provide them)."""
        seen: dict[str, None] = {}
        for srcs in self.definition:
            seen.update(dict.fromkeys(srcs))
        return tuple(seen)

    @property
    def is_identity(self) -> bool:
        """True when every target joint is the source joint of the same index."""
        return self.source.joints == self.target.joints and all(
            srcs == (j,) for srcs, j in zip(self.definition, self.target.joints, strict=True)
        )

    def to_dict(self) -> dict:
        """The YAML content of this map (target joints in target order)."""
        return {
            "name": self.name,
            "source": self.source.name,
            "target": self.target.name,
            "joints": {
                j: (s[0] if len(s) == 1 else list(s))
                for j, s in zip(self.target.joints, self.definition, strict=True)
            },
        }

    @property
    def digest(self) -> str:
        """Short content hash over the definition and both topologies' digests."""
        blob = json.dumps(
            [self.to_dict(), self.source.digest, self.target.digest], sort_keys=True
        ).encode()
        return hashlib.sha256(blob).hexdigest()[:12]

    # ------------------------------------------------------------------ indices
    def source_indices(
        self, joints: Sequence[str] | None = None, where: str = ""
    ) -> tuple[np.ndarray, np.ndarray]:
        """Gather indices and weights of the mean of each target joint.

        Parameters
        ----------
        joints:
            names along the joint axis of the input (default: the source topology's joints).
        where:
            prefix of the error message (e.g. the file being read).

        Returns
        -------
        index:
            ``(J_tgt, m)`` int64 positions on the input's joint axis; ``m`` is the largest
            number of source joints of one target joint (short rows repeat their first entry).
        weight:
            ``(J_tgt, m)`` float64, ``1 / n`` for the ``n`` real entries of a row, 0 for the
            repeated padding (so a NaN there only reaches rows that are NaN anyway).

        Raises :class:`~srbp.errors.ConfigError` naming every source joint missing from
        ``joints``.
        """
        names = tuple(self.source.joints if joints is None else (str(j) for j in joints))
        pos_of = {j: k for k, j in enumerate(names)}
        missing = [j for j in self.source_joints if j not in pos_of]
        if missing:
            prefix = f"{where}: " if where else ""
            raise ConfigError(
                f"{prefix}map {self.name} needs joint(s) {_names(missing)} "
                f"that the input lacks (it has {len(names)} joints)"
            )
        m = max(len(s) for s in self.definition)
        index = np.zeros((len(self.definition), m), dtype=np.int64)
        weight = np.zeros((len(self.definition), m), dtype=np.float64)
        for t, srcs in enumerate(self.definition):
            idx = [pos_of[s] for s in srcs]
            index[t] = idx + [idx[0]] * (m - len(idx))
            weight[t, : len(idx)] = 1.0 / len(idx)
        return index, weight

    # ------------------------------------------------------------------ apply
    def apply(
        self, pos: np.ndarray, joints: Sequence[str] | None = None, where: str = ""
    ) -> np.ndarray:
        """Positions on the target topology.

        Parameters
        ----------
        pos:
            ``(..., J_src, 3)`` joint positions (typically ``(T, P, J_src, 3)``), any unit; the
            joint axis is ordered as ``joints`` (default: the source topology's joints).
        joints:
            names along ``pos``'s joint axis; may hold more joints than the map reads.
        where:
            prefix of a missing-joint error (the file being read).

        Returns
        -------
        ``(..., J_tgt, 3)`` positions in the target topology's joint order, same unit, dtype
        of ``pos`` when floating (else float64). A target joint is NaN where any of its source
        joints is NaN (the mean is not taken over the remaining ones).
        """
        arr = np.asarray(pos)
        n_in = len(self.source.joints) if joints is None else len(joints)
        if arr.ndim < 2 or arr.shape[-1] != 3 or arr.shape[-2] != n_in:
            raise InputError(
                f"{where + ': ' if where else ''}positions must be (..., {n_in}, 3) for map "
                f"{self.name}, not {arr.shape}"
            )
        index, weight = self.source_indices(joints, where)
        dtype = arr.dtype if np.issubdtype(arr.dtype, np.floating) else np.float64
        gathered = arr[..., index, :].astype(np.float64, copy=False)  # (..., J_tgt, m, 3)
        out = np.einsum("...tmc,tm->...tc", gathered, weight)
        return out.astype(dtype, copy=False)


# ---------------------------------------------------------------------- building
def _topology(value: str | Path | Topology, base: Path | None, where: str, role: str) -> Topology:
    if isinstance(value, Topology):
        return value
    key = str(value)
    if key not in builtin_names() and base is not None and not Path(key).is_absolute():
        candidate = base / key
        if candidate.is_file():
            key = str(candidate)
    try:
        return load_topology(key)
    except TopologyError as exc:
        raise ConfigError(f"{where}: {role} topology: {exc}") from None


def map_from_dict(
    data: Mapping,
    source: str | Path | Topology | None = None,
    origin: str = "<dict>",
    base: Path | None = None,
) -> TopologyMap:
    """Build and validate a map from its YAML content.

    ``source`` (a topology, its name or file) overrides or supplies the ``source`` key;
    ``base`` is the folder relative topology file names are resolved against. Every problem is
    a one-line :class:`~srbp.errors.ConfigError` starting with ``origin``.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{origin}: a topology map must be a mapping with keys source, "
                          f"target and joints")
    unknown = set(data) - {"name", "source", "target", "joints"}
    if unknown:
        raise ConfigError(f"{origin}: unknown key(s) {_names(sorted(unknown))} in a topology map "
                          f"(it takes name, source, target, joints)")
    src_value = source if source is not None else data.get("source")
    if src_value is None:
        raise ConfigError(f"{origin}: the map names no source topology (key 'source')")
    if "target" not in data:
        raise ConfigError(f"{origin}: the map names no target topology (key 'target')")
    src = _topology(src_value, base, origin, "source")
    if source is not None and data.get("source") is not None:
        named = _topology(data["source"], base, origin, "source")
        if named.digest != src.digest:
            raise ConfigError(
                f"{origin}: the map is written for source topology {named.name!r}, "
                f"not for {src.name!r}"
            )
    tgt = _topology(data["target"], base, origin, "target")
    joints = data.get("joints")
    if not isinstance(joints, Mapping) or not joints:
        raise ConfigError(f"{origin}: 'joints' must map every target joint to a source joint "
                          f"or a list of them")
    extra = [str(j) for j in joints if str(j) not in tgt.joints]
    if extra:
        raise ConfigError(f"{origin}: target topology {tgt.name} has no joint(s) {_names(extra)}")
    undefined = [j for j in tgt.joints if j not in {str(k) for k in joints}]
    if undefined:
        raise ConfigError(
            f"{origin}: target joint(s) {_names(undefined)} of {tgt.name} are not defined"
        )
    by_name = {str(k): v for k, v in joints.items()}
    definition: list[tuple[str, ...]] = []
    unknown_src: list[str] = []
    for j in tgt.joints:
        value = by_name[j]
        if isinstance(value, str) and value:
            srcs: tuple[str, ...] = (value,)
        elif isinstance(value, list | tuple) and value and all(isinstance(s, str) for s in value):
            srcs = tuple(value)
        else:
            raise ConfigError(
                f"{origin}: target joint {j!r} must be a source joint name or a non-empty list "
                f"of them, not {value!r}"
            )
        if len(set(srcs)) != len(srcs):
            raise ConfigError(f"{origin}: target joint {j!r} names a source joint twice: "
                              f"{list(srcs)}")
        unknown_src += [s for s in srcs if s not in src.joints and s not in unknown_src]
        definition.append(srcs)
    if unknown_src:
        raise ConfigError(
            f"{origin}: source topology {src.name} has no joint(s) {_names(unknown_src)}"
        )
    name = str(data.get("name") or f"{src.name}-to-{tgt.name}")
    return TopologyMap(name=name, source=src, target=tgt, definition=tuple(definition),
                       origin=origin)


def identity_map(topology: Topology) -> TopologyMap:
    """The map of a topology onto itself (every joint is its own source)."""
    return TopologyMap(
        name=f"{topology.name}-to-{topology.name}",
        source=topology,
        target=topology,
        definition=tuple((j,) for j in topology.joints),
        origin="identity",
    )


def builtin_map_names() -> list[str]:
    """Names ``"<source>-to-<target>"`` of the maps shipped with the package."""
    folder = resources.files("srbp") / MAPS_FOLDER
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def _builtin_map(name: str, source: Topology | None) -> TopologyMap:
    text = (resources.files("srbp") / MAPS_FOLDER / f"{name}.yaml").read_text()
    return map_from_dict(parse_yaml(text, f"builtin:{name}"), source=source,
                         origin=f"builtin:{name}")


def load_map(
    source: str | Path | Topology, target: str | Path | Topology | Mapping
) -> TopologyMap:
    """The map from topology ``source`` to ``target``.

    Parameters
    ----------
    source:
        the dataset's topology: a :class:`~srbp.topology.Topology`, a built-in name
        (``"cmu31_mb"``) or a topology YAML file.
    target:
        what ``datasets.<name>.map_to`` says: a topology (name, file or object; the built-in
        map ``<source>-to-<target>`` is used, or the identity when both are the same topology),
        a map YAML file (whose ``source`` must be ``source``), or a map's content as a mapping.

    Raises
    ------
    ConfigError
        one line naming the problem: no built-in map between the two, an unreadable file, or a
        map that leaves target joints undefined or names joints the topologies lack.
    """
    src = _topology(source, None, "map_to", "source")
    if isinstance(target, Mapping):
        return map_from_dict(target, source=src, origin=f"map_to of {src.name}")
    if isinstance(target, Topology):
        tgt = target
    else:
        key = str(target)
        path = Path(key)
        if key not in builtin_names() and path.exists() and not path.is_dir():
            data = load_yaml(path, "topology map")  # strict; names the file and line
            if not (isinstance(data, Mapping) and "bones" in data):  # not a topology: a map
                return map_from_dict(data, source=src, origin=str(path), base=path.parent)
        tgt = _topology(key, None, "map_to", "target")
    if tgt.digest == src.digest:
        return identity_map(src)
    name = f"{src.name}-to-{tgt.name}"
    if name in builtin_map_names():
        m = _builtin_map(name, src)
        if m.target.digest != tgt.digest:
            raise ConfigError(f"map_to: built-in map {name} is for the built-in {tgt.name}, "
                              f"not for the topology of that name in {tgt.source}")
        return m
    known = ", ".join(builtin_map_names()) or "none"
    raise ConfigError(
        f"map_to: no map from topology {src.name} to {tgt.name} (built-in maps: {known}); "
        f"write one as YAML (source, target, joints) and name its file in map_to"
    )
