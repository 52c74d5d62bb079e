"""Cost of the collision check along a loop against the cost of tracking it (``make bench`` calls
:func:`collision_benchmark`; ``python benchmarks/collision.py`` runs it alone).

Workload: example-robot-data's Franka Panda (tip ``panda_hand_tcp``, its SRDF's disabled pairs), the circle of the
docs/URDF.md example (centre (0.307, -0.15, 0.437) m, normal x, radius 0.15 m, 360 steps) from the ready pose, and
the example's obstacles (a table and a post). Timed: the pseudo-inverse tracker (eq. 4), one cycle of the augmented
tracker (eq. 5, the linear family fitted at the ready pose: the algorithm's first pass) and the full algorithm of
section 4 on that loop, and the self-collision plus obstacle check of the 361 configurations the pseudo-inverse
tracker returns, on convex hulls of the meshes (what repik uses by default), on the bounding capsules alone (the
simplified geometry, ``shapes="capsules"``: no coal query) and on the meshes themselves (for comparison). The
check's broad phase (bounding capsules, motion and separation bounds, see ``repik.constraints.bounded``) leaves
a count of exact coal queries, printed against the number of (sample, pair) cells.
"""

from __future__ import annotations

import itertools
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


def collision_benchmark(console: Any, *, repeat: int = 100) -> dict[str, Any]:
    """Print one table and return its numbers (an empty dict when example-robot-data is missing)."""
    from rich.table import Table

    import repik.constraints.bounded as bounded
    from repik import InvalidArgumentError, solve, track_augmented, track_pinv
    from repik.augmentation import fit_augmentation
    from repik.constraints import Obstacles, SelfCollision, check_all, load_obstacles
    from repik.loops import Circle3D
    from repik.robots import UrdfArm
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
    meshes = CollisionGeometry(arm, srdf=srdf, shapes="meshes")
    capsules = CollisionGeometry(arm, srdf=srdf, shapes="capsules")
    tr = track_pinv(arm, loop, READY)
    aug, _ = fit_augmentation(arm, READY[None, :], "linear")
    track_augmented(arm, loop, READY, aug)  # compiled kernels loaded
    t_solve, _ = _best(lambda: solve(arm, loop, READY, constraints=[]), 1)
    t_fit, _ = _best(lambda: CollisionGeometry(arm, srdf=srdf).capsules, 1)
    names = ("convex hulls", "capsules", "meshes")
    checks = {name: [SelfCollision(arm, geometry=g), Obstacles(arm, obstacles, geometry=g)]
              for name, g in zip(names, (hulls, capsules, meshes), strict=True)}  # fmt: skip
    for cons in checks.values():
        check_all(cons, tr.path)  # capsules fitted, kernels loaded
    # the two checks of one path share its sweep of placements (kept for the next call on the same path):
    # alternating the path and its reverse times a fresh sweep every run; each check takes turns with the two
    # trackers (as in a search, which tracks a loop, checks it, tracks the next), so that the figures of a row are
    # the best of the same minutes of the machine
    paths = itertools.cycle([tr.path, np.ascontiguousarray(tr.path[::-1])])
    rows = []
    for name, cons in checks.items():
        runs = {"pinv": lambda: track_pinv(arm, loop, READY), "cycle": lambda: track_augmented(arm, loop, READY, aug),
                "check": lambda cons=cons: check_all(cons, next(paths))}  # fmt: skip
        best = dict.fromkeys(runs, np.inf)
        for _ in range(repeat):
            for key, run in runs.items():
                best[key] = min(best[key], _best(run, 1)[0])
        geo = cons[0].geometry
        v = check_all(cons, tr.path)
        pairs = len(geo.self_pairs) + len(cons[1].pairs)
        queries = _count_queries(bounded, lambda cons=cons: check_all(cons, tr.path))
        rows.append({"geometry": name, "check_s": best["check"], "pinv_s": best["pinv"], "cycle_s": best["cycle"],
                     "pairs": pairs, "status": str(v.status), "min_clearance_m": float(v.min_clearance),
                     "exact_queries": queries, "cells": pairs * tr.path.shape[0]})  # fmt: skip
    table = Table(title="collision check along a 360-step loop, Panda with its collision geometry (docs/URDF.md)")
    for col in ("geometry", "pairs", "exact queries / cells", "check (ms)", "pinv tracking (ms)",
                "augmented cycle (ms)", "check / pinv", "check / cycle", "check / algorithm", "status",
                "min clearance (m)"):  # fmt: skip
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(
            r["geometry"], str(r["pairs"]), f"{r['exact_queries']} / {r['cells']}", f"{1e3 * r['check_s']:.2f}",
            f"{1e3 * r['pinv_s']:.2f}", f"{1e3 * r['cycle_s']:.2f}", f"{r['check_s'] / r['pinv_s']:.2f}",
            f"{r['check_s'] / r['cycle_s']:.2f}", f"{r['check_s'] / t_solve:.3f}", r["status"],
            f"{r['min_clearance_m']:.4f}",
        )  # fmt: skip
    console.print(table)
    console.print(
        f"geometry built once in {1e3 * t_build:.0f} ms, its capsules fitted once in {1e3 * t_fit:.0f} ms; the "
        f"full algorithm of section 4 on the same loop {t_solve:.3f} s; best of {repeat} runs"
    )
    return {"geometry_build_s": t_build, "capsule_fit_s": t_fit, "algorithm_s": t_solve, "checks": rows}


def _count_queries(bounded: Any, run: Any) -> int:
    """The exact distance queries one run of ``run`` makes."""
    made = []
    original = bounded.ExactDistances.__init__

    def init(self: Any, *args: Any, **kwargs: Any) -> None:
        original(self, *args, **kwargs)
        made.append(self)

    bounded.ExactDistances.__init__ = init
    try:
        run()
    finally:
        bounded.ExactDistances.__init__ = original
    return sum(e.queries for e in made)


if __name__ == "__main__":
    from rich.console import Console

    collision_benchmark(Console(width=160))
    sys.exit(0)
