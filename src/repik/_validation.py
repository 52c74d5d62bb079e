"""Argument checks shared by the public functions (each error names the argument)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.errors import InvalidArgumentError


def as_float_array(value: Any, name: str, *, last_dim: int | None = None, min_ndim: int = 0) -> NDArray[np.float64]:
    """Convert ``value`` to a finite float64 array, checking its trailing dimension."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, f"cannot be read as an array of numbers ({exc})") from None
    if arr.ndim < min_ndim:
        raise InvalidArgumentError(name, f"expected at least {min_ndim} dimension(s), got shape {arr.shape}")
    if last_dim is not None and (arr.ndim == 0 or arr.shape[-1] != last_dim):
        raise InvalidArgumentError(name, f"expected shape (..., {last_dim}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError(name, "contains NaN or infinite values")
    return arr


def positive_int(value: Any, name: str, *, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidArgumentError(name, f"expected an integer, got {value!r}")
    if value < minimum:
        raise InvalidArgumentError(name, f"must be at least {minimum}, got {value}")
    return int(value)


def positive_float(value: Any, name: str, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidArgumentError(name, f"expected a number, got {value!r}") from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InvalidArgumentError(name, f"must be {'non-negative' if allow_zero else 'positive'}, got {value!r}")
    return v
