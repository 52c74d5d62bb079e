"""Planar pendula, eq. (40): forward kinematics, analytic Jacobian, batch shapes, argument checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError
from repik.robots import Kinematics, PlanarArm
from repik.robots.base import wrap_angle

ANGLE = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False, allow_infinity=False)
LINK = st.floats(0.05, 3.0, allow_nan=False, allow_infinity=False)


@st.composite
def arms_and_q(draw: st.DrawFn, task: str = "position") -> tuple[PlanarArm, np.ndarray]:
    n = draw(st.integers(2 if task == "position" else 4, 7))
    links = draw(st.lists(LINK, min_size=n, max_size=n))
    q = draw(st.lists(ANGLE, min_size=n, max_size=n))
    return PlanarArm(tuple(links), task=task), np.array(q)  # type: ignore[arg-type]


def fd_jacobian(arm: PlanarArm, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of fk, taken in task_error coordinates (the coordinates of the Newton residual)."""
    cols = []
    for j in range(arm.n):
        dq = np.zeros(arm.n)
        dq[j] = h
        cols.append(arm.task_error(arm.fk(q + dq), arm.fk(q - dq)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_fk_n3_is_eq40_written_out() -> None:
    a1, a2, a3 = 0.7, 1.3, 0.4
    arm = PlanarArm((a1, a2, a3))
    for q1, q2, q3 in [(0.3, -1.1, 2.0), (-2.5, 0.4, 0.9), (0.0, 0.0, 0.0), (math.pi, -math.pi / 2, 0.1)]:
        x = a1 * math.cos(q1) + a2 * math.cos(q1 + q2) + a3 * math.cos(q1 + q2 + q3)
        y = a1 * math.sin(q1) + a2 * math.sin(q1 + q2) + a3 * math.sin(q1 + q2 + q3)
        np.testing.assert_allclose(arm.fk([q1, q2, q3]), [x, y], atol=1e-15)
        pose = PlanarArm((a1, a2, a3, 1.0), task="pose").fk([q1, q2, q3, 0.5])
        np.testing.assert_allclose(pose[:2], [x + math.cos(q1 + q2 + q3 + 0.5), y + math.sin(q1 + q2 + q3 + 0.5)])
        assert pose[2] == pytest.approx(q1 + q2 + q3 + 0.5)


def test_paper_example_of_notes() -> None:
    """The paper's Table 1 entry q = (51, -34, -52) deg with unit links reaches (2.404, 0.496)."""
    x = PlanarArm((1.0, 1.0, 1.0)).fk(np.deg2rad([51.0, -34.0, -52.0]))
    np.testing.assert_allclose(x, [2.404, 0.496], atol=1e-3)


def test_jacobian_n2_is_the_derivative_of_eq10() -> None:
    """First row of the 2-link Jacobian is eq. (10): [-a1 s1 - a2 s12, -a2 s12]."""
    a1, a2, q1, q2 = 1.2, 0.8, 0.4, -1.3
    J = PlanarArm((a1, a2)).jacobian([q1, q2])
    np.testing.assert_allclose(J[0], [-a1 * math.sin(q1) - a2 * math.sin(q1 + q2), -a2 * math.sin(q1 + q2)])
    np.testing.assert_allclose(J[1], [a1 * math.cos(q1) + a2 * math.cos(q1 + q2), a2 * math.cos(q1 + q2)])


@settings(max_examples=60)
@given(arms_and_q("position"))
def test_jacobian_matches_central_differences_position(case: tuple[PlanarArm, np.ndarray]) -> None:
    arm, q = case
    J = arm.jacobian(q)
    assert J.shape == (2, arm.n)
    np.testing.assert_allclose(J, fd_jacobian(arm, q), atol=1e-7 * max(1.0, arm.reach))


@settings(max_examples=40)
@given(arms_and_q("pose"))
def test_jacobian_matches_central_differences_pose(case: tuple[PlanarArm, np.ndarray]) -> None:
    arm, q = case
    J = arm.jacobian(q)
    assert J.shape == (3, arm.n)
    np.testing.assert_allclose(J, fd_jacobian(arm, q), atol=1e-7 * max(1.0, arm.reach))
    np.testing.assert_array_equal(J[2], np.ones(arm.n))


@pytest.mark.parametrize("task", ["position", "pose"])
@pytest.mark.parametrize("shape", [(), (5,), (3, 4)])
def test_batch_shapes_equal_per_element(task: str, shape: tuple[int, ...], rng: np.random.Generator) -> None:
    arm = PlanarArm((1.0, 0.8, 1.3, 0.6, 0.9), task=task)  # type: ignore[arg-type]
    q = rng.uniform(-np.pi, np.pi, shape + (arm.n,))
    x, J, P = arm.fk(q), arm.jacobian(q), arm.joint_positions(q)
    assert x.shape == shape + (arm.m,)
    assert J.shape == shape + (arm.m, arm.n)
    assert P.shape == shape + (arm.n + 1, 2)
    for idx in np.ndindex(*shape):
        np.testing.assert_allclose(x[idx], arm.fk(q[idx]), rtol=0, atol=1e-14)
        np.testing.assert_allclose(J[idx], arm.jacobian(q[idx]), rtol=0, atol=1e-14)
        np.testing.assert_allclose(P[idx], arm.joint_positions(q[idx]), rtol=0, atol=1e-14)


@settings(max_examples=60)
@given(a=ANGLE, b=ANGLE)
def test_pose_task_error_wraps_orientation(a: float, b: float) -> None:
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0), task="pose")
    e = arm.task_error([2.0, 0.5, a], [1.5, 0.25, b])
    np.testing.assert_allclose(e[:2], [0.5, 0.25])
    assert -math.pi <= e[2] < math.pi
    # the same angle modulo 2 pi
    assert math.isclose(math.cos(e[2]), math.cos(a - b), abs_tol=1e-12)
    assert math.isclose(math.sin(e[2]), math.sin(a - b), abs_tol=1e-12)


def test_pose_task_error_takes_the_short_way_round() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0), task="pose")
    e = arm.task_error([0.0, 0.0, math.pi - 0.1], [0.0, 0.0, -math.pi + 0.1])
    assert e[2] == pytest.approx(-0.2)
    # a position task does not wrap anything
    e2 = PlanarArm((1.0, 1.0, 1.0)).task_error([7.0, 0.0], [0.0, 0.0])
    np.testing.assert_array_equal(e2, [7.0, 0.0])


def test_wrap_angle_range() -> None:
    v = wrap_angle(np.array([-3 * math.pi, -math.pi, 0.0, math.pi, 2.5 * math.pi]))
    assert np.all((v >= -math.pi) & (v < math.pi))
    np.testing.assert_allclose(np.cos(v), np.cos([-3 * math.pi, -math.pi, 0.0, math.pi, 2.5 * math.pi]), atol=1e-15)


@settings(max_examples=40)
@given(arms_and_q("position"))
def test_joint_positions_tip_equals_fk(case: tuple[PlanarArm, np.ndarray]) -> None:
    arm, q = case
    P = arm.joint_positions(q)
    np.testing.assert_array_equal(P[0], [0.0, 0.0])
    np.testing.assert_allclose(P[-1], arm.fk(q), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(np.diff(P, axis=0), axis=1), arm.link_lengths, rtol=1e-12)


def test_reach_and_workspace() -> None:
    arm = PlanarArm((1.0, 2.0, 0.5))
    assert arm.reach == pytest.approx(3.5)
    assert arm.inner_reach == pytest.approx(0.5)
    assert PlanarArm((1.0, 1.0, 1.0)).inner_reach == 0.0
    inside = arm.in_workspace(np.array([[1.0, 0.0], [0.0, 3.4], [0.2, 0.2], [3.6, 0.0]]))
    np.testing.assert_array_equal(inside, [True, True, False, False])


def test_planar_arm_implements_the_protocol() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    assert isinstance(arm, Kinematics)
    assert (arm.n, arm.m) == (3, 2)
    assert PlanarArm((1.0,) * 5, task="pose").m == 3


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"link_lengths": (1.0,)}, "link_lengths"),
        ({"link_lengths": ()}, "link_lengths"),
        ({"link_lengths": (1.0, 0.0, 1.0)}, "link_lengths"),
        ({"link_lengths": (1.0, -2.0)}, "link_lengths"),
        ({"link_lengths": (1.0, float("nan"), 1.0)}, "link_lengths"),
        ({"link_lengths": (1.0, float("inf"))}, "link_lengths"),
        ({"link_lengths": ("a", 1.0)}, "link_lengths"),
        ({"link_lengths": ((1.0, 1.0), (1.0, 1.0))}, "link_lengths"),
        ({"link_lengths": (1.0, 1.0, 1.0), "task": "orientation"}, "task"),
    ],
)
def test_bad_arm_arguments_name_the_argument(kwargs: dict[str, object], argument: str) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        PlanarArm(**kwargs)  # type: ignore[arg-type]
    assert info.value.argument == argument
    assert str(info.value).startswith(argument)


@pytest.mark.parametrize("method", ["fk", "jacobian", "joint_positions"])
@pytest.mark.parametrize(
    "q",
    [np.zeros(4), np.zeros((2, 2)), np.array([0.1, float("nan"), 0.2]), np.array(0.3), [0.1, "x", 0.2]],
    ids=["too-long", "wrong-last-dim", "nan", "scalar", "not-numeric"],
)
def test_bad_q_names_q(method: str, q: object) -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    with pytest.raises(InvalidArgumentError) as info:
        getattr(arm, method)(q)
    assert info.value.argument == "q"
