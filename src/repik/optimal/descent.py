"""The descent on the product of self-motion manifolds: Riemannian Newton with Levenberg-Marquardt control.

Each step solves the damped reduced Newton system by LAPACK's banded Cholesky
(``scipy.linalg.cholesky_banded``), whose failure signals an indefinite matrix and raises the damping; the
step is retracted onto the manifolds (:meth:`~repik.optimal.problem.Problem.retract`) and accepted by the
usual ratio of actual to predicted decrease. At a stationary point the smallest eigenvalue of the reduced
Hessian (``scipy.linalg.eig_banded``) is the second-order check: positive means a strict local minimum; at a
saddle the method steps along the most negative eigenvector and goes on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from repik.optimal.problem import Geometry, Problem, min_eigen
from repik.status import Status

__all__ = ["Descent", "descend", "escape"]

FloatArray = NDArray[np.float64]


@dataclass
class Descent:
    """Where one descent ended: the samples ``Q`` ``(S, n)``, its status and the geometry there."""

    Q: FloatArray
    status: str
    reason: str
    iterations: int
    geo: Geometry
    min_eig: float


def descend(prob: Problem, Q: FloatArray, *, gtol: float, max_iterations: int) -> Descent:
    """Riemannian Newton with Levenberg-Marquardt damping from a closed loop ``Q`` ``(S, n)`` on the manifolds."""
    import scipy.linalg as sla  # lazy: 0.2 s to import, for the optimum only
    geo = prob.evaluate(Q)
    S, r = geo.G.shape
    scale = float(np.mean(np.abs(np.diagonal(geo.diag, axis1=-2, axis2=-1))))
    mu_floor = 1e-10 * scale
    mu = 0.0
    status, reason = Status.MAX_ITERATIONS, ""
    it = 0
    min_eig = float("nan")
    while True:
        gnorm = geo.gnorm
        if gnorm <= gtol:
            # second-order check; leave a saddle along its most negative curvature direction
            min_eig, _ = min_eigen(prob, geo)
            escaped = None
            if min_eig < -1e-8 * scale:
                w = min_eigen(prob, geo, vector=True)[1]
                assert w is not None
                escaped = escape(prob, Q, geo, w)
            if escaped is None:
                status, reason = Status.OK, f"projected gradient {gnorm:.3g} <= gtol {gtol:.3g}"
                if min_eig < -1e-8 * scale:
                    reason += f"; a saddle point (smallest Hessian eigenvalue {min_eig:.3g})"
                break
            Q = escaped
            geo = prob.evaluate(Q)
            it += 1
            continue
        if it >= max_iterations:
            reason = f"projected gradient {gnorm:.3g} > gtol {gtol:.3g} after {max_iterations} iterations"
            break
        accepted = False
        for _ in range(60):
            try:
                cb = sla.cholesky_banded(prob.band(geo, mu), lower=True)
            except np.linalg.LinAlgError:
                mu = max(4.0 * mu, mu_floor * 1e4)
                continue
            v = -prob.from_band_vector(sla.cho_solve_banded((cb, True), prob.to_band_vector(geo.G)), S, r)
            pred = -float(np.sum(geo.G * v) + 0.5 * np.sum(v * prob.hess_vec(geo, v)))
            if pred <= 0.0:  # only by rounding: the model is flat to machine precision
                break
            Qn, ok = prob.retract(Q, geo, v)
            if not ok:
                mu = max(4.0 * mu, mu_floor * 1e4)
                continue
            actual = prob.decrease(Q, Qn, geo)
            rho = actual / pred
            if actual > 0.0 and (rho > 0.1 or pred < 1e-15 * geo.length):
                Q = Qn
                mu = mu / 4.0 if rho > 0.75 else mu
                if mu < mu_floor:
                    mu = 0.0
                accepted = True
                break
            mu = max(4.0 * mu, mu_floor * 1e4)
        it += 1
        if not accepted:
            status = Status.STALLED
            reason = f"no step decreases the length (projected gradient {gnorm:.3g} > gtol {gtol:.3g})"
            break
        geo = prob.evaluate(Q)
    if np.isnan(min_eig):
        min_eig = min_eigen(prob, geo)[0]
    return Descent(Q, status, reason, it, geo, min_eig)


def escape(prob: Problem, Q: FloatArray, geo: Geometry, w: FloatArray) -> FloatArray | None:
    """The first step along the negative-curvature direction ``w`` (both signs, shrinking) that shortens the
    loop, or None."""
    w = w / np.linalg.norm(w)
    for alpha in (1e-1, 3e-2, 1e-2, 3e-3, 1e-3):
        for sign in (1.0, -1.0):
            Qn, ok = prob.retract(Q, geo, sign * alpha * w)
            if ok and prob.decrease(Q, Qn, geo) > 0.0:
                return Qn
    return None
