"""Radians inside, degrees at the edges: the ``*_deg`` views of a result's radian attributes."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["Degrees"]


class Degrees:
    """A read-only attribute that gives the radian attribute ``name`` of its object in degrees (a float), e.g.
    ``length_deg = Degrees("length")`` on a result class whose ``length`` is in radians."""

    def __init__(self, name: str, doc: str = "") -> None:
        self.name = name
        self.__doc__ = doc or f"``{name}`` in degrees."

    def __set_name__(self, owner: type, attr: str) -> None:
        self.attr = attr

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            return self
        return float(np.rad2deg(getattr(obj, self.name)))

    def __set__(self, obj: Any, value: Any) -> None:
        raise AttributeError(f"{self.attr} is derived from {self.name}; set {self.name} instead")
