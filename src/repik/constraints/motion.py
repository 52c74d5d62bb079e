"""Collisions between samples: the motion from one configuration of a path to the next, not only the samples.

A path is a list of configurations; the robot moves between them along the straight joint segments (what a
controller interpolating the samples does). A collision check of the samples alone misses a thin obstacle that
a link sweeps over between two of them. Each collision constraint gives a bound on how far its pairs' distances
can change along a joint segment (:func:`repik.robots.sweep.reach_coefficients`: the sum over the joints of
``|dq_i|`` times how far the object's points can be from joint ``i``; it holds at every fraction of the way).
With the smallest distance ``c`` over the samples (beyond the clearance margin), a segment whose bound ``M``
has ``M / 2 < c`` is free all along: at a fraction ``t`` of the way every distance is at least ``c - min(t, 1 -
t) M``. The others are cut into pieces (each at most ``c`` long by the bound), the pieces of each segment
checked as one path of a batch by the same bounded check as the samples (so that each segment gets its own
smallest distance, the level for its pieces), and again until every piece is free or one of them touches
(then the status, with ``s`` between the two samples and a reason that says so).

A path whose samples already touch keeps that first contact, and the first piece found touching ends the
search (a contact between earlier samples is not searched for: the status is the same). A piece still not
decided after :data:`ROUNDS` rounds is reported as a contact that may happen there (the bound cannot rule it
out: the path grazes a body).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.constraints.base import Violation

__all__ = ["ROUNDS", "between_samples", "check_segment"]

FloatArray = NDArray[np.float64]

#: rounds of subdivision of a segment before a piece still undecided counts as a contact
ROUNDS = 12

#: at most this many pieces a segment is cut into in one round
MAX_PIECES = 16

#: at most this many configurations checked in one round (more: the pieces left count as a possible contact)
MAX_CONFIGURATIONS = 200_000


def check_segment(constraints: Any, q0: ArrayLike, q1: ArrayLike) -> Violation:
    """Every constraint along the straight joint motion from ``q0`` to ``q1`` (``(..., n)`` each, broadcast
    together): the collisions all along it (:func:`between_samples`), the joint limits at its two ends (a
    straight segment between two configurations inside a box of limits stays inside). For moves that are not
    loops (an approach from a home configuration to a loop's entry): a path ``(..., S, n)`` of several segments
    goes to :func:`repik.constraints.check_all` as it is.

    Parameters
    ----------
    constraints : Constraint or iterable of Constraint, optional
        What to check, as for :func:`~repik.constraints.check_all`; ``None`` or empty: every segment is ok.
    q0, q1 : array_like
        The two ends of each segment, ``(..., n)`` radians (metres for a prismatic joint), broadcast together.

    Returns
    -------
    Violation
        The first violation along each segment, with the broadcast batch shape of ``q0`` and ``q1``: ``s`` is
        the fraction of the way from ``q0`` where it happens (0 and 1: at an end) and ``sample`` the end before
        it (0, or 1 at ``q1`` itself); the clearances are the smallest distances all along the segment, metres.

    Raises
    ------
    InvalidArgumentError
        Naming ``constraints`` for something that is not a constraint.
    """
    from repik.constraints.base import check_all

    a, b = np.broadcast_arrays(np.asarray(q0, dtype=np.float64), np.asarray(q1, dtype=np.float64))
    return check_all(constraints, np.stack([a, b], axis=-2))


def between_samples(
    sample_parts: Callable[[FloatArray], tuple[NDArray[Any], ...]],
    step_bound: Callable[[FloatArray, FloatArray], FloatArray],
    p: FloatArray,
    parts: tuple[NDArray[Any], ...],
    margin: float,
    status: str,
    what: str,
) -> tuple[NDArray[Any], ...]:
    """``parts`` (the columns of :func:`repik.constraints.bounded.first_contact` for the paths ``p`` ``(B, S,
    n)``, from ``sample_parts`` of the samples) with the motion between the samples checked (module docstring).
    ``sample_parts(paths (B', S', n))`` checks configurations; ``step_bound(q0, q1)`` ``(K, n)`` bounds how far
    any distance the constraint watches can change along each segment ``q0 -> q1`` ``(K,)``. ``margin``: the
    clearance margin (the parts' clearances are distances; closer than ``margin`` counts as a contact)."""
    st, reason, sample, s, bodies, amount, clearance, closest = (np.array(c, copy=True) for c in parts)
    S = p.shape[1]
    for b in range(p.shape[0]):
        if st[b] != "ok" or not np.isfinite(clearance[b]):
            continue
        finite = np.all(np.isfinite(p[b]), axis=-1)
        steps = np.flatnonzero(finite[:-1] & finite[1:])
        if not steps.size:
            continue
        c = clearance[b] - margin
        open_ = step_bound(p[b, steps], p[b, steps + 1]) / 2.0 >= c  # the segments the samples cannot clear
        if not open_.any():
            continue
        out = _refine(sample_parts, step_bound, p[b], steps[open_].astype(np.float64), c, margin)
        if out is None:
            continue
        found, least, pair = out
        if least + margin < clearance[b]:
            clearance[b], closest[b] = least + margin, pair
        if found is not None:
            t, pair, depth, sure = found
            k = int(np.floor(t))
            st[b], sample[b], s[b], bodies[b], amount[b] = status, k, t / max(S - 1, 1), pair, max(depth, 0.0)
            reason[b] = _reason(what, pair, t, S, depth, margin, sure)
    return st, reason, sample, s, bodies, amount, clearance, closest


def _refine(
    sample_parts: Callable[[FloatArray], tuple[NDArray[Any], ...]],
    step_bound: Callable[[FloatArray, FloatArray], FloatArray],
    path: FloatArray,
    t0: FloatArray,
    c: float,
    margin: float,
) -> tuple[Any, float, Any] | None:
    """The segments of ``path`` from the (fractional) sample positions ``t0``, one sample long, ``c`` the
    smallest distance beyond the margin over the samples: ``(contact, least, pair)``, the first contact between
    samples ``(t, pair, depth into the margin, sure)`` or None, the smallest distance beyond the margin found
    and its pair; None when every segment is free at once.

    Each round checks the pieces of every open segment as one path of the batch, so that each segment gets its
    own smallest distance (the level its pieces' bounds must stay under), not the path's."""
    S = path.shape[0]

    def at(t: FloatArray) -> FloatArray:
        k = np.minimum(np.floor(t).astype(np.intp), S - 2)
        return path[k] + (t - k)[..., None] * (path[k + 1] - path[k])

    h = np.ones_like(t0)  # each segment's length in samples
    level = np.full(t0.shape, c)  # each segment's smallest distance beyond the margin at its ends, at least
    least, pair, refined = c, None, False
    for round_ in range(ROUNDS + 1):
        bound = step_bound(at(t0), at(t0 + h))
        live = bound / 2.0 >= level
        if not live.any():
            return (None, least, pair) if refined else None
        t0, h, bound, level = t0[live], h[live], bound[live], level[live]
        if round_ == ROUNDS or t0.size * MAX_PIECES > MAX_CONFIGURATIONS:  # not decided: it may touch there
            return (float(t0[0] + h[0] / 2), pair, 0.0, False), least, pair
        pieces = np.clip(np.ceil(bound / np.maximum(level, 1e-12)), 2, MAX_PIECES).astype(np.intp)
        frac = np.minimum(np.arange(pieces.max() + 1)[None, :] / pieces[:, None], 1.0)  # the last one repeated
        ts = t0[:, None] + h[:, None] * frac
        st, _, k, _, bodies, depth, clearance, closest = sample_parts(at(ts))
        refined = True
        beyond = np.asarray(clearance, dtype=np.float64) - margin
        if np.nanmin(beyond) < least:
            i = int(np.nanargmin(beyond))
            least, pair = float(beyond[i]), closest[i]
        hit = np.flatnonzero(st != "ok")
        if hit.size:  # the first contact of the pieces, in the order of the path
            i = int(hit[0])
            return (float(ts[i, k[i]]), bodies[i], float(depth[i]), True), least, pair
        keep = frac[:, :-1] < 1.0  # the pieces (not the repeats of the end)
        t0 = ts[:, :-1][keep]
        h = np.repeat(h / pieces, pieces)
        level = np.repeat(beyond, pieces)
    raise AssertionError("unreachable")  # pragma: no cover


def _reason(what: str, pair: Any, t: float, S: int, depth: float, margin: float, sure: bool) -> str:
    k = int(np.floor(t))
    s = t / max(S - 1, 1)
    where = f"at s = {s:.4f}, between samples {k} and {k + 1}"
    names = f"{pair[0]} and {pair[1]}" if pair is not None else "two bodies"
    if not sure:
        return f"{what} between {names} {where}: cannot be ruled out (the motion grazes them)"
    if margin > 0 and depth < margin:
        return f"{what} between {names} {where}: {1000 * (margin - depth):.1f} mm apart, inside the margin"
    if depth <= 0.0:  # no depth measured (segments without thickness crossing): they touch
        return f"{what} between {names} {where}: they touch"
    return f"{what} between {names} {where}, {1000 * max(depth - margin, 0.0):.1f} mm deep at most"
