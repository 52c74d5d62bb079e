"""``repik solve --urdf FILE --tip FRAME [--axes ...]``: the same JSON as for planar arms, spatial loops,
and one-line errors (exit 2) naming the option."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from repik.cli import main
from repik.cli._robot import make_robot_and_loop
from repik.errors import InvalidArgumentError
from repik.loops import Circle, Circle3D, Polyline, Spline3D
from repik.robots.planar import PlanarArm
from repik.robots.urdf import UrdfArm, packaged_urdf

Q_READY = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.78])


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, Any, str]:
    code = main(["solve", *args])
    out = capsys.readouterr()
    payload = json.loads(out.out) if out.out.strip().startswith("{") else None
    return code, payload, out.err


#: the acceptance figure, 1e-9 in radians (and unitless numbers); degree fields compare to the same angle
ATOL = 1e-9
ATOL_DEG = float(np.rad2deg(ATOL))


def assert_same_json(a: Any, b: Any, *, atol: float = ATOL, where: str = "") -> None:
    """Same keys and strings; numbers within ``atol`` (``ATOL_DEG`` under a key ending in ``_deg``)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for k in a:
            assert_same_json(a[k], b[k], atol=ATOL_DEG if k.endswith("_deg") else atol, where=f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for i, (u, v) in enumerate(zip(a, b, strict=True)):
            assert_same_json(u, v, atol=atol, where=f"{where}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert abs(a - b) <= atol, (where, a, b)
    else:
        assert a == b, (where, a, b)


def _deg(q: np.ndarray) -> str:
    return ",".join(f"{v:.12f}" for v in np.rad2deg(q))


# -- same JSON as the planar arm -------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["augmented", "pinv"])
def test_urdf_pendulum_gives_the_planar_json(capsys, method: str) -> None:
    common = ["--circle", "1.5,0.5,0.9", "--q-init", "51,-34,-52", "--method", method, "--json"]
    code_a, planar, _ = run(capsys, "--arm", "1,1,1", *common)
    path = str(packaged_urdf("pendulum3"))
    code_b, urdf, _ = run(capsys, "--urdf", path, "--tip", "tip", "--axes", "xy", *common)
    assert code_a == code_b == 0
    assert planar["status"] == "ok"
    assert_same_json(planar, urdf)


def test_urdf_pendulum_pose_task_gives_the_planar_json(capsys) -> None:
    # an entry reaching x(0) = (2.5, 0.5) with the tip at 30 deg (projected by pseudo-inverse Newton)
    q0 = "84.78642184,-94.2983564,-46.64950075,86.16143532"
    common = ["--task", "pose", "--circle", "2.0,0.5,0.5", "--orientation", "30", "--points", "120", "--q-init", q0]
    code_a, planar, _ = run(capsys, "--arm", "1,1,1,1", *common, "--json")
    code_b, urdf, _ = run(capsys, "--urdf", "pendulum4", "--tip", "tip", "--axes", "xy,rz", *common, "--json")
    assert code_a == code_b == 0 and planar["status"] == "ok"
    assert_same_json(planar, urdf)


# -- spatial loops on the 7-joint arm --------------------------------------------------------------------
def _panda_circle(task: str = "position") -> tuple[UrdfArm, Circle3D, str]:
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8", task=task)
    x0 = arm.fk(Q_READY)
    normal, radius = (0.0, 1.0, 1.0), 0.1
    u = Circle3D((0, 0, 0), normal, radius).start_direction
    center = x0[:3] - radius * u
    spec = ",".join(f"{v:.15g}" for v in (*center, *normal, radius))
    return arm, Circle3D(center, normal, radius), spec


@pytest.mark.slow
def test_circle3d_on_the_panda(capsys) -> None:
    arm, _, spec = _panda_circle()
    code, payload, _ = run(
        capsys, "--urdf", "panda", "--tip", "panda_link8", "--circle3d", spec, "--q-init", _deg(Q_READY), "--json"
    )
    assert code == 0 and payload["status"] == "ok"
    assert payload["closure_deg"] <= 1e-8
    _, planar, _ = run(capsys, "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "51,-34,-52", "--json")
    assert payload.keys() == planar.keys()
    assert len(payload["coefficients"]) == arm.n - arm.m
    code, pinv, _ = run(
        capsys, "--urdf", "panda", "--tip", "panda_link8", "--circle3d", spec, "--q-init", _deg(Q_READY),
        "--method", "pinv", "--json",
    )  # fmt: skip
    assert code == 0 and pinv["closure_deg"] > 0.1  # the pseudo-inverse drift, reported


def test_pose_task_with_rpy_on_the_panda(capsys) -> None:
    arm, _, spec = _panda_circle("pose")
    R = arm.fk(Q_READY)[3:].reshape(3, 3)
    rpy = ",".join(f"{v:.12f}" for v in Rotation.from_matrix(R).as_euler("xyz", degrees=True))
    args = ["--urdf", "panda", "--tip", "panda_link8", "--task", "pose", "--circle3d", spec, "--points", "120"]
    code, payload, _ = run(capsys, *args, "--rpy", rpy, "--q-init", _deg(Q_READY), "--json")
    assert code == 0 and payload["status"] == "ok"
    assert payload["closure_deg"] <= 1e-8 and len(payload["coefficients"]) == 1
    code, _, err = run(capsys, *args, "--q-init", _deg(Q_READY))
    assert code == 2 and "--rpy" in err


@pytest.mark.slow
def test_loop_csv_on_the_panda(capsys, tmp_path) -> None:
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    x0 = arm.fk(Q_READY)
    offsets = np.array([[0, 0, 0], [-0.05, 0.08, 0.02], [-0.12, 0.0, 0.05], [-0.05, -0.08, 0.02]])
    csv = tmp_path / "loop.csv"
    csv.write_text("x,y,z\n" + "\n".join(",".join(f"{v:.15g}" for v in x0 + o) for o in offsets) + "\n")
    base = ["--urdf", "panda", "--tip", "panda_link8", "--loop-csv", str(csv), "--q-init", _deg(Q_READY)]
    for interpolation in ("linear", "spline"):
        code, payload, _ = run(capsys, *base, "--interpolation", interpolation, "--points", "120", "--json")
        assert code == 0 and payload["status"] == "ok" and payload["closure_deg"] <= 1e-8


def test_make_robot_and_loop_is_reusable(tmp_path) -> None:
    robot, loop = make_robot_and_loop(arm="1,1,1", circle="1.5,0.5,0.9")
    assert isinstance(robot, PlanarArm) and isinstance(loop, Circle)
    robot, loop = make_robot_and_loop(urdf="pendulum4", tip="tip", axes="xy,rz", task="pose", circle="2,0.5,0.5",
                                      orientation=30.0)  # fmt: skip
    assert isinstance(robot, UrdfArm) and robot.m == 3 and loop(0.0)[2] == pytest.approx(np.pi / 6)
    robot, loop = make_robot_and_loop(urdf="panda", tip="panda_link8", task="pose", circle3d="0.4,0,0.5,0,0,1,0.1",
                                      rpy="180,0,0")  # fmt: skip
    assert isinstance(loop, Circle3D) and loop.dim == robot.d == 12
    np.testing.assert_allclose(loop.orientation, np.diag([1.0, -1.0, -1.0]), atol=1e-15)
    csv = tmp_path / "p.csv"
    csv.write_text("x,y,orientation_deg\n2.5,0.5,10\n2,1,20\n1.5,0.5,30\n")
    _, loop = make_robot_and_loop(urdf="pendulum3", tip="tip", axes="xy", loop_csv=str(csv))
    assert isinstance(loop, Polyline) and loop.dim == 2
    csv.write_text(
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0.4,0,0.5,180,0,0\n0.3,0.1,0.5,180,0,10\n0.3,-0.1,0.5,180,0,-10\n"
    )
    _, loop = make_robot_and_loop(urdf="panda", tip="panda_link8", loop_csv=str(csv))
    assert isinstance(loop, Spline3D) and loop.dim == 3  # a position task drops the orientation columns
    _, loop = make_robot_and_loop(urdf="panda", tip="panda_link8", task="pose", loop_csv=str(csv))
    assert loop.dim == 12


# -- errors ----------------------------------------------------------------------------------------------
def test_errors_name_the_option(capsys, tmp_path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/>")
    q7 = _deg(Q_READY)
    panda = ["--urdf", "panda", "--tip", "panda_link8"]
    cases = [
        (["--urdf", "panda", "--tip", "hand", "--circle3d", "0.4,0,0.5,0,0,1,0.1", "--q-init", q7], "--tip"),
        (["--urdf", str(bad), "--tip", "a", "--circle3d", "0.4,0,0.5,0,0,1,0.1", "--q-init", q7], "--urdf"),
        (["--urdf", str(tmp_path / "none.urdf"), "--tip", "a", "--circle", "1,1,1", "--q-init", "0"], "--urdf"),
        (["--urdf", "panda", "--arm", "1,1", "--tip", "panda_link8", "--circle", "1,0,1"], "--urdf"),
        (["--urdf", "panda", "--circle3d", "0.4,0,0.5,0,0,1,0.1", "--q-init", q7], "--tip"),
        ([*panda, "--circle", "0.4,0,0.1", "--q-init", q7], "--circle"),
        (["--arm", "1,1,1", "--circle3d", "1,1,0,0,0,1,0.5", "--q-init", "0,0,0"], "--circle3d"),
        (["--arm", "1,1,1", "--axes", "xy", "--circle", "1.5,0.5,0.9", "--q-init", "0,0,0"], "--axes"),
        ([*panda, "--axes", "xyq", "--circle", "1,0,1", "--q-init", q7], "--axes"),
        ([*panda, "--circle3d", "0.4,0,0.5,0,0,1", "--q-init", q7], "--circle3d"),
        ([*panda, "--circle3d", "0.4,0,0.5,0,0,0,0.1", "--q-init", q7], "--circle3d"),
        ([*panda, "--circle3d", "0.4,0,0.5,0,0,1,0.1", "--rpy", "0,0,0",
          "--q-init", q7], "--rpy"),
        ([*panda, "--circle3d", "0.4,0,0.5,0,0,1,0.1", "--q-init", "1,2"],
         "--q-init"),
        ([*panda, "--circle3d", "0.4,0,0.5,0,0,1,0.1", "--interpolation", "spline", "--q-init", q7],
         "--interpolation"),
        ([*panda, "--circle3d", "0.4,0,0.5,0,0,1,0.1", "--plot", str(tmp_path / "p.png"), "--q-init", q7],
         "--plot"),
    ]  # fmt: skip
    for args, option in cases:
        code, payload, err = run(capsys, *args)
        assert code == 2, (args, err)
        assert payload is None
        assert err.startswith("repik: error: ") and err.count("\n") == 1, err
        assert option in err, (option, err)
    code, _, err = run(capsys, "--urdf", "panda", "--tip", "hand", "--circle3d", "0.4,0,0.5,0,0,1,0.1", "--q-init", q7)
    assert "'hand'" in err and "panda_link0" in err  # the message lists the robot's links


def test_loop_outside_the_workspace_and_unreachable_loop(capsys) -> None:
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    x0 = arm.fk(Q_READY)
    # 1.12 m from the shoulder at s = 0.5: outside the ball of reach, bad input
    far = ",".join(f"{v:.15g}" for v in (x0[0], x0[1] - 0.5, x0[2], 1, 0, 0, 0.5))
    code, _, err = run(capsys, "--urdf", "panda", "--tip", "panda_link8", "--circle3d", far, "--q-init", _deg(Q_READY))
    assert code == 2 and "leaves the workspace" in err
    # inside the ball of reach (0.92 m from the shoulder at s = 0.5, reach 0.986 m) but beyond what the arm can
    # reach: a failed run, exit 1, with its JSON
    spec = ",".join(f"{v:.15g}" for v in (x0[0], x0[1] - 0.385, x0[2], 1, 0, 0, 0.385))
    assert np.linalg.norm(x0 - [0, 0.77, 0] - arm.reach_center) < arm.reach
    code, payload, _ = run(
        capsys, "--urdf", "panda", "--tip", "panda_link8", "--circle3d", spec, "--q-init", _deg(Q_READY),
        "--points", "90", "--json",
    )  # fmt: skip
    assert code == 1
    assert payload["status"] == "no_convergence" and "at s = " in payload["reason"]
    with pytest.raises(InvalidArgumentError):
        make_robot_and_loop(urdf="panda", tip="panda_link8", circle3d=spec, circle="1,1,1")
