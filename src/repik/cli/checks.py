"""The constraint options of the commands that track (``solve``, ``search``, ``optimal``, ``compare``, ``trajectory``):
``--obstacles FILE.toml``, ``--package-dir DIR`` (where a URDF's meshes are), ``--srdf FILE`` (disabled pairs),
``--floor Z`` / ``--no-floor`` (the mounting surface, a half-space that the base and the links fixed to it ignore),
``--clearance-margin M``. A robot by name (``--robot``) takes its own SRDF and mesh folder unless ``--srdf`` /
``--package-dir`` say otherwise, and stands on the plane ``z = 0`` of its base frame unless ``--no-floor``.

For a URDF arm the collision geometry of the URDF is always loaded (self-collision is checked when it has
any; a planar chain without any keeps the segment test of its links; otherwise the output says that
self-collision was not checked); a planar arm (``--arm``) has the segment test and meets ``[[circle]]``
obstacles. With ``--no-collision-check`` and no obstacles the geometry is not loaded at all, so a URDF whose
meshes are not at hand runs; without it, a mesh that is not found is one line naming it and both ways out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape

from repik.constraints import Obstacles, SelfCollision, load_obstacles
from repik.errors import InvalidArgumentError

__all__ = ["Checks"]

_OPTIONS = {
    "obstacles": "--obstacles",
    "package_dir": "--package-dir",
    "srdf": "--srdf",
    "shapes": "--collision-shapes",
}


@dataclass
class Checks:
    """Obstacles and collision geometry."""

    obstacles: Annotated[
        Path | None,
        typer.Option(
            "--obstacles",
            # escaped: typer renders help as rich markup, where [[sphere]] would be a tag and vanish
            help=escape("TOML file of obstacles ([[sphere]], [[box]], [[capsule]]; [[circle]] planar)."),
        ),
    ] = None
    package_dir: Annotated[
        list[Path] | None,
        typer.Option("--package-dir", help="Folder holding the URDF's mesh packages (package://NAME/...); repeatable."),
    ] = None
    srdf: Annotated[
        Path | None, typer.Option("--srdf", help="SRDF file whose disabled collision pairs are skipped.")
    ] = None
    no_collision: Annotated[
        bool, typer.Option("--no-collision-check", help="Skip the self-collision check (limits and obstacles stay).")
    ] = False
    collision_shapes: Annotated[
        str,
        typer.Option(
            "--collision-shapes",
            help="URDF bodies as hulls (convex hulls of the meshes), meshes, or capsules (bounding, fastest).",
        ),
    ] = "hulls"
    floor: Annotated[
        float | None,
        typer.Option(
            "--floor",
            help="The robot stands on the plane z = Z of its base frame (m): the moving links keep above it.",
        ),
    ] = None
    clearance_margin: Annotated[
        float,
        typer.Option(
            "--clearance-margin", help="Bodies closer than M metres count as colliding (self and obstacles)."
        ),
    ] = 0.0
    no_floor: Annotated[
        bool, typer.Option("--no-floor", help="No mounting surface (robots loaded by name stand on z = 0).")
    ] = False

    @property
    def self_collision(self) -> bool:
        return not self.no_collision

    def obstacles_of(self, robot: Any, *, floor_default: bool = False) -> tuple[tuple[Any, ...], bool]:
        """The obstacles of ``--obstacles`` and ``--floor Z``; and whether the robot stands on its own base's
        plane (``floor_default``, a robot loaded by name, unless ``--no-floor``: added once the geometry says
        where its base's bottom is)."""
        from repik.constraints import HalfSpace

        if self.floor is not None:
            if self.no_floor:
                raise InvalidArgumentError("--no-floor", "give either --floor Z or --no-floor, not both")
            if not math.isfinite(self.floor):
                raise InvalidArgumentError("--floor", f"must be a finite height in metres, got {self.floor}")
            if not hasattr(robot, "pinocchio_joint_ids"):
                raise InvalidArgumentError("--floor", "applies to --urdf robots (a planar arm moves in its plane)")
        obstacles = load_obstacles(self.obstacles) if self.obstacles is not None else ()
        if self.floor is not None:
            return (*obstacles, HalfSpace.floor(self.floor)), False
        return obstacles, floor_default and not self.no_floor

    def build(self, robot: Any, *, floor_default: bool = False) -> list[Any]:
        """The constraint objects (joint limits are added by the library); errors name the option.
        ``floor_default``: the robot stands on ``z = 0`` unless ``--no-floor`` (so do robots loaded by name)."""
        from repik.robots.geometry import MissingGeometryError

        try:
            by_name = getattr(robot, "name", None) is not None  # repik.robots.load: it stands on its base plane
            return self._build(robot, *self.obstacles_of(robot, floor_default=floor_default or by_name))
        except MissingGeometryError as exc:
            raise InvalidArgumentError(self._missing_option, self._missing(exc)) from None
        except InvalidArgumentError as exc:
            option = exc.argument if exc.argument.startswith("--") else _OPTIONS.get(exc.argument, "--obstacles")
            raise InvalidArgumentError(option, exc.message) from None

    @property
    def _missing_option(self) -> str:
        return "--package-dir" if self.package_dir else "--urdf"

    def _missing(self, exc: Any) -> str:
        """A URDF's geometry that cannot be loaded: the mesh, and the ways out on this command line."""
        if self.no_collision:  # only the obstacles need the geometry
            return f"{exc.what}: give the folder that holds its package with --package-dir DIR (the obstacles need it)"
        return (
            f"{exc.what}: give the folder that holds its package with --package-dir DIR, or check no collisions with "
            "--no-collision-check"
        )

    def _build(self, robot: Any, obstacles: tuple[Any, ...], own_floor: bool = False) -> list[Any]:
        from repik.robots.geometry import SHAPES

        self_collision = self.self_collision
        margin = self.clearance_margin
        if not (math.isfinite(margin) and margin >= 0.0):
            raise InvalidArgumentError("--clearance-margin", f"must be a non-negative distance in metres, got {margin}")
        if self.collision_shapes not in SHAPES:
            raise InvalidArgumentError("shapes", f"expected one of {', '.join(SHAPES)}, got {self.collision_shapes!r}")
        urdf = hasattr(robot, "pinocchio_joint_ids")
        if not urdf:
            if self.package_dir or self.srdf is not None or self.collision_shapes != "hulls":
                given = "srdf" if self.srdf is not None else ("package_dir" if self.package_dir else "shapes")
                raise InvalidArgumentError(given, "applies to --urdf and --robot robots")
            out = [SelfCollision(robot, margin=margin)] if self_collision else []
            return out + ([Obstacles(robot, obstacles, margin=margin)] if obstacles else [])
        from repik.robots.geometry import CollisionGeometry

        if not self_collision and not obstacles and not own_floor:  # no geometry needed: a URDF without meshes runs
            for d in self.package_dir or ():
                if not d.is_dir():
                    raise InvalidArgumentError("package_dir", f"no folder at {d}")
            if self.srdf is not None and not self.srdf.is_file():
                raise InvalidArgumentError("srdf", f"no SRDF file at {self.srdf}")
            return []
        # a robot by name (--robot) brings its SRDF and mesh folder; --srdf and --package-dir come first
        srdf = self.srdf if self.srdf is not None else getattr(robot, "srdf_path", None)
        dirs = self.package_dir or ()
        geometry = CollisionGeometry(robot, package_dirs=dirs, srdf=srdf, shapes=self.collision_shapes)
        out: list[Any] = [SelfCollision(robot, geometry=geometry, margin=margin)] if self_collision else []
        if own_floor and geometry.available:  # the plane z = 0 of its base frame, or the base's bottom if lower
            from repik.constraints import HalfSpace

            bottom = geometry.base_bottom()
            obstacles = (*obstacles, HalfSpace.floor(min(0.0, bottom if bottom is not None else 0.0)))
        if obstacles:
            out.append(Obstacles(robot, obstacles, geometry=geometry, margin=margin))
        return out

    def inputs(self) -> dict[str, Any]:
        return {
            "obstacles": None if self.obstacles is None else str(self.obstacles),
            "package_dir": [str(p) for p in self.package_dir or ()],
            "srdf": None if self.srdf is None else str(self.srdf),
            "self_collision": self.self_collision,
            "collision_shapes": self.collision_shapes,
            "floor_z": self.floor,
            "clearance_margin_m": self.clearance_margin,
            "no_floor": self.no_floor,
        }
