"""Inputs of the viewer checked and brought to frames: output paths, joint paths resampled to the animation's
frames, and the task loop's points in 3-D."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik._validation import output_file, positive_float, positive_int
from repik.errors import InvalidArgumentError

__all__ = ["as_paths", "chain_cycles", "check_out", "frame_paths", "loop_points", "scene_frames"]

FloatArray = NDArray[np.float64]

#: samples taken of a loop given as a function of s
LOOP_SAMPLES = 256


def check_out(out: Any, suffixes: Sequence[str], argument: str) -> Path:
    """``out`` as a :class:`~pathlib.Path` ending in one of ``suffixes`` in an existing folder (checked before
    any work); errors name ``argument``."""
    return output_file(out, argument, suffixes)


def as_paths(paths: Any, n: int) -> list[FloatArray]:
    """The joint paths in ``paths`` (one ``(S, n)`` array, a ``TrackResult``, a batch ``(B, S, n)`` or a list of
    these), each cut at its first non-finite sample (a failed run); errors name ``paths``."""
    if hasattr(paths, "path") and not isinstance(paths, np.ndarray):
        items: list[Any] = [paths]
    elif isinstance(paths, (list, tuple)) and paths and (hasattr(paths[0], "path") or np.ndim(paths[0]) == 2):
        items = list(paths)
    else:
        items = [paths]
    out: list[FloatArray] = []
    for item in items:
        raw = item.path if hasattr(item, "path") and not isinstance(item, np.ndarray) else item
        try:
            arr = np.asarray(raw, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidArgumentError("paths", f"cannot read a joint path from {type(raw).__name__}") from None
        if arr.ndim == 3:
            out += [a for a in arr]
        elif arr.ndim == 2:
            out.append(arr)
        else:
            raise InvalidArgumentError("paths", f"expected joint paths of shape (S, {n}), got shape {arr.shape}")
    if not out:
        raise InvalidArgumentError("paths", "no joint path given")
    cut = []
    for i, arr in enumerate(out):
        if arr.shape[-1] != n:
            raise InvalidArgumentError("paths", f"path {i} has {arr.shape[-1]} joints, the robot has {n}")
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=-1))
        arr = arr[: bad[0]] if bad.size else arr
        if len(arr) < 2:
            raise InvalidArgumentError("paths", f"path {i} has fewer than 2 finite samples")
        cut.append(arr)
    return cut


def chain_cycles(run: Callable[[FloatArray], Any], q_init: Any, cycles: int) -> FloatArray:
    """``cycles`` passes of a loop, each from where the previous ended: ``run(q)`` tracks one pass from ``q``
    (e.g. ``lambda q: track_pinv(robot, loop, q)``) and returns a result with a ``path`` ``(S, n)``. The passes
    are joined into one path ``(cycles (S - 1) + 1, n)``; a failed pass ends the path where it failed (NaN
    samples after it are cut by :func:`as_paths`).

    Parameters
    ----------
    run : callable
        ``run(q)``: one pass from ``q``, returning an object with a ``path`` ``(S, n)``.
    q_init : array_like
        The entry of the first pass ``(n,)`` radians.
    cycles : int
        Passes, at least 1.

    Returns
    -------
    ndarray
        The joined path ``(cycles (S - 1) + 1, n)``.

    Examples
    --------
    >>> import numpy as np, repik
    >>> from repik.viewer import chain_cycles
    >>> arm, loop = repik.PlanarArm([1, 1, 1]), repik.Circle((1.5, 0.5), 0.9)
    >>> path = chain_cycles(lambda q: repik.track_pinv(arm, loop, q, points=90), np.deg2rad([51, -34, -52]), 3)
    >>> path.shape
    (271, 3)
    """
    cycles = positive_int(cycles, "cycles")
    q = np.asarray(q_init, dtype=np.float64)
    pieces: list[FloatArray] = []
    for c in range(cycles):
        path = np.asarray(run(q).path, dtype=np.float64)
        pieces.append(path if c == 0 else path[1:])
        q = path[-1]
        if not np.all(np.isfinite(q)):
            break
    return np.concatenate(pieces, axis=0)


def frame_paths(robot: Any, paths: Any, frames: int) -> list[FloatArray]:
    """Each joint path resampled (linearly, in joint space) to ``frames`` configurations ``(frames, n)``."""
    out = []
    for arr in as_paths(paths, int(robot.n)):
        t = np.linspace(0.0, len(arr) - 1.0, frames)
        idx = np.arange(len(arr))
        out.append(np.stack([np.interp(t, idx, arr[:, j]) for j in range(arr.shape[1])], axis=-1))
    return out


def loop_points(robot: Any, loop: Any) -> FloatArray:
    """The position part of the task loop ``(K, 3)`` in the base frame: ``loop`` is a function of s (a
    :class:`~repik.loops.Loop`) or samples ``(K, d)``. A planar arm's loop lies in z = 0; a URDF robot's kept
    position axes are filled in, the others taken from the tip at ``q = 0`` (the plane of a planar chain)."""
    if callable(loop):
        x = np.asarray(loop(np.linspace(0.0, 1.0, LOOP_SAMPLES + 1)), dtype=np.float64)
    else:
        try:
            x = np.asarray(loop, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidArgumentError(
                "loop", f"expected a loop or samples (K, d), got {type(loop).__name__}"
            ) from None
    if x.ndim != 2 or x.shape[0] < 2:
        raise InvalidArgumentError("loop", f"expected samples of shape (K, d), got {x.shape}")
    pos_axes = getattr(robot, "position_axes", None)
    if pos_axes is None:  # a planar arm: x, y first
        if x.shape[1] < 2:
            raise InvalidArgumentError("loop", f"a planar loop needs x and y, got {x.shape[1]} column(s)")
        return np.concatenate([x[:, :2], np.zeros((len(x), 1))], axis=-1)
    pos_axes = tuple(pos_axes)
    if x.shape[1] < len(pos_axes):
        raise InvalidArgumentError("loop", f"expected at least {len(pos_axes)} columns, got {x.shape[1]}")
    tip0 = np.asarray(robot.joint_origins(np.zeros(robot.n)), dtype=np.float64)[-1]
    pts = np.broadcast_to(tip0, (len(x), 3)).copy()
    for col, axis in enumerate(pos_axes):
        pts[:, axis] = x[:, col]
    return pts


def scene_frames(
    robot: Any, paths: Any, *, duration: Any, fps: Any, path_labels: Sequence[str] | None, loop: Any
) -> tuple[list[FloatArray], list[str], FloatArray | None]:
    """What a page and an animation both draw: the paths at ``duration * fps`` frames, their labels, and the
    loop's points (``None`` without a loop); errors name ``duration``, ``fps`` or ``path_labels``."""
    duration = positive_float(duration, "duration")
    fps = positive_int(fps, "fps")
    qs = frame_paths(robot, paths, max(2, round(duration * fps) + 1))
    labels = [f"path {i + 1}" for i in range(len(qs))] if path_labels is None else [str(s) for s in path_labels]
    if len(labels) != len(qs):
        raise InvalidArgumentError("path_labels", f"{len(labels)} labels for {len(qs)} paths")
    return qs, labels, None if loop is None else loop_points(robot, loop)


#: tool directions drawn along a tool-axis loop
DIRECTION_MARKS = 24


def loop_directions(robot: Any, loop: Any) -> tuple[FloatArray, FloatArray] | None:
    """For a tool-axis task: ``DIRECTION_MARKS`` points of the loop ``(K, 3)`` and the tool directions the loop asks
    for there ``(K, 3)``; ``None`` for other tasks or a loop that gives no direction."""
    task = getattr(robot, "task", None)
    if getattr(task, "name", None) != "tool-axis" or loop is None:
        return None
    if callable(loop):
        x = np.asarray(loop(np.linspace(0.0, 1.0, DIRECTION_MARKS, endpoint=False)), dtype=np.float64)
    else:
        x = np.asarray(loop, dtype=np.float64)
        x = x[:: max(1, len(x) // DIRECTION_MARKS)]
    if x.ndim != 2 or x.shape[1] < 6:
        return None
    return x[:, :3], x[:, 3:6]
