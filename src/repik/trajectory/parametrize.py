"""From a closed joint path to a cycle a controller can run: :func:`time_parametrize`."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import positive_float, positive_int
from repik.errors import InvalidArgumentError
from repik.limits import check_gridpoints, check_timed_samples
from repik.loops import Loop
from repik.robots.base import Kinematics
from repik.status import Status
from repik.task import complete_loop
from repik.tracking.result import loop_length
from repik.trajectory.dynamics import TorqueModel
from repik.trajectory.limits import RateLimits, resolve_limits, tool_rows, tool_speed_unit
from repik.trajectory.path import PeriodicJointPath
from repik.trajectory.result import Trajectory, joint_rates
from repik.trajectory.smooth import SmoothLaw, lowered_profile, smooth_periodic_law
from repik.trajectory.timing import constant_speed_law, periodic_time_optimal_law

__all__ = ["cycle_times", "time_parametrize"]

FloatArray = NDArray[np.float64]

#: the time law is slowed by at most this many rounds until every sample respects the limits
_SCALE_ROUNDS = 12
#: rounds of lowering toppra's profile where the law opened from it breaks a limit (then the whole cycle is slowed)
_LOWER_ROUNDS = 2
#: a cycle at least this long (s) is blamed on the limit or speed that makes it so, not on the sample rate
_LONG_CYCLE_S = 3600.0


def _joint_path(robot: Kinematics, path: Any, s: ArrayLike | None, closure_tol: float) -> PeriodicJointPath:
    if hasattr(path, "path") and hasattr(path, "status"):  # a SolveResult or TrackResult
        if str(path.status) != Status.OK:
            raise InvalidArgumentError("path", f"the run failed ({path.status}: {path.reason}): no loop to time")
        path = path.path
    arr = np.asarray(path, dtype=np.float64) if not isinstance(path, PeriodicJointPath) else None
    if arr is not None and (arr.ndim != 2 or arr.shape[-1] != robot.n):
        raise InvalidArgumentError("path", f"expected a joint path (S, {robot.n}), got shape {arr.shape}")
    return path if arr is None else PeriodicJointPath(arr, s=s, closure_tol=closure_tol)


def _check_loop(robot: Kinematics, loop: Loop | None) -> Loop | None:
    if loop is None:
        return None
    if not callable(loop):
        raise InvalidArgumentError("loop", f"expected a loop x(s) (a callable), got {type(loop).__name__}")
    d = np.asarray(robot.fk(np.zeros(robot.n))).shape[-1]
    x = np.asarray(loop(np.array([0.0, 0.5])), dtype=np.float64)
    if x.shape != (2, d):
        raise InvalidArgumentError("loop", f"gives task points of shape {x.shape[1:]}, the robot's task has {d}")
    return loop


def _tool_speed(robot: Kinematics, q: FloatArray, qd: FloatArray, rows: slice) -> FloatArray:
    """The tool's speed ``|J(q) qd|`` per sample."""
    return np.linalg.norm(np.einsum("...mn,...n->...m", np.asarray(robot.jacobian(q))[..., rows, :], qd), axis=-1)


def _samples(law: SmoothLaw, rate: float, n: int) -> tuple[FloatArray, tuple[FloatArray, FloatArray, FloatArray]]:
    check_timed_samples("sample_rate", rate, duration_s=law.duration, rate=rate, n=n)
    count = max(int(np.ceil(law.duration * rate)), 8)
    t = np.asarray(np.arange(count) * (law.duration / count), dtype=np.float64)
    return t, law(t)


def _check_duration(
    robot: Kinematics, jpath: PeriodicJointPath, limits: RateLimits, tool_speed: float | None, rate: float
) -> None:
    """Refuse, before the time law is computed, a cycle whose samples cannot fit: its duration is at least
    each joint's travel over its velocity limit and the tool's (chord) length over a tool speed; the error
    names the option that makes the cycle longest (``vmax``, ``tool_speed``, ``max_tool_speed``), else the rate."""
    q = jpath.samples
    travel = np.sum(np.abs(np.diff(q, axis=0)), axis=0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        by_joint = np.where(travel > 0, travel / limits.velocity, 0.0)
    bounds = {"vmax": float(np.max(by_joint)) if limits.velocity_source == "user" else 0.0}
    speed = tool_speed if tool_speed is not None else limits.tool_speed
    if speed is not None:
        x = np.asarray(robot.fk(q), dtype=np.float64)[..., tool_rows(robot)]
        with np.errstate(over="ignore"):
            chord = float(np.sum(np.linalg.norm(np.diff(x, axis=0), axis=-1))) / speed
        bounds["tool_speed" if tool_speed is not None else "max_tool_speed"] = chord
    duration = max(float(np.max(by_joint)), *bounds.values())
    # a cycle longer than an hour is what a limit or speed given makes too long; else the rate is too high
    culprits = {k: v for k, v in bounds.items() if v > _LONG_CYCLE_S}
    argument = max(culprits, key=lambda k: culprits[k]) if culprits else "sample_rate"
    values = {"vmax": limits.velocity.tolist(), "tool_speed": tool_speed, "max_tool_speed": limits.tool_speed}
    value = values.get(argument, rate)
    check_timed_samples(argument, value, duration_s=duration, rate=rate, n=robot.n, at_least=True)


def _task_errors(robot: Kinematics, loop: Loop, s: FloatArray, q: FloatArray) -> FloatArray:
    x = np.asarray(loop(s), dtype=np.float64)
    return np.asarray(np.linalg.norm(robot.task_error(x, robot.fk(q)), axis=-1), dtype=np.float64)


def _off_loop(robot: Kinematics, jpath: PeriodicJointPath, loop: Loop | None, task_tol: float) -> str | None:
    """Why the path's own samples do not trace ``loop`` (their largest task error, above ``task_tol``), or None."""
    if loop is None:
        return None
    err = _task_errors(robot, loop, jpath.knots, jpath.samples)
    k = int(np.argmax(err))
    if err[k] <= task_tol:
        return None
    return (
        f"the path does not trace the loop: its task error is {err[k]:.3g} at s = {jpath.knots[k]:.4f}, "
        f"above task_tol = {task_tol:g} (is it the loop's path?)"
    )


def _infeasible_speed(
    speed: float, unit: str, s: FloatArray, v: FloatArray, a: FloatArray, names: tuple[str, ...]
) -> InvalidArgumentError:
    """The error for a constant tool speed a joint cannot keep: its rates scale as ``speed`` (velocity) and
    ``speed^2`` (acceleration), so the highest feasible speed follows from the worst ratio."""
    with np.errstate(divide="ignore"):
        by_v, by_a = 1.0 / v.max(axis=0), 1.0 / np.sqrt(a.max(axis=0))  # per joint
    factor = np.minimum(by_v, by_a)
    j = int(np.argmin(factor))
    what, ratio = ("velocity", v[:, j]) if by_v[j] <= by_a[j] else ("acceleration", a[:, j])
    k = int(np.argmax(ratio))
    feasible = np.floor(speed * float(factor[j]) * 1e4) / 1e4
    return InvalidArgumentError(
        "tool_speed",
        f"joint {names[j]!r} cannot keep up at {speed:g} {unit}: at s = {s[k]:.4f} it needs {ratio[k]:.4g} times "
        f"its {what} limit; the highest feasible constant tool speed is {feasible:.4g} {unit}",
    )


@dataclass(frozen=True)
class _Setup:
    """The checked arguments of :func:`time_parametrize` and what follows from them."""

    jpath: PeriodicJointPath
    loop: Loop | None
    limits: RateLimits
    rows: slice
    names: tuple[str, ...]
    gridpoints: int
    sample_rate: float
    tool_speed: float | None
    mode: str
    common: dict[str, Any]

    def tool_rate(self, robot: Kinematics) -> Any:
        def rate(grid: FloatArray) -> FloatArray:
            return np.linalg.norm(self.jpath.tool_derivative(robot, grid, self.rows), axis=-1)

        return rate


def _setup(robot: Kinematics, path: Any, opts: dict[str, Any]) -> _Setup:
    """Check every argument of :func:`time_parametrize` (``opts``: its keywords) before any work."""
    if not hasattr(robot, "n") or not hasattr(robot, "jacobian"):
        raise InvalidArgumentError("robot", "does not implement the Kinematics protocol")
    jpath = _joint_path(robot, path, opts["s"], opts["closure_tol"])
    loop = _check_loop(robot, complete_loop(robot, opts["loop"], jpath.samples[0]))  # a position loop: fk(entry)'s rest
    torques = TorqueModel(robot) if opts["torque_limits"] else None
    max_tool_speed, tool_speed = opts["max_tool_speed"], opts["tool_speed"]
    limits = resolve_limits(robot, vmax=opts["vmax"], amax=opts["amax"], max_tool_speed=max_tool_speed, torques=torques)
    gridpoints = positive_int(opts["gridpoints"], "gridpoints", minimum=8)
    sample_rate = positive_float(opts["sample_rate"], "sample_rate")
    positive_float(opts["task_tol"], "task_tol")
    if tool_speed is not None:
        tool_speed = positive_float(tool_speed, "tool_speed")
        if max_tool_speed is not None:
            raise InvalidArgumentError("max_tool_speed", "give either tool_speed (constant) or max_tool_speed")
    check_gridpoints("gridpoints", gridpoints, gridpoints=gridpoints, n=robot.n)
    _check_duration(robot, jpath, limits, tool_speed, sample_rate)
    names = tuple(getattr(robot, "joint_names", None) or (f"joint{i + 1}" for i in range(robot.n)))
    common: dict[str, Any] = dict(
        vmax=limits.velocity, amax=limits.acceleration, velocity_limit_source=limits.velocity_source,
        acceleration_limit_source=limits.acceleration_source, length=float(loop_length(jpath.samples)),
        joint_names=names, tool_speed=tool_speed, max_tool_speed=limits.tool_speed,
    )  # fmt: skip
    mode = "time-optimal" if tool_speed is None else "constant-tool-speed"
    return _Setup(jpath, loop, limits, tool_rows(robot), names, gridpoints, sample_rate, tool_speed, mode, common)


def time_parametrize(
    robot: Kinematics,
    path: Any,
    *,
    loop: Loop | None = None,
    vmax: ArrayLike | float | None = None,
    amax: ArrayLike | float | None = None,
    tool_speed: float | None = None,
    max_tool_speed: float | None = None,
    s: ArrayLike | None = None,
    gridpoints: int = 1000,
    sample_rate: float = 1000.0,
    closure_tol: float = 1e-6,
    task_tol: float = 1e-3,
    torque_limits: bool = False,
) -> Trajectory:
    """Time one cycle of a closed joint path so that it repeats with no stop and no jump at the seam.

    The path is interpolated by a periodic C2 spline ``q(s)``. Without ``tool_speed`` the cycle follows
    toppra's time-optimal periodic law (on ``gridpoints`` equal steps of ``s``; the seam velocity is the
    largest that consecutive cycles can share, :mod:`repik.trajectory.timing`), smoothed so that the joint
    accelerations are continuous (:mod:`repik.trajectory.smooth`; ``details["time_optimal_cycle_time_s"]`` is
    toppra's cycle, ``details["smoothness_cost"]`` the relative price). With ``tool_speed`` the tool moves at
    that constant speed. The law is checked at ``sample_rate`` Hz and at and between its gridpoints, and slowed
    uniformly (``time_scale``) until every limit holds.

    Parameters
    ----------
    robot : Kinematics
        The arm.
    path : array_like or SolveResult or TrackResult
        The closed loop ``(S, n)`` radians, sampled at equal steps of ``s`` over ``[0, 1]`` (or at ``s``), its
        last sample the first one again (within ``closure_tol``), or a successful result carrying one.
    loop : Loop, optional
        The task loop the path tracks, to measure the task error of the timed trajectory; a path whose own
        samples miss it by more than ``task_tol`` is not timed (status ``timing_failed``, the error and where).
    vmax : float or array_like, optional
        Joint velocity limits (rad/s, m/s for prismatic joints), one value or one per joint; default: the
        robot's (``UrdfArm.velocity_limits``); no default beyond it (an error naming ``vmax``).
    amax : float or array_like, optional
        Joint acceleration limits (rad/s², m/s²), likewise (:mod:`repik.robots.rates` has published ones).
    tool_speed : float, optional
        A constant tool speed (task units per second) instead of the time-optimal law.
    max_tool_speed : float, optional
        An upper bound on the tool's speed, task units per second (:mod:`repik.trajectory.limits`).
    s : array_like, optional
        The loop parameter of the samples (default: equal steps over ``[0, 1]``).
    gridpoints : int
        Equal steps of ``s`` of the time-optimal problem, and the gridpoints of the law.
    sample_rate : float
        Rate of the returned samples and of the dense check, Hz.
    closure_tol : float
        How far (radians) the last sample may be from the first.
    task_tol : float
        The largest task error (task units) the path's own samples may have against ``loop``.
    torque_limits : bool
        Limit the joint torques too (Pinocchio's inverse dynamics, the URDF's efforts); ``amax`` may then be
        left out. ``details["kinematic_cycle_time_s"]``: the cycle without them; ``details["peak_torque_ratio"]``.

    Returns
    -------
    Trajectory
        One cycle: times, positions, velocities, accelerations, the cycle time and the peak ratios to the
        limits; ``status`` ``timing_failed`` with ``reason`` when toppra finds no law.

    Raises
    ------
    InvalidArgumentError
        For a bad argument, named: a path that does not close, limits of the wrong size, a constant tool speed
        a joint cannot keep up with (naming the joint, ``s`` and the highest feasible speed).

    Examples
    --------
    >>> import numpy as np, repik
    >>> arm = repik.robots.PlanarArm([1, 1, 1])
    >>> loop = repik.loops.Circle((1.5, 0.5), 0.9)
    >>> cycle = repik.time_parametrize(arm, repik.solve(arm, loop, np.deg2rad([51, -34, -52])), loop=loop,
    ...                               vmax=1.0, amax=1.0)  # a planar arm has no rate limits of its own
    >>> print(cycle.status, cycle.mode)
    ok time-optimal
    """
    opts = dict(
        loop=loop, vmax=vmax, amax=amax, tool_speed=tool_speed, max_tool_speed=max_tool_speed, s=s,
        gridpoints=gridpoints, sample_rate=sample_rate, closure_tol=closure_tol, task_tol=task_tol,
        torque_limits=torque_limits,
    )  # fmt: skip
    setup = _setup(robot, path, opts)
    details: dict[str, Any] = {"gridpoints": setup.gridpoints, "path_closure": setup.jpath.closure}
    off_loop = _off_loop(robot, setup.jpath, setup.loop, task_tol)
    if off_loop is not None:
        return _failed(off_loop, setup, details, robot.n)
    law = _cycle_law(robot, setup, setup.limits, details)
    if law is None:
        return _failed(str(details.pop("reason", "toppra failed")), setup, details, robot.n)
    if setup.limits.torques is not None:
        details["kinematic_cycle_time_s"] = _kinematic_cycle_time(robot, setup)
    return _timed(robot, setup, law, details)


def _cycle_law(
    robot: Kinematics, setup: _Setup, limits: RateLimits, details: dict[str, Any], *, stop_and_go: bool = True
) -> SmoothLaw | None:
    """The cycle's C2 law before the dense check: toppra's periodic law smoothed, or the constant tool speed's
    profile interpolated; ``None`` (the reason in ``details``) when toppra fails or its law stops."""
    rate = setup.tool_rate(robot)
    jpath, grid = setup.jpath, setup.gridpoints
    if setup.tool_speed is not None:
        exact = constant_speed_law(jpath, speed=setup.tool_speed, gridpoints=grid, tool_speed=rate)
        return smooth_periodic_law(exact.s, exact.sd**2, window=0.0)
    law, info = periodic_time_optimal_law(jpath, limits, gridpoints=grid, tool_speed=rate, stop_and_go=stop_and_go)
    details.update(info)
    if law is None:
        return None
    details["time_optimal_cycle_time_s"] = law.duration
    if not np.all(law.sd > 0):
        details["reason"] = f"the time-optimal law stops on the path at s = {law.s[int(np.argmin(law.sd))]:.4f}"
        return None
    target = law.sd**2
    smooth = smooth_periodic_law(law.s, target)
    for _ in range(_LOWER_ROUNDS):  # lower the target where the opened law breaks a limit, not the whole cycle
        s, sd, sdd = smooth.check_points()
        _, qd, qdd = joint_rates(jpath, s, sd, sdd)
        ratio = np.maximum((np.abs(qd) / limits.velocity) ** 2, np.abs(qdd) / limits.acceleration).max(axis=1)
        if ratio.max() <= 1.0:
            break
        target = lowered_profile(target, s, ratio)
        smooth = smooth_periodic_law(law.s, target)
    return smooth


def _kinematic_cycle_time(robot: Kinematics, setup: _Setup) -> float | None:
    """The cycle time without the torque limits (None without acceleration limits)."""
    limits = replace(setup.limits, torques=None)
    if not np.all(np.isfinite(limits.acceleration)):
        return None
    law = _cycle_law(robot, setup, limits, {}, stop_and_go=False)
    return None if law is None else _within_limits(robot, setup, law, limits)[0].duration


def _failed(reason: str, setup: _Setup, details: dict[str, Any], n: int) -> Trajectory:
    """A loop that was not timed: no samples, NaN figures, status ``timing_failed`` and ``reason``."""
    empty, nan_n = np.zeros((0, n)), np.full(n, np.nan)
    return Trajectory(
        status=Status.TIMING_FAILED, reason=reason, mode=setup.mode, t=np.zeros(0), s=np.zeros(0), q=empty,
        qd=empty, qdd=empty, cycle_time_s=float("nan"), peak_velocity_ratio=nan_n, peak_acceleration_ratio=nan_n,
        max_task_error=float("nan"), details=details, **setup.common,
    )  # fmt: skip


def _timed(robot: Kinematics, setup: _Setup, law: SmoothLaw, details: dict[str, Any]) -> Trajectory:
    """The cycle within the limits, with its samples, peak ratios, task error and tool speeds."""
    law, scale, (t, ss, q, qd, qdd), (v_all, a_all) = _within_limits(robot, setup, law, setup.limits)
    jpath, loop = setup.jpath, setup.loop
    if "time_optimal_cycle_time_s" in details:
        details["smoothness_cost"] = law.duration / details["time_optimal_cycle_time_s"] - 1.0
    tool = _tool_speed(robot, q, qd, setup.rows)
    if setup.limits.torques is not None:
        details["peak_torque_ratio"] = np.max(setup.limits.torques.ratio(q, qd, qdd), axis=0).tolist()
    err = float("nan")
    if loop is not None:
        mid = 0.5 * (jpath.knots[:-1] + jpath.knots[1:])
        err = float(np.max(_task_errors(robot, loop, np.concatenate([ss, mid]), np.concatenate([q, jpath(mid)]))))
    return Trajectory(
        status=Status.OK, reason="", mode=setup.mode, t=t, s=ss, q=q, qd=qd, qdd=qdd, cycle_time_s=law.duration,
        peak_velocity_ratio=np.max(v_all, axis=0), peak_acceleration_ratio=np.max(a_all, axis=0),
        max_task_error=err, tool_speed_range=(float(tool.min()), float(tool.max())), time_scale=scale,
        details=details, _path=jpath, _law=law, **setup.common,
    )  # fmt: skip


def _within_limits(
    robot: Kinematics, setup: _Setup, law: SmoothLaw, limits: RateLimits
) -> tuple[SmoothLaw, float, tuple[FloatArray, ...], tuple[FloatArray, FloatArray]]:
    """The law slowed uniformly until every sample and check point is within the limits (a constant tool speed
    that a joint cannot keep raises), its slow-down, the samples ``(t, s, q, qd, qdd)`` and the velocity and
    acceleration ratios at the samples and check points."""
    jpath, rows, tool_speed = setup.jpath, setup.rows, setup.tool_speed
    check = law.check_points()
    cq, cqd, cqdd = joint_rates(jpath, *check)
    cv, ca = np.abs(cqd) / limits.velocity, np.abs(cqdd) / limits.acceleration
    tool_limit = limits.tool_speed
    ctool = _tool_speed(robot, cq, cqd, rows) if tool_limit is not None else np.zeros(0)
    scale, rounds = 1.0, 0
    while True:  # at most _SCALE_ROUNDS rounds
        rounds += 1
        t, (ss, sd, u) = _samples(law, setup.sample_rate, robot.n)
        q, qd, qdd = joint_rates(jpath, ss, sd, u)
        v, a = np.abs(qd) / limits.velocity, np.abs(qdd) / limits.acceleration
        v_all, a_all = np.concatenate([v, cv / scale]), np.concatenate([a, ca / scale**2])
        if tool_speed is not None:
            if v_all.max() > 1.0 + 1e-9 or a_all.max() > 1.0 + 1e-9:
                s_all = np.concatenate([ss, check[0]])
                raise _infeasible_speed(tool_speed, tool_speed_unit(robot), s_all, v_all, a_all, setup.names)
            break
        k = max(float(v_all.max()), float(np.sqrt(a_all.max())))
        if limits.torques is not None:
            k = max(k, limits.torques.slowdown(q, qd, qdd))
        if tool_limit is not None:
            tool = _tool_speed(robot, q, qd, rows)
            k = max(k, float(np.concatenate([tool, ctool / scale]).max()) / tool_limit)
        if k <= 1.0 or rounds == _SCALE_ROUNDS:
            break
        k *= 1.0 + 1e-12
        law, scale = law.scaled(k), scale * k
    return law, scale, (t, ss, q, qd, qdd), (v_all, a_all)


def cycle_times(
    robot: Kinematics,
    paths: ArrayLike,
    *,
    mask: ArrayLike | None = None,
    vmax: ArrayLike | float | None = None,
    amax: ArrayLike | float | None = None,
    max_tool_speed: float | None = None,
    gridpoints: int = 1000,
    closure_tol: float = 1e-6,
) -> FloatArray:
    """Time-optimal periodic cycle times ``(...)`` seconds of closed joint paths ``(..., S, n)``: toppra's
    optimum, ``details["time_optimal_cycle_time_s"]`` of :func:`time_parametrize` (whose smoothed cycle, with
    continuous accelerations, is slower by ``details["smoothness_cost"]``, about 1 to 4 %): the objective of an
    entry search on cycle time. NaN where ``mask`` ``(...)`` is false,
    where a path has NaN or is not closed, and where toppra fails.

    Parameters
    ----------
    robot : Kinematics
        The arm.
    paths : array_like
        Closed joint paths ``(..., S, n)`` radians.
    mask : array_like, optional
        Booleans ``(...)``: which paths to time (default: all).
    vmax : float or array_like, optional
        As for :func:`time_parametrize`.
    amax : float or array_like, optional
        As for :func:`time_parametrize`.
    max_tool_speed : float, optional
        As for :func:`time_parametrize`.
    gridpoints : int
        Equal steps of ``s`` of the time-optimal problem.
    closure_tol : float
        How far (radians) a path's last sample may be from its first.

    Returns
    -------
    ndarray
        Cycle times ``(...)`` seconds, NaN where not timed.

    Raises
    ------
    InvalidArgumentError
        Naming ``paths`` for a wrong shape, or a limit of the wrong size.
    """
    q = np.asarray(paths, dtype=np.float64)
    if q.ndim < 2 or q.shape[-1] != robot.n:
        raise InvalidArgumentError("paths", f"expected joint paths (..., S, {robot.n}), got shape {q.shape}")
    flat = q.reshape(-1, *q.shape[-2:])
    keep = np.ones(len(flat), dtype=bool) if mask is None else np.asarray(mask, dtype=bool).reshape(-1)
    limits = resolve_limits(robot, vmax=vmax, amax=amax, max_tool_speed=max_tool_speed)
    gridpoints = positive_int(gridpoints, "gridpoints", minimum=8)
    check_gridpoints("gridpoints", gridpoints, gridpoints=gridpoints, n=robot.n)
    rows = tool_rows(robot)
    out = np.full(len(flat), np.nan)
    for b in np.flatnonzero(keep):
        if not np.all(np.isfinite(flat[b])) or np.max(np.abs(flat[b, -1] - flat[b, 0])) > closure_tol:
            continue
        jpath = PeriodicJointPath(flat[b], closure_tol=closure_tol)

        def tool_rate(grid: FloatArray, jpath: PeriodicJointPath = jpath) -> FloatArray:
            return np.linalg.norm(jpath.tool_derivative(robot, grid, rows), axis=-1)

        law, _ = periodic_time_optimal_law(
            jpath, limits, gridpoints=gridpoints, tool_speed=tool_rate, stop_and_go=False
        )
        if law is not None:
            out[b] = law.duration
    return out.reshape(q.shape[:-2])
