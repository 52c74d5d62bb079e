"""``repik search``: the free entry configuration (outer loop of section 4)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from repik.cli._common import (
    clearance_payload,
    clearance_rows,
    console,
    err_console,
    joint_units,
    kv_table,
    print_json,
    progress_bar,
    q_row,
    q_to_cli,
)
from repik.cli._motion import Rates as Limits
from repik.cli._robot import complete_cli_loop
from repik.cli.checks import Checks
from repik.cli.options import Algorithm, Output, Problem, Tracking, Views, command, named_errors
from repik.cli.solve import check_planar_plot
from repik.cli.trajectory import OPTIONS
from repik.entry import SearchResult, search
from repik.errors import InvalidArgumentError


def loop_summary(res: Any, robot: Any) -> dict[str, Any] | None:
    if res is None:
        return None
    return {
        "length_deg": res.length_deg,
        "family": res.family,
        "q_init_deg": q_to_cli(robot, res.q_init),
        "closure_deg": res.closure_deg,
        "iterations": res.iterations,
        "max_tracking_error": res.track.max_tracking_error,
        "coefficients": res.augmentation.coefficients,
    }


def timed_summary(res: Any, robot: Any, limits: dict[str, Any] | None) -> dict[str, Any] | None:
    """The loop summary with the loop's time-optimal periodic cycle time under ``limits`` (seconds; ``None``
    where the robot has no rate limits and none were given)."""
    summary = loop_summary(res, robot)
    if summary is not None:
        from repik.trajectory import time_parametrize

        summary["cycle_time_s"] = None if limits is None else time_parametrize(robot, res, **limits).cycle_time_s
    return summary


def timing_limits(robot: Any, rate_limits: dict[str, Any], objective: str) -> dict[str, Any] | None:
    """The rate limits to time the loops with (checked before any work), or ``None`` where the robot has none
    and none were given (an error for the objective ``cycle-time``)."""
    from repik.trajectory import resolve_limits

    given = {k: (1.0 if rate_limits.get(k) is None else rate_limits[k]) for k in ("vmax", "amax")}
    named_errors(lambda: resolve_limits(robot, **{**rate_limits, **given}), OPTIONS)  # the values given
    try:
        named_errors(lambda: resolve_limits(robot, **rate_limits), OPTIONS)
    except InvalidArgumentError:
        if objective == "cycle-time":
            raise
        return None
    return rate_limits


def search_payload(result: SearchResult, robot: Any, limits: dict[str, Any] | None) -> dict[str, Any]:
    """The JSON of ``repik search``: the best loop of the objective and the shortest loop (the same for
    ``length``), each with its length and its cycle time under ``limits``; the worst loop."""
    best = timed_summary(result.best, robot, limits)
    same = result.shortest is result.best
    return {
        "objective": result.objective,
        "best": best,
        "shortest": dict(best) if same and best is not None else timed_summary(result.shortest, robot, limits),
        "worst": loop_summary(result.worst, robot),
        "joint_units": joint_units(robot),
        "sampling": result.sampling,
        "between_samples": result.between_samples,
        "generated": result.generated,
        "accepted": result.accepted,
        "passed": result.passed,
        "rejected": result.rejected,
        "most_often": result.most_often,
        "message": result.message,
        **clearance_payload(None if result.best is None else result.best.track),
        "unchecked": result.unchecked,
        "evaluations": result.evaluations,
        "seconds": result.seconds,
        "refinement": result.refinement,
        "polish": result.polish,
    }


def sampling_text(info: dict[str, Any]) -> str:
    """How the candidates were drawn, in a few words."""
    text = str(info.get("method", ""))
    if "draws" in info:
        text += f", {info['draws']} draws"
    if "branches" in info:
        text += f", {info['branches']} branches, {info['arc_length_deg']:.0f} deg of curve"
    return text


def print_search_table(result: SearchResult, payload: dict[str, Any]) -> None:
    rows = [("candidates generated / accepted / passed", f"{result.generated} / {result.accepted} / {result.passed}")]
    if result.sampling:
        rows.append(("entries drawn by", sampling_text(result.sampling)))
    if result.between_samples.get("deferred"):
        b = result.between_samples
        rows.append(("motion between samples", f"checked on the loops returned: {b['checked']} checked, "
                     f"{b['failed']} failed there and gave way to the next"))  # fmt: skip
    for why, count in sorted(result.rejected.items(), key=lambda kv: -kv[1]):
        often = f" (most often {result.most_often[why]})" if why in result.most_often else ""
        rows.append((f"rejected: {why}", f"{count}{often}"))
    if not result.passed:
        rows.append(("outcome", result.message))
    rows += clearance_rows(payload, "best loop ")
    if result.unchecked:
        rows.append(("not checked", result.unchecked))
    rows.append(("objective", result.objective))
    names = ("best", "shortest", "worst") if result.objective == "cycle-time" else ("best", "worst")
    for name in names:
        s = payload[name]
        if s is not None:
            rows.append((f"{name} loop length [deg]", f"{s['length_deg']:.3f}"))
            if s.get("cycle_time_s") is not None:
                rows.append((f"{name} loop: cycle time [s]", f"{s['cycle_time_s']:.4f}"))
            rows.append(q_row(f"{name} q_init", s["q_init_deg"], payload["joint_units"]))
            rows.append((f"{name} closure [deg]", f"{s['closure_deg']:.3g}"))
    if result.polish is not None:
        p = result.polish
        text = f"{p['fitted_length_deg']:.3f} -> {p['polished_length_deg']:.3f} deg ({p['family']})"
        rows.append(("polished coefficients", text if p["accepted"] else f"kept the fit: {p['why']}"))
    for key, name in (("entry_fixed", "through the best entry"), ("free_entry", "free entry")):
        opt = payload.get("optimum", {}).get(key)
        if opt is not None:
            text = (f"{opt['length_deg']:.3f} deg; the search's best is {opt['search_above_percent']:+.2f} %"
                    if np.isfinite(opt["length_deg"]) else f"not found ({opt['status']}: {opt['reason']})")  # fmt: skip
            rows.append((f"optimum inside the limits, {name}", text))
    rows.append(("evaluations of the algorithm", str(result.evaluations)))
    rows.append(("time [s]", f"{result.seconds:.1f}"))
    console.print(kv_table("repik search", rows))


def _save_plot(plot: Path, robot: Any, loop: Any, points: int, result: SearchResult) -> None:
    from repik.plotting import save_stroboscopic
    from repik.task import prepare_loop

    assert result.best is not None
    loops = [result.best.path] + ([result.worst.path] if result.worst is not None else [])
    names = ("shortest", "longest") if result.objective == "length" else ("fastest cycle", "slowest cycle")
    titles = [f"{names[0]}: {result.best.length_deg:.1f} deg"]
    if result.worst is not None:
        titles.append(f"{names[1]}: {result.worst.length_deg:.1f} deg")
    save_stroboscopic(plot, robot, loops, titles=titles, x_loop=prepare_loop(robot, loop, points))


def _check_options(
    objective: str, polish: bool, polish_family: str | None, family: str, joint_limit: float | None
) -> tuple[float, float] | None:
    """The search's own options, before any work; returns the symmetric joint limits (radians) or None."""
    if objective not in ("length", "cycle-time"):
        raise InvalidArgumentError("--objective", f"expected length or cycle-time, got {objective!r}")
    if polish and objective != "length":
        raise InvalidArgumentError("--polish", f"polishes the length; it needs --objective length, not {objective}")
    if polish_family is not None:
        from repik.entry.search import check_polish_family

        named_errors(lambda: check_polish_family(polish, polish_family, family), {"polish_family": "--polish-family"})
    if joint_limit is not None and not (math.isfinite(joint_limit) and joint_limit > 0):
        raise InvalidArgumentError("--joint-limit", f"must be a positive finite number of degrees, got {joint_limit:g}")
    return None if joint_limit is None else (-np.deg2rad(joint_limit), np.deg2rad(joint_limit))


def _optimum(
    robot: Any, loop: Any, points: int, result: SearchResult, constraints: Any, limits: Any, self_collision: bool
) -> dict[str, Any]:
    """``--compare-optimal``: the search's best against the limit-respecting optima (the same constraints)."""
    from repik.compare import against_optimum
    from repik.entry.evaluate import search_constraints

    cons = search_constraints(robot, constraints, limits, self_collision)
    return against_optimum(robot, loop, result.best, points=points, constraints=cons)


def _revolute_limits(robot: Any, limits: tuple[float, float] | None) -> Any:
    """``--joint-limit`` for the revolute joints; a prismatic joint keeps its URDF travel (metres)."""
    units = joint_units(robot)
    if limits is None or "m" not in units:
        return limits
    travel = getattr(robot, "joint_limits", None) or (np.full(robot.n, -np.inf), np.full(robot.n, np.inf))
    metres = np.array([u == "m" for u in units])
    return np.where(metres, travel[0], limits[0]), np.where(metres, travel[1], limits[1])


def _write_views(
    views: Views, robot: Any, loop: Any, points: int, result: SearchResult, payload: Any, limits: dict[str, Any] | None
) -> None:
    """The 3-D page / animation of the best (and worst) loop."""
    from repik.task import prepare_loop
    from repik.trajectory import time_parametrize

    names = ("shortest", "longest") if result.objective == "length" else ("fastest cycle", "slowest cycle")
    if result.best is None:  # nothing passed: nothing to show
        return
    shows = [(f"{names[0]}: {result.best.length_deg:.1f} deg", result.best.path, None)]
    if result.worst is not None:
        shows.append((f"{names[1]}: {result.worst.length_deg:.1f} deg", result.worst.path, None))
    # each loop timed as the search reports it, so that the views play at the real cycle time (where the robot
    # has rate limits: without them the loops are not timed)
    runs = (result.best, result.worst)
    timing = None if limits is None else [time_parametrize(robot, res, **limits) for res in runs if res is not None]
    x = prepare_loop(robot, loop, points)
    views.write(robot, x, shows, title="repik search", payload=payload, timing=timing)


@dataclass
class SearchChoices:
    """The search's own options (``repik search``)."""

    samples: Annotated[int, typer.Option("--samples", help="Random entries drawn on the manifold.")] = 300
    seed: Annotated[int, typer.Option("--seed", help="Seed of the random entries.")] = 0
    method: Annotated[
        str,
        typer.Option(
            "--method",
            help="random (drawn inside the joint limits; a curve traced where r = 1), projection (plain projected "
            "draws) or grid (planar).",
        ),
    ] = "random"
    grid_step: Annotated[float, typer.Option("--grid-step", help="Grid step in degrees (--method grid).")] = 30.0
    refine: Annotated[int, typer.Option("--refine", help="Best entries refined over the manifold (0: none).")] = 6
    joint_limit: Annotated[float | None, typer.Option("--joint-limit", help="|q_i| <= DEG, revolute joints.")] = None
    objective: Annotated[
        str, typer.Option("--objective", help="length (eq. 38) or cycle-time (time-optimal periodic cycle).")
    ] = "length"
    polish: Annotated[
        bool,
        typer.Option(
            "--polish",
            help="Then choose the best loop's augmenting coefficients to minimise its length (BFGS from the fit).",
        ),
    ] = False
    polish_family: Annotated[
        str | None,
        typer.Option(
            "--polish-family",
            help="Polish in this family (from the linear search's loop), e.g. diagonal-quadratic; default: its own.",
        ),
    ] = None
    compare_optimal: Annotated[
        bool,
        typer.Option(
            "--compare-optimal",
            help="Then the shortest loop inside the limits through the best entry and with a free entry "
            "(repik optimal): how much longer the search's best is, in percent.",
        ),
    ] = False


@command("search")
def search_cmd(
    problem: Problem,
    tracking: Tracking,
    algo: Algorithm,
    checks: Checks,
    out: Output,
    views: Views,
    rates: Limits,
    choices: SearchChoices,
) -> int:
    """Search the entry configuration: shortest and longest repeatable loops (or fastest and slowest cycles,
    --objective cycle-time) and the counts of Table 3; the best loop's length and cycle time."""
    c = choices
    tracker, algorithm = tracking.tracker(), algo.algorithm(allow_all=True)
    limits = _check_options(c.objective, c.polish, c.polish_family, algo.family, c.joint_limit)
    rate_limits = rates.limits()
    out.check()
    views.check(tracker.points, timed=True)
    robot, loop = problem.build()
    loop = complete_cli_loop(robot, loop, None, "")
    limits = _revolute_limits(robot, limits)
    timed = timing_limits(robot, rate_limits, c.objective)
    check_planar_plot(robot, out)
    constraints = checks.build(robot)
    with progress_bar(err_console.is_terminal) as update:
        result = search(
            robot, loop, family=algo.family, method=c.method, samples=c.samples, seed=c.seed,
            grid_step_deg=c.grid_step, refine=c.refine, joint_limits=limits, self_collision=checks.self_collision,
            progress=update, tracker=tracker, algorithm=algorithm, objective=c.objective, timing=rate_limits,
            constraints=constraints, polish=c.polish, polish_family=c.polish_family,
        )  # fmt: skip
    payload = search_payload(result, robot, timed)
    if c.compare_optimal and result.best is not None:
        payload["optimum"] = _optimum(robot, loop, tracker.points, result, constraints, limits, checks.self_collision)
    if out.plot is not None and result.best is not None:
        _save_plot(out.plot, robot, loop, tracker.points, result)
        payload["plot"] = str(out.plot)
    if views.wanted and result.best is not None:
        _write_views(views, robot, loop, tracker.points, result, payload, timed)
    print_json(payload) if out.json_out else print_search_table(result, payload)
    if result.best is None:
        err_console.print(f"repik search: {result.message}")
    return 0 if result.best is not None else 1
