"""The whole timed motion a robot runs: from home to the loop's entry, up to speed, N cycles, down to rest, home.

:func:`plan_motion` returns a :class:`TimedMotion`, a sequence of :class:`Segment` s, each a path ``q(s)`` and a
time law ``s(t)``: :class:`~repik.trajectory.timing.TimeLaw` (toppra's) for the approach and return,
:class:`~repik.trajectory.smooth.SmoothLaw` (C2) for the ramps and cycles:

1. ``approach``: home to the entry along the straight line in joint space, at rest at both ends, time-optimal
   under the limits (toppra); the line is checked, like the loop, with the constraint objects of
   :mod:`repik.constraints` (joint limits, self-collision, obstacles), between its samples too.
2. ``ramp-up``: one lap of the loop (more where the limits need them) from rest at the entry into the cycle:
   the cycle's path velocity profile scaled by ``(1 - (1 - s)^3)^(4/3)`` (:func:`~repik.trajectory.smooth.ramp_law`).
3. ``cycle 1`` ... ``cycle N``: the periodic cycle of :func:`~repik.time_parametrize`.
4. ``ramp-down``: the mirror image, from the cycle to rest at the entry.
5. ``return``: the approach's line back home, rest to rest.

Positions and velocities are continuous everywhere. Accelerations are continuous from the start of the
ramp-up to the end of the ramp-down (the cycle's law is C2, its seams and the ramps' junctions too, and the
ramps leave and reach rest with no acceleration); they jump inside the approach and return (toppra's laws,
bang-bang) and where these meet the ramps. The
limits hold at every sample and check point: where a ramp exceeds one it takes more laps, then (a time-optimal
cycle) the loop's three laws are slowed by one common factor; the approach and return each by their own.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._atomic import atomic_write
from repik._validation import positive_float, positive_int
from repik.constraints.apply import resolve_constraints
from repik.constraints.base import check_all
from repik.errors import InvalidArgumentError, RepikError
from repik.status import Status
from repik.trajectory.dynamics import TorqueModel
from repik.trajectory.limits import RateLimits, resolve_limits
from repik.trajectory.line import LinePath, check_home
from repik.trajectory.parametrize import time_parametrize
from repik.trajectory.result import Trajectory, joint_rates
from repik.trajectory.smooth import SmoothLaw, ramp_law
from repik.trajectory.timing import TimeLaw, time_optimal_law

__all__ = ["LinePath", "Segment", "TimedMotion", "check_home", "plan_motion"]

FloatArray = NDArray[np.float64]

_ROUNDS = 4
#: the ramps into and out of the cycle take this many laps, the fewest within the limits
_RAMP_LAPS = (1, 2, 3, 4, 6, 8)
Law = TimeLaw | SmoothLaw


@dataclass(frozen=True)
class Segment:
    """One part of a :class:`TimedMotion`: a path ``q(s)`` run by a time law ``s(t - start)``.

    Attributes
    ----------
    name : str
        ``approach``, ``ramp-up``, ``cycle 1`` .. ``cycle N``, ``ramp-down`` or ``return``.
    kind : str
        The name without the cycle's number (``cycle``).
    start : float
        When the segment starts in the motion, seconds.
    end : float
        When it ends, seconds.
    path : PeriodicJointPath or LinePath
        Its path ``q(s)``: the loop's spline (``s`` over one or more laps), or the line to or from home.
    law : SmoothLaw or TimeLaw
        Its time law: C2 (:class:`~repik.trajectory.smooth.SmoothLaw`) on the loop, toppra's
        (:class:`~repik.trajectory.timing.TimeLaw`) on the lines.
    """

    name: str
    kind: str
    start: float
    end: float
    path: Any = field(repr=False)
    law: TimeLaw | SmoothLaw = field(repr=False)

    @property
    def duration(self) -> float:
        """``end - start``, seconds."""
        return self.end - self.start

    def at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The segment at motion times ``t`` (clipped to the segment).

        Parameters
        ----------
        t : array_like
            Times in the motion, seconds (any shape).

        Returns
        -------
        tuple of ndarray
            ``(s, q, qd, qdd)``: the path parameter ``t.shape``, and positions, velocities, accelerations
            ``t.shape + (n,)``.
        """
        tau = np.clip(np.asarray(t, dtype=np.float64) - self.start, 0.0, self.law.duration)
        s, sd, u = self.law(tau)
        return (s, *joint_rates(self.path, s, sd, u))


@dataclass(frozen=True)
class TimedMotion:
    """The whole motion (module docstring): segments in time order from ``t = 0`` to :attr:`duration`.

    Attributes
    ----------
    status : Status
        ``Status.OK``, or why the motion could not be planned (no segments then).
    reason : str
        Why not, in words (``""`` when ok).
    segments : tuple of Segment
        The segments in time order, each starting where the one before ends.
    joint_names : tuple of str
        The joints' names (the URDF's).
    cycles : int
        The number of cycles.
    home : ndarray or None
        Home ``(n,)`` radians (``None``: the motion starts and ends at the entry).
    entry : ndarray
        The loop's entry ``(n,)`` radians.
    cycle : Trajectory
        The periodic cycle on its own (:func:`~repik.time_parametrize`).
    limits : RateLimits
        The limits the motion respects.
    cycle_time_s : float
        The cycle's period in the motion: ``cycle.cycle_time_s`` times any common slow-down of the loop's laws.
    kinematic_cycle_time_s : float or None
        The cycle time without the torque limits (``None`` when they are off).
    time_scale : float
        The cycle's slow-down in the motion (``cycle.time_scale``, times the common factor of the ramps).
    peak_velocity_ratio : ndarray
        The largest ``|qd_i| / vmax_i`` over every segment ``(n,)``.
    peak_acceleration_ratio : ndarray
        The largest ``|qdd_i| / amax_i`` over every segment ``(n,)``.
    peak_torque_ratio : ndarray
        The largest ``|tau_i| / effort_i`` ``(n,)`` (NaN without torque limits).
    approach_clearance_m : float
        The approach line's smallest distance to a collision, metres (NaN where nothing measures one).
    """

    status: Status
    reason: str
    segments: tuple[Segment, ...]
    joint_names: tuple[str, ...]
    cycles: int
    home: FloatArray | None
    entry: FloatArray
    cycle: Trajectory
    limits: RateLimits
    cycle_time_s: float = float("nan")
    kinematic_cycle_time_s: float | None = None
    time_scale: float = 1.0
    peak_velocity_ratio: FloatArray = field(default_factory=lambda: np.zeros(0))
    peak_acceleration_ratio: FloatArray = field(default_factory=lambda: np.zeros(0))
    peak_torque_ratio: FloatArray = field(default_factory=lambda: np.zeros(0))
    approach_clearance_m: float = float("nan")

    @property
    def ok(self) -> bool:
        """Whether the motion was planned."""
        return self.status is Status.OK

    @property
    def n(self) -> int:
        """The number of joints."""
        return len(self.joint_names)

    @property
    def duration(self) -> float:
        """The whole motion's duration, seconds (NaN when it failed)."""
        return self.segments[-1].end if self.segments else float("nan")

    def _require(self) -> None:
        if not self.ok:
            raise RepikError(f"the motion failed ({self.status}: {self.reason}): nothing to sample")

    def segment_index(self, t: ArrayLike) -> NDArray[np.intp]:
        """The segment each time falls in (a junction belongs to the segment it starts).

        Parameters
        ----------
        t : array_like
            Seconds from the start of the motion, any shape.

        Returns
        -------
        ndarray
            Indices into :attr:`segments`, ``t.shape``.

        Raises
        ------
        RepikError
            For a motion that failed.
        """
        self._require()
        starts = np.array([seg.start for seg in self.segments])
        return np.clip(np.searchsorted(starts, np.asarray(t, dtype=np.float64), side="right") - 1, 0, len(starts) - 1)

    def at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The motion at times ``t``.

        Parameters
        ----------
        t : array_like
            Times ``(...)`` in ``[0, duration]``, seconds.

        Returns
        -------
        tuple of ndarray
            ``(q, qd, qdd)``, each ``(..., n)``: radians, rad/s, rad/s².

        Raises
        ------
        RepikError
            For a motion that failed.
        """
        t = np.asarray(t, dtype=np.float64)
        index = self.segment_index(t)
        out = [np.empty(t.shape + (self.n,)) for _ in range(3)]
        for i in np.unique(index):
            sel = index == i
            _, *rates = self.segments[i].at(t[sel])
            for o, r in zip(out, rates, strict=True):
                o[sel] = r
        return out[0], out[1], out[2]

    def sample_times(self, rate: float | str = 100.0) -> FloatArray:
        """Sample times from 0 to ``duration``, both included, strictly increasing.

        Parameters
        ----------
        rate : float or "knots"
            Samples per second (every ``1 / rate`` s), or ``"knots"``: every gridpoint of every segment's law.

        Returns
        -------
        ndarray
            The times, seconds.

        Raises
        ------
        InvalidArgumentError
            Naming ``rate`` for a rate that is not positive or a string other than ``"knots"``.
        RepikError
            For a motion that failed.
        """
        self._require()
        if isinstance(rate, str):
            if rate != "knots":
                raise InvalidArgumentError("rate", f"expected a number of samples per second or 'knots', got {rate!r}")
            t = np.concatenate([seg.start + seg.law.t[:-1] for seg in self.segments])  # each junction once
        else:
            rate = positive_float(rate, "rate")
            t = np.arange(int(np.floor(self.duration * rate)) + 1) / rate
            t = np.append(t, self.duration)
        end = self.duration
        t = np.unique(np.clip(t, 0.0, end))
        t = np.append(t[t < end - 1e-6], end)
        return t[np.concatenate([[True], np.diff(t) > 1e-6])]  # junction times that differ by rounding: once

    def write_csv(self, path: str | os.PathLike[str], *, rate: float | str = 100.0) -> Path:
        """The whole motion as CSV (written under a temporary name, then renamed): a header ``t, segment,
        q_<joint>..., qd_<joint>..., qdd_<joint>...`` with the URDF's joint names, one row per sample (s, the
        segment's name, rad, rad/s, rad/s²; full double precision).

        Parameters
        ----------
        path : str or path-like
            The CSV to write.
        rate : float or "knots"
            As for :meth:`sample_times`.

        Returns
        -------
        Path
            The file written.
        """
        t = self.sample_times(rate)
        q, qd, qdd = self.at(t)
        names = [self.segments[i].name for i in self.segment_index(t)]
        header = ["t", "segment"] + [f"{p}_{j}" for p in ("q", "qd", "qdd") for j in self.joint_names]
        out = Path(path)
        with atomic_write(out, "w") as fh:
            fh.write(",".join(header) + "\n")
            for k in range(t.shape[0]):
                row = [repr(float(t[k])), names[k], *(repr(float(v)) for v in (*q[k], *qd[k], *qdd[k]))]
                fh.write(",".join(row) + "\n")
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able summary (seconds, radians).

        Returns
        -------
        dict
            The status, the segments with their times, the cycle and motion times, the peak ratios, home and entry.
        """

        def num(v: Any) -> Any:
            return None if v is None or not np.isfinite(v) else float(v)

        return {
            "status": self.status,
            "reason": self.reason,
            "cycles": self.cycles,
            "duration_s": num(self.duration),
            "cycle_time_s": num(self.cycle_time_s),
            "kinematic_cycle_time_s": num(self.kinematic_cycle_time_s),
            "time_scale": num(self.time_scale),
            "home": None if self.home is None else self.home.tolist(),
            "entry": self.entry.tolist(),
            "segments": [{"name": s.name, "start_s": s.start, "end_s": s.end} for s in self.segments],
            "peak_velocity_ratio": [num(v) for v in self.peak_velocity_ratio],
            "peak_acceleration_ratio": [num(v) for v in self.peak_acceleration_ratio],
            "peak_torque_ratio": [num(v) for v in self.peak_torque_ratio],
            "approach_clearance_m": num(self.approach_clearance_m),
        }


def _ratios(path: Any, law: Law, limits: RateLimits, rate: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``|qd|/vmax``, ``|qdd|/amax`` and ``|tau|/effort`` (zeros without torque limits), each ``(K, n)``, at
    ``rate`` Hz samples of the law and at its check points."""
    count = max(int(np.ceil(law.duration * rate)), 8)
    t = np.linspace(0.0, law.duration, count + 1)
    s, sd, u = (np.concatenate(pair) for pair in zip(law(t), law.check_points(), strict=True))
    q, qd, qdd = joint_rates(path, s, sd, u)
    v, a = np.abs(qd) / limits.velocity, np.abs(qdd) / limits.acceleration
    torque = (
        np.zeros_like(v)
        if limits.torques is None
        else limits.torques.ratio(q[: count + 1], qd[: count + 1], qdd[: count + 1])
    )
    return v, a, torque


def _slowdown(path: Any, law: Law, limits: RateLimits, rate: float) -> float:
    """The factor ``k >= 1`` that brings every sample and check point of the law within the limits."""
    v, a, _ = _ratios(path, law, limits, rate)
    k = max(1.0, float(v.max()), float(np.sqrt(a.max())))
    if limits.torques is not None:
        count = max(int(np.ceil(law.duration * rate)), 8)
        s, sd, u = law(np.linspace(0.0, law.duration, count + 1))
        k = max(k, limits.torques.slowdown(*joint_rates(path, s, sd, u)))
    return k * (1.0 + 1e-12) if k > 1.0 else 1.0


def _failed(status: Status, reason: str, base: dict[str, Any]) -> TimedMotion:
    return TimedMotion(status=status, reason=reason, segments=(), **base)


def _approach(
    robot: Any,
    home: FloatArray,
    entry: FloatArray,
    constraints: tuple[Any, ...],
    limits: RateLimits,
    grid: int,
    rate: float,
) -> tuple[TimeLaw | None, TimeLaw | None, str, Status, float]:
    """The laws home -> entry and entry -> home on the line, after its collision check."""
    line = LinePath(home, entry)
    v = check_all(constraints, line.samples())
    clearance = float(v.min_clearance)
    if str(v.status) != "ok":
        return None, None, f"the approach from home to the entry: {v.reason}", Status(v.status), clearance
    laws = []
    for path in (line, LinePath(entry, home)):
        law, why = time_optimal_law(path, limits, gridpoints=grid, sd_start=0.0, sd_end=0.0)
        if law is None:  # toppra's solver fails on very short lines (a home 1e-4 rad from the entry)
            law = _line_law(path, limits, grid)
        if law is None:
            return None, None, f"the approach: {why}", Status.TIMING_FAILED, clearance
        for _ in range(_ROUNDS):
            k = _slowdown(path, law, limits, rate)
            if k <= 1.0:
                break
            law = law.scaled(k)
        laws.append(law)
    return laws[0], laws[1], "", Status.OK, clearance


def _line_law(line: LinePath, limits: RateLimits, grid: int) -> TimeLaw | None:
    """The time-optimal rest-to-rest law on a straight joint line under the velocity and acceleration limits alone,
    in closed form (accelerate at the path's acceleration bound, cruise at its velocity bound, brake): where
    toppra's solver fails on a very short line. The torques, where limited, are then met by the slowdown of the
    dense check. ``None`` when the line has no length or no joint has a finite acceleration limit."""
    d = np.abs(line.d)
    moving = d > 0.0
    if not moving.any():
        return None
    v = float(np.min(np.asarray(limits.velocity)[moving] / d[moving]))
    amax = np.asarray(limits.acceleration)[moving] / d[moving]
    if not np.any(np.isfinite(amax)):
        return None
    a = float(np.min(amax))
    s = np.linspace(0.0, 1.0, grid + 1)
    x = np.minimum(np.minimum(2.0 * a * s, 2.0 * a * (1.0 - s)), v * v)
    return TimeLaw.from_velocities(s, np.sqrt(np.maximum(x, 0.0)))


def _excess(path: Any, law: Law, limits: RateLimits, rate: float, names: tuple[str, ...], name: str) -> str:
    """Where ``law`` exceeds a limit most and by how much, in words."""
    count = max(int(np.ceil(law.duration * rate)), 8)
    s = np.concatenate([law(np.linspace(0.0, law.duration, count + 1))[0], law.check_points()[0]])
    v, a, _ = _ratios(path, law, limits, rate)
    what, ratio = ("velocity", v) if v.max() >= np.sqrt(a.max()) else ("acceleration", a)
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return (
        f"the {name} needs {ratio[k, j]:.6g} times the {what} limit of {names[j]} at s = {s[k]:.4f} "
        f"(lap {int(s[k]) + 1} of {round(float(law.s[-1]))})"
    )


def _loop_laws(
    path: Any, cycle: Trajectory, limits: RateLimits, rate: float, *, fixed: bool
) -> tuple[SmoothLaw, SmoothLaw, SmoothLaw, float] | str:
    """The ramp-up, cycle and ramp-down laws (:func:`~repik.trajectory.smooth.ramp_law`: they meet the cycle
    with its path velocity and acceleration), within the limits at every check, and the cycle's slow-down in
    the motion; or why not. The ramps take as many laps as the limits need (up to the last of ``_RAMP_LAPS``);
    beyond that a time-optimal cycle is slowed with its ramps by one factor, while a cycle at constant tool
    speed (``fixed``) keeps its law and the motion fails with where a ramp exceeds a limit and by how much."""
    assert cycle.law is not None
    law, scale = cycle.law, cycle.time_scale
    for _ in range(_ROUNDS):
        k, ramps = 1.0, (law, law)
        for laps in _RAMP_LAPS if fixed else _RAMP_LAPS[:2]:
            ramps = (ramp_law(law, laps=laps, up=True), ramp_law(law, laps=laps, up=False))
            k = max(_slowdown(path, ramp, limits, rate) for ramp in ramps)
            if k <= 1.0:
                return ramps[0], law, ramps[1], scale
        if fixed:
            k_up, k_down = (_slowdown(path, ramp, limits, rate) for ramp in ramps)
            worst, name = (ramps[0], "ramp-up") if k_up >= k_down else (ramps[1], "ramp-down")
            return _excess(path, worst, limits, rate, cycle.joint_names, name) + (
                "; the cycle at constant tool speed cannot be slowed (a lower tool speed can)"
            )
        law, scale = law.scaled(k), scale * k
    return "the ramps into and out of the cycle could not be brought within the limits"


def _segments(
    jpath: Any, home: FloatArray | None, entry: FloatArray, laws: tuple[Any, ...], cycles: int
) -> tuple[Segment, ...]:
    """The segments in time order from the laws ``(approach, ramp-up, cycle, ramp-down, return)`` (the
    approach and return ``None`` without a home)."""
    approach, up, loop_law, down, back = laws
    parts: list[tuple[str, str, Any, Law]] = []
    if approach is not None and home is not None:
        parts.append(("approach", "approach", LinePath(home, entry), approach))
    parts.append(("ramp-up", "ramp-up", jpath, up))
    parts += [(f"cycle {c + 1}", "cycle", jpath, loop_law) for c in range(cycles)]
    parts.append(("ramp-down", "ramp-down", jpath, down))
    if back is not None and home is not None:
        parts.append(("return", "return", LinePath(entry, home), back))
    segments, t0 = [], 0.0
    for name, kind, p, law in parts:
        segments.append(Segment(name, kind, t0, t0 + law.duration, p, law))
        t0 += law.duration
    return tuple(segments)


def _peaks(segments: tuple[Segment, ...], limits: RateLimits, rate: float) -> list[FloatArray]:
    """The largest velocity, acceleration and torque ratios ``(n,)`` over the segments (one cycle for all)."""
    distinct = [seg for seg in segments if seg.kind != "cycle" or seg.name == "cycle 1"]
    peaks = [_ratios(seg.path, seg.law, limits, rate) for seg in distinct]
    return [np.max(np.concatenate([p[i] for p in peaks]), axis=0) for i in range(3)]


def plan_motion(
    robot: Any,
    path: Any,
    *,
    loop: Any = None,
    cycles: int = 1,
    home: ArrayLike | None = None,
    constraints: Any = None,
    vmax: ArrayLike | float | None = None,
    amax: ArrayLike | float | None = None,
    max_tool_speed: float | None = None,
    tool_speed: float | None = None,
    torque_limits: bool = False,
    gridpoints: int = 1000,
    sample_rate: float = 1000.0,
    closure_tol: float = 1e-6,
) -> TimedMotion:
    """Plan the whole motion (module docstring): home, the loop's entry, ``cycles`` cycles, home.

    Parameters
    ----------
    robot : Kinematics
        The arm.
    path : array_like or SolveResult or TrackResult
        The closed loop, as :func:`~repik.time_parametrize` takes it: ``(S, n)`` radians or a successful result.
    loop : Loop, optional
        The task loop the path tracks (for the task error, as in :func:`~repik.time_parametrize`).
    cycles : int
        Repetitions of the cycle, at least 1.
    home : array_like, optional
        Home ``(n,)`` radians; ``None``: start and end at rest at the entry, no approach.
    constraints : sequence, optional
        As for the trackers (the robot's joint limits are added); the approach line is checked with them.
    vmax : float or array_like, optional
        Joint velocity limits, as for :func:`~repik.time_parametrize`.
    amax : float or array_like, optional
        Joint acceleration limits, likewise.
    max_tool_speed : float, optional
        An upper bound on the tool's speed on the loop (the approach and return lines ignore it).
    tool_speed : float, optional
        A constant tool speed on the cycles instead of the time-optimal law.
    torque_limits : bool
        Limit the joint torques too (Pinocchio's inverse dynamics, the URDF's efforts).
    gridpoints : int
        toppra's steps, on the loop and on each line.
    sample_rate : float
        Rate of the dense check of the limits, Hz.
    closure_tol : float
        How far (radians) the loop's last sample may be from its first.

    Returns
    -------
    TimedMotion
        The motion; a failed one (no segments) says why: ``timing_failed`` (no law, or a ramp at constant tool
        speed beyond a limit: which, where, how much), ``collision`` or ``self_collision`` (the approach).

    Raises
    ------
    InvalidArgumentError
        Before any planning, for a bad argument, named (``cycles < 1``, a home outside the limits or in
        collision, limits of the wrong size, a constant tool speed a joint cannot keep on the cycle).
    """
    cycles = positive_int(cycles, "cycles", minimum=1)
    items = resolve_constraints(robot, constraints)
    h = check_home(robot, home, items)
    cycle = time_parametrize(
        robot, path, loop=loop, vmax=vmax, amax=amax, max_tool_speed=max_tool_speed, tool_speed=tool_speed,
        gridpoints=gridpoints, sample_rate=sample_rate, closure_tol=closure_tol, torque_limits=torque_limits,
    )  # fmt: skip
    jpath = cycle.path
    entry = np.asarray(jpath.samples[0] if jpath is not None else np.full(robot.n, np.nan))
    limits = resolve_limits(
        robot, vmax=vmax, amax=amax, max_tool_speed=max_tool_speed,
        torques=TorqueModel(robot) if torque_limits else None,
    )  # fmt: skip
    base: dict[str, Any] = dict(joint_names=cycle.joint_names, cycles=cycles, home=h, entry=entry, cycle=cycle)
    base["limits"] = limits
    if not cycle.ok or cycle.law is None or jpath is None:
        return _failed(cycle.status, cycle.reason, base)
    laws = _loop_laws(jpath, cycle, limits, sample_rate, fixed=tool_speed is not None)
    if isinstance(laws, str):
        return _failed(Status.TIMING_FAILED, laws, base)
    up, loop_law, down, scale = laws
    approach, back, clearance = None, None, float("nan")
    if h is not None and np.max(np.abs(h - entry)) > 1e-12:
        approach, back, why, status, clearance = _approach(
            robot, h, entry, items, replace(limits, tool_speed=None), gridpoints, sample_rate
        )
        if approach is None:
            return _failed(status, why, {**base, "approach_clearance_m": clearance})
    segments = _segments(jpath, h, entry, (approach, up, loop_law, down, back), cycles)
    peak = _peaks(segments, limits, sample_rate)
    return TimedMotion(
        status=Status.OK, reason="", segments=segments, cycle_time_s=loop_law.duration,
        kinematic_cycle_time_s=cycle.details.get("kinematic_cycle_time_s"), time_scale=scale,
        peak_velocity_ratio=peak[0], peak_acceleration_ratio=peak[1],
        peak_torque_ratio=peak[2] if torque_limits else np.full(robot.n, np.nan), approach_clearance_m=clearance,
        **base,
    )  # fmt: skip
