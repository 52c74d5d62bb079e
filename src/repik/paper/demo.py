"""The paper's second simulation (section 5): a 4-link pendulum on the circle (2.5, 0.5), R = 1.25, from its
shortest entry configuration; the fitted augmenting functions compared with eq. (42) through Theorem 1."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from repik.algorithm import SolveResult, solve
from repik.augmentation import Augmentation
from repik.loops import Circle, sample_loop
from repik.nullspace import procrustes
from repik.robots.planar import PlanarArm
from repik.tracking.result import TrackResult
from repik.tracking.trackers import track_pinv

__all__ = ["PAPER_EQ42", "SecondSimulation", "second_simulation"]

#: eq. (42) of the paper: augmenting functions of the shortest loop of the second simulation (printed rounded)
PAPER_EQ42 = np.array([[0.49, -0.76, 0.16, 0.39], [0.046, 0.26, -0.65, 0.71]])
#: the printed entry configuration, degrees
ENTRY_DEG = (28.3, -6.7, -21.6, -20.0)


@dataclass(frozen=True)
class SecondSimulation:
    """The augmented loop, the drifting pseudo-inverse loop from the same entry, and the fit rotated onto
    eq. (42): by Theorem 1 a fit is defined up to a constant rotation of its rows, found here by Procrustes."""

    arm: PlanarArm
    loop: Circle
    augmented: SolveResult
    pinv: TrackResult
    rotation: NDArray[np.float64]

    @property
    def rotated(self) -> Augmentation:
        return self.augmented.augmentation.rotated(self.rotation)

    @property
    def gradient_norms(self) -> NDArray[np.float64]:
        """``||dk/dq||`` of the rotated linear functions (the paper prints 0.995 and 0.996)."""
        return np.linalg.norm(self.rotation @ self.augmented.augmentation.coefficients, axis=1)

    def x_loop(self, points: int = 360) -> NDArray[np.float64]:
        return sample_loop(self.loop, points)


def second_simulation() -> SecondSimulation:
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0))
    loop = Circle((2.5, 0.5), 1.25)
    q0 = np.deg2rad(ENTRY_DEG)
    res = solve(arm, loop, q0)
    pinv = track_pinv(arm, loop, q0)
    rot = procrustes(res.augmentation.coefficients, PAPER_EQ42)
    return SecondSimulation(arm=arm, loop=loop, augmented=res, pinv=pinv, rotation=rot)
