"""Picture of a timed cycle: q, qd and qdd against t with the rate limits, degrees (matplotlib, Agg)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from repik._atomic import save_figure
from repik.errors import RepikError
from repik.trajectory.result import Trajectory

__all__ = ["plot_motion", "plot_trajectory"]


def _units(units: Sequence[str] | None, n: int) -> tuple[Any, str]:
    """Per joint the factor from radians (metres) to what the axes show, and the axes' unit."""
    units = list(units) if units is not None else ["deg"] * n
    scale = np.array([1.0 if u == "m" else 180.0 / np.pi for u in units])
    return scale, "deg" if "m" not in units else ("m" if "deg" not in units else "deg or m")


def plot_trajectory(
    trajectory: Trajectory,
    path: str | os.PathLike[str],
    *,
    cycles: int = 2,
    title: str | None = None,
    units: Sequence[str] | None = None,
) -> Path:
    """Save a PNG of ``cycles`` repetitions of the cycle: joint positions, velocities (with ``±vmax``) and
    accelerations (with ``±amax``), each joint in its own colour, its limits dashed in the same colour; a
    vertical line marks each seam. Angles in degrees; a prismatic joint is drawn in metres.

    Parameters
    ----------
    trajectory : Trajectory
        The cycle, from :func:`~repik.time_parametrize`.
    path : str or path-like
        The PNG to write.
    cycles : int
        Repetitions drawn.
    title : str, optional
        The figure's title.
    units : sequence of str, optional
        ``"deg"`` or ``"m"`` for each joint (default: all degrees).

    Returns
    -------
    Path
        The file written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not trajectory.ok:
        raise RepikError(f"the trajectory failed ({trajectory.status}): nothing to plot")
    T = trajectory.cycle_time_s
    t = np.concatenate([trajectory.t + c * T for c in range(cycles)] + [[cycles * T]])
    scale, unit = _units(units, trajectory.n)
    q, qd, qdd = (a * scale for a in trajectory.at(t))
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True, constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    rows: list[tuple[Any, Any, Any, str]] = [
        (axes[0], q, None, f"q [{unit}]"),
        (axes[1], qd, trajectory.vmax * scale, f"qd [{unit}/s]"),
        (axes[2], qdd, trajectory.amax * scale, f"qdd [{unit}/s²]"),
    ]
    for ax, values, limit, label in rows:
        for j in range(trajectory.n):
            color = colors[j % len(colors)]
            ax.plot(t, values[:, j], color=color, lw=1.2, label=trajectory.joint_names[j])
            if limit is not None:
                for sign in (-1.0, 1.0):
                    ax.axhline(sign * limit[j], color=color, lw=0.8, ls="--", alpha=0.7)
        for c in range(1, cycles):
            ax.axvline(c * T, color="0.4", lw=0.8, ls=":")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=min(trajectory.n, 7), fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 1.25))
    axes[2].set_xlabel("t [s]")
    peak_v = float(np.nanmax(trajectory.peak_velocity_ratio))
    peak_a = float(np.nanmax(trajectory.peak_acceleration_ratio))
    fig.suptitle(
        title
        or f"{trajectory.mode} cycle: T = {T:.4f} s ({cycles} cycles, dotted: seam); "
        f"peak |qd|/vmax = {peak_v:.3f}, |qdd|/amax = {peak_a:.3f}; dashed: limits"
    )
    return save_figure(fig, path, dpi=110)


def plot_motion(
    motion: Any,
    path: str | os.PathLike[str],
    *,
    rate: float = 200.0,
    title: str | None = None,
    units: Sequence[str] | None = None,
) -> Path:
    """Save a PNG of the whole motion (a :class:`~repik.trajectory.TimedMotion`): joint positions, velocities
    (with ``±vmax``) and accelerations (with ``±amax``) against time, each joint in its own colour, its limits
    dashed; the segments (approach, ramps, cycles, return) shaded in turn and named on top.

    Parameters
    ----------
    motion : TimedMotion
        A planned motion, from :func:`~repik.trajectory.plan_motion`.
    path : str or path-like
        The PNG to write (under a temporary name, then renamed).
    rate : float
        Samples per second drawn (every segment's start is drawn too).
    title : str, optional
        The figure's title (default: the cycle time, the duration and the peak ratios).
    units : sequence of str, optional
        ``"deg"`` or ``"m"`` for each joint (default: all degrees), as for :func:`plot_trajectory`.

    Returns
    -------
    Path
        ``path``, the PNG of the whole motion.

    Raises
    ------
    RepikError
        For a motion that failed (nothing to plot).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not motion.ok:
        raise RepikError(f"the motion failed ({motion.status}): nothing to plot")
    t = np.union1d(motion.sample_times(rate), [s.start for s in motion.segments])
    scale, unit = _units(units, motion.n)
    q, qd, qdd = (a * scale for a in motion.at(t))
    fig, axes = plt.subplots(3, 1, figsize=(12, 9), sharex=True, constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    limits = motion.limits
    rows: list[tuple[Any, Any, Any, str]] = [
        (axes[0], q, None, f"q [{unit}]"),
        (axes[1], qd, limits.velocity * scale, f"qd [{unit}/s]"),
        (axes[2], qdd, limits.acceleration * scale, f"qdd [{unit}/s²]"),
    ]
    for ax, values, limit, label in rows:
        for i, seg in enumerate(motion.segments):
            if i % 2 == 0:
                ax.axvspan(seg.start, seg.end, color="0.92", lw=0)
        for j in range(motion.n):
            color = colors[j % len(colors)]
            ax.plot(t, values[:, j], color=color, lw=1.1, label=motion.joint_names[j])
            if limit is not None and np.isfinite(limit[j]):
                for sign in (-1.0, 1.0):
                    ax.axhline(sign * limit[j], color=color, lw=0.7, ls="--", alpha=0.6)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    top = axes[0].get_ylim()[1]
    for seg in motion.segments:
        axes[0].text(0.5 * (seg.start + seg.end), top, seg.name, ha="center", va="bottom", fontsize=8)
    axes[0].legend(ncol=min(motion.n, 7), fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 1.32))
    axes[2].set_xlabel("t [s]")
    fig.suptitle(
        title
        or f"{motion.cycles} cycles of T = {motion.cycle_time_s:.4f} s in {motion.duration:.3f} s; peak |qd|/vmax = "
        f"{np.nanmax(motion.peak_velocity_ratio):.3f}, |qdd|/amax = {np.nanmax(motion.peak_acceleration_ratio):.3f}; "
        "dashed: limits"
    )
    out = Path(path)
    from repik._atomic import atomic_write

    with atomic_write(out, "wb") as fh:
        fig.savefig(fh, dpi=110, format="png")
    plt.close(fig)
    return out
