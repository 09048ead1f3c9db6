"""``srbp query --plot``: the query's representative pose, its nearest neighbours', the alignment.

Representative pose = the temporal middle frame (frame ``(T - 1) // 2``, as Figure 3 uses),
drawn as the skeletons' bones projected on the vertical plane through the line joining the two
people (metres, the vertical axis up, :func:`project_pose`), one colour per person, every pose
panel at the same scale (one width and height in metres for all). The alignment panel shows
the local DTW costs of the query against its nearest neighbour (first representation, in the
person ordering that matched) with the optimal warping path (:func:`warping_path`, the same
DTW definition and window as the search).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from srbp.errors import ConfigError
from srbp.frames import read_captures
from srbp.io.atomic import atomic_target
from srbp.layout import Layout
from srbp.sequence_drawing import partner_direction, to_plot

#: neighbours drawn beside the query
N_POSES = 3


def warping_path(a: np.ndarray, b: np.ndarray, window: int | None = None
                 ) -> tuple[list[tuple[int, int]], np.ndarray]:
    """Optimal DTW path between ``a`` (T_a, d) and ``b`` (T_b, d) and the local costs
    (T_a, T_b) (squared Euclidean); window in dtaidistance's convention (None: no band)."""
    ta, tb = len(a), len(b)
    cost = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
    acc = np.full((ta + 1, tb + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(ta):
        if window:
            lo = max(0, i - max(0, ta - tb) - window + 1)
            hi = min(tb - 1, i + max(0, tb - ta) + window - 1)
        else:
            lo, hi = 0, tb - 1
        for j in range(lo, hi + 1):
            acc[i + 1, j + 1] = cost[i, j] + min(acc[i, j], acc[i, j + 1], acc[i + 1, j])
    i, j, path = ta, tb, [(ta - 1, tb - 1)]
    while (i, j) != (1, 1):
        steps = [(acc[i - 1, j - 1], i - 1, j - 1), (acc[i - 1, j], i - 1, j),
                 (acc[i, j - 1], i, j - 1)]
        _, i, j = min(steps, key=lambda s: s[0])
        path.append((i - 1, j - 1))
    return path[::-1], cost


def _frames_file(results: Path, dataset: str, stored: str) -> Path:
    """A library frames file as the index records it: as written, relative to the folder
    holding ``results``, or the same group's file under ``results``."""
    group = Path(stored).name.removesuffix(".parquet")
    for p in (Path(stored), results.parent / stored,
              Path(Layout(str(results)).frames(dataset, group))):
        if p.exists():
            return p
    raise ConfigError(f"frames file {stored} of the library not found")


def _middle_pose(positions: np.ndarray) -> np.ndarray:
    return positions[(len(positions) - 1) // 2]


def project_pose(pose: np.ndarray, topology) -> np.ndarray:
    """``(P, J, 2)`` drawing coordinates (metres) of one frame ``pose`` (P, J, 3): the
    horizontal position along the line from the first person's root to the second's (from the
    pair's midpoint; the drawn x of :mod:`srbp.sequence_drawing` for one person), and the height
    along the topology's vertical axis."""
    pts = to_plot(pose, topology)
    u = partner_direction(pose[None], topology)
    if u is None:
        u = np.array([1.0, 0.0])
    roots = pts[:, topology.root_index].mean(axis=1)[:, :2]
    centre = np.nanmean(roots[:2], axis=0)
    return np.stack([(pts[..., :2] - centre) @ u, pts[..., 2]], axis=-1)


def _draw_pose(ax, xy: np.ndarray, topology, title: str,
               limits: tuple[tuple[float, float], float]) -> None:
    """Bones of the projected pose ``xy`` (P, J, 2), one colour per person, inside the shared
    ``limits`` (``((half width, half height), vertical centre)``, metres)."""
    colours = ("tab:blue", "tab:red", "tab:green", "tab:orange")
    for p in range(xy.shape[0]):
        for parent, child in zip(topology.parent_index, topology.child_index, strict=True):
            seg = xy[p, [parent, child]]
            ax.plot(seg[:, 0], seg[:, 1], color=colours[p % len(colours)], lw=2)
    (hw, hh), vc = limits
    v0 = float(np.nanmean(xy[..., 1])) if vc is None else vc
    ax.set_xlim(-hw, hw)
    ax.set_ylim(v0 - hh, v0 + hh)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("along the pair (m)", fontsize=8)
    ax.set_ylabel("height (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3)


def _shared_limits(projected: list[np.ndarray]) -> tuple[float, float]:
    """Half width and half height (metres) holding every projected pose about its own
    horizontal origin and vertical mean, with a 5 % margin."""
    hw = max(float(np.nanmax(np.abs(xy[..., 0]))) for xy in projected)
    hh = max(float(np.nanmax(np.abs(xy[..., 1] - np.nanmean(xy[..., 1]))))
             for xy in projected)
    return 1.05 * max(hw, 0.3), 1.05 * max(hh, 0.3)


def plot_answer(engine, answer, out: str | Path) -> Path:
    """Draw one answer (see the module docstring) into PNG ``out``; returns ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    nbs = answer.neighbours[:N_POSES]
    poses = []
    for nb in nbs:
        row = engine.index[nb["sequence_id"]]
        path = _frames_file(engine.results, engine.dataset, str(row["frames_file"]))
        cap = next(c for c in read_captures(path, engine.topology)
                   if c.sequence_id == nb["sequence_id"])
        poses.append(_middle_pose(cap.positions))
    fig = plt.figure(figsize=(3.4 * (len(nbs) + 1), 7.0))
    grid = fig.add_gridspec(2, len(nbs) + 1, height_ratios=[1.2, 1])
    q = answer.features.capture
    projected = [project_pose(p, engine.topology)
                 for p in [_middle_pose(q.positions), *poses]]
    half = _shared_limits(projected)
    titles = [f"query ({answer.n_frames} frames)\npredicted: "
              f"{answer.predictions[answer.primary]['label']}"]
    titles += [f"#{nb['rank']} {nb['label']} d={nb['distance']:.3g}\n"
               f"{nb['sequence_id']}\n({nb['person_order']})" for nb in nbs]
    for k, (xy, title) in enumerate(zip(projected, titles, strict=True)):
        _draw_pose(fig.add_subplot(grid[0, k]), xy, engine.topology, title,
                   (half, float(np.nanmean(xy[..., 1]))))
    rep = engine.reps[0]
    i = rep.ids.index(nbs[0]["sequence_id"])
    p = int(answer.orderings[0][i])
    qseq = answer.query_seqs[0][:, rep.perms[p]]
    path, cost = warping_path(qseq, rep.library.sequence(i).astype(np.float64),
                              rep.rep.window)
    ax = fig.add_subplot(grid[1, :])
    ax.imshow(cost.T, origin="lower", aspect="auto", cmap="viridis")
    pi, pj = zip(*path, strict=True)
    ax.plot(pi, pj, color="white", lw=1.5)
    ax.set_xlabel("query frame")
    ax.set_ylabel(f"frame of {nbs[0]['sequence_id']}")
    ax.set_title(f"DTW alignment with the nearest ({rep.rep.name}; local squared cost)",
                 fontsize=10)
    fig.tight_layout()
    with atomic_target(out) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return out
