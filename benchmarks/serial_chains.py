"""Serial chains from URDF: repik's compiled engine on example-robot-data's Panda, and pink in the same run.

The workload: example-robot-data's Panda, tip ``panda_link8``, ready pose q0 = (0, -45, 0, -135, 0, 90, 45) deg,
a circle of radius 0.1 m through the tip at q0 (centre 0.1 m along -x from it, normal z), 360 points.

* one tracker cycle: repik's augmented tracker (eq. 5, the linear family fitted at q0, the first pass of the
  algorithm) with every point to 1e-6 m (``tol=1e-6``) and to its default 1e-10; pink (``pin-pink``, a FrameTask on
  the tip's position and a PostureTask pulling to q0 with cost 1e-4, pink's default configuration and velocity
  limits, QP solver daqp, dt = 1) iterated at each point until the tip is within 1e-6 m of it;
* ``solve`` (the full algorithm of section 4, one entry, q0), ``solve_many`` on B = 256 random entries on the
  self-motion manifold of x(0), the ``repik search`` command with its defaults (warm: kernels in the cache);
* the pose task (m = 6, the orientation of the tip at q0 held), the same figures;
* a second process's first call (kernels loaded from the on-disk cache), and the cold compile time (a process
  with an empty cache folder).

Run alone (``python benchmarks/serial_chains.py``) or from ``benchmarks/run.py``.
"""

from __future__ import annotations

import importlib.metadata
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from repik import Circle3D, UrdfArm, fit_augmentation, solve, solve_many, track_augmented
from repik.entry import random_entries

Q0_DEG = (0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0)
RADIUS = 0.1
POINTS = 360
POINT_TOL = 1e-6


def panda_urdf() -> Path | None:
    """example-robot-data's Panda URDF, or ``None`` when the package is not installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf")))
    return path if path.is_file() else None


def workload(task: str = "position") -> tuple[UrdfArm, np.ndarray, Circle3D]:
    path = panda_urdf()
    if path is None:
        raise RuntimeError("example-robot-data is not installed: pip install 'repik[bench]'")
    arm = UrdfArm(path, "panda_link8", task=task)  # type: ignore[arg-type]
    q0 = np.deg2rad(Q0_DEG)
    T = arm.frame_pose(q0)
    loop = Circle3D(
        center=tuple(T[:3, 3] - np.array([RADIUS, 0.0, 0.0])),
        normal=(0.0, 0.0, 1.0),
        radius=RADIUS,
        orientation=T[:3, :3] if task == "pose" else None,
    )
    return arm, q0, loop


#: CPU seconds (all threads of this process) of the last best_time's best run: on a machine shared with other
#: work, wall time over CPU time shows how much of the cores the run had
LAST_CPU = [0.0]


def best_time(fn: Any, repeat: int) -> tuple[float, Any]:
    """Best wall time of ``repeat`` runs of ``fn()`` and its result; its CPU time in ``LAST_CPU[0]``."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if wall < best:
            best, LAST_CPU[0] = wall, cpu
    return best, out


def repik_cycle(arm: UrdfArm, q0: np.ndarray, loop: Circle3D, tol: float, repeat: int = 5) -> dict[str, Any]:
    aug, _ = fit_augmentation(arm, q0[None, :], "linear")  # Step 1-4 of section 4: A_1 = {q_init}
    t, r = best_time(lambda: track_augmented(arm, loop, q0, aug, points=POINTS, tol=tol), repeat)
    return {
        "seconds": t,
        "cpu_seconds": LAST_CPU[0],
        "status": str(r.status),
        "length_deg": float(np.rad2deg(r.length)),
        "closure_deg": float(r.closure_deg),
        "max_error_m": float(r.max_tracking_error),
    }


def pink_cycle(arm: UrdfArm, q0: np.ndarray, loop: Circle3D, repeat: int = 3) -> dict[str, Any]:
    """pink on the same points: at each point, differential IK steps until the tip is within 1e-6 m."""
    import pink
    from pink.tasks import FrameTask, PostureTask

    model = arm.model
    x = np.asarray(loop(np.linspace(0.0, 1.0, POINTS + 1)))[:, :3]
    q_start = arm.to_pinocchio(q0)
    cols = [model.joints[j].idx_q for j in arm.pinocchio_joint_ids]

    def run() -> dict[str, Any]:
        configuration = pink.Configuration(model, model.createData(), q_start.copy())
        frame = FrameTask("panda_link8", position_cost=1.0, orientation_cost=0.0)
        posture = PostureTask(cost=1e-4)
        posture.set_target(q_start)
        tasks = [frame, posture]
        target = configuration.get_transform_frame_to_world("panda_link8").copy()

        def aim(k: int) -> None:
            target.translation = x[k]
            frame.set_target(target)

        def error(k: int) -> float:
            return float(np.linalg.norm(configuration.get_transform_frame_to_world("panda_link8").translation - x[k]))

        def step() -> None:
            configuration.integrate_inplace(pink.solve_ik(configuration, tasks, 1.0, solver="daqp"), 1.0)

        path, worst, steps = track_points(aim, error, step, lambda: configuration.q[cols].copy(), POINTS, POINT_TOL)
        qp = np.array(path)
        return {
            "length_deg": float(np.rad2deg(np.linalg.norm(np.diff(qp, axis=0), axis=-1).sum())),
            "closure_deg": float(np.rad2deg(np.max(np.abs(qp[-1] - qp[0])))),
            "max_error_m": worst,
            "qp_solves": steps,
        }

    t, out = best_time(run, repeat)
    out["seconds"] = t
    out["cpu_seconds"] = LAST_CPU[0]
    return out


def track_points(
    aim: Any, error: Any, step: Any, state: Any, count: int, tol: float, max_steps: int = 200
) -> tuple[list[Any], float, int]:
    """A differential-IK peer on the points 1..``count``: at each, ``aim(k)`` sets the target, then ``step()``
    until ``error(k) < tol`` (at most ``max_steps``). Returns the states (``state()`` at the start and after each
    point), the largest final error and the steps taken."""
    path = [state()]
    worst = 0.0
    steps = 0
    for k in range(1, count + 1):
        aim(k)
        for _ in range(max_steps):
            err = error(k)
            if err < tol:
                break
            step()
            steps += 1
        worst = max(worst, err)
        path.append(state())
    return path, worst, steps


def versions(extra: tuple[str, ...] = ()) -> dict[str, str]:
    out = {}
    for dist in ("pin-pink", "daqp", "pin", "example-robot-data", "numba", "numpy", *extra):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def manifold_entries(arm: UrdfArm, loop: Circle3D, count: int) -> np.ndarray:
    """``count`` entries on the self-motion manifold of x(0) inside the joint limits (the runs check them):
    random draws projected onto x(0), those inside the limits kept, seeds 0, 1, ... until there are enough."""
    kept: list[np.ndarray] = []
    seed = 0
    while sum(len(k) for k in kept) < count:
        q = random_entries(arm, loop(0.0), samples=4 * count, seed=seed).q
        kept.append(q[arm.within_limits(q)])
        seed += 1
    return np.concatenate(kept)[:count]


def search_seconds(task: str) -> tuple[float, str]:
    """``repik search`` with its defaults on the workload, in a fresh process, kernels already cached."""
    arm, _, loop = workload(task)
    c = loop.center
    circle = f"{c[0]:.6f},{c[1]:.6f},{c[2]:.6f},0,0,1,{RADIUS}"
    cli = "import sys; from repik.cli import main; sys.argv[0] = 'repik'; sys.exit(main())"
    cmd = [sys.executable, "-c", cli, "search", "--urdf", str(arm.path), "--tip", "panda_link8"]
    cmd += ["--circle3d", circle]
    if task == "pose":
        rpy = np.rad2deg(_rpy(arm.frame_pose(np.deg2rad(Q0_DEG))[:3, :3]))
        cmd += ["--task", "pose", "--rpy", ",".join(f"{v:.9f}" for v in rpy)]
    t0 = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(cmd, capture_output=True, text=True, env=os.environ.copy())
    seconds = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    LAST_CPU[0] = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    last = (proc.stdout.strip().splitlines() or [proc.stderr.strip()])[-1] if proc.returncode == 0 else proc.stderr
    return seconds, last.strip()[:100]


def _rpy(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_euler("xyz")


_FIRST_CALL = """
import time
t0 = time.perf_counter()
import numpy as np
import sys
sys.path.insert(0, {bench!r})
from serial_chains import workload
from repik import solve
arm, q0, loop = workload()
t1 = time.perf_counter()
solve(arm, loop, q0)
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def first_call_seconds(cache_dir: str | None) -> tuple[float, float]:
    """(import and set-up, first ``solve``) in a new process; ``cache_dir``: an empty folder for a cold compile."""
    env = os.environ.copy()
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    code = _FIRST_CALL.format(bench=str(Path(__file__).parent))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    a, b = out.stdout.split()[-2:]
    return float(a), float(b)


def run(*, quick: bool = False, cold: bool = True) -> dict[str, Any]:
    """Every figure of the serial-chains table, as a dict (seconds, loops/s, lengths in degrees)."""
    rec: dict[str, Any] = {"versions": versions(), "load_average_before": os.getloadavg()[0]}
    for task in ("position", "pose"):
        arm, q0, loop = workload(task)
        solve(arm, loop, q0, points=36)  # load (or compile) the kernels outside the timed rows
        row: dict[str, Any] = {}
        row["repik_cycle_tol1e-6"] = repik_cycle(arm, q0, loop, POINT_TOL)
        row["repik_cycle_tol1e-10"] = repik_cycle(arm, q0, loop, 1e-10)
        if task == "position":
            row["pink_cycle"] = pink_cycle(arm, q0, loop, repeat=1 if quick else 3)
        t, s = best_time(lambda arm=arm, q0=q0, loop=loop: solve(arm, loop, q0), 3)
        row["solve"] = {
            "seconds": t,
            "cpu_seconds": LAST_CPU[0],
            "status": s.status,
            "length_deg": s.length_deg,
            "iterations": s.iterations,
        }
        B = 32 if quick else 256
        q = manifold_entries(arm, loop, B)
        t, res = best_time(lambda arm=arm, q=q, loop=loop: solve_many(arm, loop, q), 1)
        row["solve_many"] = {
            "B": len(q),
            "seconds": t,
            "cpu_seconds": LAST_CPU[0],
            "loops_per_s": len(q) / t,
            "closed": int(res.ok.sum()),
        }
        if not quick:
            search_seconds(task)  # warm: the first run may still load the CLI's kernels
            t, last = search_seconds(task)
            row["search"] = {"seconds": t, "cpu_seconds": LAST_CPU[0], "last_line": last}
        rec[task] = row
    rec["second_process"] = dict(zip(("import_s", "first_solve_s"), first_call_seconds(None), strict=True))
    rec["load_average_after"] = os.getloadavg()[0]
    if cold:
        with tempfile.TemporaryDirectory(prefix="repik-cold-") as tmp:
            rec["cold_process"] = dict(zip(("import_s", "first_solve_s"), first_call_seconds(tmp), strict=True))
    return rec


def print_table(rec: dict[str, Any], console: Any) -> None:
    from rich.table import Table

    pos, pose = rec["position"], rec["pose"]
    pink = pos["pink_cycle"]
    table = Table(title="serial chains: example-robot-data Panda, tip panda_link8, circle r = 0.1 m, 360 points")
    for col in ("figure", "position (m = 3)", "pose (m = 6)", "target"):
        table.add_column(col, justify="right" if col != "figure" else "left")

    def cyc(row: dict[str, Any], key: str) -> str:
        c = row[key]
        return (
            f"{c['seconds'] * 1e3:.1f} ms (cpu {c['cpu_seconds'] * 1e3:.1f}), {c['length_deg']:.2f} deg, "
            f"closure {c['closure_deg']:.1e} deg"
        )

    ratio = pink["seconds"] / pos["repik_cycle_tol1e-6"]["seconds"]
    table.add_row(
        "repik cycle, each point to 1e-6 m", cyc(pos, "repik_cycle_tol1e-6"), cyc(pose, "repik_cycle_tol1e-6"), ""
    )
    table.add_row(
        "repik cycle, to 1e-10 (default)", cyc(pos, "repik_cycle_tol1e-10"), cyc(pose, "repik_cycle_tol1e-10"), ""
    )
    table.add_row(
        f"pink cycle (daqp {rec['versions']['daqp']}), to 1e-6 m",
        f"{pink['seconds'] * 1e3:.0f} ms (cpu {pink['cpu_seconds'] * 1e3:.0f}), {pink['length_deg']:.2f} deg, "
        f"closure {pink['closure_deg']:.1e} deg",
        "-",
        "",
    )
    cpu_ratio = pink["cpu_seconds"] / max(pos["repik_cycle_tol1e-6"]["cpu_seconds"], 1e-9)
    table.add_row("repik vs pink, one cycle", f"{ratio:.0f}x faster (cpu {cpu_ratio:.0f}x)", "-", ">= 20x")
    table.add_row(
        "solve (full algorithm, one entry)",
        *(f"{r['solve']['seconds'] * 1e3:.0f} ms (cpu {r['solve']['cpu_seconds'] * 1e3:.0f})" for r in (pos, pose)),
        "<= 50 ms",
    )
    table.add_row(
        f"solve_many, B = {pos['solve_many']['B']} manifold entries",
        *(
            f"{r['solve_many']['loops_per_s']:.0f} loops/s, cpu {r['solve_many']['cpu_seconds']:.2f} s "
            f"({r['solve_many']['closed']} closed)"
            for r in (pos, pose)
        ),
        ">= 200 loops/s",
    )
    if "search" in pos:
        table.add_row(
            "repik search, defaults, warm",
            *(f"{r['search']['seconds']:.1f} s (cpu {r['search']['cpu_seconds']:.1f} s)" for r in (pos, pose)),
            "<= 10 s",
        )
    sp = rec["second_process"]
    table.add_row(
        "second process: import + set-up, first solve",
        f"{sp['import_s']:.1f} s + {sp['first_solve_s']:.2f} s",
        "",
        "<= 3 s",
    )
    if "cold_process" in rec:
        cp = rec["cold_process"]
        table.add_row(
            "cold process (empty cache): compile",
            f"{cp['import_s']:.1f} s + {cp['first_solve_s']:.1f} s",
            "",
            "printed",
        )
    console.print(table)
    console.print(
        f"load average (1 min) {rec['load_average_before']:.1f} before, {rec['load_average_after']:.1f} after, "
        f"{os.cpu_count()} cores: wall times above the cpu times mean the cores were shared with other work"
    )
    v = rec["versions"]
    console.print("versions: " + ", ".join(f"{k} {val}" for k, val in v.items()))  # fmt: skip


def main() -> int:
    from rich.console import Console

    if panda_urdf() is None:
        print("serial chains: example-robot-data is not installed (pip install 'repik[bench]'); skipped")
        return 0
    rec = run(quick="--quick" in sys.argv, cold="--no-cold" not in sys.argv)
    print_table(rec, Console(width=160))
    return 0


if __name__ == "__main__":
    sys.exit(main())
