"""Task spaces as objects (repik.tasks): every task's residual and Jacobian against central differences and against
Pinocchio, the compiled kernels against the numpy methods, the tool-axis residual's shape (no false root at the
antipode), the shorthands, and bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import repik
from repik.errors import InvalidArgumentError
from repik.robots.urdf import UrdfArm, packaged_urdf
from repik.tasks import PlanarPose, Pose, Position, Task, ToolAxis, as_task, axis_angle_deg
from repik.tasks.tool_axis import axis_residual, tangent_basis
from repik.tracking import task_kernels

PANDA = packaged_urdf("panda")
#: a bent tool on the Panda's flange: 0.15 m out, tilted 30 deg about x and 10 deg about z (metres, radians)
BENT = (0.02, -0.01, 0.15, np.deg2rad(30.0), 0.0, np.deg2rad(10.0))

angles = st.floats(-np.pi, np.pi, allow_nan=False, allow_infinity=False)
q7 = arrays(np.float64, (7,), elements=angles)

TASKS: list[Task] = [Position(), Position("xz"), Pose(), ToolAxis("z"), ToolAxis("-x"), ToolAxis((0.3, -0.4, 0.5))]


def _arm(task: Task, tcp=BENT, engine: str = "numba") -> UrdfArm:  # type: ignore[no-untyped-def]
    return UrdfArm(PANDA, "panda_link8", task=task, tcp=tcp, engine=engine)  # type: ignore[arg-type]


def fd_jacobian(arm, q: np.ndarray, h: float = 1e-6) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Central differences of ``fk`` in the residual's coordinates at ``q`` (the residual taken from ``fk(q)``)."""
    x0 = arm.fk(q)
    cols = []
    for j in range(arm.n):
        dq = np.zeros(arm.n)
        dq[j] = h
        cols.append((arm.task_error(arm.fk(q + dq), x0) - arm.task_error(arm.fk(q - dq), x0)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("task", TASKS, ids=repr)
@settings(max_examples=25)
@given(q=q7)
def test_jacobian_matches_central_differences(task: Task, q: np.ndarray) -> None:
    arm = _arm(task)
    J = arm.jacobian(q)
    assert J.shape == (task.m, 7)
    np.testing.assert_allclose(J, fd_jacobian(arm, q), atol=1e-6)


def _pinocchio_tcp(arm: UrdfArm) -> tuple[pin.Model, pin.Data, int]:
    """The arm's URDF in Pinocchio with the TCP added as a frame (placement: the tip frame's, then ``arm.tcp``)."""
    model = pin.buildModelFromUrdf(str(arm.path))
    tip = model.frames[model.getFrameId(arm.tip)]
    frame = pin.Frame("tcp", tip.parentJoint, model.getFrameId(arm.tip), tip.placement * pin.SE3(arm.tcp),
                      pin.FrameType.OP_FRAME)  # fmt: skip
    fid = model.addFrame(frame)
    return model, model.createData(), fid


@pytest.mark.parametrize("task", TASKS, ids=repr)
def test_values_and_rows_against_pinocchio(task: Task) -> None:
    """fk and the task Jacobian from Pinocchio's frame placement and LOCAL_WORLD_ALIGNED Jacobian of the TCP."""
    arm = _arm(task)
    model, data, fid = _pinocchio_tcp(arm)
    cols = [model.joints[j].idx_v for j in arm.pinocchio_joint_ids]
    rng = np.random.default_rng(11)
    for q in rng.uniform(-2.5, 2.5, (8, 7)):
        qp = arm.to_pinocchio(q)
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        M = data.oMf[fid]
        J6 = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, cols]
        p, R = M.translation, M.rotation
        np.testing.assert_allclose(arm.frame_pose(q)[:3, 3], p, atol=1e-12)
        x = arm.fk(q)
        k = len(task.position_axes)
        np.testing.assert_allclose(x[:k], p[list(task.position_axes)], atol=1e-12)
        if isinstance(task, ToolAxis):
            z = R @ np.asarray(task.axis)
            np.testing.assert_allclose(x[3:], z, atol=1e-12)
            b1, b2 = tangent_basis(z)
            zdot = np.cross(J6[3:].T, z)  # omega_i x z per joint
            ref = np.vstack([J6[:3], zdot @ b1, zdot @ b2])
        elif isinstance(task, Pose):
            np.testing.assert_allclose(x[k:].reshape(3, 3), R, atol=1e-12)
            ref = J6[list(task.position_axes) + [3, 4, 5]]
        else:
            ref = J6[list(task.position_axes)]
        np.testing.assert_allclose(arm.jacobian(q), ref, atol=1e-10)


@pytest.mark.parametrize("task", TASKS, ids=repr)
def test_numba_and_numpy_engines_agree(task: Task) -> None:
    rng = np.random.default_rng(5)
    q = rng.uniform(-2.5, 2.5, (20, 7))
    a, b = _arm(task, engine="numba"), _arm(task, engine="numpy")
    np.testing.assert_allclose(a.fk(q), b.fk(q), atol=1e-12)
    np.testing.assert_allclose(a.jacobian(q), b.jacobian(q), atol=1e-12)


@pytest.mark.parametrize("task", TASKS, ids=repr)
def test_compiled_residual_matches_the_task(task: Task) -> None:
    """The kernels' residual of every task is the task's own (tool axis: both hemispheres, the antipode)."""
    arm = _arm(task)
    rng = np.random.default_rng(9)
    q = rng.uniform(-2.5, 2.5, (60, 7))
    xt, xc = arm.fk(q), arm.fk(q + rng.uniform(-2.0, 2.0, (60, 7)))
    if isinstance(task, ToolAxis):
        xt[0, 3:] = -xc[0, 3:]  # the exact antipode
    model = task_kernels.kernel_model(arm)
    assert model is not None
    got = np.array([task_kernels.task_error_one(model[1], xt[i], xc[i]) for i in range(60)])
    np.testing.assert_allclose(got, arm.task_error(xt, xc), atol=1e-12)


def test_tracked_loops_agree_between_engines() -> None:
    """A tool-axis loop on the Panda (r = 2) tracked by the compiled kernel and by the numpy engine."""
    arm = _arm(ToolAxis("z"))
    q0 = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    p0 = arm.frame_pose(q0)[:3, 3]
    loop = repik.Circle3D(tuple(p0 - [0.08, 0.0, 0.0]), (0.0, 0.0, 1.0), 0.08)
    a = repik.track_pinv(arm, loop, q0, engine="numba", points=120)
    b = repik.track_pinv(arm, loop, q0, engine="numpy", points=120)
    assert a.status == b.status == "ok"
    np.testing.assert_allclose(a.path, b.path, atol=1e-9)


# -- the tool-axis residual ------------------------------------------------------------------------------
units = arrays(np.float64, (3,), elements=st.floats(-1, 1, allow_nan=False)).filter(lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=200)
@given(t=units, z=units)
def test_axis_residual_norm_grows_with_the_angle(t: np.ndarray, z: np.ndarray) -> None:
    """``|e| = sin(angle)`` up to a right angle and ``2 - sin(angle)`` beyond: zero only where the axes agree."""
    t, z = t / np.linalg.norm(t), z / np.linalg.norm(z)
    e = axis_residual(t, z)
    angle = np.deg2rad(axis_angle_deg(t, z))
    expected = np.sin(angle) if angle <= np.pi / 2 else 2.0 - np.sin(angle)
    assert np.linalg.norm(e) == pytest.approx(expected, abs=1e-12)
    b1, b2 = tangent_basis(z)
    np.testing.assert_allclose([b1 @ z, b2 @ z, b1 @ b2, b1 @ b1, b2 @ b2], [0, 0, 0, 1, 1], atol=1e-12)


def test_axis_residual_at_the_antipode_is_not_a_root() -> None:
    z = np.array([0.0, 0.6, 0.8])
    assert np.linalg.norm(axis_residual(-z, z)) == pytest.approx(2.0)
    assert np.linalg.norm(axis_residual(z, z)) == 0.0


def test_newton_projection_reaches_the_direction_from_far() -> None:
    """An entry whose tool axis points away from the target direction (150 deg) is projected onto it."""
    arm = _arm(ToolAxis("z"))
    q0 = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    x = arm.fk(q0)
    target = x.copy()
    c, s = np.cos(np.deg2rad(150.0)), np.sin(np.deg2rad(150.0))
    target[3:] = c * x[3:] + s * np.cross([1.0, 0.0, 0.0], x[3:]) / np.linalg.norm(np.cross([1.0, 0.0, 0.0], x[3:]))
    target[3:] /= np.linalg.norm(target[3:])
    q, ok = repik.project_to_task(arm, q0, target)
    assert ok
    assert axis_angle_deg(target[3:], arm.fk(q)[3:]) < 1e-8


# -- shorthands, planar arms, bad input ------------------------------------------------------------------
def test_shorthands() -> None:
    assert as_task("position") == Position("xyz")
    assert as_task("position", planar=True) == Position("xy")
    assert as_task("pose") == Pose()
    assert as_task("pose", "xy,rz") == PlanarPose("xy", "rz")
    assert as_task("tool-axis") == ToolAxis("z")
    assert ToolAxis("z") == ToolAxis((0, 0, 5.0))
    assert _arm("tool-axis").task == ToolAxis("z")  # type: ignore[arg-type]
    assert repik.PlanarArm((1, 1, 1), task="pose").task == PlanarPose().bind(_planar_geometry(3))


def _planar_geometry(n: int):  # type: ignore[no-untyped-def]
    from repik.tasks import ChainGeometry

    z = np.zeros((n, 3))
    z[:, 2] = 1.0
    return ChainGeometry(np.ones(n, dtype=bool), z, np.eye(3), tuple(f"j{i}" for i in range(n)))


def test_tasks_are_the_one_place_of_their_coordinates() -> None:
    for task, m, d in ((Position(), 3, 3), (Position("xy"), 2, 2), (Pose(), 6, 12), (ToolAxis(), 5, 6)):
        assert (task.m, task.d) == (m, d)
        assert len(task.coordinates) == d and len(task.error_coordinates) == m
        assert task.describe() and task.to_dict()["name"] == task.name
    arm = _arm(ToolAxis("z"))
    assert (arm.m, arm.d, arm.coordinates) == (5, 6, ("x", "y", "z", "ax", "ay", "az"))


@pytest.mark.parametrize(
    ("make", "argument"),
    [
        (lambda: ToolAxis((0.0, 0.0, 0.0)), "tool_axis"),
        (lambda: ToolAxis((np.nan, 0.0, 1.0)), "tool_axis"),
        (lambda: ToolAxis("w"), "tool_axis"),
        (lambda: as_task("orbit"), "task"),
        (lambda: as_task("pose", "xyz,rxry"), "axes"),
        (lambda: as_task(ToolAxis(), "xyz"), "axes"),
        (lambda: repik.PlanarArm((1, 1, 1), task=ToolAxis()), "task"),
        (lambda: _arm(ToolAxis(), tcp=(0.0, 0.0, 0.1)), "tcp"),
        (lambda: _arm(ToolAxis(), tcp=np.eye(4) * 2), "tcp"),
        (lambda: repik.Circle3D((0, 0, 0), (0, 0, 1), 0.1, tool_direction=(0, 0, 0)), "tool_direction"),
        (lambda: repik.Circle3D((0, 0, 0), (0, 0, 1), 0.1, tool_direction=(np.nan, 0, 1)), "tool_direction"),
    ],
)
def test_bad_input_names_the_argument(make, argument: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidArgumentError) as info:
        make()
    assert info.value.argument == argument


def test_tcp_as_a_transform_equals_the_six_numbers() -> None:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", BENT[3:]).as_matrix()
    T[:3, 3] = BENT[:3]
    q = np.random.default_rng(1).uniform(-2, 2, (5, 7))
    np.testing.assert_allclose(_arm(ToolAxis(), tcp=T).fk(q), _arm(ToolAxis()).fk(q), atol=1e-14)


def test_pickled_arm_keeps_task_and_tcp() -> None:
    import pickle

    arm = _arm(ToolAxis("x"))
    back = pickle.loads(pickle.dumps(arm))
    assert back.task == arm.task
    np.testing.assert_array_equal(back.tcp, arm.tcp)
    q = np.full(7, 0.3)
    np.testing.assert_array_equal(back.fk(q), arm.fk(q))
