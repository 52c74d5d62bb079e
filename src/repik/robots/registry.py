"""Robots by name: the fixed-base serial arms that example-robot-data ships (PyPI ``example-robot-data``, the
optional extra ``examples``), each with its URDF, SRDF, mesh folder, a default tip (the tool flange) and a ready
configuration, and one arm of them on a linear track (a prismatic joint under a UR5).

``load("ur5")`` gives a :class:`~repik.UrdfArm` of ``ROBOTS["ur5"]`` whose ``name``, ``srdf_path``,
``package_dirs`` and ``ready`` (radians, metres for a prismatic joint) say where it came from. The table was
made from example-robot-data 6.0.0: every arm it has with at least six joints between a fixed base and a tool
flange. Its hands, legged, mobile, flying and humanoid robots are left out, and so are the SO-ARM100/101
(five joints before the gripper's jaw).

A ready configuration comes from the SRDF's ``group_state`` where example-robot-data gives one (its name in
:attr:`RobotSpec.ready_source`), else from the source stated there.
"""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from repik.errors import InvalidArgumentError
from repik.robots.urdf import UrdfArm

__all__ = [
    "ERD_VERSION",
    "INSTALL_HINT",
    "ROBOTS",
    "LinearTrack",
    "RobotSpec",
    "erd_version",
    "example_robot_data_share",
    "load",
    "robot_names",
]

#: the example-robot-data release the table was made from (the ``source`` of each record)
ERD_VERSION = "6.0.0"
#: how to get example-robot-data (errors and ``repik robots`` say it)
INSTALL_HINT = "pip install example-robot-data (or pip install 'repik[examples]')"

_ROBOTS_DIR = Path("example-robot-data") / "robots"


@dataclass(frozen=True)
class LinearTrack:
    """A linear track (rail) added under an arm's base link: a prismatic joint ``joint`` along the rail's
    ``axis`` (base frame) with ``lower``..``upper`` of travel (metres) and a velocity limit (m/s); the arm's
    base sits ``height`` above the rail's top, on a carriage. The rail and the carriage get box geometry
    (visual and collision), so the viewer draws them and the arm's links are checked against the rail."""

    joint: str = "rail_joint"
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float = -1.0
    upper: float = 1.0
    velocity: float = 1.0
    height: float = 0.04


@dataclass(frozen=True)
class RobotSpec:
    """One robot of the table.

    ``urdf`` and ``srdf`` are paths under example-robot-data's ``robots`` folder (``srdf`` None where it ships
    none for this URDF); ``tip`` the default tip frame (the tool flange); ``ready`` one value a joint as the
    command line reads them (degrees, metres for a prismatic joint), with where it comes from in
    ``ready_source``; ``track`` a linear track added under the arm (None: the URDF as it is).
    """

    name: str
    description: str
    urdf: str
    srdf: str | None
    tip: str
    ready: tuple[float, ...]
    ready_source: str
    track: LinearTrack | None = None

    @property
    def source(self) -> str:
        """``"example-robot-data 6.0.0 <file>"``: the URDF the robot is read from."""
        return f"example-robot-data {ERD_VERSION} {self.urdf}"

    @property
    def n(self) -> int:
        """Number of joints between the base and the tip."""
        return len(self.ready)


_UR_READY = (0.0, -90.0, 90.0, -90.0, -90.0, 0.0)
_UR_READY_SOURCE = (
    "repik: elbow up, the flange facing down (tool0's z axis along -z of the base); example-robot-data gives no "
    "group_state for this URDF"
)
_TRACK = LinearTrack()

#: the robots by name (example-robot-data 6.0.0)
ROBOTS: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec(
            "ur3", "Universal Robots UR3, 6 joints", "ur_description/urdf/ur3_robot.urdf", None, "tool0",
            _UR_READY, _UR_READY_SOURCE,
        ),
        RobotSpec(
            "ur5", "Universal Robots UR5, 6 joints", "ur_description/urdf/ur5_robot.urdf",
            "ur_description/srdf/ur5.srdf", "tool0", _UR_READY, _UR_READY_SOURCE,
        ),
        RobotSpec(
            "ur10", "Universal Robots UR10, 6 joints", "ur_description/urdf/ur10_robot.urdf", None, "tool0",
            _UR_READY, _UR_READY_SOURCE,
        ),
        RobotSpec(
            "ur5_rail",
            f"UR5 on a linear track along x: a prismatic joint ({_TRACK.lower:g} to {_TRACK.upper:g} m, "
            f"{_TRACK.velocity:g} m/s) under the UR5, 7 joints",
            "ur_description/urdf/ur5_robot.urdf", "ur_description/srdf/ur5.srdf", "tool0",
            (0.0, *_UR_READY), "repik: the track at its middle, the UR5 as ur5", _TRACK,
        ),
        RobotSpec(
            "panda", "Franka Emika Panda, 7 joints (hand attached)", "panda_description/urdf/panda.urdf",
            "panda_description/srdf/panda.srdf", "panda_link8",
            (0.0, -45.0, 0.0, -134.9997, 0.0, 89.9945, 45.0), "SRDF group_state 'default'",
        ),
        RobotSpec(
            "z1", "Unitree Z1, 6 joints (gripper attached)", "z1_description/urdf/z1.urdf",
            "z1_description/srdf/z1.srdf", "link06",
            (0.0, 14.9989, -14.9989, 0.0, 0.0, 0.0),
            "SRDF group_state 'arm_up' (its 'home', all zeros, is folded: the hulls of link02 and link06 touch)",
        ),
        RobotSpec(
            "kinova", "Kinova Jaco2 j2s6s200 (spherical wrist), 6 joints, 3 of them continuous",
            "kinova_description/robots/kinova.urdf", "kinova_description/srdf/kinova.srdf", "j2s6s200_end_effector",
            (89.9945, 150.0004, 270.0055, 179.9947, 150.0004, 0.0),
            "SRDF group_state 'arm_up', joint 3 at its -90 deg + 360 deg (the same pose, inside the URDF's "
            "19..341 deg)",
        ),
        RobotSpec(
            "xarm7", "UFactory xArm7, 7 joints", "xarm_description/urdf/xarm7.urdf",
            "xarm_description/srdf/xarm7.srdf", "link_eef", (0.0,) * 7, "SRDF group_state 'home'",
        ),
        RobotSpec(
            "baxter_left", "Rethink Baxter's left arm, 7 joints (head and right arm at rest)",
            "baxter_description/urdf/baxter.urdf", "baxter_description/srdf/baxter_manipulation.srdf",
            "left_hand_link", (0.0,) * 7, "SRDF group_state 'neutral' (arm stretched out: near a singularity)",
        ),
        RobotSpec(
            "baxter_right", "Rethink Baxter's right arm, 7 joints (head and left arm at rest)",
            "baxter_description/urdf/baxter.urdf", "baxter_description/srdf/baxter_manipulation.srdf",
            "right_hand_link", (0.0,) * 7, "SRDF group_state 'neutral' (arm stretched out: near a singularity)",
        ),
    )
}  # fmt: skip


def robot_names() -> list[str]:
    """The names :func:`load` knows, in the table's order.

    Returns
    -------
    list of str
        The robots' names (``ur5``, ``panda``, ...).
    """
    return list(ROBOTS)


def erd_version() -> str | None:
    """The installed example-robot-data's version, or None when it is not installed."""
    try:
        return importlib.metadata.version("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None


def example_robot_data_share(argument: str = "robot") -> Path:
    """The folder that holds example-robot-data's ``example-robot-data/robots`` tree (its ``share`` folder):
    the package folder of its ``package://example-robot-data/...`` mesh paths.

    Raises :class:`~repik.InvalidArgumentError` naming ``argument`` with the install command when the
    package is not installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise InvalidArgumentError(argument, f"example-robot-data is not installed: {INSTALL_HINT}") from None
    share = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (share / _ROBOTS_DIR).is_dir():
        raise InvalidArgumentError(argument, f"example-robot-data {dist.version} has no robots folder at {share}")
    return share


def _spec(name: Any) -> RobotSpec:
    if not isinstance(name, str) or name not in ROBOTS:
        raise InvalidArgumentError("robot", f"unknown robot {name!r}; known robots: {', '.join(ROBOTS)}")
    return ROBOTS[name]


def load(
    name: str,
    *,
    tcp: Any = None,
    task: Any = "position",
    tip: str | None = None,
    engine: str = "numba",
) -> UrdfArm:
    """The robot ``name`` of :data:`ROBOTS` as a :class:`~repik.UrdfArm` (``tip`` default: the record's flange
    frame; ``tcp`` and ``task`` as :class:`~repik.UrdfArm` takes them).

    The arm carries ``name``, ``srdf_path`` (None where example-robot-data ships no SRDF), ``package_dirs``
    (the folder its ``package://`` meshes resolve from) and ``ready`` (the record's ready configuration in
    radians, metres for a prismatic joint; None for a ``tip`` whose chain has another number of joints). An
    unknown name, or example-robot-data not installed, raises :class:`~repik.InvalidArgumentError` naming
    ``robot``: the known names, or the install command.

    Parameters
    ----------
    name : str
        One of :func:`robot_names`.
    tcp : array_like, optional
        The tool centre point in the tip frame, as :class:`~repik.robots.UrdfArm` takes it.
    task : Task or str
        The task, as :class:`~repik.robots.UrdfArm` takes it.
    tip : str, optional
        The tip frame (default: the robot's flange).
    engine : str
        ``"numba"`` or ``"numpy"``.

    Returns
    -------
    UrdfArm
        The arm, with ``name``, ``srdf_path``, ``package_dirs`` and ``ready``.

    Raises
    ------
    InvalidArgumentError
        Naming ``robot``, as above.
    """
    spec = _spec(name)
    share = example_robot_data_share()
    robots = share / _ROBOTS_DIR
    urdf = robots / spec.urdf
    if not urdf.is_file():
        raise InvalidArgumentError(
            "robot", f"example-robot-data {erd_version()} has no {spec.urdf} (the table was made from {ERD_VERSION})"
        )
    options: dict[str, Any] = {"task": task, "engine": engine}
    if tcp is not None:
        options["tcp"] = tcp
    frame = spec.tip if tip is None else tip
    if spec.track is None:
        arm = UrdfArm(urdf, frame, **options)
    else:
        arm = UrdfArm.from_xml(on_track(urdf.read_text(encoding="utf-8"), spec.track, spec.name), frame, **options)
    srdf = None if spec.srdf is None else robots / spec.srdf
    arm.name = spec.name
    arm.srdf_path = srdf if srdf is not None and srdf.is_file() else None
    arm.package_dirs = (share,)
    arm.ready = ready_configuration(spec, arm.joint_types) if arm.n == spec.n else None
    return arm


def ready_configuration(spec: RobotSpec, joint_types: tuple[str, ...]) -> np.ndarray:
    """``spec.ready`` in radians (metres for a prismatic joint), read-only."""
    values = np.array(spec.ready, dtype=np.float64)
    revolute = np.array([kind != "prismatic" for kind in joint_types])
    values[revolute] = np.deg2rad(values[revolute])
    values.setflags(write=False)
    return values


def on_track(urdf_xml: str, track: LinearTrack, name: str) -> str:
    """The URDF text ``urdf_xml`` with ``track`` under its root link: a fixed ``rail`` link (the new root), a
    prismatic joint to a ``carriage`` link, and the old root fixed on the carriage ``track.height`` above."""
    root = ET.fromstring(urdf_xml)
    links = {link.get("name") for link in root.iter("link")}
    children = {c.get("link") for joint in root.iter("joint") for c in joint.iter("child")}
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        raise InvalidArgumentError("robot", f"{name}: expected one root link to put on the track, got {roots}")
    root.set("name", name)
    travel = track.upper - track.lower
    length = travel + 0.4  # the carriage's 0.3 m and a margin at each end
    centre = 0.5 * (track.lower + track.upper)
    axis = " ".join(f"{a:g}" for a in track.axis)
    yaw = float(np.arctan2(track.axis[1], track.axis[0]))
    rail_box = f'<origin xyz="{centre * track.axis[0]:g} {centre * track.axis[1]:g} -0.025" rpy="0 0 {yaw:.12g}"/>'
    carriage = f'<origin xyz="0 0 {0.5 * track.height:g}" rpy="0 0 {yaw:.12g}"/>'
    parts = (
        _box_link("rail", rail_box, f"{length:g} 0.16 0.05", "0.55 0.57 0.6 1"),
        _box_link("carriage", carriage, f"0.3 0.25 {track.height:g}", "0.3 0.32 0.36 1"),
        f'<joint name="{track.joint}" type="prismatic"><parent link="rail"/><child link="carriage"/>'
        f'<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="{axis}"/>'
        f'<limit lower="{track.lower:g}" upper="{track.upper:g}" velocity="{track.velocity:g}" effort="1000"/>'
        "</joint>",
        f'<joint name="carriage_{roots[0]}_joint" type="fixed"><parent link="carriage"/>'
        f'<child link="{roots[0]}"/><origin xyz="0 0 {track.height:g}" rpy="0 0 0"/></joint>',
    )
    root.extend(ET.fromstring(text) for text in parts)
    return ET.tostring(root, encoding="unicode")


def _box_link(name: str, origin: str, size: str, rgba: str) -> str:
    shape = f'{origin}<geometry><box size="{size}"/></geometry>'
    return (
        f'<link name="{name}"><visual>{shape}<material name="{name}_colour"><color rgba="{rgba}"/></material>'
        f"</visual><collision>{shape}</collision></link>"
    )
