"""A timed cycle: the :class:`Trajectory` returned by :func:`~repik.time_parametrize`, its sampler and exports."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._atomic import atomic_path
from repik.errors import RepikError
from repik.status import Status
from repik.trajectory.path import PeriodicJointPath
from repik.trajectory.smooth import SmoothLaw
from repik.units import Degrees

__all__ = ["Trajectory", "joint_rates"]

FloatArray = NDArray[np.float64]


def joint_rates(
    path: PeriodicJointPath, s: FloatArray, sd: FloatArray, u: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Joint rates along a path run by a time law.

    Parameters
    ----------
    path : PeriodicJointPath or LinePath
        The path ``q(s)``.
    s : ndarray
        Path parameters (any shape).
    sd : ndarray
        Path velocities, ``s.shape``.
    u : ndarray
        Path accelerations, ``s.shape``.

    Returns
    -------
    tuple of ndarray
        ``q = q(s)``, ``qd = q'(s) sd``, ``qdd = q''(s) sd^2 + q'(s) u``, each ``s.shape + (n,)``.
    """
    d1 = path(s, 1)
    return path(s), d1 * sd[..., None], path(s, 2) * (sd**2)[..., None] + d1 * u[..., None]


@dataclass(frozen=True)
class Trajectory:
    """One cycle of a periodic joint trajectory; repeating it is C1 (position and velocity continuous).

    Samples at ``t`` ``(K,)`` seconds, ``t[k] = k T / K`` over ``[0, T)`` with ``T = cycle_time_s`` (the sample
    after the last is the first of the next cycle): the loop parameter ``s`` ``(K,)``, ``q``, ``qd``, ``qdd``
    ``(K, n)`` (radians, rad/s, rad/s²; metres for prismatic joints). ``at(t)`` evaluates the trajectory at any
    time, wrapping it modulo the cycle time.

    ``peak_velocity_ratio`` / ``peak_acceleration_ratio`` ``(n,)``: ``max |qd_i| / vmax_i`` and
    ``max |qdd_i| / amax_i`` over the samples and over the start, middle and end of every segment of the time
    law. ``max_task_error``: the largest ``|task_error(x(s), fk(q))|`` over the samples and between the path's
    knots (NaN without a loop). ``status``: ``Status.OK``, or ``Status.TIMING_FAILED`` with ``reason`` (no
    samples then).

    Attributes
    ----------
    status : Status
        ``ok`` or ``timing_failed``.
    reason : str
        Why the timing failed, ``""``.
    mode : str
        ``"time-optimal"`` or the constant tool speed mode.
    t : ndarray
        Sample times ``(K,)`` seconds over ``[0, T)``.
    s : ndarray
        Loop parameter at the samples ``(K,)``.
    q : ndarray
        Positions ``(K, n)``.
    qd : ndarray
        Velocities ``(K, n)``.
    qdd : ndarray
        Accelerations ``(K, n)``.
    cycle_time_s : float
        ``T``, seconds.
    vmax : ndarray
        Velocity limits used ``(n,)``.
    amax : ndarray
        Acceleration limits used ``(n,)``.
    velocity_limit_source : str
        Where ``vmax`` came from.
    acceleration_limit_source : str
        Where ``amax`` came from.
    peak_velocity_ratio : ndarray
        ``max |qd_i| / vmax_i`` ``(n,)``.
    peak_acceleration_ratio : ndarray
        ``max |qdd_i| / amax_i`` ``(n,)``.
    max_task_error : float
        Largest task error of the timed path (NaN without a loop).
    length : float
        Joint-space length of the path, radians.
    joint_names : tuple of str
        The joints' names.
    tool_speed : float or None
        The constant tool speed asked for.
    max_tool_speed : float or None
        The tool speed bound asked for.
    tool_speed_range : tuple of float
        Smallest and largest tool speed along the cycle.
    time_scale : float
        Uniform slow-down applied after the dense check (1: none).
    details : dict
        Solver details (gridpoints, seam velocity, ...).
    """

    status: Status
    reason: str
    mode: str
    t: FloatArray
    s: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    cycle_time_s: float
    vmax: FloatArray
    amax: FloatArray
    velocity_limit_source: str
    acceleration_limit_source: str
    peak_velocity_ratio: FloatArray
    peak_acceleration_ratio: FloatArray
    max_task_error: float
    length: float
    joint_names: tuple[str, ...]
    tool_speed: float | None = None
    max_tool_speed: float | None = None
    tool_speed_range: tuple[float, float] = (float("nan"), float("nan"))
    time_scale: float = 1.0
    details: dict[str, Any] = field(default_factory=dict)
    _path: PeriodicJointPath | None = field(default=None, repr=False, compare=False)
    _law: SmoothLaw | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        """Whether the cycle was timed."""
        return self.status is Status.OK

    @property
    def n(self) -> int:
        """The number of joints."""
        return int(self.vmax.shape[0])

    length_deg = Degrees("length", "Joint-space length of the loop (eq. 38), degrees.")

    @property
    def path(self) -> PeriodicJointPath | None:
        """The periodic spline ``q(s)`` the trajectory follows."""
        return self._path

    @property
    def law(self) -> SmoothLaw | None:
        """The time law ``s(t)`` of the cycle (``None`` when the timing failed)."""
        return self._law

    def at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The cycle at any times, taken modulo the cycle time.

        Parameters
        ----------
        t : array_like
            Times ``(...)``, seconds.

        Returns
        -------
        tuple of ndarray
            ``(q, qd, qdd)``, each ``(..., n)``.

        Raises
        ------
        RepikError
            For a cycle that was not timed.
        """
        if self._path is None or self._law is None:
            raise RepikError(f"the trajectory failed ({self.status}): nothing to sample")
        tau = np.mod(np.asarray(t, dtype=np.float64), self._law.duration)
        return joint_rates(self._path, *self._law(tau))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able summary (radians and seconds; ``length_deg`` in degrees).

        Returns
        -------
        dict
            The status, the cycle time, the limits and their sources, the peak ratios, the details.
        """

        def num(v: float | None) -> float | None:
            return None if v is None or not np.isfinite(v) else float(v)

        return {
            "status": self.status,
            "reason": self.reason,
            "mode": self.mode,
            "cycle_time_s": num(self.cycle_time_s),
            "length_deg": num(self.length_deg),
            "joint_names": list(self.joint_names),
            "vmax": self.vmax.tolist(),
            "amax": self.amax.tolist(),
            "velocity_limit_source": self.velocity_limit_source,
            "acceleration_limit_source": self.acceleration_limit_source,
            "peak_velocity_ratio": [num(v) for v in self.peak_velocity_ratio],
            "peak_acceleration_ratio": [num(v) for v in self.peak_acceleration_ratio],
            "max_task_error": num(self.max_task_error),
            "tool_speed": num(self.tool_speed),
            "max_tool_speed": num(self.max_tool_speed),
            "tool_speed_range": [num(v) for v in self.tool_speed_range],
            "time_scale": num(self.time_scale),
            "samples": int(self.t.shape[0]),
            "sample_period_s": num(self.cycle_time_s / self.t.shape[0]) if self.t.shape[0] else None,
            **{k: (num(v) if isinstance(v, float) else v) for k, v in self.details.items()},
        }

    def csv_header(self) -> list[str]:
        """The CSV's column names.

        Returns
        -------
        list of str
            ``t, q1..qn, qd1..qdn, qdd1..qddn``.
        """
        n = self.n
        return (
            ["t"]
            + [f"q{i}" for i in range(1, n + 1)]
            + [f"qd{i}" for i in range(1, n + 1)]
            + [f"qdd{i}" for i in range(1, n + 1)]
        )

    def write_csv(self, path: str | os.PathLike[str]) -> Path:
        """One cycle as CSV: a header row ``t, q1..qn, qd1..qdn, qdd1..qddn``, then one row per sample
        (seconds, radians, rad/s, rad/s², full double precision), under a temporary name, then renamed.

        Parameters
        ----------
        path : str or path-like
            The CSV to write.

        Returns
        -------
        Path
            The file written.
        """
        out = Path(path)
        table = np.column_stack([self.t, self.q, self.qd, self.qdd])
        with atomic_path(out) as tmp:
            np.savetxt(tmp, table, delimiter=",", header=",".join(self.csv_header()), comments="", fmt="%.17g")
        return out
