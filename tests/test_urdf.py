"""UrdfArm: kinematics against Pinocchio and the published DH table, the pendula against PlanarArm (eq. 40),
task coordinates (axes), the rotation error, joint limits, reach, and clear errors for bad input."""

from __future__ import annotations

import itertools
import pickle

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

import repik
import repik.nullspace
from repik.errors import InvalidArgumentError
from repik.robots.urdf import UrdfArm, packaged_urdf, packaged_urdfs, parse_axes

PANDA = packaged_urdf("panda")

#: Franka Emika Panda, modified DH (a_{i-1}, d_i, alpha_{i-1}) and limits, as published by the manufacturer
PANDA_DH = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
]
PANDA_FLANGE_D = 0.107
PANDA_LOWER = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
PANDA_UPPER = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]

#: a tree with every supported joint type, unaligned axes, offsets and a side branch that is not on the chain
MIXED = """<?xml version="1.0"?>
<robot name="mixed">
  <link name="ground"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <link name="tool"/><link name="side"/>
  <joint name="j1" type="continuous"><parent link="ground"/><child link="a"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.5 0 0.1" rpy="0.1 0.2 0.3"/><axis xyz="0 1 1"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j3" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="0.3 0.1 0"/><axis xyz="1 0 0"/><limit lower="-0.2" upper="0.4" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0 0.4 0" rpy="-0.4 0 0.2"/><axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="d"/><child link="tool"/>
    <origin xyz="0.2 0.1 -0.05" rpy="0.2 0.1 0"/></joint>
  <joint name="js" type="revolute"><parent link="a"/><child link="side"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""

angles = st.floats(-np.pi, np.pi, allow_nan=False, allow_infinity=False)


def _pin_pose_and_jacobian(arm: UrdfArm, q: np.ndarray, base: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Reference from Pinocchio: the tip pose in the base frame (4, 4) and the Jacobian (6, n) of the chain."""
    model = arm.model
    data = model.createData()
    qp = arm.to_pinocchio(q)
    fid = model.getFrameId(arm.tip)
    pin.framesForwardKinematics(model, data, qp)
    J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)
    cols = [model.joints[j].idx_v for j in arm.pinocchio_joint_ids]
    J = J[:, cols]
    M = data.oMf[fid]
    if base is not None:
        Mb = data.oMf[model.getFrameId(base)]
        M = Mb.inverse() * M
        Rb = Mb.rotation
        J = np.vstack([Rb.T @ J[:3], Rb.T @ J[3:]])
    return M.homogeneous, J


def _mdh(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """Modified (Craig) DH: RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    ca, sa, ct, st_ = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    rx = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1.0]])
    tx = np.eye(4)
    tx[0, 3] = a
    rz = np.array([[ct, -st_, 0, 0], [st_, ct, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    tz = np.eye(4)
    tz[2, 3] = d
    return rx @ tx @ rz @ tz


# -- packaged robots -------------------------------------------------------------------------------------
def test_packaged_urdfs_are_shipped() -> None:
    assert {"panda", "pendulum3", "pendulum4", "pendulum5"} <= set(packaged_urdfs())
    for name in packaged_urdfs():
        assert packaged_urdf(name).is_file()
    assert packaged_urdf("panda.urdf") == PANDA
    with pytest.raises(InvalidArgumentError, match="available: panda") as exc:
        packaged_urdf("ur5")
    assert exc.value.argument == "name"


@settings(max_examples=25, deadline=None)
@given(arrays(np.float64, (7,), elements=angles))
def test_panda_urdf_is_the_published_dh_table(q: np.ndarray) -> None:
    arm = UrdfArm(PANDA, "panda_link8", task="pose")
    T = np.eye(4)
    for (a, d, alpha), qi in zip(PANDA_DH, q, strict=True):
        T = T @ _mdh(a, d, alpha, qi)
    T = T @ _mdh(0.0, PANDA_FLANGE_D, 0.0, 0.0)
    np.testing.assert_allclose(arm.frame_pose(q), T, atol=1e-12)


def test_panda_limits_and_zero_pose() -> None:
    arm = UrdfArm(PANDA, "panda_link8")
    assert isinstance(arm, repik.robots.Kinematics)
    assert arm.n == 7 and arm.m == 3 and arm.d == 3
    assert arm.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    lower, upper = arm.joint_limits
    np.testing.assert_array_equal(lower, PANDA_LOWER)
    np.testing.assert_array_equal(upper, PANDA_UPPER)
    np.testing.assert_allclose(arm.fk(np.zeros(7)), [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-15)
    q_ready = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.78])
    assert arm.within_limits(q_ready) and not arm.within_limits(np.zeros(7))  # joint 4 must stay below -0.0698


# -- against Pinocchio -----------------------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (7,), elements=angles))
def test_panda_fk_and_jacobian_match_pinocchio(q: np.ndarray) -> None:
    arm = UrdfArm(PANDA, "panda_hand_tcp", task="pose")
    T, J = _pin_pose_and_jacobian(arm, q)
    x = arm.fk(q)
    np.testing.assert_allclose(x[:3], T[:3, 3], atol=1e-12)
    np.testing.assert_allclose(x[3:].reshape(3, 3), T[:3, :3], atol=1e-12)
    np.testing.assert_allclose(arm.jacobian(q), J, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (4,), elements=st.floats(-1.0, 1.0)))
def test_mixed_joint_types_match_pinocchio(q: np.ndarray) -> None:
    arm = UrdfArm.from_xml(MIXED, "tool", task="pose")
    assert arm.joint_types == ("continuous", "revolute", "prismatic", "revolute")
    T, J = _pin_pose_and_jacobian(arm, q)
    x = arm.fk(q)
    np.testing.assert_allclose(x[:3], T[:3, 3], atol=1e-12)
    np.testing.assert_allclose(x[3:].reshape(3, 3), T[:3, :3], atol=1e-12)
    np.testing.assert_allclose(arm.jacobian(q), J, atol=1e-12)
    # a base frame on the chain: the task is expressed in it and only the joints after it move
    sub = UrdfArm.from_xml(MIXED, "tool", base="b", task="pose")
    assert sub.joint_names == ("j3", "j4")
    T, J = _pin_pose_and_jacobian(sub, q[2:], base="b")
    np.testing.assert_allclose(sub.frame_pose(q[2:]), T, atol=1e-12)
    np.testing.assert_allclose(sub.jacobian(q[2:]), J, atol=1e-12)


def test_batches_have_leading_shapes() -> None:
    arm = UrdfArm(PANDA, "panda_link8", task="pose")
    q = np.random.default_rng(0).uniform(-2, 2, (4, 3, 7))
    x, J = arm.fk(q), arm.jacobian(q)
    assert x.shape == (4, 3, 12) and J.shape == (4, 3, 6, 7)
    for idx in [(0, 0), (3, 2), (1, 1)]:
        np.testing.assert_array_equal(x[idx], arm.fk(q[idx]))
        np.testing.assert_allclose(J[idx], arm.jacobian(q[idx]), atol=1e-15)
    assert arm.task_error(x[0, 0], x).shape == (4, 3, 6)
    assert arm.joint_origins(q).shape == (4, 3, 9, 3)
    np.testing.assert_allclose(arm.joint_origins(q)[..., -1, :], x[..., :3], atol=1e-15)
    # a spatial chain has no planar joint_positions (plots and the planar self-collision test skip it)
    assert not arm.planar and not hasattr(arm, "joint_positions")
    assert not hasattr(UrdfArm(PANDA, "panda_link8", axes="xy"), "joint_positions")


# -- rotations -------------------------------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(arrays(np.float64, (7,), elements=angles), st.integers(0, 6))
def test_jacobian_is_the_derivative_of_task_error(q: np.ndarray, j: int) -> None:
    """Central differences of task_error(fk(q + h e_j), fk(q)): position and world-frame rotation rows."""
    for task, axes in (("pose", None), ("position", "xz"), ("position", None)):
        arm = UrdfArm(PANDA, "panda_hand_tcp", task=task, axes=axes)
        h = 1e-6
        dq = np.zeros(7)
        dq[j] = h
        x = arm.fk(q)
        fd = (arm.task_error(arm.fk(q + dq), x) - arm.task_error(arm.fk(q - dq), x)) / (2 * h)
        np.testing.assert_allclose(fd, arm.jacobian(q)[:, j], atol=1e-8)


def test_rotation_error_is_log3() -> None:
    arm = UrdfArm(PANDA, "panda_link8", task="pose")
    rng = np.random.default_rng(3)
    Ra = Rotation.random(50, random_state=4).as_matrix()
    # rotation errors up to pi - 1e-3 (log3 is ambiguous at pi itself)
    rv = Rotation.random(50, random_state=5).as_rotvec()
    rv *= (rng.uniform(0, np.pi - 1e-3, 50) / np.linalg.norm(rv, axis=1))[:, None]
    Rt = Rotation.from_rotvec(rv).as_matrix() @ Ra
    p = rng.normal(size=(50, 3))
    xa = np.concatenate([p, Ra.reshape(50, 9)], axis=1)
    xt = np.concatenate([p + 1.0, Rt.reshape(50, 9)], axis=1)
    e = arm.task_error(xt, xa)
    np.testing.assert_allclose(e[:, :3], 1.0, atol=1e-15)
    for k in range(50):
        np.testing.assert_allclose(e[k, 3:], pin.log3(Rt[k] @ Ra[k].T), atol=1e-10)


def test_newton_converges_quadratically_on_rotations() -> None:
    """Pseudo-inverse Newton (eq. 4, xi = 1) towards a pose converges quadratically: in the asymptotic range
    (error below 1e-3) each error is at most C times the square of the previous one, C = 100 (the measured
    constants are 0.6 to 46). A rotation error that did not match the Jacobian's angular-velocity rows would
    converge linearly, e_{k+1} = rho e_k, and break the bound by a factor rho / (C e_k) > 10 for rho > 0.001."""
    arm = UrdfArm(PANDA, "panda_link8", task="pose")
    rng = np.random.default_rng(11)
    for _ in range(5):
        q_star = rng.uniform(-1.5, 1.5, 7)
        target = arm.fk(q_star)
        q = q_star + rng.normal(scale=0.08, size=7)
        errors = []
        for _ in range(12):
            e = arm.task_error(target, arm.fk(q))
            errors.append(float(np.linalg.norm(e)))
            if errors[-1] < 1e-14:
                break
            q = q + repik.nullspace.pseudo_inverse(arm.jacobian(q)) @ e
        assert errors[-1] < 1e-13, errors
        assert len(errors) <= 8, errors
        pairs = [(a, b) for a, b in itertools.pairwise(errors) if a < 1e-3 and b > 1e-14]
        assert pairs, errors
        for a, b in pairs:
            assert b <= 100.0 * a**2, errors


# -- the pendula of the paper ----------------------------------------------------------------------------
@pytest.mark.parametrize("n", [3, 4, 5])
def test_pendulum_urdf_is_the_planar_arm(n: int) -> None:
    arm = UrdfArm(packaged_urdf(f"pendulum{n}"), "tip", axes="xy")
    planar = repik.robots.PlanarArm((1.0,) * n)
    assert (arm.n, arm.m, arm.d) == (n, 2, 2)
    assert arm.joint_limits is None and arm.joint_types == ("continuous",) * n
    q = np.random.default_rng(n).uniform(-2 * np.pi, 2 * np.pi, (200, n))
    np.testing.assert_allclose(arm.fk(q), planar.fk(q), atol=1e-12)
    np.testing.assert_allclose(arm.jacobian(q), planar.jacobian(q), atol=1e-12)
    assert arm.reach == pytest.approx(planar.reach, abs=1e-15)
    pts = np.random.default_rng(1).uniform(-n - 1, n + 1, (500, 2))
    away = np.abs(np.linalg.norm(pts, axis=1) - n) > 1e-9
    np.testing.assert_array_equal(arm.in_workspace(pts[away]), planar.in_workspace(pts[away]))
    assert arm.planar
    np.testing.assert_allclose(arm.joint_positions(q), planar.joint_positions(q), atol=1e-12)
    if n >= 4:
        arm_pose = UrdfArm(packaged_urdf(f"pendulum{n}"), "tip", task="pose", axes="xy,rz")
        planar_pose = repik.robots.PlanarArm((1.0,) * n, task="pose")
        x = arm_pose.fk(q)
        np.testing.assert_allclose(x, planar_pose.fk(q), atol=1e-11)  # the angle is the unwrapped sum
        np.testing.assert_allclose(arm_pose.jacobian(q), planar_pose.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(arm_pose.task_error(x[:1] + 7.0, x), planar_pose.task_error(x[:1] + 7.0, x))
        R = arm_pose.frame_pose(q)[..., :3, :3]
        wrapped = repik.robots.wrap_angle(x[:, 2] - np.arctan2(R[:, 1, 0], R[:, 0, 0]))
        np.testing.assert_allclose(wrapped, 0.0, atol=1e-12)


TABLE1 = {3: (51.0, -34.0, -52.0), 4: (72.0, -23.0, -69.0, -40.0), 5: (-106.0, 92.0, 14.0, 45.0, 45.0)}


@pytest.mark.slow
@pytest.mark.parametrize("n", [3, 4, 5])
def test_pendulum_urdf_loop_lengths_match_planar_arm(n: int) -> None:
    """Table 1 entries, circle (1.5, 0.5), R = 0.9 (the radius that reproduces the paper's tables): pinv (eq. 4)
    and the section-4 algorithm give the same loops for the URDF pendulum as for PlanarArm, within 1e-9."""
    arm = UrdfArm(packaged_urdf(f"pendulum{n}"), "tip", axes="xy")
    planar = repik.robots.PlanarArm((1.0,) * n)
    loop = repik.loops.Circle((1.5, 0.5), 0.9)
    q0 = np.deg2rad(TABLE1[n])
    for a, b in ((repik.track_pinv(arm, loop, q0), repik.track_pinv(planar, loop, q0)),):
        assert a.status == b.status == "ok"
        assert abs(a.length - b.length) <= 1e-9
        np.testing.assert_allclose(a.path, b.path, atol=1e-9)
    a, b = repik.solve(arm, loop, q0), repik.solve(planar, loop, q0)
    assert a.status == b.status == "ok"
    assert a.iterations == b.iterations
    assert abs(a.length - b.length) <= 1e-9
    np.testing.assert_allclose(a.path, b.path, atol=1e-9)
    assert a.closure_deg <= 1e-8


@pytest.mark.slow
def test_pendulum_pose_task_loops_match_planar_arm() -> None:
    arm = UrdfArm(packaged_urdf("pendulum5"), "tip", task="pose", axes="xy,rz")
    planar = repik.robots.PlanarArm((1.0,) * 5, task="pose")
    q0 = np.deg2rad([-106.0, 92.0, 14.0, 45.0, 45.0])
    x0 = planar.fk(q0)
    loop = repik.loops.Circle((x0[0] - 0.5, x0[1]), 0.5, orientation=float(x0[2]))
    a, b = repik.track_pinv(arm, loop, q0, points=180), repik.track_pinv(planar, loop, q0, points=180)
    assert a.status == b.status == "ok" and abs(a.length - b.length) <= 1e-9
    a, b = repik.solve(arm, loop, q0, points=180), repik.solve(planar, loop, q0, points=180)
    assert a.status == b.status == "ok" and abs(a.length - b.length) <= 1e-9
    assert a.closure_deg <= 1e-8


# -- task coordinates ------------------------------------------------------------------------------------
def test_parse_axes() -> None:
    assert parse_axes("xy") == ((0, 1), ())
    assert parse_axes("xy,rz") == ((0, 1), (2,))
    assert parse_axes("x y rz") == ((0, 1), (2,))
    assert parse_axes("zy") == ((1, 2), ())
    assert parse_axes("xyz,rxryrz") == ((0, 1, 2), (0, 1, 2))
    for bad in ("", "xw", "xx", "x,rx,rx", "r", "position"):
        with pytest.raises(InvalidArgumentError) as exc:
            parse_axes(bad)
        assert exc.value.argument == "axes"


def test_axes_keep_rows_of_the_full_task() -> None:
    full = UrdfArm(PANDA, "panda_link8", task="pose")
    q = np.random.default_rng(2).uniform(-2, 2, (5, 7))
    J = full.jacobian(q)
    for axes, rows in (("xy", [0, 1]), ("xz", [0, 2]), ("xyz", [0, 1, 2]), ("y,rxryrz", [1, 3, 4, 5])):
        task = "pose" if "r" in axes else "position"
        arm = UrdfArm(PANDA, "panda_link8", task=task, axes=axes)
        assert arm.m == len(rows)
        np.testing.assert_allclose(arm.jacobian(q), J[..., rows, :], atol=1e-15)
    arm = UrdfArm(PANDA, "panda_link8", task="pose")
    assert arm.coordinates[:4] == ("x", "y", "z", "r11") and arm.error_coordinates == ("x", "y", "z", "rx", "ry", "rz")
    assert UrdfArm(packaged_urdf("pendulum4"), "tip", task="pose", axes="xy,rz").coordinates == ("x", "y", "rz")


def test_bad_axes_and_task_name_the_argument() -> None:
    cases = [
        ({"task": "position", "axes": "xy,rz"}, "axes", "task='pose'"),
        ({"task": "pose", "axes": "xyz"}, "axes", "no rotation axis"),
        ({"task": "pose", "axes": "xyz,rxry"}, "axes", "two rotation axes"),
        ({"task": "pose", "axes": "xyz,rz"}, "axes", "panda_joint2"),  # not a planar chain
        ({"task": "velocity"}, "task", "position"),
    ]
    for kwargs, argument, text in cases:
        with pytest.raises(InvalidArgumentError, match=text) as exc:
            UrdfArm(PANDA, "panda_link8", **kwargs)
        assert exc.value.argument == argument


# -- workspace, limits -----------------------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (7,), elements=angles))
def test_reach_bounds_every_tip_position(q: np.ndarray) -> None:
    arm = UrdfArm(PANDA, "panda_hand_tcp")
    expected = 0.316 + 0.0825 + np.hypot(0.0825, 0.384) + 0.088 + 0.107 + 0.1034
    assert arm.reach == pytest.approx(expected, abs=1e-12)
    np.testing.assert_allclose(arm.reach_center, [0, 0, 0.333])
    x = arm.fk(q)
    assert np.linalg.norm(x - arm.reach_center) <= arm.reach
    assert arm.in_workspace(x)


def test_in_workspace_rejects_points_beyond_reach() -> None:
    arm = UrdfArm(PANDA, "panda_link8", task="pose")
    c, r = arm.reach_center, arm.reach
    x = np.zeros((3, 12))
    x[:, 3:] = np.eye(3).ravel()
    x[:, :3] = c + np.array([[0.5 * r, 0, 0], [0, 0, 0.999 * r], [0, 1.01 * r, 0]])
    np.testing.assert_array_equal(arm.in_workspace(x), [True, True, False])
    mixed = UrdfArm.from_xml(MIXED, "tool")
    links = [(0.5, 0, 0.1), (0.3, 0.1, 0), (0, 0.4, 0), (0.2, 0.1, -0.05)]
    assert mixed.reach == pytest.approx(np.linalg.norm(links, axis=1).sum() + 0.4, abs=1e-12)  # + prismatic travel
    lower, upper = mixed.joint_limits
    np.testing.assert_array_equal(lower, [-np.inf, -1.0, -0.2, -2.0])
    np.testing.assert_array_equal(upper, [np.inf, 2.0, 0.4, 2.0])
    assert mixed.within_limits([10.0, 0.0, 0.0, 0.0]) and not mixed.within_limits([0.0, 0.0, 0.5, 0.0])


def test_to_pinocchio_and_pickle() -> None:
    arm = UrdfArm.from_xml(MIXED, "tool", task="pose")
    qp = arm.to_pinocchio([0.3, 0.1, 0.2, -0.4])
    assert qp.shape == (arm.model.nq,)
    np.testing.assert_allclose(qp[:2], [np.cos(0.3), np.sin(0.3)])
    for robot in (arm, UrdfArm(PANDA, "panda_link8", axes="xy")):
        clone = pickle.loads(pickle.dumps(robot))
        q = np.full(robot.n, 0.2)
        np.testing.assert_array_equal(clone.fk(q), robot.fk(q))
        assert repr(clone) == repr(robot)


# -- bad input -------------------------------------------------------------------------------------------
def test_unknown_tip_names_the_frames(tmp_path) -> None:
    with pytest.raises(InvalidArgumentError, match="panda_link0") as exc:
        UrdfArm(PANDA, "panda_link9")
    assert exc.value.argument == "tip" and "'panda_link9'" in str(exc.value)
    with pytest.raises(InvalidArgumentError, match="not on the path") as exc:
        UrdfArm.from_xml(MIXED, "tool", base="side")
    assert exc.value.argument == "base"
    with pytest.raises(InvalidArgumentError, match="no joint moves") as exc:
        UrdfArm(PANDA, "panda_link0")
    assert exc.value.argument == "tip"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("<robot name='x'><link name='a'/>", "not well-formed XML"),
        ("<robt name='x'><link name='a'/></robt>", "needs <robot>"),
        (
            "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
            "<parent link='a'/><child link='b'/></joint></robot>",
            "does not specify limits",
        ),
        ("<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/></joint></robot>", "j"),
    ],
)
def test_malformed_urdf_says_why(tmp_path, text: str, expected: str) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(InvalidArgumentError, match=expected) as exc:
        UrdfArm(path, "b")
    assert exc.value.argument == "path" and "bad.urdf" in str(exc.value)


def test_missing_file_and_unsupported_joints(tmp_path) -> None:
    with pytest.raises(InvalidArgumentError, match="no URDF file") as exc:
        UrdfArm(tmp_path / "absent.urdf", "tip")
    assert exc.value.argument == "path"
    floating = (
        "<robot name='f'><link name='a'/><link name='b'/><link name='c'/>"
        "<joint name='free' type='floating'><parent link='a'/><child link='b'/></joint>"
        "<joint name='hinge' type='continuous'><parent link='b'/><child link='c'/><axis xyz='0 0 1'/></joint></robot>"
    )
    with pytest.raises(InvalidArgumentError, match=r"'free' .* FreeFlyer") as exc:
        UrdfArm.from_xml(floating, "c")
    assert exc.value.argument == "path"
    # the unsupported joint is above the base: the chain from b is fine
    assert UrdfArm.from_xml(floating, "c", base="b").n == 1
