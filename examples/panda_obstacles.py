"""The Panda tracing a circle above a table, beside a post: the loop from the ready pose collides, the entry
search finds collision-free loops (docs/URDF.md shows the same with the command line).

Needs example-robot-data (its Panda with collision meshes and SRDF): ``pip install example-robot-data``.
Run: ``python examples/panda_obstacles.py`` (about a minute).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from repik import solve
from repik.constraints import Obstacles, SelfCollision, load_obstacles
from repik.entry import search
from repik.loops import Circle3D
from repik.robots import UrdfArm
from repik.robots.geometry import CollisionGeometry, example_robot_data

HERE = Path(__file__).resolve().parent
READY = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])


def main() -> None:
    urdf, srdf, _ = example_robot_data("panda")
    arm = UrdfArm(urdf, "panda_hand_tcp")
    geometry = CollisionGeometry(arm, srdf=srdf)  # built once, shared by both constraints
    constraints = [
        SelfCollision(arm, geometry=geometry),
        Obstacles(arm, load_obstacles(HERE / "panda-table-post.toml"), geometry=geometry),
    ]
    # a vertical circle of radius 0.15 m in front of the robot, starting at the ready pose's tool point
    loop = Circle3D((0.307, -0.15, 0.437), (1.0, 0.0, 0.0), 0.15)
    ready = solve(arm, loop, READY, constraints=constraints)
    print(f"from the ready pose: {ready.status}: {ready.reason}")
    print(f"  loop length {ready.length_deg:.2f} deg, min clearance {ready.track.min_clearance_m:.4f} m")
    found = search(arm, loop, samples=40, seed=0, refine=0, constraints=constraints)
    print(f"search: {found.message}; rejected {found.rejected}")
    if found.best is not None:
        best = found.best
        q_deg = np.round(np.rad2deg(best.q_init), 2).tolist()
        print(f"  shortest collision-free loop {best.length_deg:.2f} deg from q_init {q_deg} deg")
        print(f"  min clearance {best.track.min_clearance_m:.4f} m")


if __name__ == "__main__":
    main()
