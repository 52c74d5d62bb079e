"""The status of a run: one string enum for every result of repik.

A numerical or physical failure is a status on the result, with ``reason`` saying where and why; only bad
arguments raise. The values are plain strings (``Status.OK == "ok"``), so they compare with and serialise as
strings in JSON, CSV and SQLite.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["TRACKER_CODES", "Status"]


class Status(StrEnum):
    """Outcome of a tracker, of the region algorithm, of an entry candidate or of the optimum.

    Attributes
    ----------
    OK : str
        ``"ok"``: a closed loop was found (trackers, algorithm) or the optimum converged (``optimal_loop``).
    NO_CONVERGENCE : str
        ``"no_convergence"``: Newton did not reach the tolerance at a sample within its iteration cap.
    SINGULAR_JACOBIAN : str
        ``"singular_jacobian"``: the smallest singular value of J fell below the singularity threshold.
    SINGULAR_AUGMENTED_JACOBIAN : str
        ``"singular_augmented_jacobian"``: the augmented Jacobian [J; dk_add/dq] became singular (an algorithmic
        singularity).
    JOINT_JUMP : str
        ``"joint_jump"``: the configuration moved farther than the jump bound between two samples.
    NOT_CLOSED : str
        ``"not_closed"``: an augmented loop came back on another branch of the augmented kinematics.
    MAX_ITERATIONS : str
        ``"max_iterations"``: the optimum stopped at its iteration cap before the optimality tolerance.
    STALLED : str
        ``"stalled"``: the optimum found no descent step before the optimality tolerance.
    FAILED : str
        ``"failed"``: no closed loop could be built from a start of the optimum.
    NO_START : str
        ``"no_start"``: the optimum had no start at all (no entry reaches x(0) within the joint limits).
    TIMING_FAILED : str
        ``"timing_failed"``: no time law was found for a closed loop (time parametrisation).
    JOINT_LIMIT : str
        ``"joint_limit"``: the loop leaves the joint limits (``reason``: the joint, the first s, by how much).
    SELF_COLLISION : str
        ``"self_collision"``: two bodies of the robot touch along the loop (``reason``: the bodies and s).
    COLLISION : str
        ``"collision"``: a body of the robot touches an obstacle along the loop (``reason``: the body, the
        obstacle and s).
    """

    OK = "ok"
    NO_CONVERGENCE = "no_convergence"
    SINGULAR_JACOBIAN = "singular_jacobian"
    SINGULAR_AUGMENTED_JACOBIAN = "singular_augmented_jacobian"
    JOINT_JUMP = "joint_jump"
    NOT_CLOSED = "not_closed"
    MAX_ITERATIONS = "max_iterations"
    STALLED = "stalled"
    FAILED = "failed"
    NO_START = "no_start"
    TIMING_FAILED = "timing_failed"
    JOINT_LIMIT = "joint_limit"
    SELF_COLLISION = "self_collision"
    COLLISION = "collision"

    @property
    def ok(self) -> bool:
        """Whether this is :attr:`Status.OK`."""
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
