"""A time law with continuous path acceleration: :class:`SmoothLaw`, from toppra's law or an exact profile.

toppra's law (:class:`~repik.trajectory.timing.TimeLaw`) holds the path acceleration ``sdd`` constant between
gridpoints, so the joint accelerations ``qdd = q''(s) sd^2 + q'(s) sdd`` jump at every gridpoint (by up to
twice a limit where a time-optimal law switches from accelerating to braking). A :class:`SmoothLaw` keeps the
path ``q(s)`` (a periodic cubic spline, C2 in ``s``) and makes ``s(t)`` C2 as well, so that ``qdd`` is
continuous:

1. The profile ``x(s) = sd(s)^2`` of toppra's periodic law is piecewise linear in ``s`` (its slope is
   ``2 sdd``); its corners are what jumps. It is *opened*: a running minimum over ``2 r + 1`` gridpoints
   (``scipy.ndimage.minimum_filter1d``, wrapping round the loop), then two running means over ``r + 1``
   gridpoints (``uniform_filter1d``). Each mean stays within the minimum's window, so the result is nowhere
   above toppra's profile at the gridpoints: never faster, and the corners rounded off from below.
2. A periodic cubic spline ``X(s)`` through the opened values (``scipy.interpolate.CubicSpline``): ``X`` and
   ``X' = 2 sdd`` are continuous, across the seam too.
3. The times of the gridpoints, ``t_i = integral of ds / sqrt(X(s))`` (Gauss-Legendre on each step; on a step
   that starts or ends at rest, after the change of variable ``s = a + h w^3`` that removes the singularity of
   ``1 / sqrt(x)``, ``x ~ (s - a)^(4/3)`` there), and ``s(t)`` the quintic Hermite interpolant of
   ``(s_i, sd_i, sdd_i)`` at ``t_i`` (``scipy.interpolate.BPoly.from_derivatives``): C2 in ``t``, exact at the
   gridpoints.

Where the opened law breaks a limit, :func:`lowered_profile` lowers toppra's profile there and it is opened
again; what is left, the law is slowed uniformly (:meth:`SmoothLaw.scaled`) just enough that every limit holds.
The price of the smoothness is its cycle time against toppra's. Ramps into and out of a cycle
(:func:`ramp_law`) scale the cycle's profile by ``beta(s) = (1 - (1 - s / L)^3)^(4/3)`` over ``L`` laps (mirrored
for the ramp down): they start (end) at rest with no acceleration (``x ~ s^(4/3)``, so ``sdd ~ s^(1/3) -> 0``
while the time to leave rest, ``integral of s^(-2/3) ds``, stays finite) and meet the cycle with its path
velocity and acceleration.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from scipy.interpolate import BPoly

__all__ = ["SMOOTHING_WINDOW", "SmoothLaw", "law_from_profile", "lowered_profile", "ramp_law", "smooth_periodic_law"]

FloatArray = NDArray[np.float64]
Profile = Callable[[FloatArray], FloatArray]

#: half-width of the opening, as a fraction of the loop's parameter ``s`` (the running minimum spans twice that)
SMOOTHING_WINDOW = 0.01
_GAUSS = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True)
class SmoothLaw:
    """A C2 time law ``s(t)`` through gridpoints (module docstring).

    Attributes
    ----------
    s : ndarray
        The gridpoints ``(M + 1,)``, increasing.
    t : ndarray
        The time at each ``(M + 1,)``, seconds; ``t[-1]`` is the duration.
    sd : ndarray
        The path velocity at each ``(M + 1,)``, 1/s.
    sdd : ndarray
        The path acceleration at each ``(M + 1,)``, 1/s².
    profile : callable
        ``x(s) = sd(s)^2`` of the law before :meth:`scaled`, between the gridpoints too.
    """

    s: FloatArray
    t: FloatArray
    sd: FloatArray
    sdd: FloatArray
    profile: Profile = field(repr=False)
    _poly: BPoly = field(repr=False)
    _k: float = 1.0

    @property
    def duration(self) -> float:
        """How long the law takes, seconds."""
        return float(self.t[-1])

    @property
    def u(self) -> FloatArray:
        """The path acceleration at the gridpoints (the name toppra's law uses)."""
        return self.sdd

    def scaled(self, k: float) -> SmoothLaw:
        """This law run ``k`` times slower (``k > 1``) or faster.

        Parameters
        ----------
        k : float
            The factor on every time, positive.

        Returns
        -------
        SmoothLaw
            The gridpoints' times times ``k``, ``sd / k``, ``sdd / k^2`` (the same path parameters).
        """
        return replace(self, t=self.t * k, sd=self.sd / k, sdd=self.sdd / k**2, _k=self._k * k)

    def x(self, s: FloatArray) -> FloatArray:
        """``sd^2`` at path parameters ``s`` (between gridpoints too).

        Parameters
        ----------
        s : ndarray
            Path parameters (any shape).

        Returns
        -------
        ndarray
            ``sd(s)^2``, ``s.shape``, 1/s².
        """
        return np.asarray(self.profile(np.asarray(s, dtype=np.float64)), dtype=np.float64) / self._k**2

    def __call__(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Path parameter, velocity and acceleration at some times, from the quintic ``s(t)``.

        Parameters
        ----------
        tau : ndarray
            Seconds from the law's start, any shape (clipped to ``[0, duration]``).

        Returns
        -------
        tuple of ndarray
            ``(s, sd, sdd)``, each of ``tau``'s shape.
        """
        w = np.clip(np.asarray(tau, dtype=np.float64) / self._k, 0.0, self.t[-1] / self._k)
        s = np.clip(self._poly(w), self.s[0], self.s[-1])
        sd = np.maximum(self._poly(w, 1), 0.0) / self._k
        return s, sd, self._poly(w, 2) / self._k**2

    def check_points(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(s, sd, sdd)`` at every gridpoint and half-way (in time) between: where the joint rates are checked
        besides the samples.

        Returns
        -------
        tuple of ndarray
            ``(s, sd, sdd)``, each ``(2 M + 1,)``.
        """
        return self(np.concatenate([self.t, 0.5 * (self.t[:-1] + self.t[1:])]))


def _step_times(s: FloatArray, profile: Profile, rest: tuple[bool, bool]) -> FloatArray:
    """``integral of ds / sqrt(x(s))`` over each step ``(M,)``: Gauss-Legendre in ``w`` on ``[0, 1]``; a step at
    rest (``x = 0`` at its start or end, ``x ~ (s - a)^(4/3)``) as ``s = a + h w^3`` (or ``b - h w^3``), whose
    integrand is regular."""
    nodes, weights = (0.5 * (_GAUSS[0] + 1.0), 0.5 * _GAUSS[1])
    a, h = s[:-1, None], np.diff(s)[:, None]
    points = a + h * nodes
    jac = np.broadcast_to(h, points.shape).copy()
    for end, k, sign in ((rest[0], 0, 1.0), (rest[1], -1, -1.0)):
        if end:
            base = s[:-1][k] if sign > 0 else s[1:][k]
            points[k] = base + sign * h[k] * nodes**3
            jac[k] = 3.0 * h[k] * nodes**2
    x = np.asarray(profile(points), dtype=np.float64)
    if not np.all(x > 0):
        raise ValueError("the path velocity profile is not positive inside the law")
    return np.sum(weights * jac / np.sqrt(x), axis=1)


def law_from_profile(
    s: FloatArray, x: FloatArray, dx: FloatArray, profile: Profile, *, rest: tuple[bool, bool] = (False, False)
) -> SmoothLaw:
    """The C2 law through a path velocity profile (module docstring, steps 2 and 3).

    Parameters
    ----------
    s : ndarray
        The gridpoints ``(M + 1,)``, increasing.
    x : ndarray
        ``sd^2`` at each ``(M + 1,)``, 1/s².
    dx : ndarray
        ``d(sd^2)/ds = 2 sdd`` at each ``(M + 1,)``.
    profile : callable
        ``sd^2`` at any path parameter between them, positive inside the law.
    rest : tuple of bool
        Whether the law starts / ends at rest (``x = 0`` there).

    Returns
    -------
    SmoothLaw
        The law.

    Raises
    ------
    ValueError
        Where the profile is not positive inside the law.
    """
    t = np.concatenate([[0.0], np.cumsum(_step_times(s, profile, rest))])
    sd = np.sqrt(np.maximum(x, 0.0))
    return SmoothLaw(s=s, t=t, sd=sd, sdd=0.5 * dx, profile=profile, _poly=_quintic_hermite(t, s, sd, 0.5 * dx))


def _quintic_hermite(t: FloatArray, y: FloatArray, dy: FloatArray, ddy: FloatArray) -> BPoly:
    """The C2 quintic through ``(y, dy, ddy)`` at ``t``, what ``BPoly.from_derivatives`` builds, its Bernstein
    coefficients written at once for every step (``from_derivatives`` loops over them in Python): on a step of
    length ``h``, ``c1 = y0 + h dy0 / 5`` and ``c2 = y0 + 2 h dy0 / 5 + h^2 ddy0 / 20``, mirrored at its end."""
    from scipy.interpolate import BPoly  # lazy: scipy.interpolate costs 0.4 s to import
    h = np.diff(t)
    a, b = slice(None, -1), slice(1, None)
    c = np.stack([
        y[a], y[a] + h * dy[a] / 5.0, y[a] + 2.0 * h * dy[a] / 5.0 + h**2 * ddy[a] / 20.0,
        y[b] - 2.0 * h * dy[b] / 5.0 + h**2 * ddy[b] / 20.0, y[b] - h * dy[b] / 5.0, y[b],
    ])  # fmt: skip
    return BPoly(c, t)


def _periodic(s: FloatArray, x: FloatArray) -> SmoothLaw:
    from scipy.interpolate import CubicSpline  # lazy: scipy.interpolate costs 0.4 s to import
    values = np.asarray(x, dtype=np.float64).copy()
    values[-1] = values[0]
    spline = CubicSpline(s, values, bc_type="periodic")
    slope = spline.derivative()

    def profile(p: FloatArray) -> FloatArray:
        return np.asarray(spline(np.mod(p, 1.0)), dtype=np.float64)

    dx = np.asarray(slope(s), dtype=np.float64)
    dx[-1] = dx[0]  # the seam's path acceleration, once
    return law_from_profile(s, values, dx, profile)


def smooth_periodic_law(s: FloatArray, x: FloatArray, *, window: float = SMOOTHING_WINDOW) -> SmoothLaw:
    """The periodic C2 law under a path velocity profile (module docstring).

    Parameters
    ----------
    s : ndarray
        Equal steps ``(M + 1,)`` over ``[0, 1]``.
    x : ndarray
        ``sd^2`` at each ``(M + 1,)`` (``x[-1]`` is ``x[0]`` again), positive: toppra's periodic law.
    window : float
        The opening's half-width as a fraction of ``s`` (0: ``x`` itself, interpolated).

    Returns
    -------
    SmoothLaw
        The law, nowhere above ``x`` at the gridpoints.
    """
    from scipy.ndimage import minimum_filter1d, uniform_filter1d  # lazy: imported where used
    r = _half_width(window, len(s) - 1)
    values = np.asarray(x[:-1], dtype=np.float64)
    if r > 0:
        values = minimum_filter1d(values, 2 * r + 1, mode="wrap")
        for _ in range(2):
            values = uniform_filter1d(values, r + 1, mode="wrap")
    return _periodic(s, np.append(values, values[0]))


def _half_width(window: float, steps: int) -> int:
    return 2 * int(np.ceil(0.5 * window * steps))  # even, so that the running means are centred


def lowered_profile(
    x: FloatArray, s: FloatArray, ratio: FloatArray, *, window: float = SMOOTHING_WINDOW
) -> FloatArray:
    """The profile ``x`` ``(M + 1,)`` at equal steps over ``[0, 1]`` divided, around every place where a law
    opened from it needs ``ratio > 1`` times less ``sd^2`` (``ratio`` ``(K,)`` at path parameters ``s``), by
    that ratio, spread over the opening's window (a running maximum, wrapping round the loop).

    Parameters
    ----------
    x : ndarray
        The target profile ``sd^2`` ``(M + 1,)``, ``x[-1]`` equal to ``x[0]``.
    s : ndarray
        Path parameters ``(K,)`` in ``[0, 1]`` where the law was checked.
    ratio : ndarray
        How many times too large ``sd^2`` is there ``(K,)`` (at most 1 where it is within the limits).
    window : float
        The opening's half-width, a fraction of ``s``.

    Returns
    -------
    ndarray
        The lowered target ``(M + 1,)``, nowhere above ``x``.
    """
    from scipy.ndimage import maximum_filter1d  # lazy: imported where used
    steps = len(x) - 1
    factor = np.ones(steps)
    np.maximum.at(factor, np.round(np.asarray(s) * steps).astype(np.intp) % steps, np.asarray(ratio))
    factor = maximum_filter1d(factor, 2 * _half_width(window, steps) + 1, mode="wrap")
    return np.asarray(x, dtype=np.float64) / np.append(factor, factor[0])


def ramp_law(cycle: SmoothLaw, *, laps: int, up: bool) -> SmoothLaw:
    """A ramp from rest into a cycle, or from it down to rest.

    ``sd^2 = beta x_cycle`` with ``beta = c^(4/3)``, ``c = 1 - (1 - s / laps)^3`` (up; ``1 - (s / laps)^3``
    down): at the seam ``beta = 1`` and its first two derivatives are 0, so the path velocity and acceleration
    meet the cycle's; at rest ``beta ~ s^(4/3)``, so the path acceleration starts (ends) at 0.

    Parameters
    ----------
    cycle : SmoothLaw
        The periodic cycle's law over ``[0, 1]``.
    laps : int
        The laps of the loop the ramp takes (``s`` over ``[0, laps]``).
    up : bool
        From rest at ``s = 0`` into the cycle at ``s = laps``; else from the cycle to rest at ``s = laps``.

    Returns
    -------
    SmoothLaw
        The ramp's law.
    """
    base, x0, dx0 = cycle.s[:-1], cycle.sd[:-1] ** 2, 2.0 * cycle.sdd[:-1]
    s = np.append(np.concatenate([base + j for j in range(laps)]), float(laps))
    xc = np.append(np.tile(x0, laps), x0[0])
    dxc = np.append(np.tile(dx0, laps), dx0[0])

    def beta(p: FloatArray) -> tuple[FloatArray, FloatArray]:
        g = np.clip(p / laps, 0.0, 1.0)
        c, dc = (1.0 - (1.0 - g) ** 3, 3.0 * (1.0 - g) ** 2 / laps) if up else (1.0 - g**3, -3.0 * g**2 / laps)
        return c ** (4.0 / 3.0), (4.0 / 3.0) * np.cbrt(c) * dc

    b, db = beta(s)
    b[-1 if up else 0], db[-1 if up else 0] = 1.0, 0.0
    b[0 if up else -1], db[0 if up else -1] = 0.0, 0.0

    def profile(p: FloatArray) -> FloatArray:
        return beta(p)[0] * cycle.x(p)

    return law_from_profile(s, b * xc, db * xc + b * dxc, profile, rest=(up, not up))
