"""A URDF read into a Pinocchio model, checked, and the serial chain of a tip frame found in it: the parsing side
of :class:`~repik.robots.urdf.UrdfArm` (packaged robots, joint checks, mimic joints, rate limits, task axes)."""

from __future__ import annotations

import contextlib
import math
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik._validation import MAX_MAGNITUDE
from repik.errors import InvalidArgumentError
from repik.limits import check_model_dofs
from repik.tasks import parse_axes

__all__ = [
    "build_model",
    "chain_joints",
    "find_chain",
    "frame_index",
    "packaged_urdf",
    "packaged_urdfs",
    "parse_axes",
    "rate_limits",
]

FloatArray = NDArray[np.float64]

#: most joints (fixed ones included) a URDF may have; beyond it even parsing takes long (and urdfdom crashes at
#: a few thousand)
MAX_JOINTS = 2000
#: degrees of freedom of the URDF joint types
_DOFS = {"revolute": 1, "continuous": 1, "prismatic": 1, "planar": 3, "floating": 6}

#: Pinocchio joint models on a chain this module handles: revolute (bounded), continuous and prismatic
REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
CONTINUOUS = {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"}
PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


# -- packaged robots -------------------------------------------------------------------------------------
def packaged_urdfs() -> list[str]:
    """Names of the URDFs shipped with repik.

    Returns
    -------
    list of str
        The names :func:`packaged_urdf` takes.

    Examples
    --------
    >>> from repik.robots import packaged_urdfs
    >>> packaged_urdfs()
    ['panda', 'pendulum3', 'pendulum4', 'pendulum5']
    """
    root = resources.files("repik.robots").joinpath("data")
    return sorted(p.name[: -len(".urdf")] for p in root.iterdir() if p.name.endswith(".urdf"))


def packaged_urdf(name: str) -> Path:
    """Path of a URDF shipped with repik as package data, e.g. ``packaged_urdf("panda")``.

    ``panda``: a 7-joint arm from the Franka Emika Panda's published modified DH table, with its joint limits
    (tips ``panda_link8``, the flange, and ``panda_hand_tcp``). ``pendulum3/4/5``: the planar pendula of the
    paper, unit links, unlimited joints (tip ``tip``).

    Parameters
    ----------
    name : str
        One of :func:`packaged_urdfs`.

    Returns
    -------
    Path
        The URDF file.

    Raises
    ------
    InvalidArgumentError
        Naming ``name`` for an unknown one, listing the known ones.
    """
    if not isinstance(name, str):
        raise InvalidArgumentError("name", f"expected the name of a packaged URDF, got {name!r}")
    stem = name[: -len(".urdf")] if name.endswith(".urdf") else name
    available = packaged_urdfs()
    if stem not in available:
        raise InvalidArgumentError("name", f"no packaged URDF {name!r}; available: {', '.join(available)}")
    return Path(str(resources.files("repik.robots").joinpath("data", f"{stem}.urdf")))


# -- parsing ---------------------------------------------------------------------------------------------
@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Collect what C++ code writes on file descriptor 2 (urdfdom reports its parse errors there)."""
    lines: list[str] = []
    with tempfile.TemporaryFile() as tmp:
        sys.stderr.flush()
        try:
            saved = os.dup(2)
        except OSError:  # no descriptor 2 to redirect: parse without the details
            yield lines
            return
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines += tmp.read().decode(errors="replace").splitlines()


def urdfdom_reason(lines: list[str]) -> str:
    msgs = []
    for line in lines:
        text = line.strip()
        if not text or text.startswith("at line"):
            continue
        text = re.sub(r"^Error:\s*", "", text)
        msgs.append(text)
    return "; ".join(msgs)


def check_joints(root: ET.Element, where: str) -> None:
    """What urdfdom accepts but kinematics cannot use: a moving joint's zero or non-finite axis, non-finite or
    inverted limits (lower > upper). Errors name ``path`` and the joint. The joints are counted first: the
    model Pinocchio builds grows with the cube of its degrees of freedom (see :func:`repik.limits.check_model_dofs`)."""
    joints = list(root.iter("joint"))
    if len(joints) > MAX_JOINTS:
        raise InvalidArgumentError("path", f"{where} has {len(joints)} joints; at most {MAX_JOINTS} are read")
    dofs = sum(_DOFS.get(j.get("type", ""), 0) for j in joints)
    check_model_dofs("path", where, dofs=dofs)
    for joint in joints:
        name, kind = joint.get("name", "?"), joint.get("type", "")
        origin = joint.find("origin")
        for key in ("xyz", "rpy"):
            text = "0 0 0" if origin is None else origin.get(key, "0 0 0")
            try:
                values = [float(v) for v in text.split()]
            except ValueError:
                values = [math.nan]
            if not all(math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in values):
                raise InvalidArgumentError(
                    "path",
                    f"{where}: joint {name!r} has origin {key}={text!r}: "
                    f"expected finite numbers up to {MAX_MAGNITUDE:g}",
                )
        if kind not in ("revolute", "continuous", "prismatic"):
            continue
        axis = joint.find("axis")
        if axis is not None and axis.get("xyz") is not None:
            text = axis.get("xyz", "")
            try:
                xyz = [float(v) for v in text.split()]
            except ValueError:
                xyz = []
            if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
                raise InvalidArgumentError(
                    "path", f"{where}: joint {name!r} has axis xyz={text!r}, not 3 finite numbers"
                )
            if math.hypot(*xyz) < 1e-12:
                raise InvalidArgumentError("path", f"{where}: joint {name!r} has a zero axis (xyz={text!r})")
        limit = joint.find("limit")
        if limit is not None and limit.get("acceleration") is not None:
            _check_acceleration(limit.get("acceleration", ""), name, where)
        if limit is None or kind == "continuous":
            continue
        bounds = {}
        for key in ("lower", "upper"):
            if limit.get(key) is None:
                continue
            try:
                bounds[key] = float(limit.get(key, ""))
            except ValueError:
                bounds[key] = math.nan
            if not math.isfinite(bounds[key]):
                raise InvalidArgumentError(
                    "path", f"{where}: joint {name!r} has {key}={limit.get(key)!r}, not a finite number"
                )
        if len(bounds) == 2 and bounds["lower"] > bounds["upper"]:
            raise InvalidArgumentError(
                "path",
                f"{where}: joint {name!r} has lower limit {bounds['lower']:g} above its upper limit "
                f"{bounds['upper']:g}",
            )


def _check_acceleration(text: str, name: str, where: str) -> None:
    """A joint's ``acceleration`` attribute is a positive finite number (rad/s² or m/s²), else an error: it would
    otherwise fall back to the default limit without a word."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InvalidArgumentError(
            "path", f"{where}: joint {name!r} has acceleration={text!r}: expected a positive finite number"
        )


def build_model(xml: str, where: str) -> Any:
    """Pinocchio model from URDF text; malformed input raises :class:`InvalidArgumentError` naming ``path``."""
    import pinocchio as pin

    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise InvalidArgumentError("path", f"{where} is not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise InvalidArgumentError("path", f"{where}: the root element is <{root.tag}>, a URDF needs <robot>")
    check_joints(root, where)
    with captured_stderr() as lines:
        try:
            model = pin.buildModelFromXML(xml)
        except (ValueError, RuntimeError) as exc:
            model, error = None, str(exc)
    if model is None:
        reason = urdfdom_reason(lines) or error
        raise InvalidArgumentError("path", f"{where} is not a valid URDF: {reason}")
    return model


def mimic_joints(xml: str) -> dict[str, str]:
    """URDF joints with a ``<mimic>`` element, mapped to the joint they follow."""
    root = ET.fromstring(xml)
    out = {}
    for joint in root.iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            out[str(joint.get("name"))] = str(mimic.get("joint"))
    return out


def skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def frame_parent(frame: Any) -> int:
    return int(frame.parentJoint if hasattr(frame, "parentJoint") else frame.parent)


# -- the robot -------------------------------------------------------------------------------------------


def rate_limits(xml: str, model: Any, chain: tuple[int, ...] | list[int]) -> tuple[FloatArray, FloatArray]:
    """Velocity limits (Pinocchio's, from ``<limit velocity>``) and acceleration limits (the ``acceleration``
    attribute of ``<limit>``, checked positive when present) of the chain's joints, ``inf`` where absent."""
    limit_of = {j.get("name"): j.find("limit") for j in ET.fromstring(xml).iter("joint")}
    vel, acc = [], []
    for j in chain:
        v = float(model.velocityLimit[model.joints[j].idx_v])
        vel.append(v if 0.0 < v < 1e300 else np.inf)
        element = limit_of.get(model.names[j])
        try:
            a = float(element.get("acceleration", "inf")) if element is not None else np.inf
        except ValueError:
            a = np.inf
        acc.append(a if 0.0 < a < np.inf else np.inf)
    out = np.array(vel), np.array(acc)
    for arr in out:
        arr.setflags(write=False)
    return out


def frame_index(model: Any, name: str) -> int:
    """The frame ``name`` of a Pinocchio model; where a link and a joint share the name (URDF allows it), the
    link's (Pinocchio's ``getFrameId`` refuses the ambiguity)."""
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    bodies = [i for i in matches if str(model.frames[i].type) == "BODY"]
    if not matches:
        raise InvalidArgumentError("tip", f"no frame named {name!r}")
    return (bodies or matches)[0]


def find_chain(model: Any, xml: str, tip: str, base: str | None) -> tuple[list[int], Any, Any]:
    """The joints from the base's joint (excluded) to the tip's, the tip frame, and the base frame's placement
    (``None`` for the root); errors name ``tip`` or ``base``. Mimic joints on the chain are refused."""
    frame_names = [f.name for f in model.frames]

    def frame_id(name: str | None, argument: str) -> int:
        if not isinstance(name, str) or not model.existFrame(name):
            bodies = [f.name for f in model.frames if str(f.type) == "BODY"]
            shown = ", ".join(bodies if len(bodies) <= 16 else [*bodies[:6], "...", *bodies[-6:]])
            raise InvalidArgumentError(
                argument,
                f"no frame named {name!r} in robot {model.name!r}; its links are: {shown} "
                f"({len(frame_names)} frames in all, joints included)",
            )
        return frame_index(model, name)

    tip_frame = model.frames[frame_id(tip, "tip")]
    if base is None:
        base_joint, base_placement = 0, None
    else:
        base_frame = model.frames[frame_id(base, "base")]
        base_joint, base_placement = frame_parent(base_frame), base_frame.placement
    chain: list[int] = []
    j = frame_parent(tip_frame)
    while j != base_joint:
        if j == 0:
            raise InvalidArgumentError(
                "base", f"frame {base!r} is not on the path from the root of {model.name!r} to tip {tip!r}"
            )
        chain.append(j)
        j = int(model.parents[j])
    chain.reverse()
    if not chain:
        raise InvalidArgumentError("tip", f"no joint moves {tip!r} relative to the base {base or 'world'!r}")
    mimics = mimic_joints(xml)
    for j in chain:
        if model.names[j] in mimics:
            raise InvalidArgumentError(
                "tip",
                f"joint {model.names[j]!r} on the chain to {tip!r} mimics {mimics[model.names[j]]!r}: "
                "mimic joints are not supported (choose a tip before it)",
            )
    return chain, tip_frame, base_placement


def chain_joints(model: Any, chain: list[int], tip: str) -> dict[str, Any]:
    """Per joint of the chain: its kind (revolute or prismatic), placement in its parent (rotation,
    translation), unit axis, position limits (``inf`` where unbounded) and name; errors name ``path``."""
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    out: dict[str, list[Any]] = {k: [] for k in ("kinds", "rot", "trans", "axis", "lower", "upper", "names")}
    for j in chain:
        jm = model.joints[j]
        short = jm.shortname()
        name = model.names[j]
        if not (short in REVOLUTE or short in CONTINUOUS or short in PRISMATIC):
            raise InvalidArgumentError(
                "path",
                f"joint {name!r} on the chain to {tip!r} is a {short.removeprefix('JointModel')} joint: "
                "only revolute, continuous and prismatic joints are supported",
            )
        S = np.asarray(data.joints[j].S, dtype=np.float64).reshape(6)  # motion subspace (linear; angular)
        kind, a = ("prismatic", S[:3]) if short in PRISMATIC else ("revolute", S[3:])
        if short in CONTINUOUS:
            lo, hi = -np.inf, np.inf
        else:
            lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
            lo = -np.inf if lo <= -1e300 else lo
            hi = np.inf if hi >= 1e300 else hi
        M = model.jointPlacements[j]
        out["kinds"].append(kind)
        out["rot"].append(np.asarray(M.rotation, dtype=np.float64))
        out["trans"].append(np.asarray(M.translation, dtype=np.float64))
        out["axis"].append(a / np.linalg.norm(a))
        out["lower"].append(lo)
        out["upper"].append(hi)
        out["names"].append(name)
    return out
