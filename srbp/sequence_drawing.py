"""Drawing a sequence's skeletons: a strip of key poses (PNG) or an animation (GIF).

:func:`show` finds a sequence by its id in a results folder's frames
(:meth:`srbp.layout.Layout.frames`: ``<results>/frames/<dataset>/<group>.parquet``) or in a
given frames file, and draws it: each person in its own colour (:data:`PERSON_COLOURS`),
optionally with the SRBP mesh edges that join different people (:func:`mesh_edges`), on
3D axes in metres with the vertical axis up. The camera (:func:`view_angles`) is by default
perpendicular to the line joining the people's mean root positions over the sequence, so
that partners stand side by side rather than one behind the other; ``front``, ``side``,
``top`` or an explicit ``AZIMUTH,ELEVATION`` (degrees, matplotlib's convention on the drawn
axes) override it. Drawn with matplotlib only (Agg backend, Pillow for the GIF), at a fixed
size: :data:`STRIP_POSE_PX` per pose of a strip, :data:`GIF_PX` for an animation. ``srbp
show`` is :mod:`srbp.show`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from srbp.errors import ConfigError
from srbp.features.points import sample_points
from srbp.features.relations import tetrahedralise
from srbp.frames import read_captures
from srbp.io.parquet import read_metadata
from srbp.layout import Layout
from srbp.topology import from_dict

#: Pixel size of one pose of a strip (width, height) and of an animation frame.
STRIP_POSE_PX = (320, 380)
GIF_PX = (520, 520)
#: Camera elevation (degrees) of the automatic and the named side views.
ELEVATION = 15.0
#: Named views: (azimuth, elevation) in degrees on the drawn axes (x, depth, up).
VIEWS: dict[str, tuple[float, float]] = {"front": (-90.0, ELEVATION), "side": (0.0, ELEVATION),
                                         "top": (-90.0, 90.0)}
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
    path = Path(Layout(str(results)).frames(parts[0], parts[1]))
    if not path.is_file():
        raise ConfigError(f"{path}: no such frames file for {sequence_id} (run the workflow, or "
                          "give --results or --frames)")
    return path


def load_sequence(sequence_id: str, path: str | Path):
    """The :class:`~srbp.frames.Capture` of ``sequence_id`` in the frames file ``path``."""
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


def partner_direction(positions: np.ndarray, topology) -> np.ndarray | None:
    """Unit horizontal direction (2,) on the drawn axes (x, depth) from the first person's
    mean root position over the sequence to the second's; None for one person or people
    standing at one place. ``positions`` (T, P, J, 3) metres."""
    if positions.shape[1] < 2:
        return None
    roots = to_plot(positions[:, :2][:, :, topology.root_index].mean(axis=2), topology)
    mean = np.nanmean(roots, axis=0)  # (2 people, 3)
    u = mean[1, :2] - mean[0, :2]
    norm = float(np.hypot(*u))
    return None if not np.isfinite(norm) or norm < 1e-6 else u / norm


def view_angles(view: str, positions: np.ndarray, topology) -> tuple[float, float]:
    """``(azimuth, elevation)`` in degrees of ``view``: ``auto`` (perpendicular to
    :func:`partner_direction`, else ``front``), a name of :data:`VIEWS`, or ``AZ,EL``."""
    if view == "auto":
        u = partner_direction(positions, topology)
        if u is None:
            return VIEWS["front"]
        az = float(np.degrees(np.arctan2(u[1], u[0]))) - 90.0
        # of the two perpendicular sides, the one facing the coordinate origin (a depth
        # camera's position; for motion capture, the studio's centre)
        pts = to_plot(positions, topology)[..., :2].reshape(-1, 2)
        centre = np.nanmean(pts, axis=0)
        look = np.array([np.cos(np.radians(az)), np.sin(np.radians(az))])
        if float(look @ -centre) < 0.0:
            az += 180.0
        return (az + 180.0) % 360.0 - 180.0, ELEVATION
    if view in VIEWS:
        return VIEWS[view]
    try:
        az, el = (float(x) for x in view.split(","))
    except ValueError:
        raise ConfigError(f"--view {view!r}: expected auto, {', '.join(VIEWS)} or "
                          "AZIMUTH,ELEVATION in degrees (e.g. -60,20)") from None
    if not (np.isfinite(az) and -90.0 <= el <= 90.0):
        raise ConfigError(f"--view {view!r}: the elevation must lie in -90..90 degrees")
    return az, el


def axis_names(topology) -> tuple[str, str, str]:
    """Labels of the drawn axes: the world coordinates they show, in metres."""
    up = topology.vertical_axis
    rest = [a for a in range(3) if a != up]
    names = "xyz"
    sign = "" if topology.vertical_sign > 0 else "-"
    return (f"{names[rest[0]]} (m)", f"{names[rest[1]]} (m)", f"{sign}{names[up]} up (m)")


def to_plot(xyz: np.ndarray, topology) -> np.ndarray:
    """World coordinates -> matplotlib's 3D axes (x, depth, up): the vertical axis last."""
    up = topology.vertical_axis
    rest = [a for a in range(3) if a != up]
    out = xyz[..., [rest[0], rest[1], up]].astype(np.float64)
    out[..., 2] *= topology.vertical_sign
    return out


class _Scene:
    """Fixed limits and drawing of one capture's frames on 3D axes."""

    def __init__(self, capture, topology, mesh: bool, step: float, view: str = "auto"
                 ) -> None:
        self.cap, self.top, self.mesh, self.step = capture, topology, mesh, step
        self.angles = view_angles(view, capture.positions, topology)
        self.names = axis_names(topology)
        pts = to_plot(capture.positions, topology)
        finite = pts[np.isfinite(pts).all(axis=-1)]
        if len(finite) == 0:
            raise ConfigError(f"{capture.sequence_id}: no finite joint position to draw")
        lo, hi = finite.min(axis=0), finite.max(axis=0)
        centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.5) * 1.05
        self.limits = [(c - half, c + half) for c in centre]
        self.bones = [(topology.joint_index(p), topology.joint_index(c))
                      for p, c in topology.bones]

    def draw(self, ax, t: int, title: str) -> None:
        from matplotlib.ticker import MaxNLocator

        ax.cla()
        pos = self.cap.positions[t]
        pts = to_plot(pos, self.top)
        if self.mesh and np.isfinite(pos).all():
            for a, b in to_plot(mesh_edges(pos, self.top, self.step), self.top):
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
        ax.view_init(elev=self.angles[1], azim=self.angles[0])
        for axis, name in zip((ax.xaxis, ax.yaxis, ax.zaxis), self.names, strict=True):
            axis.set_major_locator(MaxNLocator(3))
            axis.set_label_text(name, fontsize=7)
            axis.labelpad = -4
        ax.tick_params(labelsize=6, pad=-2)
        ax.set_title(title, fontsize=10)

    def caption(self, t: int) -> str:
        seconds = (self.cap.source_frames[t] - self.cap.source_frames[0]) / self.cap.fps
        return f"frame {t} ({seconds:.2f} s)"


def draw_strip(capture, topology, out: str | Path, n_poses: int = 6, mesh: bool = False,
               step: float = 0.09, view: str = "auto") -> Path:
    """PNG strip of key poses of ``capture``: ``n`` poses of :data:`STRIP_POSE_PX` pixels,
    seen from ``view`` (:func:`view_angles`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frames = key_frames(len(capture.positions), n_poses)
    w, h = STRIP_POSE_PX
    fig = plt.figure(figsize=(w * len(frames) / _DPI, h / _DPI), dpi=_DPI)
    scene = _Scene(capture, topology, mesh, step, view)
    for k, t in enumerate(frames):
        ax = fig.add_subplot(1, len(frames), k + 1, projection="3d")
        scene.draw(ax, t, scene.caption(t))
    fig.suptitle(_title(capture, mesh), fontsize=11)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.04, top=0.86, wspace=0.1)
    return _save(fig, out)


def draw_animation(capture, topology, out: str | Path, every: int = 1, mesh: bool = False,
                   step: float = 0.09, view: str = "auto") -> Path:
    """GIF animation of ``capture`` (every ``every``-th frame, at its frame rate) of
    :data:`GIF_PX` pixels, seen from ``view`` (:func:`view_angles`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    frames = list(range(0, len(capture.positions), max(1, every)))
    w, h = GIF_PX
    fig = plt.figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
    ax = fig.add_subplot(projection="3d")
    scene = _Scene(capture, topology, mesh, step, view)
    fig.suptitle(_title(capture, mesh), fontsize=10)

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
         mesh: bool = False, step: float = 0.09, view: str = "auto") -> Path:
    """Draw ``sequence_id`` to ``out`` (``.png``: key-pose strip; ``.gif``: animation) seen
    from ``view`` (:func:`view_angles`)."""
    out = Path(out) if out is not None else default_out(sequence_id)
    if out.suffix.lower() not in (".png", ".gif"):
        raise ConfigError(f"--out {out}: must end in .png (key poses) or .gif (animation)")
    path = Path(frames) if frames is not None else frames_file(sequence_id, results)
    capture = load_sequence(sequence_id, path)
    topology = from_dict(read_metadata(path)["topology"], source=f"{path}:metadata")
    if out.suffix.lower() == ".gif":
        return draw_animation(capture, topology, out, every=every, mesh=mesh, step=step,
                              view=view)
    return draw_strip(capture, topology, out, n_poses=n_poses, mesh=mesh, step=step, view=view)
