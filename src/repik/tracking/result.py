"""The result of a tracker run, and the loop length of eq. (38)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.status import Status

FloatArray = NDArray[np.float64]
#: a per-entry value: a Python scalar for a single run, an array of the batch shape for a batch
Scalar = float | FloatArray
StatusValue = Status | NDArray[np.object_]
TextValue = str | NDArray[np.object_]
IntValue = int | NDArray[np.int64]


def loop_length(path: ArrayLike) -> FloatArray:
    """Length of a Q-loop by eq. (38), the sum of joint-space chords.

    Parameters
    ----------
    path : array_like
        Joint paths ``(..., S, n)`` radians.

    Returns
    -------
    ndarray
        Lengths ``(...)`` radians.

    Examples
    --------
    >>> import repik
    >>> float(repik.tracking.loop_length([[0.0, 0.0], [3.0, 4.0], [0.0, 0.0]]))
    10.0
    """
    path = np.asarray(path, dtype=np.float64)
    return np.sum(np.linalg.norm(np.diff(path, axis=-2), axis=-1), axis=-1)


@dataclass(frozen=True)
class TrackResult:
    """One run of a tracker, or a batch of runs.

    The trackers are batch first: ``q_init`` of shape ``(..., n)`` gives a result whose per-entry fields carry
    the batch shape ``(...)`` (a Python scalar when ``q_init`` is one configuration ``(n,)``); ``result[i]``
    picks one run of a batch.

    ``path`` ``(..., points + 1, n)`` radians (NaN after a failure); ``status`` is ``"ok"`` or a short code
    (``no_convergence``, ``singular_jacobian``, ``singular_augmented_jacobian``, ``joint_jump``) and
    ``reason`` says where and why; an augmented loop that ends on another branch (``not_closed``) is a failure
    too, and so is a closed loop that breaks a constraint (``joint_limit``, ``self_collision``, ``collision``:
    it keeps its path and length, ``failed_sample`` is where it first breaks it). The clearances in metres
    along the loop, apart: ``min_self_clearance_m`` between two bodies of the robot (``self_clearance_bodies``),
    ``min_obstacle_clearance_m`` between a body and an obstacle (``obstacle_clearance_bodies``: the body, the
    obstacle), NaN where no constraint measured one; ``min_clearance_m`` is the smaller of the two.
    ``unchecked`` says what a constraint could not check. Lengths and closures are in
    radians; the ``*_deg`` properties convert.

    Attributes
    ----------
    path : ndarray
        The joint path ``(..., points + 1, n)`` radians, NaN after a failure.
    s : ndarray
        The loop parameter of the samples ``(points + 1,)``.
    status : Status or ndarray
        ``"ok"`` or the failure, per entry.
    reason : str or ndarray
        Where and why a run failed, ``""`` when it did not.
    failed_sample : int or ndarray
        The sample where it failed or first broke a constraint (-1: none).
    length : float or ndarray
        Loop length, eq. (38), radians.
    closure : float or ndarray
        ``|q(1) - q(0)|``, radians: the drift of one cycle for a loop that does not close.
    closure_max : float or ndarray
        Largest ``|q_i(1) - q_i(0)|`` over the joints, radians.
    max_tracking_error : float or ndarray
        Largest task residual ``|x(s) - k(q(s))|`` along the path.
    min_manipulability : float or ndarray
        Smallest manipulability (eq. 8) along the path.
    min_singular_value : float or ndarray
        Smallest singular value of the (augmented) Jacobian along the path.
    newton_iterations : int or ndarray
        Newton iterations in all.
    min_clearance_m : float or ndarray
        Smallest distance in metres between the watched bodies (NaN: none measured); the smaller of the self
        and obstacle clearances below.
    unchecked : str
        What a constraint could not check, ``""`` when all were checked.
    min_self_clearance_m : float or ndarray
        Smallest distance in metres between two bodies of the robot along the loop (NaN: no self-collision
        constraint measured one).
    self_clearance_bodies : tuple of str, ndarray or None
        The names of those two bodies (an object array of them for a batch; ``None``: not measured).
    min_obstacle_clearance_m : float or ndarray
        Smallest distance in metres between a body the chain moves and an obstacle along the loop (NaN: no
        obstacle constraint measured one).
    obstacle_clearance_bodies : tuple of str, ndarray or None
        That body and that obstacle, by name (an object array of them for a batch; ``None``: not measured).
    """

    path: FloatArray
    s: FloatArray
    status: StatusValue
    reason: TextValue
    failed_sample: IntValue
    length: Scalar
    closure: Scalar
    closure_max: Scalar
    max_tracking_error: Scalar
    min_manipulability: Scalar
    min_singular_value: Scalar
    newton_iterations: IntValue
    #: smallest distance (m) between watched bodies along the loop (NaN: no collision constraint measured one)
    min_clearance_m: Scalar = float("nan")
    #: what a constraint could not check (e.g. a URDF without collision geometry); "" when all were checked
    unchecked: str = ""
    #: smallest distance (m) between two bodies of the robot along the loop (NaN: self-collision not measured)
    min_self_clearance_m: Scalar = float("nan")
    #: the two bodies of :attr:`min_self_clearance_m` (None: not measured)
    self_clearance_bodies: Any = None
    #: smallest distance (m) between a body the chain moves and an obstacle (NaN: no obstacle measured)
    min_obstacle_clearance_m: Scalar = float("nan")
    #: the body and the obstacle of :attr:`min_obstacle_clearance_m` (None: not measured)
    obstacle_clearance_bodies: Any = None

    @property
    def ok(self) -> bool | NDArray[np.bool_]:
        return np.asarray(self.status) == Status.OK if np.ndim(self.status) else self.status == Status.OK

    @property
    def length_deg(self) -> Scalar:
        return np.rad2deg(self.length)

    @property
    def closure_deg(self) -> Scalar:
        """Largest ``|q_i(1) - q_i(0)|`` in degrees."""
        return np.rad2deg(self.closure_max)

    @property
    def q_init(self) -> FloatArray:
        return self.path[..., 0, :]

    @property
    def q_end(self) -> FloatArray:
        return self.path[..., -1, :]

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return tuple(self.path.shape[:-2])

    @classmethod
    def from_arrays(
        cls,
        path: FloatArray,
        batch_shape: tuple[int, ...],
        *,
        status: NDArray[Any],
        reason: NDArray[Any],
        failed: NDArray[np.int64],
        length: FloatArray,
        max_err: FloatArray,
        min_manip: FloatArray,
        min_sv: FloatArray,
        iters: NDArray[np.int64],
    ) -> TrackResult:
        """Assemble a result from flat per-entry arrays ``(B, ...)`` of a tracker (closures computed here;
        lengths, closures and errors of failed entries become NaN), reshaped to ``batch_shape``."""
        _, S, n = path.shape
        ok = np.asarray(status) == Status.OK
        diff = np.nan_to_num(path[:, -1] - path[:, 0])

        def shaped(v: NDArray[Any]) -> Any:
            return unwrap_scalar(v.reshape(batch_shape + v.shape[1:]))

        return cls(
            path=path.reshape(batch_shape + (S, n)),
            s=np.linspace(0.0, 1.0, S),
            status=shaped(np.asarray(status, dtype=object)),
            reason=shaped(np.asarray(reason, dtype=object)),
            failed_sample=shaped(failed),
            length=shaped(np.where(ok, length, np.nan)),
            closure=shaped(np.where(ok, np.linalg.norm(diff, axis=-1), np.nan)),
            closure_max=shaped(np.where(ok, np.max(np.abs(diff), axis=-1), np.nan)),
            max_tracking_error=shaped(np.where(ok, max_err, np.nan)),
            min_manipulability=shaped(min_manip),
            min_singular_value=shaped(min_sv),
            newton_iterations=shaped(iters),
        )

    def __getitem__(self, index: Any) -> TrackResult:
        if not self.batch_shape:
            raise IndexError("not a batch")
        vals = {}
        for f in fields(self):
            v = getattr(self, f.name)
            shared = f.name in ("s", "unchecked") or (f.name in _CLEARANCES and not isinstance(v, np.ndarray))
            vals[f.name] = v if shared else unwrap_scalar(np.asarray(v)[index])
        return TrackResult(**vals)


#: the clearance fields, unset (one NaN or None for a whole batch) until the constraints are applied
_CLEARANCES = (
    "min_clearance_m", "min_self_clearance_m", "self_clearance_bodies", "min_obstacle_clearance_m",
    "obstacle_clearance_bodies",
)  # fmt: skip


def unwrap_scalar(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.item() if v.ndim == 0 else v
    return v.item() if isinstance(v, np.generic) else v


