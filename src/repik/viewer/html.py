"""An animated 3-D scene of joint paths in one self-contained web page, built with meshcat.

meshcat's viewer (three.js with its orbit controls and a dat.GUI panel: play, pause, reset, a time slider and
the time scale) is a single JavaScript file shipped in the ``meshcat`` wheel. The scene is assembled with
meshcat's own Python commands (``Visualizer``, ``Animation``) sent to an in-process recorder instead of a
server, so no process or port is needed; the page inlines the viewer script and the recorded commands
(msgpack, base64), which the script replays in order on load: the page opens offline from the file.

Each path is drawn with its robot (visual meshes or a stick figure, see :mod:`repik.viewer.bodies`), the
task loop (grey), the tip's trace over the whole path (the path's colour) and the obstacles. With several
paths, ``layout="side"`` puts them side by side (each with its own loop), ``"overlay"`` in one place (the
robots after the first translucent). Every path spans the whole animation, which starts on load and loops.
"""

from __future__ import annotations

import base64
import html as html_text
import importlib.util
import inspect
import math
import os
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from repik._atomic import atomic_write
from repik.errors import InvalidArgumentError
from repik.viewer.bodies import TOOL_COLOR, Body, Part, robot_bodies, tip_positions
from repik.viewer.frames import check_out, loop_directions, scene_frames
from repik.viewer.shapes import obstacle_parts

if TYPE_CHECKING:
    from meshcat import Visualizer

__all__ = ["PATH_COLORS", "scene_html", "write_html"]

FloatArray = NDArray[np.float64]

#: colours of the paths' traces (and stick figures), in order
PATH_COLORS = ((0.12, 0.47, 0.71), (0.84, 0.15, 0.16), (0.17, 0.63, 0.17), (0.58, 0.40, 0.74), (1.0, 0.50, 0.05))
LOOP_COLOR = (0.35, 0.35, 0.35)
#: fraction of the triangles of each visual mesh removed when ``fast-simplification`` is installed
DEFAULT_MESH_REDUCTION = 0.7
_FOV_DEG = 75.0  # meshcat's default camera
_MARGIN = 1.08  # the camera's distance over the one at which the scene's bounding sphere just fits


def write_html(robot: Any, paths: Any, *, out: str | os.PathLike[str], **scene: Any) -> Path:
    """Write the animated scene of ``paths`` to ``out`` (one ``.html`` file, every asset inlined); ``scene``: the
    keyword options of :func:`scene_html` (loop, obstacles, labels, layout, duration, meshes, ...). The output
    path is checked before the scene is built.

    Parameters
    ----------
    robot : Kinematics
        The arm.
    paths : array_like or TrackResult or list
        The joint paths to animate, as for :func:`scene_html`.
    out : str or path-like
        The ``.html`` file to write.
    **scene : Any
        Keyword options of :func:`scene_html`.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    InvalidArgumentError
        Naming ``out`` for a bad path, or an unknown option.
    """
    known = [p for p in inspect.signature(scene_html).parameters if p not in ("robot", "paths")]
    unknown = sorted(set(scene) - set(known))
    if unknown:
        raise InvalidArgumentError(unknown[0], f"is not an option of write_html; options are {', '.join(known)}")
    target = check_out(out, (".html", ".htm"), "out")
    page = scene_html(robot, paths, **scene)
    with atomic_write(target, encoding="utf-8") as fh:
        fh.write(page)
    return target


def scene_html(
    robot: Any,
    paths: Any,
    *,
    loop: Any = None,
    obstacles: Sequence[Any] | None = None,
    path_labels: Sequence[str] | None = None,
    layout: Literal["side", "overlay"] = "side",
    duration: float = 8.0,
    fps: int = 30,
    package_dirs: Sequence[str | os.PathLike[str]] | None = None,
    meshes: bool = True,
    mesh_reduction: float | None = None,
    ghost: bool = True,
    title: str | None = None,
) -> str:
    """The page of the animated scene of ``paths``, as text (every asset inlined; :func:`write_html` writes it).

    Parameters
    ----------
    robot : Kinematics
        The arm (a URDF arm is drawn with its visual meshes, others as stick figures).
    paths : array_like or TrackResult or list
        One joint path ``(S, n)`` radians, a :class:`~repik.tracking.TrackResult`, or a list of them (a failed
        path is drawn up to its failure).
    loop : Loop or array_like, optional
        The task loop to draw: a :class:`~repik.loops.Loop` or samples ``(K, d)`` (its position coordinates
        are drawn).
    obstacles : sequence, optional
        Obstacle shapes to draw, see :mod:`repik.viewer.shapes`.
    path_labels : sequence of str, optional
        A label per path.
    layout : {"side", "overlay"}
        Paths side by side (each with its own loop), or on top of each other (the robots after the first
        translucent).
    duration : float
        Seconds of one pass of the animation (every path spans it).
    fps : int
        Frames a second.
    package_dirs : sequence of path-like, optional
        Folders for ``package://`` URIs of the URDF's meshes (the folders above the URDF are searched too).
    meshes : bool
        Draw the URDF's meshes (``False``: a stick figure).
    mesh_reduction : float, optional
        Fraction of each mesh's triangles removed (default :data:`DEFAULT_MESH_REDUCTION` when the
        ``fast-simplification`` package is installed, else 0: the page is then larger).
    ghost : bool
        Draw the entry configuration translucent (where a closed loop comes back to and a drifting one does
        not).
    title : str, optional
        The page's title.

    Returns
    -------
    str
        The HTML page.

    Raises
    ------
    InvalidArgumentError
        For a bad argument, named (``layout``, ``paths`` of the wrong shape, ...).
    """
    from meshcat.animation import Animation

    if layout not in ("side", "overlay"):
        raise InvalidArgumentError("layout", f"expected 'side' or 'overlay', got {layout!r}")
    qs, labels, x_loop = scene_frames(robot, paths, duration=duration, fps=fps, path_labels=path_labels, loop=loop)
    duration, fps = float(duration), int(fps)
    obstacle_list = obstacle_parts(obstacles)
    planar = not hasattr(robot, "joint_origins") or bool(getattr(robot, "planar", False))
    colors = _colors(len(qs))
    if mesh_reduction is None:
        mesh_reduction = DEFAULT_MESH_REDUCTION if importlib.util.find_spec("fast_simplification") else 0.0
    dirs = None if package_dirs is None else list(package_dirs)
    bodies = robot_bodies(robot, qs, package_dirs=dirs, meshes=meshes, mesh_reduction=mesh_reduction, colors=colors)
    mesh_robot = any(p.kind == "mesh" for bs in bodies for b in bs for p in b.parts)
    tips = [tip_positions(robot, q) for q in qs]
    offsets = _offsets(bodies, tips, x_loop, layout, planar)
    lo, hi = _scene_box(bodies, offsets, tips, x_loop, obstacle_list, planar)
    rec, vis, root, diag = _empty_scene(lo, hi, planar)
    anim = Animation(default_framerate=fps)
    for i, (bs, off, tip, color) in enumerate(zip(bodies, offsets, tips, colors, strict=True)):
        node = root[f"path{i}"]
        node.set_transform(_translation(off))
        if mesh_robot:  # a marker on the tip (a stick figure has one)
            bs = [*bs, Body("tip", (Part("sphere", color, radius=0.012 * diag),), _translation(tip))]
        _set_robot(node, bs, fade=0.45 if layout == "overlay" and i > 0 else 1.0, ghost=ghost)
        _set_line(node["trace"], tip, color)
        if layout == "side" or i == 0:
            _set_still(node, x_loop, loop_directions(robot, loop), obstacle_list, diag)
        _animate_robot(anim, vis, f"path{i}", bs, len(qs[0]))
    # meshcat annotates an int; three.js takes Infinity for a loop without end
    vis.set_animation(anim, play=True, repetitions=math.inf)  # pyright: ignore[reportArgumentType]
    legend = list(zip(labels, colors, strict=True))
    note = "left to right: " if layout == "side" and len(qs) > 1 else ""
    return _page(
        rec.commands(), legend=legend, title=title or "repik: joint path", duration=duration, ghost=ghost, note=note
    )


def _empty_scene(lo: FloatArray, hi: FloatArray, planar: bool) -> tuple[_Recorder, Visualizer, Any, float]:
    """A recorded meshcat scene with nothing of the paths yet: white-to-grey background, meshcat's grid and
    axes hidden, the ``repik`` node centred on the box ``lo``-``hi``, a floor grid under it and the camera.
    Returns the recorder, the visualizer, the ``repik`` node and the box's diagonal."""
    import meshcat

    center = 0.5 * (lo + hi)
    diag = float(np.linalg.norm(hi - lo)) or 1.0
    rec = _Recorder()
    vis = meshcat.Visualizer(window=rec)
    for name in ("/Grid", "/Axes"):
        vis[name].set_property("visible", False)
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
    vis["/Background"].set_property("bottom_color", [0.80, 0.84, 0.90])
    root = vis["repik"]
    root.set_transform(_translation(-center))
    floor_z = min(0.0, float(lo[2])) - (0.01 * diag if planar else 0.0)  # below a planar arm's plane
    _set_floor(root["floor"], lo, hi, floor_z, diag)
    _set_camera(vis, planar, diag)
    return rec, vis, root, diag


def _set_robot(node: Any, bodies: list[Body], *, fade: float, ghost: bool) -> None:
    """The parts of one path's robot under ``node["robot"]`` (opacity times ``fade``); with ``ghost`` the same
    parts again under ``node["entry"]``, translucent and still at the entry configuration."""
    for b in bodies:
        for j, part in enumerate(b.parts):
            _set_part(node["robot"][b.name][f"p{j}"], part, opacity=part.opacity * fade)
            if ghost:
                g = node["entry"][b.name]
                _set_part(g[f"p{j}"], part, opacity=0.22 * fade)
                g.set_transform(b.poses[0])
                if b.scale is not None:
                    g.set_property("scale", [float(v) for v in b.scale[0]])


def _animate_robot(anim: Any, vis: Any, path_node: str, bodies: list[Body], frames: int) -> None:
    """The keyframes of one path's robot (node ``repik/<path_node>/robot``): every body's pose (and scale) at
    each of ``frames`` frames."""
    for f in range(frames):
        with anim.at_frame(vis, f) as frame:
            for b in bodies:
                fr = frame["repik"][path_node]["robot"][b.name]
                fr.set_transform(b.poses[f])
                if b.scale is not None:
                    fr.set_property("scale", "vector3", [float(v) for v in b.scale[f]])


def _set_camera(vis: Any, planar: bool, diag: float) -> None:
    """The camera looking at the scene's centre from far enough that the sphere around its box fits the
    (vertical) field of view, with a margin; it sits in meshcat's y-up frame "rotated" (x, z, -y of the world)."""
    view = np.array([0.0, -0.45, 1.0]) if planar else np.array([1.0, -0.3, 0.3])
    eye = view / np.linalg.norm(view) * (_MARGIN * 0.5 * diag / math.sin(math.radians(_FOV_DEG) / 2.0))
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(eye[0]), float(eye[2]), float(-eye[1])])


def _set_still(
    node: Any, x_loop: FloatArray | None, marks: tuple[FloatArray, FloatArray] | None, obstacles: list[Part],
    diag: float,
) -> None:
    """What does not move: the task loop, the tool directions a tool-axis loop asks for, the obstacles."""
    if x_loop is not None:
        _set_line(node["loop"], x_loop, LOOP_COLOR)
    if marks is not None:
        a, d = marks
        _set_segments(node["directions"], a, a + 0.04 * diag * d, TOOL_COLOR)
    for k, part in enumerate(obstacles):
        _set_part(node["obstacles"][f"o{k}"], part, opacity=part.opacity)


def _scene_box(
    bodies: list[list[Body]],
    offsets: list[FloatArray],
    tips: list[FloatArray],
    x_loop: FloatArray | None,
    obstacle_list: list[Part],
    planar: bool,
) -> tuple[FloatArray, FloatArray]:
    """The box around everything drawn, over every frame: each body's origin padded by how far its parts
    reach (the whole arm, not only its joints), the tips, the loop and the obstacles."""
    pts: list[FloatArray] = []
    for bs, off in zip(bodies, offsets, strict=True):
        for b in bs:
            reach = max((_part_radius(p) for p in b.parts), default=0.0)
            origins = b.poses[:, :3, 3] + off
            pts += [origins - reach, origins + reach]
    pts += [t + off for t, off in zip(tips, offsets, strict=True)]
    if x_loop is not None:
        pts += [x_loop + off for off in offsets]
    for part in obstacle_list:
        reach = _part_radius(part) - float(np.linalg.norm(part.local[:3, 3]))
        pts += [part.local[None, :3, 3] + off + sign * reach for off in offsets for sign in (-1.0, 1.0)]
    allp = np.concatenate(pts, axis=0)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    if planar:  # a planar arm lies in z = 0: little of the box below its plane
        lo[2] = min(max(lo[2], -0.05 * float(np.max(hi - lo))), 0.0)
    return lo, hi


def _colors(k: int) -> list[tuple[float, float, float]]:
    return [PATH_COLORS[i % len(PATH_COLORS)] for i in range(k)]


def _offsets(
    bodies: list[list[Body]], tips: list[FloatArray], x_loop: FloatArray | None, layout: str, planar: bool
) -> list[FloatArray]:
    """Where each path's scene is placed: side by side along x (planar) or y (spatial), or all at 0."""
    k = len(bodies)
    if layout == "overlay" or k == 1:
        return [np.zeros(3)] * k
    axis = 0 if planar else 1
    pts = [b.poses[:, :3, 3] for bs in bodies for b in bs] + tips + ([] if x_loop is None else [x_loop])
    allp = np.concatenate(pts, axis=0)
    pad = max((_part_radius(p) for bs in bodies for b in bs for p in b.parts), default=0.0)
    width = float(np.ptp(allp[:, axis])) + pad
    extent = float(np.max(np.ptp(allp, axis=0))) or 1.0
    step = np.zeros(3)
    step[axis] = width + 0.15 * extent
    return [step * (i - 0.5 * (k - 1)) for i in range(k)]


def _part_radius(part: Part) -> float:
    """How far a part reaches from its body's origin."""
    reach = float(np.linalg.norm(part.local[:3, 3]))
    if part.kind == "mesh" and part.vertices is not None and len(part.vertices):
        return reach + float(np.max(np.linalg.norm(part.vertices, axis=-1)))
    if part.kind == "box" and part.size is not None:
        return reach + 0.5 * float(np.linalg.norm(part.size))
    return reach + part.radius + 0.5 * part.length


def _translation(p: FloatArray) -> FloatArray:
    T = np.broadcast_to(np.eye(4), p.shape[:-1] + (4, 4)).copy()
    T[..., :3, 3] = p
    return T


def _hex(rgb: Sequence[float]) -> int:
    r, g, b = (max(0, min(255, round(255 * c))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _set_part(vis: Any, part: Part, *, opacity: float) -> None:
    import meshcat.geometry as mg

    material = mg.MeshLambertMaterial(color=_hex(part.color), opacity=float(opacity))
    if part.kind == "mesh":
        geometry: Any = mg.TriangularMeshGeometry(part.vertices, part.faces)
    elif part.kind == "box":
        geometry = mg.Box(list(part.size or (1.0, 1.0, 1.0)))
    elif part.kind == "sphere":
        geometry = mg.Sphere(part.radius)
    else:
        geometry = mg.Cylinder(part.length, part.radius)
    vis.set_object(geometry, material)
    if not np.allclose(part.local, np.eye(4)):
        vis.set_transform(part.local)


def _set_floor(vis: Any, lo: FloatArray, hi: FloatArray, z: float, diag: float) -> None:
    """A square grid of lines at height ``z`` under the box ``lo``-``hi``, with a round spacing."""
    import meshcat.geometry as mg

    step = 10.0 ** math.floor(math.log10(diag / 6.0))
    x0, x1 = (math.floor((lo[0] - 0.08 * diag) / step) * step, math.ceil((hi[0] + 0.08 * diag) / step) * step)
    y0, y1 = (math.floor((lo[1] - 0.08 * diag) / step) * step, math.ceil((hi[1] + 0.08 * diag) / step) * step)
    seg = [((x, y0), (x, y1)) for x in np.arange(x0, x1 + 0.5 * step, step)]
    seg += [((x0, y), (x1, y)) for y in np.arange(y0, y1 + 0.5 * step, step)]
    p = np.array([[a[0], a[1], z] for pair in seg for a in pair], dtype=np.float32).T
    # meshcat annotates every object's material as MeshPhongMaterial; lines take a LineBasicMaterial
    vis.set_object(mg.LineSegments(mg.PointsGeometry(p), mg.LineBasicMaterial(color=0xB4BAC4)))  # pyright: ignore[reportArgumentType]


def _set_line(vis: Any, points: FloatArray, color: Sequence[float]) -> None:
    import meshcat.geometry as mg

    p = np.asarray(points, dtype=np.float32).T
    material = mg.LineBasicMaterial(color=_hex(color), linewidth=2.0)
    vis.set_object(mg.Line(mg.PointsGeometry(p), material))  # pyright: ignore[reportArgumentType]  # as above


def _set_segments(vis: Any, starts: FloatArray, ends: FloatArray, color: Sequence[float]) -> None:
    import meshcat.geometry as mg

    p = np.stack([starts, ends], axis=1).reshape(-1, 3).astype(np.float32).T
    material = mg.LineBasicMaterial(color=_hex(color), linewidth=2.0)
    vis.set_object(mg.LineSegments(mg.PointsGeometry(p), material))  # pyright: ignore[reportArgumentType]  # lines


class _Recorder:
    """A meshcat window that keeps the scene tree in memory (as meshcat's server does) instead of sending it:
    ``commands()`` gives the packed commands, objects before properties, transforms and animations."""

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.animations: list[bytes] = []

    def send(self, command: Any) -> None:
        import umsgpack
        from meshcat.servers.tree import find_node

        data = command.lower()
        packed = umsgpack.packb(data)
        kind = data["type"]
        if kind == "set_animation":
            self.animations = [packed]
            return
        node = find_node(self.tree, [p for p in data["path"].split("/") if p])
        if kind == "set_object":
            node.object, node.properties = packed, []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)

    def commands(self) -> list[bytes]:
        from meshcat.servers.tree import walk

        out: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out += node.properties
            if node.transform is not None:
                out.append(node.transform)
        return out + self.animations


def _viewer_script() -> str:
    return resources.files("meshcat").joinpath("viewer", "dist", "main.min.js").read_text(encoding="utf-8")


def _page(
    commands: list[bytes],
    *,
    legend: list[tuple[str, tuple[float, float, float]]],
    title: str,
    duration: float,
    ghost: bool,
    note: str,
) -> str:
    cmds = ",\n".join('"' + base64.b64encode(c).decode("ascii") + '"' for c in commands)
    items = "".join(
        f'<div><span style="background:#{_hex(c):06x}"></span>{html_text.escape(lab)}</div>' for lab, c in legend
    )
    script = _viewer_script().replace("</script", "<\\/script")
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{html_text.escape(title)}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#repik-legend {{ position: absolute; left: 12px; top: 10px; font: 14px sans-serif; color: #222;
  background: rgba(255, 255, 255, 0.8); padding: 6px 10px; border-radius: 4px; pointer-events: none; }}
#repik-legend span {{ display: inline-block; width: 22px; height: 4px; margin: 0 8px 3px 0; vertical-align: middle; }}
#repik-legend b {{ display: block; margin-bottom: 4px; }}
#repik-legend small {{ display: block; margin-top: 4px; color: #555; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="repik-legend"><b>{html_text.escape(title)}</b>{html_text.escape(note)}{items}
<div><span style="background:#{_hex(LOOP_COLOR):06x}"></span>task loop</div>
<small>{"translucent: the entry configuration; " if ghost else ""}the animation: {duration:g} s, looping<br>
controls (play, pause, time slider, timeScale = speed): top right</small></div>
<script>
{script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var repikCommands = [
{cmds}
];
for (var i = 0; i < repikCommands.length; i++) {{
  var raw = atob(repikCommands[i]);
  var bytes = new Uint8Array(raw.length);
  for (var k = 0; k < raw.length; k++) {{ bytes[k] = raw.charCodeAt(k); }}
  viewer.handle_command_bytearray(bytes);
}}
repikCommands = null;
viewer.gui.open();  // the animation controls shown; the scene tree folded away
if (viewer.scene_tree && viewer.scene_tree.folder) {{ viewer.scene_tree.folder.close(); }}
document.title = document.title + " (loaded)";
</script>
</body>
</html>
"""
