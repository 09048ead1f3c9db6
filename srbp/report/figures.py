"""PNG figures (matplotlib, Agg backend): confusion matrices, Figure 2, Figure 3.

Every function writes one PNG at a stable path and returns it; nothing is shown on screen.
"""

from __future__ import annotations

import gc
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.patches import Rectangle

#: The paper's best Figure-2 point: (sampling step in metres, accuracy in %).
PAPER_FIG2_POINT: tuple[float, float] = (0.09, 92.17)


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_confusion(cm: np.ndarray, classes: Sequence[str], title: str, path: str | Path
                   ) -> Path:
    """Confusion matrix (K, K) counts, rows true class, columns predicted; cells annotated."""
    K = len(classes)
    fig, ax = plt.subplots(figsize=(1.5 + 0.85 * K, 1.5 + 0.75 * K))
    row = cm.sum(axis=1, keepdims=True)
    frac = np.divide(cm, row, out=np.zeros_like(cm, dtype=float), where=row > 0)
    ax.imshow(frac, cmap="Blues", vmin=0, vmax=1)
    for i in range(K):
        for j in range(K):
            ax.text(j, i, str(int(cm[i, j])), ha="center", va="center",
                    color="white" if frac[i, j] > 0.5 else "black", fontsize=10)
    ax.set_xticks(range(K), classes, rotation=45, ha="right", fontsize=10)
    ax.set_yticks(range(K), classes, fontsize=10)
    ax.set_xlabel("predicted", fontsize=11)
    ax.set_ylabel("true", fontsize=11)
    ax.set_title(title, fontsize=11)
    return _save(fig, path)


def plot_sweep(points: pd.DataFrame, path: str | Path,
               paper_point: tuple[float, float] | None = PAPER_FIG2_POINT) -> Path:
    """Figure 2: accuracy (%) against sampling step (m), one line per (dataset, series).

    ``points`` needs ``step``, ``accuracy_pct`` and ``series`` columns; with ``fold_min_pct``
    and ``fold_max_pct`` a band shows the range of the per-fold accuracies. ``paper_point``:
    the paper's point (its SBU Set 1 figure; None on a figure without SBU Set 1 data).
    """
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    for name, g in points.sort_values("step").groupby("series", sort=True):
        (line,) = ax.plot(g["step"], g["accuracy_pct"], marker="o", label=str(name))
        if {"fold_min_pct", "fold_max_pct"} <= set(g.columns):
            ax.fill_between(g["step"], g["fold_min_pct"], g["fold_max_pct"],
                            color=line.get_color(), alpha=0.15, linewidth=0,
                            label=f"{name}: range of the folds")
    if paper_point is not None:
        ax.scatter([paper_point[0]], [paper_point[1]], marker="*", s=200, color="red",
                   zorder=5, label=f"paper (SBU Set 1): {paper_point[1]:.2f}% at "
                                   f"{paper_point[0]:g} m")
    ax.set_xlabel("feature-point sampling step (m)", fontsize=11)
    ax.set_ylabel("accuracy (%), mean of folds", fontsize=11)
    ax.tick_params(labelsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9)
    ax.set_title("Accuracy vs sampling resolution", fontsize=12)
    return _save(fig, path)


def plot_similarity(S: np.ndarray, labels_in_order: Sequence[str], title: str,
                    path: str | Path, scale_label: str = "similarity",
                    edges: np.ndarray | None = None) -> Path:
    """Matrix of values in 0..1 (already ordered by class) with red squares around class
    blocks and a colour bar labelled ``scale_label``.

    ``S`` is (N, N), one cell per item, or with ``edges`` ((M + 1,) item boundaries,
    :func:`srbp.report.similarity.image_edges`) (M, M) cells of consecutive items, drawn
    over the items they cover (axes, squares and ticks in items either way) with an x label
    saying how many items a cell holds.
    """
    lab = list(map(str, labels_in_order))
    n = len(lab)
    fig, ax = plt.subplots(figsize=(7.0, 6.4))
    if edges is None:
        im = ax.imshow(S, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    else:
        at = np.asarray(edges, dtype=float) - 0.5
        im = ax.pcolorfast(at, at, S, cmap="gray", vmin=0, vmax=1)
        ax.set_xlim(-0.5, n - 0.5)
        ax.set_ylim(n - 0.5, -0.5)
        ax.set_aspect("equal")
        sizes = np.diff(edges)
        ax.set_xlabel(f"{n} items in {len(sizes)} x {len(sizes)} cells ({sizes.min()}-"
                      f"{sizes.max()} items of one class a side): each shows its block's mean",
                      fontsize=9)
    start = 0
    ticks, names = [], []
    for i in range(1, n + 1):
        if i == n or lab[i] != lab[start]:
            ax.add_patch(Rectangle((start - 0.5, start - 0.5), i - start, i - start,
                                   fill=False, edgecolor="red", linewidth=1.2))
            ticks.append((start + i - 1) / 2)
            names.append(lab[start])
            start = i
    ax.set_xticks(ticks, names, rotation=45, ha="right", fontsize=11)
    ax.set_yticks(ticks, names, fontsize=11)
    bar = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    bar.set_label(scale_label, fontsize=11)
    bar.ax.tick_params(labelsize=10)
    ax.set_title(title, fontsize=12)
    saved = _save(fig, path)
    # a closed figure is freed by the cycle collector: now, not while the next matrix is
    # computed (its copies of the image would be held beside it)
    del fig, ax, im, bar
    gc.collect()
    return saved
