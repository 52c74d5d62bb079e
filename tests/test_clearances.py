"""Clearances that say what they measure: the self clearance (two bodies of the robot) and the obstacle clearance
(a body and an obstacle) apart, each equal to coal's distance for the same geometry."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from repik.cli import main
from repik.constraints import Box, Obstacles, SelfCollision, Sphere, check_all
from repik.robots import UrdfArm
from repik.robots.geometry import CollisionGeometry

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture(scope="module")
def panda(panda_files: tuple[Path, Path, Path]):
    urdf, srdf, _ = panda_files
    arm = UrdfArm(urdf, "panda_hand_tcp")
    return arm, srdf, CollisionGeometry(arm, srdf=srdf)


def _coal_minimum(geo, pairs, obstacles, path):
    """The smallest distance over ``pairs`` (robot object, robot object or obstacle index ``-1 - o``) along
    ``path``, from coal itself: the robot's convex objects placed by Pinocchio, the obstacles as coal shapes."""
    import coal
    import pinocchio as pin

    gm, model = geo.geometry_model, geo.model
    data, gd = model.createData(), gm.createData()
    world = pin.SE3(*geo.world_base)
    shapes = []
    for ob in obstacles:
        if ob.kind == "sphere":
            shapes.append((coal.Sphere(ob.radius), world * pin.SE3(np.eye(3), np.asarray(ob.center))))
        else:
            shapes.append((coal.Box(*ob.size), world * pin.SE3(ob.rotation, np.asarray(ob.center))))
    best, where = np.inf, None
    for q in arm_q(geo, path):
        pin.updateGeometryPlacements(model, data, gm, gd, q)
        for a, b in pairs:
            g1, t1 = gm.geometryObjects[a].geometry, gd.oMg[a]
            g2, t2 = (gm.geometryObjects[b].geometry, gd.oMg[b]) if b >= 0 else shapes[-1 - b]
            res = coal.DistanceResult()
            d = coal.distance(g1, _tf(t1), g2, _tf(t2), coal.DistanceRequest(), res)
            if d < best:
                best, where = d, (a, b)
    return best, where


def _tf(M):
    import coal

    return coal.Transform3s(np.asarray(M.rotation), np.asarray(M.translation))


def arm_q(geo, path):
    return geo.arm.to_pinocchio(path)


def _path():
    s = np.linspace(0.0, 1.0, 41)[:, None]
    return READY + 0.4 * np.sin(2 * np.pi * s) * np.array([1.0, 0.5, -0.6, 0.4, 0.8, -0.5, 0.3])


def test_self_and_obstacle_clearances_apart_equal_coal(panda):
    arm, _, geo = panda
    hand = arm.fk(READY)[:3]
    near = Box(hand - [0.0, 0.0, 0.25], (0.1, 0.1, 0.02), rpy_deg=(10.0, 0.0, 20.0), name="near")
    far = Sphere(hand + [0.6, 0.0, 0.0], 0.05, name="far")
    path = _path()
    cons = [SelfCollision(arm, geometry=geo), Obstacles(arm, [near, far], geometry=geo)]
    v = check_all(cons, path)
    assert v.status == "ok"
    self_ref, (a, b) = _coal_minimum(geo, geo.self_pairs, [], path)
    assert v.min_self_clearance == pytest.approx(self_ref, abs=1e-9)
    assert set(v.self_clearance_bodies) == {geo.body_names[a], geo.body_names[b]}
    moving = [g for g in range(geo.robot_objects) if geo.moving[g]]
    ob_ref, (g, o) = _coal_minimum(geo, [(g, -1 - o) for g in moving for o in range(2)], [near, far], path)
    assert v.min_obstacle_clearance == pytest.approx(ob_ref, abs=1e-9)
    assert v.obstacle_clearance_bodies == (geo.body_names[g], ("near", "far")[-1 - o])
    assert v.min_clearance == pytest.approx(min(self_ref, ob_ref), abs=1e-9)


def test_an_obstacle_touching_and_one_far_report_different_clearances(panda):
    """The issue's case: a box far away and one touching the arm, the same self clearance."""
    arm, _, geo = panda
    hand = arm.fk(READY)[:3]
    path = np.stack([READY] * 3)
    selfc = SelfCollision(arm, geometry=geo)
    far = check_all([selfc, Obstacles(arm, [Box(hand + [0.5, 0, 0], (0.1, 0.1, 0.1))], geometry=geo)], path)
    touching = check_all([selfc, Obstacles(arm, [Box(hand + [0.0, 0, 0.02], (0.1, 0.1, 0.1))], geometry=geo)], path)
    assert far.min_self_clearance == touching.min_self_clearance > 0
    assert far.min_obstacle_clearance > 0.3 and touching.min_obstacle_clearance < 0 and touching.status == "collision"


def test_batches_keep_each_paths_clearances(panda):
    arm, _, geo = panda
    hand = arm.fk(READY)[:3]
    paths = np.stack([_path(), np.stack([READY] * 41), np.full((41, 7), np.nan)])
    cons = [SelfCollision(arm, geometry=geo), Obstacles(arm, [Sphere(hand - [0, 0, 0.3], 0.05)], geometry=geo)]
    v = check_all(cons, paths)
    for b in range(2):
        one = check_all(cons, paths[b])
        assert v.min_self_clearance[b] == pytest.approx(one.min_self_clearance, abs=1e-12)
        assert v.min_obstacle_clearance[b] == pytest.approx(one.min_obstacle_clearance, abs=1e-12)
        assert v.obstacle_clearance_bodies[b] == one.obstacle_clearance_bodies
    assert np.isnan(v.min_self_clearance[2]) and v.self_clearance_bodies[2] is None
    assert v[0].self_clearance_bodies == v.self_clearance_bodies[0]


def test_cli_json_and_table_carry_both(panda, tmp_path, capsys):
    arm, srdf, _ = panda
    obstacles = tmp_path / "o.toml"
    obstacles.write_text("[[sphere]]\nname = 'ball'\ncenter = [0.5, 0.3, 0.2]\nradius = 0.05\n")
    args = ["solve", "--urdf", str(arm.path), "--srdf", str(srdf), "--tip", "panda_hand_tcp", "--circle3d",
            "0.307,-0.15,0.437,1,0,0,0.15", "--q-init", "0,-45,0,-135,0,90,45", "--points", "90",
            "--obstacles", str(obstacles)]  # fmt: skip
    assert main([*args, "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert "min_clearance_m" not in payload
    assert payload["min_self_clearance_m"] > 0 and len(payload["self_clearance_bodies"]) == 2
    assert payload["min_obstacle_clearance_m"] > 0 and payload["obstacle_clearance_bodies"][1] == "ball"
    assert payload["min_self_clearance_m"] != payload["min_obstacle_clearance_m"]
    assert main(args) == 0
    table = capsys.readouterr().out
    assert "min self clearance [m]" in table and "min obstacle clearance [m]" in table and "ball" in table
