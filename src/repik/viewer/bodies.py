"""What to draw of a robot along a joint path: rigid bodies, each a few shapes and its placement at every frame.

A URDF robot whose visual geometry loads is drawn with it: Pinocchio builds the visual ``GeometryModel`` from
the same URDF (``package://`` URIs resolved through ``package_dirs``; coal reads the mesh files) and
``updateGeometryPlacements`` gives each object's placement at every frame. Any other robot (a
:class:`~repik.robots.planar.PlanarArm`, a URDF without meshes) is drawn as a stick figure: a cylinder between
consecutive joint origins and a sphere at each joint, the joint origins taken from ``joint_positions`` (planar,
in the plane z = 0) or ``joint_origins`` (spatial). Everything is expressed in the robot's base frame, the
frame of the task loop.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from repik.errors import InvalidArgumentError
from repik.robots.urdf_model import frame_index

__all__ = [
    "Body",
    "Part",
    "example_robot_urdf",
    "has_visual_geometry",
    "robot_bodies",
    "tip_positions",
    "tool_bodies",
    "urdf_package_dirs",
]

FloatArray = NDArray[np.float64]

#: meshes with fewer triangles are not decimated
_MIN_DECIMATED = 1000
#: default link colour (RGB in [0, 1]) of stick figures
STICK_COLOR = (0.55, 0.60, 0.68)


@dataclass(frozen=True)
class Part:
    """One shape of a body, placed by ``local`` ``(4, 4)`` in the body's frame.

    ``kind``: ``"mesh"`` (``vertices`` ``(V, 3)``, ``faces`` ``(T, 3)``), ``"box"`` (``size``: full edge
    lengths), ``"sphere"`` (``radius``), ``"cylinder"`` (``radius``, ``length``; along the local y axis, the
    three.js convention).
    """

    kind: Literal["mesh", "box", "sphere", "cylinder"]
    color: tuple[float, float, float]
    local: FloatArray = field(default_factory=lambda: np.eye(4))
    vertices: FloatArray | None = None
    faces: NDArray[np.uint32] | None = None
    size: tuple[float, float, float] | None = None
    radius: float = 0.0
    length: float = 0.0
    opacity: float = 1.0


@dataclass(frozen=True)
class Body:
    """A rigid body: its parts and its placement ``poses`` ``(F, 4, 4)`` at each frame (base frame);
    ``scale`` ``(F, 3)`` stretches it (a link whose length changes, across a prismatic joint), else None."""

    name: str
    parts: tuple[Part, ...]
    poses: FloatArray
    scale: FloatArray | None = None


def urdf_package_dirs(
    urdf: str | os.PathLike[str] | None, extra: list[str | os.PathLike[str]] | None = None
) -> list[str]:
    """Folders where ``package://NAME/...`` URIs of ``urdf`` may be found: ``extra`` first, then every folder
    above the URDF file (a URDF installed inside its own package, as example-robot-data ships them; none for
    URDF text, ``urdf`` None)."""
    dirs = [str(Path(d)) for d in (extra or [])]
    for d in dirs:
        if not Path(d).is_dir():
            raise InvalidArgumentError("package_dirs", f"{d} is not a folder")
    if urdf is not None:
        here = Path(urdf).resolve().parent
        dirs += [str(p) for p in (here, *here.parents)]
    return dirs


def example_robot_urdf(name: str = "panda") -> Path:
    """The URDF of a robot of the ``example-robot-data`` package (installed, with its meshes, by
    ``pip install example-robot-data``): ``robots/NAME_description/urdf/NAME.urdf`` of its data folder. Its
    ``package://example-robot-data/...`` URIs resolve from the folders above it (see :func:`urdf_package_dirs`).

    Parameters
    ----------
    name : str
        The robot's name in example-robot-data (``panda``, ``ur5``, ...).

    Returns
    -------
    Path
        The URDF inside the installed example-robot-data.

    Raises
    ------
    InvalidArgumentError
        Naming ``name`` when the package is not installed or has no such robot.
    """
    from repik.robots.geometry import example_robot_data

    try:
        return example_robot_data(name)[0]
    except InvalidArgumentError as exc:
        raise InvalidArgumentError("name", exc.message) from None


def tip_positions(robot: Any, q: FloatArray) -> FloatArray:
    """The tip's position ``(F, 3)`` in the base frame at configurations ``q`` ``(F, n)``."""
    return _joint_points(robot, q)[:, -1, :]


def _joint_points(robot: Any, q: FloatArray) -> FloatArray:
    """Base, joint origins and tip ``(F, k, 3)``: a planar arm's points lie in the plane z = 0."""
    if hasattr(robot, "joint_origins"):
        return np.asarray(robot.joint_origins(q), dtype=np.float64)
    if hasattr(robot, "joint_positions"):
        p2 = np.asarray(robot.joint_positions(q), dtype=np.float64)
        return np.concatenate([p2, np.zeros(p2.shape[:-1] + (1,))], axis=-1)
    raise InvalidArgumentError(
        "robot", f"cannot draw a {type(robot).__name__}: it has neither joint_positions(q) nor joint_origins(q)"
    )


def robot_bodies(
    robot: Any,
    qs: list[FloatArray],
    *,
    package_dirs: list[str | os.PathLike[str]] | None = None,
    meshes: bool = True,
    mesh_reduction: float = 0.0,
    colors: list[tuple[float, float, float]] | None = None,
) -> list[list[Body]]:
    """The bodies of ``robot`` along each joint path of ``qs`` (arrays ``(F, n)``): visual meshes (loaded once)
    when the robot is a URDF arm whose visual geometry loads and ``meshes`` is true, a stick figure in
    ``colors[i]`` otherwise. ``mesh_reduction`` in ``[0, 1)``: the fraction of each mesh's triangles removed
    by quadric edge collapse (the ``fast-simplification`` package; meshes under 1,000 triangles are kept)."""
    colors = colors or [STICK_COLOR] * len(qs)
    if not 0.0 <= mesh_reduction < 1.0:
        raise InvalidArgumentError("mesh_reduction", f"must lie in [0, 1), got {mesh_reduction!r}")
    if has_visual_geometry(robot, meshes):
        loaded = _visual_model(robot, package_dirs, mesh_reduction)
        if loaded is not None:
            return [_visual_bodies(robot, q, *loaded) + tool_bodies(robot, q) for q in qs]
    return [_stick_bodies(robot, q, c) + tool_bodies(robot, q) for q, c in zip(qs, colors, strict=True)]


#: colour of the tool (from the tip frame to the tool centre point) and of its axis
TOOL_COLOR = (0.85, 0.45, 0.10)


def tool_bodies(robot: Any, q: FloatArray) -> list[Body]:
    """The tool of a robot with a tool centre point away from its tip frame (``tcp``): a rod from the tip frame's
    origin to the TCP; and, for a tool-axis task, a short rod along the tool axis through the TCP. None for
    others."""
    tcp = getattr(robot, "tcp", None)
    task = getattr(robot, "task", None)
    axis = getattr(task, "axis", None)
    has_tool = tcp is not None and not np.allclose(tcp, np.eye(4))
    if not has_tool and axis is None:
        return []
    T = np.asarray(robot.frame_pose(q), dtype=np.float64)  # the TCP, (F, 4, 4)
    p, R = T[:, :3, 3], T[:, :3, :3]
    reach = float(getattr(robot, "reach", 1.0)) or 1.0
    out = []
    if has_tool:  # rigid: one cylinder of the tool's length, no stretching
        t = np.asarray(tcp, dtype=np.float64)
        flange = p - R @ (t[:3, :3].T @ t[:3, 3])
        seg = p - flange
        length = float(np.linalg.norm(t[:3, 3]))
        part = Part("cylinder", TOOL_COLOR, radius=0.012 * reach, length=length)
        out.append(Body("tool", (part,), _segment_poses(flange, seg, np.full(len(q), length))))
    if axis is not None:
        z = R @ np.asarray(axis, dtype=np.float64)
        half = 0.06 * reach
        part = Part("cylinder", TOOL_COLOR, radius=0.003 * reach, length=2.0 * half, opacity=0.9)
        out.append(Body("tool_axis", (part,), _segment_poses(p - half * z, 2.0 * half * z, np.full(len(q), 2 * half))))
    return out


def has_visual_geometry(robot: Any, meshes: bool = True) -> bool:
    """Whether ``robot`` is a URDF arm read from a file or naming its mesh folders (a robot of
    :func:`repik.robots.load`), whose visual geometry :func:`robot_bodies` loads."""
    located = getattr(robot, "path", None) is not None or bool(getattr(robot, "package_dirs", ()))
    return bool(meshes and located and hasattr(robot, "to_pinocchio"))


# -- visual geometry of a URDF ---------------------------------------------------------------------------
def _visual_model(
    robot: Any, package_dirs: list[str | os.PathLike[str]] | None, reduction: float
) -> tuple[Any, list[Part | None]] | None:
    """Pinocchio's visual ``GeometryModel`` of the URDF and one :class:`Part` per object (None if it has none)."""
    import pinocchio as pin

    dirs = urdf_package_dirs(robot.path, [*(package_dirs or []), *getattr(robot, "package_dirs", ())])
    try:
        if robot.path is not None:
            gmodel = pin.buildGeomFromUrdf(robot.model, str(robot.path), pin.GeometryType.VISUAL, package_dirs=dirs)
        else:  # URDF text (a robot on a linear track) whose meshes resolve from its package folders
            gmodel = pin.buildGeomFromUrdfString(
                robot.model, robot.urdf_xml, pin.GeometryType.VISUAL, package_dirs=dirs
            )
    except ValueError as exc:  # a mesh that cannot be found or read
        where = robot.path or robot.model.name
        raise InvalidArgumentError("package_dirs", f"cannot load the visual geometry of {where}: {exc}") from None
    if gmodel.ngeoms == 0:
        return None
    parts = []
    for g in gmodel.geometryObjects:
        rgb = tuple(float(c) for c in np.asarray(g.meshColor)[:3])
        parts.append(_coal_part(g.geometry, np.asarray(g.meshScale, dtype=np.float64), rgb, reduction))  # type: ignore[arg-type]
    return gmodel, parts


def _visual_bodies(robot: Any, q: FloatArray, gmodel: Any, parts: list[Part | None]) -> list[Body]:
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    gdata = pin.GeometryData(gmodel)
    base = np.eye(4)
    if robot.base is not None:
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        base = np.linalg.inv(np.asarray(data.oMf[frame_index(model, robot.base)].homogeneous))
    qp = np.asarray(robot.to_pinocchio(q), dtype=np.float64)
    poses = np.empty((gmodel.ngeoms, len(qp), 4, 4))
    for f, qf in enumerate(qp):
        pin.updateGeometryPlacements(model, data, gmodel, gdata, qf)
        for k in range(gmodel.ngeoms):
            poses[k, f] = base @ np.asarray(gdata.oMg[k].homogeneous)
    return [
        Body(name=_safe_name(g.name, k), parts=(part,), poses=poses[k])
        for k, (g, part) in enumerate(zip(gmodel.geometryObjects, parts, strict=True))
        if part is not None
    ]


def _coal_part(geom: Any, scale: FloatArray, color: tuple[float, float, float], reduction: float) -> Part | None:
    """A :class:`Part` from a coal geometry (mesh, box, sphere, cylinder, capsule); None for other kinds."""
    kind = type(geom).__name__
    if kind.startswith("BVHModel"):
        v = np.asarray(geom.vertices(), dtype=np.float64) * scale
        tri = [geom.tri_indices(i) for i in range(geom.num_tris)]
        faces = np.array([[t[0], t[1], t[2]] for t in tri], dtype=np.int64).reshape(-1, 3)
        if reduction > 0.0 and len(faces) >= _MIN_DECIMATED:
            import fast_simplification

            v, faces = fast_simplification.simplify(v, faces, target_reduction=reduction)
        return Part("mesh", color, vertices=np.asarray(v, dtype=np.float64), faces=np.asarray(faces, dtype=np.uint32))
    if kind == "Box":
        return Part("box", color, size=tuple(float(2.0 * h) for h in np.asarray(geom.halfSide)))  # type: ignore[arg-type]
    if kind == "Sphere":
        return Part("sphere", color, radius=float(geom.radius))
    if kind in ("Cylinder", "Capsule"):  # coal: along z; three.js cylinders: along y
        local = np.eye(4)
        local[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
        return Part("cylinder", color, local=local, radius=float(geom.radius), length=float(2.0 * geom.halfLength))
    return None


def _safe_name(name: str, k: int) -> str:
    return "".join(c if c.isalnum() or c in "_-" else "_" for c in name) or f"geom{k}"


# -- stick figure --------------------------------------------------------------------------------------
def _stick_bodies(robot: Any, q: FloatArray, color: tuple[float, float, float]) -> list[Body]:
    pts = _joint_points(robot, q)  # (F, k, 3)
    F = pts.shape[0]
    reach = float(getattr(robot, "reach", 0.0)) or float(np.max(np.linalg.norm(pts - pts[:, :1], axis=-1)))
    r = 0.025 * max(reach, 1e-3)
    bodies = [
        Body(
            "base",
            (Part("box", (0.2, 0.2, 0.2), size=(4 * r, 4 * r, 4 * r)),),
            np.broadcast_to(_translation(pts[:, 0]), (F, 4, 4)),
        )
    ]
    seg = pts[:, 1:] - pts[:, :-1]  # (F, k - 1, 3)
    length = np.linalg.norm(seg, axis=-1)
    for i in range(seg.shape[1]):
        if np.max(length[:, i]) <= 1e-9 * max(reach, 1.0):
            continue  # two points that coincide at every frame (the base and a first joint at its origin)
        poses = _segment_poses(pts[:, i], seg[:, i], length[:, i])
        scale = np.stack([np.ones(F), length[:, i], np.ones(F)], axis=-1)
        bodies.append(Body(f"link{i}", (Part("cylinder", color, radius=r, length=1.0),), poses, scale))
    for i in range(1, pts.shape[1]):
        last = i == pts.shape[1] - 1
        part = Part("sphere", (0.85, 0.2, 0.15) if last else (0.25, 0.25, 0.3), radius=(1.3 if last else 1.6) * r)
        bodies.append(Body("tip" if last else f"joint{i}", (part,), _translation(pts[:, i])))
    return bodies


def _translation(p: FloatArray) -> FloatArray:
    T = np.broadcast_to(np.eye(4), p.shape[:-1] + (4, 4)).copy()
    T[..., :3, 3] = p
    return T


def _segment_poses(start: FloatArray, seg: FloatArray, length: FloatArray) -> FloatArray:
    """Placements ``(F, 4, 4)`` of a unit cylinder (along y, centred) stretched from ``start`` along ``seg``."""
    y = seg / np.maximum(length, 1e-300)[:, None]
    y[length <= 0] = (0.0, 1.0, 0.0)
    helper = np.where(np.abs(y[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    z = np.cross(x, y)
    T = _translation(start + 0.5 * seg)
    T[:, :3, 0], T[:, :3, 1], T[:, :3, 2] = x, y, z
    return T
