"""``srbp show``: look at a sequence, the skeletons of all its people over time.

    srbp show sbu/s01s02/06/001                      # -> show_sbu_s01s02_06_001.png
    srbp show synthetic/p01p02/08/001 --results results --out punch.gif --mesh

The sequence is found by its id (``<dataset>/<group>/<class folder>/<sequence folder>``) in
``<results>/frames/<dataset>/<group>.parquet`` (or in ``--frames FILE``). A ``.png`` output is
a strip of ``--poses`` key poses (evenly spaced frames, first and last included), a ``.gif``
output an animation of every ``--every``-th frame at the capture's frame rate. Each person has
its own colour; ``--mesh`` also draws the SRBP mesh edges that join different people (the
inter-person edges of the frame's Delaunay mesh of feature points, ``--step`` apart, the
relations SRBP sums). Drawn with matplotlib only (Agg backend, Pillow for the GIF), at a fixed
size: ``--poses`` x 240 by 300 pixels for a strip, 400 x 400 for an animation.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from srbp.errors import ConfigError

log = logging.getLogger(__name__)

#: Pixel size of one pose of a strip (width, height) and of an animation frame.
STRIP_POSE_PX = (240, 300)
GIF_PX = (400, 400)
_DPI = 100
#: Colours of persons A, B, ... (cycled), and of the mesh edges between them.
PERSON_COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange")
MESH_COLOUR = "0.55"


def frames_file(sequence_id: str, results: str | Path) -> Path:
    """The frames Parquet file holding ``sequence_id`` under ``results``.

    ``<results>/frames/<dataset>/<group>.parquet`` from the id's first two parts; raises
    :class:`ConfigError` (naming what was looked for) when it does not exist.
    """
    parts = sequence_id.split("/")
    if len(parts) < 3:
        raise ConfigError(f"{sequence_id!r} is not a sequence id "
                          "(<dataset>/<group>/<class folder>/<sequence folder>)")
    path = Path(results) / "frames" / parts[0] / f"{parts[1]}.parquet"
    if not path.is_file():
        raise ConfigError(f"{path}: no such frames file for {sequence_id} (run the workflow, or "
                          "give --results or --frames)")
    return path


def load_sequence(sequence_id: str, path: str | Path):
    """The :class:`~srbp.frames.Capture` of ``sequence_id`` in the frames file ``path``."""
    from srbp.frames import read_captures

    ids = []
    for cap in read_captures(path):
        if cap.sequence_id == sequence_id:
            return cap
        ids.append(cap.sequence_id)
    near = ", ".join(ids[:3]) + (", ..." if len(ids) > 3 else "")
    raise ConfigError(f"{path}: no sequence {sequence_id} (it holds {len(ids)}: {near})")


def key_frames(n_frames: int, n_poses: int) -> list[int]:
    """``n_poses`` evenly spaced frame indices of ``0..n_frames-1``, first and last included."""
    if n_frames < 1:
        return []
    n = max(1, min(n_poses, n_frames))
    return sorted({int(x) for x in np.rint(np.linspace(0, n_frames - 1, n))})


def mesh_edges(pos: np.ndarray, topology, step: float = 0.09) -> np.ndarray:
    """``(E, 2, 3)`` end points of the mesh edges of one frame that join different people.

    ``pos``: ``(P, J, 3)`` positions of the frame, metres. The mesh is the one SRBP uses
    (:func:`srbp.features.relations.tetrahedralise` of the feature points); empty when the
    frame cannot be tetrahedralised.
    """
    from srbp.features.points import sample_points
    from srbp.features.relations import tetrahedralise

    fp = sample_points(pos[None], topology, step)
    points = fp.points
    simp, _ = tetrahedralise(points)
    if simp is None or len(points) == 0:
        return np.zeros((0, 2, 3))
    s = np.sort(simp, axis=1)
    pairs = np.unique(np.concatenate([s[:, [a, b]] for a in range(4) for b in range(a + 1, 4)]),
                      axis=0)
    person = fp.bone // topology.n_bones
    across = person[pairs[:, 0]] != person[pairs[:, 1]]
    return points[pairs[across]]


def _to_plot(xyz: np.ndarray, topology) -> np.ndarray:
    """World coordinates -> matplotlib's 3D axes (x, depth, up): the vertical axis last."""
    up = topology.vertical_axis
    rest = [a for a in range(3) if a != up]
    out = xyz[..., [rest[0], rest[1], up]].astype(np.float64)
    out[..., 2] *= topology.vertical_sign
    return out


class _Scene:
    """Fixed limits and drawing of one capture's frames on 3D axes."""

    def __init__(self, capture, topology, mesh: bool, step: float) -> None:
        self.cap, self.top, self.mesh, self.step = capture, topology, mesh, step
        pts = _to_plot(capture.positions, topology)
        finite = pts[np.isfinite(pts).all(axis=-1)]
        if len(finite) == 0:
            raise ConfigError(f"{capture.sequence_id}: no finite joint position to draw")
        lo, hi = finite.min(axis=0), finite.max(axis=0)
        centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.5) * 1.05
        self.limits = [(c - half, c + half) for c in centre]
        self.bones = [(topology.joint_index(p), topology.joint_index(c))
                      for p, c in topology.bones]

    def draw(self, ax, t: int, title: str) -> None:
        ax.cla()
        pos = self.cap.positions[t]
        pts = _to_plot(pos, self.top)
        if self.mesh and np.isfinite(pos).all():
            for a, b in _to_plot(mesh_edges(pos, self.top, self.step), self.top):
                ax.plot(*zip(a, b, strict=True), color=MESH_COLOUR, lw=0.4, alpha=0.6)
        for p in range(pts.shape[0]):
            colour = PERSON_COLOURS[p % len(PERSON_COLOURS)]
            for i, j in self.bones:
                ax.plot(*zip(pts[p, i], pts[p, j], strict=True), color=colour, lw=2)
            ax.scatter(*pts[p].T, color=colour, s=6)
        for set_lim, lim in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), self.limits,
                                strict=True):
            set_lim(*lim)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=15, azim=-70)
        ax.set_xticklabels([])
        ax.set_yticklabels([])
        ax.set_zticklabels([])
        ax.set_title(title, fontsize=8)

    def caption(self, t: int) -> str:
        seconds = (self.cap.source_frames[t] - self.cap.source_frames[0]) / self.cap.fps
        return f"frame {t} ({seconds:.2f} s)"


def draw_strip(capture, topology, out: str | Path, n_poses: int = 6, mesh: bool = False,
               step: float = 0.09) -> Path:
    """PNG strip of key poses of ``capture``: ``n`` poses, ``n * 240`` x 300 pixels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frames = key_frames(len(capture.positions), n_poses)
    w, h = STRIP_POSE_PX
    fig = plt.figure(figsize=(w * len(frames) / _DPI, h / _DPI), dpi=_DPI)
    scene = _Scene(capture, topology, mesh, step)
    for k, t in enumerate(frames):
        ax = fig.add_subplot(1, len(frames), k + 1, projection="3d")
        scene.draw(ax, t, scene.caption(t))
    fig.suptitle(_title(capture, mesh), fontsize=9)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.88, wspace=0)
    return _save(fig, out)


def draw_animation(capture, topology, out: str | Path, every: int = 1, mesh: bool = False,
                   step: float = 0.09) -> Path:
    """GIF animation of ``capture`` (every ``every``-th frame, at its frame rate), 400 x 400."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    frames = list(range(0, len(capture.positions), max(1, every)))
    w, h = GIF_PX
    fig = plt.figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
    ax = fig.add_subplot(projection="3d")
    scene = _Scene(capture, topology, mesh, step)
    fig.suptitle(_title(capture, mesh), fontsize=8)

    def update(t: int):
        scene.draw(ax, t, scene.caption(t))
        return []

    fps = max(1.0, capture.fps / max(1, every)) if np.isfinite(capture.fps) else 15.0
    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp.gif")
    anim.save(tmp, writer=PillowWriter(fps=fps), dpi=_DPI)
    plt.close(fig)
    tmp.replace(out)
    return out


def _title(capture, mesh: bool) -> str:
    people = ", ".join(f"{p} {c.split(':')[-1]}" for p, c in
                       zip(capture.persons, PERSON_COLOURS, strict=False))
    extra = "; grey: SRBP mesh edges between people" if mesh else ""
    return f"{capture.sequence_id} ({capture.label}); {people}{extra}"


def _save(fig, out: str | Path) -> Path:
    import matplotlib.pyplot as plt

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(tmp, dpi=_DPI)
    plt.close(fig)
    tmp.replace(out)
    return out


def default_out(sequence_id: str) -> Path:
    """``show_<id with / as _>.png`` in the current folder."""
    return Path(f"show_{sequence_id.replace('/', '_')}.png")


def show(sequence_id: str, out: str | Path | None = None, results: str | Path = "results",
         frames: str | Path | None = None, n_poses: int = 6, every: int = 1,
         mesh: bool = False, step: float = 0.09) -> Path:
    """Draw ``sequence_id`` to ``out`` (``.png``: key-pose strip; ``.gif``: animation)."""
    from srbp.io.parquet import read_metadata
    from srbp.topology import from_dict

    out = Path(out) if out is not None else default_out(sequence_id)
    if out.suffix.lower() not in (".png", ".gif"):
        raise ConfigError(f"--out {out}: must end in .png (key poses) or .gif (animation)")
    path = Path(frames) if frames is not None else frames_file(sequence_id, results)
    capture = load_sequence(sequence_id, path)
    topology = from_dict(read_metadata(path)["topology"], source=f"{path}:metadata")
    if out.suffix.lower() == ".gif":
        return draw_animation(capture, topology, out, every=every, mesh=mesh, step=step)
    return draw_strip(capture, topology, out, n_poses=n_poses, mesh=mesh, step=step)


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``show`` subcommand to an ``argparse`` subparsers object."""
    from srbp.cliutil import subcommand

    p = subcommand(subparsers, "show", "draw a sequence's skeletons (key poses PNG or GIF)",
                   __doc__)
    p.add_argument("sequence_id", help="e.g. sbu/s01s02/06/001 (see the index's sequence_id)")
    p.add_argument("--results", default="results", help="results folder (default results)")
    p.add_argument("--frames", help="frames Parquet file holding the sequence (instead)")
    p.add_argument("--out", help="output .png (key poses) or .gif (animation); default "
                   "show_<id>.png")
    p.add_argument("--poses", type=int, default=6, help="key poses of a PNG strip (6)")
    p.add_argument("--every", type=int, default=1, help="GIF: draw every n-th frame (1)")
    p.add_argument("--mesh", action="store_true",
                   help="also draw the SRBP mesh edges between people")
    p.add_argument("--step", type=float, default=0.09,
                   help="feature-point spacing of the mesh, metres (0.09)")
    return p


def run(args: argparse.Namespace) -> int:
    """Execute ``srbp show``; prints the written file."""
    if args.poses < 1 or args.every < 1:
        raise ConfigError("--poses and --every must be >= 1")
    out = show(args.sequence_id, args.out, args.results, args.frames, n_poses=args.poses,
               every=args.every, mesh=args.mesh, step=args.step)
    print(out)
    return 0

