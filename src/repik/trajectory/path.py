"""The closed joint path as a periodic C2 curve ``q(s)``, ``s`` in ``[0, 1)``, seam included.

A periodic cubic spline (scipy's ``CubicSpline(..., bc_type="periodic")``) through the samples of the loop, on
the loop's own parameter ``s``: the task error of the timed trajectory is then measured against ``x(s)`` at the
same ``s``. Position, first and second derivatives are continuous everywhere, across ``s = 0`` too, and the
spline repeats with period 1 (``q(s + 1) = q(s)``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array, positive_float
from repik.errors import InvalidArgumentError

__all__ = ["PeriodicJointPath"]

FloatArray = NDArray[np.float64]


class PeriodicJointPath:
    """Periodic C2 spline ``q(s)`` through a closed joint path.

    ``path`` ``(S, n)`` radians, sampled at ``s`` (default ``S`` equal steps over ``[0, 1]``, as the trackers
    return them), its last sample the first one again to within ``closure_tol`` (largest joint difference,
    radians); the spline passes through the first sample at both ``s = 0`` and ``s = 1`` (the reported
    :attr:`closure` is the gap that closes). ``s`` must increase strictly from 0 to 1.

    Parameters
    ----------
    path : array_like
        The closed joint path ``(S, n)`` radians, ``S >= 4``.
    s : array_like, optional
        Its loop parameter ``(S,)``, strictly increasing from 0 to 1.
    closure_tol : float
        Largest joint difference (radians) allowed between the last sample and the first.

    Raises
    ------
    InvalidArgumentError
        Naming ``path`` or ``s`` for a wrong shape, a path that does not close, or an ``s`` that does not
        increase.
    """

    def __init__(self, path: ArrayLike, *, s: ArrayLike | None = None, closure_tol: float = 1e-6) -> None:
        from scipy.interpolate import CubicSpline  # lazy: scipy.interpolate costs 0.4 s to import
        q = as_float_array(path, "path", min_ndim=2)
        if q.ndim != 2 or q.shape[0] < 4:
            raise InvalidArgumentError("path", f"expected a closed joint path (S >= 4, n), got shape {q.shape}")
        closure_tol = positive_float(closure_tol, "closure_tol")
        if s is None:
            knots = np.linspace(0.0, 1.0, q.shape[0])
        else:
            knots = as_float_array(s, "s")
            if knots.shape != (q.shape[0],):
                raise InvalidArgumentError("s", f"expected {q.shape[0]} values, one per sample, got {knots.shape}")
            if knots[0] != 0.0 or knots[-1] != 1.0 or np.any(np.diff(knots) <= 0):
                raise InvalidArgumentError("s", "must increase strictly from 0 to 1")
        gap = float(np.max(np.abs(q[-1] - q[0])))
        if gap > closure_tol:
            raise InvalidArgumentError(
                "path",
                f"is not closed: its last sample differs from its first by {np.rad2deg(gap):.4g} deg "
                f"(more than closure_tol = {np.rad2deg(closure_tol):.3g} deg)",
            )
        values = q.copy()
        values[-1] = values[0]
        self._spline = CubicSpline(knots, values, bc_type="periodic")
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)
        self.knots: FloatArray = knots
        self.samples: FloatArray = values
        self.closure = gap
        for arr in (self.knots, self.samples):
            arr.setflags(write=False)

    @property
    def n(self) -> int:
        """The number of joints."""
        return int(self.samples.shape[1])

    def __call__(self, s: ArrayLike, order: int = 0) -> FloatArray:
        """The spline or one of its derivatives.

        Parameters
        ----------
        s : array_like
            Path parameters (any shape), wrapped modulo 1.
        order : int
            0: ``q(s)``; 1: ``q'(s)``; 2: ``q''(s)``.

        Returns
        -------
        ndarray
            ``s.shape + (n,)``, radians (per unit ``s`` for the derivatives).
        """
        s = np.asarray(s, dtype=np.float64)
        spline = (self._spline, self._d1, self._d2)[order]
        return np.asarray(spline(np.mod(s, 1.0)), dtype=np.float64)

    def tool_derivative(self, robot: Any, s: ArrayLike, rows: slice) -> FloatArray:
        """The tool's derivative along the path, ``dp/ds = J(q(s)) q'(s)``.

        Parameters
        ----------
        robot : Kinematics
            The arm.
        s : array_like
            Path parameters (any shape).
        rows : slice
            The rows of the Jacobian that give the tool's velocity (:func:`~repik.trajectory.limits.tool_rows`).

        Returns
        -------
        ndarray
            ``s.shape + (len(rows),)``, task units per unit ``s``.
        """
        J = np.asarray(robot.jacobian(self(s)), dtype=np.float64)[..., rows, :]
        return np.einsum("...mn,...n->...m", J, self(s, 1))
