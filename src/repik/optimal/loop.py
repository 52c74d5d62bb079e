"""The shortest closed Q-loop tracing an X-loop: the yardstick for every method.

Direct transcription of the repeatable task (eq. 3) with the length of eq. (38): the variables are the loop's
samples ``q_0, ..., q_{S-1}`` (periodic, ``q_S = q_0``, so the loop is closed by construction), the objective
is the sum of joint-space chords ``L = sum_k |q_{k+1} - q_k|`` and forward kinematics ``k(q_k) = x(s_k)``
holds at every sample.

The constraints are eliminated, not penalised. Sample ``k`` lives on its self-motion manifold
``M_k = {q : k(q) = x(s_k)}`` and the optimiser walks on the product ``M_0 x ... x M_{S-1}``: a Riemannian
Newton method with Levenberg-Marquardt trust-region control. A step ``v_k`` in the tangent space ``null J(q_k)``
(orthonormal rows ``N_k`` from the SVD, eq. 6) is mapped back onto ``M_k`` by pseudo-inverse Newton (eq. 4),
so every iterate satisfies forward kinematics to the projection tolerance.

- Gradient: ``dL/dq_k = u_{k-1} - u_k`` with ``u_k`` the unit chord ``(q_{k+1} - q_k) / |q_{k+1} - q_k|``;
  its tangent part ``N_k dL/dq_k`` is the projected gradient, equal to the KKT residual
  ``|dL/dq_k - J_k^T lambda_k|`` with least-squares multipliers ``lambda_k``. Its 2-norm over the samples is
  the reported ``optimality``.
- Hessian: ``N (d^2 L - sum_k lambda_k . d^2 k(q_k)) N^T``, the Hessian of the Lagrangian on the tangent
  spaces (the Riemannian Hessian of an embedded submanifold). The length part is analytic, blocks
  ``(I - u_k u_k^T) / |q_{k+1} - q_k|``; the curvature of ``k`` is a central difference of
  ``robot.jacobian`` along the tangent directions, so any :class:`~repik.kinematics.Kinematics` works.
- Linear algebra: the reduced Hessian is block-cyclic-tridiagonal; ordering the samples
  ``0, 1, S-1, 2, S-2, ...`` makes it banded (bandwidth ``3r - 1``), factorised by LAPACK's banded
  Cholesky (``scipy.linalg.cholesky_banded``), whose failure signals an indefinite matrix and raises the
  damping. The smallest eigenvalue at the end (``scipy.linalg.eig_banded``) is the second-order check:
  positive means a strict local minimum. At a stationary point with negative curvature (a saddle) the method
  steps along the most negative eigenvector and goes on.

It is a local method. :func:`optimal_loop` runs it from several starts (repeatable loops of the section-4
algorithm and pseudo-inverse loops closed up) and keeps the shortest; no result is ever longer than the loop
it started from.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array, check_kinematics, positive_float, positive_int
from repik.algorithm import solve_many
from repik.errors import InvalidArgumentError
from repik.families import Family, get_family
from repik.limits import check_optimal, check_samples
from repik.loops import Loop
from repik.robots.base import Kinematics, wrap_angle
from repik.status import Status
from repik.task import prepare_loop, prepare_q_init, project_to_task
from repik.tracking.result import loop_length
from repik.tracking.trackers import track_pinv

__all__ = ["OptimalResult", "StartRecord", "close_up", "optimal_loop"]

FloatArray = NDArray[np.float64]

#: central-difference step (radians) for the curvature of the forward kinematics
FD_STEP = 1e-5
#: random entries of the automatic start search
DEFAULT_SEARCH_ENTRIES = 32
#: a start sample farther than this from its X-loop point (task units) is bad input, not projected
START_LIMIT = 0.1


# -- results ---------------------------------------------------------------------------------------------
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

    @property
    def initial_length_deg(self) -> float:
        return float(np.rad2deg(self.initial_length))

    @property
    def length_deg(self) -> float:
        return float(np.rad2deg(self.length))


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
    Joint limits are not constraints of the transcription: ``within_joint_limits`` says whether the loop
    respects the robot's ``joint_limits`` (None when it has none).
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

    @property
    def ok(self) -> bool:
        return self.status == Status.OK

    @property
    def length_deg(self) -> float:
        return float(np.rad2deg(self.length))

    @property
    def closure_deg(self) -> float:
        """Largest ``|q_i(1) - q_i(0)|`` in degrees."""
        return float(np.rad2deg(self.closure_max))

    @property
    def max_joint_step_deg(self) -> float:
        return float(np.rad2deg(self.max_joint_step))

    @property
    def q_init(self) -> FloatArray:
        return self.path[0]

    @property
    def q_end(self) -> FloatArray:
        return self.path[-1]

    @property
    def start_length(self) -> float:
        return float("nan") if self.start is None else self.start.initial_length

    @property
    def start_length_deg(self) -> float:
        return float(np.rad2deg(self.start_length))


# -- the reduced problem on the product of self-motion manifolds -----------------------------------------
@lru_cache(maxsize=32)
def _band_layout(S: int, r: int) -> tuple[NDArray[np.intp], ...]:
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
class _Geometry:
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
class _Problem:
    robot: Kinematics
    x: FloatArray  # (S, d) the X-loop samples of q_0 .. q_{S-1}
    fix_entry: bool
    proj_tol: float

    @property
    def S(self) -> int:
        return int(self.x.shape[0])

    def project(self, Q: FloatArray) -> tuple[FloatArray, bool]:
        """Pseudo-inverse Newton (eq. 4) of every sample onto its point of the X-loop."""
        Qp, ok = project_to_task(self.robot, Q, self.x, tol=self.proj_tol, max_iterations=50)
        return Qp, bool(np.all(ok))

    def tracking_error(self, Q: FloatArray) -> float:
        return float(np.max(np.linalg.norm(self.robot.task_error(self.x, self.robot.fk(Q)), axis=-1)))

    def evaluate(self, Q: FloatArray) -> _Geometry:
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
        if self.fix_entry:  # q_0 is no variable: v_0 = 0
            G[0] = 0.0
            diag[0] = np.eye(r)
            off[0] = 0.0
            off[-1] = 0.0
        return _Geometry(float(ell.sum()), D, N, G, diag, off, float(sv[:, -1].min()))

    def band(self, geo: _Geometry, mu: float) -> FloatArray:
        S, r, _ = geo.diag.shape
        drow, dcol, lower, orow, ocol, kd, _ = _band_layout(S, r)
        ab = np.zeros((int(kd) + 1, S * r))
        ab[drow, dcol] = geo.diag[lower]
        ab[orow.ravel(), ocol.ravel()] = geo.off.ravel()
        ab[0] += mu
        return ab

    def to_band_vector(self, v: FloatArray) -> FloatArray:
        S, r = v.shape
        out = np.empty(S * r)
        out[_band_layout(S, r)[-1]] = v.ravel()
        return out

    def from_band_vector(self, w: FloatArray, S: int, r: int) -> FloatArray:
        return w[_band_layout(S, r)[-1]].reshape(S, r)

    def hess_vec(self, geo: _Geometry, v: FloatArray) -> FloatArray:
        """Reduced Hessian times ``v`` ``(S, r)``."""
        out = np.einsum("sij,sj->si", geo.diag, v)
        out += np.einsum("sij,sj->si", geo.off, np.roll(v, -1, axis=0))
        out += np.roll(np.einsum("sji,sj->si", geo.off, v), 1, axis=0)
        return out

    def retract(self, Q: FloatArray, geo: _Geometry, v: FloatArray) -> tuple[FloatArray, bool]:
        """Tangent step ``q_k + N_k^T v_k``, then projection back onto the self-motion manifolds."""
        Qn, ok = self.project(Q + np.einsum("sr,srn->sn", v, geo.N))
        if self.fix_entry:
            Qn[0] = Q[0]
        return Qn, ok


def _decrease(Q: FloatArray, Qn: FloatArray, geo: _Geometry) -> float:
    """``L(Q) - L(Qn)`` chord by chord, free of cancellation: ``|d| - |d'| = (d - d').(d + d') / (|d| + |d'|)``."""
    Dn = np.roll(Qn, -1, axis=0) - Qn
    delta = geo.chords - Dn
    num = np.einsum("sn,sn->s", delta, geo.chords + Dn)
    den = np.linalg.norm(geo.chords, axis=-1) + np.linalg.norm(Dn, axis=-1)
    return float(np.sum(num / den))


@dataclass
class _Descent:
    Q: FloatArray
    status: str
    reason: str
    iterations: int
    geo: _Geometry
    min_eig: float


def _min_eigen(prob: _Problem, geo: _Geometry, *, vector: bool = False) -> tuple[float, FloatArray | None]:
    """Smallest eigenvalue of the reduced Hessian (and its eigenvector, which costs O(N^2), on request)."""
    S, r, _ = geo.diag.shape
    ab = prob.band(geo, 0.0)
    if not vector:
        w = sla.eig_banded(ab, lower=True, eigvals_only=True, select="i", select_range=(0, 0))
        return float(w[0]), None
    w, vec = sla.eig_banded(ab, lower=True, select="i", select_range=(0, 0))
    return float(w[0]), prob.from_band_vector(vec[:, 0], S, r)


def _descend(prob: _Problem, Q: FloatArray, *, gtol: float, max_iterations: int) -> _Descent:
    """Riemannian Newton with Levenberg-Marquardt damping from a closed loop ``Q`` ``(S, n)`` on the manifolds."""
    geo = prob.evaluate(Q)
    S, r = geo.G.shape
    scale = float(np.mean(np.abs(np.diagonal(geo.diag, axis1=-2, axis2=-1))))
    mu_floor = 1e-10 * scale
    mu = 0.0
    status, reason = "max_iterations", ""
    it = 0
    min_eig = float("nan")
    while True:
        gnorm = geo.gnorm
        if gnorm <= gtol:
            # second-order check; leave a saddle along its most negative curvature direction
            min_eig, _ = _min_eigen(prob, geo)
            escaped = None
            if min_eig < -1e-8 * scale:
                w = _min_eigen(prob, geo, vector=True)[1]
                assert w is not None
                escaped = _escape(prob, Q, geo, w)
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
            actual = _decrease(Q, Qn, geo)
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
            status = "stalled"
            reason = f"no step decreases the length (projected gradient {gnorm:.3g} > gtol {gtol:.3g})"
            break
        geo = prob.evaluate(Q)
    if np.isnan(min_eig):
        min_eig = _min_eigen(prob, geo)[0]
    return _Descent(Q, status, reason, it, geo, min_eig)


def _escape(prob: _Problem, Q: FloatArray, geo: _Geometry, w: FloatArray) -> FloatArray | None:
    """The first step along the negative-curvature direction ``w`` (both signs, shrinking) that shortens the
    loop, or None."""
    w = w / np.linalg.norm(w)
    for alpha in (1e-1, 3e-2, 1e-2, 3e-3, 1e-3):
        for sign in (1.0, -1.0):
            Qn, ok = prob.retract(Q, geo, sign * alpha * w)
            if ok and _decrease(Q, Qn, geo) > 0.0:
                return Qn
    return None


# -- starts ----------------------------------------------------------------------------------------------
def close_up(robot: Kinematics, x: ArrayLike, path: ArrayLike) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Close an open Q-loop ``(..., S + 1, n)`` (e.g. a pseudo-inverse loop) over samples ``x`` ``(S + 1, d)``:
    subtract the drift linearly, ``q_k - (k / S) (q_S - q_0)``, and project every sample back onto
    ``k(q) = x_k`` by pseudo-inverse Newton (eq. 4). Returns the closed loops ``(..., S + 1, n)`` (last sample
    exactly the first) and a mask of those whose projection converged."""
    path = np.asarray(path, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    S = path.shape[-2] - 1
    w = (np.arange(S + 1) / S)[:, None]
    blended = path - w * (path[..., -1:, :] - path[..., :1, :])
    finite = np.all(np.isfinite(path), axis=(-1, -2))  # a failed run (NaN samples) is not closed up
    q = np.full(path.shape[:-2] + (S, path.shape[-1]), np.nan)
    ok = np.zeros(path.shape[:-2], dtype=bool)
    if np.any(finite):
        q[finite], conv = project_to_task(robot, blended[finite][..., :-1, :], x[:-1], tol=1e-12, max_iterations=50)
        ok[finite] = np.all(conv, axis=-1)
    closed = np.concatenate([q, q[..., :1, :]], axis=-2)
    return closed, ok


def _read_starts(starts: Any, n: int, S: int) -> tuple[list[FloatArray], list[FloatArray]]:
    """Split ``starts`` into entry configurations ``(n,)`` and paths ``(S + 1, n)`` or ``(S, n)``."""
    if isinstance(starts, (list, tuple)):
        items = list(starts)
    else:
        items = [starts]
    entries: list[FloatArray] = []
    paths: list[FloatArray] = []
    for item in items:
        from_result = hasattr(item, "path") and not isinstance(item, np.ndarray)
        arr = as_float_array(item.path if from_result else item, "starts", last_dim=n, min_ndim=1)
        if arr.ndim == 1:
            entries.append(arr)
        elif arr.ndim == 2 and not from_result and not isinstance(starts, (list, tuple)):
            if arr.shape[0] == S + 1 and np.allclose(arr[0], arr[-1]):
                raise InvalidArgumentError(
                    "starts",
                    f"an array of shape {arr.shape} is read as entry configurations but looks like a path; "
                    "pass paths in a list ([path]) or as a (B, points + 1, n) array",
                )
            entries.extend(arr)
        elif arr.ndim == 2:
            if arr.shape[0] == S + 1 or arr.shape[0] == S:
                paths.append(arr)
            elif from_result:
                raise InvalidArgumentError(
                    "starts", f"a result with {arr.shape[0]} samples does not match points = {S} ({S + 1} samples)"
                )
            else:
                entries.extend(arr)
        elif arr.ndim == 3:
            if arr.shape[1] not in (S, S + 1):
                raise InvalidArgumentError(
                    "starts", f"paths of shape {arr.shape[1:]} do not match points = {S} (expected {S + 1} samples)"
                )
            paths.extend(arr)
        else:
            raise InvalidArgumentError("starts", f"expected entries (n,), (B, n) or paths (S + 1, n), got {arr.shape}")
    return entries, paths


def _fmt(q: FloatArray) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in np.rad2deg(q)) + ")"


def _starts_from_entries(
    robot: Kinematics, x: FloatArray, entries: FloatArray, family: Family, labels: Sequence[str]
) -> tuple[list[tuple[str, FloatArray]], list[StartRecord]]:
    """Closed loops from entry configurations ``(B, n)``: the section-4 algorithm with ``family`` and the
    pseudo-inverse loop closed up (:func:`close_up`)."""
    good: list[tuple[str, FloatArray]] = []
    failed: list[StartRecord] = []
    sol = solve_many(robot, x, entries, family=family)
    for i in range(len(entries)):
        label = f"{family.name} from {labels[i]}"
        if bool(sol.ok[i]):
            good.append((label, sol.track.path[i]))
        else:
            failed.append(_failed(label, str(np.asarray(sol.track.reason)[i])))
    pinv = track_pinv(robot, x, entries)
    closed, ok = close_up(robot, x, pinv.path)
    pinv_ok = np.asarray(pinv.status) == Status.OK
    for i in range(len(entries)):
        label = f"pinv closed up from {labels[i]}"
        if pinv_ok[i] and ok[i]:
            good.append((label, closed[i]))
        else:
            why = str(np.asarray(pinv.reason)[i]) if not pinv_ok[i] else "closing projection did not converge"
            failed.append(_failed(label, why))
    return good, failed


def _failed(label: str, reason: str, status: str = "failed") -> StartRecord:
    nan = float("nan")
    return StartRecord(label, status, reason, nan, nan, nan, 0, 0.0)


def _periodic_joints(robot: Kinematics, q: FloatArray) -> NDArray[np.bool_]:
    """Joints (without finite limits) along which the kinematics repeats after a full turn, checked at ``q``."""
    n = robot.n
    err = np.linalg.norm(robot.task_error(robot.fk(q), robot.fk(q + 2.0 * np.pi * np.eye(n))), axis=-1)
    periodic = err < 1e-9
    limits = getattr(robot, "joint_limits", None)
    if limits is not None:
        lo, hi = (np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)) for v in limits)
        periodic &= ~(np.isfinite(lo) | np.isfinite(hi))
    return periodic


def _wrap_periodic(robot: Kinematics, path: FloatArray) -> FloatArray:
    """Shift periodic joints of a loop ``(..., S, n)`` by whole turns so that its entry lies in ``[-pi, pi)``."""
    periodic = _periodic_joints(robot, path.reshape(-1, path.shape[-1])[0])
    q0 = path[..., :1, :]
    return path + np.where(periodic, wrap_angle(q0) - q0, 0.0)


def _search_entries(robot: Kinematics, x0: FloatArray, count: int, seed: int) -> FloatArray:
    """``count`` random configurations (fixed ``seed``) projected onto the self-motion manifold at ``x(0)``
    (periodic joints wrapped into ``[-pi, pi)``)."""
    rng = np.random.default_rng(seed)
    limits = getattr(robot, "joint_limits", None)
    lo, hi = np.full(robot.n, -np.pi), np.full(robot.n, np.pi)
    if limits is not None:
        lo_l, hi_l = (np.broadcast_to(np.asarray(v, dtype=np.float64), (robot.n,)) for v in limits)
        finite = np.isfinite(lo_l) & np.isfinite(hi_l)
        lo, hi = np.where(finite, lo_l, lo), np.where(finite, hi_l, hi)
    q = rng.uniform(lo, hi, size=(count, robot.n))
    qp, ok = project_to_task(robot, q, x0, tol=1e-12)
    qp = qp[ok]
    return _wrap_periodic(robot, qp[:, None, :])[:, 0, :] if len(qp) else qp


def _within_limits(robot: Kinematics, path: FloatArray) -> bool | None:
    limits = getattr(robot, "joint_limits", None)
    if limits is None:
        return None
    lo, hi = (np.asarray(v, dtype=np.float64) for v in limits)
    return bool(np.all((path >= lo) & (path <= hi)))


# -- the public function ---------------------------------------------------------------------------------
def optimal_loop(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    *,
    points: int = 360,
    starts: Any = None,
    fix_entry: bool = False,
    family: str | Family = "linear",
    search_entries: int | None = None,
    max_starts: int = 4,
    seed: int = 0,
    gtol: float = 1e-9,
    max_iterations: int = 300,
    tol: float = 1e-12,
) -> OptimalResult:
    """Shortest closed Q-loop tracing ``loop`` (a local optimum of eq. 38 subject to eq. 3), by direct transcription.

    ``points`` equal steps in ``s`` (``points + 1`` samples, the last equal to the first). ``starts``:

    - ``None``: ``search_entries`` (default 32) random configurations (``seed``; uniform in the joint limits,
      or in ``[-pi, pi)``) projected onto the self-motion manifold at ``x(0)``, each giving two closed loops
      as an entry does (below); with ``starts`` given, ``search_entries`` (default 0) adds such entries;
    - entry configurations ``(n,)`` or ``(B, n)`` radians (projected onto ``x(0)`` if slightly off): each gives
      the repeatable loop of the section-4 algorithm with ``family`` and its pseudo-inverse loop (eq. 4)
      closed up by :func:`close_up`;
    - closed paths ``(points + 1, n)`` (in a list) or ``(B, points + 1, n)``, or result objects with a
      ``path`` (``TrackResult``, ``SolveResult``, ``OptimalResult``); each sample is first projected onto its
      X-loop point;
    - a list mixing these.

    The ``max_starts`` shortest starts are optimised and the shortest result is returned, its joints that repeat
    after a full turn shifted by whole turns so that ``q(0)`` lies in ``[-pi, pi)``. With
    ``fix_entry=True`` the first sample stays at the start's entry (the shortest closed loop *through* that
    entry). The descent stops when the projected gradient's 2-norm is at most ``gtol`` or after
    ``max_iterations`` Newton iterations per start; every sample satisfies forward kinematics to ``tol``.
    """
    t0 = time.perf_counter()
    points = positive_int(points, "points", minimum=4)
    gtol = positive_float(gtol, "gtol")
    tol = positive_float(tol, "tol")
    max_iterations = positive_int(max_iterations, "max_iterations")
    max_starts = positive_int(max_starts, "max_starts")
    if search_entries is None:
        search_entries = DEFAULT_SEARCH_ENTRIES if starts is None else 0
    search_entries = positive_int(search_entries, "search_entries", minimum=0 if starts is not None else 1)
    seed = positive_int(seed, "seed", minimum=0)
    if not isinstance(fix_entry, (bool, np.bool_)):
        raise InvalidArgumentError("fix_entry", f"expected True or False, got {fix_entry!r}")
    fam = get_family(family)
    check_kinematics(robot)
    check_optimal("points", points, samples=points + 1, n=robot.n, r=max(robot.n - robot.m, 1))
    if search_entries:
        check_samples("search_entries", search_entries, count=search_entries, n=robot.n, m=robot.m)
    x = prepare_loop(robot, loop, points)
    if robot.n - robot.m < 1:
        raise InvalidArgumentError("robot", f"is not redundant (n = {robot.n}, m = {robot.m})")
    S = x.shape[0] - 1
    n = robot.n

    # 1. candidate closed loops
    entry_list, paths = ([], []) if starts is None else _read_starts(starts, n, S)
    entries_arr = np.empty((0, n))
    if entry_list:
        try:
            entries_arr = prepare_q_init(robot, x[0], np.asarray(entry_list), tol=tol)
        except InvalidArgumentError as exc:
            raise InvalidArgumentError("starts", f"entry configurations: {str(exc).split(': ', 1)[-1]}") from None
    labels = [f"entry {_fmt(q)}" for q in entries_arr]
    if search_entries:
        found = _search_entries(robot, x[0], search_entries, int(seed))
        labels += [f"search entry {i} {_fmt(q)}" for i, q in enumerate(found)]
        entries_arr = np.concatenate([entries_arr, found])
    candidates: list[tuple[str, FloatArray]] = []
    records: list[StartRecord] = []
    if len(entries_arr):
        good, failed = _starts_from_entries(robot, x, entries_arr, fam, labels)
        candidates += good
        records += failed
    for i, p in enumerate(paths):
        q = p[:S]
        miss = np.linalg.norm(robot.task_error(x[:S], robot.fk(q)), axis=-1)
        if np.max(miss) > START_LIMIT:
            k = int(np.argmax(miss))
            raise InvalidArgumentError(
                "starts", f"path {i} misses the X-loop by {miss[k]:.3g} at sample {k}: not a loop of this X-loop"
            )
        if p.shape[0] == S + 1 and not np.allclose(p[0], p[-1], atol=1e-6):
            raise InvalidArgumentError(
                "starts", f"path {i} is not closed (|q(1) - q(0)| = {np.abs(p[-1] - p[0]).max():.3g})"
            )
        candidates.append((f"path {i}", np.concatenate([q, q[:1]])))

    prob = _Problem(robot, x[:S], bool(fix_entry), tol)
    # 2. project every candidate tightly and rank by length
    ranked: list[tuple[float, str, FloatArray]] = []
    for label, p in candidates:
        q, ok = prob.project(np.array(p[:S]))
        if fix_entry:
            q[0] = p[0]
        if not ok or not np.all(np.isfinite(q)):
            records.append(_failed(label, "projection of its samples onto the X-loop did not converge"))
            continue
        ranked.append((float(loop_length(np.concatenate([q, q[:1]]))), label, q))
    ranked.sort(key=lambda t: t[0])

    # 3. descend from the shortest ones
    best: tuple[_Descent, StartRecord] | None = None
    for j, (L0, label, q) in enumerate(ranked):
        if j >= max_starts:
            records.append(
                StartRecord(
                    label, "skipped", f"not among the {max_starts} shortest starts", L0, L0, float("nan"), 0, 0.0
                )
            )
            continue
        t1 = time.perf_counter()
        d = _descend(prob, q, gtol=gtol, max_iterations=max_iterations)
        L = d.geo.length
        if L > L0:  # rounding only: never return a loop longer than its start
            d = _Descent(q, d.status, d.reason, d.iterations, prob.evaluate(q), d.min_eig)
            L = L0
        rec = StartRecord(label, d.status, d.reason, L0, L, d.geo.gnorm, d.iterations, time.perf_counter() - t1)
        records.append(rec)
        if best is None or L < best[0].geo.length:
            best = (d, rec)

    s = np.linspace(0.0, 1.0, S + 1)
    if best is None:
        why = "; ".join(f"{r.label}: {r.reason}" for r in records) or "no starts"
        nan = float("nan")
        return OptimalResult(
            path=np.full((S + 1, n), np.nan), s=s, status="no_start", reason=f"no closed loop to start from ({why})",
            length=nan, closure=nan, closure_max=nan, max_tracking_error=nan, max_joint_step=nan, optimality=nan,
            optimality_max=nan, min_hessian_eigenvalue=nan, min_singular_value=nan, iterations=0,
            time=time.perf_counter() - t0, fix_entry=bool(fix_entry), within_joint_limits=None, start=None,
            starts=tuple(records),
        )  # fmt: skip
    d, rec = best
    path = _wrap_periodic(robot, np.concatenate([d.Q, d.Q[:1]]))
    step = np.abs(np.diff(path, axis=0))
    per_sample = np.linalg.norm(d.geo.G, axis=-1)
    return OptimalResult(
        path=path,
        s=s,
        status=d.status,
        reason=f"{d.reason} (start: {rec.label})",
        length=float(loop_length(path)),
        closure=float(np.linalg.norm(path[-1] - path[0])),
        closure_max=float(np.max(np.abs(path[-1] - path[0]))),
        max_tracking_error=prob.tracking_error(path[:-1]),
        max_joint_step=float(step.max()),
        optimality=d.geo.gnorm,
        optimality_max=float(per_sample.max()),
        min_hessian_eigenvalue=d.min_eig,
        min_singular_value=d.geo.sv_min,
        iterations=d.iterations,
        time=time.perf_counter() - t0,
        fix_entry=bool(fix_entry),
        within_joint_limits=_within_limits(robot, path),
        start=rec,
        starts=tuple(records),
    )
