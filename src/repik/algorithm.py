"""The iterative algorithm of section 4 (Steps 1-7): a region grown from the loop itself.

Step 1: ``A_1 = {q_init}``, ``L_0 = inf``. Steps 3-4: fit the family on ``A_c`` (eq. 37 with eq. 23).
Step 5: track the loop with the augmented Newton scheme (eq. 5), length by eq. (38). Step 6: stop when
``L_{c-1} - L_c <= delta`` (eq. 39). Step 7: ``A_{c+1}`` = the loop sampled at ``N`` equal steps of ``s``.

:func:`solve` runs it for one entry configuration, :func:`solve_many` for a batch (vectorised over the batch;
each entry has its own region, fit, stop rule and status, exactly as if run alone).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array, check_kinematics
from repik.augmentation import Augmentation, fit_augmentation
from repik.constraints.apply import apply_constraints, check_entries, resolve_constraints
from repik.errors import InvalidArgumentError
from repik.families import Family, get_family
from repik.limits import check_history, check_region, check_tracking
from repik.loops import Loop
from repik.options import AlgorithmOptions, TrackerOptions, split_options
from repik.robots.base import Kinematics
from repik.status import Status
from repik.task import complete_loop, prepare_loop, prepare_q_init
from repik.tracking.result import TrackResult
from repik.tracking.trackers import run_tracker, with_measured_error
from repik.units import Degrees

__all__ = ["BatchSolveResult", "IterationRecord", "SolveResult", "resample_loop", "solve", "solve_many"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class IterationRecord:
    """One pass of Steps 3-6: the criterion of the fit on ``A_c`` and the loop it produced.

    Attributes
    ----------
    iteration : int
        The pass, from 1.
    region_size : int
        Configurations in the fitting region ``A_c``.
    criterion : float
        The fit criterion (eq. 24) on the region.
    length : float
        Length of the loop tracked with that fit, radians (``length_deg`` in degrees).
    status : str
        Status of that loop.
    reason : str
        Where and why it failed, or ``""``.
    """

    iteration: int
    region_size: int
    criterion: float
    length: float
    status: str
    reason: str

    length_deg = Degrees("length")


@dataclass(frozen=True)
class SolveResult:
    """The shortest loop found by the algorithm of section 4 for one entry configuration.

    ``track`` is the loop (a :class:`TrackResult`), ``augmentation`` the fitted ``k_add`` that produced it,
    ``history`` one record per iteration. ``status`` is ``"ok"`` when a closed loop was found, otherwise
    the first iteration's failure; ``stop_reason`` says why the iterations ended. ``note``: what the robot's task
    says of the result (e.g. that its only self-motion is a spin of the last joint, so nothing drifts anyway).

    Attributes
    ----------
    q_init : ndarray
        The entry ``(n,)`` radians, after its projection onto ``x(0)``.
    track : TrackResult
        The loop of the last accepted pass.
    augmentation : Augmentation
        The fitted augmenting functions ``k_add`` that produced it.
    history : list of IterationRecord
        One record per pass: region size, fit criterion, loop length and status.
    iterations : int
        Number of passes run.
    stop_reason : str
        Why the passes ended (``delta``: the stop rule of eq. 39; ``max_iterations``; a failure).
    family : str
        Name of the family fitted.
    note : str
        What the robot's task says of the result, ``""``.
    """

    q_init: FloatArray
    track: TrackResult
    augmentation: Augmentation
    history: list[IterationRecord]
    iterations: int
    stop_reason: str
    family: str
    note: str = ""

    @property
    def status(self) -> str:
        return str(self.track.status)

    @property
    def reason(self) -> str:
        return str(self.track.reason)

    @property
    def ok(self) -> bool:
        return self.status == Status.OK

    @property
    def path(self) -> FloatArray:
        return self.track.path

    @property
    def length(self) -> float:
        return float(self.track.length)

    @property
    def length_deg(self) -> float:
        return float(np.rad2deg(self.track.length))

    @property
    def closure_deg(self) -> float:
        return float(self.track.closure_deg)

    @property
    def criterion(self) -> float:
        best = [h for h in self.history if h.status == Status.OK and h.length == self.length]
        return best[0].criterion if best else float("nan")


@dataclass(frozen=True)
class BatchSolveResult:
    """:func:`solve` over a batch of entries: arrays with the batch shape, and ``result[i]`` for one entry.

    Attributes
    ----------
    q_init : ndarray
        The entries ``(B, n)`` radians, projected onto ``x(0)``.
    track : TrackResult
        The loops of the batch (fields with the batch shape).
    augmentation : Augmentation
        The fitted functions, coefficients with the batch first.
    iterations : ndarray
        Passes run per entry ``(B,)``.
    stop_reason : ndarray
        Why each entry's passes ended ``(B,)``.
    history_length : ndarray
        Loop length per entry and pass ``(B, max_iterations)`` radians (NaN after the last pass).
    history_criterion : ndarray
        Fit criterion per entry and pass ``(B, max_iterations)``.
    history_status : ndarray
        Status per entry and pass.
    history_reason : ndarray
        Reason per entry and pass.
    region_sizes : list of int
        Size of the fitting region of each pass.
    family : str
        Name of the family fitted.
    note : str
        What the robot's task says of the results, ``""``.
    """

    q_init: FloatArray
    track: TrackResult
    augmentation: Augmentation
    iterations: NDArray[np.int64]
    stop_reason: NDArray[Any]
    history_length: FloatArray
    history_criterion: FloatArray
    history_status: NDArray[Any]
    history_reason: NDArray[Any]
    region_sizes: list[int]
    family: str
    note: str = ""

    @property
    def status(self) -> NDArray[Any]:
        return np.asarray(self.track.status)

    @property
    def ok(self) -> NDArray[np.bool_]:
        return self.status == Status.OK

    @property
    def length(self) -> FloatArray:
        return np.asarray(self.track.length)

    @property
    def length_deg(self) -> FloatArray:
        return np.rad2deg(self.length)

    @property
    def closure_deg(self) -> FloatArray:
        return np.asarray(self.track.closure_deg)

    def __len__(self) -> int:
        return int(self.q_init.shape[0])

    def __getitem__(self, index: int | tuple[int, ...]) -> SolveResult:
        index = index if isinstance(index, tuple) else (index,)
        c = int(np.asarray(self.iterations)[index])
        history = [
            IterationRecord(
                iteration=j + 1,
                region_size=self.region_sizes[j],
                criterion=float(self.history_criterion[index + (j,)]),
                length=float(self.history_length[index + (j,)]),
                status=str(self.history_status[index + (j,)]),
                reason=str(self.history_reason[index + (j,)]),
            )
            for j in range(c)
        ]
        return SolveResult(
            q_init=self.q_init[index],
            track=self.track[index],
            augmentation=self.augmentation[index],
            history=history,
            iterations=c,
            stop_reason=str(self.stop_reason[index]),
            family=self.family,
            note=self.note,
        )


def resample_loop(path: ArrayLike, count: int) -> FloatArray:
    """Step 7: ``count`` configurations ``q(s_j)``, ``s_j = j / count``, by linear interpolation between the
    samples of a Q-loop ``(..., S, n)`` -> ``(..., count, n)``."""
    path = np.asarray(path, dtype=np.float64)
    S = path.shape[-2]
    pos = np.arange(count) * (S - 1) / count
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, S - 1)
    w = (pos - lo)[:, None]
    return path[..., lo, :] * (1.0 - w) + path[..., hi, :] * w


_TRACK_FIELDS = (
    "status",
    "reason",
    "failed_sample",
    "length",
    "closure",
    "closure_max",
    "max_tracking_error",
    "min_manipulability",
    "min_singular_value",
    "newton_iterations",
)


class _Best:
    """The shortest closed loop of each entry so far (the first iteration's outcome, failure included, until a
    closed loop replaces it), with its fit and tracker fields."""

    def __init__(self, B: int, S: int, n: int, r: int, P: int) -> None:
        self.length = np.full(B, np.inf)
        self.path = np.full((0, S, n), np.nan)  # the first iteration's paths, every entry's, from its update
        self.coeffs = np.full((B, r, P), np.nan)
        self.track: dict[str, Any] = {}  # the TrackResult fields by name (arrays of their types)

    def update(self, c: int, ids: NDArray[np.intp], tr: TrackResult, aug: Augmentation, length: FloatArray) -> None:
        ok = np.asarray(tr.status) == Status.OK
        better = ok & (length < self.length[ids])
        bi = ids[better]
        self.length[bi] = length[better]
        if c == 0:  # every entry runs the first iteration; a failed one keeps its path (NaN after the failure)
            first = np.asarray(tr.path)
            self.path = first if first.flags.writeable and first.flags.owndata else first.copy()
            self.coeffs[ids[~ok]] = aug.coefficients[~ok]
        else:
            self.path[bi] = tr.path[better]
        self.coeffs[bi] = aug.coefficients[better]
        for name in _TRACK_FIELDS:
            vals = np.asarray(getattr(tr, name))
            if name not in self.track:
                self.track[name] = np.empty(len(self.length), dtype=vals.dtype if vals.dtype != object else object)
            if c == 0:
                self.track[name][ids] = vals
            else:
                self.track[name][bi] = vals[better]


def _solve_batch(
    robot: Kinematics,
    x: FloatArray,
    q0: FloatArray,
    fam: Family,
    topts: TrackerOptions,
    aopts: AlgorithmOptions,
    *,
    progress: Any = None,
) -> BatchSolveResult:
    B, n = q0.shape
    r, P, S, C = robot.n - robot.m, fam.n_features(n), x.shape[0], aopts.max_iterations
    active = np.ones(B, dtype=bool)
    L_prev = np.full(B, np.inf)
    best = _Best(B, S, n, r, P)
    iterations = np.zeros(B, dtype=np.int64)
    stop_reason = np.full(B, "max_iterations", dtype=object)
    h_len, h_crit = np.full((B, C), np.nan), np.full((B, C), np.nan)
    h_status, h_reason = np.full((B, C), "", dtype=object), np.full((B, C), "", dtype=object)
    region = q0[:, None, :]  # Step 1: A_1 = {q_init}
    region_sizes: list[int] = []
    prev_aug: Augmentation | None = None
    s = np.linspace(0.0, 1.0, S)
    for c in range(C):
        ids = np.flatnonzero(active)
        if ids.size == 0:
            break
        region_sizes.append(region.shape[-2])
        aug, crit = fit_augmentation(  # Steps 3-4
            robot,
            region[ids],
            fam,
            reference=None if prev_aug is None else prev_aug[ids],
            max_alignments=0 if aopts.alignment == "previous" else None,
        )
        tr = run_tracker(robot, x, q0[ids], aug, topts)  # Step 5
        iterations[ids] = c + 1
        ok = np.asarray(tr.status) == Status.OK
        length = np.where(ok, np.asarray(tr.length), np.nan)
        h_len[ids, c], h_crit[ids, c] = length, crit
        h_status[ids, c], h_reason[ids, c] = np.asarray(tr.status), np.asarray(tr.reason)
        best.update(c, ids, tr, aug, length)
        # Step 6: stop rule (39); a failed tracking also ends the iterations of that entry
        stop = ~ok | (L_prev[ids] - length <= aopts.delta)
        stop_reason[ids[~ok]] = "tracking failed" if c else "tracking failed at the first iteration"
        stop_reason[ids[ok & stop]] = "delta"
        active[ids[stop]] = False
        L_prev[ids] = np.where(ok, length, L_prev[ids])
        # Step 7: the next region from the current loop, for the entries that go on (the others' rows are not
        # read again)
        if c == 0:  # (the first region is a view of the entries: not written into)
            region = np.full((B, aopts.region_size, n), np.nan)
        region[ids[~stop]] = resample_loop(tr.path[~stop], aopts.region_size)
        full_coeffs = np.full((B, r, P), np.nan)
        full_coeffs[ids] = aug.coefficients
        prev_aug = Augmentation(fam, full_coeffs)
        if progress is not None:
            progress(c + 1, int(active.sum()))
    track = with_measured_error(robot, x, TrackResult(path=best.path, s=s, **best.track))
    return BatchSolveResult(
        q_init=q0,
        track=track,
        augmentation=Augmentation(fam, best.coeffs),
        iterations=iterations,
        stop_reason=stop_reason,
        history_length=h_len,
        history_criterion=h_crit,
        history_status=h_status,
        history_reason=h_reason,
        region_sizes=region_sizes,
        family=fam.name,
        note=str(getattr(robot, "redundancy_note", "") or ""),
    )


def solve(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    q_init: ArrayLike,
    *,
    family: str | Family = "linear",
    tracker: TrackerOptions | None = None,
    algorithm: AlgorithmOptions | None = None,
    constraints: Any = None,
    **overrides: Any,
) -> SolveResult:
    """Shortest repeatable loop from one entry configuration by the algorithm of section 4.

    The fitting region starts as ``{q_init}``; each pass fits the family on the region, tracks the loop with the
    fitted augmentation (eq. 5) and samples the new loop as the next region, until the length stops falling by
    more than ``delta`` (eq. 39). A ``q_init`` that misses ``x(0)`` by more than ``tol`` is first projected onto
    it by pseudo-inverse Newton (the projected value is ``result.q_init``).

    Parameters
    ----------
    robot : Kinematics
        The arm: :class:`~repik.robots.PlanarArm`, :class:`~repik.robots.UrdfArm` or any object of the
        :class:`~repik.robots.Kinematics` protocol, redundant (``n > m``).
    loop : Loop or array_like
        The closed task loop: a :mod:`repik.loops` object, or samples ``(points + 1, m)`` whose last row
        equals the first.
    q_init : array_like
        One entry configuration ``(n,)``, radians; a batch ``(B, n)`` goes to :func:`solve_many`.
    family : str or Family
        The augmenting functions: ``"linear"`` (eq. 27), ``"diagonal-quadratic"`` (eq. 31), ``"quadratic"``,
        ``"harmonic"``, or a :class:`~repik.families.Family`.
    tracker : TrackerOptions, optional
        Sampling and Newton settings (``points=360`` equal steps in ``s``, ``tol=1e-10``, ...).
    algorithm : AlgorithmOptions, optional
        Region ``region_size = 100``, stop threshold ``delta`` (1e-3 degrees, in radians), at most
        ``max_iterations = 30`` passes, ``alignment``.
    constraints : list, optional
        :mod:`repik.constraints` objects checked along the returned loop; the robot's own joint limits are
        always checked unless the list brings a :class:`~repik.constraints.JointLimits`.
    **overrides : Any
        Fields of :class:`~repik.TrackerOptions` and :class:`~repik.AlgorithmOptions` by keyword, e.g.
        ``solve(arm, loop, q, tol=1e-6, region_size=50)``.

    Returns
    -------
    SolveResult
        The loop (``path``, ``length``, ``closure``), the fitted augmentation, the history of the passes and a
        :class:`~repik.Status`: a loop that breaks a constraint has ``joint_limit``, ``self_collision`` or
        ``collision`` with ``reason`` saying where.

    Raises
    ------
    InvalidArgumentError
        For a bad argument, named: a ``q_init`` of the wrong shape or outside the joint limits (naming the
        joint), an unknown option, a robot that is not redundant.

    Examples
    --------
    >>> import numpy as np, repik
    >>> arm = repik.robots.PlanarArm([1, 1, 1])
    >>> result = repik.solve(arm, repik.loops.Circle((1.5, 0.5), 0.9), np.deg2rad([51, -34, -52]))
    >>> print(result.status, round(result.length_deg, 1), result.closure_deg < 1e-9)
    ok 238.6 True
    """
    check_kinematics(robot)
    q = as_float_array(q_init, "q_init")
    if q.ndim != 1:
        raise InvalidArgumentError(
            "q_init", f"expected one entry configuration (n,), got shape {q.shape}; use solve_many for a batch"
        )
    try:
        batch = solve_many(
            robot, loop, q[None, :], family=family, tracker=tracker, algorithm=algorithm, constraints=constraints,
            **overrides,
        )
    except InvalidArgumentError as exc:
        if exc.argument == "q_inits":
            raise InvalidArgumentError("q_init", exc.message) from None
        raise
    return batch[0]


def solve_many(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    q_inits: ArrayLike,
    *,
    family: str | Family = "linear",
    tracker: TrackerOptions | None = None,
    algorithm: AlgorithmOptions | None = None,
    progress: Any = None,
    constraints: Any = None,
    **overrides: Any,
) -> BatchSolveResult:
    """The algorithm of section 4 for ``B`` entry configurations at once, vectorised over ``B``.

    Every entry runs exactly as :func:`solve` would run it alone (its own region, fit, stop rule and status).

    Parameters
    ----------
    robot : Kinematics
        The arm, redundant (``n > m``).
    loop : Loop or array_like
        The closed task loop, as for :func:`solve`.
    q_inits : array_like
        Entry configurations ``(B, n)``, radians, ``B >= 1``.
    family : str or Family
        The augmenting functions, as for :func:`solve`.
    tracker : TrackerOptions, optional
        Sampling and Newton settings.
    algorithm : AlgorithmOptions, optional
        Region, stop rule and alignment settings.
    progress : callable, optional
        ``progress(iteration, active)``, called after each pass with the number of entries still running.
    constraints : list, optional
        :mod:`repik.constraints` objects checked along every loop, as for :func:`solve`.
    **overrides : Any
        Option fields by keyword, as for :func:`solve`.

    Returns
    -------
    BatchSolveResult
        Arrays with the batch first; ``result[i]`` is the :class:`SolveResult` of entry ``i``.

    Raises
    ------
    InvalidArgumentError
        For a bad argument, named (``q_inits`` not ``(B, n)`` or empty, an entry outside the joint limits, a
        size that would not fit in memory, an unknown option).

    Examples
    --------
    >>> import numpy as np, repik
    >>> arm = repik.robots.PlanarArm([1, 1, 1])
    >>> entries = np.deg2rad([[51, -34, -52], [-33.8, 86.7, -37.9]])
    >>> batch = repik.solve_many(arm, repik.loops.Circle((1.5, 0.5), 0.9), entries)
    >>> [round(batch[i].length_deg) for i in range(2)]
    [239, 339]
    """
    check_kinematics(robot)
    fam = get_family(family)
    topts, aopts = split_options(overrides, tracker=tracker, algorithm=algorithm, where="solve")
    cons = resolve_constraints(robot, constraints)
    if robot.n - robot.m < 1:
        raise InvalidArgumentError("robot", f"is not redundant (n = {robot.n}, m = {robot.m})")
    q_arr = as_float_array(q_inits, "q_inits")
    if q_arr.ndim != 2:
        raise InvalidArgumentError("q_inits", f"expected shape (B, n), got {q_arr.shape}")
    if q_arr.shape[0] == 0:
        raise InvalidArgumentError("q_inits", "is empty (shape (0, n)): give at least one entry configuration")
    x = prepare_loop(robot, complete_loop(robot, loop, q_arr), topts.points)
    B, S, n = q_arr.shape[0], x.shape[0], robot.n
    check_tracking("q_inits", f"a batch of {B} entries", batch=B, samples=S, n=n, d=x.shape[-1])
    check_history("max_iterations", aopts.max_iterations, batch=B, iterations=aopts.max_iterations)
    check_region(
        "region_size", aopts.region_size, batch=B, region=aopts.region_size, n=n, r=n - robot.m,
        features=fam.n_features(n),
    )  # fmt: skip
    try:
        q0 = prepare_q_init(robot, x[0], q_arr, tol=topts.tol)
    except InvalidArgumentError as exc:
        raise InvalidArgumentError("q_inits", exc.message) from None
    check_entries(cons, q0)
    result = _solve_batch(robot, x, q0, fam, topts, aopts, progress=progress)
    return dataclasses.replace(result, track=apply_constraints(result.track, cons)) if cons else result
