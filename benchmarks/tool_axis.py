"""A tool-axis task on a 6-axis arm: repik's compiled engine against pink and mink on the same points, same run.

The workload: example-robot-data's UR5 (``ur5_robot.urdf``, tip ``tool0``) holding a bent tool: the tool centre
point 0.2 m beyond ``tool0`` along its z axis, tilted 45 deg about its x axis (``tcp = (0, 0, 0.2, pi/4, 0, 0)``).
The task is the TCP's position and the direction of its z axis, the spin about that axis free (m = 5, r = 1). The
loop: a horizontal circle of radius 0.1 m through the TCP at q0 = (0, -90, 90, -90, -90, 0) deg (centre 0.1 m
along -x from it), the tool axis held at its direction at q0, 360 points.

* repik: the augmented tracker (eq. 5, the linear family fitted at q0: the first pass of the algorithm), each
  point to 1e-6 (the Newton residual, TCP position in metres and the axis as ``sin`` of its angle) and to the
  default 1e-10; cycle after cycle, each starting where the last ended;
* pink (``pin-pink``): a FrameTask on the TCP frame (added to a Pinocchio model of the UR5 as an operational frame)
  whose orientation cost in the frame's own axes is (1, 1, 0): the spin about the tool axis costs nothing; a
  PostureTask pulling to q0 (cost 1e-4); QP solver daqp, dt = 1, pink's default limits; at each point iterated
  until the same residual is below 1e-6, and (two cycles, ~15 s each) below 1e-10 as repik's default: its
  closure stays about 2e-9 deg at either tolerance (where the posture task settles), its QP iterations grow
  a hundredfold;
* mink, where it installs: a FrameTask on the TCP site (position only), an AxisAlignTask aligning the site's z
  axis with the target direction, a PostureTask to q0 (cost 1e-4), daqp, dt = 1, mink's default limits; the same
  stopping test. The MuJoCo model is the same URDF (geometry left out: only the kinematics matter here) with the
  TCP as a site of ``tool0``.

For each: time per cycle (the best cycle of ten consecutive ones, and its CPU time) and the closure after 1 and 10
cycles, ``max_i |q_i after N cycles - q0_i|`` in degrees. A second table compares the compiled engine's tool-axis
cycle with the position task's (``Position()`` on the same TCP, same circle, r = 3), pair by pair.

Run alone (``python benchmarks/tool_axis.py``) or from ``benchmarks/run.py``.
"""

from __future__ import annotations

import importlib.metadata
import os
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from repik import track_augmented
from repik.augmentation import fit_augmentation
from repik.loops import Circle3D, sample_loop
from repik.robots import UrdfArm
from repik.tasks import Position, Task, ToolAxis
from serial_chains import LAST_CPU, best_time, track_points, versions

Q0_DEG = (0.0, -90.0, 90.0, -90.0, -90.0, 0.0)
TCP = (0.0, 0.0, 0.2, np.pi / 4, 0.0, 0.0)
RADIUS = 0.1
POINTS = 360
POINT_TOL = 1e-6
#: cycles of pink with each point to 1e-10 (the closure after the first and the second)
PINK_TIGHT_CYCLES = 2
CYCLES = 10
TIP = "tool0"


def ur5_urdf() -> Path | None:
    """example-robot-data's UR5 URDF, or ``None`` when the package is not installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    share = "cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    path = Path(str(dist.locate_file(share)))
    return path if path.is_file() else None


def workload(task: Task | None = None, points: int = POINTS) -> tuple[UrdfArm, np.ndarray, Circle3D, np.ndarray]:
    """The arm, q0, the loop and its samples ``(points + 1, 6)``: TCP position and the held tool-axis direction."""
    path = ur5_urdf()
    if path is None:
        raise RuntimeError("example-robot-data is not installed: pip install 'repik[bench]'")
    arm = UrdfArm(path, TIP, task=task if task is not None else ToolAxis("z"), tcp=TCP)
    q0 = np.deg2rad(Q0_DEG)
    T = arm.frame_pose(q0)
    loop = Circle3D(center=tuple(T[:3, 3] - np.array([RADIUS, 0.0, 0.0])), normal=(0.0, 0.0, 1.0), radius=RADIUS)
    x = sample_loop(loop, points)[:, :3]  # the last sample exactly the first, as the trackers take them
    targets = np.hstack([x, np.repeat(T[None, :3, 2], len(x), axis=0)])
    return arm, q0, loop, targets


def closure_deg(q: np.ndarray, q0: np.ndarray) -> float:
    return float(np.rad2deg(np.max(np.abs(q - q0))))


def residual(p: np.ndarray, z: np.ndarray, target: np.ndarray) -> float:
    """The stopping test shared by the peers: ``sqrt(|p - x|^2 + sin^2(angle(z, t)))`` (repik's residual norm)."""
    return float(np.sqrt(np.sum((p - target[:3]) ** 2) + np.sum(np.cross(z, target[3:]) ** 2)))


def cycles_row(one_cycle: Any, q0: np.ndarray, cycles: int) -> dict[str, Any]:
    """``cycles`` consecutive cycles of ``one_cycle(q) -> (q_end, info)``, each timed: the best cycle's wall and
    CPU time, the median, the closure after the first and the last, the first cycle's info."""
    q = q0.copy()
    walls, cpus, closures, first = [], [], [], {}
    for c in range(cycles):
        t0, c0 = time.perf_counter(), time.process_time()
        q, info = one_cycle(q)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        closures.append(closure_deg(q, q0))
        if c == 0:
            first = info
    best = int(np.argmin(walls))
    return {
        "seconds": walls[best],
        "cpu_seconds": cpus[best],
        "median_seconds": float(np.median(walls)),
        "closure_1_deg": closures[0],
        f"closure_{cycles}_deg": closures[-1],
        "cycles": cycles,
        **first,
    }


def repik_row(arm: UrdfArm, q0: np.ndarray, loop: Circle3D, tol: float, cycles: int, points: int) -> dict[str, Any]:
    aug, _ = fit_augmentation(arm, q0[None, :], "linear")  # Step 1-4 of section 4: A_1 = {q_init}

    def one(q: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        r = track_augmented(arm, loop, q, aug, points=points, tol=tol)
        info = {"status": str(r.status), "length_deg": float(r.length_deg), "max_error": float(r.max_tracking_error)}
        return np.asarray(r.path)[-1], info

    return cycles_row(one, q0, cycles)


def pink_model(arm: UrdfArm) -> Any:
    """A copy of the arm's Pinocchio model with the TCP as the operational frame ``tcp``."""
    import pinocchio as pin

    model = pin.Model(arm.model)
    fid = model.getFrameId(TIP)
    tool = model.frames[fid]
    T = arm.tcp
    placement = tool.placement * pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
    model.addFrame(pin.Frame("tcp", tool.parentJoint, fid, placement, pin.FrameType.OP_FRAME))
    return model


def pink_row(
    arm: UrdfArm, q0: np.ndarray, targets: np.ndarray, cycles: int, tol: float = POINT_TOL
) -> dict[str, Any]:
    """pink on the same points (see the module docstring), each point iterated until the residual is below
    ``tol``."""
    import pink
    from pink.tasks import FrameTask, PostureTask

    model = pink_model(arm)
    q_start = arm.to_pinocchio(q0)
    cols = [model.joints[j].idx_q for j in arm.pinocchio_joint_ids]
    configuration = pink.Configuration(model, model.createData(), q_start.copy())
    frame = FrameTask("tcp", position_cost=1.0, orientation_cost=[1.0, 1.0, 0.0])  # the tool's spin free
    posture = PostureTask(cost=1e-4)
    posture.set_target(q_start)
    tasks = [frame, posture]
    target = configuration.get_transform_frame_to_world("tcp").copy()  # the orientation at q0: its z axis held

    def aim(k: int) -> None:
        target.translation = targets[k, :3]
        frame.set_target(target)

    def error(k: int) -> float:
        T = configuration.get_transform_frame_to_world("tcp")
        return residual(T.translation, T.rotation[:, 2], targets[k])

    def step() -> None:
        configuration.integrate_inplace(pink.solve_ik(configuration, tasks, 1.0, solver="daqp"), 1.0)

    def one(q: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        path, worst, steps = track_points(aim, error, step, lambda: configuration.q[cols].copy(), len(targets) - 1,
                                          tol)  # fmt: skip
        return path[-1], {"max_error": worst, "qp_solves": steps}

    return cycles_row(one, q0, cycles)


def mujoco_model(arm: UrdfArm) -> Any:
    """The arm's URDF in MuJoCo, geometry left out, with the TCP as the site ``tcp`` of ``tool0``."""
    import mujoco

    xml = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", arm.urdf_xml, flags=re.S)
    spec = mujoco.MjSpec.from_string(xml)
    T = arm.tcp
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, T[:3, :3].flatten())
    spec.body(TIP).add_site(name="tcp", pos=T[:3, 3].copy(), quat=quat)
    return spec.compile()


def mink_row(arm: UrdfArm, q0: np.ndarray, targets: np.ndarray, cycles: int) -> dict[str, Any]:
    """mink on the same points (see the module docstring)."""
    import mink

    model = mujoco_model(arm)
    if model.nq != arm.n:
        raise RuntimeError(f"the MuJoCo model has {model.nq} coordinates, the arm {arm.n}")
    configuration = mink.Configuration(model, q0.copy())
    position = mink.FrameTask("tcp", "site", position_cost=1.0, orientation_cost=0.0)
    axis = mink.AxisAlignTask("tcp", "site", axis=(0.0, 0.0, 1.0), cost=1.0)
    axis.set_target(targets[0, 3:])
    posture = mink.PostureTask(model, cost=1e-4)
    posture.set_target(q0.copy())
    tasks = [position, axis, posture]

    def aim(k: int) -> None:
        position.set_target(mink.SE3.from_translation(targets[k, :3]))

    def error(k: int) -> float:
        data = configuration.data
        return residual(data.site("tcp").xpos, data.site("tcp").xmat.reshape(3, 3)[:, 2], targets[k])

    def step() -> None:
        configuration.integrate_inplace(mink.solve_ik(configuration, tasks, 1.0, solver="daqp"), 1.0)

    def one(q: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        path, worst, steps = track_points(aim, error, step, lambda: configuration.q.copy(), len(targets) - 1,
                                          POINT_TOL)  # fmt: skip
        return path[-1], {"max_error": worst, "qp_solves": steps}

    return cycles_row(one, q0, cycles)


def kernel_call(arm: UrdfArm, q0: np.ndarray, loop: Circle3D, aug: Any, points: int) -> Any:
    """The compiled kernel's call alone for one augmented cycle (the samples, ``P``, its null-space basis and
    pseudo-inverse prepared as :func:`repik.track_augmented` prepares them), default options."""
    from repik.options import TrackerOptions
    from repik.task import complete_loop, prepare_loop
    from repik.tracking import compiled
    from repik.tracking.numpy_engine import restricted_null

    x = prepare_loop(arm, complete_loop(arm, loop, q0), points)
    P = np.ascontiguousarray(aug.coefficients[None], dtype=np.float64)
    N, Ppinv = restricted_null(P), np.linalg.pinv(P)
    o = TrackerOptions()
    kw = {"xi": o.xi, "tol": o.tol, "max_newton": o.max_newton, "jump_bound": o.jump_bound,
          "singular_tol": o.singular_tol}  # fmt: skip
    return lambda: compiled.track(arm, x, q0[None, :], P, N, Ppinv, **kw)


def position_vs_tool_axis(repeat: int, points: int = POINTS) -> dict[str, Any]:
    """The compiled engine's tool-axis cycle against the position task's on the same TCP and circle (default
    tolerance): the whole call (:func:`repik.track_augmented`) and the kernel alone, the two tasks in turn
    ``repeat`` times; the best of each (wall and CPU) and the median of the pairwise wall ratios."""
    calls: dict[str, Any] = {}
    info = {}
    for name, task in (("tool_axis", ToolAxis("z")), ("position", Position())):
        arm, q0, loop, _ = workload(task, points)
        aug, _ = fit_augmentation(arm, q0[None, :], "linear")
        r = track_augmented(arm, loop, q0, aug, points=points)  # kernels loaded outside the timed runs
        kernel = kernel_call(arm, q0, loop, aug, points)
        iters = int(kernel()[7][0])
        info[name] = {"m": int(arm.m), "status": str(r.status), "closure_deg": float(r.closure_deg), "newton": iters}
        calls[f"{name}_cycle"] = lambda a=arm, q=q0, lp=loop, g=aug: track_augmented(a, lp, q, g, points=points)
        calls[f"{name}_kernel"] = kernel
    wall: dict[str, list[float]] = {k: [] for k in calls}
    cpu: dict[str, list[float]] = {k: [] for k in calls}
    for _ in range(repeat):
        for key, fn in calls.items():
            t, _ = best_time(fn, 1)
            wall[key].append(t)
            cpu[key].append(LAST_CPU[0])
    out: dict[str, Any] = {"pairs": repeat, "info": info}
    for part in ("cycle", "kernel"):
        a, b = np.array(wall[f"tool_axis_{part}"]), np.array(wall[f"position_{part}"])
        out[part] = {
            "tool_axis_seconds": float(a.min()),
            "position_seconds": float(b.min()),
            "tool_axis_cpu_seconds": min(cpu[f"tool_axis_{part}"]),
            "position_cpu_seconds": min(cpu[f"position_{part}"]),
            "ratio_median": float(np.median(a / b)),
            "ratio_of_best": float(a.min() / b.min()),
        }
    return out


def run(*, quick: bool = False) -> dict[str, Any]:
    """Every figure of the tool-axis tables, as a dict (seconds, degrees)."""
    rec: dict[str, Any] = {"versions": versions(("mink", "mujoco")), "load_average_before": os.getloadavg()[0]}
    arm, q0, loop, targets = workload()
    track_augmented(arm, loop, q0, fit_augmentation(arm, q0[None, :], "linear")[0], points=36)  # load the kernels
    cycles = 3 if quick else CYCLES
    rec["repik_tol1e-6"] = repik_row(arm, q0, loop, POINT_TOL, cycles, POINTS)
    rec["repik_tol1e-10"] = repik_row(arm, q0, loop, 1e-10, cycles, POINTS)
    rec["pink"] = pink_row(arm, q0, targets, cycles)
    if not quick:  # pink to repik's default tolerance: ~15 s a cycle (its QP iterations), two cycles
        rec["pink_tol1e-10"] = pink_row(arm, q0, targets, PINK_TIGHT_CYCLES, tol=1e-10)
    try:
        import mink  # noqa: F401
        import mujoco  # noqa: F401
    except ImportError as exc:
        rec["mink"] = {"unavailable": f"mink does not import: {exc}"}
    else:
        rec["mink"] = mink_row(arm, q0, targets, cycles)
    rec["engine"] = position_vs_tool_axis(5 if quick else 40)
    rec["load_average_after"] = os.getloadavg()[0]
    return rec


def _peer(c: dict[str, Any], scale: float = 1e3) -> str:
    n = c["cycles"]
    return (
        f"{c['seconds'] * scale:.1f} ms (cpu {c['cpu_seconds'] * scale:.1f}, median {c['median_seconds'] * scale:.1f})"
        f", closure {c['closure_1_deg']:.1e} deg after 1, {c[f'closure_{n}_deg']:.1e} after {n}"
    )


def print_table(rec: dict[str, Any], console: Any) -> None:
    from rich.table import Table

    v = rec["versions"]
    table = Table(title="tool axis: example-robot-data UR5, TCP 0.2 m bent 45 deg, circle r = 0.1 m, 360 points, m = 5")
    for col in ("tracker (each point to 1e-6 unless said)", "one cycle (best of the cycles), closure", "target"):
        table.add_column(col, justify="left" if col.startswith("tracker") else "right")
    table.add_row("repik augmented (linear family at q0)", _peer(rec["repik_tol1e-6"]), "")
    table.add_row("repik, to 1e-10 (default)", _peer(rec["repik_tol1e-10"]), "")
    table.add_row(f"pink {v['pin-pink']}, FrameTask costs (1,1,0) + posture", _peer(rec["pink"]), "")
    if "pink_tol1e-10" in rec:
        table.add_row(f"pink {v['pin-pink']}, the same, each point to 1e-10", _peer(rec["pink_tol1e-10"]), "")
    mink = rec["mink"]
    if "unavailable" in mink:
        table.add_row("mink AxisAlignTask + position + posture", mink["unavailable"], "")
    else:
        table.add_row(f"mink {v['mink']} (MuJoCo {v['mujoco']}), AxisAlignTask + posture", _peer(mink), "")
    n = rec["repik_tol1e-6"]["cycles"]
    for tol in ("1e-6", "1e-10"):
        rp = rec[f"repik_tol{tol}"]
        for name, peer in (("pink", rec["pink"]), ("mink", mink)):
            if "unavailable" in peer:
                continue
            speed = peer["seconds"] / rp["seconds"]
            cpu = peer["cpu_seconds"] / max(rp["cpu_seconds"], 1e-9)
            closure = peer["closure_1_deg"] / max(rp["closure_1_deg"], 1e-300)
            closure_n = peer[f"closure_{n}_deg"] / max(rp[f"closure_{n}_deg"], 1e-300)
            table.add_row(
                f"repik (to {tol}) vs {name} (to 1e-6)",
                f"{speed:.0f}x faster (cpu {cpu:.0f}x); closure {closure:.1e}x smaller after 1, "
                f"{closure_n:.1e}x after {n}",
                ">= 20x, >= 1,000x" if name == "pink" else "",
            )
    if "pink_tol1e-10" in rec:  # the same tolerance on both sides
        rp, peer = rec["repik_tol1e-10"], rec["pink_tol1e-10"]
        table.add_row(
            "repik (to 1e-10) vs pink (to 1e-10)",
            f"{peer['seconds'] / rp['seconds']:.0f}x faster (cpu "
            f"{peer['cpu_seconds'] / max(rp['cpu_seconds'], 1e-9):.0f}x); closure "
            f"{peer['closure_1_deg'] / max(rp['closure_1_deg'], 1e-300):.1e}x smaller after 1",
            ">= 20x, >= 1,000x",
        )
    e = rec["engine"]
    for part, label in (("cycle", "track_augmented"), ("kernel", "the kernel alone")):
        c = e[part]
        table.add_row(
            f"compiled engine, tool axis / position (r = 3), same TCP and circle, to 1e-10: {label}",
            f"{c['tool_axis_seconds'] * 1e3:.2f} ms / {c['position_seconds'] * 1e3:.2f} ms (best): "
            f"{c['ratio_of_best']:.2f}x; median of {e['pairs']} pairs {c['ratio_median']:.2f}x",
            "<= 1.5x",
        )
    console.print(table)
    console.print(
        f"load average (1 min) {rec['load_average_before']:.1f} before, {rec['load_average_after']:.1f} after, "
        f"{os.cpu_count()} cores; closures are max_i |q_i - q0_i| after the cycles, each starting where the last ended"
    )


def main() -> int:
    from rich.console import Console

    if ur5_urdf() is None:
        print("tool axis: example-robot-data is not installed (pip install 'repik[bench]'); skipped")
        return 0
    rec = run(quick="--quick" in sys.argv)
    print_table(rec, Console(width=160))
    return 0


if __name__ == "__main__":
    sys.exit(main())
