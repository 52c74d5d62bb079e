"""The outcome of the entry search: loops, counts by reason, the sentence that sums them up."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.algorithm import BatchSolveResult, SolveResult

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SearchResult:
    """Outcome of :func:`search`.

    ``best``/``worst``: the acceptable closed loops (SolveResult) with the lowest and highest ``objective``
    among the evaluated entries (``best`` after refinement): the shortest and longest loops, or the fastest and
    slowest time-optimal cycles. Counts as in Table 3: ``generated`` candidates, ``accepted`` at the entry,
    ``passed`` (a closed loop that stays acceptable along the whole loop: at its samples for the collision
    constraints, whose check of the motion between samples is made on the loops returned, ``between_samples``).
    ``entries``/``lengths``/``values`` (the objective: lengths in radians or cycle times in seconds)/``status``/
    ``reason`` describe every accepted
    entry of the first evaluation. ``shortest``: the best loop of the length objective, refined the same way
    (``best`` itself for ``"length"``), to compare with the fastest cycle.
    ``rejected`` maps each reason a candidate was dropped for to its count (``unreachable_or_duplicate``: the
    draw did not reach ``x(0)`` or repeated another; ``outside_limits_at_entry``; then the status of its loop:
    ``joint_limit``, ``self_collision``, ``collision`` or a tracker failure such as ``no_convergence``); with
    ``passed`` they add up to ``generated``. ``most_often`` names, for the constraint reasons, the joint or the
    pair of bodies met most often; ``message`` sums it up in a sentence; ``unchecked`` says what a constraint
    could not check. ``polish``: with ``search(polish=True)``, what the polish of the best loop's coefficients
    gave (:func:`~repik.entry.polish.polish_coefficients`), else ``None``.

    Attributes
    ----------
    best : SolveResult or None
        The best acceptable closed loop (after refinement).
    worst : SolveResult or None
        The worst one.
    generated : int
        Candidates drawn.
    accepted : int
        Candidates acceptable at the entry.
    passed : int
        Closed loops acceptable along the whole loop (collisions: at the samples; ``between_samples``).
    entries : ndarray
        The accepted entries of the first evaluation ``(K, n)``.
    lengths : ndarray
        Their loop lengths ``(K,)`` radians.
    status : ndarray
        Their statuses.
    reason : ndarray
        Their reasons.
    refinement : list of dict
        The refinement's rounds.
    evaluations : int
        Runs of the algorithm in all.
    seconds : float
        Wall time.
    batch : BatchSolveResult or None
        The first evaluation's batch.
    objective : str
        ``"length"`` or ``"cycle-time"``.
    values : ndarray or None
        The objective per accepted entry.
    shortest : SolveResult or None
        The best loop of the length objective.
    rejected : dict
        Count per rejection reason.
    most_often : dict
        The joint or pair of bodies met most often, per constraint reason.
    unchecked : str
        What a constraint could not check.
    polish : dict or None
        What the polish gave.
    sampling : dict
        How the candidates were drawn: ``method`` (``"bounded projection"``, ``"continuation"``,
        ``"projection"``, ``"grid"`` or ``"given"``), ``draws``, and for a curve its ``branches`` and
        ``arc_length_deg``.
    between_samples : dict
        The motion between samples, checked on the loops returned (:mod:`repik.entry.verify`): ``deferred``
        (the candidates were ranked with their samples checked), ``checked`` (loops checked between samples),
        ``failed`` (of those, how many failed there and gave way to the next) and ``failed_status``.
    """

    best: SolveResult | None
    worst: SolveResult | None
    generated: int
    accepted: int
    passed: int
    entries: FloatArray
    lengths: FloatArray
    status: NDArray[Any]
    reason: NDArray[Any]
    refinement: list[dict[str, Any]] = field(default_factory=list)
    evaluations: int = 0
    seconds: float = 0.0
    batch: BatchSolveResult | None = None
    objective: str = "length"
    values: FloatArray | None = None
    shortest: SolveResult | None = None
    rejected: dict[str, int] = field(default_factory=dict)
    most_often: dict[str, str] = field(default_factory=dict)
    unchecked: str = ""
    polish: dict[str, Any] | None = None
    sampling: dict[str, Any] = field(default_factory=dict)
    between_samples: dict[str, Any] = field(default_factory=dict)

    @property
    def best_length_deg(self) -> float:
        return float("nan") if self.best is None else self.best.length_deg

    @property
    def message(self) -> str:
        """One sentence: how many passed, or which reason removed the candidates."""
        if self.passed:
            return f"{self.passed} of {self.generated} candidates passed"
        counts = sorted(((c, r) for r, c in self.rejected.items() if c), reverse=True)
        parts = []
        for count, why in counts:
            text = REASON_TEXT.get(why, f"failed with {why}")
            often = f" (most often {self.most_often[why]})" if why in self.most_often else ""
            parts.append(f"{count} {text}{often}")
        if len(counts) == 1 and counts[0][0] == self.generated:
            return f"all {self.generated} candidates " + parts[0].split(" ", 1)[1]
        return f"none of the {self.generated} candidates passed: " + ", ".join(parts)


REASON_TEXT = {
    "unreachable_or_duplicate": "did not reach x(0) or repeated another",
    "outside_limits_at_entry": "were outside the joint limits at the entry",
    "joint_limit": "left the joint limits",
    "self_collision": "self-collided",
    "collision": "hit an obstacle",
}
