# Partial stub of coal's Python bindings (the collision shapes repik reads; see typings/README.md).
from typing import Any

import numpy as np
from numpy.typing import NDArray

class CollisionGeometry:
    def __getattr__(self, name: str) -> Any: ...

class Sphere(CollisionGeometry):
    radius: float
    def __init__(self, radius: float) -> None: ...

class Capsule(CollisionGeometry):
    radius: float
    halfLength: float
    def __init__(self, radius: float, length: float) -> None: ...

class Cylinder(CollisionGeometry):
    radius: float
    halfLength: float
    def __init__(self, radius: float, length: float) -> None: ...

class Cone(CollisionGeometry):
    radius: float
    halfLength: float
    def __init__(self, radius: float, length: float) -> None: ...

class Halfspace(CollisionGeometry):
    n: Any
    d: float
    def __init__(self, n: Any, d: float) -> None: ...

class Box(CollisionGeometry):
    halfSide: NDArray[np.float64]
    def __init__(self, x: float, y: float, z: float) -> None: ...
