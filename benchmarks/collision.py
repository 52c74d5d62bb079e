"""Cost of the collision check along a loop against the cost of tracking it (``make bench`` calls
:func:`collision_benchmark`; ``python benchmarks/collision.py`` runs it alone).

Workload: example-robot-data's Franka Panda (tip ``panda_hand_tcp``, its SRDF's disabled pairs), the circle of
the docs/URDF.md example (centre (0.307, -0.15, 0.437) m, normal x, radius 0.15 m, 360 steps) from the ready
pose, and the example's obstacles (a table and a post). Timed: the pseudo-inverse tracker (eq. 4) and the full
algorithm of section 4 on that loop, and the self-collision plus obstacle check of the 361 configurations it
returns, on convex hulls of the meshes (what repik uses) and on the meshes themselves (for comparison).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "panda-table-post.toml"
READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


def _best(fn: Any, repeat: int) -> tuple[float, Any]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def collision_benchmark(console: Any, *, repeat: int = 3) -> dict[str, Any]:
    """Print one table and return its numbers (an empty dict when example-robot-data is missing)."""
    from rich.table import Table

    from repik import Circle3D, InvalidArgumentError, UrdfArm, solve, track_pinv
    from repik.constraints import Obstacles, SelfCollision, check_all, load_obstacles
    from repik.robots.geometry import CollisionGeometry, example_robot_data

    try:
        urdf, srdf, _ = example_robot_data("panda")
    except InvalidArgumentError as exc:
        console.print(f"collision check: skipped ({exc.message})")
        return {}
    arm = UrdfArm(urdf, "panda_hand_tcp")
    loop = Circle3D((0.307, -0.15, 0.437), (1.0, 0.0, 0.0), 0.15)
    obstacles = load_obstacles(EXAMPLE)
    t_build, hulls = _best(lambda: CollisionGeometry(arm, srdf=srdf), repeat)
    meshes = CollisionGeometry(arm, srdf=srdf, convex=False)
    t_pinv, tr = _best(lambda: track_pinv(arm, loop, READY), repeat)
    t_solve, _ = _best(lambda: solve(arm, loop, READY, constraints=[]), 1)
    rows = []
    for name, geo in (("convex hulls", hulls), ("meshes", meshes)):
        cons = [SelfCollision(arm, geometry=geo), Obstacles(arm, obstacles, geometry=geo)]
        t_check, v = _best(lambda cons=cons: check_all(cons, tr.path), repeat)
        pairs = len(geo.self_pairs) + len(cons[1].pairs)
        rows.append({"geometry": name, "check_s": t_check, "pairs": pairs, "status": str(v.status),
                     "min_clearance_m": float(v.min_clearance)})  # fmt: skip
    table = Table(title="collision check along a 360-step loop, Panda with its collision geometry (docs/URDF.md)")
    for col in ("geometry", "pairs", "check (ms)", "pinv tracking (ms)", "check / pinv", "check / algorithm",
                "status", "min clearance (m)"):  # fmt: skip
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(
            r["geometry"], str(r["pairs"]), f"{1e3 * r['check_s']:.1f}", f"{1e3 * t_pinv:.0f}",
            f"{r['check_s'] / t_pinv:.3f}", f"{r['check_s'] / t_solve:.4f}", r["status"], f"{r['min_clearance_m']:.4f}",
        )  # fmt: skip
    console.print(table)
    console.print(
        f"geometry built once in {1e3 * t_build:.0f} ms; the full algorithm of section 4 on the same loop "
        f"{t_solve:.2f} s; best of {repeat} runs"
    )
    return {"geometry_build_s": t_build, "pinv_s": t_pinv, "algorithm_s": t_solve, "checks": rows}


if __name__ == "__main__":
    from rich.console import Console

    collision_benchmark(Console(width=140))
    sys.exit(0)
