"""What the algorithms need of a robot: the :class:`Kinematics` protocol.

Every function is batch first: ``q`` of shape ``(..., n)`` gives task coordinates ``(..., d)`` and
Jacobians ``(..., m, n)``. A robot whose task coordinates live on a manifold (a pose with a rotation) may use
a larger ``d`` than ``m`` and map differences to ``m`` tangent coordinates with :meth:`Kinematics.task_error`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Map angles to ``[-pi, pi)``.

    Parameters
    ----------
    angle : array_like
        Angles, radians, any shape.

    Returns
    -------
    ndarray
        The same angles in ``[-pi, pi)``.

    Examples
    --------
    >>> import numpy as np
    >>> from repik.robots import wrap_angle
    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    """
    a = np.asarray(angle, dtype=np.float64)
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@runtime_checkable
class Kinematics(Protocol):
    """What the algorithms need of a robot.

    ``n`` joints, ``m`` task coordinates (``r = n - m`` is the redundancy). ``fk`` and ``jacobian`` take any
    leading batch shape. ``task_error(x_target, x)`` is the ``(..., m)`` difference used by the Newton step;
    ``J`` must be the derivative of ``fk`` in the same coordinates.
    """

    @property
    def n(self) -> int:
        """Joints."""
        ...

    @property
    def m(self) -> int:
        """Task coordinates."""
        ...

    def fk(self, q: ArrayLike) -> FloatArray:
        """The task coordinates ``(..., m)`` of configurations ``q`` ``(..., n)`` (radians; metres for a
        prismatic joint); positions in metres (or the arm's length unit), angles in radians."""
        ...

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """``dfk/dq`` ``(..., m, n)`` at ``q`` ``(..., n)``, in the coordinates of :meth:`task_error`."""
        ...

    def task_error(self, x_target: ArrayLike, x: ArrayLike) -> FloatArray:
        """The Newton residual ``(..., m)`` from ``x`` to ``x_target``: the difference of positions, then the
        task's angular part (a wrapped angle difference, a rotation error, a tool-axis residual)."""
        ...
