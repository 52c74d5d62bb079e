"""Options of the trackers and of the region algorithm: one frozen dataclass each, passed down every layer.

The public functions take either an options object (``tracker=TrackerOptions(tol=1e-8)``) or the same fields
as keyword arguments (``solve(arm, loop, q, tol=1e-8, region_size=50)``); both build the same objects with
:func:`split_options`, which validates every value (errors name the field) and rejects unknown names.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from repik._validation import positive_float, positive_int
from repik.errors import InvalidArgumentError

__all__ = ["DEFAULT_DELTA_DEG", "ENGINES", "AlgorithmOptions", "TrackerOptions", "split_options"]

#: default stop threshold of eq. (39), degrees
DEFAULT_DELTA_DEG = 1e-3
#: tracker engines: compiled where it applies, compiled only, numpy only
ENGINES = ("auto", "numba", "numpy")
ALIGNMENTS = ("previous", "settle")


@dataclass(frozen=True, kw_only=True)
class TrackerOptions:
    """How a Newton tracker follows the sampled loop (section 2.1).

    ``points`` equal steps in ``s`` (``points + 1`` samples, the last equal to the first); at each sample Newton
    iterates with step size ``xi`` until the task residual is below ``tol`` (at most ``max_newton``
    iterations). A step between samples longer than ``jump_bound`` (radians, 2-norm) or a smallest singular
    value below ``singular_tol`` ends that entry's run with a status. ``hold_augmented``: the augmented tracker
    solves the full augmented system, holding ``k_add(q) = k_add(q_init)`` (eq. 5 exactly for the linear
    family; closes the loop for non-linear ones); ``False`` is eq. (5) as printed.

    Parameters
    ----------
    points : int
        Equal steps in ``s`` (at least 3).
    xi : float
        Newton step size (eq. 4, 5).
    tol : float
        Task residual at which Newton stops at each sample.
    max_newton : int
        Newton iterations per sample at most.
    jump_bound : float
        Longest step between samples, radians (2-norm), before the run ends with ``joint_jump``.
    singular_tol : float
        Smallest singular value allowed before the run ends with a singular status.
    hold_augmented : bool
        Solve the full augmented system, holding ``k_add(q) = k_add(q_init)``.
    engine : str
        ``"auto"`` (compiled kernels where they apply), ``"numba"`` or ``"numpy"``; they agree to rounding.

    Raises
    ------
    InvalidArgumentError
        Naming the field for a value out of range.

    Examples
    --------
    >>> import repik
    >>> repik.TrackerOptions(points=720, tol=1e-12).points
    720
    """

    points: int = 360
    xi: float = 1.0
    tol: float = 1e-10
    max_newton: int = 100
    jump_bound: float = 0.5
    singular_tol: float = 1e-6
    hold_augmented: bool = True
    engine: str = "auto"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "points", positive_int(self.points, "points", minimum=3))
        set_(self, "xi", positive_float(self.xi, "xi"))
        set_(self, "tol", positive_float(self.tol, "tol"))
        set_(self, "max_newton", positive_int(self.max_newton, "max_newton"))
        set_(self, "jump_bound", positive_float(self.jump_bound, "jump_bound"))
        set_(self, "singular_tol", positive_float(self.singular_tol, "singular_tol", allow_zero=True))
        set_(self, "hold_augmented", bool(self.hold_augmented))
        if self.engine not in ENGINES:
            raise InvalidArgumentError("engine", f"expected one of {', '.join(ENGINES)}, got {self.engine!r}")


@dataclass(frozen=True, kw_only=True)
class AlgorithmOptions:
    """The region algorithm of section 4: region ``N = region_size`` configurations resampled from the loop
    (Step 7), stop when the loop shortens by at most ``delta`` radians (eq. 39) or after ``max_iterations``.

    ``alignment`` orients the null-space rows of the region before the fit: ``"previous"`` (default) aligns
    each configuration's basis once to the previous iteration's fit; ``"settle"`` then alternates alignment and
    fit until the criterion settles (a lower criterion, not always a shorter loop: on the paper's 5-link arm,
    longest entry of its Table 1, 316.0 against 311.7 degrees).

    Parameters
    ----------
    region_size : int
        ``N``: configurations sampled from each loop as the next fitting region (Step 7).
    delta : float
        Stop threshold of eq. (39), radians (default 1e-3 degrees).
    max_iterations : int
        Passes at most.
    alignment : str
        ``"previous"`` or ``"settle"``, as above.

    Raises
    ------
    InvalidArgumentError
        Naming the field for a value out of range.
    """

    region_size: int = 100
    delta: float = float(np.deg2rad(DEFAULT_DELTA_DEG))
    max_iterations: int = 30
    alignment: str = "previous"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "region_size", positive_int(self.region_size, "region_size", minimum=1))
        set_(self, "delta", positive_float(self.delta, "delta", allow_zero=True))
        set_(self, "max_iterations", positive_int(self.max_iterations, "max_iterations"))
        if self.alignment not in ALIGNMENTS:
            raise InvalidArgumentError("alignment", f"expected 'previous' or 'settle', got {self.alignment!r}")


_TRACKER_FIELDS = frozenset(f.name for f in dataclasses.fields(TrackerOptions))
_ALGORITHM_FIELDS = frozenset(f.name for f in dataclasses.fields(AlgorithmOptions))


def split_options(
    overrides: dict[str, Any],
    *,
    tracker: TrackerOptions | None = None,
    algorithm: AlgorithmOptions | None = None,
    accept_algorithm: bool = True,
    where: str = "this function",
) -> tuple[TrackerOptions, AlgorithmOptions]:
    """Options objects from a base (or the defaults) and keyword overrides, each field validated.

    An unknown keyword (or an algorithm field where ``accept_algorithm`` is false) is an error naming it.
    """
    if tracker is not None and not isinstance(tracker, TrackerOptions):
        raise InvalidArgumentError("tracker", f"expected TrackerOptions, got {type(tracker).__name__}")
    if algorithm is not None and not isinstance(algorithm, AlgorithmOptions):
        raise InvalidArgumentError("algorithm", f"expected AlgorithmOptions, got {type(algorithm).__name__}")
    allowed = _TRACKER_FIELDS | (_ALGORITHM_FIELDS if accept_algorithm else frozenset())
    unknown = sorted(set(overrides) - allowed)
    if unknown:
        raise InvalidArgumentError(
            unknown[0], f"is not an option of {where}; options are {', '.join(sorted(allowed))}"
        )
    t = {k: v for k, v in overrides.items() if k in _TRACKER_FIELDS}
    a = {k: v for k, v in overrides.items() if k in _ALGORITHM_FIELDS}
    tracker = dataclasses.replace(tracker, **t) if tracker is not None else TrackerOptions(**t)
    algorithm = dataclasses.replace(algorithm, **a) if algorithm is not None else AlgorithmOptions(**a)
    return tracker, algorithm
