"""The motion between samples checked lazily in a search: on the loops it returns, not on every candidate.

A collision constraint checks the samples of a loop and the joint segments between them
(:mod:`repik.constraints.motion`). The second part costs far more than the first when a loop comes close to a
body somewhere (its segments are subdivided), and a search evaluates hundreds of candidate loops of which it
returns one or two. So the search evaluates and ranks its candidates with the samples checked
(:func:`samples_only`; the clearance, the smallest distance along a loop, is not measured on them either: a
check that only asks whether bodies touch needs a fraction of the exact distance queries), and a
:class:`Verifier` checks the motion between the samples of each loop it is about
to return, best first: a loop that fails there is dropped with its status and reason, and the next one in the
ranking is checked instead. The loops returned are checked exactly as with the full constraints (their
clearances measured); the counts of the other candidates say "acceptable at their samples", and the search says
how many loops it checked between samples and how many of them failed
(:attr:`repik.entry.SearchResult.between_samples`).
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.algorithm import SolveResult
from repik.constraints.apply import apply_constraints

__all__ = ["Verifier", "samples_only"]

FloatArray = NDArray[np.float64]


def samples_only(constraints: tuple[Any, ...]) -> tuple[tuple[Any, ...], bool]:
    """``constraints`` with the checks of the motion between samples and the measure of the clearance turned off
    (copies of the constraints that have them; the others as they are), and whether any was turned off: the
    candidates need to know whether they touch, not how far apart they stay, and the loops returned are checked
    again in full."""
    out, deferred = [], False
    for c in constraints:
        if getattr(c, "between", False) or getattr(c, "measure_clearance", False):
            c = copy.copy(c)
            c.between = False
            c.measure_clearance = False
            deferred = True
        out.append(c)
    return tuple(out), deferred


@dataclass
class Verifier:
    """Checks the loops a search returns against the full ``constraints`` (``deferred``: the candidates were
    evaluated with the samples only). ``values`` (the objective and the lengths, one array when the objective is
    the length), ``status`` and ``reason`` are the search's arrays of its accepted candidates, updated where a
    candidate fails; ``pick(i)`` gives candidate ``i``'s result."""

    constraints: tuple[Any, ...]
    deferred: bool
    values: tuple[FloatArray, ...]
    status: NDArray[Any]
    reason: NDArray[Any]
    pick: Any
    checked: int = 0
    failed: list[str] = field(default_factory=list)

    def loop(self, result: SolveResult | None) -> SolveResult | None:
        """``result`` checked between its samples (its clearances from that check), or ``None`` when it fails
        there (counted)."""
        return self._check(result)[0]

    def _check(self, result: SolveResult | None) -> tuple[SolveResult | None, Any]:
        """``(result checked, None)``, or ``(None, the failing track)`` when it fails between its samples."""
        if result is None or not self.deferred or not result.ok:
            return result, None
        self.checked += 1
        track = apply_constraints(result.track, self.constraints)
        if str(track.status) != "ok":
            self.failed.append(str(track.status))
            return None, track
        return dataclasses.replace(result, track=track), None

    def ranked(self, values: FloatArray, *, largest: bool = False) -> SolveResult | None:
        """The candidate of lowest (``largest``: highest) value among ``values`` that passes the check; each
        one that fails gets its status and reason in the search's arrays and a NaN value in both."""
        finite = np.flatnonzero(np.isfinite(values))
        order = finite[np.argsort(values[finite], kind="stable")]
        for i in order[::-1] if largest else order:
            found, failed = self._check(self.pick(int(i)))
            if failed is None:
                return found
            for a in self.values:
                a[i] = np.nan
            self.status[i] = str(failed.status)
            self.reason[i] = str(failed.reason)
        return None

    def summary(self) -> dict[str, Any]:
        """What the search reports: whether the check was deferred, how many loops it checked between samples
        and the statuses of those that failed there."""
        return {"deferred": self.deferred, "checked": self.checked, "failed": len(self.failed),
                "failed_status": sorted(set(self.failed))}  # fmt: skip
