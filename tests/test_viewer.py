"""The viewer: self-contained HTML scenes (meshcat) and GIF/MP4 animations; placements checked against the
robot's own kinematics and Pinocchio."""

from __future__ import annotations

import base64
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import repik
from repik.errors import InvalidArgumentError

pytest.importorskip("meshcat", reason="the viewer needs meshcat (pip install 'repik[viewer]')")

from repik.viewer import animate, example_robot_urdf, scene_html, write_html
from repik.viewer.bodies import robot_bodies
from repik.viewer.frames import as_paths, frame_paths
from repik.viewer.shapes import obstacle_parts

PLANAR = repik.robots.PlanarArm((1.0, 1.0, 1.0, 1.0))
Q0 = np.deg2rad([28.3, -6.7, -21.6, -20.0])


def swing(q0: np.ndarray, samples: int = 61, amplitude: float = 0.6) -> np.ndarray:
    """A smooth closed joint path ``(samples, n)`` about ``q0`` (no tracker needed)."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    phase = np.arange(q0.size)[None, :]
    return q0 + amplitude * np.sin(2 * np.pi * s + phase)


def panda_urdf() -> Path:
    try:
        return example_robot_urdf("panda")
    except InvalidArgumentError as exc:
        pytest.skip(f"needs the example-robot-data package: {exc.message}")


# -- inputs ---------------------------------------------------------------------------------------------
def test_paths_are_read_from_arrays_results_and_lists() -> None:
    p = swing(Q0)
    tr = repik.track_pinv(PLANAR, repik.loops.Circle((2.5, 0.5), 1.25), Q0, points=60)
    assert len(as_paths(p, 4)) == 1
    assert len(as_paths(tr, 4)) == 1
    assert len(as_paths([p, tr, p], 4)) == 3
    assert len(as_paths(np.stack([p, p]), 4)) == 2
    cut = p.copy()
    cut[40:] = np.nan  # a failed run is drawn up to its failure
    assert as_paths(cut, 4)[0].shape == (40, 4)


def test_frames_interpolate_the_path_end_to_end() -> None:
    p = swing(Q0, samples=11)
    f = frame_paths(PLANAR, p, 21)[0]
    assert f.shape == (21, 4)
    np.testing.assert_allclose(f[0], p[0])
    np.testing.assert_allclose(f[-1], p[-1])
    np.testing.assert_allclose(f[2], p[1])  # every second frame is a sample


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"out": "x.png"}, "out"),
        ({"out": "no/such/folder/x.html"}, "out"),
        ({"paths": np.zeros((10, 3))}, "paths"),
        ({"path_labels": ["a", "b"]}, "path_labels"),
        ({"obstacles": [{"type": "torus", "center": [0, 0]}]}, "obstacles"),
        ({"obstacles": [{"type": "sphere", "center": [0, 0], "radius": -1}]}, "obstacles"),
        ({"layout": "grid"}, "layout"),
        ({"duration": 0.0}, "duration"),
    ],
)
def test_bad_arguments_are_named_and_nothing_is_written(tmp_path: Path, kwargs: dict, argument: str) -> None:
    args = {"paths": swing(Q0), "out": tmp_path / "x.html"}
    args.update(kwargs)
    if isinstance(args["out"], str):
        args["out"] = tmp_path / args["out"]
    with pytest.raises(InvalidArgumentError) as info:
        write_html(PLANAR, args.pop("paths"), **args)
    assert info.value.argument == argument
    assert list(tmp_path.iterdir()) == []


def test_animate_checks_its_output_before_computing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        animate(PLANAR, swing(Q0), out=tmp_path / "x.avi")
    assert info.value.argument == "out"
    monkeypatch.setattr(shutil, "which", lambda name: None)  # as on a machine without ffmpeg
    with pytest.raises(InvalidArgumentError, match="ffmpeg") as info:
        animate(PLANAR, swing(Q0), out=tmp_path / "x.mp4")
    assert info.value.argument == "out"
    assert list(tmp_path.iterdir()) == []


# -- obstacles ------------------------------------------------------------------------------------------
@dataclass
class SphereObstacle:
    center: tuple[float, float, float]
    radius: float


def test_obstacles_from_mappings_and_objects() -> None:
    parts = obstacle_parts(
        [
            {"type": "sphere", "center": [0.5, 1.5], "radius": 0.2},
            SphereObstacle((0.1, 0.2, 0.3), 0.05),
            {"kind": "box", "center": [0, 0, 1], "half_extents": [0.1, 0.2, 0.3]},
            {"shape": "capsule", "a": [0, 0, 0], "b": [0, 0, 1], "radius": 0.1},
        ]
    )
    assert [p.kind for p in parts] == ["sphere", "sphere", "box", "cylinder", "sphere", "sphere"]
    np.testing.assert_allclose(parts[0].local[:3, 3], [0.5, 1.5, 0.0])  # planar: z = 0
    np.testing.assert_allclose(parts[1].local[:3, 3], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(parts[2].size, [0.2, 0.4, 0.6])
    cyl = parts[3]
    assert cyl.length == pytest.approx(1.0)
    np.testing.assert_allclose(cyl.local[:3, 1], [0.0, 0.0, 1.0], atol=1e-12)  # its y axis along a -> b
    np.testing.assert_allclose(cyl.local[:3, 3], [0.0, 0.0, 0.5])


# -- geometry and placements ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "robot",
    [PLANAR, repik.robots.UrdfArm(repik.robots.packaged_urdf("panda"), tip="panda_link8")],
    ids=["planar", "panda-dh-no-meshes"],
)
def test_stick_figure_links_join_the_joint_origins(robot) -> None:
    q0 = Q0 if robot.n == 4 else np.deg2rad([0, -17.19, 0, -126.05, 0, 114.59, 44.69])
    q = swing(q0, samples=7, amplitude=0.3)
    (bodies,) = robot_bodies(robot, [q])
    if hasattr(robot, "joint_origins"):
        pts = robot.joint_origins(q)
    else:
        p2 = robot.joint_positions(q)
        pts = np.concatenate([p2, np.zeros(p2.shape[:-1] + (1,))], axis=-1)
    links = [b for b in bodies if b.name.startswith("link")]
    assert links
    ends = []
    for b in links:
        for sign in (-0.5, 0.5):
            local = np.array([0.0, sign * b.scale[0, 1], 0.0, 1.0])
            ends.append((b.poses[0] @ local)[:3])
    ends = np.array(ends)
    # every link end is a joint origin (or the tip) at that frame
    d = np.linalg.norm(ends[:, None, :] - pts[0][None, :, :], axis=-1).min(axis=1)
    assert d.max() < 1e-12
    tip = next(b for b in bodies if b.name == "tip")
    np.testing.assert_allclose(tip.poses[:, :3, 3], pts[:, -1], atol=1e-12)


@pytest.mark.slow
def test_panda_visual_meshes_follow_the_kinematics() -> None:
    arm = repik.robots.UrdfArm(panda_urdf(), tip="panda_link8")
    q = swing(np.deg2rad([0, -17.19, 0, -126.05, 0, 114.59, 44.69]), samples=5, amplitude=0.4)
    (bodies,) = robot_bodies(arm, [q])
    meshes = {b.name: b for b in bodies if b.parts[0].kind == "mesh"}
    assert {"panda_link0_0", "panda_link7_0", "panda_hand_0"} <= set(meshes)
    assert all(len(b.parts[0].faces) > 0 for b in meshes.values())
    origins = arm.joint_origins(q)  # base, joints 1..7, flange
    # link k's mesh sits in joint k's frame: its origin is that joint's origin
    for k in range(1, 8):
        np.testing.assert_allclose(meshes[f"panda_link{k}_0"].poses[:, :3, 3], origins[:, k], atol=1e-12)
    # and it turns with the joint: the rotation of link 7's mesh is Pinocchio's oMi of joint 7
    import pinocchio as pin

    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, arm.to_pinocchio(q[2]))
    np.testing.assert_allclose(meshes["panda_link7_0"].poses[2, :3, :3], data.oMi[7].rotation, atol=1e-12)


def test_missing_meshes_name_the_package_dirs(tmp_path: Path) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        '<robot name="a"><link name="l0"/><link name="l1"><visual><geometry>'
        '<mesh filename="package://nowhere/m.stl"/></geometry></visual></link>'
        '<joint name="j" type="revolute"><parent link="l0"/><child link="l1"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        '<link name="l2"/><joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>'
        '<origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        "</robot>"
    )
    arm = repik.robots.UrdfArm(urdf, tip="l2", axes="x")
    with pytest.raises(InvalidArgumentError) as info:
        write_html(arm, np.zeros((3, 2)), out=tmp_path / "x.html")
    assert info.value.argument == "package_dirs"
    assert not (tmp_path / "x.html").exists()


# -- the page -------------------------------------------------------------------------------------------
def test_page_is_self_contained_and_plays_looping(tmp_path: Path) -> None:
    loop = repik.loops.Circle((2.5, 0.5), 1.25)
    out = write_html(
        PLANAR,
        [swing(Q0), swing(Q0, amplitude=0.3)],
        loop=loop,
        path_labels=["augmented", "pseudo-inverse"],
        obstacles=[{"type": "sphere", "center": [0.5, 1.5], "radius": 0.2}],
        out=tmp_path / "scene.html",
    )
    text = out.read_text()
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    # nothing is loaded from elsewhere: no external script, style sheet, image or fetch
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", text)
    assert "fetch(" not in text.split("var repikCommands")[1]
    assert "augmented" in text and "pseudo-inverse" in text
    import umsgpack

    cmds = [umsgpack.unpackb(base64.b64decode(c)) for c in re.findall(r'^"([A-Za-z0-9+/=]+)",?$', text, re.M)]
    kinds = [c["type"] for c in cmds]
    assert kinds[-1] == "set_animation"  # after every object it animates
    anim = cmds[-1]
    assert anim["options"]["play"] is True and anim["options"]["repetitions"] == float("inf")
    paths = {a["path"] for a in anim["animations"]}
    assert {"/meshcat/repik/path0/robot/tip", "/meshcat/repik/path1/robot/tip"} <= paths
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    root = "/meshcat/repik/path0"
    assert {f"{root}/loop", f"{root}/trace", f"{root}/obstacles/o0", f"{root}/robot/tip/p0"} <= objects
    assert f"{root}/entry/tip/p0" in objects  # the entry ghost


@pytest.mark.slow
def test_panda_page_size(tmp_path: Path) -> None:
    """The Panda with its meshes, two paths side by side and their entry ghosts: under 15 MB."""
    arm = repik.robots.UrdfArm(panda_urdf(), tip="panda_link8")
    q0 = np.deg2rad([0, -17.19, 0, -126.05, 0, 114.59, 44.69])
    out = write_html(arm, [swing(q0, amplitude=0.3), swing(q0, amplitude=0.2)], out=tmp_path / "panda.html")
    size = out.stat().st_size
    assert 1e6 < size < 15e6, size


def test_scene_html_matches_write_html(tmp_path: Path) -> None:
    p = swing(Q0)
    text = scene_html(PLANAR, p)
    out = write_html(PLANAR, p, out=tmp_path / "x.html")
    # the same scene up to meshcat's random object ids
    strip = re.compile(r'^"[A-Za-z0-9+/=]+",?$', re.M)
    assert strip.sub("", out.read_text()) == strip.sub("", text)


# -- animations -----------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("spatial", [False, True], ids=["planar", "panda-dh"])
def test_gif_has_the_frames_and_moves(tmp_path: Path, spatial: bool) -> None:
    from PIL import Image

    if spatial:
        robot = repik.robots.UrdfArm(repik.robots.packaged_urdf("panda"), tip="panda_link8")
        q = swing(np.deg2rad([0, -17.19, 0, -126.05, 0, 114.59, 44.69]), amplitude=0.4)
        loop = repik.loops.Circle3D((0.37, 0.0, 0.52), (0, 0, 1), 0.1)
        obstacles = [{"kind": "box", "center": [0.4, 0.3, 0.2], "size": [0.2, 0.2, 0.4]}]
    else:
        robot, q, loop = PLANAR, swing(Q0), repik.loops.Circle((2.5, 0.5), 1.25)
        obstacles = [{"type": "sphere", "center": [0.5, 1.5], "radius": 0.2}]
    out = animate(robot, q, loop=loop, obstacles=obstacles, out=tmp_path / "a.gif", duration=1.0, fps=6, dpi=40)
    im = Image.open(out)
    assert im.n_frames == 7
    im.seek(0)
    first = np.asarray(im.convert("RGB"), dtype=float)
    im.seek(3)
    middle = np.asarray(im.convert("RGB"), dtype=float)
    assert np.mean(np.abs(first - middle) > 30) > 1e-3  # the arm moved


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="MP4 needs the ffmpeg program, not on PATH")
def test_mp4_is_written_with_ffmpeg(tmp_path: Path) -> None:
    out = animate(PLANAR, swing(Q0), out=tmp_path / "a.mp4", duration=1.0, fps=5, dpi=40)
    assert out.stat().st_size > 1000


def test_chain_cycles_starts_each_pass_where_the_last_ended() -> None:
    from repik.viewer import chain_cycles

    loop = repik.loops.Circle((2.5, 0.5), 1.25)
    one = repik.track_pinv(PLANAR, loop, Q0, points=60)
    three = chain_cycles(lambda q: repik.track_pinv(PLANAR, loop, q, points=60), Q0, 3)
    assert three.shape == (3 * 60 + 1, 4)
    np.testing.assert_allclose(three[:61], one.path)  # the first pass is the single run
    second = repik.track_pinv(PLANAR, loop, one.path[-1], points=60)
    np.testing.assert_allclose(three[60:121], second.path)  # the second starts where the first ended
    # the pseudo-inverse drifts: after three passes it is further from the entry than after one
    assert np.max(np.abs(three[-1] - Q0)) > np.max(np.abs(one.path[-1] - Q0))


@pytest.mark.slow
def test_panda_meshes_in_a_base_frame() -> None:
    """With ``base="panda_link1"`` the scene is in link 1's frame: its mesh stays at the origin."""
    arm = repik.robots.UrdfArm(panda_urdf(), tip="panda_link8", base="panda_link1")
    q = swing(np.deg2rad([-17.19, 0, -126.05, 0, 114.59, 44.69]), samples=4, amplitude=0.4)
    (bodies,) = robot_bodies(arm, [q])
    meshes = {b.name: b for b in bodies}
    np.testing.assert_allclose(meshes["panda_link1_0"].poses, np.broadcast_to(np.eye(4), (4, 4, 4)), atol=1e-12)
    origins = arm.joint_origins(q)  # base (link 1), joints 2..7, flange
    for k in range(2, 8):
        np.testing.assert_allclose(meshes[f"panda_link{k}_0"].poses[:, :3, 3], origins[:, k - 1], atol=1e-12)


def test_overlay_puts_the_paths_in_one_place_the_later_ones_translucent() -> None:
    import umsgpack

    text = scene_html(PLANAR, [swing(Q0), swing(Q0, amplitude=0.3)], layout="overlay", ghost=False)
    cmds = [umsgpack.unpackb(base64.b64decode(c)) for c in re.findall(r'^"([A-Za-z0-9+/=]+)",?$', text, re.M)]
    placed = {c["path"]: c["matrix"] for c in cmds if c["type"] == "set_transform"}
    np.testing.assert_allclose(placed["/meshcat/repik/path0"], placed["/meshcat/repik/path1"])
    opacity = {
        c["path"]: c["object"]["materials"][0]["opacity"]
        for c in cmds
        if c["type"] == "set_object" and c["path"].endswith("/robot/tip/p0")
    }
    assert opacity["/meshcat/repik/path0/robot/tip/p0"] == 1.0
    assert opacity["/meshcat/repik/path1/robot/tip/p0"] < 1.0
    side = scene_html(PLANAR, [swing(Q0), swing(Q0, amplitude=0.3)], ghost=False)
    cmds = [umsgpack.unpackb(base64.b64decode(c)) for c in re.findall(r'^"([A-Za-z0-9+/=]+)",?$', side, re.M)]
    placed = {c["path"]: np.reshape(c["matrix"], (4, 4)).T for c in cmds if c["type"] == "set_transform"}
    gap = placed["/meshcat/repik/path1"][:3, 3] - placed["/meshcat/repik/path0"][:3, 3]
    assert gap[0] > PLANAR.reach and abs(gap[1]) == 0.0 == abs(gap[2])  # side by side along x, apart
