"""The result objects of :func:`~repik.optimal.optimal_loop`: one record per start and the optimum itself."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from repik.status import Status
from repik.units import Degrees

__all__ = ["OptimalResult", "StartRecord", "failed_start"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class StartRecord:
    """One start of :func:`optimal_loop`: where it came from and where the descent took it.

    ``status``: ``"ok"`` (projected gradient below ``gtol``), ``"max_iterations"``, ``"stalled"`` (no step
    decreased the length although the gradient is above ``gtol``), ``"skipped"`` (not among the
    ``max_starts`` shortest starts) or ``"failed"`` (no closed loop could be built from it; see ``reason``).
    Lengths in radians.
    """

    label: str
    status: str
    reason: str
    initial_length: float
    length: float
    optimality: float
    iterations: int
    time: float

    initial_length_deg = Degrees("initial_length")
    length_deg = Degrees("length")


@dataclass(frozen=True)
class OptimalResult:
    """The shortest closed Q-loop found by :func:`optimal_loop`.

    ``path`` ``(points + 1, n)`` radians with ``path[-1] == path[0]`` exactly; ``length`` (eq. 38, radians),
    ``closure`` / ``closure_max`` (2-norm and largest component of ``q(1) - q(0)``, zero by construction),
    ``max_tracking_error`` (largest ``|x(s_k) - k(q_k)|`` over the samples), ``max_joint_step`` (largest change of
    one joint between consecutive samples),
    ``optimality`` (2-norm over all samples of the projected gradient = KKT residual; ``optimality_max`` the
    largest per-sample value), ``min_hessian_eigenvalue`` (smallest eigenvalue of the reduced Hessian of the
    Lagrangian: positive at a strict local minimum), ``min_singular_value`` of ``J`` along the loop.
    ``status``: ``"ok"`` when ``optimality <= gtol``, otherwise the winning start's status (``"max_iterations"``,
    ``"stalled"``) or ``"no_start"`` when no closed loop could be built at all. ``start`` is the record of the
    winning start, ``starts`` those of all starts; ``time`` the wall time of the whole call in seconds.
    Joint limits are bounds of the transcription (a logarithmic barrier in the objective, and no step may
    leave them): ``within_joint_limits`` says whether the loop respects them (None when there are none).
    The clearances (``min_clearance_m``; the self and obstacle ones apart, with their bodies) and ``unchecked``
    as on a :class:`~repik.TrackResult` (collision constraints are
    checked on the returned loop: status ``self_collision`` or ``collision`` when it breaks one).

    Attributes
    ----------
    path : ndarray
        The loop ``(points + 1, n)`` radians.
    s : ndarray
        Its loop parameter ``(points + 1,)``.
    status : str
        As above.
    reason : str
        Why it is not ok, ``""``.
    length : float
        Length, eq. (38), radians.
    closure : float
        2-norm of ``q(1) - q(0)`` (zero by construction).
    closure_max : float
        Its largest component.
    max_tracking_error : float
        Largest task residual over the samples.
    max_joint_step : float
        Largest change of one joint between consecutive samples, radians.
    optimality : float
        2-norm of the projected gradient (KKT residual).
    optimality_max : float
        Its largest per-sample value.
    min_hessian_eigenvalue : float
        Smallest eigenvalue of the reduced Hessian (positive at a strict local minimum).
    min_singular_value : float
        Smallest singular value of ``J`` along the loop.
    iterations : int
        Newton iterations of the winning start.
    time : float
        Wall time of the call, seconds.
    fix_entry : bool
        Whether the entry was held.
    within_joint_limits : bool or None
        Whether the loop respects the joint limits (None: there are none).
    start : StartRecord or None
        The winning start.
    starts : tuple of StartRecord
        Every start.
    min_clearance_m : float
        Smallest distance between watched bodies, metres (NaN: none measured); the smaller of the self and
        obstacle clearances below.
    unchecked : str
        What a constraint could not check, ``""`` when all were checked.
    min_self_clearance_m : float
        Smallest distance between two bodies of the robot along the loop, metres (NaN: no self-collision
        constraint measured one).
    self_clearance_bodies : tuple of str or None
        The names of those two bodies (``None``: not measured).
    min_obstacle_clearance_m : float
        Smallest distance between a body the chain moves and an obstacle along the loop, metres (NaN: no
        obstacle constraint measured one).
    obstacle_clearance_bodies : tuple of str or None
        That body and that obstacle, by name (``None``: not measured).
    """

    path: FloatArray
    s: FloatArray
    status: str
    reason: str
    length: float
    closure: float
    closure_max: float
    max_tracking_error: float
    max_joint_step: float
    optimality: float
    optimality_max: float
    min_hessian_eigenvalue: float
    min_singular_value: float
    iterations: int
    time: float
    fix_entry: bool
    within_joint_limits: bool | None
    start: StartRecord | None
    starts: tuple[StartRecord, ...] = field(default=())
    min_clearance_m: float = float("nan")
    unchecked: str = ""
    min_self_clearance_m: float = float("nan")
    self_clearance_bodies: tuple[str, str] | None = None
    min_obstacle_clearance_m: float = float("nan")
    obstacle_clearance_bodies: tuple[str, str] | None = None

    @property
    def ok(self) -> bool:
        return self.status == Status.OK

    length_deg = Degrees("length")
    closure_deg = Degrees("closure_max", "Largest ``|q_i(1) - q_i(0)|`` in degrees.")
    max_joint_step_deg = Degrees("max_joint_step")

    @property
    def q_init(self) -> FloatArray:
        return self.path[0]

    @property
    def q_end(self) -> FloatArray:
        return self.path[-1]

    @property
    def start_length(self) -> float:
        return float("nan") if self.start is None else self.start.initial_length

    start_length_deg = Degrees("start_length")


def failed_start(label: str, reason: str, status: str = Status.FAILED) -> StartRecord:
    """The record of a start that gave no closed loop (or was not optimised): lengths NaN, no iterations."""
    nan = float("nan")
    return StartRecord(label, status, reason, nan, nan, nan, 0, 0.0)
