"""The tool-axis peer row of the benchmarks (benchmarks/tool_axis.py) at a small size: the peers see the same tool
as repik, and the closure figures (no timings: those are the benchmark's)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
POINTS = 90
CYCLES = 3


def _tool_axis() -> ModuleType:
    sys.path.insert(0, str(BENCH))
    try:
        import tool_axis
    finally:
        sys.path.remove(str(BENCH))
    if tool_axis.ur5_urdf() is None:
        pytest.skip("example-robot-data's UR5 is not installed (pip install 'repik[bench]')")
    return tool_axis


def _need(module: str, install: str) -> None:
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{module} is not installed (pip install {install})")


def test_peers_see_the_same_tool() -> None:
    """The TCP frame of pink's Pinocchio model and of mink's MuJoCo site is repik's, at random configurations."""
    ta = _tool_axis()
    _need("pinocchio", "pin")
    import pinocchio as pin

    arm, q0, _, targets = ta.workload(points=POINTS)
    assert np.allclose(targets[0, :3], arm.frame_pose(q0)[:3, 3], atol=1e-12)
    model = ta.pink_model(arm)
    data = model.createData()
    fid = model.getFrameId("tcp")
    rng = np.random.default_rng(0)
    qs = np.vstack([q0, rng.uniform(-np.pi, np.pi, (5, arm.n))])
    for q in qs:
        pin.framesForwardKinematics(model, data, arm.to_pinocchio(q))
        assert np.allclose(data.oMf[fid].homogeneous, arm.frame_pose(q), atol=1e-12)
    if importlib.util.find_spec("mujoco") is None:
        return
    import mujoco

    mj = ta.mujoco_model(arm)
    d = mujoco.MjData(mj)
    for q in qs:
        d.qpos[:] = q
        mujoco.mj_kinematics(mj, d)
        T = arm.frame_pose(q)
        assert np.allclose(d.site("tcp").xpos, T[:3, 3], atol=1e-9)
        assert np.allclose(d.site("tcp").xmat.reshape(3, 3), T[:3, :3], atol=1e-9)


@pytest.mark.slow
def test_repik_closes_where_pink_drifts() -> None:
    """repik's augmented cycles close to rounding (< 1e-10 deg after 3 cycles) with every point to 1e-6; pink, on
    the same points to the same residual, ends 1,000x farther from its entry (about 5e-7 deg here)."""
    ta = _tool_axis()
    _need("pink", "pin-pink")
    _need("daqp", "daqp")
    arm, q0, loop, targets = ta.workload(points=POINTS)
    rp = ta.repik_row(arm, q0, loop, ta.POINT_TOL, CYCLES, POINTS)
    assert rp["status"] == "ok", rp
    assert rp["max_error"] < ta.POINT_TOL
    assert rp["closure_1_deg"] < 1e-10
    assert rp[f"closure_{CYCLES}_deg"] < 1e-10
    pk = ta.pink_row(arm, q0, targets, CYCLES)
    assert pk["max_error"] < ta.POINT_TOL
    for key in ("closure_1_deg", f"closure_{CYCLES}_deg"):
        assert np.isfinite(pk[key])
        assert pk[key] > 1e3 * max(rp[key], 1e-13)


@pytest.mark.slow
def test_mink_row_runs_on_the_same_points() -> None:
    """mink's AxisAlignTask row reaches every point to the same residual; its closure is reported, finite."""
    ta = _tool_axis()
    _need("mink", "mink")
    _need("mujoco", "mujoco")
    arm, q0, _, targets = ta.workload(points=POINTS)
    mk = ta.mink_row(arm, q0, targets, CYCLES)
    assert mk["max_error"] < ta.POINT_TOL
    assert np.isfinite(mk["closure_1_deg"]) and np.isfinite(mk[f"closure_{CYCLES}_deg"])
