"""Animations of joint paths as GIF or MP4 files, drawn with matplotlib.

A planar arm (a :class:`~repik.robots.planar.PlanarArm`, or a URDF chain that is ``planar``) is drawn in its
plane, any other URDF arm as a stick figure of its joint origins on 3-D axes; several paths are overlaid in
their colours, each with its tip's trace growing as it moves, over the task loop (dashed) and the obstacles.
GIF files are written by Pillow (matplotlib's ``PillowWriter``), MP4 files by the ``ffmpeg`` program, which
must be on ``PATH`` (checked before anything is computed).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib import animation as mpl_animation
from matplotlib import patches
from numpy.typing import NDArray

from repik._atomic import atomic_path
from repik._validation import positive_int
from repik.errors import InvalidArgumentError
from repik.viewer.frames import check_out, scene_frames
from repik.viewer.html import LOOP_COLOR, PATH_COLORS
from repik.viewer.shapes import obstacle_parts

__all__ = ["animate"]

FloatArray = NDArray[np.float64]


def animate(
    robot: Any,
    paths: Any,
    *,
    out: str | os.PathLike[str],
    loop: Any = None,
    obstacles: Sequence[Any] | None = None,
    path_labels: Sequence[str] | None = None,
    duration: float = 6.0,
    fps: int = 15,
    dpi: int = 80,
    title: str | None = None,
) -> Path:
    """Write an animation of ``paths`` (as for :func:`~repik.viewer.write_html`) to ``out``, a ``.gif`` or an
    ``.mp4`` file (``ffmpeg`` needed).

    Parameters
    ----------
    robot : Kinematics
        The arm.
    paths : array_like or TrackResult or list
        The joint paths to animate.
    out : str or path-like
        A ``.gif`` or ``.mp4`` file.
    loop : Loop or array_like, optional
        As for :func:`~repik.viewer.scene_html`.
    obstacles : sequence, optional
        As for :func:`~repik.viewer.scene_html`.
    path_labels : sequence of str, optional
        As for :func:`~repik.viewer.scene_html`.
    duration : float
        Seconds of one pass.
    fps : int
        Frames a second.
    dpi : int
        Resolution of the frames.
    title : str, optional
        The animation's title.

    Returns
    -------
    Path
        The GIF or MP4 written.

    Raises
    ------
    InvalidArgumentError
        Naming ``out`` for a bad path or a missing ``ffmpeg``, or another argument for a bad value.
    """
    target = check_out(out, (".gif", ".mp4"), "out")
    mp4 = target.suffix.lower() == ".mp4"
    if mp4 and shutil.which("ffmpeg") is None:
        raise InvalidArgumentError(
            "out",
            f"writing {target.name} needs the program ffmpeg, which is not on PATH: install ffmpeg or write a .gif",
        )
    dpi = positive_int(dpi, "dpi", minimum=20)
    qs, labels, x_loop = scene_frames(robot, paths, duration=duration, fps=fps, path_labels=path_labels, loop=loop)
    duration, fps = float(duration), int(fps)
    frames = len(qs[0])
    parts = obstacle_parts(obstacles)

    planar = not hasattr(robot, "joint_origins") or bool(getattr(robot, "planar", False))
    if planar:
        pts = [_planar_points(robot, q) for q in qs]
        fig, ax = plt.subplots(figsize=(6.4, 5.2))
        artists = _setup_2d(ax, pts, x_loop, parts, robot)
    else:
        pts = [np.asarray(robot.joint_origins(q), dtype=np.float64) for q in qs]
        fig = plt.figure(figsize=(6.4, 5.6))
        ax = fig.add_subplot(projection="3d")
        artists = _setup_3d(ax, pts, x_loop, parts)
    arms, traces = _lines(ax, labels, planar)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or "repik: joint path", fontsize=10)
    fig.tight_layout()

    def draw(f: int) -> list[Any]:
        for p, arm, trace in zip(pts, arms, traces, strict=True):
            if planar:
                arm.set_data(p[f, :, 0], p[f, :, 1])
                trace.set_data(p[: f + 1, -1, 0], p[: f + 1, -1, 1])
            else:
                arm.set_data_3d(p[f, :, 0], p[f, :, 1], p[f, :, 2])
                trace.set_data_3d(p[: f + 1, -1, 0], p[: f + 1, -1, 1], p[: f + 1, -1, 2])
        return [*arms, *traces, *artists]

    anim = mpl_animation.FuncAnimation(fig, draw, frames=frames, interval=1000.0 / fps, blit=False)
    writer: Any = mpl_animation.FFMpegWriter(fps=fps) if mp4 else mpl_animation.PillowWriter(fps=fps)
    try:
        with atomic_path(target) as tmp:
            anim.save(str(tmp), writer=writer, dpi=dpi)
    finally:
        plt.close(fig)
    return target


def _lines(ax: Any, labels: list[str], planar: bool) -> tuple[list[Any], list[Any]]:
    """One arm line and one tip trace per path, in the path colours (empty until drawn)."""
    arms, traces = [], []
    empty = ([], []) if planar else ([], [], [])
    for i, lab in enumerate(labels):
        c = PATH_COLORS[i % len(PATH_COLORS)]
        (arm,) = ax.plot(*empty, "-o", color=c, lw=2.5, ms=4 if planar else 3, label=lab)
        (trace,) = ax.plot(*empty, "-", color=c, lw=1.0, alpha=0.8)
        arms.append(arm)
        traces.append(trace)
    return arms, traces


def _planar_points(robot: Any, q: FloatArray) -> FloatArray:
    """Base, joints and tip in the plane ``(F, k, 2)``."""
    if hasattr(robot, "joint_positions"):
        return np.asarray(robot.joint_positions(q), dtype=np.float64)
    raise InvalidArgumentError("robot", f"cannot draw a {type(robot).__name__}: it has no joint_positions(q)")


def _limits(values: FloatArray, margin: float) -> tuple[float, float]:
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = margin * max(hi - lo, 1e-6)
    return lo - pad, hi + pad


def _setup_2d(ax: Any, pts: list[FloatArray], x_loop: FloatArray | None, parts: list[Any], robot: Any) -> list[Any]:
    axes2 = tuple(getattr(robot, "position_axes", (0, 1)))[:2]
    allp = np.concatenate([p.reshape(-1, 2) for p in pts], axis=0)
    artists: list[Any] = []
    if x_loop is not None:
        xl = x_loop[:, list(axes2)]
        artists += ax.plot(xl[:, 0], xl[:, 1], "--", color=LOOP_COLOR, lw=1.0, label="task loop")
        allp = np.concatenate([allp, xl], axis=0)
    for part in parts:
        c = part.local[:3, 3][list(axes2)]
        if part.kind == "sphere":
            artist = patches.Circle(c, part.radius, color=part.color, alpha=0.5)
        elif part.kind == "box":
            w, h = (part.size[i] for i in axes2)
            artist = patches.Rectangle((c[0] - w / 2, c[1] - h / 2), w, h, color=part.color, alpha=0.5)
        else:  # a cylinder (a capsule's body): a thick segment along its axis
            d = part.local[:3, 1][list(axes2)] * part.length / 2
            artists += ax.plot([c[0] - d[0], c[0] + d[0]], [c[1] - d[1], c[1] + d[1]], "-", color=part.color, lw=6)
            continue
        ax.add_patch(artist)
        artists.append(artist)
    ax.plot([0.0], [0.0], "ks", ms=6)
    ax.set_xlim(*_limits(allp[:, 0], 0.08))
    ax.set_ylim(*_limits(allp[:, 1], 0.08))
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    return artists


def _setup_3d(ax: Any, pts: list[FloatArray], x_loop: FloatArray | None, parts: list[Any]) -> list[Any]:
    allp = np.concatenate([p.reshape(-1, 3) for p in pts], axis=0)
    artists: list[Any] = []
    if x_loop is not None:
        artists += ax.plot(x_loop[:, 0], x_loop[:, 1], x_loop[:, 2], "--", color=LOOP_COLOR, lw=1.0, label="task loop")
        allp = np.concatenate([allp, x_loop], axis=0)
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 16), np.linspace(0, np.pi, 9))
    for part in parts:
        c = part.local[:3, 3]
        if part.kind == "sphere":
            r = part.radius
            sx, sy, sz = c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v), c[2] + r * np.cos(v)
            artists.append(ax.plot_wireframe(sx, sy, sz, color=part.color, lw=0.5, alpha=0.6))
        elif part.kind == "box":
            half = 0.5 * np.asarray(part.size)
            corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)]) * half
            world = corners @ part.local[:3, :3].T + c
            for a in range(8):
                for b in range(a + 1, 8):
                    if np.sum(corners[a] != corners[b]) == 1:
                        artists += ax.plot(*world[[a, b]].T, color=part.color, lw=1.0)
        else:
            d = part.local[:3, 1] * part.length / 2
            artists += ax.plot(*np.stack([c - d, c + d]).T, color=part.color, lw=6, alpha=0.6)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    half = 0.55 * float(np.max(hi - lo)) or 0.5
    mid = 0.5 * (lo + hi)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(max(0.0, mid[2] - half) if lo[2] >= 0 else mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    return artists
