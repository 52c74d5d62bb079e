"""Rate limits of robots known by name, with where each figure comes from.

A URDF carries joint velocity limits (``<limit velocity>``) and efforts (``<limit effort>``) but no
acceleration limits, which the time parametrisation needs. This table gives them for the robots repik loads by
name, only where the manufacturer publishes them. A robot left out has no published joint acceleration limits
known to repik: give ``amax`` (``--amax``), or bound the accelerations by the joint torques
(``torque_limits=True``, ``--torque-limits``).

- ``panda`` (Franka Emika Panda / Franka Research 3 arm): Franka's "Robot and interface specifications" of the
  Franka Control Interface documentation (frankaemika.github.io/docs/control_parameters.html) list the joint
  acceleration limits 15, 7.5, 10, 12.5, 15, 20, 20 rad/s² for joints 1 to 7; the same page gives the velocity
  limits the URDF carries (2.175 rad/s for joints 1-4, 2.61 rad/s for 5-7). Its ready pose, (0, -45, 0, -135,
  0, 90, 45) degrees, is the ``default`` group state of the Panda SRDF of example-robot-data (6.0.0) and the
  pose Franka's examples start from.
- ``ur5`` (Universal Robots UR5): left out. Universal Robots' datasheet gives joint speeds (180 °/s) but no
  acceleration limits: the controller limits joint torques, and the acceleration figures of the ROS MoveIt
  configurations are their maintainers' conservative choices, not the manufacturer's.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["KNOWN_RATES", "RobotRates", "known_rates", "ready_configuration", "srdf_ready_configuration"]


@dataclass(frozen=True)
class RobotRates:
    """Published figures of one robot: its joints (in the URDF's names), acceleration limits (rad/s²), a ready
    configuration (rad) where one is known, and the source in words."""

    joint_names: tuple[str, ...]
    acceleration: tuple[float, ...]
    source: str
    ready: tuple[float, ...] | None = None

    def acceleration_limits(self) -> NDArray[np.float64]:
        return np.array(self.acceleration, dtype=np.float64)

    def ready_configuration(self) -> NDArray[np.float64] | None:
        return None if self.ready is None else np.array(self.ready, dtype=np.float64)


KNOWN_RATES: dict[str, RobotRates] = {
    "panda": RobotRates(
        joint_names=tuple(f"panda_joint{i}" for i in range(1, 8)),
        acceleration=(15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
        source="Franka Control Interface documentation, robot and interface specifications",
        ready=(0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4),
    ),
}


def known_rates(name: str | None, joint_names: tuple[str, ...] | list[str] | None = None) -> RobotRates | None:
    """The table's entry for robot ``name``, or ``None``; with ``joint_names``, only if the robot's chain is
    exactly the table's joints (a sub-chain or another robot of the same name gets nothing)."""
    entry = KNOWN_RATES.get(str(name).lower()) if name is not None else None
    if entry is None or (joint_names is not None and tuple(joint_names) != entry.joint_names):
        return None
    return entry


#: group states of an SRDF taken as the ready configuration, in this order (else the first that covers the chain)
READY_STATES = ("ready", "home", "default")


def srdf_ready_configuration(
    srdf: str | os.PathLike[str], joint_names: tuple[str, ...] | list[str]
) -> NDArray[np.float64] | None:
    """The configuration of an SRDF ``<group_state>`` that sets every joint of ``joint_names`` (rad): the one
    named ``ready``, ``home`` or ``default`` (in this order), else the first; ``None`` without one."""
    try:
        root = ET.parse(srdf).getroot()
    except (OSError, ET.ParseError):
        return None
    found: dict[str, NDArray[np.float64]] = {}
    for state in root.iter("group_state"):
        values = {j.get("name"): j.get("value") for j in state.iter("joint")}
        try:
            q = np.array([float(str(values[name])) for name in joint_names])
        except (KeyError, TypeError, ValueError):
            continue
        found.setdefault(str(state.get("name")), q)
    for name in READY_STATES:
        if name in found:
            return found[name]
    return next(iter(found.values()), None)


def ready_configuration(
    joint_names: tuple[str, ...] | list[str], *, srdf: str | os.PathLike[str] | None = None, name: str | None = None
) -> NDArray[np.float64] | None:
    """The robot's ready configuration where one is known: from its SRDF (:func:`srdf_ready_configuration`),
    else from the table for a robot known by ``name``; ``None`` otherwise."""
    if srdf is not None:
        q = srdf_ready_configuration(srdf, joint_names)
        if q is not None:
            return q
    entry = known_rates(name, joint_names)
    return None if entry is None else entry.ready_configuration()
