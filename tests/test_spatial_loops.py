"""Spatial X-loops (Circle3D, Spline3D) and every algorithm of repik on a 7-joint arm from URDF."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

import repik
import repik.nullspace
import repik.task
from repik.augmentation import fit_augmentation
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.loops import Circle3D, Spline3D, rpy_matrix, sample_loop
from repik.robots.urdf import UrdfArm, packaged_urdf

PANDA = packaged_urdf("panda")
#: an entry inside the Panda's joint limits (the "ready" posture of the robotics toolbox, with q6 = 2.0)
Q_READY = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.78])

vectors = arrays(np.float64, (3,), elements=st.floats(-2.0, 2.0)).filter(lambda v: np.linalg.norm(v) > 1e-3)


def _circle_through(point: np.ndarray, normal, radius: float, orientation=None) -> Circle3D:
    """The Circle3D with x(0) = point."""
    u = Circle3D((0, 0, 0), normal, radius).start_direction
    return Circle3D(point - radius * u, normal, radius, orientation=orientation)


# -- Circle3D --------------------------------------------------------------------------------------------
@settings(max_examples=50, deadline=None)
@given(vectors, vectors, st.floats(0.01, 3.0), arrays(np.float64, (20,), elements=st.floats(0.0, 1.0)))
def test_circle3d_geometry(center: np.ndarray, normal: np.ndarray, radius: float, s: np.ndarray) -> None:
    loop = Circle3D(center, normal, radius)
    nv = normal / np.linalg.norm(normal)
    x = loop(s)
    assert x.shape == (20, 3) and loop.dim == 3
    np.testing.assert_allclose((x - center) @ nv, 0.0, atol=1e-12)  # in the plane
    np.testing.assert_allclose(np.linalg.norm(x - center, axis=1), radius, rtol=1e-12)  # on the circle
    np.testing.assert_allclose(loop(0.0), loop(1.0), atol=1e-12)
    np.testing.assert_allclose(loop(0.0), center + radius * loop.start_direction, atol=1e-12)
    # counter-clockwise about the normal: (x(s) - c) x (x(s + ds) - c) points along n
    a, b = loop(s) - center, loop(s + 1e-3) - center
    assert np.all(np.cross(a, b) @ nv > 0)


def test_circle3d_in_the_xy_plane_is_the_planar_circle() -> None:
    s = np.linspace(0, 1, 37)
    x3 = Circle3D((1.5, 0.5, 0.25), (0, 0, 2.0), 0.9)(s)
    np.testing.assert_allclose(x3[:, :2], repik.loops.Circle((1.5, 0.5), 0.9)(s), atol=1e-15)
    np.testing.assert_allclose(x3[:, 2], 0.25)
    # a normal along x starts the circle on the y axis
    np.testing.assert_allclose(Circle3D((0, 0, 0), (1, 0, 0), 2.0).start_direction, [0, 1, 0])


def test_circle3d_orientation_and_errors() -> None:
    R = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]).as_matrix()
    for given_ in (R, Rotation.from_matrix(R)):
        loop = Circle3D((0, 0, 1), (0, 1, 1), 0.3, orientation=given_)
        x = sample_loop(loop, 12)
        assert loop.dim == 12 and x.shape == (13, 12)
        np.testing.assert_allclose(x[:, 3:], np.broadcast_to(R.ravel(), (13, 9)), atol=1e-15)
    for kwargs, argument in (
        ({"normal": (0, 0, 0)}, "normal"),
        ({"radius": -1.0}, "radius"),
        ({"orientation": np.diag([1.0, 1.0, -1.0])}, "orientation"),
        ({"orientation": 2 * np.eye(3)}, "orientation"),
        ({"center": (1.0, 2.0)}, "center"),
    ):
        args = {"center": (0, 0, 0), "normal": (0, 0, 1), "radius": 1.0} | kwargs
        with pytest.raises(InvalidArgumentError) as exc:
            Circle3D(**args)
        assert exc.value.argument == argument


# -- Spline3D --------------------------------------------------------------------------------------------
WAYPOINTS = np.array([[0.5, 0.0, 0.5], [0.4, 0.2, 0.6], [0.3, 0.05, 0.55], [0.35, -0.15, 0.45], [0.45, -0.1, 0.4]])


def test_spline_passes_through_the_waypoints_and_is_smooth_across_s0() -> None:
    loop = Spline3D(WAYPOINTS)
    np.testing.assert_allclose(loop(loop.knots), np.vstack([WAYPOINTS, WAYPOINTS[:1]]), atol=1e-15)
    np.testing.assert_array_equal(loop(0.0), WAYPOINTS[0])
    # second differences across the seam s = 0 = 1 are O(h^2) for the periodic spline, O(h) for the polyline
    for h in (1e-2, 1e-3):
        second = np.linalg.norm(loop(h) - 2 * loop(0.0) + loop(1.0 - h)) / h**2
        assert second < 100.0
        lin = Spline3D(WAYPOINTS, interpolation="linear")
        kink = np.linalg.norm(lin(h) - 2 * lin(0.0) + lin(1.0 - h)) / h**2
        assert kink > 0.5 / h
    # s outside [0, 1] wraps, s = 1 is the first waypoint again
    np.testing.assert_allclose(loop(np.array([1.25, -0.75])), loop(np.array([0.25, 0.25])), atol=1e-12)
    np.testing.assert_allclose(loop(1.0), WAYPOINTS[0], atol=1e-15)


def test_linear_spline_is_the_polyline() -> None:
    s = np.linspace(0, 1, 101)
    linear = Spline3D(WAYPOINTS, interpolation="linear")
    np.testing.assert_allclose(linear(s), repik.loops.Polyline(WAYPOINTS)(s), atol=1e-15)


def test_orientations_are_slerped_along_the_loop() -> None:
    rots = Rotation.from_euler("xyz", [[0, 0, 0], [0.4, 0, 0.2], [0.4, 0.5, 0.9], [-0.3, 0.2, 2.0], [0, 0.1, -0.4]])
    loop = Spline3D(WAYPOINTS, rots)
    assert loop.dim == 12
    k = loop.knots
    at_knots = loop(k)[:, 3:].reshape(-1, 3, 3)
    expected = np.concatenate([rots.as_matrix(), rots[:1].as_matrix()])
    np.testing.assert_allclose(at_knots, expected, atol=1e-12)
    # on each segment, including the closing one (last waypoint -> first), the rotation follows the geodesic
    for i in range(len(WAYPOINTS)):
        Ra, Rb = expected[i], expected[i + 1]
        total = Rotation.from_matrix(Rb @ Ra.T).magnitude()
        for t in (0.25, 0.5, 0.8):
            Rs = loop(k[i] + t * (k[i + 1] - k[i]))[3:].reshape(3, 3)
            assert Rotation.from_matrix(Rs @ Ra.T).magnitude() == pytest.approx(t * total, abs=1e-9)
            assert Rotation.from_matrix(Rb @ Rs.T).magnitude() == pytest.approx((1 - t) * total, abs=1e-9)
    constant = Spline3D(WAYPOINTS, rots[2])
    np.testing.assert_allclose(constant(np.linspace(0, 1, 9))[:, 3:], np.tile(rots[2].as_matrix().ravel(), (9, 1)))


def test_spline_from_csv(tmp_path) -> None:
    rpy = np.array([[0, 0, 0], [10, 0, 20], [10, 30, 90], [-20, 10, 120], [0, 5, -30]], dtype=float)
    path = tmp_path / "loop.csv"
    lines = ["yaw_deg,x,y,z,roll_deg,pitch_deg"]  # columns in any order when named
    lines += [f"{r[2]},{w[0]},{w[1]},{w[2]},{r[0]},{r[1]}" for w, r in zip(WAYPOINTS, rpy, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    loop = Spline3D.from_csv(path)
    np.testing.assert_allclose(loop(0.0)[:3], WAYPOINTS[0])  # the first row is x(0)
    for i, (r, p, y) in enumerate(np.deg2rad(rpy)):  # URDF roll-pitch-yaw, as Pinocchio reads it
        np.testing.assert_allclose(loop.orientations[i], pin.rpy.rpyToMatrix(r, p, y), atol=1e-12)
        np.testing.assert_allclose(rpy_matrix(r, p, y), pin.rpy.rpyToMatrix(r, p, y), atol=1e-12)
    bare = tmp_path / "bare.csv"
    bare.write_text("\n".join(",".join(str(v) for v in w) for w in WAYPOINTS))
    np.testing.assert_allclose(
        Spline3D.from_csv(bare, interpolation="linear")(0.3), Spline3D(WAYPOINTS, interpolation="linear")(0.3)
    )


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("x,y,z,roll_deg\n0,0,0,1\n1,0,0,1\n0,1,0,1\n", "pitch_deg"),
        ("x,y\n0,0\n1,0\n0,1\n", "lacks column"),
        ("0,0,0,1\n1,0,0,1\n0,1,0,1\n", "got 4"),
        ("0,0,0\n1,0,a\n0,1,0\n", "not numeric"),
        ("0,0,0\n1,0,0\n", "at least 3 waypoints"),
        ("0,0,0\n1,0,0\n1,0,0\n0,1,0\n", "coincide"),
    ],
)
def test_spline_csv_errors(tmp_path, text: str, match: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InvalidArgumentError, match=match):
        Spline3D.from_csv(path)


def test_spline_argument_errors() -> None:
    with pytest.raises(InvalidArgumentError) as exc:
        Spline3D(WAYPOINTS[:, :2])
    assert exc.value.argument == "waypoints"
    with pytest.raises(InvalidArgumentError) as exc:
        Spline3D(WAYPOINTS, interpolation="akima")
    assert exc.value.argument == "interpolation"
    with pytest.raises(InvalidArgumentError) as exc:
        Spline3D(WAYPOINTS, np.stack([np.eye(3)] * 3))
    assert exc.value.argument == "orientations"


# -- every algorithm on the 7-joint arm ------------------------------------------------------------------
@pytest.mark.slow
def test_panda_position_task_augmented_loop_closes_pinv_drifts() -> None:
    """Acceptance: position task (m = 3, r = 4), a tilted 3D circle inside the workspace."""
    arm = UrdfArm(PANDA, "panda_link8")
    loop = _circle_through(arm.fk(Q_READY), (0.3, -0.2, 1.0), 0.12)
    res = repik.solve(arm, loop, Q_READY)
    assert res.status == "ok", res.reason
    assert res.closure_deg <= 1e-8
    assert res.track.max_tracking_error < 1e-9
    pinv = repik.track_pinv(arm, loop, Q_READY)
    assert pinv.status == "ok"
    assert pinv.closure_deg > 0.1  # the pseudo-inverse loop does not close (measured 6.8 deg)
    assert arm.within_limits(res.path).all()


@pytest.mark.slow
def test_panda_pose_task_augmented_loop_closes_pinv_drifts() -> None:
    """Acceptance: pose task (m = 6, r = 1), the same kind of circle with the tool orientation held."""
    arm = UrdfArm(PANDA, "panda_link8", task="pose")
    x0 = arm.fk(Q_READY)
    loop = _circle_through(x0[:3], (0.3, -0.2, 1.0), 0.12, orientation=x0[3:].reshape(3, 3))
    res = repik.solve(arm, loop, Q_READY)
    assert res.status == "ok", res.reason
    assert res.closure_deg <= 1e-8
    path_x = arm.fk(res.path)
    np.testing.assert_allclose(path_x[:, 3:], np.broadcast_to(x0[3:], path_x[:, 3:].shape), atol=1e-9)
    pinv = repik.track_pinv(arm, loop, Q_READY)
    assert pinv.status == "ok"
    assert pinv.closure_deg > 0.1  # measured 12.9 deg


@pytest.mark.slow
@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_every_family_closes_on_the_panda(family: str) -> None:
    arm = UrdfArm(PANDA, "panda_link8")
    loop = _circle_through(arm.fk(Q_READY), (0.0, 1.0, 1.0), 0.08)
    region = Q_READY + np.random.default_rng(5).normal(scale=0.05, size=(9, 7))  # configurations near q_init
    aug, crit = fit_augmentation(arm, region, family)
    assert aug.r == 4 and np.isfinite(crit)
    tr = repik.track_augmented(arm, loop, Q_READY, aug, points=60)
    assert tr.status == "ok", tr.reason
    assert tr.closure_deg <= 1e-8
    res = repik.solve(arm, loop, Q_READY, family=family, points=60, max_iterations=3)
    assert res.status == "ok", res.reason
    assert res.closure_deg <= 1e-8


def test_solve_many_on_the_panda_matches_single_runs() -> None:
    arm = UrdfArm(PANDA, "panda_link8")
    x0 = arm.fk(Q_READY)
    loop = _circle_through(x0, (0.0, 0.0, 1.0), 0.1)
    # a second entry on the same self-motion manifold: move along the null space, project back
    N = repik.nullspace.null_space_rows(arm.jacobian(Q_READY))
    q_other, ok = repik.task.project_to_task(arm, Q_READY + 0.3 * N[0], x0)
    assert ok
    batch = repik.solve_many(arm, loop, np.stack([Q_READY, q_other]), points=90)
    for i, q in enumerate((Q_READY, q_other)):
        single = repik.solve(arm, loop, q, points=90)
        assert batch[i].status == single.status == "ok"
        assert batch[i].length == pytest.approx(single.length, abs=1e-9)


def test_loop_outside_the_reach_is_bad_input() -> None:
    arm = UrdfArm(PANDA, "panda_link8")
    x0 = arm.fk(Q_READY)
    loop = _circle_through(x0, (1.0, 0.0, 0.0), 0.5)  # x(0.5) = x(0) - (0, 1, 0): 1.12 m from the shoulder
    with pytest.raises(InvalidArgumentError, match="leaves the workspace") as exc:
        repik.solve(arm, loop, Q_READY)
    assert exc.value.argument == "loop"
    with pytest.raises(InvalidArgumentError, match="task coordinates") as exc:
        repik.track_pinv(arm, repik.loops.Circle((0.4, 0.0), 0.1), Q_READY)  # a planar loop for an xyz task
    assert exc.value.argument == "loop"


def test_unreachable_point_inside_the_reach_ball_is_a_status() -> None:
    """The ball test is only necessary: a point 0.89 m from the shoulder passes it (reach 0.986 m) but the
    Panda's flange cannot get there; the tracker says where it failed instead of raising."""
    arm = UrdfArm(PANDA, "panda_link8")
    x0 = arm.fk(Q_READY)
    far = x0 + np.array([0.4, 0.0, 0.0])
    loop = Spline3D([x0, x0 + [0.2, 0.1, 0.0], far, x0 + [0.2, -0.1, 0.0]], interpolation="linear")
    assert np.linalg.norm(far - arm.reach_center) == pytest.approx(0.89, abs=0.01)
    assert np.linalg.norm(far - arm.reach_center) < arm.reach
    for result in (repik.track_pinv(arm, loop, Q_READY, points=90), repik.solve(arm, loop, Q_READY, points=90)):
        assert result.status in ("no_convergence", "singular_jacobian", "singular_augmented_jacobian", "joint_jump")
        assert "at s = " in result.reason


@pytest.mark.slow
def test_entry_search_runs_on_the_panda() -> None:
    """Random entries projected by Newton onto x(0), the joint limits as acceptability, the full algorithm on
    each accepted entry, refinement on the self-motion manifold: the best loop is closed and within limits."""
    from repik.entry import search

    arm = UrdfArm(PANDA, "panda_link8")
    loop = _circle_through(arm.fk(Q_READY), (0.3, -0.2, 1.0), 0.12)
    res = search(arm, loop, samples=16, refine=2, refine_rounds=3, points=60)
    assert res.generated == 16 and res.passed >= 1
    assert res.best is not None and res.best.status == "ok"
    assert res.best.closure_deg <= 1e-8
    assert arm.within_limits(res.best.path).all()
    np.testing.assert_allclose(arm.fk(res.best.path), sample_loop(loop, 60), atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("task", ["position", "pose"])
def test_optimal_loop_runs_on_the_panda(task: str) -> None:
    """The constraint form (direct transcription) on the 7-joint arm: a closed loop on the X-loop, no longer than
    the section-4 loop it starts from."""
    arm = UrdfArm(PANDA, "panda_link8", task=task)
    x0 = arm.fk(Q_READY)
    orientation = None if task == "position" else x0[3:].reshape(3, 3)
    loop = _circle_through(x0[:3], (0.3, -0.2, 1.0), 0.12, orientation=orientation)
    opt = repik.optimal_loop(arm, loop, points=60, starts=Q_READY, max_starts=2)
    assert opt.status == "ok", opt.reason
    np.testing.assert_array_equal(opt.path[-1], opt.path[0])
    assert opt.max_tracking_error < 1e-9
    e = arm.task_error(sample_loop(loop, 60), arm.fk(opt.path))
    assert np.abs(e).max() < 1e-9
    assert opt.length <= repik.solve(arm, loop, Q_READY, points=60).length + 1e-12
