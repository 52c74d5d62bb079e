"""Constraints along joint paths: joint limits, self-collision and obstacles (planar and URDF/coal)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from repik import InvalidArgumentError
from repik.constraints import (
    Box,
    Capsule,
    Circle,
    Constraint,
    JointLimits,
    Obstacles,
    SelfCollision,
    Sphere,
    check_all,
    load_obstacles,
    parse_obstacles,
)
from repik.robots import PlanarArm, UrdfArm, packaged_urdf
from repik.robots.geometry import CollisionGeometry

# a one-joint arm whose link carries a collision sphere of radius 0.05 at 0.5 m on its x axis (turns about z)
SPHERE_ARM = """<robot name="ball">
  <link name="base"/>
  <link name="arm"><collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="1" velocity="1"/></joint>
</robot>"""


def _sphere_arm() -> UrdfArm:
    return UrdfArm.from_xml(SPHERE_ARM, "arm")


def _ball_centres(q: np.ndarray) -> np.ndarray:
    return np.stack([0.5 * np.cos(q), 0.5 * np.sin(q), np.zeros_like(q)], axis=-1)


@pytest.fixture(scope="module")
def panda(panda_files: tuple[Path, Path, Path]):
    urdf, srdf, share = panda_files
    arm = UrdfArm(urdf, "panda_hand_tcp")
    return arm, srdf, share


# -- joint limits ----------------------------------------------------------------------------------------
def test_joint_limits_first_exit_joint_s_and_amount():
    lim = JointLimits([-1.0, -2.0], [1.0, 2.0], names=["a1", "a2"])
    S = 101
    s = np.linspace(0, 1, S)
    path = np.stack([0.5 * np.sin(2 * np.pi * s), 2.5 * np.sin(2 * np.pi * s)], axis=-1)  # a2 leaves, peak 2.5
    v = lim.check(path)
    assert v.status == "joint_limit" and v.joint == "a2"
    first = int(np.argmax(path[:, 1] > 2.0))
    assert v.sample == first and v.s == pytest.approx(s[first])
    assert v.amount == pytest.approx(0.5, abs=1e-12)
    assert "a2" in v.reason and "28.65 deg" in v.reason and f"s = {s[first]:.4f}" in v.reason
    assert isinstance(lim, Constraint)


def test_joint_limits_batch_margin_and_prismatic_units():
    lim = JointLimits([-1.0, 0.0], [1.0, 0.1], names=["r", "p"], prismatic=[False, True], margin=[0.1, 0.01])
    assert np.allclose(lim.bounds[0], [-0.9, 0.01]) and np.allclose(lim.bounds[1], [0.9, 0.09])
    paths = np.zeros((2, 3, 5, 2)) + [0.0, 0.05]
    paths[1, 2, 3] = [0.0, 0.095]
    v = lim.check(paths)
    assert v.status.shape == (2, 3) and v.status[1, 2] == "joint_limit" and (v.status == "ok").sum() == 5
    assert v.joint[1, 2] == "p" and v.sample[1, 2] == 3 and "0.0050 m" in v.reason[1, 2]
    with pytest.raises(InvalidArgumentError) as e:
        JointLimits([-0.1], [0.1], margin=0.2)
    assert e.value.argument == "margin"


def test_joint_limits_non_finite_rows():
    lim = JointLimits([-1.0, -1.0], [1.0, 1.0])
    q = np.array([[0.0, 0.0], [np.nan, 0.0], [0.0, np.inf], [0.0, 2.0]])
    assert lim.within(q).tolist() == [True, False, False, False]
    path = np.zeros((10, 2))
    path[6:] = np.nan  # the tail of a failed run is not a violation
    assert lim.check(path).status == "ok"


def test_check_entry_names_q_init_and_joint():
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    lim = JointLimits.of(arm)
    q = np.zeros(7)
    q[3] = 0.1  # panda_joint4's upper limit is -0.0698 rad
    with pytest.raises(InvalidArgumentError) as e:
        lim.check_entry(q)
    assert e.value.argument == "q_init" and "panda_joint4" in e.value.message
    lim.check_entry(np.array([0, -0.3, 0, -2.2, 0, 2.0, 0.8]))


def test_urdf_within_limits_false_for_non_finite():
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    q = np.array([[0, -0.3, 0, -2.2, 0, 2.0, 0.8], [np.nan] * 7, [0, -0.3, 0, -2.2, 0, np.inf, 0.8]])
    assert arm.within_limits(q).tolist() == [True, False, False]


def test_user_limits_replace_the_robots():
    arm = PlanarArm((1.0, 1.0, 1.0), joint_limits=((-1.0,) * 3, (1.0,) * 3))
    assert np.allclose(JointLimits.of(arm).upper, 1.0)
    assert np.allclose(JointLimits.of(arm, upper=[0.5, 0.5, 0.5]).upper, 0.5)
    assert np.all(np.isinf(JointLimits.of(PlanarArm((1.0, 1.0))).upper))


# -- obstacles from TOML ---------------------------------------------------------------------------------
TOML = """
[[sphere]]
center = [0.5, 0.0, 0.3]
radius = 0.05
[[box]]
center = [0.5, 0.0, -0.01]
size = [1.0, 1.0, 0.02]      # full extents
[[box]]
center = [0.0, 0.5, 0.2]
size = [0.1, 0.2, 0.3]
rpy_deg = [0, 0, 90]
[[capsule]]
a = [0.3, 0.3, 0.0]
b = [0.3, 0.3, 0.6]
radius = 0.04
"""


def test_toml_obstacles(tmp_path):
    f = tmp_path / "obstacles.toml"
    f.write_text(TOML)
    obs = load_obstacles(f)
    assert [o.kind for o in obs] == ["sphere", "box", "box", "capsule"]
    assert obs[0] == Sphere((0.5, 0.0, 0.3), 0.05, name="sphere 1")
    assert obs[1].rpy_deg == (0.0, 0.0, 0.0) and obs[2].name == "box 2"
    assert np.allclose(obs[2].rotation @ [1, 0, 0], [0, 1, 0])
    assert obs[3].length == pytest.approx(0.6) and np.allclose(obs[3].rotation[:, 2], [0, 0, 1])


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[[cylinder]]\ncenter = [0, 0, 0]\nradius = 1\n", "'cylinder'"),
        ("[[sphere]]\ncentre = [0, 0, 0]\nradius = 1\n", "'centre'"),
        ("[[box]]\ncenter = [0, 0, 0]\nsize = [1, 1, 1]\nrpy = [0, 0, 0]\n", "'rpy'"),
        ("[[sphere]]\ncenter = [0, 0, 0]\n", "missing key 'radius'"),
        ("[[sphere]]\ncenter = [0, 0]\nradius = 1\n", "center"),
        ("[[capsule]]\na = [0, 0, 0]\nb = [0, 0, 1]\nradius = -1\n", "radius"),
        ("[[sphere]\n", "not valid TOML"),
    ],
)
def test_toml_errors_name_the_key(tmp_path, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(InvalidArgumentError) as e:
        load_obstacles(f)
    assert e.value.argument == "obstacles" and needle in e.value.message


def test_missing_obstacle_file(tmp_path):
    with pytest.raises(InvalidArgumentError, match="no obstacle file"):
        load_obstacles(tmp_path / "none.toml")


# -- planar arms -----------------------------------------------------------------------------------------
def test_planar_self_collision_segment_test():
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0))
    folded = np.array([0.0, 2.5, 2.5, 2.5])  # link 4 comes back across link 1
    path = np.linspace(np.zeros(4), folded, 50)
    v = SelfCollision(arm).check(path)
    assert v.status == "self_collision" and v.bodies == ("link 1", "link 4") and 0 < v.sample < 50
    assert SelfCollision(arm).check(np.zeros((5, 4))).min_clearance == pytest.approx(1.0)


def test_planar_circle_clearance_is_analytic():
    arm = PlanarArm((1.0, 1.0, 1.0))
    # the straight arm along x; a circle of radius 0.5 about (2, 1): its closest link point is (2, 0)
    ob = Obstacles(arm, [Circle((2.0, 1.0), 0.5)])
    v = ob.check(np.zeros((3, 3)))
    assert v.status == "ok" and v.min_clearance == pytest.approx(0.5, abs=1e-12)
    q_end = np.array([np.pi / 2, 0.0, 0.0])  # sweeps the arm through the circle (link 3 at |c| = 2.24 first)
    v = ob.check(np.linspace(np.zeros(3), q_end, 91))
    theta = np.linspace(0.0, np.pi / 2, 91)
    depth = 0.5 - np.min(np.hypot(2.0, 1.0) * np.abs(np.sin(theta - np.arctan2(1.0, 2.0))))
    assert v.status == "collision" and v.bodies == ("link 3", "circle") and v.amount == pytest.approx(depth)
    with pytest.raises(InvalidArgumentError, match="circle"):
        Obstacles(arm, [Sphere((0, 0, 0), 1.0)])


# -- URDF arms with coal ---------------------------------------------------------------------------------
def test_sphere_clearance_matches_the_analytic_distance():
    arm = _sphere_arm()
    q = np.linspace(0.0, np.pi, 181)[:, None]
    centre, radius = np.array([0.0, 0.8, 0.1]), 0.1
    v = Obstacles(arm, [Sphere(centre, radius)]).check(q)
    d = np.linalg.norm(_ball_centres(q[:, 0]) - centre, axis=-1) - 0.05 - radius
    assert v.status == "ok" and v.min_clearance == pytest.approx(d.min(), abs=1e-9)
    big = 0.3  # now the ball enters it: first where |c - o| <= 0.35
    v = Obstacles(arm, [Sphere(centre, big, name="ball")]).check(q)
    d = np.linalg.norm(_ball_centres(q[:, 0]) - centre, axis=-1) - 0.05 - big
    assert v.status == "collision" and v.bodies == ("arm", "ball")
    assert v.sample == int(np.argmax(d <= 0)) and v.amount == pytest.approx(-d.min(), abs=1e-6)
    assert v.min_clearance == pytest.approx(d.min(), abs=1e-6)


def test_capsule_shapes_are_exact_for_a_ball():
    """A sphere's capsule is the sphere itself: the simplified check gives the analytic distances."""
    arm = _sphere_arm()
    geo = CollisionGeometry(arm, shapes="capsules")
    q = np.linspace(0.0, np.pi, 181)[:, None]
    centres = _ball_centres(q[:, 0])
    centre = np.array([0.0, 0.8, 0.1])
    for radius, status in ((0.1, "ok"), (0.3, "collision")):
        v = Obstacles(arm, [Sphere(centre, radius, name="ball")], geometry=geo).check(q)
        d = np.linalg.norm(centres - centre, axis=-1) - 0.05 - radius
        assert v.status == status and v.min_clearance == pytest.approx(d.min(), abs=1e-12)
        if status != "ok":
            assert v.sample == int(np.argmax(d <= 0)) and v.amount == pytest.approx(-d.min(), abs=1e-12)
    box = Box((0.5, 0.0, -0.5), (1.0, 1.0, 0.2))  # top face at z = -0.4
    v = Obstacles(arm, [box], geometry=geo).check(np.zeros((1, 1)))
    assert v.min_clearance == pytest.approx(0.35, abs=1e-12)
    with pytest.raises(InvalidArgumentError) as e:
        CollisionGeometry(arm, shapes="spheres")
    assert e.value.argument == "shapes"


def test_box_and_capsule_clearances_match_the_analytic_distance():
    arm = _sphere_arm()
    q = np.zeros((1, 1))  # the ball at (0.5, 0, 0)
    box = Box((0.5, 0.0, -0.5), (1.0, 1.0, 0.2))  # top face at z = -0.4
    cap = Capsule((0.5, 0.3, -1.0), (0.5, 0.3, 1.0), 0.05)  # vertical, 0.3 from the ball's centre
    assert Obstacles(arm, [box]).check(q).min_clearance == pytest.approx(0.4 - 0.05, abs=1e-9)
    assert Obstacles(arm, [cap]).check(q).min_clearance == pytest.approx(0.3 - 0.1, abs=1e-9)
    turned = Box((0.5, 0.0, -0.5), (0.2, 1.0, 1.0), rpy_deg=(0.0, 90.0, 0.0))  # the same box, turned
    assert Obstacles(arm, [turned]).check(q).min_clearance == pytest.approx(0.4 - 0.05, abs=1e-9)


def test_base_frame_obstacles():
    xml = SPHERE_ARM.replace(
        '<link name="base"/>',
        '<link name="world"/><link name="base"/><joint name="fix" type="fixed"><parent link="world"/>'
        '<child link="base"/><origin xyz="0 0 1"/></joint>',
    )
    arm = UrdfArm.from_xml(xml, "arm", base="base")
    # in the base frame the ball is at (0.5, 0, 0): a sphere at z = 0.3 there is 0.3 - 0.05 - 0.1 away
    v = Obstacles(arm, [Sphere((0.5, 0.0, 0.3), 0.1)]).check(np.zeros((1, 1)))
    assert v.min_clearance == pytest.approx(0.15, abs=1e-9)


def test_no_collision_geometry_is_said():
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    path = np.zeros((4, 7)) + [0, -0.3, 0, -2.2, 0, 2.0, 0.8]
    for c in (SelfCollision(arm), Obstacles(arm, [Sphere((0.5, 0, 0.3), 0.05)])):
        v = c.check(path)
        assert not v.checked and "no <collision> geometry" in v.note and np.isnan(v.min_clearance)
    v = check_all([JointLimits.of(arm), SelfCollision(arm)], path)
    assert v.status == "ok" and not v.checked and "self-collision not checked" in v.note


def test_check_all_takes_the_earliest_violation():
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0))
    folded = np.array([0.0, 2.5, 2.5, 2.5])
    path = np.linspace(np.zeros(4), folded, 50)
    lim_late = JointLimits([-3] * 4, [2.4] * 4)
    lim_early = JointLimits([-3] * 4, [0.5] * 4)
    sc = SelfCollision(arm)
    v_sc = sc.check(path)
    assert check_all([lim_late, sc], path).status == "self_collision"
    v = check_all([sc, lim_early], path)
    assert v.status == "joint_limit" and v.sample < v_sc.sample
    assert v.min_clearance == pytest.approx(v_sc.min_clearance)
    assert check_all([], path).status == "ok"
    both = check_all([sc, lim_early], np.stack([path, np.zeros_like(path)]))
    assert both.status.tolist() == ["joint_limit", "ok"]


# -- the Panda of example-robot-data ---------------------------------------------------------------------
READY = np.array([0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398])
FOLDED = np.array([-0.288, 1.045, -1.561, -2.916, -0.553, 0.731, -2.371])  # the hand inside link 1


def test_mimic_joint_refused(panda):
    arm, _, _ = panda
    with pytest.raises(InvalidArgumentError) as e:
        UrdfArm(arm.path, "panda_rightfinger")
    assert e.value.argument == "tip" and "panda_finger_joint2" in e.value.message


def test_panda_geometry_pairs_and_srdf(panda):
    arm, srdf, _ = panda
    plain = CollisionGeometry(arm)
    with_srdf = CollisionGeometry(arm, srdf=srdf)
    names = set(plain.pair_names(plain.self_pairs))
    kept = set(with_srdf.pair_names(with_srdf.self_pairs))
    assert ("panda_link5", "panda_link7") in names and ("panda_link5", "panda_link7") not in kept  # disabled
    assert ("panda_link0", "panda_link1") not in names  # adjacent
    assert ("panda_leftfinger", "panda_rightfinger") not in names  # rigidly joined (fingers not on the chain)
    assert ("panda_link2", "panda_hand") in kept and kept < names
    with pytest.raises(InvalidArgumentError) as e:
        CollisionGeometry(arm, srdf=arm.path.parent / "none.srdf")
    assert e.value.argument == "srdf"


def test_panda_self_collision_found_where_expected(panda):
    import pinocchio as pin

    arm, srdf, _ = panda
    geo = CollisionGeometry(arm, srdf=srdf)
    path = np.linspace(READY, FOLDED, 61)
    v = SelfCollision(arm, geometry=geo).check(path)
    assert v.status == "self_collision" and set(v.bodies) == {"panda_link1", "panda_hand"} and 0 < v.sample < 60
    assert v.amount > 0.02
    # Pinocchio on the original meshes agrees at the end (in collision) and at the ready pose (free)
    mesh = CollisionGeometry(arm, srdf=srdf, shapes="meshes")
    gm = mesh.self_model()
    gd = gm.createData()
    data = arm.model.createData()
    assert pin.computeCollisions(arm.model, data, gm, gd, arm.to_pinocchio(FOLDED), False)
    assert not pin.computeCollisions(arm.model, data, gm, gd, arm.to_pinocchio(READY), False)
    # the disabled pairs never show up in a reason
    disabled = {("panda_link5", "panda_link7"), ("panda_link3", "panda_link5")}
    assert v.bodies not in disabled


def test_panda_obstacle_and_nan_tail(panda):
    arm, srdf, _ = panda
    geo = CollisionGeometry(arm, srdf=srdf)
    hand = arm.fk(READY)[:3]
    ob = Obstacles(arm, [Sphere(hand - [0.0, 0.0, 0.2], 0.05, name="ball")], geometry=geo)
    v = ob.check(np.stack([READY] * 3))
    assert v.status == "ok" and 0.0 < v.min_clearance < 0.2
    v = ob.check(np.stack([READY] * 3)[None].repeat(2, 0) * [[[1.0]], [[np.nan]]])
    assert v.status.tolist() == ["ok", "ok"] and np.isnan(v.min_clearance[1])
    inside = Obstacles(arm, [Sphere(hand, 0.05, name="ball")], geometry=geo).check(READY[None])
    assert inside.status == "collision" and inside.bodies[1] == "ball"


def test_mesh_not_found_names_package_dir(tmp_path, panda):
    arm, _, _ = panda
    xml = arm.urdf_xml.replace("package://example-robot-data/", "package://nowhere-data/")
    other = UrdfArm.from_xml(xml, "panda_hand_tcp")
    with pytest.raises(InvalidArgumentError) as e:
        CollisionGeometry(other)
    assert e.value.argument == "package_dir"
    _, _, share = panda
    (tmp_path / "nowhere-data").symlink_to(share / "example-robot-data")
    assert CollisionGeometry(other, package_dirs=[tmp_path]).available


def test_parse_obstacles_names_and_circles():
    obs = parse_obstacles({"circle": [{"center": [1.0, 0.5], "radius": 0.2, "name": "post"}]})
    assert obs == (Circle((1.0, 0.5), 0.2, name="post"),)
    with pytest.raises(InvalidArgumentError, match="'post' used more than once"):
        parse_obstacles({"sphere": [{"center": [0, 0, 0], "radius": 1, "name": "post"}], "circle": obs_dict()})
    with pytest.raises(InvalidArgumentError, match="mixed"):
        Obstacles(PlanarArm((1.0, 1.0)), [*obs, Sphere((0, 0, 0), 1.0)])


def obs_dict() -> list[dict]:
    return [{"center": [1.0, 0.5], "radius": 0.2, "name": "post"}]


def test_bounded_check_equals_every_pair_at_every_sample(panda):
    """The bounds only skip queries: status, sample, bodies, depth and clearance are those of the exhaustive
    check (every pair at every sample through Pinocchio's computeDistances)."""
    from repik.constraints.bounded import first_contact

    arm, srdf, _ = panda
    geo = CollisionGeometry(arm, srdf=srdf)
    obstacles = [Box((0.4, 0.0, -0.011), (1.0, 1.2, 0.02), name="table"),
                 Capsule((0.2, -0.4, 0.0), (0.2, -0.4, 0.8), 0.06, name="post"),
                 Sphere((0.3, 0.0, 0.3), 0.05, name="ball")]  # fmt: skip
    rng = np.random.default_rng(3)
    wave = np.sin(np.linspace(0, 2 * np.pi, 130))[:, None]
    paths = np.stack([np.linspace(READY, FOLDED, 130), READY + 0.3 * wave * rng.normal(size=7),
                      READY + 0.8 * wave * rng.normal(size=7), np.linspace(FOLDED, READY, 130)])  # fmt: skip
    paths[3, 97:] = np.nan  # the tail of a failed run
    for c in (SelfCollision(arm, geometry=geo), Obstacles(arm, obstacles, geometry=geo)):
        v = c.check(paths)
        gm = c._gm
        dist = np.stack([geo.distances(gm, p) for p in paths])
        ref = first_contact(dist, c.pairs, c.status, "x")
        assert list(v.status) == list(ref[0]) and list(v.sample) == list(ref[2])
        assert [tuple(b) if b is not None else None for b in v.bodies] == list(ref[4])
        np.testing.assert_allclose(v.amount, ref[5], atol=1e-9)
        np.testing.assert_allclose(v.min_clearance, ref[6], atol=1e-9)
        # contacts only (a search's candidates): the same contacts and depths, no clearance measured
        quick = copy.copy(c)
        quick.measure_clearance = False
        q = quick.check(paths)
        assert list(q.status) == list(ref[0]) and list(q.sample) == list(ref[2])
        assert [tuple(b) if b is not None else None for b in q.bodies] == list(ref[4])
        np.testing.assert_allclose(q.amount, ref[5], atol=1e-9)
        assert np.all(np.isnan(q.min_clearance))
