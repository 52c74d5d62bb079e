"""Joint torques of a URDF arm along a trajectory: Pinocchio's inverse dynamics and the URDF's efforts.

:class:`TorqueModel` gives ``tau = M(q) qdd + C(q, qd) qd + g(q)`` by the recursive Newton-Euler algorithm
(Pinocchio's ``rnea``, with the URDF's inertias and gravity ``-9.81 m/s²`` along the world's z) for the joints
of the chain, every other joint of the URDF at rest at its neutral position, and the torque limits
``|tau_i| <= effort_i`` from ``<limit effort>``. The time law gives it to toppra as its
``JointTorqueConstraint``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.errors import InvalidArgumentError

__all__ = ["TorqueModel"]

FloatArray = NDArray[np.float64]


class TorqueModel:
    """Inverse dynamics and torque limits of a URDF arm (module docstring).

    Parameters
    ----------
    robot : UrdfArm
        The arm (:class:`~repik.robots.UrdfArm`): its Pinocchio model, inertias and ``<limit effort>``.

    Attributes
    ----------
    robot : UrdfArm
        The arm.
    model : pinocchio.Model
        Its Pinocchio model (the whole URDF).
    effort : ndarray
        The torque limits ``(n,)`` of the chain's joints, N m (N for prismatic joints).

    Raises
    ------
    InvalidArgumentError
        Naming ``torque_limits`` for a robot without a URDF, a joint of the chain without an effort limit, or a
        URDF without inertias (every torque would be zero).
    """

    def __init__(self, robot: Any) -> None:
        import pinocchio as pin

        if not hasattr(robot, "pinocchio_joint_ids") or not hasattr(robot, "to_pinocchio"):
            raise InvalidArgumentError("torque_limits", "joint torques need a URDF arm (its inertias and efforts)")
        self.robot = robot
        self.model = robot.model
        self._data = self.model.createData()
        self._v = np.array([self.model.joints[j].idx_v for j in robot.pinocchio_joint_ids], dtype=np.intp)
        effort = np.asarray(self.model.effortLimit, dtype=np.float64)[self._v]
        bad = [name for name, e in zip(robot.joint_names, effort, strict=True) if not (np.isfinite(e) and e > 0)]
        if bad:
            raise InvalidArgumentError("torque_limits", f"the URDF gives no effort limit for {', '.join(bad)}")
        mass = sum(float(self.model.inertias[j].mass) for j in range(1, self.model.njoints))
        if not mass > 0.0:  # without inertias every torque is zero: the limits would hold whatever the law
            raise InvalidArgumentError(
                "torque_limits", "the URDF gives no inertias (no <inertial> masses): no joint torques to limit"
            )
        self.effort: FloatArray = effort
        self.effort.setflags(write=False)
        self._rnea = pin.rnea  # pyright: ignore[reportAttributeAccessIssue]  # pinocchio ships no types for rnea

    @property
    def n(self) -> int:
        """The number of joints of the chain."""
        return int(self._v.shape[0])

    def __call__(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """Joint torques ``(..., n)`` (N m) at ``q``, ``qd``, ``qdd`` ``(..., n)``.

        Parameters
        ----------
        q : array_like
            Positions ``(..., n)``, radians.
        qd : array_like
            Velocities ``(..., n)``, rad/s.
        qdd : array_like
            Accelerations ``(..., n)``, rad/s².

        Returns
        -------
        ndarray
            ``tau = M(q) qdd + C(q, qd) qd + g(q)`` ``(..., n)``, by Pinocchio's ``rnea``.
        """
        q = np.asarray(q, dtype=np.float64)
        shape = q.shape
        qp = np.asarray(self.robot.to_pinocchio(q.reshape(-1, shape[-1])), dtype=np.float64)
        v = np.zeros((qp.shape[0], self.model.nv))
        a = np.zeros_like(v)
        v[:, self._v] = np.asarray(qd, dtype=np.float64).reshape(-1, shape[-1])
        a[:, self._v] = np.asarray(qdd, dtype=np.float64).reshape(-1, shape[-1])
        out = np.empty((qp.shape[0], self.n))
        for k in range(qp.shape[0]):
            out[k] = np.asarray(self._rnea(self.model, self._data, qp[k], v[k], a[k]))[self._v]
        return out.reshape(shape)

    def gravity(self, q: ArrayLike) -> FloatArray:
        """The torques holding the arm still at ``q``: ``tau(q, 0, 0)``.

        Parameters
        ----------
        q : array_like
            Positions ``(..., n)``, radians.

        Returns
        -------
        ndarray
            The gravity torques ``(..., n)``, N m.
        """
        q = np.asarray(q, dtype=np.float64)
        return self(q, np.zeros_like(q), np.zeros_like(q))

    def ratio(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """``|tau_i| / effort_i`` ``(..., n)``.

        Parameters
        ----------
        q, qd, qdd : array_like
            The motion's positions, velocities and accelerations ``(..., n)``, as for :meth:`__call__`.

        Returns
        -------
        ndarray
            Each joint's torque over its limit ``(..., n)``.
        """
        return np.abs(self(q, qd, qdd)) / self.effort

    def slowdown(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> float:
        """A factor ``k >= 1`` such that the same motion ``k`` times slower (velocities / k, accelerations /
        k²) keeps every torque within its limit: the part of ``tau`` that is not gravity scales as ``1 / k²``,
        so ``k² >= max |tau - g| / (effort - |g|)``.

        Parameters
        ----------
        q, qd, qdd : ndarray
            The samples ``(K, n)`` of the motion to slow down: positions, velocities, accelerations.

        Returns
        -------
        float
            ``k`` (1 where every torque is within its limit; ``inf`` where gravity alone exceeds one).
        """
        tau, g = self(q, qd, qdd), self.gravity(q)
        if np.all(np.abs(tau) <= self.effort):
            return 1.0
        room = self.effort - np.abs(g)
        if np.any(room <= 0):
            return float("inf")
        return float(np.sqrt(np.max(np.abs(tau - g) / room)))
