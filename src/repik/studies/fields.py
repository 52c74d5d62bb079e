"""Typed readers of the values of a study file (TOML): each checks one value and names its field on error.

A field is named by its path in the file, with 0-based indices of arrays and arrays of tables, e.g.
``loops[0].circle.radius[1]``; the error is an :class:`~repik.errors.InvalidArgumentError` whose
``argument`` is that path and whose message says what was expected and what was found.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from typing import Any

from repik.errors import InvalidArgumentError

__all__ = [
    "described",
    "integer",
    "keys",
    "number",
    "pair",
    "string",
    "sweep_pair",
    "sweep_scalar",
    "table",
]


def _type_name(value: Any) -> str:
    return {bool: "boolean", int: "integer", float: "float", str: "string", list: "array", dict: "table"}.get(
        type(value), type(value).__name__
    )


def described(value: Any) -> str:
    """``got VALUE (TYPE)``, the value shortened to 60 characters: the end of a message about a bad value."""
    text = repr(value) if not isinstance(value, (dict, list)) else json.dumps(value, default=str)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"got {text} ({_type_name(value)})"


def table(value: Any, path: str) -> dict[str, Any]:
    """``value`` if it is a TOML table."""
    if not isinstance(value, dict):
        raise InvalidArgumentError(path, f"expected a table, {described(value)}")
    return value


def keys(mapping: dict[str, Any], path: str, allowed: Iterable[str], required: Iterable[str] = ()) -> None:
    """Every key of ``mapping`` is one of ``allowed``, and every ``required`` key is there."""
    allowed = tuple(allowed)
    for key in mapping:
        if key not in allowed:
            raise InvalidArgumentError(
                f"{path}.{key}" if path else key, f"unknown key; expected one of {', '.join(allowed)}"
            )
    for key in required:
        if key not in mapping:
            raise InvalidArgumentError(f"{path}.{key}" if path else key, "is required")


def number(value: Any, path: str, *, minimum: float | None = None, strict: bool = False) -> float:
    """A finite number (integer or float, not a boolean), at least ``minimum`` (above it if ``strict``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidArgumentError(path, f"expected a number, {described(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise InvalidArgumentError(path, f"must be finite, got {value!r}")
    if minimum is not None and (v < minimum or (strict and v == minimum)):
        raise InvalidArgumentError(
            path, f"must be {'greater than' if strict else 'at least'} {minimum:g}, got {value!r}"
        )
    return v


def integer(value: Any, path: str, *, minimum: int) -> int:
    """An integer (not a boolean, not a float) of at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidArgumentError(path, f"expected an integer, {described(value)}")
    if value < minimum:
        raise InvalidArgumentError(path, f"must be at least {minimum}, got {value}")
    return int(value)


def string(value: Any, path: str, choices: Iterable[str]) -> str:
    """One of the strings ``choices``."""
    choices = tuple(choices)
    if not isinstance(value, str):
        raise InvalidArgumentError(path, f"expected a string ({' | '.join(choices)}), {described(value)}")
    if value not in choices:
        raise InvalidArgumentError(path, f"unknown value {value!r}; choose one of {', '.join(choices)}")
    return value


def pair(value: Any, path: str, *, positive: bool = False) -> tuple[float, float]:
    """A pair ``[a, b]`` of finite numbers (both above 0 if ``positive``)."""
    if not isinstance(value, list) or len(value) != 2:
        raise InvalidArgumentError(path, f"expected a pair [a, b] of numbers, {described(value)}")
    a, b = (number(v, f"{path}[{i}]", minimum=0.0 if positive else None, strict=positive) for i, v in enumerate(value))
    return a, b


def sweep_scalar(value: Any, path: str, parse: Callable[[Any, str], Any]) -> list[Any]:
    """A number or a non-empty list of numbers (a list sweeps), each read by ``parse(value, path)``."""
    if isinstance(value, list):
        if not value:
            raise InvalidArgumentError(path, "is an empty list (give one value or a non-empty list to sweep)")
        return [parse(v, f"{path}[{i}]") for i, v in enumerate(value)]
    return [parse(value, path)]


def sweep_pair(value: Any, path: str, *, positive: bool = False) -> list[tuple[float, float]]:
    """A pair ``[a, b]`` or a non-empty list of pairs (a list sweeps)."""
    if isinstance(value, list) and not value:
        raise InvalidArgumentError(path, "is an empty list (give one pair [a, b] or a non-empty list of pairs)")
    if isinstance(value, list) and all(isinstance(v, list) for v in value):
        return [pair(v, f"{path}[{i}]", positive=positive) for i, v in enumerate(value)]
    return [pair(value, path, positive=positive)]
