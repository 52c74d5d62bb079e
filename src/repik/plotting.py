"""Pictures: stroboscopic views of a planar arm along a loop, joint trajectories, histograms.

Matplotlib with the Agg backend (no screen needed). Angles are plotted in degrees.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike

from repik._atomic import save_figure

__all__ = ["plot_histogram", "plot_joints", "plot_stroboscopic", "save_stroboscopic"]


def plot_stroboscopic(
    ax: Any,
    arm: Any,
    path: ArrayLike,
    *,
    x_loop: ArrayLike | None = None,
    frames: int = 24,
    title: str | None = None,
    color: str = "tab:blue",
) -> Any:
    """Draw ``frames`` postures of a planar ``arm`` sampled evenly along ``path`` ``(S, n)``, the tip trace
    and (optionally) the task loop ``(K, 2)``."""
    path = np.asarray(path, dtype=np.float64)
    path = path[np.all(np.isfinite(path), axis=-1)]
    if len(path) == 0:  # a run that failed at its first sample: the loop alone, and a note
        ax.text(0.5, 0.5, "no path (the run failed at s = 0)", transform=ax.transAxes, ha="center")
    else:
        pts = arm.joint_positions(path)  # (S, n + 1, 2)
        idx = np.linspace(0, len(path) - 1, frames).round().astype(int)
        for j, k in enumerate(idx):
            alpha = 0.25 + 0.6 * j / max(1, frames - 1)
            ax.plot(pts[k, :, 0], pts[k, :, 1], "-", color=color, alpha=alpha, lw=1.2)
            ax.plot(pts[k, 1:-1, 0], pts[k, 1:-1, 1], "o", color=color, alpha=alpha, ms=2.5)
        ax.plot(pts[0, :, 0], pts[0, :, 1], "-o", color="black", lw=2.0, ms=3.5, label="entry configuration")
        ax.plot(pts[:, -1, 0], pts[:, -1, 1], "-", color="tab:red", lw=1.5, label="tip")
    if x_loop is not None:
        xl = np.asarray(x_loop)
        ax.plot(xl[:, 0], xl[:, 1], "--", color="gray", lw=1.0, label="X-loop")
    ax.plot([0], [0], "ks", ms=6)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def save_stroboscopic(
    path_png: str | Path,
    arm: Any,
    loops: Sequence[ArrayLike],
    *,
    titles: Sequence[str] | None = None,
    x_loop: ArrayLike | None = None,
    frames: int = 24,
) -> Path:
    """One stroboscopic panel per Q-loop in ``loops``, written to ``path_png``."""
    k = len(loops)
    fig, axes = plt.subplots(1, k, figsize=(5.2 * k, 5.0), squeeze=False)
    for i, q in enumerate(loops):
        plot_stroboscopic(axes[0, i], arm, q, x_loop=x_loop, frames=frames, title=None if titles is None else titles[i])
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path_png)


def plot_joints(
    path_png: str | Path,
    curves: Mapping[str, ArrayLike],
    *,
    title: str | None = None,
    units: Sequence[str] | None = None,
) -> Path:
    """Joint angles (degrees) against s for several methods: ``curves[name] = path (S, n)`` radians; ``units``
    one ``"deg"`` or ``"m"`` a joint (default all degrees: a prismatic joint, ``"m"``, is drawn in metres)."""
    first = np.asarray(next(iter(curves.values())))
    n = first.shape[-1]
    unit = list(units) if units is not None else ["deg"] * n
    scale = np.array([1.0 if u == "m" else 180.0 / np.pi for u in unit])
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.8 * n + 0.6), sharex=True, squeeze=False)
    for name, q in curves.items():
        q = np.asarray(q)
        s = np.linspace(0, 1, q.shape[0])
        for j in range(n):
            axes[j, 0].plot(s, q[:, j] * scale[j], lw=1.2, label=name)
    for j in range(n):
        axes[j, 0].set_ylabel(f"q{j + 1} [{unit[j]}]")
        axes[j, 0].grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("s")
    axes[0, 0].legend(fontsize=7, ncol=3, loc="best")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path_png)


def plot_histogram(ax: Any, values: ArrayLike, *, bins: int = 30, title: str | None = None, xlabel: str = "") -> Any:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    ax.hist(v, bins=bins, color="tab:blue", alpha=0.8, edgecolor="white")
    ax.axvline(0.0, color="black", lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("count")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return ax
