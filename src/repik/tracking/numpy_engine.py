"""The numpy tracking engine: any robot of the Kinematics protocol and any family, vectorised over the batch.

Each sample of the loop starts from a prediction (the previous configuration; an extrapolation for the augmented
tracker; a null-space pull for the drift-compensated baseline), iterates Newton (eq. 4 or eq. 5) to the
tolerance, then checks the joint step and the singularity measures. A failing entry stops there, with a status
code and the detail its reason reports.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.options import TrackerOptions
from repik.robots.base import Kinematics
from repik.status import TRACKER_CODES

__all__ = ["failure_reason", "restricted_null", "track_numpy"]

FloatArray = NDArray[np.float64]

#: integer status codes of the engines, indices into TRACKER_CODES
OK, NO_CONVERGENCE, SINGULAR_J, SINGULAR_AUG, JUMP, NOT_CLOSED = range(len(TRACKER_CODES))


def failure_reason(code: int, k: int, S: int, detail: float, *, max_newton: int, jump_bound: float) -> str:
    if code == OK:
        return ""
    where = f" at s = {k / (S - 1):.4f} (sample {k} of {S - 1})"
    if code == NO_CONVERGENCE:
        return f"no convergence after {max_newton} Newton iterations (residual {detail:.3g})" + where
    if code == SINGULAR_J:
        return f"singular Jacobian: smallest singular value {detail:.3g}" + where
    if code == SINGULAR_AUG:
        return (
            f"singular augmented Jacobian: smallest singular value of J restricted to null(dk_add/dq) {detail:.3g}"
            + where
        )
    if code == NOT_CLOSED:
        return (
            f"the augmented loop does not close: max |q_i(1) - q_i(0)| = {np.rad2deg(detail):.3g} deg (it crossed "
            "to another branch of the augmented kinematics near an algorithmic singularity)"
        )
    return f"joint jump of {detail:.3g} rad (bound {jump_bound:.3g})" + where


def restricted_null(G: FloatArray) -> FloatArray:
    """Orthonormal basis ``(..., n, m)`` of null(G) for augmenting rows ``G`` ``(..., r, n)``."""
    r = G.shape[-2]
    _, _, vh = np.linalg.svd(G, full_matrices=True)
    return np.swapaxes(vh[..., r:, :], -1, -2)


class _Run:
    """State of one numpy tracker run over a batch: per-entry arrays, updated sample by sample."""

    def __init__(self, robot: Kinematics, x: FloatArray, q0f: FloatArray, fam: Any, coeffs: FloatArray | None,
                 opts: TrackerOptions) -> None:  # fmt: skip
        B, n = q0f.shape
        # without coefficients (the pseudo-inverse tracker) no augmented row is ever read: empty ones stand in
        self.robot, self.x, self.fam, self.opts = robot, x, fam, opts
        self.coeffs: FloatArray = coeffs if coeffs is not None else np.zeros((B, 0))
        S = x.shape[0]
        self.aug = coeffs is not None
        self.hold = self.aug and opts.hold_augmented
        # k_add(q_init): held constant along the loop
        self.c0: FloatArray = fam.value(coeffs, q0f) if coeffs is not None else np.zeros((B, 0))
        self.path = np.full((B, S, n), np.nan)
        self.path[:, 0] = q0f
        self.q = q0f.copy()
        self.alive = np.ones(B, dtype=bool)
        self.status = np.zeros(B, dtype=np.int64)
        self.failed = np.full(B, -1, dtype=np.int64)
        self.detail = np.zeros(B)
        self.max_err = np.zeros(B)
        self.iters = np.zeros(B, dtype=np.int64)
        self.min_sv = np.full(B, np.inf)
        self.min_manip = np.full(B, np.inf)

    def fail(self, ids: NDArray[np.intp], k: int, code: int, values: NDArray[Any]) -> None:
        self.alive[ids] = False
        self.status[ids] = code
        self.failed[ids] = k
        self.detail[ids] = values
        self.path[ids, k] = np.nan

    def measure(self, ids: NDArray[np.intp], qk: FloatArray, k: int) -> None:
        """Manipulability (eq. 8) and the singularity measure at the converged configurations."""
        J = self.robot.jacobian(qk)
        JJt = J @ np.swapaxes(J, -1, -2)
        self.min_manip[ids] = np.minimum(self.min_manip[ids], np.sqrt(np.maximum(np.linalg.det(JJt), 0.0)))
        if not self.aug:
            smin = np.sqrt(np.maximum(np.linalg.eigvalsh(JJt)[:, 0], 0.0))
        else:
            # J_aug = [J; G] is singular exactly when J restricted to null(G) is
            M = J @ restricted_null(self.fam.gradient(self.coeffs[ids], qk))
            smin = np.linalg.svd(M, compute_uv=False)[:, -1]
        self.min_sv[ids] = np.minimum(self.min_sv[ids], smin)
        bad = smin < self.opts.singular_tol
        if np.any(bad):
            self.fail(ids[bad], k, SINGULAR_AUG if self.aug else SINGULAR_J, smin[bad])

    def predict(self, todo: NDArray[np.intp], k: int, pull: tuple[FloatArray, FloatArray] | None) -> None:
        """The start of sample ``k``'s Newton iteration."""
        q, path = self.q, self.path
        if pull is not None:
            alpha, q_ref = pull
            J = self.robot.jacobian(q[todo])
            null_proj = np.eye(q.shape[1]) - np.linalg.pinv(J) @ J
            q[todo] += alpha[todo, None] * np.einsum("bnp,bp->bn", null_proj, q_ref[todo] - q[todo])
        if self.hold and k >= 2:
            # extrapolation of the previous samples (quadratic from the third sample on): the augmented solution
            # is locally unique, so the start only changes the number of Newton steps, not where they converge
            if k >= 3:
                q[todo] = 3.0 * (path[todo, k - 1] - path[todo, k - 2]) + path[todo, k - 3]
            else:
                q[todo] = 2.0 * path[todo, k - 1] - path[todo, k - 2]

    def residual(self, todo: NDArray[np.intp], qk: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
        e = self.robot.task_error(target, self.robot.fk(qk))
        if not self.hold:
            return e, e
        return e, np.concatenate([e, self.c0[todo] - self.fam.value(self.coeffs[todo], qk)], axis=-1)

    def step(self, todo: NDArray[np.intp], qk: FloatArray, e: FloatArray, res: FloatArray) -> FloatArray:
        """One Newton step: eq. (4) (``J^T (J J^T)^-1 e``) or eq. (5) (``J_aug^-1 [e; ...]``)."""
        J = self.robot.jacobian(qk)
        if self.aug:
            lhs = np.concatenate([J, self.fam.gradient(self.coeffs[todo], qk)], axis=-2)
            r = J.shape[-1] - J.shape[-2]
            rhs = res if self.hold else np.concatenate([e, np.zeros((len(todo), r))], axis=-1)
        else:
            lhs, rhs = J @ np.swapaxes(J, -1, -2), e
        try:
            sol = np.linalg.solve(lhs, rhs[..., None])[..., 0]
        except np.linalg.LinAlgError:
            sol = np.einsum("bij,bj->bi", np.linalg.pinv(lhs), rhs)
        return np.asarray(sol if self.aug else np.einsum("bmn,bm->bn", J, sol), dtype=np.float64)

    def polish(self, done: NDArray[np.intp], qk: FloatArray, res: FloatArray) -> None:
        """One more Newton step on the converged entries of the augmented system: the residual drops to rounding."""
        lhs = np.concatenate([self.robot.jacobian(qk), self.fam.gradient(self.coeffs[done], qk)], axis=-2)
        try:
            self.q[done] = qk + np.linalg.solve(lhs, res[..., None])[..., 0]
        except np.linalg.LinAlgError:
            pass

    def newton(self, todo: NDArray[np.intp], k: int) -> None:
        target, opts = self.x[k], self.opts
        for it in range(opts.max_newton + 1):
            qk = self.q[todo]
            e, res = self.residual(todo, qk, target)
            norms = np.linalg.norm(res, axis=-1)
            conv = norms < opts.tol
            if it == opts.max_newton:
                if not np.all(conv):
                    self.fail(todo[~conv], k, NO_CONVERGENCE, norms[~conv])
                return
            if self.hold and np.any(conv):
                self.polish(todo[conv], qk[conv], res[conv])
            if np.all(conv):
                return
            todo, qk, e, res = todo[~conv], qk[~conv], e[~conv], res[~conv]
            self.iters[todo] += 1
            self.q[todo] = qk + opts.xi * self.step(todo, qk, e, res)

    def accept(self, k: int) -> None:
        """Check the joint step of the entries still alive, record sample ``k`` and its measures."""
        ids = np.flatnonzero(self.alive)
        step = np.linalg.norm(self.q[ids] - self.path[ids, k - 1], axis=-1)
        jump = step > self.opts.jump_bound
        if np.any(jump):
            self.fail(ids[jump], k, JUMP, step[jump])
            ids = ids[~jump]
        if ids.size == 0:
            return
        self.path[ids, k] = self.q[ids]
        err = np.linalg.norm(self.robot.task_error(self.x[k], self.robot.fk(self.q[ids])), axis=-1)
        self.max_err[ids] = np.maximum(self.max_err[ids], err)
        self.measure(ids, self.q[ids], k)


def track_numpy(
    robot: Kinematics,
    x: FloatArray,
    q0f: FloatArray,
    fam: Any,
    coeffs: FloatArray | None,
    opts: TrackerOptions,
    *,
    pull: tuple[FloatArray, FloatArray] | None = None,
) -> tuple[NDArray[Any], ...]:
    """Generic engine: any Kinematics and any family, vectorised over the batch with numpy.

    Returns ``(path, status codes, failed sample, detail, max error, min singular value, min manipulability,
    Newton iterations)`` per entry. ``pull = (alpha (B,), q_ref (B, n))`` adds the null-space predictor of the
    drift-compensated baseline before each sample's Newton iteration: ``q <- q + alpha (I - J^# J)(q_ref - q)``.
    """
    run = _Run(robot, x, q0f, fam, coeffs, opts)
    run.measure(np.arange(q0f.shape[0]), run.q, 0)
    for k in range(1, x.shape[0]):
        todo = np.flatnonzero(run.alive)
        if todo.size == 0:
            break
        run.predict(todo, k, pull)
        run.newton(todo, k)
        if np.any(run.alive):
            run.accept(k)
    return run.path, run.status, run.failed, run.detail, run.max_err, run.min_sv, run.min_manip, run.iters
