"""The mounting surface: a half-space obstacle that the base link and the links fixed to it ignore, on the CLI
``--floor Z`` / ``--no-floor``; its distances are coal's, and a search never returns a loop below it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, search
from repik.cli import main
from repik.constraints import HalfSpace, Obstacles, parse_obstacles
from repik.loops import Circle3D
from repik.robots import UrdfArm
from repik.robots.geometry import CollisionGeometry

ELBOW_DOWN = np.deg2rad([0.0, 60.0, 0.0, -90.0, 0.0, 0.0])  # shoulder lifted down: elbow 0.28 m under the base
UPRIGHT = np.deg2rad([0.0, -90.0, 0.0, -90.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def ur5(panda_files: tuple[Path, Path, Path]):
    _, _, share = panda_files
    d = share / "example-robot-data" / "robots" / "ur_description"
    arm = UrdfArm(d / "urdf" / "ur5_robot.urdf", "tool0")
    srdf = d / "srdf" / "ur5.srdf"
    return arm, srdf, CollisionGeometry(arm, srdf=srdf)


def _coal_floor(geo, z, q):
    """The smallest distance from coal between the moving objects at ``q`` and the half-space below ``z``."""
    import coal
    import pinocchio as pin

    data, gd = geo.model.createData(), geo.geometry_model.createData()
    pin.updateGeometryPlacements(geo.model, data, geo.geometry_model, gd, geo.arm.to_pinocchio(q))
    plane = coal.Halfspace(np.array([0.0, 0.0, 1.0]), z)
    best = np.inf
    for g in range(geo.robot_objects):
        if geo.moving[g]:
            M = gd.oMg[g]
            tf = coal.Transform3s(np.asarray(M.rotation), np.asarray(M.translation))
            res = coal.DistanceResult()
            best = min(best, coal.distance(geo.geometry_model.geometryObjects[g].geometry, tf, plane,
                                           coal.Transform3s(), coal.DistanceRequest(), res))  # fmt: skip
    return best


def test_a_ur5_with_its_elbow_under_its_base_plane_collides_with_the_floor(ur5):
    arm, _, geo = ur5
    assert arm.joint_origins(ELBOW_DOWN)[3, 2] < -0.25  # the elbow
    floor = Obstacles(arm, [HalfSpace.floor()], geometry=geo)
    v = floor.check(ELBOW_DOWN[None])
    assert v.status == "collision" and v.bodies[1] == "floor" and v.amount > 0.25
    # the base link dips 3 mm under its own plane (its mesh): ignored, the upright arm is free
    up = floor.check(UPRIGHT[None])
    assert up.status == "ok" and up.obstacle_clearance_bodies[1] == "floor" and up.min_obstacle_clearance > 0
    path = np.linspace(UPRIGHT, ELBOW_DOWN, 60)
    v = floor.check(path)
    assert v.status == "collision" and 0 < v.sample < 59


@settings(max_examples=25, deadline=None)
@given(
    q=st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6),
    z=st.floats(-0.3, 0.3),
    shapes=st.sampled_from(["hulls", "capsules"]),
)
def test_floor_distance_is_coals(ur5, q, z, shapes):
    arm, srdf, geo = ur5
    q = np.asarray(q)
    hull = Obstacles(arm, [HalfSpace.floor(z)], geometry=geo).check(q[None])
    ref = _coal_floor(geo, z, q)
    assert hull.min_obstacle_clearance == pytest.approx(ref, abs=1e-9)
    assert (hull.status == "collision") == (ref <= 0)
    if shapes == "capsules":  # a capsule contains its body: never farther
        caps = CollisionGeometry(arm, srdf=srdf, shapes="capsules")
        assert Obstacles(arm, [HalfSpace.floor(z)], geometry=caps).check(q[None]).min_obstacle_clearance <= ref + 1e-9


def test_halfspace_from_toml_and_its_errors():
    (h,) = parse_obstacles({"halfspace": [{"normal": [0, 0, 2], "offset": -0.1, "name": "table"}]})
    assert h.normal == (0.0, 0.0, 1.0) and h.offset == pytest.approx(-0.05) and h.name == "table"
    with pytest.raises(InvalidArgumentError, match="normal must not be zero"):
        HalfSpace((0.0, 0.0, 0.0))
    with pytest.raises(InvalidArgumentError, match="offset"):
        HalfSpace((0.0, 0.0, 1.0), float("nan"))


def test_a_search_never_returns_a_loop_below_the_floor(ur5):
    """A low circle in front of the UR5: loops with the elbow under the base plane exist; with the floor, the
    best loop keeps every moving body above it (checked with coal at every sample)."""
    arm, _, geo = ur5
    loop = Circle3D((0.35, 0.15, 0.05), (0.0, 0.0, 1.0), 0.08)
    floor = [Obstacles(arm, [HalfSpace.floor()], geometry=geo)]
    free = search(arm, loop, samples=40, refine=0, seed=3, self_collision=False, points=60)
    kept = search(arm, loop, samples=40, refine=0, seed=3, self_collision=False, points=60, constraints=floor)
    assert free.best is not None and kept.best is not None
    assert kept.rejected.get("collision", 0) > 0  # some loops went under it
    assert min(_coal_floor(geo, 0.0, q) for q in kept.best.path) > 0
    assert kept.best.track.obstacle_clearance_bodies[1] == "floor"


def test_cli_floor_options(ur5, capsys):
    arm, _, _ = ur5
    args = ["solve", "--urdf", str(arm.path), "--tip", "tool0", "--circle3d", "0.35,0.15,0.05,0,0,1,0.08",
            "--points", "60", "--no-collision-check"]  # fmt: skip
    up = ["--q-init", "-155.7,-120.6,-109.5,-163.2,-146.6,148.2"]  # elbow 0.46 m over the base
    down = ["--q-init", "-136.1,104.1,129.3,-115.5,-10.9,157.6"]  # elbow 0.32 m under it
    for extra, option in ((["--floor", "0", "--no-floor"], "--no-floor"), (["--floor", "inf"], "--floor")):
        assert main([*args, *up, *extra]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"repik: error: {option}: ") and err.count("\n") == 1
    assert main(["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.5", "--q-init", "0,0,0", "--floor", "0"]) == 2
    assert capsys.readouterr().err.startswith("repik: error: --floor: applies to --urdf robots")
    assert main([*args, *up, "--floor", "0", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["obstacle_clearance_bodies"][1] == "floor" and payload["min_obstacle_clearance_m"] > 0
    assert main([*args, *down, "--json"]) == 0  # no floor: the elbow under the base is not seen
    capsys.readouterr()
    assert main([*args, *down, "--floor", "0", "--json"]) == 1
    payload = json.loads(capsys.readouterr().out)
    assert payload["status"] == "collision" and "floor" in payload["reason"]


def test_a_ur5_loaded_by_name_stands_on_its_base_plane(ur5, capsys):
    """Robots by name stand on their base's plane by default (``--no-floor`` drops it): the UR5 with its elbow
    0.32 m under its base collides with the floor; upright, it keeps above it."""
    pytest.importorskip("repik.robots.registry")
    args = ["solve", "--robot", "ur5", "--circle3d", "0.35,0.15,0.05,0,0,1,0.08", "--points", "60",
            "--no-collision-check", "--json"]  # fmt: skip
    down = ["--q-init=-136.1,104.1,129.3,-115.5,-10.9,157.6"]
    up = ["--q-init=-155.7,-120.6,-109.5,-163.2,-146.6,148.2"]
    assert main([*args, *down]) == 1
    payload = json.loads(capsys.readouterr().out)
    assert payload["status"] == "collision" and payload["obstacle_clearance_bodies"][1] == "floor"
    assert main([*args, *down, "--no-floor"]) == 0
    assert json.loads(capsys.readouterr().out)["obstacle_clearance_bodies"] is None
    assert main([*args, *up]) == 0
    assert json.loads(capsys.readouterr().out)["min_obstacle_clearance_m"] > 0


def test_robots_by_name_are_free_of_their_floor_at_their_ready_pose():
    """The plane goes through the bottom of each robot's base (the rail of the UR5 on a track, 5 cm under its
    carriage), so no robot starts in collision with it."""
    from repik.cli.checks import Checks
    from repik.robots.registry import load, robot_names

    for name in robot_names():
        try:
            arm = load(name)
        except InvalidArgumentError as exc:
            pytest.skip(f"example-robot-data not available: {exc.message}")
        obstacles = [c for c in Checks(no_collision=True).build(arm) if isinstance(c, Obstacles)]
        assert len(obstacles) == 1 and obstacles[0].obstacles[-1].name == "floor"
        q = arm.ready if arm.ready is not None else np.zeros(arm.n)
        assert obstacles[0].check(q[None]).status == "ok", name
