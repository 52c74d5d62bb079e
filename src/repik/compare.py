"""Every method side by side on one X-loop from one entry: the pseudo-inverse (eq. 4), drift compensation, the
augmented algorithm with each family (section 4), and the optimal closed loops through the entry and free.

:func:`compare` returns a :class:`Comparison`; the CLI renders it and ``--json`` serialises ``as_dict()``.
Times are wall-clock seconds of each method after the compiled kernels are loaded.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import check_kinematics, positive_int
from repik.algorithm import solve, solve_many
from repik.constraints import Violation, check_all
from repik.constraints.apply import resolve_constraints
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.limits import check_optimal, check_samples
from repik.loops import Loop
from repik.optimal import DEFAULT_SEARCH_ENTRIES, OptimalResult, optimal_loop, start_entries
from repik.robots.base import Kinematics
from repik.task import complete_loop, prepare_loop, prepare_q_init
from repik.tracking.drift import DEFAULT_GAIN, track_drift_compensated
from repik.tracking.result import TrackResult
from repik.tracking.trackers import track_augmented, track_pinv

__all__ = ["Comparison", "MethodRow", "compare", "default_entry"]

FloatArray = NDArray[np.float64]



@dataclass(frozen=True)
class MethodRow:
    """One method's loop: lengths and closures in radians, ``acceptable`` by the constraints of the comparison
    (the joint limits, and the collision constraints given) along the loop (``None`` when there is no loop),
    ``min_clearance_m`` the smallest distance they measured, ``clearances`` the self and obstacle ones apart with
    their bodies (:meth:`repik.constraints.Violation.clearances`)."""

    method: str
    label: str
    path: FloatArray
    status: str
    reason: str
    length: float
    closure_max: float
    max_tracking_error: float
    seconds: float
    acceptable: bool | None
    acceptability: str
    extra: dict[str, Any] = field(default_factory=dict)
    min_clearance_m: float = float("nan")
    clearances: dict[str, Any] = field(default_factory=dict)

    def as_dict(self, shown: Callable[[FloatArray], Any] = np.rad2deg) -> dict[str, Any]:
        """JSON-able row: norms in degrees, ``q_init_deg``/``q_end_deg`` the path's ends through ``shown``
        (degrees by default; the command line keeps a prismatic joint in metres)."""
        finite = bool(np.all(np.isfinite(self.path)))
        steps = np.abs(np.diff(self.path, axis=0)) if finite else np.full((1,), np.nan)
        return {
            "method": self.method,
            "label": self.label,
            "status": str(self.status),
            "reason": self.reason,
            "length_deg": float(np.rad2deg(self.length)),
            "closure_deg": float(np.rad2deg(self.closure_max)),
            "max_joint_step_deg": float(np.rad2deg(np.max(steps))),
            "max_tracking_error": float(self.max_tracking_error),
            "time_s": self.seconds,
            "q_init_deg": shown(self.path[0]),
            "q_end_deg": shown(self.path[-1]),
            **self.extra,
            "acceptable": self.acceptable,
            "acceptability": self.acceptability,
            **{k: (list(v) if k.endswith("bodies") and v is not None else v) for k, v in self.clearances.items()},
        }


@dataclass(frozen=True)
class Comparison:
    """Every method side by side on one loop and entry (:func:`compare`).

    Attributes
    ----------
    q_init : ndarray
        The entry ``(n,)`` radians.
    q_init_source : str
        Where the entry came from (given, or the start search).
    rows : list of MethodRow
        One row per method: label, path, length, closure, time, status.
    gains : list of float
        Gains of the drift-compensated rows.
    families : list of str
        Families of the augmented rows.
    search_entries : int
        Random entries of the start search.
    seed : int
        Their seed.
    points : int
        Equal steps in ``s``.
    cycles : int
        Passes of each tracker for the drift.
    """

    q_init: FloatArray
    q_init_source: str
    rows: list[MethodRow]
    gains: list[float]
    families: list[str]
    search_entries: int
    seed: int
    points: int
    cycles: int = 1

    @property
    def ok(self) -> bool:
        return all(r.status == "ok" for r in self.rows)

    @property
    def paths(self) -> dict[str, FloatArray]:
        return {r.label: r.path for r in self.rows}

    def as_dict(self, shown: Callable[[FloatArray], Any] = np.rad2deg) -> dict[str, Any]:
        """JSON-able comparison; joint values through ``shown`` (see :meth:`MethodRow.as_dict`)."""
        return {
            "inputs": {
                "points": self.points,
                "q_init_deg": shown(self.q_init),
                "q_init_source": self.q_init_source,
                "gains": self.gains,
                "families": self.families,
                "search_entries": self.search_entries,
                "seed": self.seed,
                "cycles": self.cycles,
            },
            "methods": [r.as_dict(shown) for r in self.rows],
        }


def _acceptability(cons: Sequence[Any], path: FloatArray) -> tuple[bool | None, str, float, dict[str, Any]]:
    if not np.all(np.isfinite(path)):
        return None, "no loop", float("nan"), Violation.empty(()).clearances()
    v = check_all(cons, path)
    why = v.reason or ("" if v.checked else v.note)
    return bool(v.status == "ok"), str(why), float(v.min_clearance), v.clearances()


def _track_row(
    cons: Sequence[Any], method: str, label: str, tr: TrackResult, seconds: float, **extra: Any
) -> MethodRow:
    acceptable, why, clearance, apart = _acceptability(cons, tr.path)
    return MethodRow(
        method, label, tr.path, str(tr.status), str(tr.reason), float(tr.length), float(tr.closure_max),
        float(tr.max_tracking_error), seconds, acceptable, why, extra, clearance, apart,
    )  # fmt: skip


def _optimal_row(cons: Sequence[Any], label: str, res: OptimalResult) -> MethodRow:
    acceptable, why, clearance, apart = _acceptability(cons, res.path)
    extra = {
        "fix_entry": res.fix_entry,
        "optimality": res.optimality,
        "min_hessian_eigenvalue": res.min_hessian_eigenvalue,
    }
    return MethodRow(
        "optimal", label, res.path, str(res.status), res.reason, res.length, res.closure_max, res.max_tracking_error,
        res.time, acceptable, why, extra, clearance, apart,
    )  # fmt: skip


def _drift(q0: FloatArray, first: TrackResult, cycles: int, run: Any) -> dict[str, Any]:
    """``cycles`` passes from ``q0`` (the first already run): the distance of the last end from ``q0`` in degrees
    (NaN, with the reason, where a pass fails or its entry leaves the joint limits)."""
    out: dict[str, Any] = {"cycles": cycles}
    tr = first
    for c in range(1, cycles + 1):
        if c > 1:
            try:
                tr = run(np.asarray(tr.path)[-1])
            except InvalidArgumentError as exc:
                return {**out, "drift_deg": float("nan"), "drift_reason": f"pass {c}: {exc.message}"}
        if str(tr.status) != "ok":
            return {**out, "drift_deg": float("nan"), "drift_reason": f"pass {c}: {tr.status} {tr.reason}".strip()}
    end = np.asarray(tr.path)[-1]
    return {**out, "drift_deg": float(np.rad2deg(np.linalg.norm(end - q0)))}


def default_entry(robot: Kinematics, x: FloatArray, count: int, seed: int) -> tuple[FloatArray, str]:
    """The entry of the shortest repeatable (linear) loop among ``count`` random entries (the first entry when
    none closes), and a sentence saying so."""
    entries = start_entries(robot, x[0], count=count, seed=seed)  # within the robot's joint limits
    if len(entries) == 0:
        raise InvalidArgumentError(
            "q_init", "no random configuration reaches x(0) inside the joint limits; give an entry configuration"
        )
    res = solve_many(robot, x, entries)
    lengths = np.where(res.ok, res.length, np.inf)
    if not np.any(np.isfinite(lengths)):  # the rows will say how each method fares from it
        return res.q_init[0], f"first of {len(entries)} random entries (seed {seed}; none gave a repeatable loop)"
    i = int(np.argmin(lengths))
    return res.q_init[i], f"shortest linear loop of {len(entries)} random entries (seed {seed})"


def _check(points: int, gains: Sequence[float], families: Sequence[str], search_entries: int, q_init: Any) -> None:
    if any(not np.isfinite(g) or g < 0 or g > points for g in gains) or not gains:
        raise InvalidArgumentError("gain", f"every gain must lie in [0, points] = [0, {points}], got {list(gains)}")
    unknown = [f for f in families if f not in FAMILIES]
    if unknown or not families:
        raise InvalidArgumentError(
            "families", f"unknown {unknown or list(families)}; choose from {', '.join(FAMILIES)}"
        )
    if isinstance(search_entries, bool) or not isinstance(search_entries, int) or search_entries < 0:
        raise InvalidArgumentError("search_entries", f"must be a non-negative integer, got {search_entries!r}")
    if q_init is None and search_entries == 0:
        raise InvalidArgumentError("q_init", "is required when search_entries is 0")


def _arguments(
    robot: Kinematics, points: Any, cycles: Any, seed: Any, gains: Any, families: Any, search_entries: Any, q_init: Any
) -> tuple[int, int, int, list[float], list[str]]:
    """:func:`compare`'s arguments checked (before any work), errors naming them."""
    check_kinematics(robot)
    points = positive_int(points, "points", minimum=4)
    cycles = positive_int(cycles, "cycles")
    check_samples("cycles", cycles * (points + 1), count=cycles, n=robot.n, m=robot.m)
    seed = positive_int(seed, "seed", minimum=0)
    try:
        gains, families = [float(g) for g in gains], list(families)
    except (TypeError, ValueError):
        raise InvalidArgumentError("gain", f"expected a list of numbers, got {gains!r}") from None
    _check(points, gains, families, search_entries, q_init)
    check_optimal("points", points, samples=points + 1, n=robot.n, r=max(robot.n - robot.m, 1))
    if search_entries:
        check_samples("search_entries", search_entries, count=search_entries, n=robot.n, m=robot.m)
    return points, cycles, seed, gains, families


def compare(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    q_init: ArrayLike | None = None,
    *,
    points: int = 360,
    gains: Sequence[float] = (DEFAULT_GAIN,),
    families: Sequence[str] = tuple(FAMILIES),
    search_entries: int = DEFAULT_SEARCH_ENTRIES,
    seed: int = 0,
    constraints: Any = None,
    cycles: int = 1,
) -> Comparison:
    """Every method on one loop from one entry: pseudo-inverse, drift compensation, each family, the optima.

    The free-entry optimum starts from every closed loop found, the loop through the entry included, so it is
    never longer than the optimum through the entry.

    Parameters
    ----------
    robot : Kinematics
        The arm the methods run on.
    loop : Loop or array_like
        The loop they all trace (or its samples).
    q_init : array_like, optional
        The entry ``(n,)`` radians; default: the entry of the shortest linear loop among ``search_entries``
        random entries.
    points : int
        Equal steps in ``s``; ``cycles`` passes (see below) multiply the memory.
    gains : sequence of float
        Gains of the drift-compensated pseudo-inverse, one row each.
    families : sequence of str
        Families of the augmented rows.
    search_entries : int
        Random entries for the default entry and the free-entry optimum.
    seed : int
        Seed of those entries.
    constraints : list, optional
        :mod:`repik.constraints` objects (the robot's joint limits always) given to every method; they decide
        each row's ``acceptable``.
    cycles : int
        Each tracker (pseudo-inverse, drift compensation, the augmented loop with its fitted functions) also runs
        that many passes of the loop, each from where the last ended; its row's ``extra`` gives ``drift_deg``,
        the distance from the entry after them (degrees).

    Returns
    -------
    Comparison
        One row per method (length, closure, time, status), the entry and where it came from.

    Raises
    ------
    InvalidArgumentError
        For a bad argument, named; an entry outside the joint limits names ``q_init``.
    """
    points, cycles, seed, gains, families = _arguments(robot, points, cycles, seed, gains, families, search_entries,
                                                       q_init)  # fmt: skip
    cons = resolve_constraints(robot, constraints)
    x = prepare_loop(robot, complete_loop(robot, loop, q_init), points)
    if q_init is None:
        q0, source = default_entry(robot, x, search_entries, seed)
    else:
        q0, source = prepare_q_init(robot, x[0], q_init), "given (projected onto x(0))"
    # warm-up: the compiled kernels load (or compile once) outside the timed rows
    track_pinv(robot, x[:4], q0, constraints=cons)
    rows: list[MethodRow] = []
    t = time.perf_counter()
    pinv = track_pinv(robot, x, q0, constraints=cons)
    more = _drift(q0, pinv, cycles, lambda q: track_pinv(robot, x, q, constraints=cons))
    rows.append(_track_row(cons, "pinv", "pinv (eq. 4)", pinv, time.perf_counter() - t, **more))
    for k in gains:
        t = time.perf_counter()
        dc = track_drift_compensated(robot, x, q0, gain=k, constraints=cons)
        more = _drift(q0, dc, cycles, lambda q, k=k: track_drift_compensated(robot, x, q, gain=k, constraints=cons))
        rows.append(_track_row(cons, "drift_compensation", f"drift compensation k={k:g}", dc,
                               time.perf_counter() - t, gain=k, **more))  # fmt: skip
    closed: list[FloatArray] = []
    for name in families:
        t = time.perf_counter()
        res = solve(robot, x, q0, family=name, constraints=cons)
        aug = res.augmentation
        more = _drift(q0, res.track, cycles, lambda q, a=aug: track_augmented(robot, x, q, a, constraints=cons))
        rows.append(_track_row(cons, "augmented", f"augmented {name}", res.track, time.perf_counter() - t,
                               family=name, **more))  # fmt: skip
        if res.ok:
            closed.append(res.path)
    starts = [q0, *closed]
    fixed = optimal_loop(robot, x, starts=starts, fix_entry=True, search_entries=0, constraints=cons)
    rows.append(_optimal_row(cons, "optimal, entry fixed", fixed))
    free_starts = starts + ([fixed.path] if fixed.start is not None else [])
    free = optimal_loop(robot, x, starts=free_starts, search_entries=search_entries, seed=seed, constraints=cons)
    rows.append(_optimal_row(cons, "optimal, free entry", free))
    return Comparison(q0, source, rows, gains, families, search_entries, seed, points, cycles)


def against_optimum(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    best: Any,
    *,
    points: int = 360,
    search_entries: int = DEFAULT_SEARCH_ENTRIES,
    seed: int = 0,
    constraints: Any = None,
) -> dict[str, Any]:
    """The yardstick beside a search's best loop ``best`` (a :class:`~repik.SolveResult`): the shortest closed
    loop inside the joint limits through the same entry (``fix_entry``, from the best loop and the entry) and
    with a free entry (from the best loop, the loop through its entry and ``search_entries`` random entries),
    and how much longer the search's loop is than each, in percent of the optimum."""
    x = prepare_loop(robot, loop, points)
    cons = resolve_constraints(robot, constraints)
    q0 = np.asarray(best.q_init, dtype=np.float64)
    fixed = optimal_loop(robot, x, starts=[q0, best.path], fix_entry=True, search_entries=0, constraints=cons)
    free_starts = [best.path] + ([fixed.path] if fixed.start is not None else [])
    free = optimal_loop(robot, x, starts=free_starts, search_entries=search_entries, seed=seed, constraints=cons)
    out: dict[str, Any] = {"search_length_deg": float(best.length_deg)}
    for key, res in (("entry_fixed", fixed), ("free_entry", free)):
        found = res.ok and bool(res.within_joint_limits is not False)
        length = float(res.length_deg) if found else float("nan")
        out[key] = {
            "length_deg": length,
            "status": str(res.status),
            "reason": res.reason,
            "search_above_percent": 100.0 * (best.length_deg - length) / length if found else float("nan"),
            "seconds": res.time,
        }
    return out
