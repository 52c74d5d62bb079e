"""The constraint options of the commands that track (``solve``, ``search``, ``optimal``, ``compare``):
``--obstacles FILE.toml``, ``--package-dir DIR`` (where a URDF's meshes are), ``--srdf FILE`` (disabled pairs).
A robot by name (``--robot``) takes its own SRDF and mesh folder unless ``--srdf`` / ``--package-dir`` say
otherwise.

For a URDF arm the collision geometry of the URDF is always loaded (self-collision is checked when it has
any; a planar chain without any keeps the segment test of its links; otherwise the output says that
self-collision was not checked); a planar arm (``--arm``) has the segment test and meets ``[[circle]]``
obstacles.
"""

from __future__ import annotations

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

    @property
    def self_collision(self) -> bool:
        return not self.no_collision

    def build(self, robot: Any) -> list[Any]:
        """The constraint objects (joint limits are added by the library); errors name the option."""
        try:
            return self._build(robot, self_collision=self.self_collision)
        except InvalidArgumentError as exc:
            raise InvalidArgumentError(_OPTIONS.get(exc.argument, "--obstacles"), exc.message) from None

    def _build(self, robot: Any, *, self_collision: bool) -> list[Any]:
        from repik.robots.geometry import SHAPES

        if self.collision_shapes not in SHAPES:
            raise InvalidArgumentError("shapes", f"expected one of {', '.join(SHAPES)}, got {self.collision_shapes!r}")
        obstacles = load_obstacles(self.obstacles) if self.obstacles is not None else ()
        urdf = hasattr(robot, "pinocchio_joint_ids")
        if not urdf:
            if self.package_dir or self.srdf is not None or self.collision_shapes != "hulls":
                given = "srdf" if self.srdf is not None else ("package_dir" if self.package_dir else "shapes")
                raise InvalidArgumentError(given, "applies to --urdf and --robot robots")
            out = [SelfCollision(robot)] if self_collision else []
            return out + ([Obstacles(robot, obstacles)] if obstacles else [])
        from repik.robots.geometry import CollisionGeometry

        # a robot by name (--robot) brings its SRDF and mesh folder; --srdf and --package-dir come first
        srdf = self.srdf if self.srdf is not None else getattr(robot, "srdf_path", None)
        dirs = self.package_dir or ()
        geometry = CollisionGeometry(robot, package_dirs=dirs, srdf=srdf, shapes=self.collision_shapes)
        out: list[Any] = [SelfCollision(robot, geometry=geometry)] if self_collision else []
        if obstacles:
            out.append(Obstacles(robot, obstacles, geometry=geometry))
        return out

    def inputs(self) -> dict[str, Any]:
        return {
            "obstacles": None if self.obstacles is None else str(self.obstacles),
            "package_dir": [str(p) for p in self.package_dir or ()],
            "srdf": None if self.srdf is None else str(self.srdf),
            "self_collision": self.self_collision,
            "collision_shapes": self.collision_shapes,
        }
