"""The whole motion planned and exported (``make bench`` calls :func:`motion_benchmark`; ``python
benchmarks/motion.py`` runs it alone). Target: at most 3 s warm.

Workload: example-robot-data's Franka Panda (tip ``panda_link8``), its SRDF's disabled pairs and its ready state
as home; the entry 20, 15, 0, 20, 0, -10, 0 degrees from home; a circle of radius 0.1 m through the entry's flange
(normal z), 360 steps, solved with the self-collision check. Timed (best of ``repeat`` after one warm-up run):
``plan_motion`` (home -> entry -> 5 cycles -> home under the URDF's velocity limits and Franka's acceleration
limits, 1000 toppra steps, the approach checked for self-collision), the goal YAML at 100 Hz and the MCAP bag.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

OFFSET_DEG = np.array([20.0, 15.0, 0.0, 20.0, 0.0, -10.0, 0.0])


def motion_benchmark(console: Any, *, repeat: int = 5) -> dict[str, Any]:
    """Print one row and return its numbers (an empty dict when example-robot-data is missing)."""
    from repik import InvalidArgumentError, solve
    from repik.constraints import SelfCollision
    from repik.export import write_bag, write_ros2_goal
    from repik.loops import Circle3D
    from repik.robots import UrdfArm
    from repik.robots.geometry import CollisionGeometry, example_robot_data
    from repik.robots.rates import KNOWN_RATES, srdf_ready_configuration
    from repik.trajectory import plan_motion

    try:
        urdf, srdf, _ = example_robot_data("panda")
    except InvalidArgumentError as exc:
        console.print(f"motion: skipped ({exc.message})")
        return {}
    arm = UrdfArm(urdf, "panda_link8")
    constraints = [SelfCollision(arm, geometry=CollisionGeometry(arm, srdf=srdf))]
    home = srdf_ready_configuration(srdf, arm.joint_names)
    entry = home + np.deg2rad(OFFSET_DEG)
    u = Circle3D((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.1).start_direction
    loop = Circle3D(arm.fk(entry) - 0.1 * u, (0.0, 0.0, 1.0), 0.1)
    res = solve(arm, loop, entry, points=360, constraints=constraints)
    amax = KNOWN_RATES["panda"].acceleration_limits()
    folder = Path(tempfile.mkdtemp(prefix="repik-bench-motion-"))

    def run(k: int) -> Any:
        motion = plan_motion(arm, res, loop=loop, cycles=5, home=home, constraints=constraints, amax=amax)
        write_ros2_goal(motion, folder / f"goal{k}.yaml", rate=100.0)
        write_bag(motion, folder / f"bag{k}", rate=100.0)
        return motion

    try:
        run(0)  # warm-up
        best, motion = np.inf, None
        for k in range(1, repeat + 1):
            t0 = time.perf_counter()
            motion = run(k)
            best = min(best, time.perf_counter() - t0)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    assert motion is not None and motion.ok, getattr(motion, "reason", "")
    console.print(
        f"motion: 5-cycle Panda motion (home -> entry -> 5 cycles -> home, {motion.duration:.2f} s long, cycle "
        f"{motion.cycle_time_s:.4f} s) planned and exported (goal YAML + MCAP bag, 100 Hz): {best:.2f} s warm "
        f"(best of {repeat}; target <= 3 s)"
    )
    return {"seconds": best, "duration_s": motion.duration, "cycle_time_s": motion.cycle_time_s, "target_s": 3.0}


if __name__ == "__main__":
    from rich.console import Console

    sys.exit(0 if motion_benchmark(Console(width=140)) is not None else 1)
