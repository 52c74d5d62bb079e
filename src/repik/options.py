"""Options of the trackers, of the region algorithm and of the entry search: one frozen dataclass each, passed
down every layer.

The public functions take either an options object (``tracker=TrackerOptions(tol=1e-8)``,
``search(..., options=SearchOptions(samples=50))``) or the same fields as keyword arguments
(``solve(arm, loop, q, tol=1e-8, region_size=50)``, ``search(arm, loop, samples=50, tol=1e-8)``); both build
the same objects with :func:`split_options` (and :func:`split_search_options`), which validate every value
(errors name the field) and reject unknown names.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from repik._validation import positive_float, positive_int
from repik.errors import InvalidArgumentError

__all__ = [
    "DEFAULT_DELTA_DEG",
    "ENGINES",
    "AlgorithmOptions",
    "SearchOptions",
    "TrackerOptions",
    "split_options",
    "split_search_options",
]

#: default stop threshold of eq. (39), degrees
DEFAULT_DELTA_DEG = 1e-3
#: tracker engines: compiled where it applies, compiled only, numpy only
ENGINES = ("auto", "numba", "numpy")
ALIGNMENTS = ("previous", "settle")
#: how the entry search draws its candidates, and what it minimises
SEARCH_METHODS = ("random", "projection", "grid")
OBJECTIVES = ("length", "cycle-time")
#: the rate limits of the cycle-time objective (``SearchOptions.timing``)
TIMING_KEYS = ("vmax", "amax", "max_tool_speed", "gridpoints")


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


@dataclass(frozen=True, kw_only=True)
class SearchOptions:
    """How the entry search (:func:`repik.search`) draws, evaluates and refines its candidates.

    Candidates: ``method="random"`` (``samples`` draws with ``seed``, projected onto ``x(0)`` by Newton) or
    ``"grid"`` (planar arms, a grid of step ``grid_step_deg``). Each runs the full algorithm with ``family``
    (``"all"``: each of the four families, keeping the shortest acceptable loop), in batches of at most
    ``chunk``; with ``self_collision`` the robot's self-collision is checked along each loop. The ``refine``
    best distinct entries are then refined by a compass search over the self-motion manifold (at most
    ``refine_rounds`` rounds, step ``refine_step_deg`` halved down to ``refine_min_step_deg``).
    ``objective``: ``"length"`` (eq. 38) or ``"cycle-time"`` (the time-optimal periodic cycle under the rate
    limits of ``timing``: ``vmax``, ``amax``, ``max_tool_speed``, ``gridpoints``). ``polish``: the best loop's
    coefficients then chosen for length (``polish_family``: another family started from the linear loop).

    Attributes
    ----------
    family : str
        The augmenting family of every candidate's run: ``"linear"``, ``"diagonal-quadratic"``,
        ``"quadratic"``, ``"harmonic"``, or ``"all"`` (each of the four, the shortest acceptable loop kept per
        entry: four times the work).
    method : str
        How the candidates are drawn when no ``entries`` are given: ``"random"`` (``samples`` draws inside the
        joint limits, projected onto ``x(0)`` by a bounded Newton step), ``"projection"`` (``samples`` draws
        projected by plain Newton, the limits checked afterwards) or ``"grid"`` (planar arms only, a grid of
        the first joints with step ``grid_step_deg``).
    samples : int
        Draws of ``"random"`` and ``"projection"`` (at least 1); duplicates and draws that do not reach
        ``x(0)`` are dropped and counted.
    seed : int
        Seed of the draws (at least 0): the same seed gives the same candidates.
    grid_step_deg : float
        Step of the ``"grid"`` method, degrees (positive).
    refine : int
        How many of the best distinct entries the compass search refines (0: none).
    refine_rounds : int
        Rounds of the compass search at most, per refined entry (0: none).
    refine_step_deg : float
        First step of the compass search along the self-motion manifold, degrees (positive).
    refine_min_step_deg : float
        The step is halved after a round without improvement; the search stops below this step, degrees.
    self_collision : bool
        Add the robot's own :class:`~repik.constraints.SelfCollision` to the constraints when the list has
        none (a planar chain's segment test; a URDF arm's collision geometry, or a note in
        ``SearchResult.unchecked`` when it has none).
    chunk : int
        Candidates evaluated together at most (one batch of the algorithm); smaller where memory would not
        hold the batch.
    objective : str
        What the search minimises: ``"length"``, the loop length of eq. (38), or ``"cycle-time"``, the
        time-optimal periodic cycle of each passed loop under the rate limits of ``timing`` (about 0.1-0.3 s
        per passed entry on top of the algorithm).
    timing : Mapping[str, Any] or None
        The rate limits of ``"cycle-time"``, by name: ``vmax`` (rad/s), ``amax`` (rad/s²),
        ``max_tool_speed`` (task units/s), ``gridpoints`` (toppra's grid); a limit left out (or ``None``): the
        robot's own.
        Other keys are refused.
    polish : bool
        Then choose the best loop's coefficients for length (BFGS from the fit of eq. 24, entry and family
        kept); objective ``"length"`` only.
    polish_family : str or None
        With ``polish``: polish in this family instead, started from the linear loop (the search's family
        must be ``"linear"`` or this one); ``None``: the search's own family.

    Raises
    ------
    InvalidArgumentError
        Naming the field for a value out of range, an unknown method or objective, an unknown ``timing`` key,
        or ``polish`` with the objective ``"cycle-time"``.

    Examples
    --------
    >>> import repik
    >>> options = repik.SearchOptions(samples=50, refine=0)
    >>> options.samples, options.method, options.objective
    (50, 'random', 'length')
    """

    family: str = "linear"
    method: str = "random"
    samples: int = 300
    seed: int = 0
    grid_step_deg: float = 30.0
    refine: int = 6
    refine_rounds: int = 40
    refine_step_deg: float = 8.0
    refine_min_step_deg: float = 0.05
    self_collision: bool = True
    chunk: int = 2000
    objective: str = "length"
    timing: Mapping[str, Any] | None = None
    polish: bool = False
    polish_family: str | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "samples", positive_int(self.samples, "samples"))
        set_(self, "seed", positive_int(self.seed, "seed", minimum=0))
        set_(self, "grid_step_deg", positive_float(self.grid_step_deg, "grid_step_deg"))
        set_(self, "refine", positive_int(self.refine, "refine", minimum=0))
        set_(self, "refine_rounds", positive_int(self.refine_rounds, "refine_rounds", minimum=0))
        set_(self, "refine_step_deg", positive_float(self.refine_step_deg, "refine_step_deg"))
        set_(self, "refine_min_step_deg", positive_float(self.refine_min_step_deg, "refine_min_step_deg"))
        set_(self, "chunk", positive_int(self.chunk, "chunk"))
        set_(self, "self_collision", bool(self.self_collision))
        set_(self, "polish", bool(self.polish))
        if self.method not in SEARCH_METHODS:
            raise InvalidArgumentError("method", f"expected 'random', 'projection' or 'grid', got {self.method!r}")
        if self.objective not in OBJECTIVES:
            raise InvalidArgumentError("objective", f"expected 'length' or 'cycle-time', got {self.objective!r}")
        if self.polish and self.objective != "length":
            raise InvalidArgumentError(
                "polish", f"polishes the loop length; it needs objective 'length', not {self.objective!r}"
            )
        if self.timing is not None:
            if not isinstance(self.timing, Mapping):
                raise InvalidArgumentError("timing", f"expected a mapping, got {type(self.timing).__name__}")
            unknown = sorted(set(self.timing) - set(TIMING_KEYS))
            if unknown:
                raise InvalidArgumentError("timing", f"unknown option {unknown[0]!r}: use {', '.join(TIMING_KEYS)}")
            set_(self, "timing", dict(self.timing))


_TRACKER_FIELDS = frozenset(f.name for f in dataclasses.fields(TrackerOptions))
_ALGORITHM_FIELDS = frozenset(f.name for f in dataclasses.fields(AlgorithmOptions))
_SEARCH_FIELDS = frozenset(f.name for f in dataclasses.fields(SearchOptions))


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


def split_search_options(
    overrides: dict[str, Any],
    *,
    options: SearchOptions | None = None,
    tracker: TrackerOptions | None = None,
    algorithm: AlgorithmOptions | None = None,
    where: str = "search",
) -> tuple[SearchOptions, TrackerOptions, AlgorithmOptions]:
    """:func:`split_options` with the fields of :class:`SearchOptions` too: the three options objects from their
    bases (or the defaults) and keyword overrides, each field validated, an unknown keyword an error naming it."""
    if options is not None and not isinstance(options, SearchOptions):
        raise InvalidArgumentError("options", f"expected SearchOptions, got {type(options).__name__}")
    allowed = _SEARCH_FIELDS | _TRACKER_FIELDS | _ALGORITHM_FIELDS
    unknown = sorted(set(overrides) - allowed)
    if unknown:
        raise InvalidArgumentError(
            unknown[0], f"is not an option of {where}; options are {', '.join(sorted(allowed))}"
        )
    s = {k: v for k, v in overrides.items() if k in _SEARCH_FIELDS}
    rest = {k: v for k, v in overrides.items() if k not in _SEARCH_FIELDS}
    topts, aopts = split_options(rest, tracker=tracker, algorithm=algorithm, where=where)
    sopts = dataclasses.replace(options, **s) if options is not None else SearchOptions(**s)
    return sopts, topts, aopts
