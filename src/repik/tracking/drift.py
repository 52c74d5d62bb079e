"""Baselines practitioners use: the pseudo-inverse with null-space drift compensation.

The repetitive-motion-planning scheme adds to the pseudo-inverse velocity (eq. 4) a null-space motion that pulls
the configuration back towards the entry configuration:

    q' = J^# x' + k (I - J^# J)(q_init - q),        ' = d/ds, s in [0, 1] one traversal of the X-loop.

:func:`track_drift_compensated` integrates it along the samples of the loop. From ``q_k`` at ``s_k`` to ``s_{k+1}``:

1. null-space predictor: ``q <- q_k + (k / points) (I - J^#(q_k) J(q_k)) (q_init - q_k)`` (the
   ``k (I - J^# J)(q_init - q)`` term over one step ``1 / points`` of ``s``);
2. pseudo-inverse Newton corrector (eq. 4): ``q <- q + xi J^#(q) (x(s_{k+1}) - k(q))`` until the task residual is
   below ``tol``; these corrections lie in the row space of ``J``, so they realise ``J^# x'`` without undoing
   the null-space motion to first order.

The gain ``k`` (keyword ``gain``) is per traversal: ``k = 0`` is the plain pseudo-inverse loop of
:func:`~repik.tracking.track_pinv`; the predictor contracts the null-space error by ``1 - k / points`` per step, so
``0 <= k <= points``. The loop is not closed exactly for any finite ``k``; larger ``k`` closes it better and
costs length (see docs/COMPARISON.md).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from repik._validation import as_float_array
from repik.constraints.apply import apply_constraints, check_entries, resolve_constraints
from repik.errors import InvalidArgumentError
from repik.loops import Loop
from repik.options import TrackerOptions, split_options
from repik.robots.base import Kinematics
from repik.task import complete_loop, prepare_loop, prepare_q_init
from repik.tracking.result import TrackResult
from repik.tracking.trackers import run_tracker

__all__ = ["DEFAULT_GAIN", "track_drift_compensated"]

#: default gain per traversal
DEFAULT_GAIN = 10.0


def track_drift_compensated(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    q_init: ArrayLike,
    *,
    gain: ArrayLike = DEFAULT_GAIN,
    options: TrackerOptions | None = None,
    constraints: Any = None,
    **overrides: Any,
) -> TrackResult:
    """Pseudo-inverse tracking with null-space drift compensation ``k (I - J^# J)(q_init - q)`` (module docstring).

    A step between samples longer than ``jump_bound`` or a smallest singular value below ``singular_tol`` ends
    that run with a status.

    Parameters
    ----------
    robot : Kinematics
        The arm tracked.
    loop : Loop or array_like
        The X-loop, a :mod:`repik.loops` object or samples.
    q_init : array_like
        Entries ``(..., n)`` radians (projected onto ``x(0)`` when slightly off).
    gain : float or array_like
        The gain ``k`` per traversal, in ``[0, points]``: a scalar, or an array broadcast against the batch
        shape of ``q_init`` (one run per gain: a sweep is one call).
    options : TrackerOptions, optional
        Sampling and Newton settings, as for :func:`~repik.track_pinv`.
    constraints : list, optional
        Checked along every run (which need not close), as for :func:`~repik.track_pinv`.
    **overrides : Any
        Fields of :class:`~repik.TrackerOptions` by keyword.

    Returns
    -------
    TrackResult
        The runs; ``closure`` / ``closure_deg`` measure how far ``q(1)`` is from ``q_init``.

    Raises
    ------
    InvalidArgumentError
        For a bad argument, named (a gain outside ``[0, points]``, an entry outside the joint limits).
    """
    opts, _ = split_options(overrides, tracker=options, accept_algorithm=False, where="track_drift_compensated")
    cons = resolve_constraints(robot, constraints)
    x = prepare_loop(robot, complete_loop(robot, loop, q_init), opts.points)
    q0 = prepare_q_init(robot, x[0], q_init, tol=opts.tol)
    check_entries(cons, q0)
    steps = x.shape[0] - 1  # = points, or the number of steps of a loop given as samples
    k_arr = as_float_array(gain, "gain")
    if np.any(k_arr < 0) or np.any(k_arr > steps):
        raise InvalidArgumentError(
            "gain", f"must lie in [0, points] = [0, {steps}] (the predictor contracts by 1 - gain/points), got {gain!r}"
        )
    try:
        shape = np.broadcast_shapes(q0.shape[:-1], k_arr.shape)
    except ValueError:
        raise InvalidArgumentError(
            "gain", f"shape {k_arr.shape} does not broadcast against the batch shape {q0.shape[:-1]} of q_init"
        ) from None
    n = robot.n
    qf = np.broadcast_to(q0, shape + (n,)).reshape(-1, n).copy()
    alpha = np.broadcast_to(k_arr, shape).reshape(-1) / steps
    numpy_opts = dataclasses.replace(opts, hold_augmented=False, engine="numpy")
    return apply_constraints(
        run_tracker(robot, x, qf.reshape(shape + (n,)), None, numpy_opts, pull=(alpha, qf.copy())), cons
    )
