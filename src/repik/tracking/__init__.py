"""Newton trackers along a sampled loop: pseudo-inverse (eq. 4), augmented (eq. 5), drift compensation.

``trackers`` holds the public functions and the numpy engine, ``compiled`` the numba kernels,
``drift`` the drift-compensated baseline, ``result`` the :class:`TrackResult` they all return.
"""

from repik.tracking.drift import track_drift_compensated
from repik.tracking.result import TrackResult, loop_length
from repik.tracking.trackers import track_augmented, track_pinv

__all__ = ["TrackResult", "loop_length", "track_augmented", "track_drift_compensated", "track_pinv"]
