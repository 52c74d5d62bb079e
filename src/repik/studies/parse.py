"""Reading a study file (TOML) into a validated :class:`~repik.studies.spec.Study`.

A study names arms, loops (a list of values *sweeps* a loop parameter), the sampling of the entry
configurations and the method; its cells are their cartesian product (see :mod:`repik.studies.spec`).
Everything is validated before any work: an error is an :class:`~repik.errors.InvalidArgumentError` whose
argument is the offending field, e.g. ``loops[0].circle.radius`` (0-based indices of ``[[loops]]``):
unknown keys, wrong types, empty lists, unknown families, loops out of reach of an arm, and sizes whose
memory estimate is too large (:mod:`repik.studies.sizes`).

Example (``examples/radius-sweep.toml``)::

    [study]
    name = "radius-sweep"

    [[arms]]
    links = [1, 1, 1, 1]

    [[loops]]
    circle = { center = [2.5, 0.5], radius = [0.25, 0.5, 0.75, 1.0, 1.25] }   # a list sweeps

    [entries]
    samples = 500
    seed = 0

    [method]
    families = ["linear", "diagonal-quadratic"]
"""

from __future__ import annotations

import itertools
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from repik._validation import read_input_text
from repik.constraints import parse_obstacles
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.loops import Polyline
from repik.options import DEFAULT_DELTA_DEG
from repik.studies.fields import described, integer, keys, number, pair, string, sweep_pair, sweep_scalar, table
from repik.studies.sizes import check_study_size
from repik.studies.spec import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_SAMPLES,
    ArmSpec,
    Cell,
    EntrySpec,
    LoopSpec,
    Study,
    obstacle_params,
)
from repik.task import prepare_loop

__all__ = ["LOOP_KINDS", "SECTIONS", "load_study", "parse_study"]

#: tables of a study file
SECTIONS = ("study", "arms", "loops", "entries", "method", "acceptability", "obstacles")
LOOP_KINDS = ("circle", "ellipse", "polyline")


# -- arms ----------------------------------------------------------------------------------------------------
def _joint_limits(lim: Any, path: str, n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    if isinstance(lim, list) and len(lim) == 2 and not any(isinstance(v, list) for v in lim):
        lo, hi = pair(lim, path)
        limits = ((lo,) * n, (hi,) * n)
    elif isinstance(lim, list) and len(lim) == 2 and all(isinstance(v, list) for v in lim):
        sides = []
        for s, side in enumerate(lim):
            if len(side) != n:
                raise InvalidArgumentError(f"{path}[{s}]", f"expected {n} angles (one a joint), got {len(side)}")
            sides.append(tuple(number(v, f"{path}[{s}][{i}]") for i, v in enumerate(side)))
        limits = (sides[0], sides[1])
    else:
        raise InvalidArgumentError(
            path, f"expected [lower, upper] or [[lower...], [upper...]] in degrees, {described(lim)}"
        )
    if any(lo >= hi for lo, hi in zip(*limits, strict=True)):
        raise InvalidArgumentError(path, "every lower limit must be below its upper limit")
    return limits


def _parse_arm(value: Any, path: str) -> ArmSpec:
    arm = table(value, path)
    keys(arm, path, ("links", "task", "joint_limits_deg"), required=("links",))
    links_value = arm["links"]
    if not isinstance(links_value, list):
        raise InvalidArgumentError(f"{path}.links", f"expected an array of link lengths, {described(links_value)}")
    links = tuple(number(v, f"{path}.links[{i}]", minimum=0.0, strict=True) for i, v in enumerate(links_value))
    task = string(arm.get("task", "position"), f"{path}.task", ("position", "pose"))
    m = 2 if task == "position" else 3
    if len(links) <= m:
        raise InvalidArgumentError(
            f"{path}.links", f"{len(links)} links are not redundant for a {task} task (m = {m}): give at least {m + 1}"
        )
    limits = None
    if "joint_limits_deg" in arm:
        limits = _joint_limits(arm["joint_limits_deg"], f"{path}.joint_limits_deg", len(links))
    return ArmSpec(links=links, task=task, joint_limits_deg=limits)


# -- loops ---------------------------------------------------------------------------------------------------
def _drop_none(d: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if v is not None}


def _angle(v: Any, p: str) -> float:
    return number(v, p)


def _positive(v: Any, p: str) -> float:
    return number(v, p, minimum=0.0, strict=True)


def _orientation(inner: dict[str, Any], path: str) -> list[float | None]:
    if "orientation_deg" not in inner:
        return [None]
    return sweep_scalar(inner["orientation_deg"], f"{path}.orientation_deg", _angle)


def _circles(inner: dict[str, Any], path: str) -> list[LoopSpec]:
    keys(inner, path, ("center", "radius", "orientation_deg"), required=("center", "radius"))
    centers = sweep_pair(inner["center"], f"{path}.center")
    radii = sweep_scalar(inner["radius"], f"{path}.radius", _positive)
    return [
        LoopSpec("circle", _drop_none({"center": list(c), "radius": r, "orientation_deg": o}))
        for c, r, o in itertools.product(centers, radii, _orientation(inner, path))
    ]


def _ellipses(inner: dict[str, Any], path: str) -> list[LoopSpec]:
    keys(inner, path, ("center", "semi_axes", "angle_deg", "orientation_deg"), required=("center", "semi_axes"))
    centers = sweep_pair(inner["center"], f"{path}.center")
    axes = sweep_pair(inner["semi_axes"], f"{path}.semi_axes", positive=True)
    angles = sweep_scalar(inner.get("angle_deg", 0.0), f"{path}.angle_deg", _angle)
    return [
        LoopSpec(
            "ellipse", _drop_none({"center": list(c), "semi_axes": list(ax), "angle_deg": a, "orientation_deg": o})
        )
        for c, ax, a, o in itertools.product(centers, axes, angles, _orientation(inner, path))
    ]


def _polyline_csv(value: Any, path: str, base_dir: Path | None) -> tuple[list[Any], list[float] | None]:
    """Waypoints (and orientations in degrees, if the file has them) of a CSV file, without the repeated
    first point that closes it."""
    if not isinstance(value, str):
        raise InvalidArgumentError(path, f"expected a file name, {described(value)}")
    csv_path = Path(value)
    if not csv_path.is_absolute() and base_dir is not None:
        csv_path = base_dir / csv_path
    try:
        poly = Polyline.from_csv(csv_path)
    except InvalidArgumentError as exc:
        raise InvalidArgumentError(path, exc.message) from None
    if poly.waypoints.shape[1] != 2:
        raise InvalidArgumentError(path, "a planar arm needs x,y waypoints (no z column)")
    orients = None if poly.orientations is None else np.rad2deg(poly.orientations[:-1]).tolist()
    return poly.waypoints[:-1].tolist(), orients


def _polylines(inner: dict[str, Any], path: str, base_dir: Path | None) -> list[LoopSpec]:
    keys(inner, path, ("waypoints", "csv", "orientation_deg"))
    if ("waypoints" in inner) == ("csv" in inner):
        raise InvalidArgumentError(path, 'give exactly one of waypoints = [[x, y], ...] and csv = "FILE"')
    orients_deg = None
    if "csv" in inner:
        waypoints, orients_deg = _polyline_csv(inner["csv"], f"{path}.csv", base_dir)
    else:
        wp = inner["waypoints"]
        if not isinstance(wp, list) or len(wp) < 3:
            raise InvalidArgumentError(
                f"{path}.waypoints", f"expected at least 3 waypoints [[x, y], ...], {described(wp)}"
            )
        waypoints = [list(pair(v, f"{path}.waypoints[{i}]")) for i, v in enumerate(wp)]
    orientation = None
    if "orientation_deg" in inner:
        orientation = number(inner["orientation_deg"], f"{path}.orientation_deg")
    spec = LoopSpec(
        "polyline",
        _drop_none({"waypoints": waypoints, "orientation_deg": orientation, "orientations_deg": orients_deg}),
    )
    try:
        spec.make()
    except InvalidArgumentError as exc:
        raise InvalidArgumentError(f"{path}.waypoints", exc.message) from None
    return [spec]


def _parse_loop(value: Any, path: str, base_dir: Path | None) -> list[LoopSpec]:
    """The loop instances of one ``[[loops]]`` table (the cartesian product of its sweeps)."""
    loop = table(value, path)
    keys(loop, path, LOOP_KINDS)
    kinds = [k for k in LOOP_KINDS if k in loop]
    if len(kinds) != 1:
        raise InvalidArgumentError(path, f"give exactly one of {', '.join(LOOP_KINDS)} (got {len(kinds)})")
    kind = kinds[0]
    path = f"{path}.{kind}"
    inner = table(loop[kind], path)
    if kind == "circle":
        return _circles(inner, path)
    if kind == "ellipse":
        return _ellipses(inner, path)
    return _polylines(inner, path, base_dir)


# -- entries, method, the rest -------------------------------------------------------------------------------
def _parse_entries(value: Any) -> EntrySpec:
    entries = table(value, "entries")
    keys(entries, "entries", ("samples", "seed", "method", "grid_step_deg", "chunk_size"))
    method = string(entries.get("method", "random"), "entries.method", ("random", "grid"))
    return EntrySpec(
        samples=integer(entries.get("samples", DEFAULT_SAMPLES), "entries.samples", minimum=1),
        seed=integer(entries.get("seed", 0), "entries.seed", minimum=0),
        method=method,
        grid_step_deg=number(entries.get("grid_step_deg", 30.0), "entries.grid_step_deg", minimum=0.0, strict=True),
        chunk_size=integer(entries.get("chunk_size", DEFAULT_CHUNK_SIZE), "entries.chunk_size", minimum=1),
    )


def _parse_method(value: Any) -> dict[str, Any]:
    method = table(value, "method")
    keys(method, "method", ("families", "points", "region_size", "delta_deg", "max_iterations"))
    fams = method.get("families", ["linear"])
    if not isinstance(fams, list):
        raise InvalidArgumentError("method.families", f"expected an array of family names, {described(fams)}")
    if not fams:
        raise InvalidArgumentError("method.families", "is an empty list (name at least one family)")
    families = [string(f, f"method.families[{i}]", FAMILIES) for i, f in enumerate(fams)]
    if len(set(families)) != len(families):
        raise InvalidArgumentError("method.families", f"names a family twice: {families}")
    return {
        "families": families,
        "points": sweep_scalar(method.get("points", 360), "method.points", lambda v, p: integer(v, p, minimum=3)),
        "region_size": sweep_scalar(
            method.get("region_size", 100), "method.region_size", lambda v, p: integer(v, p, minimum=1)
        ),
        "delta_deg": sweep_scalar(
            method.get("delta_deg", DEFAULT_DELTA_DEG), "method.delta_deg", lambda v, p: number(v, p, minimum=0.0)
        ),
        "max_iterations": integer(method.get("max_iterations", 30), "method.max_iterations", minimum=1),
    }


def _parse_head(doc: dict[str, Any], name: str | None) -> tuple[str, str]:
    head = table(doc.get("study", {}), "study")
    keys(head, "study", ("name", "description"))
    study_name = head.get("name", name or "study")
    if not isinstance(study_name, str) or not study_name.strip():
        raise InvalidArgumentError("study.name", f"expected a non-empty string, {described(study_name)}")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise InvalidArgumentError("study.description", f"expected a string, {described(description)}")
    return study_name, description


def _parse_self_collision(doc: dict[str, Any]) -> bool:
    acc = table(doc.get("acceptability", {}), "acceptability")
    keys(acc, "acceptability", ("self_collision",))
    self_collision = acc.get("self_collision", True)
    if not isinstance(self_collision, bool):
        raise InvalidArgumentError(
            "acceptability.self_collision", f"expected true or false, {described(self_collision)}"
        )
    return self_collision


def _array_of_tables(doc: dict[str, Any], key: str) -> list[Any]:
    if key not in doc:
        raise InvalidArgumentError(key, f"is required: at least one [[{key}]] table")
    value = doc[key]
    if isinstance(value, dict):
        raise InvalidArgumentError(key, f"expected an array of tables: write [[{key}]], not [{key}]")
    if not isinstance(value, list):
        raise InvalidArgumentError(key, f"expected an array of tables [[{key}]], {described(value)}")
    if not value:
        raise InvalidArgumentError(key, f"is an empty list: give at least one [[{key}]] table")
    return value


# -- cells ---------------------------------------------------------------------------------------------------
def _check_reach(arm: ArmSpec, arm_index: int, loop: LoopSpec, loop_index: int, points: Iterable[int]) -> None:
    """An unreachable loop is bad input of the study, named by its field (and the arm it misses)."""
    kind_path = f"loops[{loop_index}].{loop.kind}"
    if arm.task == "pose" and "orientation_deg" not in loop.params and "orientations_deg" not in loop.params:
        raise InvalidArgumentError(
            f"{kind_path}.orientation_deg",
            f"arms[{arm_index}] has a pose task: give the constant tip orientation of the loop in degrees",
        )
    robot = arm.robot()
    loop_obj = loop.make()
    for s in sorted(set(points)):
        try:
            prepare_loop(robot, loop_obj, s)
        except InvalidArgumentError as exc:
            links = ", ".join(f"{v:g}" for v in arm.links)
            raise InvalidArgumentError(
                kind_path, f"{loop.describe()} is out of reach of arms[{arm_index}] (links {links}): {exc.message}"
            ) from None


def _parse_obstacles(doc: dict[str, Any]) -> tuple[Any, ...]:
    """``[[obstacles.circle]]`` tables (the arms of a study are planar); an unknown key is an error naming it."""
    obstacles = parse_obstacles(table(doc.get("obstacles", {}), "obstacles"), where="obstacles")
    solid = [o.name for o in obstacles if o.kind != "circle"]
    if solid:
        raise InvalidArgumentError(
            "obstacles", f"{solid[0]}: the planar arms of a study meet circles ([[obstacles.circle]])"
        )
    return obstacles


def _build_cells(
    arms: list[ArmSpec],
    loops: list[list[LoopSpec]],
    entries: EntrySpec,
    method: dict[str, Any],
    self_collision: bool,
    obstacles: tuple[Any, ...] = (),
) -> list[Cell]:
    """The cartesian product, in the file's order; a loop out of reach of an arm is an error."""
    cells: list[Cell] = []
    seen: set[str] = set()
    settings = list(itertools.product(method["points"], method["region_size"], method["delta_deg"], method["families"]))
    for (i, arm), (j, instances) in itertools.product(enumerate(arms), enumerate(loops)):
        for loop in instances:
            loop_t = loop.for_task(arm.task)
            _check_reach(arm, i, loop_t, j, method["points"])
            for pts, reg, dlt, fam in settings:
                cell = Cell(
                    index=len(cells),
                    arm_index=i,
                    loop_index=j,
                    arm=arm,
                    loop=loop_t,
                    family=fam,
                    points=pts,
                    region_size=reg,
                    delta_deg=dlt,
                    max_iterations=method["max_iterations"],
                    self_collision=self_collision,
                    entries=entries,
                    obstacles=obstacles,
                )
                if cell.key in seen:  # e.g. an orientation sweep seen by a position-task arm
                    continue
                seen.add(cell.key)
                cells.append(cell)
    return cells


def _canonical(
    head: tuple[str, str],
    arms: list[ArmSpec],
    loops: list[list[LoopSpec]],
    entries: EntrySpec,
    method: dict[str, Any],
    self_collision: bool,
) -> dict[str, Any]:
    """The study's content without comments and layout (its hash identifies the study in a database)."""
    return {
        "study": {"name": head[0], "description": head[1]},
        "arms": [a.params() for a in arms],
        "loops": [[{"kind": s.kind, **dict(s.params)} for s in inst] for inst in loops],
        "entries": {
            "samples": entries.samples,
            "seed": entries.seed,
            "method": entries.method,
            "grid_step_deg": entries.grid_step_deg,
            "chunk_size": entries.chunk_size,
        },
        "method": method,
        "acceptability": {"self_collision": self_collision},
    }


def parse_study(
    text: str, *, base_dir: str | Path | None = None, name: str | None = None, path: str | None = None
) -> Study:
    """Parse and validate a study from TOML ``text`` (see the module docstring); ``base_dir`` resolves
    relative file names (polyline CSVs); ``name`` is the default study name. A study whose memory estimate
    is too large is refused here, before anything is sampled.

    Parameters
    ----------
    text : str
        The TOML text.
    base_dir : str or Path, optional
        Folder that relative file names are resolved from.
    name : str, optional
        The study's name when the file's ``[study]`` table gives none.
    path : str, optional
        Where the text came from, recorded in the study.

    Returns
    -------
    Study
        The validated study, its cells expanded.

    Raises
    ------
    InvalidArgumentError
        Naming the field (``loops[0].circle.radius``, ...) for a bad value, or a study too large for memory.
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidArgumentError("STUDY", f"is not valid TOML: {exc}") from None
    keys(doc, "", SECTIONS)
    base = Path(base_dir) if base_dir is not None else None
    head = _parse_head(doc, name)
    arms = [_parse_arm(v, f"arms[{i}]") for i, v in enumerate(_array_of_tables(doc, "arms"))]
    loops = [_parse_loop(v, f"loops[{j}]", base) for j, v in enumerate(_array_of_tables(doc, "loops"))]
    entries = _parse_entries(doc.get("entries", {}))
    method = _parse_method(doc.get("method", {}))
    self_collision = _parse_self_collision(doc)
    obstacles = _parse_obstacles(doc)
    check_study_size(arms, sum(len(inst) for inst in loops), entries, method)
    cells = _build_cells(arms, loops, entries, method, self_collision, obstacles)
    canonical = _canonical(head, arms, loops, entries, method, self_collision)
    if obstacles:
        canonical["obstacles"] = obstacle_params(obstacles)
    return Study(
        name=head[0],
        description=head[1],
        cells=tuple(cells),
        entries=entries,
        families=tuple(method["families"]),
        canonical=canonical,
        source=text,
        path=path,
    )


def load_study(path: str | Path) -> Study:
    """Read, parse and validate a study file. Errors name the field, and the file at the end.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    Study
        The validated study.

    Raises
    ------
    InvalidArgumentError
        For a missing file or a bad field, named.
    """
    p = Path(path)
    text = read_input_text(p, "STUDY", what="study file")
    try:
        return parse_study(text, base_dir=p.parent, name=p.stem, path=str(p))
    except InvalidArgumentError as exc:
        raise InvalidArgumentError(exc.argument, f"{exc.message} (in {p.name})") from None
