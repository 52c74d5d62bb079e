"""The time law ``s(t)`` of one cycle: time-optimal and periodic (toppra), or at a constant tool speed.

A time law is the path velocity ``sd = ds/dt`` at gridpoints ``s_0 = 0 < ... < s_N = 1`` with a constant path
acceleration ``u_i = (sd_{i+1}^2 - sd_i^2) / (2 (s_{i+1} - s_i))`` between them (the parametrisation toppra
computes, see its ``ParametrizeConstAccel``). Joint rates then follow from the path ``q(s)``:
``qd = q'(s) sd`` and ``qdd = q''(s) sd^2 + q'(s) u``.

**Periodic time-optimal law.** toppra (Pham & Pham, "A new approach to time-optimal path parameterization
based on reachability analysis", IEEE T-RO 34(3), 2018) finds the fastest law for given path velocities at
both ends. A cycle that repeats needs ``sd(1) = sd(0) = v``; the fastest periodic law is toppra's with
``sd_start = sd_end = v*``, where ``v*`` is the largest seam velocity that is feasible, i.e. that lies in the
set ``K_0(v)`` of path velocities at ``s = 0`` from which ``sd(1) = v`` can still be reached (toppra's
controllable set). ``v*`` is the fixed point ``v = sqrt(max K_0(v))``, iterated from the largest velocity the
constraints allow at the seam, with bisection between the best feasible and the smallest infeasible value
as a safeguard. toppra then sets ``sd(0)`` and ``sd(1)`` exactly to ``v*``: the velocities of consecutive
cycles agree at the seam, and its accelerations on both sides are within the limits like everywhere else.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.errors import InvalidArgumentError
from repik.trajectory.limits import RateLimits
from repik.trajectory.path import PeriodicJointPath

__all__ = ["TimeLaw", "constant_speed_law", "periodic_time_optimal_law", "time_optimal_law"]

FloatArray = NDArray[np.float64]

#: relative tolerance on the seam velocity v* (the fixed point / bisection stops there)
_SEAM_RTOL = 1e-9
_SEAM_MAX_ITERATIONS = 80


@dataclass(frozen=True)
class TimeLaw:
    """toppra's time law: path velocities at gridpoints, a constant path acceleration between them.

    Attributes
    ----------
    s : ndarray
        The gridpoints ``(N + 1,)``, increasing.
    sd : ndarray
        The path velocity at each ``(N + 1,)``, 1/s.
    u : ndarray
        The constant path acceleration between consecutive gridpoints ``(N,)``, 1/s².
    t : ndarray
        The time at each gridpoint ``(N + 1,)``, seconds; ``t[-1]`` is the duration.
    """

    s: FloatArray
    sd: FloatArray
    u: FloatArray
    t: FloatArray

    @classmethod
    def from_velocities(cls, s: FloatArray, sd: FloatArray) -> TimeLaw:
        """The law with path velocities ``sd`` at gridpoints ``s`` (toppra's output).

        Parameters
        ----------
        s : ndarray
            The gridpoints ``(N + 1,)``.
        sd : ndarray
            The path velocities ``(N + 1,)``, 1/s.

        Returns
        -------
        TimeLaw
            The law, its accelerations and times computed from them.
        """
        ds = np.diff(s)
        x = sd**2
        u = (x[1:] - x[:-1]) / (2.0 * ds)
        t = np.concatenate([[0.0], np.cumsum(2.0 * ds / (sd[1:] + sd[:-1]))])
        return cls(s=s, sd=sd, u=u, t=t)

    @property
    def duration(self) -> float:
        """The duration, seconds."""
        return float(self.t[-1])

    def scaled(self, k: float) -> TimeLaw:
        """The same law ``k`` times slower.

        Parameters
        ----------
        k : float
            The slow-down (> 0).

        Returns
        -------
        TimeLaw
            Durations times ``k``, ``sd / k``, ``u / k^2``.
        """
        return TimeLaw(s=self.s, sd=self.sd / k, u=self.u / k**2, t=self.t * k)

    def __call__(self, tau: NDArray[np.float64]) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The law at times ``tau``; at a gridpoint (to within 1e-12 of the duration) the segment that starts
        there.

        Parameters
        ----------
        tau : ndarray
            Times in ``[0, duration]`` (any shape), seconds.

        Returns
        -------
        tuple of ndarray
            ``(s, sd, u)``, each ``tau.shape``.
        """
        snap = 1e-12 * self.duration
        i = np.clip(np.searchsorted(self.t, np.asarray(tau) + snap, side="right") - 1, 0, len(self.u) - 1)
        dt = tau - self.t[i]
        sd = np.maximum(self.sd[i] + self.u[i] * dt, 0.0)
        s = np.clip(self.s[i] + self.sd[i] * dt + 0.5 * self.u[i] * dt**2, self.s[i], self.s[i + 1])
        return s, sd, self.u[i]

    def check_points(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(s, sd, u)`` at the start, the middle (in ``s``) and the end of every segment, each with the
        segment's own ``u``: where the joint rates of the law are to be checked besides the samples.

        Returns
        -------
        tuple of ndarray
            ``(s, sd, u)``, each ``(3 N,)``.
        """
        x = self.sd**2
        s = np.concatenate([self.s[:-1], 0.5 * (self.s[:-1] + self.s[1:]), self.s[1:]])
        sd = np.sqrt(np.concatenate([x[:-1], 0.5 * (x[:-1] + x[1:]), x[1:]]))
        return s, sd, np.tile(self.u, 3)


class _DeferredPyplot(types.ModuleType):
    """Stands for ``matplotlib.pyplot`` until an attribute of it is asked for: then the real module is imported
    (and replaces this one in ``sys.modules``) and answers."""

    def __getattr__(self, name: str) -> Any:
        sys.modules.pop("matplotlib.pyplot", None)
        real = importlib.import_module("matplotlib.pyplot")
        return getattr(real, name)


def _import_toppra() -> Any:
    """toppra, with ``matplotlib.pyplot`` (which toppra imports for its plots only, and which costs more than the
    cycle-time computation itself) imported on first use only, by toppra or anyone else."""
    if "toppra" not in sys.modules and "matplotlib.pyplot" not in sys.modules:
        if importlib.util.find_spec("matplotlib") is not None:
            stub = _DeferredPyplot("matplotlib.pyplot")
            stub.__spec__ = None
            sys.modules["matplotlib.pyplot"] = stub
    import toppra

    return toppra


def _toppra_problem(path: PeriodicJointPath, limits: RateLimits, gridpoints: int, tool_speed: Any) -> Any:
    toppra = _import_toppra()
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    class _Path(toppra.interpolator.AbstractGeometricPath):
        def __call__(self, s: Any, order: int = 0) -> Any:
            return path(s, order)

        @property
        def dof(self) -> int:
            return path.n

        @property
        def path_interval(self) -> Any:
            return np.array([0.0, 1.0])

    class _ToolSpeed(constraint.LinearConstraint):
        """``|dp/ds| sd <= V``: an upper bound on ``x = sd^2`` at each gridpoint."""

        def __init__(self) -> None:
            super().__init__()
            self.dof = path.n
            self._format_string = f"    Tool speed limit: {limits.tool_speed}\n"

        def compute_constraint_params(self, _path: Any, grid: Any, *args: Any, **kwargs: Any) -> Any:
            speed = np.maximum(tool_speed(np.asarray(grid)), 1e-300)
            xbound = np.column_stack([np.zeros(len(grid)), np.minimum((limits.tool_speed / speed) ** 2, 1e12)])
            return None, None, None, None, None, None, xbound

    constraints: list[Any] = [constraint.JointVelocityConstraint(np.asarray(limits.velocity))]
    if np.any(np.isfinite(limits.acceleration)):
        constraints.append(constraint.JointAccelerationConstraint(np.minimum(limits.acceleration, 1e12)))
    if limits.torques is not None:
        effort = np.asarray(limits.torques.effort)
        constraints.append(
            constraint.JointTorqueConstraint(limits.torques, np.column_stack([-effort, effort]), np.zeros(path.n))
        )
    if limits.tool_speed is not None and tool_speed is not None:
        constraints.append(_ToolSpeed())
    grid = np.linspace(0.0, 1.0, gridpoints + 1)
    return algo.TOPPRA(constraints, _Path(), gridpoints=grid, solver_wrapper="seidel")


def _seam_feasible(problem: Any, v: float) -> tuple[bool, float]:
    """Whether seam velocity ``v`` is feasible, and ``max K_0(v)`` (NaN where sd(1) = v cannot be reached)."""
    K = problem.compute_controllable_sets(v, v)
    if np.isnan(K).any():
        return False, float("nan")
    x = v * v
    slack = 1e-12 * max(1.0, x)
    return bool(K[0, 0] - slack <= x <= K[0, 1] + slack), float(K[0, 1])


def _seam_velocity(problem: Any, top_velocity: float) -> tuple[float, int]:
    """The largest feasible seam velocity ``v*`` and the number of controllable-set passes it took.

    ``lo`` is feasible (0: stop at the seam), ``hi`` infeasible (it starts at ``top_velocity``, the largest
    path velocity the limits allow at the seam). Candidates, in this order: the fixed-point step
    ``sqrt(max K_0(v))`` from ``hi`` or from ``lo`` (from a feasible ``v`` it is ``v*`` itself wherever the
    end velocity does not bind the start); at a fixed point, ``lo (1 + rtol)`` to confirm it is the top; below a
    ``hi`` from which ``sd(1)`` cannot be reached at all (the initial one, or an infeasible fixed point),
    ``hi (1 - d)`` for ``d = rtol, 100 rtol, ...`` up to 1 %; else bisection. It stops when ``hi - lo <= rtol hi``."""
    lo, hi = 0.0, top_velocity
    ok, top_hi = _seam_feasible(problem, hi)
    passes, top_lo, shrink = 1, float("nan"), _SEAM_RTOL
    if ok:
        return hi, passes

    def root(x: float) -> float:
        return float(np.sqrt(x)) if np.isfinite(x) and x > 0 else float("nan")

    while passes < _SEAM_MAX_ITERATIONS and hi - lo > _SEAM_RTOL * hi:
        from_hi, from_lo = root(top_hi), root(top_lo)
        fixed_point = False
        if lo < from_hi < hi:
            candidate = from_hi
        elif lo < from_lo < hi and from_lo > lo * (1.0 + _SEAM_RTOL):
            candidate, fixed_point = from_lo, True
        elif np.isfinite(from_lo) and from_lo <= lo * (1.0 + _SEAM_RTOL) and lo * (1.0 + _SEAM_RTOL) < hi:
            candidate = lo * (1.0 + _SEAM_RTOL)  # at the fixed point: is it the top?
        elif shrink <= 0.01 and hi * (1.0 - shrink) > lo:
            candidate, shrink = hi * (1.0 - shrink), shrink * 100.0
        else:
            candidate = 0.5 * (lo + hi)
        ok, top = _seam_feasible(problem, candidate)
        passes += 1
        if ok:
            lo, top_lo = candidate, top
        else:
            hi, top_hi = candidate, top
            if fixed_point:  # the top lies just below the fixed point: climb down from it
                shrink = _SEAM_RTOL
    return lo, passes


def periodic_time_optimal_law(
    path: PeriodicJointPath, limits: RateLimits, *, gridpoints: int, tool_speed: Any, stop_and_go: bool = True
) -> tuple[TimeLaw | None, dict[str, Any]]:
    """The fastest law with ``sd(0) = sd(1)`` under the limits (module docstring).

    Parameters
    ----------
    path : PeriodicJointPath
        The closed path ``q(s)``.
    limits : RateLimits
        The limits (torques included when given).
    gridpoints : int
        toppra's equal steps of ``s``.
    tool_speed : callable
        ``|dp/ds|`` at path parameters ``s``, for a tool speed limit (``limits.tool_speed``).
    stop_and_go : bool
        Also report the cycle time of the law that stops at the seam (``sd(0) = sd(1) = 0``).

    Returns
    -------
    tuple
        ``(law, details)``: the :class:`TimeLaw` (``None`` when toppra fails) and a dict with the seam's path
        velocity, the controllable-set passes it took, the stop-and-go cycle time, or the ``reason``.
    """
    problem = _toppra_problem(path, limits, gridpoints, tool_speed)
    # the feasible sets on a problem of their own: toppra's controllable sets fail on one that computed them
    X = _toppra_problem(path, limits, gridpoints, tool_speed).compute_feasible_sets()
    v, passes = _seam_velocity(problem, float(np.sqrt(max(0.0, min(X[0, 1], X[-1, 1])))))
    details: dict[str, Any] = {"seam_path_velocity": v, "seam_passes": passes}
    for attempt in range(4):
        out = problem.compute_parameterization(v, v)
        sd = None if out[1] is None else np.asarray(out[1], dtype=np.float64)
        if sd is not None and np.all(np.isfinite(sd)) and sd[0] == sd[-1]:
            details["seam_path_velocity"] = float(sd[0])
            stop = problem.compute_parameterization(0.0, 0.0)[1] if stop_and_go else None
            if stop is not None and np.all(np.isfinite(stop)):
                details["stop_and_go_cycle_time_s"] = TimeLaw.from_velocities(problem.gridpoints, stop).duration
            return TimeLaw.from_velocities(np.asarray(problem.gridpoints, dtype=np.float64), sd), details
        v *= 1.0 - 1e-6 * 10**attempt  # toppra's forward pass lowered the start: retry a hair lower
    details["reason"] = f"toppra found no parametrisation with seam path velocity {v:.6g} 1/s"
    return None, details


def time_optimal_law(
    path: Any, limits: RateLimits, *, gridpoints: int, sd_start: float, sd_end: float, tool_speed: Any = None
) -> tuple[TimeLaw | None, str]:
    """The fastest law from path velocity ``sd_start`` at ``s = 0`` to ``sd_end`` at ``s = 1`` (toppra).

    Parameters
    ----------
    path : PeriodicJointPath or LinePath
        Any path ``q(s)`` (``path(s, order)``, ``path.n``) over ``[0, 1]``.
    limits : RateLimits
        The limits.
    gridpoints : int
        toppra's equal steps of ``s``.
    sd_start : float
        The path velocity at ``s = 0``, 1/s.
    sd_end : float
        The path velocity at ``s = 1``, 1/s.
    tool_speed : callable, optional
        ``|dp/ds|`` at path parameters ``s``, for a tool speed limit.

    Returns
    -------
    tuple
        ``(law, reason)``: the :class:`TimeLaw`, its end velocities exactly as asked (toppra's may differ by
        rounding), and ``""``; or ``None`` and why toppra found none.
    """
    problem = _toppra_problem(path, limits, gridpoints, tool_speed)
    out = problem.compute_parameterization(sd_start, sd_end)
    sd = None if out[1] is None else np.asarray(out[1], dtype=np.float64).copy()
    if sd is None or not np.all(np.isfinite(sd)):
        return None, f"toppra found no law from path velocity {sd_start:.6g} to {sd_end:.6g} 1/s"
    for k, want in ((0, sd_start), (-1, sd_end)):
        if abs(sd[k] - want) > 1e-6 * max(1.0, want):
            return None, f"toppra could not reach path velocity {want:.6g} 1/s (got {sd[k]:.6g})"
        sd[k] = want
    return TimeLaw.from_velocities(np.asarray(problem.gridpoints, dtype=np.float64), np.maximum(sd, 0.0)), ""


def constant_speed_law(path: PeriodicJointPath, *, speed: float, gridpoints: int, tool_speed: Any) -> TimeLaw:
    """The law that keeps ``|dp/dt| = speed`` at every gridpoint: ``sd(s) = speed / |dp/ds|``.

    Parameters
    ----------
    path : PeriodicJointPath
        The closed path ``q(s)``.
    speed : float
        The tool speed, task units per second.
    gridpoints : int
        Equal steps of ``s``.
    tool_speed : callable
        ``|dp/ds|`` at path parameters ``s``.

    Returns
    -------
    TimeLaw
        The law at the gridpoints.

    Raises
    ------
    InvalidArgumentError
        Naming ``tool_speed`` where the tool stops on the path (no constant speed passes there).
    """
    grid = np.linspace(0.0, 1.0, gridpoints + 1)
    rate = np.asarray(tool_speed(grid), dtype=np.float64)
    top = float(np.max(rate))
    if not np.all(rate > 1e-9 * max(top, 1e-300)):
        k = int(np.argmin(rate))
        raise InvalidArgumentError(
            "tool_speed", f"the tool stops on the path at s = {grid[k]:.4f}: no constant tool speed passes there"
        )
    return TimeLaw.from_velocities(grid, speed / rate)
