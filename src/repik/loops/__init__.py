"""Closed task-space loops x(s), s in [0, 1] (the X-loop of eq. 2): planar and spatial."""

from repik.loops.base import Held, Loop, degenerate_reason, read_csv_table, sample_loop
from repik.loops.planar import Circle, Ellipse, Polyline
from repik.loops.spatial import Circle3D, Spline3D, rpy_matrix

__all__ = [
    "Circle",
    "Circle3D",
    "Ellipse",
    "Held",
    "Loop",
    "Polyline",
    "Spline3D",
    "degenerate_reason",
    "read_csv_table",
    "rpy_matrix",
    "sample_loop",
]
