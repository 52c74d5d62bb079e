"""A study: section 5 of the paper at scale, described in one declarative TOML file (issue 7).

A study names arms, loops (a list of values *sweeps* a loop parameter), the sampling of the entry
configurations and the method. Its cells are the cartesian product

    arms x loops x (loop sweeps) x (method sweeps: points, region_size, delta_deg) x families

and each cell is the algorithm of section 4 run on every entry configuration of its geometry. The entries
of a cell are sampled on the self-motion manifold at ``x(0)`` deterministically from the study seed and the
cell's geometry (arm and loop), so that every family and every method setting of one geometry runs on the
*same* entries, as Table 3 compares them. A cell's entries are split into chunks of ``chunk_size``, each
with a stable key (a hash of the cell's parameters and the chunk index): the unit of work and of commit of
:mod:`repik.sweep`.

Everything is validated before any work. An error is an :class:`~repik.errors.InvalidArgumentError` whose
argument is the offending field, e.g. ``loops[0].circle.radius`` (0-based indices of ``[[loops]]``):
unknown keys, wrong types, empty lists, unknown families and loops out of reach of an arm.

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

import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.constraints import parse_obstacles
from repik.entry import EntrySet, grid_entries, random_entries
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.loops import Circle, Ellipse, Loop, Polyline
from repik.options import DEFAULT_DELTA_DEG
from repik.robots.planar import PlanarArm
from repik.task import prepare_loop

__all__ = [
    "ArmSpec",
    "Cell",
    "CellPlan",
    "Chunk",
    "EntrySpec",
    "LoopSpec",
    "Plan",
    "Study",
    "load_study",
    "parse_study",
    "stable_hash",
]

FloatArray = NDArray[np.float64]

#: keys allowed in each table of a study file
SECTIONS = ("study", "arms", "loops", "entries", "method", "acceptability", "obstacles")
LOOP_KINDS = ("circle", "ellipse", "polyline")
DEFAULT_SAMPLES = 300
DEFAULT_CHUNK_SIZE = 50


def stable_hash(obj: Any, *, length: int = 20) -> str:
    """Hex digest (sha256, first ``length`` characters) of the canonical JSON of ``obj``: the same value
    gives the same key on any machine, in any process, in any order of dictionary insertion."""
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:length]


# -- descriptions --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ArmSpec:
    """A planar arm of the study (eq. 40): link lengths, task, optional joint limits in degrees."""

    links: tuple[float, ...]
    task: str = "position"
    joint_limits_deg: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def robot(self) -> PlanarArm:
        limits = None
        if self.joint_limits_deg is not None:
            limits = tuple(tuple(math.radians(v) for v in side) for side in self.joint_limits_deg)
        return PlanarArm(self.links, task=self.task, joint_limits=limits)  # type: ignore[arg-type]

    def params(self) -> dict[str, Any]:
        out: dict[str, Any] = {"links": list(self.links), "task": self.task}
        if self.joint_limits_deg is not None:
            out["joint_limits_deg"] = [list(side) for side in self.joint_limits_deg]
        return out


@dataclass(frozen=True)
class LoopSpec:
    """One loop instance (after expanding the sweeps): ``kind`` in ``circle | ellipse | polyline`` and its
    parameters in the study's units (lengths as given, angles in degrees). ``orientation_deg`` is the
    constant tip orientation of a pose task (ignored for position tasks)."""

    kind: str
    params: Mapping[str, Any] = field(hash=False)

    def for_task(self, task: str) -> LoopSpec:
        """The loop as a robot with ``task`` follows it: a position task drops the orientation."""
        if task == "pose":
            return self
        drop = {"orientation_deg", "orientations_deg"}
        return LoopSpec(self.kind, {k: v for k, v in self.params.items() if k not in drop})

    @property
    def radius(self) -> float | None:
        return float(self.params["radius"]) if self.kind == "circle" else None

    def make(self) -> Loop:
        """The :class:`~repik.loops.Loop` (radians inside)."""
        p = self.params
        orient = p.get("orientation_deg")
        orient_rad = None if orient is None else math.radians(orient)
        if self.kind == "circle":
            return Circle(tuple(p["center"]), p["radius"], orientation=orient_rad)  # type: ignore[arg-type]
        if self.kind == "ellipse":
            return Ellipse(
                tuple(p["center"]),  # type: ignore[arg-type]
                tuple(p["semi_axes"]),  # type: ignore[arg-type]
                math.radians(p.get("angle_deg", 0.0)),
                orientation=orient_rad,
            )
        waypoints = np.asarray(p["waypoints"], dtype=np.float64)
        orients = p.get("orientations_deg")
        if orients is not None:
            return Polyline(waypoints, np.deg2rad(np.asarray(orients, dtype=np.float64)))
        if orient_rad is not None:
            return Polyline(waypoints, np.full(len(waypoints), orient_rad))
        return Polyline(waypoints)

    def describe(self) -> str:
        p = self.params
        if self.kind == "circle":
            return f"circle c=({p['center'][0]:g}, {p['center'][1]:g}) R={p['radius']:g}"
        if self.kind == "ellipse":
            a, b = p["semi_axes"]
            return f"ellipse c=({p['center'][0]:g}, {p['center'][1]:g}) a={a:g} b={b:g} angle={p.get('angle_deg', 0):g}"
        return f"polyline ({len(p['waypoints'])} waypoints)"


@dataclass(frozen=True)
class EntrySpec:
    """How each geometry's entry configurations are drawn, and the chunk size of the work."""

    samples: int = DEFAULT_SAMPLES
    seed: int = 0
    method: str = "random"
    grid_step_deg: float = 30.0
    chunk_size: int = DEFAULT_CHUNK_SIZE

    def params(self) -> dict[str, Any]:
        out: dict[str, Any] = {"method": self.method, "seed": self.seed}
        if self.method == "random":
            out["samples"] = self.samples
        else:
            out["grid_step_deg"] = self.grid_step_deg
        return out


def obstacle_params(obstacles: Iterable[Any]) -> list[dict[str, Any]]:
    """Obstacles as JSON-ready records (kind, then their fields)."""
    import dataclasses

    return [{"kind": o.kind, **{k: v for k, v in dataclasses.asdict(o).items() if k != "kind"}} for o in obstacles]


@dataclass(frozen=True)
class Cell:
    """One cell of the study: an arm, a loop instance, a family and the method settings.

    ``key`` identifies the cell (hash of its parameters and of the entry sampling), ``group_key`` the cells
    that differ only in ``family`` (their entries are paired for the differences of Table 3) and
    ``geometry_key`` the cells that share entry configurations (same arm, loop and sampling).
    """

    index: int
    arm_index: int
    loop_index: int
    arm: ArmSpec
    loop: LoopSpec
    family: str
    points: int
    region_size: int
    delta_deg: float
    max_iterations: int
    self_collision: bool
    entries: EntrySpec
    #: circles in the plane of the arm (a study file's ``[obstacles]`` table), checked like self-collision
    obstacles: tuple[Any, ...] = ()

    def params(self) -> dict[str, Any]:
        """The cell's parameters (JSON-ready, study units: degrees)."""
        extra = {"obstacles": obstacle_params(self.obstacles)} if self.obstacles else {}
        return extra | {
            "arm": self.arm.params(),
            "loop": {"kind": self.loop.kind, **dict(self.loop.params)},
            "family": self.family,
            "points": self.points,
            "region_size": self.region_size,
            "delta_deg": self.delta_deg,
            "max_iterations": self.max_iterations,
            "self_collision": self.self_collision,
        }

    @cached_property
    def key(self) -> str:
        return stable_hash({"cell": self.params(), "entries": self.entries.params()})

    @cached_property
    def group_key(self) -> str:
        params = self.params()
        del params["family"]
        return stable_hash({"group": params, "entries": self.entries.params()})

    @cached_property
    def geometry_key(self) -> str:
        return stable_hash({"arm": self.arm.params(), "loop": self.params()["loop"], "entries": self.entries.params()})

    @cached_property
    def entry_seed(self) -> int:
        """Seed of this geometry's random entries, derived from the study seed and the geometry (64 bits)."""
        digest = hashlib.sha256(f"{self.entries.seed}:{self.geometry_key}".encode()).hexdigest()
        return int(digest[:16], 16)

    def solve_options(self) -> dict[str, Any]:
        """Keyword options of :func:`repik.solve_many` (radians inside)."""
        return {
            "family": self.family,
            "points": self.points,
            "region_size": self.region_size,
            "delta": math.radians(self.delta_deg),
            "max_iterations": self.max_iterations,
        }

    def describe(self) -> str:
        links = ",".join(f"{v:g}" for v in self.arm.links)
        return f"arm ({links}) {self.loop.describe()} {self.family}"


@dataclass(frozen=True)
class Chunk:
    """A slice of a cell's entries: ``q`` ``(K, n)`` radians, entry indices ``start .. start + K - 1``."""

    key: str
    cell: Cell
    index: int
    start: int
    q: FloatArray = field(repr=False, compare=False)

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def entry_indices(self) -> range:
        return range(self.start, self.start + len(self))


@dataclass(frozen=True)
class CellPlan:
    """A cell with its entries (``q`` ``(K, n)`` radians; ``generated`` candidates drawn) and chunks."""

    cell: Cell
    q: FloatArray = field(repr=False, compare=False)
    generated: int
    chunks: tuple[Chunk, ...]

    @property
    def entries(self) -> int:
        return int(self.q.shape[0])


@dataclass(frozen=True)
class Plan:
    """Every cell of a study with its entries and chunks, in the study's order."""

    study: Study
    cells: tuple[CellPlan, ...]

    @property
    def chunks(self) -> list[Chunk]:
        return [c for cp in self.cells for c in cp.chunks]

    @property
    def entries(self) -> int:
        """Rows of a finished study (one per entry and cell)."""
        return sum(cp.entries for cp in self.cells)


@dataclass(frozen=True)
class Study:
    """A parsed, validated study: its ``cells`` (cartesian product, in the file's order), the entry
    sampling, and the canonical form whose ``hash`` identifies the study in a database."""

    name: str
    description: str
    cells: tuple[Cell, ...]
    entries: EntrySpec
    families: tuple[str, ...]
    canonical: dict[str, Any] = field(hash=False, repr=False)
    source: str = field(default="", repr=False)
    path: str | None = None

    @property
    def hash(self) -> str:
        return stable_hash(self.canonical, length=64)

    def plan(self, *, progress: Callable[[int, int], None] | None = None) -> Plan:
        """Sample every geometry's entries (deterministic: seed and geometry) and split them into chunks.

        Raises :class:`InvalidArgumentError` (``entries.samples`` / ``entries.grid_step_deg``) when a
        geometry has no entry configuration at all.
        """
        cache: dict[str, EntrySet] = {}
        plans: list[CellPlan] = []
        size = self.entries.chunk_size
        for i, cell in enumerate(self.cells):
            gk = cell.geometry_key
            if gk not in cache:
                cache[gk] = _sample_entries(cell)
            entry_set = cache[gk]
            q = np.ascontiguousarray(entry_set.q, dtype=np.float64)
            q.setflags(write=False)
            key = cell.key
            chunks = tuple(
                Chunk(
                    key=stable_hash({"cell": key, "chunk": j, "chunk_size": size}),
                    cell=cell,
                    index=j,
                    start=start,
                    q=q[start : start + size],
                )
                for j, start in enumerate(range(0, len(q), size))
            )
            plans.append(CellPlan(cell=cell, q=q, generated=entry_set.generated, chunks=chunks))
            if progress is not None:
                progress(i + 1, len(self.cells))
        return Plan(study=self, cells=tuple(plans))


def _sample_entries(cell: Cell) -> EntrySet:
    robot = cell.arm.robot()
    x0 = np.asarray(cell.loop.make()(0.0), dtype=np.float64)
    spec = cell.entries
    if spec.method == "grid":
        entry_set = grid_entries(robot, x0, step_deg=spec.grid_step_deg)
        field_name = "entries.grid_step_deg"
    else:
        entry_set = random_entries(robot, x0, samples=spec.samples, seed=cell.entry_seed)
        field_name = "entries.samples"
    if len(entry_set) == 0:
        raise InvalidArgumentError(
            field_name,
            f"no entry configuration reaches x(0) for arms[{cell.arm_index}] and loops[{cell.loop_index}] "
            f"({cell.loop.describe()}): {entry_set.generated} candidates, none converged",
        )
    return entry_set


# -- parsing -------------------------------------------------------------------------------------------------
def _type_name(value: Any) -> str:
    return {bool: "boolean", int: "integer", float: "float", str: "string", list: "array", dict: "table"}.get(
        type(value), type(value).__name__
    )


def _got(value: Any) -> str:
    text = repr(value) if not isinstance(value, (dict, list)) else json.dumps(value, default=str)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"got {text} ({_type_name(value)})"


def _table(value: Any, path: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise InvalidArgumentError(path, f"expected a table, {_got(value)}")
    return value


def _keys(table: dict[str, Any], path: str, allowed: Iterable[str], required: Iterable[str] = ()) -> None:
    allowed = tuple(allowed)
    for key in table:
        if key not in allowed:
            raise InvalidArgumentError(
                f"{path}.{key}" if path else key, f"unknown key; expected one of {', '.join(allowed)}"
            )
    for key in required:
        if key not in table:
            raise InvalidArgumentError(f"{path}.{key}" if path else key, "is required")


def _number(value: Any, path: str, *, minimum: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidArgumentError(path, f"expected a number, {_got(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise InvalidArgumentError(path, f"must be finite, got {value!r}")
    if minimum is not None and (v < minimum or (strict and v == minimum)):
        raise InvalidArgumentError(
            path, f"must be {'greater than' if strict else 'at least'} {minimum:g}, got {value!r}"
        )
    return v


def _integer(value: Any, path: str, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidArgumentError(path, f"expected an integer, {_got(value)}")
    if value < minimum:
        raise InvalidArgumentError(path, f"must be at least {minimum}, got {value}")
    return int(value)


def _string(value: Any, path: str, choices: Iterable[str]) -> str:
    choices = tuple(choices)
    if not isinstance(value, str):
        raise InvalidArgumentError(path, f"expected a string ({' | '.join(choices)}), {_got(value)}")
    if value not in choices:
        raise InvalidArgumentError(path, f"unknown value {value!r}; choose one of {', '.join(choices)}")
    return value


def _pair(value: Any, path: str, *, positive: bool = False) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise InvalidArgumentError(path, f"expected a pair [a, b] of numbers, {_got(value)}")
    a, b = (_number(v, f"{path}[{i}]", minimum=0.0 if positive else None, strict=positive) for i, v in enumerate(value))
    return a, b


def _sweep_scalar(value: Any, path: str, parse: Callable[[Any, str], Any]) -> list[Any]:
    """A number or a non-empty list of numbers (a list sweeps)."""
    if isinstance(value, list):
        if not value:
            raise InvalidArgumentError(path, "is an empty list (give one value or a non-empty list to sweep)")
        return [parse(v, f"{path}[{i}]") for i, v in enumerate(value)]
    return [parse(value, path)]


def _sweep_pair(value: Any, path: str, *, positive: bool = False) -> list[tuple[float, float]]:
    """A pair ``[a, b]`` or a non-empty list of pairs (a list sweeps)."""
    if isinstance(value, list) and not value:
        raise InvalidArgumentError(path, "is an empty list (give one pair [a, b] or a non-empty list of pairs)")
    if isinstance(value, list) and all(isinstance(v, list) for v in value):
        return [_pair(v, f"{path}[{i}]", positive=positive) for i, v in enumerate(value)]
    return [_pair(value, path, positive=positive)]


def _parse_arm(value: Any, path: str) -> ArmSpec:
    table = _table(value, path)
    _keys(table, path, ("links", "task", "joint_limits_deg"), required=("links",))
    links_value = table["links"]
    if not isinstance(links_value, list):
        raise InvalidArgumentError(f"{path}.links", f"expected an array of link lengths, {_got(links_value)}")
    links = tuple(_number(v, f"{path}.links[{i}]", minimum=0.0, strict=True) for i, v in enumerate(links_value))
    task = _string(table.get("task", "position"), f"{path}.task", ("position", "pose"))
    m = 2 if task == "position" else 3
    if len(links) <= m:
        raise InvalidArgumentError(
            f"{path}.links", f"{len(links)} links are not redundant for a {task} task (m = {m}): give at least {m + 1}"
        )
    limits = None
    if "joint_limits_deg" in table:
        lim = table["joint_limits_deg"]
        lpath = f"{path}.joint_limits_deg"
        if isinstance(lim, list) and len(lim) == 2 and not any(isinstance(v, list) for v in lim):
            lo, hi = _pair(lim, lpath)
            limits = ((lo,) * len(links), (hi,) * len(links))
        elif isinstance(lim, list) and len(lim) == 2 and all(isinstance(v, list) for v in lim):
            sides = []
            for s, side in enumerate(lim):
                if len(side) != len(links):
                    raise InvalidArgumentError(
                        f"{lpath}[{s}]", f"expected {len(links)} angles (one a joint), got {len(side)}"
                    )
                sides.append(tuple(_number(v, f"{lpath}[{s}][{i}]") for i, v in enumerate(side)))
            limits = (sides[0], sides[1])
        else:
            raise InvalidArgumentError(
                lpath, f"expected [lower, upper] or [[lower...], [upper...]] in degrees, {_got(lim)}"
            )
        if any(lo >= hi for lo, hi in zip(*limits, strict=True)):
            raise InvalidArgumentError(lpath, "every lower limit must be below its upper limit")
    return ArmSpec(links=links, task=task, joint_limits_deg=limits)


def _orientation(table: dict[str, Any], path: str) -> list[float | None]:
    if "orientation_deg" not in table:
        return [None]
    return _sweep_scalar(table["orientation_deg"], f"{path}.orientation_deg", lambda v, p: _number(v, p))


def _parse_loop(value: Any, path: str, base_dir: Path | None) -> list[LoopSpec]:
    table = _table(value, path)
    _keys(table, path, LOOP_KINDS)
    kinds = [k for k in LOOP_KINDS if k in table]
    if len(kinds) != 1:
        raise InvalidArgumentError(path, f"give exactly one of {', '.join(LOOP_KINDS)} (got {len(kinds)})")
    kind = kinds[0]
    path = f"{path}.{kind}"
    inner = _table(table[kind], path)
    positive = lambda v, p: _number(v, p, minimum=0.0, strict=True)  # noqa: E731
    if kind == "circle":
        _keys(inner, path, ("center", "radius", "orientation_deg"), required=("center", "radius"))
        centers = _sweep_pair(inner["center"], f"{path}.center")
        radii = _sweep_scalar(inner["radius"], f"{path}.radius", positive)
        return [
            LoopSpec("circle", _drop_none({"center": list(c), "radius": r, "orientation_deg": o}))
            for c, r, o in itertools.product(centers, radii, _orientation(inner, path))
        ]
    if kind == "ellipse":
        _keys(inner, path, ("center", "semi_axes", "angle_deg", "orientation_deg"), required=("center", "semi_axes"))
        centers = _sweep_pair(inner["center"], f"{path}.center")
        axes = _sweep_pair(inner["semi_axes"], f"{path}.semi_axes", positive=True)
        angles = _sweep_scalar(inner.get("angle_deg", 0.0), f"{path}.angle_deg", lambda v, p: _number(v, p))
        return [
            LoopSpec(
                "ellipse",
                _drop_none({"center": list(c), "semi_axes": list(ax), "angle_deg": a, "orientation_deg": o}),
            )
            for c, ax, a, o in itertools.product(centers, axes, angles, _orientation(inner, path))
        ]
    _keys(inner, path, ("waypoints", "csv", "orientation_deg"))
    if ("waypoints" in inner) == ("csv" in inner):
        raise InvalidArgumentError(path, 'give exactly one of waypoints = [[x, y], ...] and csv = "FILE"')
    orients_deg = None
    if "csv" in inner:
        csv_value = inner["csv"]
        if not isinstance(csv_value, str):
            raise InvalidArgumentError(f"{path}.csv", f"expected a file name, {_got(csv_value)}")
        csv_path = Path(csv_value)
        if not csv_path.is_absolute() and base_dir is not None:
            csv_path = base_dir / csv_path
        try:
            poly = Polyline.from_csv(csv_path)
        except InvalidArgumentError as exc:
            raise InvalidArgumentError(f"{path}.csv", str(exc).split(": ", 1)[-1]) from None
        if poly.waypoints.shape[1] != 2:
            raise InvalidArgumentError(f"{path}.csv", "a planar arm needs x,y waypoints (no z column)")
        waypoints = poly.waypoints[:-1].tolist()
        if poly.orientations is not None:
            orients_deg = np.rad2deg(poly.orientations[:-1]).tolist()
    else:
        wp = inner["waypoints"]
        if not isinstance(wp, list) or len(wp) < 3:
            raise InvalidArgumentError(f"{path}.waypoints", f"expected at least 3 waypoints [[x, y], ...], {_got(wp)}")
        waypoints = [list(_pair(v, f"{path}.waypoints[{i}]")) for i, v in enumerate(wp)]
    orientation = None
    if "orientation_deg" in inner:
        orientation = _number(inner["orientation_deg"], f"{path}.orientation_deg")
    spec = LoopSpec(
        "polyline",
        _drop_none({"waypoints": waypoints, "orientation_deg": orientation, "orientations_deg": orients_deg}),
    )
    try:
        spec.make()
    except InvalidArgumentError as exc:
        raise InvalidArgumentError(f"{path}.waypoints", str(exc).split(": ", 1)[-1]) from None
    return [spec]


def _drop_none(d: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if v is not None}


def _parse_entries(value: Any) -> EntrySpec:
    table = _table(value, "entries")
    _keys(table, "entries", ("samples", "seed", "method", "grid_step_deg", "chunk_size"))
    method = _string(table.get("method", "random"), "entries.method", ("random", "grid"))
    return EntrySpec(
        samples=_integer(table.get("samples", DEFAULT_SAMPLES), "entries.samples", minimum=1),
        seed=_integer(table.get("seed", 0), "entries.seed", minimum=0),
        method=method,
        grid_step_deg=_number(table.get("grid_step_deg", 30.0), "entries.grid_step_deg", minimum=0.0, strict=True),
        chunk_size=_integer(table.get("chunk_size", DEFAULT_CHUNK_SIZE), "entries.chunk_size", minimum=1),
    )


def _parse_method(value: Any) -> dict[str, Any]:
    table = _table(value, "method")
    _keys(table, "method", ("families", "points", "region_size", "delta_deg", "max_iterations"))
    fams = table.get("families", ["linear"])
    if not isinstance(fams, list):
        raise InvalidArgumentError("method.families", f"expected an array of family names, {_got(fams)}")
    if not fams:
        raise InvalidArgumentError("method.families", "is an empty list (name at least one family)")
    families = [_string(f, f"method.families[{i}]", FAMILIES) for i, f in enumerate(fams)]
    if len(set(families)) != len(families):
        raise InvalidArgumentError("method.families", f"names a family twice: {families}")
    return {
        "families": families,
        "points": _sweep_scalar(table.get("points", 360), "method.points", lambda v, p: _integer(v, p, minimum=3)),
        "region_size": _sweep_scalar(
            table.get("region_size", 100), "method.region_size", lambda v, p: _integer(v, p, minimum=1)
        ),
        "delta_deg": _sweep_scalar(
            table.get("delta_deg", DEFAULT_DELTA_DEG), "method.delta_deg", lambda v, p: _number(v, p, minimum=0.0)
        ),
        "max_iterations": _integer(table.get("max_iterations", 30), "method.max_iterations", minimum=1),
    }


def _array_of_tables(doc: dict[str, Any], key: str) -> list[Any]:
    if key not in doc:
        raise InvalidArgumentError(key, f"is required: at least one [[{key}]] table")
    value = doc[key]
    if isinstance(value, dict):
        raise InvalidArgumentError(key, f"expected an array of tables: write [[{key}]], not [{key}]")
    if not isinstance(value, list):
        raise InvalidArgumentError(key, f"expected an array of tables [[{key}]], {_got(value)}")
    if not value:
        raise InvalidArgumentError(key, f"is an empty list: give at least one [[{key}]] table")
    return value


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
            detail = str(exc).split(": ", 1)[-1]
            links = ", ".join(f"{v:g}" for v in arm.links)
            raise InvalidArgumentError(
                kind_path, f"{loop.describe()} is out of reach of arms[{arm_index}] (links {links}): {detail}"
            ) from None


def parse_study(
    text: str, *, base_dir: str | Path | None = None, name: str | None = None, path: str | None = None
) -> Study:
    """Parse and validate a study from TOML ``text`` (see the module docstring); ``base_dir`` resolves
    relative file names (polyline CSVs); ``name`` is the default study name."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidArgumentError("STUDY", f"is not valid TOML: {exc}") from None
    _keys(doc, "", SECTIONS)
    base = Path(base_dir) if base_dir is not None else None
    head = _table(doc.get("study", {}), "study")
    _keys(head, "study", ("name", "description"))
    study_name = head.get("name", name or "study")
    if not isinstance(study_name, str) or not study_name.strip():
        raise InvalidArgumentError("study.name", f"expected a non-empty string, {_got(study_name)}")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise InvalidArgumentError("study.description", f"expected a string, {_got(description)}")
    arms = [_parse_arm(v, f"arms[{i}]") for i, v in enumerate(_array_of_tables(doc, "arms"))]
    loops = [_parse_loop(v, f"loops[{j}]", base) for j, v in enumerate(_array_of_tables(doc, "loops"))]
    entries = _parse_entries(doc.get("entries", {}))
    method = _parse_method(doc.get("method", {}))
    acc = _table(doc.get("acceptability", {}), "acceptability")
    _keys(acc, "acceptability", ("self_collision",))
    self_collision = acc.get("self_collision", True)
    if not isinstance(self_collision, bool):
        raise InvalidArgumentError("acceptability.self_collision", f"expected true or false, {_got(self_collision)}")
    obstacles = parse_obstacles(_table(doc.get("obstacles", {}), "obstacles"), where="obstacles")
    solid = [o.name for o in obstacles if o.kind != "circle"]
    if solid:
        raise InvalidArgumentError(
            "obstacles", f"{solid[0]}: the planar arms of a study meet circles ([[obstacles.circle]])"
        )

    cells: list[Cell] = []
    seen: set[str] = set()
    for (i, arm), (j, instances) in itertools.product(enumerate(arms), enumerate(loops)):
        for loop in instances:
            loop_t = loop.for_task(arm.task)
            _check_reach(arm, i, loop_t, j, method["points"])
            for pts, reg, dlt, fam in itertools.product(
                method["points"], method["region_size"], method["delta_deg"], method["families"]
            ):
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
    canonical = {
        "study": {"name": study_name, "description": description},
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
    if obstacles:
        canonical["obstacles"] = obstacle_params(obstacles)
    return Study(
        name=study_name,
        description=description,
        cells=tuple(cells),
        entries=entries,
        families=tuple(method["families"]),
        canonical=canonical,
        source=text,
        path=path,
    )


def load_study(path: str | Path) -> Study:
    """Read, parse and validate a study file. Errors name the field, and the file at the end."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else "not UTF-8 text"
        raise InvalidArgumentError("STUDY", f"cannot read {p}: {why}") from None
    try:
        return parse_study(text, base_dir=p.parent, name=p.stem, path=str(p))
    except InvalidArgumentError as exc:
        detail = str(exc).split(": ", 1)[-1]
        raise InvalidArgumentError(exc.argument, f"{detail} (in {p.name})") from None
