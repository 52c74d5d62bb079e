"""The transcription of the repeatable task on the product of self-motion manifolds.

The variables are the loop's samples ``q_0, ..., q_{S-1}`` (periodic, ``q_S = q_0``, so the loop is closed by
construction), the objective is the sum of joint-space chords ``L = sum_k |q_{k+1} - q_k|`` (eq. 38) and
forward kinematics ``k(q_k) = x(s_k)`` (eq. 3) holds at every sample. Sample ``k`` lives on its self-motion
manifold ``M_k = {q : k(q) = x(s_k)}``; a step ``v_k`` in the tangent space ``null J(q_k)`` (orthonormal rows
``N_k`` from the SVD, eq. 6) is mapped back onto ``M_k`` by pseudo-inverse Newton (eq. 4).

- Gradient: ``dL/dq_k = u_{k-1} - u_k`` with ``u_k`` the unit chord ``(q_{k+1} - q_k) / |q_{k+1} - q_k|``;
  its tangent part ``N_k dL/dq_k`` is the projected gradient, equal to the KKT residual
  ``|dL/dq_k - J_k^T lambda_k|`` with least-squares multipliers ``lambda_k``.
- Hessian: ``N (d^2 L - sum_k lambda_k . d^2 k(q_k)) N^T``, the Hessian of the Lagrangian on the tangent
  spaces (the Riemannian Hessian of an embedded submanifold). The length part is analytic, blocks
  ``(I - u_k u_k^T) / |q_{k+1} - q_k|``; the curvature of ``k`` is a central difference of
  ``robot.jacobian`` along the tangent directions, so any :class:`~repik.robots.base.Kinematics` works.
- Linear algebra: the reduced Hessian is block-cyclic-tridiagonal; ordering the samples
  ``0, 1, S-1, 2, S-2, ...`` makes it banded (bandwidth ``3r - 1``), stored in LAPACK lower band form.
- A joint that moves nothing (its column of ``J`` is zero at every sample, e.g. a flange rotation under a
  position task) can be shifted by a constant along the whole loop without changing the length: the free
  problem then has a continuum of optima and a singular Hessian along that shift. Such a joint keeps its
  value at sample 0 (a tangent coordinate of sample 0 that is no variable); the optimum is the same loop.
- Joint limits are bounds: a logarithmic barrier ``-w sum_k sum_i log(q_ki - lo_i) + log(hi_i - q_ki)`` of weight
  ``w =`` :data:`BARRIER_WEIGHT` joins the objective (its gradient and diagonal Hessian restricted to the
  tangent spaces), and a step whose projection leaves the bounds is rejected, so every iterate stays inside.
  At an active bound the optimum then stands off it by about ``w / |dL/dq|``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.robots.base import Kinematics
from repik.task import project_to_task

__all__ = ["BARRIER_WEIGHT", "FD_STEP", "Geometry", "Problem", "band_layout", "decrease", "min_eigen"]

FloatArray = NDArray[np.float64]

#: central-difference step (radians) for the curvature of the forward kinematics
FD_STEP = 1e-5
#: a joint whose Jacobian column is below this (relative to the largest entry) at every sample moves nothing
INERT_TOL = 1e-12
#: weight of the logarithmic barrier that keeps every sample inside the joint limits (radians): the optimum
#: stands off an active bound by about BARRIER_WEIGHT / |dL/dq|, a few thousandths of a degree
BARRIER_WEIGHT = 1e-6


@lru_cache(maxsize=32)
def band_layout(S: int, r: int) -> tuple[NDArray[Any], ...]:
    """Index arrays placing the ``(S, r, r)`` diagonal blocks and the ``(S, r, r)`` couplings of samples
    ``k, k+1`` (periodic) into LAPACK lower band storage, samples ordered ``0, 1, S-1, 2, S-2, ...``."""
    order = [0]
    lo, hi = 1, S - 1
    while lo <= hi:
        order.append(lo)
        if hi != lo:
            order.append(hi)
        lo, hi = lo + 1, hi - 1
    pos = np.empty(S, dtype=np.intp)
    pos[np.asarray(order)] = np.arange(S)
    base = pos * r
    a = np.arange(r)
    di = np.broadcast_to(base[:, None, None] + a[None, :, None], (S, r, r))
    dj = np.broadcast_to(base[:, None, None] + a[None, None, :], (S, r, r))
    oi = np.broadcast_to(base[:, None, None] + a[None, :, None], (S, r, r))
    oj = np.broadcast_to(np.roll(base, -1)[:, None, None] + a[None, None, :], (S, r, r))
    lower = di >= dj
    orow, ocol = np.maximum(oi, oj), np.minimum(oi, oj)
    kd = int(max(np.max(orow - ocol), r - 1))
    # a variable's position in band order, for scattering the step back to samples
    var = (base[:, None] + a[None, :]).ravel()
    return di[lower] - dj[lower], dj[lower], lower, orow - ocol, ocol, np.asarray(kd), var


@dataclass
class Geometry:
    """Everything one iterate needs: chords, tangent bases, projected gradient and reduced Hessian blocks."""

    length: float
    chords: FloatArray  # (S, n): q_{k+1} - q_k
    N: FloatArray  # (S, r, n) orthonormal rows of null J(q_k)
    G: FloatArray  # (S, r) projected gradient
    diag: FloatArray  # (S, r, r) diagonal blocks of the reduced Hessian
    off: FloatArray  # (S, r, r) coupling of samples k (rows) and k + 1 (columns)
    sv_min: float

    @property
    def gnorm(self) -> float:
        return float(np.linalg.norm(self.G))


@dataclass(frozen=True)
class Problem:
    robot: Kinematics
    x: FloatArray  # (S, d) the X-loop samples of q_0 .. q_{S-1}
    fix_entry: bool
    proj_tol: float
    #: joint limits ``(n,)`` each (infinite where none), kept by a logarithmic barrier of weight ``barrier``
    lower: FloatArray | None = None
    upper: FloatArray | None = None
    barrier: float = 0.0

    @property
    def S(self) -> int:
        return int(self.x.shape[0])

    def project(self, Q: FloatArray) -> tuple[FloatArray, bool]:
        """Pseudo-inverse Newton (eq. 4) of every sample onto its point of the X-loop."""
        Qp, ok = project_to_task(self.robot, Q, self.x, tol=self.proj_tol, max_iterations=50)
        return Qp, bool(np.all(ok))

    def inside(self, Q: FloatArray) -> bool:
        """Whether every sample lies strictly inside the joint limits."""
        if self.lower is None or self.upper is None:
            return True
        return bool(np.all((Q > self.lower) & (Q < self.upper)))

    def barrier_terms(self, Q: FloatArray) -> tuple[float, FloatArray, FloatArray]:
        """Value, gradient ``(S, n)`` and Hessian diagonal ``(S, n)`` of the joint-limit barrier."""
        if self.lower is None or self.upper is None or self.barrier == 0.0:
            z = np.zeros_like(Q)
            return 0.0, z, z
        w = self.barrier
        a = np.where(np.isfinite(self.lower), Q - self.lower, np.inf)
        b = np.where(np.isfinite(self.upper), self.upper - Q, np.inf)
        if np.any(a <= 0) or np.any(b <= 0):
            return float("inf"), np.zeros_like(Q), np.zeros_like(Q)
        value = -w * float(np.sum(np.log(a[np.isfinite(a)])) + np.sum(np.log(b[np.isfinite(b)])))
        return value, -w / a + w / b, w / a**2 + w / b**2

    def decrease(self, Q: FloatArray, Qn: FloatArray, geo: Geometry) -> float:
        """Decrease of the objective (length plus barrier) from ``Q`` to ``Qn`` (``-inf`` outside the bounds)."""
        if not self.inside(Qn):
            return -float("inf")
        return decrease(Q, Qn, geo) + self.barrier_terms(Q)[0] - self.barrier_terms(Qn)[0]

    def tracking_error(self, Q: FloatArray) -> float:
        return float(np.max(np.linalg.norm(self.robot.task_error(self.x, self.robot.fk(Q)), axis=-1)))

    def evaluate(self, Q: FloatArray) -> Geometry:
        """Chords, tangent bases, projected gradient and reduced Hessian of the Lagrangian at ``Q`` ``(S, n)``."""
        robot = self.robot
        n = Q.shape[-1]
        m = robot.m
        r = n - m
        D = np.roll(Q, -1, axis=0) - Q
        ell = np.linalg.norm(D, axis=-1)
        U = D / ell[:, None]
        g = np.roll(U, 1, axis=0) - U  # dL/dq_k = u_{k-1} - u_k
        J = np.asarray(robot.jacobian(Q))
        u, sv, vh = np.linalg.svd(J, full_matrices=True)
        N = vh[:, m:, :]
        pinned = 0 if self.fix_entry else _align_inert(N, J)
        G = np.einsum("srn,sn->sr", N, g)
        # least-squares multipliers lambda_k = (J_k^T)^+ g_k, by the SVD (a singular J gives no curvature term)
        inv = np.divide(1.0, sv, out=np.zeros_like(sv), where=sv > 1e-12 * max(1.0, float(sv.max())))
        lam = np.einsum("smk,sk,skn,sn->sm", u, inv, vh[:, :m, :], g)
        P = (np.eye(n) - U[:, :, None] * U[:, None, :]) / ell[:, None, None]  # Hessian of |q_{k+1} - q_k|
        NP = N @ P
        diag = NP @ np.swapaxes(N, -1, -2) + N @ np.roll(P, 1, axis=0) @ np.swapaxes(N, -1, -2)
        off = -NP @ np.swapaxes(np.roll(N, -1, axis=0), -1, -2)
        # curvature of the constraints: sum_i lambda_i d^2 k_i along the tangent directions
        h = FD_STEP
        dJ = np.asarray(robot.jacobian(Q[:, None, :] + h * N)) - np.asarray(robot.jacobian(Q[:, None, :] - h * N))
        dJ /= 2.0 * h  # (S, r, m, n): derivative of J along N_j
        C = np.einsum("sin,sjmn,sm->sij", N, dJ, lam)
        diag = diag - 0.5 * (C + np.swapaxes(C, -1, -2))
        if self.barrier:  # the joint-limit barrier, restricted to the tangent spaces
            _, gb, hb = self.barrier_terms(Q)
            G = G + np.einsum("srn,sn->sr", N, gb)
            diag = diag + np.einsum("sin,sn,sjn->sij", N, hb, N)
        if self.fix_entry:  # q_0 is no variable: v_0 = 0
            G[0] = 0.0
            diag[0] = np.eye(r)
            off[0] = 0.0
            off[-1] = 0.0
        elif pinned:  # the inert joints' tangent coordinates of sample 0 are no variables
            G[0, :pinned] = 0.0
            diag[0, :pinned, :] = 0.0
            diag[0, :, :pinned] = 0.0
            diag[0, :pinned, :pinned] = np.eye(pinned)
            off[0, :pinned, :] = 0.0
            off[-1, :, :pinned] = 0.0
        return Geometry(float(ell.sum()), D, N, G, diag, off, float(sv[:, -1].min()))

    def band(self, geo: Geometry, mu: float) -> FloatArray:
        S, r, _ = geo.diag.shape
        drow, dcol, lower, orow, ocol, kd, _ = band_layout(S, r)
        ab = np.zeros((int(kd) + 1, S * r))
        ab[drow, dcol] = geo.diag[lower]
        ab[orow.ravel(), ocol.ravel()] = geo.off.ravel()
        ab[0] += mu
        return ab

    def to_band_vector(self, v: FloatArray) -> FloatArray:
        S, r = v.shape
        out = np.empty(S * r)
        out[band_layout(S, r)[-1]] = v.ravel()
        return out

    def from_band_vector(self, w: FloatArray, S: int, r: int) -> FloatArray:
        return w[band_layout(S, r)[-1]].reshape(S, r)

    def hess_vec(self, geo: Geometry, v: FloatArray) -> FloatArray:
        """Reduced Hessian times ``v`` ``(S, r)``."""
        out = np.einsum("sij,sj->si", geo.diag, v)
        out += np.einsum("sij,sj->si", geo.off, np.roll(v, -1, axis=0))
        out += np.roll(np.einsum("sji,sj->si", geo.off, v), 1, axis=0)
        return out

    def retract(self, Q: FloatArray, geo: Geometry, v: FloatArray) -> tuple[FloatArray, bool]:
        """Tangent step ``q_k + N_k^T v_k``, then projection back onto the self-motion manifolds."""
        Qn, ok = self.project(Q + np.einsum("sr,srn->sn", v, geo.N))
        if self.fix_entry:
            Qn[0] = Q[0]
        return Qn, ok and self.inside(Qn)


def _align_inert(N: FloatArray, J: FloatArray) -> int:
    """Rotate the tangent basis ``N[0]`` ``(r, n)`` in place so that its first rows are the unit vectors of the
    joints that move nothing (zero column of ``J`` ``(S, m, n)`` at every sample); returns how many there are."""
    scale = max(1.0, float(np.abs(J).max()))
    inert = np.flatnonzero(np.all(np.abs(J) <= INERT_TOL * scale, axis=(0, 1)))
    if inert.size == 0 or inert.size >= N.shape[1]:
        return 0
    # e_j lies in null J(q_0): its coordinates in the basis are the columns N[0][:, j]; complete them to an
    # orthonormal basis of the tangent space and express the rows of N[0] in it
    R, _ = np.linalg.qr(np.concatenate([N[0][:, inert], np.eye(N.shape[1])], axis=1))
    N[0] = R.T @ N[0]
    N[0][: inert.size] = np.eye(N.shape[2])[inert]  # exactly e_j (the rotation gives it to rounding)
    return int(inert.size)


def decrease(Q: FloatArray, Qn: FloatArray, geo: Geometry) -> float:
    """``L(Q) - L(Qn)`` chord by chord, free of cancellation: ``|d| - |d'| = (d - d').(d + d') / (|d| + |d'|)``."""
    Dn = np.roll(Qn, -1, axis=0) - Qn
    delta = geo.chords - Dn
    num = np.einsum("sn,sn->s", delta, geo.chords + Dn)
    den = np.linalg.norm(geo.chords, axis=-1) + np.linalg.norm(Dn, axis=-1)
    return float(np.sum(num / den))


def min_eigen(prob: Problem, geo: Geometry, *, vector: bool = False) -> tuple[float, FloatArray | None]:
    """Smallest eigenvalue of the reduced Hessian (and its eigenvector, which costs O(N^2), on request)."""
    import scipy.linalg as sla  # lazy: 0.2 s to import, for the optimum only
    S, r, _ = geo.diag.shape
    ab = prob.band(geo, 0.0)
    if not vector:
        w = sla.eig_banded(ab, lower=True, eigvals_only=True, select="i", select_range=(0, 0))
        return float(w[0]), None
    w, vec = sla.eig_banded(ab, lower=True, select="i", select_range=(0, 0))
    return float(w[0]), prob.from_band_vector(vec[:, 0], S, r)
