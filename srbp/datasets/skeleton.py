"""A dataset's skeleton settings: its topology, the map to another one and the output frame rate.

Three optional keys of a dataset entry (``datasets.<name>``) that any reader of captures honours
in the same way::

    datasets:
      cmu:
        kind: bvh
        topology: cmu31_mb        # the skeleton of the files (built-in name or YAML file)
        map_to: kinect15          # express it on kinect15 (built-in map), or a map file
        fps_out: 15               # resample to 15 fps (linear interpolation over time)
        max_gap_s: 0.2            # ... between samples at most 0.2 s apart (else NaN frames)

:meth:`SkeletonSettings.from_options` validates them (one :class:`~srbp.errors.ConfigError` line
naming the dataset and the key); :meth:`SkeletonSettings.apply` turns a capture read on the
source skeleton into the one that is written: mapped first (the mean of source joints is taken
at the source's own frame times), then resampled. The frames file is written with
:attr:`SkeletonSettings.output_topology`.

Reader API (what ``kind: bvh`` and ``kind: table`` call)::

    skel = SkeletonSettings.from_options(spec.name, spec.options, default_topology="cmu31_mb")
    joints = skel.topology.joints           # the joints to read from the source, in this order
    cap = Capture(..., positions=pos_on_skel_topology, ...)
    cap = skel.apply(cap, where=str(path))  # mapped to output_topology, resampled to fps_out
    write_frames(caps, out, skel.output_topology)

``skel.required_joints`` are the source joints the output needs (all of the topology's without
``map_to``, only those the map reads with it): a reader may check a file against them and name
the missing ones (``skel.check_joints(file_joints, where)``).

A reader whose files name their joints (BVH) may leave ``topology`` out when ``map_to`` is set:
:func:`recognise_topology` then picks the skeleton of each file among the built-in topologies
(the one from which the file can be read: its output joints, or with ``map_to`` the joints its
map reads, are all among the file's joint names); none or more than one is an error naming
the candidates.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from srbp.errors import ConfigError, TopologyError
from srbp.frames import Capture
from srbp.resample import resample_capture
from srbp.topology import Topology, builtin_names
from srbp.topology import load as load_topology
from srbp.topology_map import TopologyMap, load_map


@dataclass(frozen=True)
class SkeletonSettings:
    """Validated ``topology``, ``map_to`` and ``fps_out`` of one dataset.

    Attributes
    ----------
    dataset:
        the dataset's name (for messages).
    topology:
        the skeleton the source files are read on.
    map:
        the map to the output skeleton, or ``None`` (output = ``topology``).
    fps_out:
        output frame rate, frames per second, or ``None`` (keep the source's frames).
    max_gap_s:
        resampling interpolates only between present samples at most this many seconds apart
        (:func:`srbp.resample.resample_positions`); ``None``: between the two bracketing
        samples whatever their distance in time.
    """

    dataset: str
    topology: Topology
    map: TopologyMap | None = None
    fps_out: float | None = None
    max_gap_s: float | None = None

    @classmethod
    def from_options(
        cls,
        dataset: str,
        options: Mapping[str, Any],
        default_topology: str | Path | Topology = "kinect15",
    ) -> SkeletonSettings:
        """Read ``topology`` (default ``default_topology``), ``map_to``, ``fps_out`` and
        ``max_gap_s`` from a dataset entry; other keys are ignored. Raises a one-line
        ``ConfigError``."""
        where = f"dataset {dataset!r}"
        value = options.get("topology") or default_topology
        try:
            topo = value if isinstance(value, Topology) else load_topology(value)
        except TopologyError as exc:
            raise ConfigError(f"{where}: topology: {exc}") from None
        m = None
        target = options.get("map_to")
        if target is not None:
            try:
                m = load_map(topo, target)
            except ConfigError as exc:
                msg = str(exc)
                msg = msg if msg.startswith("map_to: ") else f"map_to: {msg}"
                raise ConfigError(f"{where}: {msg}") from None
            if m.is_identity:
                m = None
        fps = options.get("fps_out")
        if fps is not None:
            if isinstance(fps, bool) or not isinstance(fps, int | float) or not (
                np.isfinite(fps) and fps > 0
            ):
                raise ConfigError(f"{where}: fps_out must be a number of frames per second "
                                  f"> 0, not {fps!r}")
            fps = float(fps)
        gap = options.get("max_gap_s")
        if gap is not None:
            if isinstance(gap, bool) or not isinstance(gap, int | float) or not (
                np.isfinite(gap) and gap >= 0
            ):
                raise ConfigError(f"{where}: max_gap_s must be a number of seconds >= 0, not "
                                  f"{gap!r}")
            if fps is None:
                raise ConfigError(f"{where}: max_gap_s applies to resampling; set fps_out too")
            gap = float(gap)
        return cls(dataset=dataset, topology=topo, map=m, fps_out=fps, max_gap_s=gap)

    @property
    def output_topology(self) -> Topology:
        """The topology of the written frames: the map's target, else :attr:`topology`."""
        return self.map.target if self.map is not None else self.topology

    @property
    def required_joints(self) -> tuple[str, ...]:
        """Source joints the output needs (topology order)."""
        if self.map is None:
            return self.topology.joints
        need = set(self.map.source_joints)
        return tuple(j for j in self.topology.joints if j in need)

    def check_joints(self, joints: Sequence[str], where: str) -> None:
        """Raise ``ConfigError`` ``"<where>: lacks joint(s) 'x', 'y' that ... needs"`` when
        ``joints`` (e.g. a file's) miss any of :attr:`required_joints`."""
        have = set(joints)
        missing = [j for j in self.required_joints if j not in have]
        if missing:
            needs = f"map {self.map.name}" if self.map is not None else \
                f"topology {self.topology.name}"
            shown = ", ".join(repr(j) for j in missing[:12])
            more = f" and {len(missing) - 12} more" if len(missing) > 12 else ""
            raise ConfigError(f"{where}: lacks joint(s) {shown}{more} that {needs} of dataset "
                              f"{self.dataset!r} needs")

    def apply(
        self, capture: Capture, joints: Sequence[str] | None = None, where: str = ""
    ) -> Capture:
        """``capture`` on :attr:`output_topology` at :attr:`fps_out`.

        Parameters
        ----------
        capture:
            positions ``(T, P, J, 3)`` in metres on :attr:`topology` (or with the joint axis
            named by ``joints``, which may hold more joints).
        joints:
            names along the capture's joint axis; default :attr:`topology`'s joints.
        where:
            prefix of a missing-joint error (the source file).

        Returns a new :class:`~srbp.frames.Capture` (the input is not changed); without
        ``map_to`` and ``fps_out`` the capture itself, reordered to the topology when
        ``joints`` is given.
        """
        out = capture
        if self.map is not None:
            out = replace(out, positions=self.map.apply(out.positions, joints, where),
                          repairs=list(out.repairs))
        elif joints is not None and tuple(joints) != self.topology.joints:
            pos_of = {j: k for k, j in enumerate(joints)}
            self.check_joints(list(joints), where or capture.sequence_id)
            idx = [pos_of[j] for j in self.topology.joints]
            out = replace(out, positions=out.positions[:, :, idx], repairs=list(out.repairs))
        if self.fps_out is not None:
            out = resample_capture(out, self.fps_out, self.max_gap_s)
        return out

    def to_dict(self) -> dict[str, Any]:
        """What the frames metadata records: names of both topologies, the map and fps_out."""
        return {
            "source_topology": self.topology.name,
            "map": self.map.to_dict() if self.map is not None else None,
            "fps_out": self.fps_out,
            "max_gap_s": self.max_gap_s,
        }


@cache
def _builtin_skeleton(dataset: str, name: str, map_to: str | None) -> SkeletonSettings | None:
    """The skeleton settings of built-in topology ``name`` with ``map_to``; ``None`` when no
    map leads from it to ``map_to``."""
    try:
        return SkeletonSettings.from_options(dataset, {"topology": name, "map_to": map_to})
    except ConfigError:
        return None


def recognise_topology(dataset: str, joints: Iterable[str], map_to: str | None
                       ) -> SkeletonSettings:
    """The skeleton settings of a file whose joints are named ``joints`` (``topology`` not
    given): the one built-in topology from which it can be read with ``map_to`` (every joint
    of :attr:`SkeletonSettings.required_joints` among ``joints``).

    Raises :class:`TopologyError` (one line, without the file: the reader adds it) when none
    or more than one fits.
    """
    have = set(joints)
    fits = [s for s in (_builtin_skeleton(dataset, n, map_to) for n in builtin_names())
            if s is not None and set(s.required_joints) <= have]
    if len(fits) == 1:
        return fits[0]
    target = f" and mapped to {map_to}" if map_to is not None else ""
    if not fits:
        raise TopologyError(f"its joints fit no built-in topology that can be read{target} "
                            f"({', '.join(builtin_names())}); set topology")
    names = ", ".join(s.topology.name for s in fits)
    raise TopologyError(f"its joints fit several built-in topologies ({names}); name one in "
                        "topology")


def recognised_output(dataset: str, map_to: str) -> Topology:
    """The topology of the frames when the files' skeleton is recognised (``topology`` not
    given): ``map_to``'s target, which every built-in topology that maps to it must share."""
    outs = {s.output_topology.digest: s.output_topology for s in
            (_builtin_skeleton(dataset, n, map_to) for n in builtin_names()) if s is not None}
    if len(outs) != 1:
        raise ConfigError(f"dataset {dataset!r}: map_to {map_to}: "
                          f"{'no' if not outs else 'more than one'} built-in topology maps to "
                          "it; set topology (the files' skeleton)")
    return next(iter(outs.values()))
