"""Length-optimal coefficients of an augmenting function: the loop of eq. (38) minimised over ``p`` directly.

The algorithm of section 4 chooses the coefficients ``p`` of ``k_add`` by the fit of eq. (24) (the gradient
of ``k_add`` against the null-space rows of ``J``) and only then measures the loop it produces. The fit is a
proxy for the length: on the paper's 3-link arm (circle centre (1.5, 0.5), R = 0.9) the diagonal-quadratic
fit gives 238.22 degrees where the same family, with other coefficients, traces a loop of 238.08 degrees
from the same entry (the shortest closed loop is 238.08). This module starts from the fitted coefficients and
minimises the length itself over them (BFGS, central differences evaluated as one batch of tracker runs). The
loop stays what the method makes: the level set of a function of the family, tracked by the augmented
Newton scheme, closed and repeatable.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.algorithm import IterationRecord, SolveResult, resample_loop
from repik.augmentation import Augmentation, criterion
from repik.constraints.apply import apply_constraints
from repik.errors import InvalidArgumentError
from repik.families import Family, LinearFamily, get_family
from repik.options import TrackerOptions
from repik.robots.base import Kinematics
from repik.status import Status
from repik.tracking.trackers import run_tracker, with_measured_error

__all__ = ["polish_coefficients"]

FloatArray = NDArray[np.float64]


def polish_coefficients(
    robot: Kinematics,
    x: FloatArray,
    result: SolveResult,
    *,
    tracker: TrackerOptions,
    family: str | Family | None = None,
    constraints: tuple[Any, ...] = (),
    region_size: int = 100,
    max_iterations: int = 60,
    step: float = 1e-6,
    gtol: float = 1e-7,
) -> tuple[SolveResult, dict[str, Any]]:
    """``result`` with the coefficients of its augmenting function chosen to minimise the loop length.

    ``x`` ``(S, d)`` the sampled loop the result was tracked on (``tracker.points`` steps). BFGS from the fitted
    coefficients; the gradient by central differences of ``step`` (relative to the coefficients' norm), the
    ``2 P + 1`` runs of one evaluation tracked as one batch. A run that fails counts as infinitely long, so the
    search never leaves the coefficients whose loops close; the shortest closed loop met is kept. The polished
    loop is checked against ``constraints``: when it breaks one, or is not shorter, ``result`` comes back as it
    was. Otherwise its history gains one record (the criterion of eq. (24) of the new coefficients on their own
    loop, resampled at ``region_size`` points) and ``stop_reason`` says the coefficients were polished.

    ``family``: polish in another family than the result's (``None``: its own). A loop of the linear family
    starts any other family from the same function (every family here begins with the joint angles themselves,
    the other coefficients zero), so e.g. the fast linear search polished in the diagonal-quadratic family.

    Returns the result and a summary: ``fitted_length_deg``, ``polished_length_deg``, ``iterations``,
    ``message`` (the optimiser's), ``tracker_runs``, ``accepted`` and ``why`` (when not accepted).
    """
    from scipy.optimize import minimize

    fam, p0 = _start(result, family)
    shape, P = p0.shape, p0.size
    q0 = np.asarray(result.q_init, dtype=np.float64)
    scale = max(float(np.linalg.norm(p0)), 1e-12)
    h = step * scale
    best = {"length": float(result.length), "p": p0.ravel().copy()}
    runs = 0

    def lengths(points: FloatArray) -> FloatArray:
        nonlocal runs
        runs += len(points)
        aug = Augmentation(fam, points.reshape((len(points),) + shape))
        tr = run_tracker(robot, x, np.broadcast_to(q0, (len(points), q0.size)), aug, tracker)
        return np.where(np.asarray(tr.status) == Status.OK, np.asarray(tr.length, dtype=np.float64), np.inf)

    def value_and_gradient(p: FloatArray) -> tuple[float, FloatArray]:
        moves = np.concatenate([np.zeros((1, P)), h * np.eye(P), -h * np.eye(P)])
        L = lengths(p[None, :] + moves)
        if np.isfinite(L[0]) and L[0] < best["length"]:
            best["length"], best["p"] = float(L[0]), p.copy()
        if not np.all(np.isfinite(L)):  # at the edge of the closed loops: no descent direction from here
            return float(L[0]) if np.isfinite(L[0]) else 1e30, np.zeros(P)
        return float(L[0]), (L[1 : P + 1] - L[P + 1 :]) / (2.0 * h)

    opt = minimize(
        value_and_gradient, p0.ravel(), jac=True, method="BFGS", options={"maxiter": max_iterations, "gtol": gtol}
    )
    summary: dict[str, Any] = {
        "family": fam.name,
        "fitted_length_deg": result.length_deg,
        "polished_length_deg": result.length_deg,
        "iterations": int(opt.nit),
        "message": str(opt.message),
        "tracker_runs": runs,
        "accepted": False,
        "why": "",
    }
    if not best["length"] < result.length:
        summary["why"] = "no shorter closed loop near the fitted coefficients"
        return result, summary
    aug = Augmentation(fam, best["p"].reshape(shape))
    track = with_measured_error(robot, x, run_tracker(robot, x, q0, aug, tracker))
    if constraints:
        track = apply_constraints(track, constraints)
    if track.status != Status.OK:
        summary["why"] = f"the polished loop fails: {track.status} ({track.reason})"
        return result, summary
    record = IterationRecord(
        iteration=result.iterations + 1,
        region_size=region_size,
        criterion=float(criterion(robot, resample_loop(track.path, region_size), aug)),
        length=float(track.length),
        status=str(track.status),
        reason="",
    )
    polished = dataclasses.replace(
        result,
        track=track,
        augmentation=aug,
        history=[*result.history, record],
        iterations=result.iterations + 1,
        stop_reason=f"{result.stop_reason}; coefficients polished for length",
        family=fam.name,
    )
    summary.update(polished_length_deg=polished.length_deg, accepted=True)
    return polished, summary


def _start(result: SolveResult, family: str | Family | None) -> tuple[Family, FloatArray]:
    """The family to polish in and its starting coefficients ``(r, P)``: the result's own, or the result's
    linear function written in a richer family."""
    own = result.augmentation.family
    p = np.asarray(result.augmentation.coefficients, dtype=np.float64)
    fam = own if family is None else get_family(family)
    if fam.name == own.name:
        return own, p
    if not isinstance(own, LinearFamily):
        raise InvalidArgumentError(
            "polish_family", f"starts from a loop of the linear family or of {fam.name!r} itself, not {own.name!r}"
        )
    n = p.shape[-1]
    start = np.zeros(p.shape[:-1] + (fam.n_features(n),))
    start[..., :n] = p
    return fam, start
