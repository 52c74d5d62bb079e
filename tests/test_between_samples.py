"""Collisions between samples: the joint segments between consecutive configurations are checked, not only the
configurations; a clearance margin counts anything closer as a collision."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, search, solve
from repik.cli import main
from repik.constraints import Box, Obstacles, SelfCollision, Sphere, check_all, check_segment
from repik.constraints.obstacles import Circle as Disc
from repik.loops import Circle
from repik.robots import PlanarArm, UrdfArm
from repik.robots.geometry import CollisionGeometry
from repik.robots.sweep import reach_coefficients

# a one-joint arm whose link carries a ball of radius 0.05 at 0.5 m on its x axis (turns about z)
BALL_ARM = """<robot name="ball">
  <link name="base"/>
  <link name="arm"><collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="1" velocity="1"/></joint>
</robot>"""
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture(scope="module")
def panda(panda_files: tuple[Path, Path, Path]):
    urdf, srdf, _ = panda_files
    arm = UrdfArm(urdf, "panda_hand_tcp")
    return arm, srdf, CollisionGeometry(arm, srdf=srdf)


def _arc_distance(a: float, b: float, pin: np.ndarray) -> float:
    """The least distance between the ball swept from angle ``a`` to ``b`` (centre on the circle of radius 0.5)
    and a point, less the ball's radius: exact, from the arc's closest point."""
    angle = np.arctan2(pin[1], pin[0])
    lo, hi = min(a, b), max(a, b)
    cands = [lo, hi] + [angle + k * 2 * np.pi for k in (-1, 0, 1) if lo <= angle + k * 2 * np.pi <= hi]
    return min(float(np.linalg.norm(0.5 * np.array([np.cos(t), np.sin(t), 0.0]) - pin)) for t in cands) - 0.05


@settings(max_examples=60, deadline=None)
@given(
    a=st.floats(-1.5, 1.5),
    turn=st.floats(0.05, 1.5),
    where=st.floats(0.0, 1.0),
    off=st.floats(-0.08, 0.08),
    radius=st.floats(0.002, 0.02),
)
def test_a_ball_swept_past_a_pin(a, turn, where, off, radius):
    """Two samples, a pin anywhere near the arc between them: a collision exactly when the swept ball meets it
    (up to 1 mm of slack on the free side), whatever the samples themselves touch."""
    arm = UrdfArm.from_xml(BALL_ARM, "arm")
    b = a + turn
    t = a + where * turn
    pin = (0.5 + off) * np.array([np.cos(t), np.sin(t), 0.0])
    d = _arc_distance(a, b, pin) - radius
    v = Obstacles(arm, [Sphere(pin, radius, name="pin")]).check(np.array([[a], [b]]))
    if d <= 0:
        assert v.status == "collision", (d, v.reason)
    elif d > 1e-3:
        assert v.status == "ok", (d, v.reason)
        assert v.min_obstacle_clearance >= d - 1e-9  # the samples and pieces checked: never below the truth


def test_a_small_obstacle_between_two_samples_of_a_panda_path(panda):
    """The acceptance case: a 4 mm cube that a finger sweeps over between two samples of a path (joint 1 turning
    0.3 rad a step, the tool point 0.15 m), touched by no sample, gives status collision; the samples alone do
    not see it."""
    arm, _, geo = panda
    path = np.stack([READY] * 5)
    path[:, 0] = np.linspace(-0.6, 0.6, 5)
    mid = READY.copy()
    mid[0] = -0.15  # between samples 1 and 2
    T = arm.frame_pose(mid)
    cube = [Box(T[:3, 3] + 0.005 * T[:3, 2], (0.004, 0.004, 0.004), name="cube")]  # just past the finger tips
    samples_only = Obstacles(arm, cube, geometry=geo, between=False).check(path)
    assert samples_only.status == "ok" and samples_only.min_obstacle_clearance > 0.02
    v = Obstacles(arm, cube, geometry=geo).check(path)
    assert v.status == "collision" and v.bodies[1] == "cube" and v.sample == 1 and 0.25 < v.s < 0.5
    assert "between samples 1 and 2" in v.reason
    caps = CollisionGeometry(arm, srdf=panda[1], shapes="capsules")
    assert Obstacles(arm, cube, geometry=caps).check(path).status == "collision"


def test_a_loop_tracked_past_a_small_obstacle_collides():
    """Through a run: a coarse planar loop (12 steps) whose tip passes a small disc between two samples."""
    arm = PlanarArm((1.0, 1.0, 1.0))
    loop = Circle((1.5, 0.5), 0.5)
    q0 = np.deg2rad([-0.5, -28.4, 111.7])
    free = solve(arm, loop, q0, points=12, constraints=[])
    assert free.status == "ok"
    tip = arm.fk(0.5 * (free.path[4] + free.path[5]))[:2]
    pin = [Disc(tip, 0.01, name="pin")]
    assert Obstacles(arm, pin, between=False).check(free.path).status == "ok"
    res = solve(arm, loop, q0, points=12, constraints=[Obstacles(arm, pin)])
    assert res.status == "collision" and "between samples" in res.reason and "pin" in res.reason


def test_the_samples_contact_is_kept_and_a_free_loop_stays_free(panda):
    arm, _, geo = panda
    folded = np.array([-0.288, 1.045, -1.561, -2.916, -0.553, 0.731, -2.371])  # the hand inside link 1
    path = np.linspace(READY, folded, 61)
    on = SelfCollision(arm, geometry=geo).check(path)
    off = SelfCollision(arm, geometry=geo, between=False).check(path)
    assert on.status == off.status == "self_collision" and on.sample == off.sample and on.reason == off.reason
    free = np.stack([READY] * 5)
    v = SelfCollision(arm, geometry=geo).check(free)
    samples = SelfCollision(arm, geometry=geo, between=False).check(free)
    assert v.status == "ok" and v.min_self_clearance == samples.min_self_clearance


def test_reach_coefficients_bound_the_motion_along_a_segment(panda):
    """Along a joint segment no point of a body moves in the world farther than the bound, at every fraction of
    the way (measured on the bodies' support points)."""
    _, _, geo = panda
    rng = np.random.default_rng(5)
    G = geo.robot_objects
    moving = np.array([g for g in range(G) if geo.moving[g]])
    world = reach_coefficients(geo, moving, -np.ones(len(moving), dtype=np.int64))
    pts, off, _ = geo.supports
    joint = geo.sweep_layout[0]
    for _ in range(5):
        q0 = READY + rng.normal(scale=0.6, size=7)
        q1 = q0 + rng.normal(scale=0.3, size=7)
        ts = np.linspace(0.0, 1.0, 21)
        sw = geo.sweep(q0 + ts[:, None] * (q1 - q0))
        for i, g in enumerate(moving):
            local = pts[off[g] : off[g + 1]]
            x = np.einsum("sij,vj->svi", sw.R[:, joint[g]], local) + sw.p[:, joint[g], None, :]
            travel = np.linalg.norm(x - x[0], axis=-1).max(axis=1)
            assert np.all(travel <= ts * (np.abs(q1 - q0) @ world[:, i]) + 1e-12)


def test_check_segment_for_approach_moves(panda):
    arm, _, geo = panda
    q0, q1 = READY.copy(), READY.copy()
    q0[0], q1[0] = -0.4, 0.4
    pos = arm.fk(READY)[:3]
    ball = Obstacles(arm, [Sphere(pos, 0.01, name="ball")], geometry=geo)
    v = check_segment([ball], q0, q1)
    assert v.status == "collision" and 0 < v.s < 1
    assert check_segment([ball], q0, q0).status == "ok"
    both = check_segment([ball], np.stack([q0, q0]), np.stack([q1, q0]))
    assert list(both.status) == ["collision", "ok"]


# -- the clearance margin -----------------------------------------------------------------------------------
def test_a_margin_makes_near_a_collision_and_reports_the_distance(panda):
    arm, _, geo = panda
    pos = arm.fk(READY)[:3]
    ball = [Sphere(pos - [0.0, 0.0, 0.3], 0.02, name="ball")]
    free = Obstacles(arm, ball, geometry=geo).check(READY[None])
    d = free.min_obstacle_clearance
    assert free.status == "ok" and d > 0.01
    near = Obstacles(arm, ball, geometry=geo, margin=d + 0.002).check(READY[None])
    assert near.status == "collision" and "inside the" in near.reason and f"{1000 * d:.1f} mm apart" in near.reason
    assert near.min_obstacle_clearance == pytest.approx(d, abs=1e-9) and near.amount == pytest.approx(0.002, abs=1e-9)
    assert Obstacles(arm, ball, geometry=geo, margin=d - 0.002).check(READY[None]).status == "ok"
    caps = CollisionGeometry(arm, shapes="capsules")
    assert Obstacles(arm, ball, geometry=caps, margin=d + 0.002).check(READY[None]).status == "collision"
    with pytest.raises(InvalidArgumentError, match="margin"):
        Obstacles(arm, ball, geometry=geo, margin=-1.0)


@pytest.mark.parametrize("margin", [0.0, 0.01, 0.05])
def test_the_bounded_check_with_a_margin_equals_every_pair_at_every_sample(panda, margin):
    from repik.constraints.bounded import first_contact

    arm, _, geo = panda
    rng = np.random.default_rng(11)
    wave = np.sin(np.linspace(0, 2 * np.pi, 90))[:, None]
    paths = np.stack([READY + s * wave * rng.normal(size=7) for s in (0.2, 0.5, 0.9)])
    obstacles = [Sphere((0.3, 0.0, 0.3), 0.05, name="ball"), Box((0.4, 0.0, -0.011), (1.0, 1.2, 0.02), name="table")]
    for c in (SelfCollision(arm, geometry=geo, margin=margin, between=False),
              Obstacles(arm, obstacles, geometry=geo, margin=margin, between=False)):  # fmt: skip
        v = c.check(paths)
        dist = np.stack([geo.distances(c._gm, p) for p in paths])
        ref = first_contact(dist - margin, c.pairs, c.status, "x", margin)
        assert list(v.status) == list(ref[0]) and list(v.sample) == list(ref[2])
        np.testing.assert_allclose(v.amount, ref[5], atol=1e-9)
        np.testing.assert_allclose(v.min_clearance, ref[6], atol=1e-9)


def test_the_search_keeps_every_loop_outside_the_margin():
    arm = PlanarArm((1.0, 1.0, 1.0))
    loop = Circle((1.5, 0.5), 0.5)
    disc = Disc((0.2, 1.2), 0.15, name="post")
    for margin in (0.0, 0.1):
        cons = [SelfCollision(arm, margin=margin), Obstacles(arm, [disc], margin=margin)]
        res = search(arm, loop, samples=30, refine=0, seed=1, constraints=cons, points=90)
        assert res.best is not None
        assert res.best.track.min_obstacle_clearance_m >= margin and res.best.track.min_self_clearance_m >= margin
        check = check_all([SelfCollision(arm), Obstacles(arm, [disc])], res.best.path)
        assert check.min_clearance >= margin


def test_cli_clearance_margin(capsys, tmp_path):
    obs = tmp_path / "o.toml"
    obs.write_text("[[circle]]\ncenter = [0.2, 1.2]\nradius = 0.15\n")
    base = ["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.5", "--q-init", "-0.5,-28.4,111.7", "--method", "pinv",
            "--obstacles", str(obs), "--json"]  # fmt: skip
    assert main(base) == 0
    d = json.loads(capsys.readouterr().out)["min_obstacle_clearance_m"]
    assert main([*base, "--clearance-margin", str(d + 0.01)]) == 1
    payload = json.loads(capsys.readouterr().out)
    assert payload["status"] in ("collision", "self_collision") and "margin" in payload["reason"]
    for bad in ("-0.1", "nan"):
        for command in (base, ["trajectory", *base[1:7], "--no-collision-check"]):
            assert main([*command, "--clearance-margin", bad]) == 2
            err = capsys.readouterr().err
            assert err.startswith("repik: error: --clearance-margin: ") and err.count("\n") == 1
