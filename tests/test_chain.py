"""The compiled serial-chain kernels against Pinocchio, the numpy reference and finite differences."""

from __future__ import annotations

import dataclasses
import importlib.metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from repik.robots import PlanarArm, UrdfArm, packaged_urdf
from repik.robots.chain import chain_states, planar_chain

#: revolute and prismatic joints mixed, unaligned axes, offsets, a fixed tool joint
SLIDER = """<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/><link name="tool"/>
  <joint name="p1" type="prismatic"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>
  </joint>
  <joint name="r2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.3 0.1 0" rpy="0.2 0.1 0"/><axis xyz="0 1 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="p3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.2 0.1"/><axis xyz="1 0.5 0"/><limit lower="-0.3" upper="0.6" effort="1" velocity="1"/>
  </joint>
  <joint name="r4" type="continuous"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.2 0 0" rpy="-0.3 0.4 0.1"/><axis xyz="1 0 0"/></joint>
  <joint name="t" type="fixed"><parent link="l4"/><child link="tool"/>
    <origin xyz="0.15 0.05 0" rpy="0.1 0 0.2"/></joint>
</robot>
"""


def _erd_panda() -> Path:
    pytest.importorskip("pinocchio")
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install 'repik[bench]')")
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf")))
    if not path.is_file():
        pytest.skip(f"example-robot-data has no Panda URDF at {path}")
    return path


def _arms() -> dict[str, UrdfArm]:
    return {
        "panda": UrdfArm(packaged_urdf("panda"), "panda_link8", task="pose"),
        "slider": UrdfArm.from_xml(SLIDER, "tool", task="pose"),
        "slider_base": UrdfArm.from_xml(SLIDER, "tool", base="l1", task="pose"),
    }


def _pinocchio(arm: UrdfArm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip pose (4, 4) in the base frame and Jacobian (6, n) from Pinocchio, LOCAL_WORLD_ALIGNED."""
    model = arm.model
    data = model.createData()
    qp = arm.to_pinocchio(q)
    fid = model.getFrameId(arm.tip)
    pin.framesForwardKinematics(model, data, qp)
    J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)
    J = J[:, [model.joints[j].idx_v for j in arm.pinocchio_joint_ids]]
    M = data.oMf[fid]
    if arm.base is not None:
        Mb = data.oMf[model.getFrameId(arm.base)]
        M = Mb.inverse() * M
        J = np.vstack([Mb.rotation.T @ J[:3], Mb.rotation.T @ J[3:]])
    return M.homogeneous, J


def _check_against_pinocchio(arm: UrdfArm, q: np.ndarray) -> None:
    T = arm.frame_pose(q)
    x = arm.fk(q)
    J = arm.jacobian(q)
    for qi, Ti, xi, Ji in zip(q, T, x, J, strict=True):
        T_ref, J_ref = _pinocchio(arm, qi)
        np.testing.assert_allclose(Ti, T_ref, atol=1e-12)
        np.testing.assert_allclose(xi, np.concatenate([T_ref[:3, 3], T_ref[:3, :3].ravel()]), atol=1e-12)
        np.testing.assert_allclose(Ji, J_ref, atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "slider", "slider_base"])
def test_compiled_chain_matches_pinocchio(name: str) -> None:
    arm = _arms()[name]
    assert arm.engine == "numba"
    q = np.random.default_rng(3).uniform(-2.5, 2.5, (40, arm.n))
    _check_against_pinocchio(arm, q)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, (4,), elements=st.floats(-6.0, 6.0)))
def test_compiled_chain_matches_pinocchio_on_any_configuration(q: np.ndarray) -> None:
    """Revolute, prismatic and continuous joints, with and without a base frame: any q, within 1e-12 of
    Pinocchio (the chain from the base frame l1 has the last three joints)."""
    arms = _arms()
    _check_against_pinocchio(arms["slider"], q[None, :])
    _check_against_pinocchio(arms["slider_base"], q[None, 1:])


def test_compiled_chain_matches_pinocchio_on_example_robot_data_panda() -> None:
    arm = UrdfArm(_erd_panda(), "panda_link8", task="pose")
    q = np.random.default_rng(4).uniform(-2.5, 2.5, (40, arm.n))
    _check_against_pinocchio(arm, q)


@pytest.mark.parametrize("name", ["panda", "slider", "slider_base"])
@pytest.mark.parametrize("axes", [None, "xz", "xyz"])
def test_engines_agree_on_every_task(name: str, axes: str | None) -> None:
    src = _arms()[name]
    task = "pose" if axes is None else "position"
    a = UrdfArm.from_xml(src._xml, src.tip, base=src.base, task=task, axes=axes)  # type: ignore[arg-type]
    b = UrdfArm.from_xml(src._xml, src.tip, base=src.base, task=task, axes=axes, engine="numpy")  # type: ignore[arg-type]
    q = np.random.default_rng(5).uniform(-2.0, 2.0, (3, 4, a.n))  # a leading batch shape
    np.testing.assert_allclose(a.fk(q), b.fk(q), atol=1e-13)
    np.testing.assert_allclose(a.jacobian(q), b.jacobian(q), atol=1e-13)
    np.testing.assert_allclose(a.joint_origins(q), b.joint_origins(q), atol=1e-13)
    assert a.jacobian(q).shape == (3, 4, a.m, a.n)


def test_large_batches_run_in_parallel_and_agree() -> None:
    arm = _arms()["panda"]
    ref = UrdfArm(packaged_urdf("panda"), "panda_link8", task="pose", engine="numpy")
    q = np.random.default_rng(6).uniform(-2.0, 2.0, (3000, 7))  # above the parallel threshold
    np.testing.assert_allclose(arm.jacobian(q), ref.jacobian(q), atol=1e-13)
    np.testing.assert_allclose(arm.fk(q), ref.fk(q), atol=1e-13)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (4,), elements=st.floats(-3.0, 3.0)))
def test_jacobian_is_the_derivative_of_the_pose(q: np.ndarray) -> None:
    """Central differences: linear rows from the position, angular rows from dR R^T (the base-frame rates)."""
    arm = _arms()["slider"]
    J = arm.jacobian(q)
    h = 1e-6
    for c in range(arm.n):
        dq = np.zeros(arm.n)
        dq[c] = h
        Tp, Tm = arm.frame_pose(q + dq), arm.frame_pose(q - dq)
        dp = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ arm.frame_pose(q)[:3, :3].T
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(J[:3, c], dp, atol=1e-7)
        np.testing.assert_allclose(J[3:, c], w, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (7,), elements=st.floats(-np.pi, np.pi)))
def test_pose_task_error_is_the_so3_log(q: np.ndarray) -> None:
    """The rotation error of a pose task is ``log3(R_target R^T)`` (Pinocchio's log3), in the base frame."""
    arm = _arms()["panda"]
    rng = np.random.default_rng(int(abs(q[0]) * 1e6) % 2**32)
    target = arm.fk(q + rng.normal(scale=0.3, size=7))
    e = arm.task_error(target, arm.fk(q))
    Rt = target[3:].reshape(3, 3)
    Rc = arm.fk(q)[3:].reshape(3, 3)
    np.testing.assert_allclose(e[3:], pin.log3(Rt @ Rc.T), atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (5,), elements=st.floats(-np.pi, np.pi)))
def test_planar_chain_is_the_planar_arm(q: np.ndarray) -> None:
    """The closed-form planar kernel and the general chain kernel agree with PlanarArm (eq. 40)."""
    arm = PlanarArm((1.0, 0.7, 1.3, 0.5, 0.9), task="pose")
    chain = planar_chain(np.asarray(arm.link_lengths))
    general = dataclasses.replace(chain, planar=False)  # the same chain through the general kernel
    for c in (chain, general):
        _, _, p, R, J = chain_states(c, q[None], rows=(0, 1, 5))
        assert J is not None
        np.testing.assert_allclose(p[0, :2], arm.fk(q)[:2], atol=1e-13)
        np.testing.assert_allclose(np.arctan2(R[0, 1, 0], R[0, 0, 0]), np.angle(np.exp(1j * q.sum())), atol=1e-12)
        np.testing.assert_allclose(J[0], arm.jacobian(q), atol=1e-13)
