"""Argument checks shared by the public functions (each error names the argument)."""

from __future__ import annotations

import os
import stat
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik._atomic import check_target
from repik.errors import InvalidArgumentError

#: largest magnitude of a length or a task coordinate (beyond it squares and products lose all precision)
MAX_MAGNITUDE = 1e9

#: the attributes of the Kinematics protocol that every algorithm calls
_KINEMATICS = ("n", "m", "fk", "jacobian", "task_error")


def as_float_array(
    value: Any, name: str, *, last_dim: int | None = None, min_ndim: int = 0, max_abs: float | None = None
) -> NDArray[np.float64]:
    """Convert ``value`` to a finite float64 array, checking its trailing dimension (and, with ``max_abs``,
    the magnitude of its entries)."""
    if value is None or isinstance(value, (str, bytes, dict, set)):
        raise InvalidArgumentError(name, f"expected an array of numbers, got {type(value).__name__}")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        why = "rows of different lengths" if "inhomogeneous" in str(exc) or "sequence" in str(exc) else str(exc)
        raise InvalidArgumentError(name, f"cannot be read as an array of numbers ({why})") from None
    if arr.ndim < min_ndim:
        raise InvalidArgumentError(name, f"expected at least {min_ndim} dimension(s), got shape {arr.shape}")
    if last_dim is not None and (arr.ndim == 0 or arr.shape[-1] != last_dim):
        raise InvalidArgumentError(name, f"expected shape (..., {last_dim}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError(name, "contains NaN or infinite values")
    if max_abs is not None and arr.size and float(np.max(np.abs(arr))) > max_abs:
        raise InvalidArgumentError(
            name, f"has a value of magnitude {float(np.max(np.abs(arr))):.3g}, above {max_abs:g}"
        )
    return arr


def _number(value: Any, name: str) -> float:
    """``value`` as a float (a bool or a string is bad input, not a number)."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise InvalidArgumentError(name, f"expected a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidArgumentError(name, f"expected a number, got {value!r}") from None


def finite_float(value: Any, name: str) -> float:
    """A finite real number (a bool, a string or NaN is bad input)."""
    v = _number(value, name)
    if not np.isfinite(v):
        raise InvalidArgumentError(name, f"must be finite, got {value!r}")
    return v


def check_kinematics(robot: Any, name: str = "robot") -> None:
    """``robot`` implements the Kinematics protocol (checked before any other argument that needs it)."""
    for attr in _KINEMATICS:
        if not hasattr(robot, attr):
            raise InvalidArgumentError(
                name, f"does not implement the Kinematics protocol (no {attr!r}; got {type(robot).__name__})"
            )


def positive_int(value: Any, name: str, *, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidArgumentError(name, f"expected an integer, got {value!r}")
    if value < minimum:
        raise InvalidArgumentError(name, f"must be at least {minimum}, got {value}")
    return int(value)


def positive_float(value: Any, name: str, *, allow_zero: bool = False) -> float:
    v = _number(value, name)
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InvalidArgumentError(name, f"must be {'non-negative' if allow_zero else 'positive'}, got {value!r}")
    return v


def output_file(out: Any, name: str, suffixes: Sequence[str]) -> Path:
    """``out`` as a :class:`~pathlib.Path` of a file to write: ending in one of ``suffixes``, a regular file or
    none yet (not a folder, a dangling link or a device), in an existing writable folder (checked before any
    work); errors name ``name``."""
    if not isinstance(out, (str, os.PathLike)) or not str(out):
        raise InvalidArgumentError(name, f"expected a file name ending in {' or '.join(suffixes)}, got {out!r}")
    p = Path(out)
    if p.is_dir():
        raise InvalidArgumentError(name, f"{p} is a directory; give a file name ending in {' or '.join(suffixes)}")
    if p.suffix.lower() not in suffixes:
        raise InvalidArgumentError(name, f"expected a file name ending in {' or '.join(suffixes)}, got {p}")
    check_target(p, name)
    return p


#: largest text input read whole (a loop CSV, a study, an obstacle file, an SRDF); larger ones are refused
MAX_INPUT_BYTES = 64 * 2**20


def read_input(path: Any, name: str, *, what: str = "file", max_bytes: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of an input file that is a regular file of at most ``max_bytes`` bytes, checked before it is
    read: a FIFO, a device (``/dev/zero``, ``/dev/urandom``), a socket or a directory is refused at once, never
    read (it may never end), and so is a larger file, or one that grows past the bound while it is read.
    Errors name ``name``; ``what`` says what the file is (``"loop CSV"``)."""
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # opening a FIFO must not wait for a writer
    except FileNotFoundError:
        raise InvalidArgumentError(name, f"cannot read {p}: there is no {what} there") from None
    except IsADirectoryError:
        raise InvalidArgumentError(name, f"{p} is a directory, not a {what}") from None
    except OSError as exc:
        raise InvalidArgumentError(name, f"cannot read {p}: {exc.strerror}") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        if stat.S_ISDIR(info.st_mode):
            raise InvalidArgumentError(name, f"{p} is a directory, not a {what}")
        kind = "a FIFO (named pipe)" if stat.S_ISFIFO(info.st_mode) else "a device or a socket"
        raise InvalidArgumentError(name, f"{p} is {kind}, not a regular {what}: it is not read")
    with os.fdopen(fd, "rb") as fh:
        if info.st_size > max_bytes:
            raise InvalidArgumentError(name, f"{p} has {info.st_size} bytes; a {what} is at most {max_bytes} bytes")
        try:
            data = fh.read(max_bytes + 1)
        except OSError as exc:
            raise InvalidArgumentError(name, f"cannot read {p}: {exc.strerror}") from None
    if len(data) > max_bytes:
        raise InvalidArgumentError(name, f"{p} has more than {max_bytes} bytes; a {what} is at most {max_bytes} bytes")
    return data


def read_input_text(path: Any, name: str, *, what: str = "file", max_bytes: int = MAX_INPUT_BYTES) -> str:
    """:func:`read_input` decoded as UTF-8 (a byte-order mark dropped); not UTF-8 is an error naming ``name``."""
    raw = read_input(path, name, what=what, max_bytes=max_bytes)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InvalidArgumentError(
            name, f"{path} is not a UTF-8 text file (byte {exc.start} cannot be decoded)"
        ) from None
