"""A study's descriptions: arms, loops, entry sampling, cells, chunks and the plan of the work.

A study (section 5 of the paper at scale) is the cartesian product

    arms x loops x (loop sweeps) x (method sweeps: points, region_size, delta_deg) x families

of :class:`Cell` objects, each the algorithm of section 4 run on every entry configuration of its geometry.
The entries of a cell are sampled on the self-motion manifold at ``x(0)`` deterministically from the study
seed and the cell's geometry (arm and loop), so that every family and every method setting of one geometry
runs on the *same* entries, as Table 3 compares them. A cell's entries are split into chunks of
``chunk_size``, each with a stable key (a hash of the cell's parameters and the chunk index): the unit of
work and of commit of a sweep. :func:`repik.studies.parse_study` builds a :class:`Study` from a TOML file;
:meth:`Study.plan` samples the entries and cuts the chunks.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.entry import EntrySet, grid_entries, random_entries
from repik.errors import InvalidArgumentError
from repik.loops import Circle, Ellipse, Loop, Polyline
from repik.options import AlgorithmOptions, TrackerOptions
from repik.robots.planar import PlanarArm

__all__ = [
    "ArmSpec",
    "Cell",
    "CellPlan",
    "Chunk",
    "EntrySpec",
    "LoopSpec",
    "Plan",
    "Study",
    "sample_entries",
    "stable_hash",
]

FloatArray = NDArray[np.float64]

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


def obstacle_params(obstacles: Any) -> list[dict[str, Any]]:
    """Obstacles as JSON-ready records (kind, then their fields)."""
    import dataclasses

    return [{"kind": o.kind, **{k: v for k, v in dataclasses.asdict(o).items() if k != "kind"}} for o in obstacles]


@dataclass(frozen=True)
class Cell:
    """One cell of the study: an arm, a loop instance, a family and the method settings.

    ``key`` identifies the cell (hash of its parameters and of the entry sampling), ``group_key`` the cells
    that differ only in ``family`` (their entries are paired for the differences of Table 3) and
    ``geometry_key`` the cells that share entry configurations (same arm, loop and sampling).

    Attributes
    ----------
    index : int
        The cell's position in the study.
    arm_index : int
        Which ``[[arms]]`` table.
    loop_index : int
        Which loop instance.
    arm : ArmSpec
        The arm: link lengths, task, joint limits.
    loop : LoopSpec
        The loop: kind and parameters.
    family : str
        The augmenting family.
    points : int
        Equal steps in ``s``.
    region_size : int
        ``N`` of the algorithm.
    delta_deg : float
        The stop threshold, degrees.
    max_iterations : int
        Passes at most.
    self_collision : bool
        Whether self-collision is checked.
    entries : EntrySpec
        How the entries are sampled.
    obstacles : tuple
        Circles in the plane of the arm.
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
    #: circles in the plane of the arm (a study file's ``[[obstacles.circle]]`` tables)
    obstacles: tuple[Any, ...] = ()

    def params(self) -> dict[str, Any]:
        """The cell's parameters (JSON-ready, study units: degrees); obstacles only when there are any."""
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
        """Keyword options of :func:`repik.solve_many`: the family and the options objects (radians inside)."""
        return {
            "family": self.family,
            "tracker": TrackerOptions(points=self.points),
            "algorithm": AlgorithmOptions(
                region_size=self.region_size, delta=math.radians(self.delta_deg), max_iterations=self.max_iterations
            ),
        }

    def describe(self) -> str:
        links = ",".join(f"{v:g}" for v in self.arm.links)
        return f"arm ({links}) {self.loop.describe()} {self.family}"


@dataclass(frozen=True)
class Chunk:
    """A slice of a cell's entries: ``q`` ``(K, n)`` radians, entry indices ``start .. start + K - 1``.

    Attributes
    ----------
    key : str
        The chunk's key in the database.
    cell : Cell
        Its cell.
    index : int
        Its index within the cell.
    start : int
        Index of its first entry.
    q : ndarray
        The entries ``(K, n)`` radians.
    """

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
    """Every cell of a study with its entries and chunks, in the study's order.

    Attributes
    ----------
    study : Study
        The study.
    cells : tuple of CellPlan
        Each cell with its entries and chunks.
    """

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
    sampling, and the canonical form whose ``hash`` identifies the study in a database.

    Attributes
    ----------
    name : str
        The study's name.
    description : str
        Its description.
    cells : tuple of Cell
        The cells, in the file's order.
    entries : EntrySpec
        How the entries are sampled.
    families : tuple of str
        The families swept.
    canonical : dict
        The content without comments and layout.
    source : str
        The TOML text.
    path : str or None
        The file it came from.
    """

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
                cache[gk] = sample_entries(cell)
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


def sample_entries(cell: Cell) -> EntrySet:
    """The entry configurations of a cell's geometry (grid or random draws, see :class:`EntrySpec`); none at
    all is bad input of the study, named by the sampling field."""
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
