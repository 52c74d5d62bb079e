"""The status of a run: one string enum for every result of repik.

A numerical or physical failure is a status on the result, with ``reason`` saying where and why; only bad
arguments raise. The values are plain strings (``Status.OK == "ok"``), so they compare with and serialise as
strings in JSON, CSV and SQLite.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["TRACKER_CODES", "Status"]


class Status(StrEnum):
    """Outcome of a tracker, of the region algorithm, of an entry candidate or of the optimum."""

    #: a closed loop was found (trackers, algorithm) or the optimum converged (``optimal_loop``)
    OK = "ok"
    #: Newton did not reach the tolerance at a sample within its iteration cap
    NO_CONVERGENCE = "no_convergence"
    #: the smallest singular value of J fell below the singularity threshold
    SINGULAR_JACOBIAN = "singular_jacobian"
    #: the augmented Jacobian [J; dk_add/dq] became singular (an algorithmic singularity)
    SINGULAR_AUGMENTED_JACOBIAN = "singular_augmented_jacobian"
    #: the configuration moved farther than the jump bound between two samples
    JOINT_JUMP = "joint_jump"
    #: an augmented loop came back on another branch of the augmented kinematics
    NOT_CLOSED = "not_closed"
    #: the optimum stopped at its iteration cap before the optimality tolerance
    MAX_ITERATIONS = "max_iterations"
    #: the optimum found no descent step before the optimality tolerance
    STALLED = "stalled"
    #: no closed loop could be built from a start of the optimum
    FAILED = "failed"
    #: the optimum had no start at all (no entry reaches x(0) within the joint limits)
    NO_START = "no_start"
    #: no time law was found for a closed loop (time parametrisation)
    TIMING_FAILED = "timing_failed"
    #: the loop leaves the joint limits (``reason``: the joint, the first s, by how much)
    JOINT_LIMIT = "joint_limit"
    #: two bodies of the robot touch along the loop (``reason``: the bodies and s)
    SELF_COLLISION = "self_collision"
    #: a body of the robot touches an obstacle along the loop (``reason``: the body, the obstacle and s)
    COLLISION = "collision"

    @property
    def ok(self) -> bool:
        return self is Status.OK


#: the statuses of the trackers in the order of their integer codes (shared with the compiled kernels)
TRACKER_CODES: tuple[Status, ...] = (
    Status.OK,
    Status.NO_CONVERGENCE,
    Status.SINGULAR_JACOBIAN,
    Status.SINGULAR_AUGMENTED_JACOBIAN,
    Status.JOINT_JUMP,
    Status.NOT_CLOSED,
)
