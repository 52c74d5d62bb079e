"""Task spaces as objects: what a loop sample holds, the residual Newton drives to zero, the rows of the Jacobian.

A robot gives kinematics (the tip frame's position ``p``, rotation ``R`` and the 6 x n geometric Jacobian ``J6``
in the base frame, linear rows first); a task turns them into its own coordinates; a loop gives the targets. Each
task owns

* its dimension ``m`` (the rows of the Jacobian and of the residual) and the width ``d`` of one loop sample
  (``d > m`` where a sample holds a rotation matrix or a unit vector);
* :meth:`Task.values` (the sample of a configuration), :meth:`Task.residual` (the ``m`` numbers Newton drives to
  zero) and :meth:`Task.rows` (their derivative, from ``J6``);
* its name in the command line and in JSON (:attr:`Task.name`) and its description in reports.

The tasks:

* :class:`Position` — position coordinates of the tip, any subset of ``x, y, z`` (``"xy"`` for a planar arm).
* :class:`Pose` — position and the full orientation; the residual is the world-frame rotation error
  ``log3(R_target R^T)`` (its rows are the angular velocity), so Newton converges quadratically on rotations.
* :class:`PlanarPose` — position in a plane and the absolute angle about the plane's normal (the paper's pose
  task of a planar pendulum, eq. 40): every revolute joint must turn about that normal.
* :class:`ToolAxis` — position and the direction of one axis of the tool frame; the spin about it is free
  (m = 5: a 6-joint arm keeps one degree of redundancy). The direction part of the residual is the target
  direction ``t`` seen in the plane normal to the current tool axis ``z``: ``e = B^T t`` with ``B`` an
  orthonormal basis of that plane, and its rows are ``B^T (omega x z)``, the tool axis' velocity in the same
  basis. A Newton step does not depend on which basis of the plane is taken (a rotation of ``B`` rotates the
  residual and the rows alike), so ``B`` is chosen from ``z`` alone, without a chart: ``|e| = sin(angle)`` up to
  a right angle. Beyond it the residual is stretched to ``2 - sin(angle)`` (same direction), so that ``|e|``
  grows with the angle all the way to the opposite direction and the antipode is no false root.

Strings stay as shorthands: ``"position"``, ``"pose"``, ``"planar-pose"``, ``"tool-axis"`` (:func:`as_task`).
"""

from __future__ import annotations

from repik.errors import InvalidArgumentError
from repik.tasks.base import ROTATION_NAMES, TASK_NAMES, ChainGeometry, Task, axes_text, parse_axes
from repik.tasks.frames import PlanarPose, Pose, Position
from repik.tasks.tool_axis import ToolAxis, axis_angle_deg, unit_direction

__all__ = [
    "TASK_NAMES",
    "ChainGeometry",
    "PlanarPose",
    "Pose",
    "Position",
    "Task",
    "ToolAxis",
    "as_task",
    "axis_angle_deg",
    "parse_axes",
    "unit_direction",
]


# -- shorthands ------------------------------------------------------------------------------------------
def as_task(task: Task | str, axes: str | None = None, *, planar: bool = False) -> Task:
    """A task object from a :class:`Task` or a shorthand: ``"position"`` (with ``axes``, default ``"xyz"``, or
    ``"xy"`` when ``planar``), ``"pose"`` (``axes`` like ``"xyz,rxryrz"`` for a full pose or ``"xy,rz"`` for a
    planar one; the default is a full pose, or the planar pose when ``planar``), ``"planar-pose"``,
    ``"tool-axis"`` (the tool frame's z axis).

    Parameters
    ----------
    task : Task or str
        A task object (returned as it is) or one of :data:`TASK_NAMES`.
    axes : str, optional
        The coordinates kept, for a task given by name.
    planar : bool
        The robot is planar (changes the defaults).

    Returns
    -------
    Task
        The task.

    Raises
    ------
    InvalidArgumentError
        Naming ``task`` or ``axes``.

    Examples
    --------
    >>> from repik.tasks import as_task
    >>> as_task("tool-axis").name, as_task("position", planar=True).name
    ('tool-axis', 'position')
    """
    if isinstance(task, Task):
        if axes is not None:
            raise InvalidArgumentError("axes", "belongs to a task given by name; a Task object carries its own axes")
        return task
    if not isinstance(task, str) or task not in TASK_NAMES:
        names = ", ".join(TASK_NAMES)
        raise InvalidArgumentError("task", f"expected a repik.tasks.Task or one of {names}, got {task!r}")
    if task == "tool-axis":
        if axes is not None and parse_axes(axes) != ((0, 1, 2), ()):
            raise InvalidArgumentError("axes", f"a tool-axis task keeps x, y, z and the tool axis, not {axes!r}")
        return ToolAxis()
    if task == "position":
        if axes is not None and parse_axes(axes)[1]:
            raise InvalidArgumentError("axes", f"{axes!r} keeps rotation axes: they need task='pose'")
        return Position(axes if axes is not None else ("xy" if planar else "xyz"))
    if axes is None:
        return PlanarPose() if planar or task == "planar-pose" else Pose()
    pos, rot = parse_axes(axes)
    if not rot:
        raise InvalidArgumentError("axes", f"{axes!r} keeps no rotation axis: use task='position'")
    if len(rot) == 2:
        raise InvalidArgumentError(
            "axes", f"{axes!r} keeps two rotation axes: keep all three (rxryrz), one axis of a planar chain, or use "
            "task='tool-axis' (position and a tool direction)"
        )
    if not pos:
        raise InvalidArgumentError("axes", f"{axes!r} keeps no position axis")
    text = axes_text(pos, ())
    if len(rot) == 3:
        if task == "planar-pose":
            raise InvalidArgumentError("axes", f"a planar pose keeps one rotation axis, not {axes!r}")
        return Pose(text)
    return PlanarPose(text, ROTATION_NAMES[rot[0]])
