"""Newton trackers along a sampled X-loop (section 2.1).

:func:`track_pinv` runs the pseudo-inverse Newton scheme of eq. (4) and :func:`track_augmented` the augmented
scheme of eq. (5) over consecutive samples of the loop, each sample started from the previous result.
Both are vectorised over any leading batch shape of ``q_init``; a numerical failure of one entry (no
convergence, a singular Jacobian, a joint jump) stops that entry only and is reported in its status.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.augmentation import Augmentation
from repik.constraints.apply import apply_constraints, check_entries, resolve_constraints
from repik.errors import InvalidArgumentError
from repik.limits import check_tracking
from repik.loops import Loop
from repik.options import TrackerOptions, split_options
from repik.robots.base import Kinematics
from repik.status import TRACKER_CODES
from repik.task import complete_loop, prepare_loop, prepare_q_init
from repik.tracking.numpy_engine import NOT_CLOSED, failure_reason, restricted_null, track_numpy
from repik.tracking.result import TrackResult, loop_length, unwrap_scalar

FloatArray = NDArray[np.float64]


#: an augmented loop whose ends differ by more than this (radians, max-norm) has left its branch
CLOSURE_TOL = 1e-6


def compiled_engine_applies(robot: Kinematics, fam: Any, hold_augmented: bool) -> bool:
    """Whether the compiled kernel runs this robot and family: a robot that offers ``compiled_model()`` (a chain
    and a task; planar and URDF arms) with the pseudo-inverse step or a linear augmentation."""
    from repik.families import LinearFamily

    chain = callable(getattr(robot, "compiled_model", None))
    return chain and (fam is None or (type(fam) is LinearFamily and hold_augmented))


def run_tracker(
    robot: Kinematics,
    x: FloatArray,
    q0: FloatArray,
    augmentation: Augmentation | None,
    opts: TrackerOptions,
    *,
    pull: tuple[FloatArray, FloatArray] | None = None,
) -> TrackResult:
    """Run the tracker over the samples ``x`` ``(S, d)`` for every entry of ``q0`` ``(..., n)`` (prepared).

    ``augmentation=None`` is the pseudo-inverse step (eq. 4), otherwise the augmented step (eq. 5); ``pull`` the
    null-space predictor of the drift-compensated baseline (numpy engine). ``opts.engine``: ``"numba"``
    (compiled: planar and URDF arms with the pseudo-inverse step or a linear augmentation), ``"numpy"`` (any robot and
    family) or ``"auto"`` (compiled where it applies).
    """
    batch_shape = q0.shape[:-1]
    n = robot.n
    B = int(np.prod(batch_shape, dtype=np.int64))
    S = x.shape[0]
    check_tracking("q_init", f"a batch of {B} entries", batch=B, samples=S, n=n, d=x.shape[-1])
    q0f = np.ascontiguousarray(q0.reshape(-1, n), dtype=np.float64)
    fam = None
    coeffs = None
    if augmentation is not None:
        fam = augmentation.family
        shape = augmentation.coefficients.shape[-2:]
        coeffs = np.broadcast_to(augmentation.coefficients, batch_shape + shape).reshape(B, *shape)
    fast = pull is None and compiled_engine_applies(robot, fam, opts.hold_augmented)
    if opts.engine == "numba" and not fast:
        raise InvalidArgumentError(
            "engine", "the numba engine needs a PlanarArm or a UrdfArm and the pinv or linear tracker"
        )
    if fast and opts.engine != "numpy":
        path, status, failed, detail, max_err, min_sv, min_manip, iters, length = _run_compiled(
            robot, x, q0f, coeffs, opts
        )
        ok = status == 0
        length = np.where(ok, length, np.nan)
    else:
        path, status, failed, detail, max_err, min_sv, min_manip, iters = track_numpy(
            robot, x, q0f, fam, coeffs, opts, pull=pull
        )
        ok = status == 0
        length = np.full(B, np.nan)
        length[ok] = loop_length(path[ok])
    if augmentation is not None and opts.hold_augmented:
        # the augmented kinematics is locally invertible, not globally: a loop that ends elsewhere is no
        # repeatable loop (eq. 3), so it is reported, not returned as ok
        gap = np.max(np.abs(np.nan_to_num(path[:, -1] - path[:, 0])), axis=-1)
        open_loop = ok & (gap > CLOSURE_TOL)
        status[open_loop] = NOT_CLOSED
        failed[open_loop] = S - 1
        detail[open_loop] = gap[open_loop]
        length[open_loop] = np.nan
        ok = status == 0
    reason = np.full(B, "", dtype=object)
    for i in np.flatnonzero(~ok):
        reason[i] = failure_reason(
            int(status[i]), int(failed[i]), S, float(detail[i]), max_newton=opts.max_newton, jump_bound=opts.jump_bound
        )
    codes = np.array(TRACKER_CODES, dtype=object)[status]
    return TrackResult.from_arrays(
        path,
        batch_shape,
        status=codes,
        reason=reason,
        failed=failed,
        length=length,
        max_err=max_err,
        min_manip=min_manip,
        min_sv=min_sv,
        iters=iters,
    )


def _run_compiled(
    robot: Kinematics, x: FloatArray, q0f: FloatArray, coeffs: FloatArray | None, opts: TrackerOptions
) -> tuple[Any, ...]:
    """The compiled chain kernel; for a linear family ``P`` is constant and the step is ``N_P (J N_P)^-1 e``."""
    from repik.tracking import compiled

    P = N = Ppinv = None
    if coeffs is not None:
        # always a writable C array: a read-only one (a broadcast fit) would compile the kernel a second time
        P = np.array(coeffs, dtype=np.float64, order="C")
        N, Ppinv = restricted_null(P), np.asarray(np.linalg.pinv(P), dtype=np.float64)
    return compiled.track(
        robot,
        x,
        q0f,
        P,
        N,
        Ppinv,
        xi=opts.xi,
        tol=opts.tol,
        max_newton=opts.max_newton,
        jump_bound=opts.jump_bound,
        singular_tol=opts.singular_tol,
    )


def with_measured_error(robot: Kinematics, x: FloatArray, result: TrackResult) -> TrackResult:
    """``result`` with ``max_tracking_error`` measured on the returned path, ``max_s |x(s) - k(q(s))|``.

    The compiled augmented engine polishes each converged sample with one more Newton step and reports the
    residual before it (a bound below ``tol``); this evaluates the loop actually returned, with the robot's own
    batched ``fk`` and ``task_error``. (The pseudo-inverse tracker does not polish: its reported residual is the
    final one.)"""
    path = np.asarray(result.path)
    flat = path.reshape(-1, *path.shape[-2:])
    ok = np.asarray(result.ok).reshape(-1)
    measured = np.full(len(flat), np.nan)
    for start in range(0, len(flat), 512):  # in pieces: a batch of 10,000 loops would need ~0.5 GB at once
        ids = start + np.flatnonzero(ok[start : start + 512])
        if ids.size:
            e = robot.task_error(x, robot.fk(flat[ids]))
            measured[ids] = np.linalg.norm(e, axis=-1).max(axis=-1)
    return dataclasses.replace(result, max_tracking_error=unwrap_scalar(measured.reshape(path.shape[:-2])))


def track_pinv(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    q_init: ArrayLike,
    *,
    options: TrackerOptions | None = None,
    constraints: Any = None,
    **overrides: Any,
) -> TrackResult:
    """Pseudo-inverse Newton, eq. (4), over ``points`` equal steps of the loop.

    At each sample Newton iterates ``q <- q + xi J^#(q) (x(s) - k(q))`` until ``|x(s) - k(q)| < tol``; the
    loop generally does not close (its ``closure`` is the drift of one cycle).

    Parameters
    ----------
    robot : Kinematics
        The arm.
    loop : Loop or array_like
        The closed task loop, or its samples ``(points + 1, m)``.
    q_init : array_like
        Entry configurations ``(..., n)`` radians, any leading batch shape; one that misses ``x(0)`` slightly
        is projected onto it first.
    options : TrackerOptions, optional
        Sampling and Newton settings; its fields may also come by keyword.
    constraints : list, optional
        :mod:`repik.constraints` objects checked along each closed loop (the robot's own joint limits always,
        unless the list brings a :class:`~repik.constraints.JointLimits`).
    **overrides : Any
        Fields of :class:`~repik.TrackerOptions` by keyword (``points=360, tol=1e-10, ...``).

    Returns
    -------
    TrackResult
        The loops, with the batch shape of ``q_init``; a loop that breaks a constraint gets its status
        (``joint_limit``, ``self_collision``, ``collision``) and keeps its path.

    Raises
    ------
    InvalidArgumentError
        For a bad argument, named: an entry outside the joint limits names ``q_init`` and the joint.

    Examples
    --------
    >>> import numpy as np, repik
    >>> arm, loop = repik.robots.PlanarArm([1, 1, 1]), repik.loops.Circle((1.5, 0.5), 0.9)
    >>> run = repik.track_pinv(arm, loop, np.deg2rad([51, -34, -52]))
    >>> print(run.status, round(run.closure_deg, 1))
    ok 11.0
    """
    opts, _ = split_options(overrides, tracker=options, accept_algorithm=False, where="track_pinv")
    cons = resolve_constraints(robot, constraints)
    x = prepare_loop(robot, complete_loop(robot, loop, q_init), opts.points)
    q0 = prepare_q_init(robot, x[0], q_init, tol=opts.tol)
    check_entries(cons, q0)
    return apply_constraints(run_tracker(robot, x, q0, None, dataclasses.replace(opts, hold_augmented=False)), cons)


def track_augmented(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    q_init: ArrayLike,
    augmentation: Augmentation,
    *,
    options: TrackerOptions | None = None,
    constraints: Any = None,
    **overrides: Any,
) -> TrackResult:
    """Augmented Newton, eq. (5), with ``J_aug = [J; dk_add/dq]``.

    With ``hold_augmented=True`` (default) Newton solves the full augmented system
    ``k_aug(q) = (x(s), k_add(q_init))``: the step is ``J_aug^-1 [x(s) - k(q); k_add(q_init) - k_add(q)]``.
    For the linear family the second block is identically zero and this is eq. (5) exactly; for non-linear
    families it removes the second-order drift of ``k_add`` that the literal eq. (5) accumulates, so the
    Q-loop closes (eq. 3). ``hold_augmented=False`` uses the first ``m`` columns of ``J_aug^-1`` only, as
    eq. (5) reads. With ``hold_augmented=True`` each sample's Newton iteration starts from an extrapolation of
    the previous samples (linear from the second sample, quadratic from the third): the augmented solution is
    locally unique, so this saves steps without moving the loop.

    Parameters
    ----------
    robot : Kinematics
        As for :func:`track_pinv`.
    loop : Loop or array_like
        As for :func:`track_pinv`.
    q_init : array_like
        As for :func:`track_pinv`.
    augmentation : Augmentation
        The augmenting functions (from :func:`~repik.augmentation.fit_augmentation` or
        ``solve(...).augmentation``), ``r = n - m`` rows; it may carry a batch shape matching ``q_init``'s.
    options : TrackerOptions, optional
        As for :func:`track_pinv`.
    constraints : list, optional
        As for :func:`track_pinv`.
    **overrides : Any
        As for :func:`track_pinv`.

    Returns
    -------
    TrackResult
        The closed loops (``closure`` at rounding level), the batch shape of ``q_init``.

    Raises
    ------
    InvalidArgumentError
        As for :func:`track_pinv`, and naming ``augmentation`` when it does not match the robot's redundancy.
    """
    opts, _ = split_options(overrides, tracker=options, accept_algorithm=False, where="track_augmented")
    cons = resolve_constraints(robot, constraints)
    if not isinstance(augmentation, Augmentation):
        raise InvalidArgumentError("augmentation", "expected an Augmentation (see fit_augmentation)")
    if augmentation.r != robot.n - robot.m:
        raise InvalidArgumentError(
            "augmentation", f"has {augmentation.r} rows, the robot's redundancy is {robot.n - robot.m}"
        )
    x = prepare_loop(robot, complete_loop(robot, loop, q_init), opts.points)
    q0 = prepare_q_init(robot, x[0], q_init, tol=opts.tol)
    check_entries(cons, q0)
    return apply_constraints(with_measured_error(robot, x, run_tracker(robot, x, q0, augmentation, opts)), cons)
