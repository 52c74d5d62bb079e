"""Time parametrisation of a closed joint path: periodic spline, periodic time-optimal law, constant tool speed,
exports (repik.trajectory)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, RepikError, Trajectory, solve, time_parametrize
from repik.loops import Circle, Circle3D
from repik.robots import PlanarArm, UrdfArm, packaged_urdf
from repik.status import Status
from repik.trajectory import PeriodicJointPath, cycle_times, plot_trajectory

ARM3 = PlanarArm((1.0, 1.0, 1.0))
LOOP3 = Circle((1.5, 0.5), 0.9)
ENTRY3 = np.deg2rad([51.0, -34.0, -52.0])
PANDA_READY_DEG = (0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0)
REL = 1e-6  # limits hold within this relative margin at every sample
UNIT = {"vmax": 1.0, "amax": 1.0}  # the paper's planar arms carry no rate limits: unit ones, given


@pytest.fixture(scope="module")
def planar() -> tuple[object, object]:
    res = solve(ARM3, LOOP3, ENTRY3, points=180)
    assert res.ok
    return res, time_parametrize(ARM3, res, loop=LOOP3, gridpoints=600, **UNIT)


@pytest.fixture(scope="module")
def panda() -> tuple[UrdfArm, Circle3D, object, Trajectory]:
    """The packaged Panda from its ready pose, tip panda_link8, circle of radius 0.1 m through the tip (normal
    z), 360 points, solved with repik.solve; then timed under the Panda's published limits."""
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    q0 = np.deg2rad(PANDA_READY_DEG)
    u = Circle3D((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.1).start_direction
    loop = Circle3D(arm.fk(q0) - 0.1 * u, (0.0, 0.0, 1.0), 0.1)
    res = solve(arm, loop, q0, points=360)
    assert res.ok
    return arm, loop, res, time_parametrize(arm, res, loop=loop)


@pytest.fixture(params=["planar", pytest.param("panda", marks=pytest.mark.slow)])
def case(request: pytest.FixtureRequest) -> tuple[object, object, Trajectory]:
    """``(robot, loop, trajectory)``: the paper's 3-link arm (unit limits) and the Panda circle (its limits)."""
    if request.param == "planar":
        return ARM3, LOOP3, request.getfixturevalue("planar")[1]
    arm, loop, _, traj = request.getfixturevalue("panda")
    return arm, loop, traj


# -- the robot's limits ----------------------------------------------------------------------------------
def test_panda_ships_franka_rate_limits() -> None:
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    np.testing.assert_array_equal(arm.velocity_limits, [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
    np.testing.assert_array_equal(arm.acceleration_limits, [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
    pendulum = UrdfArm(packaged_urdf("pendulum3"), "tip")
    assert np.all(np.isinf(pendulum.velocity_limits)) and np.all(np.isinf(pendulum.acceleration_limits))


def test_urdf_rate_limits_are_read_per_joint() -> None:
    """``<limit velocity>`` through Pinocchio, the ``acceleration`` attribute from the XML; a zero velocity or a
    missing acceleration is no limit (inf), and a joint without any is an error naming the joint and the argument
    (no silent default; an acceleration that is not a positive number is an error: tests/test_fuzz_io.py)."""
    joint = (
        '<joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{j}"/>'
        '<origin xyz="{x} 0 0"/><axis xyz="0 0 1"/>{limit}</joint>'
    )
    limits = [
        '<limit lower="-3" upper="3" effort="1" velocity="1.5" acceleration="4"/>',
        '<limit lower="-3" upper="3" effort="1" velocity="0"/>',
        "",
    ]
    kinds = ["revolute", "revolute", "continuous"]
    body = "".join(
        joint.format(i=i, j=i + 1, kind=kinds[i], x=0.0 if i == 0 else 1.0, limit=limits[i]) for i in range(3)
    )
    links = "".join(f'<link name="l{i}"/>' for i in range(5))
    tip = '<joint name="tip" type="fixed"><parent link="l3"/><child link="l4"/><origin xyz="1 0 0"/></joint>'
    arm = UrdfArm.from_xml(f'<robot name="r">{links}{body}{tip}</robot>', "l4", axes="xy")
    np.testing.assert_array_equal(arm.velocity_limits, [1.5, np.inf, np.inf])
    np.testing.assert_array_equal(arm.acceleration_limits, [4.0, np.inf, np.inf])
    from repik.trajectory import resolve_limits

    with pytest.raises(InvalidArgumentError) as err:
        resolve_limits(arm)
    assert err.value.argument == "vmax" and "j1, j2" in err.value.message and "j0" not in err.value.message
    with pytest.raises(InvalidArgumentError) as err:
        resolve_limits(arm, vmax=1.0)
    assert err.value.argument == "amax" and "j1, j2" in err.value.message
    resolved = resolve_limits(arm, vmax=2.0, amax=3.0)
    assert resolved.velocity_source == resolved.acceleration_source == "user"


def test_a_robot_without_rate_limits_needs_them_given(planar: tuple[object, Trajectory]) -> None:
    """No silent default: a planar arm has no rate limits; without vmax/amax the error names the argument."""
    with pytest.raises(InvalidArgumentError) as err:
        time_parametrize(ARM3, planar[0])
    assert err.value.argument == "vmax" and "any joint" in err.value.message
    with pytest.raises(InvalidArgumentError) as err:
        time_parametrize(ARM3, planar[0], vmax=1.0)
    assert err.value.argument == "amax"
    traj = planar[1]
    assert traj.velocity_limit_source == traj.acceleration_limit_source == "user"
    np.testing.assert_array_equal(traj.vmax, 1.0)
    np.testing.assert_array_equal(traj.amax, 1.0)


# -- the periodic spline ---------------------------------------------------------------------------------
def test_spline_is_periodic_c2_and_interpolates() -> None:
    s = np.linspace(0.0, 1.0, 41)
    path = np.stack([np.cos(2 * np.pi * s), np.sin(4 * np.pi * s) + 0.3, 0.2 * np.cos(2 * np.pi * s) ** 2], -1)
    spline = PeriodicJointPath(path)
    np.testing.assert_allclose(spline(s), path, atol=1e-14)
    for order in (0, 1, 2):
        np.testing.assert_allclose(spline(1.0 - 1e-13, order), spline(0.0, order), atol=1e-8)
        np.testing.assert_allclose(spline(s + 2.0, order), spline(s, order), atol=1e-12)
    with pytest.raises(InvalidArgumentError) as err:
        PeriodicJointPath(path[:-3])
    assert err.value.argument == "path" and "not closed" in err.value.message


# -- limits, seam, task error ----------------------------------------------------------------------------
def test_limits_hold_at_every_sample(case: tuple[object, object, Trajectory]) -> None:
    traj = case[2]
    assert traj.ok
    assert np.all(np.abs(traj.qd) <= traj.vmax * (1 + REL))
    assert np.all(np.abs(traj.qdd) <= traj.amax * (1 + REL))
    # time-optimal: some joint is at a limit (it is not merely slow)
    top = max(traj.peak_velocity_ratio.max(), traj.peak_acceleration_ratio.max())
    assert 0.999 <= top <= 1.0 + REL
    # the smoothed law (continuous accelerations) costs a few per cent against toppra's time-optimal one
    optimum = traj.details["time_optimal_cycle_time_s"]
    assert traj.cycle_time_s >= optimum and traj.details["smoothness_cost"] < 0.05
    assert traj.cycle_time_s == pytest.approx(optimum * (1 + traj.details["smoothness_cost"]), rel=1e-12)
    dt = np.diff(traj.t)
    assert traj.t[0] == 0.0 and np.all(dt <= 1e-3 + 1e-15)  # at least 1 kHz
    np.testing.assert_allclose(dt, traj.cycle_time_s / len(traj.t), rtol=1e-9)


def test_finite_differences_of_the_samples_match(case: tuple[object, object, Trajectory]) -> None:
    """qd is the derivative of q and qdd that of qd: on the 1 kHz samples (wrapping across the seam) and with
    a fine step through at(). qdd jumps between segments of the time law, so its difference quotient (the
    mean of qdd over the step) is checked to lie between the values of qdd at the ends of the step."""
    traj = case[2]
    dt = traj.cycle_time_s / len(traj.t)
    fd_v = (np.roll(traj.q, -1, 0) - np.roll(traj.q, 1, 0)) / (2 * dt)
    np.testing.assert_allclose(fd_v, traj.qd, atol=2e-3 * traj.vmax.max())
    for h, q_tol in ((dt, 2e-3), (1e-5, 1e-5)):
        t = traj.t
        q_m, qd_m, qdd_m = traj.at(t - h)
        q_p, qd_p, qdd_p = traj.at(t + h)
        np.testing.assert_allclose((q_p - q_m) / (2 * h), traj.qd, atol=q_tol * traj.vmax.max())
        fd_a = (qd_p - qd_m) / (2 * h)
        lo = np.minimum(np.minimum(qdd_m, qdd_p), traj.qdd)
        hi = np.maximum(np.maximum(qdd_m, qdd_p), traj.qdd)
        slack = (200 * h) * traj.amax
        assert np.all((fd_a >= lo - slack) & (fd_a <= hi + slack))
    # a wrong acceleration formula (the q' u term dropped) would not pass
    assert np.max(np.abs(traj.qdd)) > 0.5 * traj.amax.min()


def test_seam_is_continuous(case: tuple[object, object, Trajectory]) -> None:
    traj = case[2]
    T = traj.cycle_time_s
    end, start = traj.at(T * (1 - 1e-14)), traj.at(0.0)
    assert np.max(np.abs(end[0] - start[0])) <= 1e-6
    assert np.max(np.abs(end[1] - start[1])) <= 1e-6
    # both sides of the seam within the acceleration limits (the samples next to it)
    for side in (end[2], start[2]):
        assert np.all(np.abs(side) <= traj.amax * (1 + REL))
    # the arm does not stop at the seam
    assert np.max(np.abs(start[1])) > 0.05 * traj.vmax.max()
    assert traj.details["seam_path_velocity"] > 0.0
    np.testing.assert_allclose(traj.at(traj.t + 3 * T)[0], traj.q, atol=1e-12)  # at() wraps


def test_tool_stays_on_the_loop(case: tuple[object, object, Trajectory]) -> None:
    robot, loop, traj = case
    np.testing.assert_allclose(robot.fk(traj.q), loop(traj.s), atol=1e-6)  # type: ignore[attr-defined, operator]
    assert traj.max_task_error <= 1e-6


@pytest.mark.slow
def test_panda_circle_dense_task_error(panda: tuple[object, ...]) -> None:
    _, _, res, traj = panda
    assert traj.ok and traj.mode == "time-optimal"
    assert len(traj.t) >= 1000 * traj.cycle_time_s
    assert traj.max_task_error <= 1e-5
    assert traj.length_deg == pytest.approx(res.length_deg, rel=1e-12)


def _middle_of_three(spline: PeriodicJointPath, vmax: np.ndarray, amax: np.ndarray, steps: int) -> tuple[float, float]:
    """toppra on three consecutive cycles from rest to rest: the middle cycle's duration and seam velocity."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    class Three(toppra.interpolator.AbstractGeometricPath):  # type: ignore[misc]
        def __call__(self, s: object, order: int = 0) -> object:
            return spline(s, order)

        @property
        def dof(self) -> int:
            return spline.n

        @property
        def path_interval(self) -> object:
            return np.array([0.0, 3.0])

    grid = np.linspace(0.0, 3.0, 3 * steps + 1)
    limits = [constraint.JointVelocityConstraint(vmax), constraint.JointAccelerationConstraint(amax)]
    sd = algo.TOPPRA(limits, Three(), gridpoints=grid, solver_wrapper="seidel").compute_parameterization(0, 0)[1]
    t = np.concatenate([[0.0], np.cumsum(2 * np.diff(grid) / (sd[1:] + sd[:-1]))])
    return float(t[2 * steps] - t[steps]), float(sd[steps])


@pytest.mark.slow
def test_periodic_cycle_is_the_middle_of_three(panda: tuple[object, ...]) -> None:
    """The seam velocity found as a fixed point gives the cycle toppra finds in the middle of three
    consecutive cycles run from rest to rest; stopping at the seam is slower."""
    traj = panda[3]
    middle, seam = _middle_of_three(traj.path, traj.vmax, traj.amax, 1000)
    assert traj.details["time_optimal_cycle_time_s"] == pytest.approx(middle, rel=1e-4)
    assert middle < traj.cycle_time_s < 1.05 * middle  # the price of continuous accelerations
    assert seam == pytest.approx(traj.details["seam_path_velocity"], rel=1e-4)
    assert traj.details["stop_and_go_cycle_time_s"] > 1.05 * traj.cycle_time_s


def test_periodic_cycle_where_the_seam_velocity_binds() -> None:
    """A loop that runs fast through the seam and slow half a cycle away: the largest velocity the limits allow
    at the seam cannot be kept over the cycle, the fixed point lies below it, and still matches the middle of
    three cycles."""
    s = np.linspace(0.0, 1.0, 201)
    phi = 2 * np.pi * (s - 0.5 * np.sin(2 * np.pi * s) / (2 * np.pi))
    path = np.stack([0.6 * np.cos(phi), 0.4 * np.sin(phi), 0.3 * np.sin(2 * phi)], -1)
    path[-1] = path[0]
    traj = time_parametrize(ARM3, path, gridpoints=600, **UNIT)
    assert traj.details["seam_passes"] > 1
    middle, seam = _middle_of_three(traj.path, traj.vmax, traj.amax, 600)
    assert traj.details["time_optimal_cycle_time_s"] == pytest.approx(middle, rel=1e-4)
    assert middle < traj.cycle_time_s < 1.06 * middle  # the price of continuous accelerations
    assert seam == pytest.approx(traj.details["seam_path_velocity"], rel=1e-4)
    start, end = traj.at(0.0), traj.at(traj.cycle_time_s * (1 - 1e-14))
    assert np.max(np.abs(end[1] - start[1])) <= 1e-6


@settings(max_examples=6)
@given(st.floats(0.3, 3.0))
def test_cycle_time_scales_with_the_limits(c: float) -> None:
    """Velocity limits times c and acceleration limits times c^2 make the optimal cycle c times faster."""
    s = np.linspace(0.0, 1.0, 61)
    path = np.stack([0.6 * np.cos(2 * np.pi * s), 0.4 * np.sin(2 * np.pi * s), 0.3 * np.sin(4 * np.pi * s)], -1)
    base = time_parametrize(ARM3, path, vmax=[1.0, 2.0, 1.5], amax=[3.0, 2.0, 4.0], gridpoints=300)
    fast = time_parametrize(ARM3, path, vmax=c * np.array([1.0, 2.0, 1.5]), amax=c**2 * np.array([3.0, 2.0, 4.0]),
                            gridpoints=300)  # fmt: skip
    assert fast.cycle_time_s == pytest.approx(base.cycle_time_s / c, rel=1e-5)


# -- tool speed ------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_tool_speed_limit_holds(panda: tuple[object, ...]) -> None:
    arm, loop, res, fastest = panda
    traj = time_parametrize(arm, res, loop=loop, max_tool_speed=0.3)
    assert traj.tool_speed_range[1] <= 0.3 * (1 + REL)
    assert traj.tool_speed_range[1] >= 0.3 * (1 - 1e-3)  # the limit is what binds
    assert traj.cycle_time_s > fastest.cycle_time_s
    tool = np.linalg.norm(np.einsum("kmn,kn->km", arm.jacobian(traj.q), traj.qd), axis=-1)
    assert tool.max() <= 0.3 * (1 + REL)


@pytest.mark.slow
def test_constant_tool_speed(panda: tuple[object, ...]) -> None:
    arm, loop, res, _ = panda
    traj = time_parametrize(arm, res, loop=loop, tool_speed=0.25)
    assert traj.mode == "constant-tool-speed"
    lo, hi = traj.tool_speed_range
    assert 0.25 * (1 - 1e-4) <= lo <= hi <= 0.25 * (1 + 1e-4)
    assert traj.cycle_time_s == pytest.approx(2 * np.pi * 0.1 / 0.25, rel=1e-4)  # the circle's length / speed
    assert np.all(np.abs(traj.qd) <= traj.vmax * (1 + REL))
    assert np.all(np.abs(traj.qdd) <= traj.amax * (1 + REL))


@pytest.mark.slow
def test_constant_tool_speed_too_fast_names_joint_s_and_feasible_speed(panda: tuple[object, ...]) -> None:
    arm, loop, res, _ = panda
    with pytest.raises(InvalidArgumentError) as err:
        time_parametrize(arm, res, loop=loop, tool_speed=2.0)
    assert err.value.argument == "tool_speed"
    msg = err.value.message
    assert "'panda_joint" in msg and "at s = " in msg and "m/s" in msg
    feasible = float(msg.split("highest feasible constant tool speed is ")[1].split()[0])
    assert 0.05 < feasible < 2.0
    ok = time_parametrize(arm, res, loop=loop, tool_speed=feasible)  # the speed it offers works
    assert ok.ok and max(ok.peak_velocity_ratio.max(), ok.peak_acceleration_ratio.max()) >= 0.99
    with pytest.raises(InvalidArgumentError):
        time_parametrize(arm, res, loop=loop, tool_speed=feasible * 1.01)


# -- outputs ---------------------------------------------------------------------------------------------
def test_csv_dict_and_plot(planar: tuple[object, Trajectory], tmp_path: object) -> None:
    traj = planar[1]
    out = traj.write_csv(tmp_path / "cycle.csv")  # type: ignore[operator]
    lines = out.read_text().splitlines()
    assert lines[0] == "t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3"
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table, np.column_stack([traj.t, traj.q, traj.qd, traj.qdd]))
    d = json.loads(json.dumps(traj.to_dict()))
    for key in ("status", "cycle_time_s", "peak_velocity_ratio", "peak_acceleration_ratio", "max_task_error",
                "length_deg"):  # fmt: skip
        assert key in d
    assert d["status"] == "ok" and len(d["peak_velocity_ratio"]) == 3
    assert d["cycle_time_s"] == traj.cycle_time_s
    png = plot_trajectory(traj, tmp_path / "cycle.png")  # type: ignore[operator]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- bad input -------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"vmax": [1.0, 1.0]}, "vmax"),
        ({"amax": [1.0, -1.0, 1.0]}, "amax"),
        ({"vmax": float("nan")}, "vmax"),
        ({"tool_speed": 0.0}, "tool_speed"),
        ({"tool_speed": 0.1, "max_tool_speed": 0.2}, "max_tool_speed"),
        ({"gridpoints": 2}, "gridpoints"),
        ({"loop": Circle3D((0, 0, 0), (0, 0, 1), 1.0)}, "loop"),
    ],
)
def test_bad_arguments_name_themselves(planar: tuple[object, Trajectory], kwargs: dict, argument: str) -> None:
    with pytest.raises(InvalidArgumentError) as err:
        time_parametrize(ARM3, planar[0], **{**UNIT, **kwargs})
    assert err.value.argument == argument


def test_bad_paths() -> None:
    with pytest.raises(InvalidArgumentError) as err:
        time_parametrize(ARM3, np.zeros((10, 4)), **UNIT)
    assert err.value.argument == "path"
    open_path = np.linspace([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 20)
    with pytest.raises(InvalidArgumentError) as err:
        time_parametrize(ARM3, open_path, **UNIT)
    assert "not closed" in err.value.message


def test_cycle_times_of_a_batch(planar: tuple[object, Trajectory]) -> None:
    res, traj = planar
    paths = np.stack([res.path, res.path, np.full_like(res.path, np.nan)])
    times = cycle_times(ARM3, paths, mask=[True, False, True], gridpoints=600, **UNIT)
    assert times.shape == (3,)
    assert times[0] == pytest.approx(traj.details["time_optimal_cycle_time_s"], rel=1e-12)
    assert np.isnan(times[1]) and np.isnan(times[2])


def test_a_failed_timing_is_a_status(planar: tuple[object, Trajectory], monkeypatch: pytest.MonkeyPatch) -> None:
    import repik.trajectory.parametrize as module

    monkeypatch.setattr(module, "periodic_time_optimal_law", lambda *a, **k: (None, {"reason": "toppra gave up"}))
    traj = time_parametrize(ARM3, planar[0], **UNIT)
    assert traj.status == Status.TIMING_FAILED and not traj.ok and traj.reason == "toppra gave up"
    assert traj.q.shape == (0, 3) and np.isnan(traj.cycle_time_s)
    d = json.loads(json.dumps(traj.to_dict()))
    assert d["status"] == "timing_failed" and d["cycle_time_s"] is None
    with pytest.raises(RepikError):
        traj.at(0.0)


def test_the_smooth_law_s_quintic_hermite_is_scipy_s() -> None:
    """The Bernstein coefficients written at once equal scipy's ``BPoly.from_derivatives``, values and first two
    derivatives (to rounding), and are C2 across the breakpoints."""
    from scipy.interpolate import BPoly

    from repik.trajectory.smooth import _quintic_hermite

    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.1, 1.0, 20))
    y, dy, ddy = rng.normal(size=(3, 20))
    ours, scipys = _quintic_hermite(t, y, dy, ddy), BPoly.from_derivatives(t, np.column_stack([y, dy, ddy]))
    grid = np.linspace(t[0], t[-1], 1001)
    for order in range(3):
        np.testing.assert_allclose(ours(grid, order), scipys(grid, order), atol=1e-11)
        np.testing.assert_allclose(ours(t[1:-1] - 1e-12, order), ours(t[1:-1] + 1e-12, order), atol=1e-6)  # jerk 2e-12
    np.testing.assert_allclose(np.stack([ours(t, k) for k in range(3)]), np.stack([y, dy, ddy]), atol=1e-11)
