"""The whole timed motion (repik.trajectory.plan_motion) and its exports, read back with the libraries users
read them with: PyYAML for the FollowJointTrajectory goal, rosbags for the bag, Pinocchio for the torques.

The Panda of example-robot-data with its SRDF: home (the SRDF's ready state) -> entry -> 5 cycles -> home."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from repik import solve
from repik.constraints import Obstacles, SelfCollision, check_all
from repik.errors import InvalidArgumentError
from repik.loops import Circle, Circle3D
from repik.robots import PlanarArm, UrdfArm
from repik.robots.rates import KNOWN_RATES, srdf_ready_configuration
from repik.status import Status
from repik.trajectory import PeriodicJointPath, plan_motion

yaml = pytest.importorskip("yaml", reason="PyYAML reads the goal back (pip install pyyaml)")

REL = 1e-6  # the limits hold within this relative margin at every written sample
ARM3, LOOP3 = PlanarArm((1.0, 1.0, 1.0)), Circle((1.5, 0.5), 0.9)
UNIT = {"vmax": 1.0, "amax": 1.0}
OFFSET_DEG = np.array([20.0, 15.0, 0.0, 20.0, 0.0, -10.0, 0.0])  # the entry, from the ready pose
GRID = 720  # toppra's steps: every other gridpoint is a knot of the 360-point loop


def read_goal(path: Path) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    goal = yaml.safe_load(path.read_text())["trajectory"]
    points = goal["points"]
    t = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in points])
    q, qd, qdd = (
        np.array([p[k] for p in points], dtype=np.float64) for k in ("positions", "velocities", "accelerations")
    )
    return goal["joint_names"], t, q, qd, qdd


# -- a quick case: the planar arm, no home ---------------------------------------------------------------
@pytest.fixture(scope="module")
def planar():
    res = solve(ARM3, LOOP3, np.deg2rad([51.0, -34.0, -52.0]), points=120)
    return res, plan_motion(ARM3, res, loop=LOOP3, cycles=3, gridpoints=400, **UNIT)


def test_planar_motion_segments_and_seams(planar) -> None:
    res, motion = planar
    assert motion.ok and [s.name for s in motion.segments] == ["ramp-up", "cycle 1", "cycle 2", "cycle 3", "ramp-down"]
    ends = [(a.end, b.start) for a, b in zip(motion.segments[:-1], motion.segments[1:], strict=True)]
    assert all(a == b for a, b in ends)
    for seg in motion.segments[:-1]:  # position and velocity equal on both sides of every junction
        left = seg.at(seg.end)[1:3]
        right = motion.at(seg.end)[:2]
        np.testing.assert_allclose(left[0], right[0], atol=1e-12)
        np.testing.assert_allclose(left[1], right[1], atol=1e-9)
    q, qd, _ = motion.at(np.array([0.0, motion.duration]))
    np.testing.assert_allclose(q, [res.path[0], res.path[0]], atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    assert motion.cycle_time_s == pytest.approx(motion.cycle.cycle_time_s, rel=1e-3)
    assert max(motion.peak_velocity_ratio.max(), motion.peak_acceleration_ratio.max()) <= 1 + REL


def test_accelerations_are_continuous_from_the_ramp_up_to_the_ramp_down(planar) -> None:
    """The loop's law is C2 in time: at every gridpoint of the ramps and cycles, the seams between cycles and the
    junctions of the ramps with the cycle included, the joint acceleration is the same 1e-9 s before and after
    (to 1e-6 rad/s²: the jerk times 2e-9 s, and rounding). Without a home the ramps start and end at rest with
    no acceleration: the whole motion is C2."""
    _, motion = planar
    loop = [seg for seg in motion.segments if seg.kind in ("ramp-up", "cycle", "ramp-down")]
    assert loop == list(motion.segments)
    knots = np.concatenate([seg.start + seg.law.t for seg in loop])
    before, after = motion.at(np.maximum(knots - 1e-9, 0.0))[2], motion.at(np.minimum(knots + 1e-9, motion.duration))[2]
    assert np.max(np.abs(after - before)) <= 1e-6
    np.testing.assert_allclose(motion.at(np.array([0.0, motion.duration]))[2], 0.0, atol=1e-12)
    assert np.max(np.abs(motion.at(np.array([0.05 * motion.duration]))[2])) > 1e-2  # it does accelerate


def test_ramps_beyond_the_limits_at_constant_tool_speed_say_where(monkeypatch: pytest.MonkeyPatch) -> None:
    """A cycle at constant tool speed cannot be slowed: ramps that no number of laps brings within the limits
    (made here twice too fast) fail the motion with the ramp, the limit, the joint, where and by how much."""
    import repik.trajectory.motion as module

    res = solve(ARM3, LOOP3, np.deg2rad([51.0, -34.0, -52.0]), points=120)
    real = module.ramp_law
    monkeypatch.setattr(module, "ramp_law", lambda cycle, **k: real(cycle, **k).scaled(0.5))
    motion = plan_motion(ARM3, res, loop=LOOP3, tool_speed=0.5, gridpoints=400, **UNIT)
    assert motion.status is Status.TIMING_FAILED and not motion.segments
    assert motion.reason.startswith("the ramp-") and " times the acceleration limit of joint" in motion.reason
    assert " at s = " in motion.reason and "of 8)" in motion.reason


def test_bad_arguments_are_refused_before_planning(planar) -> None:
    res, _ = planar
    crossed = np.deg2rad([0.0, 170.0, 170.0])  # links 1 and 3 cross
    for kwargs, argument in (
        ({**UNIT, "cycles": 0}, "cycles"),
        ({**UNIT, "home": [0.0, 0.0]}, "home"),
        ({**UNIT, "home": crossed, "constraints": [SelfCollision(ARM3)]}, "home"),
        ({"vmax": 1.0}, "amax"),
    ):
        with pytest.raises(InvalidArgumentError) as err:
            plan_motion(ARM3, res, loop=LOOP3, **kwargs)
        assert err.value.argument == argument
    with pytest.raises(InvalidArgumentError):
        planar[1].sample_times(0.0)


def test_an_approach_through_an_obstacle_is_a_failed_motion(planar) -> None:
    res, _ = planar
    home = np.deg2rad([90.0, 0.0, 0.0])
    line = np.linspace(home, res.path[0], 9)
    middle = ARM3.fk(line[4])  # the tip halfway along the joint-space line
    from repik.constraints import Circle as Disc

    wall = Obstacles(ARM3, [Disc((float(middle[0]), float(middle[1])), 0.05)])
    free = check_all([SelfCollision(ARM3)], line)
    assert str(free.status) == "ok"
    motion = plan_motion(ARM3, res, loop=LOOP3, home=home, constraints=[wall], **UNIT)
    assert motion.status is Status.COLLISION and "approach" in motion.reason and not motion.segments


# -- the Panda of example-robot-data, with its SRDF -------------------------------------------------------
@pytest.fixture(scope="module")
def panda(panda_files: tuple[Path, Path, Path]):
    from repik.robots.geometry import CollisionGeometry

    urdf, srdf, _ = panda_files
    arm = UrdfArm(urdf, "panda_link8")
    constraints = [SelfCollision(arm, geometry=CollisionGeometry(arm, srdf=srdf))]
    home = srdf_ready_configuration(srdf, arm.joint_names)
    entry = home + np.deg2rad(OFFSET_DEG)
    u = Circle3D((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.1).start_direction
    loop = Circle3D(arm.fk(entry) - 0.1 * u, (0.0, 0.0, 1.0), 0.1)
    res = solve(arm, loop, entry, points=360, constraints=constraints)
    assert res.ok
    amax = KNOWN_RATES["panda"].acceleration_limits()
    motion = plan_motion(arm, res, loop=loop, cycles=5, home=home, constraints=constraints, amax=amax, gridpoints=GRID)
    assert motion.ok, motion.reason
    return arm, urdf, loop, res, constraints, home, motion


def test_panda_home_is_the_srdf_ready_state(panda) -> None:
    home = panda[5]
    np.testing.assert_allclose(home, [0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398])
    np.testing.assert_allclose(home, KNOWN_RATES["panda"].ready, atol=1e-4)  # the table's, to the SRDF's digits


@pytest.mark.parametrize("rate", ["knots", 100.0])
def test_panda_goal_read_back(panda, tmp_path: Path, rate: float | str) -> None:
    from repik.export import write_ros2_goal

    arm, urdf, _, res, constraints, home, motion = panda
    path = write_ros2_goal(motion, tmp_path / "goal.yaml", rate=rate)
    names, t, q, qd, qdd = read_goal(path)
    urdf_names = [j.get("name") for j in ET.parse(urdf).getroot().iter("joint") if j.get("name") in names]
    assert names == list(arm.joint_names) == urdf_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(motion.duration, abs=1e-9)
    # at rest at home at both ends
    np.testing.assert_allclose(q[[0, -1]], [home, home], atol=1e-11)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-11)
    # within the limits at every point
    assert np.all(np.abs(qd) <= arm.velocity_limits * (1 + REL))
    assert np.all(np.abs(qdd) <= KNOWN_RATES["panda"].acceleration_limits() * (1 + REL))
    # no jump anywhere: each step within what the limits allow over its time (written to the nanosecond)
    dt = np.diff(t)[:, None] + 2e-9
    assert np.all(np.abs(np.diff(q, axis=0)) <= arm.velocity_limits * dt * (1 + 1e-6) + 1e-11)
    assert np.all(np.abs(np.diff(qd, axis=0)) <= KNOWN_RATES["panda"].acceleration_limits() * dt * (1 + 1e-6) + 1e-10)
    # the positions are repik's path: the loop's periodic spline at the law's s, built here from the solved loop
    spline = PeriodicJointPath(res.path)
    exact = motion.sample_times(rate)  # the times written, before their rounding to the nanosecond
    np.testing.assert_allclose(t, exact, atol=1e-9, rtol=0)
    index = motion.segment_index(exact)
    for i, seg in enumerate(motion.segments):
        sel = index == i
        if seg.kind in ("ramp-up", "cycle", "ramp-down"):
            s = seg.at(exact[sel])[0]
            np.testing.assert_allclose(q[sel], spline(s), atol=1e-9)
        else:  # the approach and the return: the straight joint-space line between home and the entry
            ends = (home, res.path[0]) if seg.kind == "approach" else (res.path[0], home)
            lam = np.clip((q[sel] - ends[0]) @ (ends[1] - ends[0]) / np.sum((ends[1] - ends[0]) ** 2), 0, 1)
            np.testing.assert_allclose(q[sel], ends[0] + lam[:, None] * (ends[1] - ends[0]), atol=1e-9)
    if rate == "knots":
        _check_knots(motion, res, t, q, qd, qdd, index)
    # the approach is free of collision (the written points, and the line between them)
    approach = q[index == 0]
    assert str(check_all(constraints, approach).status) == "ok"


def _check_knots(motion, res, t, q, qd, qdd, index) -> None:
    """At toppra's knots: the loop's own samples appear where s is a knot of the loop; the cycles repeat; the
    velocities and accelerations agree with finite differences of the written points."""
    first = next(i for i, s in enumerate(motion.segments) if s.name == "cycle 1")
    last = next(i for i, s in enumerate(motion.segments) if s.name == "cycle 5")
    c1, c5 = (np.flatnonzero(index == i) for i in (first, last))
    assert len(c1) == len(c5) == GRID
    np.testing.assert_allclose(q[c1], q[c5], atol=1e-12)
    np.testing.assert_allclose(qd[c1], qd[c5], atol=1e-12)
    k = np.arange(0, GRID, 2)  # gridpoint 2k is the loop's sample k (s = k / 360)
    np.testing.assert_allclose(q[c1[k]], res.path[k // 2], atol=1e-9)
    # finite differences of the written points, to the order their jerk allows (a bound J = 2000 rad/s³; the
    # largest this loop shows is about 1000): velocity is continuous, the trapezoid rule integrates it with an
    # error of J dt³ / 12; between knots the acceleration is smooth (it jumps at knots only, and each knot
    # carries the acceleration that starts there), the forward difference of the velocity misses it by J dt / 2
    jerk = 2000.0
    dt = np.diff(t)[:, None]
    trapezoid = 0.5 * (qd[1:] + qd[:-1]) * dt
    assert np.all(np.abs(np.diff(q, axis=0) - trapezoid) <= jerk * dt**3 / 12 + 1e-10)
    forward = np.diff(qd, axis=0) / dt
    assert np.all(np.abs(forward - qdd[:-1]) <= jerk * dt / 2 + 1e-5)


def _csv_accelerations(motion, path: Path, rate: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The written CSV read back: times, segment names, and the accelerations from its velocities by forward
    differences (the mean acceleration over each step), with the steps' segments."""
    motion.write_csv(path, rate=rate)
    n = motion.n
    table = np.loadtxt(path, delimiter=",", skiprows=1, usecols=[0, *range(2 + n, 2 + 2 * n)])
    names = np.loadtxt(path, delimiter=",", skiprows=1, usecols=[1], dtype=str)
    t, qd = table[:, 0], table[:, 1:]
    return t[:-1], names[:-1], np.diff(qd, axis=0) / np.diff(t)[:, None]


def test_panda_accelerations_from_the_written_samples_have_no_jumps(panda, tmp_path: Path) -> None:
    """Forward differences of the CSV's velocities: between consecutive steps of a law with continuous
    acceleration they change by at most jerk x dt (this motion's jerk is about 1200 rad/s³, bound 2000) and so
    halve when the rate doubles; a jump (toppra's law on the approach, its braking to rest where the ramp-up
    starts from rest with no acceleration) stays."""
    motion = panda[6]
    steps = {}
    for rate in (500.0, 1000.0):
        _, names, a = _csv_accelerations(motion, tmp_path / f"m{rate:g}.csv", rate)
        change = np.abs(np.diff(a, axis=0)).max(axis=1)
        inside = np.array([n.startswith(("ramp", "cycle")) for n in names])
        loop = inside[1:] & inside[:-1]
        loop[np.flatnonzero(loop)[[0, -1]]] = False  # the ramps' first and last steps: from and to rest
        steps[rate] = (change[loop].max(), change[(names[1:] == "approach") & (names[:-1] == "approach")].max())
        assert steps[rate][0] <= 2000.0 / rate
    assert steps[500.0][0] > 1.8 * steps[1000.0][0]  # O(dt): continuous
    assert steps[1000.0][1] > 0.8 * steps[500.0][1] > 1.0  # O(1): toppra's jumps on the approach


def test_panda_bag_read_back(panda, tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    from repik.export import DEFAULT_TOPIC, joint_trajectory, write_bag

    arm, _, _, _, _, home, motion = panda
    expected = joint_trajectory(motion, rate=100.0)
    for storage, suffix in (("mcap", ".mcap"), ("sqlite3", ".db3")):
        bag = write_bag(motion, tmp_path / f"bag-{storage}", storage=storage, start_time=1700000000.5)
        assert any(p.suffix == suffix for p in bag.iterdir()) and (bag / "metadata.yaml").is_file()
        assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary folder left
        with AnyReader([bag]) as reader:
            topics = {c.topic: c for c in reader.connections}
            assert set(topics) == {DEFAULT_TOPIC, "/joint_states"}
            assert topics[DEFAULT_TOPIC].msgtype == "trajectory_msgs/msg/JointTrajectory"
            messages = [(c.topic, ts, reader.deserialize(raw, c.msgtype)) for c, ts, raw in reader.messages()]
        commands = [m for m in messages if m[0] == DEFAULT_TOPIC]
        states = [m for m in messages if m[0] == "/joint_states"]
        assert len(commands) == 1 and commands[0][1] == 1700000000500000000
        msg = commands[0][2]
        assert list(msg.joint_names) == list(arm.joint_names)
        t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
        np.testing.assert_allclose(t, expected.t, atol=1e-9)
        np.testing.assert_array_equal(np.array([p.positions for p in msg.points]), expected.positions)
        np.testing.assert_array_equal(np.array([p.velocities for p in msg.points]), expected.velocities)
        np.testing.assert_array_equal(np.array([p.accelerations for p in msg.points]), expected.accelerations)
        stamps = np.array([ts for _, ts, _ in states])
        assert len(states) == len(expected.t) and np.all(np.diff(stamps) > 0)
        assert stamps[0] == 1700000000500000000
        np.testing.assert_array_equal(np.array([m.position for _, _, m in states]), expected.positions)
        assert [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, _, m in states] == stamps.tolist()
        np.testing.assert_allclose(states[0][2].position, home, atol=1e-12)


def test_panda_under_torque_limits(panda) -> None:
    """With acceleration limits ten times Franka's (at Franka's the URDF's efforts, 87 and 12 N m, do not bind on
    this loop) the torques bind: the cycle is slower than the kinematic one, and Pinocchio's inverse dynamics
    along the written samples stay within the efforts."""

    from repik.export import joint_trajectory

    arm, urdf, loop, res, _, home, _ = panda
    xml = Path(urdf).read_text()
    amax = 10 * KNOWN_RATES["panda"].acceleration_limits()
    motion = plan_motion(arm, res.path, loop=loop, cycles=2, home=home, amax=amax, torque_limits=True)
    assert motion.ok, motion.reason
    assert motion.kinematic_cycle_time_s is not None
    assert motion.cycle_time_s >= motion.kinematic_cycle_time_s
    assert motion.cycle_time_s > 1.01 * motion.kinematic_cycle_time_s  # the torques bind
    worst = rnea_worst(xml, arm.joint_names, joint_trajectory(motion, rate=200.0))
    assert 0.9 < worst <= 1.01


def rnea_worst(xml: str, joint_names: tuple[str, ...], samples) -> float:
    """The largest ``|tau| / effort`` along the samples, from Pinocchio's RNEA on the URDF alone."""
    import pinocchio as pin

    model = pin.buildModelFromXML(xml)
    data = model.createData()
    ids = [model.getJointId(name) for name in joint_names]
    cols = [model.joints[j].idx_v for j in ids]
    effort = np.asarray(model.effortLimit)[cols]
    worst = 0.0
    for q, qd, qdd in zip(samples.positions, samples.velocities, samples.accelerations, strict=True):
        full_q, v, a = pin.neutral(model), np.zeros(model.nv), np.zeros(model.nv)
        full_q[[model.joints[j].idx_q for j in ids]], v[cols], a[cols] = q, qd, qdd
        tau = pin.rnea(model, data, full_q, v, a)[cols]
        worst = max(worst, float(np.max(np.abs(tau) / effort)))
    return worst


# -- the UR5 with a bent torch (tool-axis task), torque limits only ----------------------------------------
@pytest.mark.slow
def test_ur5_tool_axis_motion_under_torque_limits(panda_files: tuple[Path, Path, Path], tmp_path: Path) -> None:
    """Universal Robots publish no joint acceleration limits (the table leaves the UR5 out): the URDF's efforts
    bound the accelerations instead. Home -> entry -> 5 cycles -> home, the goal and the bag read back."""
    from rosbags.highlevel import AnyReader

    from repik.constraints.apply import resolve_constraints
    from repik.export import write_bag, write_ros2_goal
    from repik.robots.geometry import CollisionGeometry
    from repik.tasks import ToolAxis

    _, _, share = panda_files
    desc = share / "example-robot-data" / "robots" / "ur_description"
    urdf, srdf = desc / "urdf" / "ur5_robot.urdf", desc / "srdf" / "ur5.srdf"
    torch = (0.0, 0.0, 0.2, np.deg2rad(45.0), 0.0, 0.0)  # 0.2 m beyond tool0, tilted 45 deg
    arm = UrdfArm(urdf, "tool0", task=ToolAxis("z"), tcp=torch)
    entry = np.deg2rad([0.0, -90.0, 90.0, -90.0, -90.0, 0.0])
    home = np.deg2rad([-30.0, -100.0, 110.0, -100.0, -90.0, 0.0])
    loop = Circle3D(tuple(arm.frame_pose(entry)[:3, 3] - [0.1, 0.0, 0.0]), (0.0, 0.0, 1.0), 0.1)
    constraints = [SelfCollision(arm, geometry=CollisionGeometry(arm, srdf=srdf))]
    with pytest.raises(InvalidArgumentError) as err:  # no acceleration limits, no default
        plan_motion(arm, np.zeros((10, 6)), loop=loop)
    assert err.value.argument == "amax"
    res = solve(arm, loop, entry, points=360, constraints=constraints)
    assert res.ok, res.reason
    motion = plan_motion(arm, res, loop=loop, cycles=5, home=home, constraints=constraints, torque_limits=True)
    assert motion.ok, motion.reason
    assert motion.limits.acceleration_source == "torques" and motion.kinematic_cycle_time_s is None
    assert motion.cycle.max_task_error < 1e-6  # the torch's tip and axis stay on the loop
    names, t, q, qd, qdd = read_goal(write_ros2_goal(motion, tmp_path / "goal.yaml", rate="knots"))
    assert names == list(arm.joint_names) == [
        "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"
    ]  # fmt: skip
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(q[[0, -1]], [home, home], atol=1e-11)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-11)
    assert np.all(np.abs(qd) <= arm.velocity_limits * (1 + REL))
    exact = motion.sample_times("knots")
    index = motion.segment_index(exact)
    spline = PeriodicJointPath(res.path)
    for i, seg in enumerate(motion.segments):
        if seg.kind in ("ramp-up", "cycle", "ramp-down"):
            np.testing.assert_allclose(q[index == i], spline(seg.at(exact[index == i])[0]), atol=1e-9)
    dt = np.diff(t)[:, None]
    # torques alone let the light URDF links accelerate hard (up to about 280 rad/s², no rotor inertia in the
    # URDF), and the smoothed law turns them over 1 % of the loop: a jerk bound of 40000 rad/s³ (this motion shows
    # about 21000)
    jerk = 40000.0
    assert np.all(np.abs(np.diff(q, axis=0) - 0.5 * (qd[1:] + qd[:-1]) * dt) <= jerk * dt**3 / 12 + 1e-10)
    assert np.all(np.abs(np.diff(qd, axis=0) / dt - qdd[:-1]) <= jerk * dt / 2 + 1e-4)
    seams = [seg.start for seg in motion.segments[1:]]
    before, after = motion.at(np.array(seams) - 1e-9), motion.at(np.array(seams) + 1e-9)
    np.testing.assert_allclose(before[0], after[0], atol=1e-7)
    np.testing.assert_allclose(before[1], after[1], atol=1e-6)
    approach = q[index == 0]
    assert str(check_all(resolve_constraints(arm, constraints), approach).status) == "ok"
    worst = rnea_worst(urdf.read_text(), arm.joint_names, joint_trajectory_of(motion))
    assert worst <= 1.01
    bag = write_bag(motion, tmp_path / "bag")
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/joint_states"] == len(joint_trajectory_of(motion).t)


def joint_trajectory_of(motion):
    from repik.export import joint_trajectory

    return joint_trajectory(motion, rate=100.0)
