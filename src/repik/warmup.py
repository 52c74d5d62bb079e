"""Compile (or load) every numba kernel of repik once, ahead of the first real run: ``repik warm-up``.

numba compiles a kernel on its first call and keeps it in its on-disk cache (see :mod:`repik._kernel_cache`);
a new user's first ``solve`` on a URDF arm would otherwise spend most of a minute in the compiler without a
word. Each stage below runs the smallest problem that needs its kernels and says how long it took and whether
they were compiled or loaded from the cache.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Stage:
    """One stage of the warm-up: its name, wall seconds, and the kernels numba compiled in it (name -> compile
    seconds; empty when every kernel came from the cache)."""

    name: str
    seconds: float
    compiled: dict[str, float]


class _CompileTimes:
    """numba's compile events (sent on a cache miss only): the outermost kernel compiled and its seconds."""

    def __init__(self) -> None:
        from numba.core import event

        self.seconds: dict[str, float] = {}
        self._open: list[float] = []
        listener = self

        class _Listener(event.Listener):
            def on_start(self, ev: Any) -> None:  # pyright: ignore[reportIncompatibleMethodOverride]  # numba's untyped base
                listener._open.append(time.perf_counter())

            def on_end(self, ev: Any) -> None:  # pyright: ignore[reportIncompatibleMethodOverride]  # numba's untyped base
                t0 = listener._open.pop()
                if not listener._open:  # kernels compiled inside another count in the outer one
                    dispatcher = ev.data["dispatcher"]
                    name = dispatcher.py_func.__name__
                    variant = getattr(dispatcher, "repik_variant", None)  # the tracker's kinds: one kernel each
                    name = f"{name}[{variant}]" if variant else name
                    listener.seconds[name] = listener.seconds.get(name, 0.0) + time.perf_counter() - t0

        self.listener = _Listener()


def _planar() -> None:
    from repik import solve_many, track_pinv
    from repik.entry import random_entries
    from repik.loops import Circle
    from repik.robots import PlanarArm

    arm, loop = PlanarArm((1.0, 1.0, 1.0)), Circle((1.5, 0.5), 0.9)
    q = random_entries(arm, loop(0.0), samples=8, seed=0).q[:2]
    solve_many(arm, loop, q, points=36)
    track_pinv(arm, loop, q, points=36)


def _panda(task: str) -> Any:
    from repik import solve, track_pinv
    from repik.loops import Circle3D
    from repik.robots import UrdfArm
    from repik.robots.urdf import packaged_urdf

    arm = UrdfArm(packaged_urdf("panda"), "panda_link8", task=task)
    q0 = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    T = arm.frame_pose(q0)
    loop = Circle3D(
        center=tuple(T[:3, 3] - np.array([0.1, 0.0, 0.0])),
        normal=(0.0, 0.0, 1.0),
        radius=0.1,
        orientation=T[:3, :3] if task == "pose" else None,
    )
    track_pinv(arm, loop, q0, points=36)  # the pseudo-inverse kernel of the same task (compare, drift)
    return arm, solve(arm, loop, q0, points=36)


def _collision() -> None:
    from repik.constraints import SelfCollision

    arm, res = _panda("position")
    SelfCollision(arm).check(np.asarray(res.path)[None])


def _walks() -> None:
    """The continuation walk of a curve-shaped self-motion manifold (``r = 1``) for the tool-axis and the pose
    tasks: a 6-axis arm with a rotationally symmetric tool, a 7-axis arm with a full pose."""
    from repik.entry.curve import trace_curves
    from repik.entry.manifold import joint_limit_arrays, periodic_joints
    from repik.robots import UrdfArm
    from repik.robots.urdf import packaged_urdf

    q0 = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    for task in ("tool-axis", "pose"):
        arm = UrdfArm(packaged_urdf("panda"), "panda_link8", task=task)
        lo, hi = joint_limit_arrays(arm, None)
        trace_curves(arm, arm.fk(q0), q0[None], (lo, hi, periodic_joints(arm)), step=np.deg2rad(4.0))


STAGES: tuple[tuple[str, Callable[[], Any]], ...] = (
    ("planar arms (solve, pseudo-inverse tracker)", _planar),
    ("URDF arm, position task", lambda: _panda("position")),
    ("URDF arm, pose task", lambda: _panda("pose")),
    ("URDF arm, tool-axis task", lambda: _panda("tool-axis")),
    ("self-collision check", _collision),
    ("continuation walks (tool-axis and pose tasks)", _walks),
)


def warm_up(progress: Callable[[str, int, int], None] | None = None) -> list[Stage]:
    """Run every stage; returns what each took and which kernels it compiled."""
    from numba.core import event

    out = []
    for i, (name, run) in enumerate(STAGES):
        times = _CompileTimes()
        t0 = time.perf_counter()
        with event.install_listener("numba:compile", times.listener):
            run()
        out.append(Stage(name, time.perf_counter() - t0, times.seconds))
        if progress is not None:
            progress("warm-up", i + 1, len(STAGES))
    return out
