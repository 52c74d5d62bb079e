"""The exact collision check of a URDF arm along one joint path, with as few exact distance queries as bounds allow.

Three kinds of bound spare the exact (coal, through Pinocchio) queries:

* **volume bounds** ``lb`` ``(S, P)`` (:class:`VolumeBounds`): from the bodies' bounding capsules
  (:mod:`repik.robots.sweep`), a lower bound on each pair's distance where the bodies are apart, not positive
  where they touch; computed for every pair on every :data:`COARSE`-th sample, between those derived from how
  far the bodies can move in the world, and computed for the cell itself only where that derived bound is below
  the level that matters or not positive;
* **motion bounds**: a signed distance between two rigid bodies changes by no more than one of them moves in the
  frame of the other (it is 1-Lipschitz in the Hausdorff distance), and between two samples no point of a body
  moves farther than its capsule's end points do plus its radius times the turn of its frame (``motion``
  ``(S - 1, P)``; against an obstacle, the body's motion in the world). So a distance, or a lower bound on it,
  at one sample bounds the pair's distance at the samples around it: ``d(k) >= d(k') - |travel(k) -
  travel(k')|``, ``travel`` the cumulative motion bound along the path;
* **separation bounds** (convex bodies: hulls and primitives): for two convex bodies and any unit direction
  ``n``, the gap between them along ``n`` (the least ``n . x`` over the second body less the largest over the
  first) is at most their signed distance, with equality for the best direction (a penetration's depth is the
  least overlap over all directions). Each exact query gives coal's direction for its pair; held fixed in the
  frame of one of the two bodies, it bounds the pair's distance at the other samples, losing only what the
  relative turn of the bodies costs: within a few millimetres along a whole loop where the motion bound loses
  centimetres. Evaluated from the bodies' support points (:func:`_separation`), the direction held in the
  frame of the body with more points, whose reach along it then stays the same.

The check answers three questions with a branch and bound over the ``(sample, pair)`` cells, each cell's bound the
largest of its volume bound, its separation bound and the motion bounds from the cells known so far:

1. the **minimum clearance**, the smallest distance over all cells: the pairs' cells of least volume bound first
   (on the coarse samples, in the order of those bounds, while one is below the smallest distance found), then,
   in rounds, a spread of the cells whose bound is below the smallest distance found so far (every
   :data:`STRIDES`-th sample), each one's separation bound tried before its exact query, until no cell's bound is
   below it;
2. when that minimum is not positive, the **first contact**: the samples in order, each one's cells whose bound is
   not positive computed, until one of them touches (an exact distance at one sample rules out the samples after
   it that it bounds above zero);
3. the **depth** of the pair touching there, its smallest distance along the path (the same search as 1, on its
   cells only).

The result equals an exhaustive check of every pair at every sample (the tests compare them); it typically
queries well under one cell in a hundred.
"""

from __future__ import annotations

import math
from functools import partial
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call
from repik.robots.sweep import lower_bounds

__all__ = ["ExactDistances", "VolumeBounds", "bounded_contact", "first_contact"]

FloatArray = NDArray[np.float64]

#: every how many samples a check's volume bounds are computed for every pair (:class:`VolumeBounds`)
COARSE = 8

#: subtracted from every separation bound, for rounding (metres)
SEPARATION_ROUNDING = 1e-7

#: sample strides of the clearance search's rounds (the last one queries every remaining candidate)
STRIDES = (16, 4, 1)


def first_contact(
    dist: FloatArray, names: list[tuple[str, str]], status: str, what: str, margin: float = 0.0
) -> tuple[NDArray[Any], ...]:
    """From distances ``(B, S, P)`` (NaN cells skipped) less the clearance ``margin``: the first sample where a
    pair touches (``<= 0``: closer than the margin); status, reason, sample, s, bodies, depth (into the margin),
    the smallest distance (the margin added back) and the pair that has it (``None``: none)."""
    B, S, P = dist.shape
    st = np.full(B, "ok", dtype=object)
    reason = np.full(B, "", dtype=object)
    sample = np.full(B, -1, dtype=np.int64)
    s = np.full(B, np.nan)
    bodies = np.full(B, None, dtype=object)
    amount = np.full(B, np.nan)
    with np.errstate(invalid="ignore"):
        clearance = np.min(np.where(np.isnan(dist), np.inf, dist), axis=(1, 2)) if P else np.full(B, np.inf)
    clearance = np.where(np.isinf(clearance), np.nan, clearance)
    closest = np.full(B, None, dtype=object)
    if P:
        with np.errstate(invalid="ignore"):
            least = np.min(np.where(np.isnan(dist), np.inf, dist), axis=1).argmin(axis=1)  # each path's pair
        for b in np.flatnonzero(np.isfinite(clearance)):
            closest[b] = names[int(least[b])]
    hit = np.nan_to_num(dist, nan=1.0) <= 0.0
    for b in np.flatnonzero(hit.any(axis=(1, 2))):
        k = int(np.argmax(hit[b].any(axis=-1)))
        j = int(np.argmin(np.where(hit[b, k], dist[b, k], np.inf)))
        depth = float(-np.nanmin(dist[b, :, j]))
        st[b], reason[b], sample[b], s[b], bodies[b], amount[b] = _contact(k, S, names[j], depth, status, what, margin)
    return st, reason, sample, s, bodies, amount, clearance + margin, closest


def _contact(
    k: int, S: int, pair: tuple[str, str], depth: float, status: str, what: str, margin: float = 0.0
) -> tuple[Any, ...]:
    """Status, reason, sample, s, bodies and depth (into the clearance ``margin``) of a contact of ``pair`` first
    at sample ``k`` of ``S``."""
    from repik.constraints.base import s_of

    s = s_of(k, S)
    depth = max(depth, 0.0)
    where = f"{what} between {pair[0]} and {pair[1]} at s = {s:.4f} (sample {k})"
    if depth < margin:
        reason = f"{where}, {1000 * (margin - depth):.1f} mm apart, inside the {1000 * margin:g} mm margin"
    else:
        reason = f"{where}, {1000 * (depth - margin):.1f} mm deep at most"
    return status, reason, k, s, pair, depth


@nb.njit(cache=True)
def _derive(lb, travel, ia, ib, exists, level):  # pragma: no cover - compiled
    """Between the coarse samples of ``lb`` ``(S, P)``: the larger of the bounds of the two coarse samples
    around, less how far the pair's objects (``ia``, ``ib``: :mod:`repik.robots.sweep`; obstacles do not move)
    can have moved since (or until) then in the world (cumulative ``travel`` ``(S, G)``); ``inf`` on the samples
    that do not exist (``exists``). Returns the cells ``(S, P)`` where that is below ``level`` or not positive
    (they need their own volume bound, which can only be larger), and the pairs with a cell below ``level``
    (``closer``), not positive (``touching``), both: every pair that may hold a cell closer than ``level``, or a
    contact, is among them (a known distance is never below its cell's bound). Only those pairs' cells are
    written: between two coarse samples no derived bound is below the mean of the two bounds carried to the
    same time, which decides the other pairs at once."""
    S, P = lb.shape
    need = np.zeros((S, P), dtype=np.bool_)
    closer = np.zeros(P, dtype=np.bool_)
    touching = np.zeros(P, dtype=np.bool_)
    for k in range(P):
        g, o = ia[k], ib[k]
        low = np.inf  # the least bound any cell of the pair can get
        for k0 in range(0, S - 1, COARSE):
            k1 = min(k0 + COARSE, S - 1)
            t0, t1 = travel[k0, g], travel[k1, g]
            if o >= 0:
                t0, t1 = t0 + travel[k0, o], t1 + travel[k1, o]
            a, b = lb[k0, k] + t0, lb[k1, k] - t1  # a cell at travel t gets max(a - t, b + t)
            low = min(low, lb[k0, k], lb[k1, k], max(0.5 * (a + b), a - t1, b + t0))
        if S == 1:
            low = lb[0, k]
        if not (low < level or low <= 0.0):
            continue
        for s in range(S):
            k0 = (s // COARSE) * COARSE
            k1 = min(k0 + COARSE, S - 1)
            d = lb[s, k]
            if s != k0 and s != S - 1:
                t, t0, t1 = travel[s, g], travel[k0, g], travel[k1, g]
                if o >= 0:
                    t, t0, t1 = t + travel[s, o], t0 + travel[k0, o], t1 + travel[k1, o]
                d = max(lb[k0, k] - (t - t0), lb[k1, k] - (t1 - t))
                lb[s, k] = d
                need[s, k] = exists[s] and (d < level or d <= 0.0)
            if exists[s]:
                closer[k] |= d < level
                touching[k] |= d <= 0.0
    for s in range(S):
        if not exists[s]:
            lb[s, :] = np.inf
    return need, np.flatnonzero(closer), np.flatnonzero(touching), np.flatnonzero(closer | touching)


class VolumeBounds:
    """Lower bounds :attr:`lb` ``(S, P)`` from the capsules (:mod:`repik.robots.sweep`) of a check's pairs
    ``(ia, ib)`` (``frames``: the obstacles') along ``sweep``, computed where they matter: on every
    :data:`COARSE`-th sample (and the last) for every pair; between those, once :meth:`settle` gives the level
    that matters, the bounds that follow from how far the objects can move in the world (a distance changes by
    no more than the two bodies move), and the capsule bound itself wherever that is not enough. ``exists``
    ``(S,)``: the samples of the path (the others get ``inf``: until :meth:`settle`, the coarse samples hold
    the bounds of the configurations put in their place). ``margin``: subtracted from every bound (the bounds are
    then of the distances beyond a clearance margin)."""

    def __init__(
        self, sweep: Any, ia: Any, ib: Any, frames: tuple[Any, ...], exists: NDArray[np.bool_], margin: float = 0.0
    ) -> None:
        S = exists.shape[0]
        self._sweep, self._ia, self._ib, self.exists = sweep, ia, ib, exists
        self.lb = np.full((S, len(ia)), -np.inf)
        coarse = (np.arange(S) % COARSE == 0) | (np.arange(S) == S - 1)
        self._fill = partial(lower_bounds, sweep, ia, ib, frames, margin=margin)
        self._fill(np.broadcast_to(coarse[:, None], self.lb.shape), self.lb)
        #: the coarse samples that exist
        self.rows = np.flatnonzero(coarse & exists).astype(np.intp)

    def settle(self, level: float) -> tuple[NDArray[np.intp], ...]:
        """Every bound, the cells below ``level`` or not positive from their capsules; returns the pairs that
        may hold a cell closer than ``level``, those that may touch, both (:func:`_derive`)."""
        need, *pairs = compiled_call(_derive, self.lb, self._sweep.world_travel, self._ia, self._ib, self.exists, level)
        self._fill(need, self.lb)
        return tuple(pairs)


class ExactDistances:
    """Signed distances (metres, negative inside) of the pairs of a Pinocchio ``geometry_model`` at the
    configurations ``q`` ``(S, model.nq)`` of one path of the Pinocchio ``model``, computed on demand by coal
    and kept in :attr:`values` ``(S, P)`` (NaN: not computed). Pair ``j`` is ``geometry_model.collisionPairs[j]``.
    ``workspace``: the ``(data, geometry_data)`` of an earlier instance on the same models, reused. ``margin``:
    subtracted from every distance kept (the distances beyond a clearance margin)."""

    def __init__(
        self,
        model: Any,
        geometry_model: Any,
        q: FloatArray,
        workspace: tuple[Any, Any] | None = None,
        *,
        normals: bool = False,
        margin: float = 0.0,
    ) -> None:
        self.margin = float(margin)
        self.model = model
        self.geometry_model = geometry_model
        self.workspace = workspace or (model.createData(), geometry_model.createData())
        self.data, self.geometry_data = self.workspace
        self.q = q
        shape = (q.shape[0], len(geometry_model.collisionPairs))
        self.values = np.full(shape, np.nan)
        #: with ``normals``: the direction ``(S, P, 3)`` (world) coal found from each pair's first body to its
        #: second, where a distance was computed (where :attr:`values` is not NaN; undefined elsewhere)
        self.normals = np.empty((*shape, 3)) if normals else None
        self.queries = 0

    def query(self, ks: NDArray[np.intp], js: NDArray[np.intp]) -> float:
        """Compute the distances of the cells ``(ks[i], js[i])`` (sorted by sample; cells already known are
        computed again), the placements once a sample; returns the smallest of them (``inf`` for none)."""
        import pinocchio as pin

        if not len(ks):
            return np.inf
        update, distance = pin.updateGeometryPlacements, pin.computeDistance
        model, data, gm, gd, q = self.model, self.data, self.geometry_model, self.geometry_data, self.q
        values, normals, margin = self.values, self.normals, self.margin
        current = -1
        least = np.inf
        for k, j in zip(ks.tolist(), js.tolist(), strict=True):
            if k != current:
                update(model, data, gm, gd, q[k])
                current = k
            # (the result is Pinocchio's, overwritten by the next query of the same pair: read it now)
            result = distance(gm, gd, j)
            d = values[k, j] = result.min_distance - margin
            if normals is not None:
                normals[k, j] = result.normal
            least = min(least, d)
        self.queries += len(ks)
        return least


@nb.njit(cache=True)
def _bounds(lb, values, floor, travel, at, cols):  # pragma: no cover - compiled
    """The bounds ``(S, len(cols))`` of the cells of the pairs ``cols``: the largest of the volume bound ``lb``,
    the separation bound ``floor`` (NaN: none) and the motion bounds from the known ``values`` (NaN: unknown)
    or, where none is known, the separation bounds, with the cumulative motion ``travel`` (``floor`` and
    ``travel`` hold pair ``j`` in column ``at[j]``); and for each cell the
    nearest sample before it (``prev``) and after it (``after``) whose distance, and with it a direction, is
    known (``-1``: none)."""
    S, C = lb.shape[0], cols.shape[0]
    out = np.empty((S, C))
    prev = np.empty((S, C), dtype=np.intp)
    after = np.empty((S, C), dtype=np.intp)
    for i in range(C):
        c = cols[i]
        for way in (1.0, -1.0):  # forward: the bounds from the samples before; backward: from those after
            run = -np.inf
            last = -1
            for step in range(S):
                k = step if way > 0 else S - 1 - step
                v = values[k, c]
                if v == v:
                    last = k
                else:
                    v = floor[k, at[c]]
                if v == v:
                    run = max(run, v + way * travel[k, at[c]])
                if way > 0:
                    out[k, i] = max(lb[k, c], run - travel[k, at[c]])
                    prev[k, i] = last
                else:
                    out[k, i] = max(out[k, i], run + travel[k, at[c]])
                    after[k, i] = last
    return out, prev, after


@nb.njit(cache=True, inline="always")
def _turn(R, k, j, x0, x1, x2, inverse):  # pragma: no cover - compiled
    """``R[k, j] x`` (``R[k, j]^T x`` with ``inverse``); ``x`` itself for ``j < 0`` (the world)."""
    if j < 0:
        return x0, x1, x2
    if inverse:
        return (
            R[k, j, 0, 0] * x0 + R[k, j, 1, 0] * x1 + R[k, j, 2, 0] * x2,
            R[k, j, 0, 1] * x0 + R[k, j, 1, 1] * x1 + R[k, j, 2, 1] * x2,
            R[k, j, 0, 2] * x0 + R[k, j, 1, 2] * x1 + R[k, j, 2, 2] * x2,
        )
    return (
        R[k, j, 0, 0] * x0 + R[k, j, 0, 1] * x1 + R[k, j, 0, 2] * x2,
        R[k, j, 1, 0] * x0 + R[k, j, 1, 1] * x1 + R[k, j, 1, 2] * x2,
        R[k, j, 2, 0] * x0 + R[k, j, 2, 1] * x1 + R[k, j, 2, 2] * x2,
    )


@nb.njit(cache=True, inline="always")
def _reach(pts, lo, hi, d0, d1, d2):  # pragma: no cover - compiled
    """The largest ``d . x`` over the points ``pts[lo:hi]``."""
    out = -np.inf
    for v in range(lo, hi):
        out = max(out, d0 * pts[v, 0] + d1 * pts[v, 1] + d2 * pts[v, 2])
    return out


@nb.njit(cache=True)
def _separation(k, j, kn, normals, fixed, at, R, p, bj, pts, off, rad, pb):  # pragma: no cover
    """A lower bound on the signed distance of pair ``j`` at sample ``k``: how far apart its two bodies are along
    the direction ``normals[kn, j]`` (world, from the first body to the second) found at sample ``kn``, held
    fixed in the frame of the body with more support points, whose reach along it is then the same at every
    sample (kept in ``fixed[kn, at[j]]``); ``-inf`` for no direction. Body ``b`` is the support set
    ``pts[off[b]:off[b + 1]]`` swept by a ball of ``rad[b]``, in the frame of joint ``bj[b]`` (``-1``: the world)
    placed at ``R``, ``p``; ``pb[j]``: the pair's bodies."""
    m0, m1, m2 = normals[kn, j, 0], normals[kn, j, 1], normals[kn, j, 2]
    norm = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    if not norm > 0.5:  # no direction (NaN), or none coal could give (bodies touching at a point)
        return -np.inf
    b1, b2 = pb[j, 0], pb[j, 1]
    if off[b1 + 1] == off[b1] or off[b2 + 1] == off[b2]:  # an unbounded body (a half-space): no support set
        return -np.inf
    # the fixed body F and the other one O, the direction pointing away from F (sep = O's low - F's high)
    sign = 1.0 / norm
    F, O = b1, b2
    if off[b2 + 1] - off[b2] > off[b1 + 1] - off[b1]:
        F, O, sign = b2, b1, -sign
    m0, m1, m2 = sign * m0, sign * m1, sign * m2
    jf, jo = bj[F], bj[O]
    f0, f1, f2 = _turn(R, kn, jf, m0, m1, m2, True)  # in F's frame
    if not fixed[kn, at[j]] == fixed[kn, at[j]]:  # (NaN: not yet)
        fixed[kn, at[j]] = _reach(pts, off[F], off[F + 1], f0, f1, f2) + rad[F]
    n0, n1, n2 = _turn(R, k, jf, f0, f1, f2, False)  # in the world at k
    high = fixed[kn, at[j]]
    if jf >= 0:
        high += n0 * p[k, jf, 0] + n1 * p[k, jf, 1] + n2 * p[k, jf, 2]
    d0, d1, d2 = _turn(R, k, jo, n0, n1, n2, True)  # in O's frame at k
    low = -_reach(pts, off[O], off[O + 1], -d0, -d1, -d2) - rad[O]
    if jo >= 0:
        low += n0 * p[k, jo, 0] + n1 * p[k, jo, 1] + n2 * p[k, jo, 2]
    return low - high - SEPARATION_ROUNDING


@nb.njit(cache=True)
def _separated(k, i, j, level, floor, at, prev, after, normals, fixed, R, p, bj, pts, off, rad, pb):  # pragma: no cover
    """Whether the separation bound of cell ``(k, j)`` (from the nearest directions known before and after it;
    kept in ``floor``) reaches ``level`` (``i``: the column of ``j`` in ``prev``, ``after``)."""
    c = -np.inf
    for kn in (prev[k, i], after[k, i]):
        if kn >= 0:
            c = max(c, _separation(k, j, kn, normals, fixed, at, R, p, bj, pts, off, rad, pb))
    if c > -np.inf and not floor[k, at[j]] >= c:
        floor[k, at[j]] = c
    return c >= level


@nb.njit(cache=True)
def _below(  # pragma: no cover - compiled
    lb, values, floor, travel, at, cols, level, stride, normals, fixed, R, p, bj, pts, off, rad, pb
):
    """The unknown cells ``(ks, js)`` of the pairs ``cols`` whose bound is below ``level``, on the samples that are
    multiples of ``stride``, sorted by sample; with directions (``normals`` not empty), not those whose
    separation bound reaches it (each such bound also bounding the samples after it, by the motion)."""
    bound, prev, after = _bounds(lb, values, floor, travel, at, cols)
    S, C = bound.shape
    separating = normals.shape[0] == S
    ks = np.empty(S * C, dtype=np.intp)
    js = np.empty(S * C, dtype=np.intp)
    n = 0
    for i in range(C):
        j = cols[i]
        ahead = -np.inf  # the motion bound of the separation bounds found in this pass
        for k in range(0, S, stride):
            if not (max(bound[k, i], ahead - travel[k, at[j]]) < level and values[k, j] != values[k, j]):
                continue
            if separating:
                if _separated(k, i, j, level, floor, at, prev, after, normals, fixed, R, p, bj, pts, off, rad, pb):
                    ahead = max(ahead, floor[k, at[j]] + travel[k, at[j]])
                    continue
            ks[n], js[n] = k, j
            n += 1
    order = np.argsort(ks[:n], kind="mergesort")
    return ks[:n][order], js[:n][order]


@nb.njit(cache=True)
def _first_touch(lb, values, floor, travel, at, cols, normals, fixed, R, p, bj, pts, off, rad, pb):  # pragma: no cover
    """The first sample ``k`` where a pair of ``cols`` may touch: ``touch`` True when a known value there is not
    positive and no unknown cell there can be deeper; otherwise ``js``, the unknown cells whose bound is not
    positive (nor above the deepest known value there). ``k = -1``: no sample."""
    bound, prev, after = _bounds(lb, values, floor, travel, at, cols)
    S, C = bound.shape
    separating = normals.shape[0] == S
    js = np.empty(C, dtype=np.intp)
    for k in range(S):
        deepest = np.inf
        for i in range(C):
            v = values[k, cols[i]]
            if v == v and v <= 0.0:
                deepest = min(deepest, v)
        level = min(deepest, 0.0)
        n = 0
        for i in range(C):
            j = cols[i]
            if values[k, j] != values[k, j] and bound[k, i] <= level:
                if separating and _separated(
                    k, i, j, np.nextafter(level, np.inf), floor, at, prev, after, normals, fixed, R, p, bj, pts, off,
                    rad, pb,
                ):
                    continue
                js[n] = j
                n += 1
        if n or deepest <= 0.0:
            return k, n == 0, js[:n]
    return -1, False, js[:0]


#: the separation arguments of the kernels when no direction is kept (nothing to bound with)
_NO_SEPARATION = (
    np.empty((0, 0, 3)), np.empty((0, 0)), np.empty((0, 0, 3, 3)), np.empty((0, 0, 3)), np.empty(0, dtype=np.int64),
    np.empty((0, 3)), np.zeros(1, dtype=np.intp), np.empty(0), np.empty((0, 2), dtype=np.int64),
)  # fmt: skip


def _least(search: tuple[Any, ...], cols: NDArray[np.intp], best: float, exact: ExactDistances) -> float:
    """The smallest distance of the cells of the pairs ``cols`` (``best``: the smallest known so far): the
    rounds of the module docstring, until no unknown cell's bound is below it. ``search``: ``(lb, values,
    floor, travel, at, separation)`` (the separation bound and cumulative motion of pair ``j`` in column ``at[j]``
    of ``floor`` and ``travel``)."""
    lb, values, floor, travel, at, separation = search
    for stride in STRIDES:
        ks, js = compiled_call(_below, lb, values, floor, travel, at, cols, best, stride, *separation)
        if ks.size:
            best = min(best, exact.query(ks, js))
    return best


@nb.njit(cache=True)
def _seeds(lb, rows):  # pragma: no cover - compiled
    """Each pair's cell of least bound among the samples ``rows``: its sample, in the order of those bounds
    (samples, pairs, bounds)."""
    P = lb.shape[1]
    best = np.empty(P, dtype=np.intp)
    least = np.empty(P)
    for j in range(P):
        k = rows[0]
        for k2 in rows[1:]:
            if lb[k2, j] < lb[k, j]:
                k = k2
        best[j], least[j] = k, lb[k, j]
    order = np.argsort(least, kind="mergesort")
    return best[order], order, least[order]


#: seeds queried together (one placement update and one Python round trip for several)
SEED_BATCH = 4


def bounded_contact(
    volume: Any,
    motion: Any,
    exact: ExactDistances,
    names: list[tuple[str, str]],
    status: str,
    what: str,
    separation: tuple[Any, ...] | None = None,
    *,
    clearance: bool = True,
) -> tuple[Any, ...]:
    """The result of :func:`first_contact` for one path (status, reason, sample, s, bodies, depth, clearance, the
    pair of the clearance)
    from the volume bounds ``volume`` (a :class:`VolumeBounds`, ``inf`` for samples that do
    not exist, at least one sample that does), the motion bounds ``motion(pairs)`` ``(S - 1, len(pairs))`` of
    the pairs asked for and the exact distances on demand (module docstring). ``separation``: the bodies as
    support sets, for the separation bounds (``exact`` keeps its normals), ``(R, p, joint, points, offsets,
    radii, pair_bodies)`` as :func:`_separation` takes them; ``None``: no separation bounds. ``clearance=False``:
    the first contact only (questions 2 and 3 of the module docstring, no minimum clearance searched for; the
    clearance and its pair are NaN and ``None``), a fraction of the queries where nothing touches."""
    lb = volume.lb
    S, P = lb.shape
    ok = ("ok", "", -1, float("nan"), None, float("nan"), float("nan"), None)
    if P == 0:
        return ok
    values = exact.values
    # the pairs' most likely closest cells first (among the samples where every volume bound is known), in the
    # order of their bounds, while a bound is below the smallest distance found: they set the bar the other
    # cells' bounds must reach; then the volume bounds of the cells below that bar, or touching
    best, i = (np.inf if clearance else 0.0), P
    rows = order = np.zeros(0, dtype=np.intp)
    least = np.zeros(0)
    if clearance and volume.rows.size:  # (none when no coarse sample exists: no seed)
        rows, order, least = compiled_call(_seeds, lb, volume.rows)
        i = 0
    while i < P and least[i] < best:
        take = np.flatnonzero(least[i : i + SEED_BATCH] < best) + i
        sort = np.argsort(rows[take], kind="stable")
        best = min(best, exact.query(rows[take][sort], order[take][sort]))
        i += SEED_BATCH
    # every volume bound; the pairs that may hold a closer cell (their rounds), or a contact: their motion bounds
    closer, touching, cols = volume.settle(best)
    # the motion, separation and known reach of the live pairs only: pair cols[i] in column i
    at = np.full(P, -1, dtype=np.intp)
    at[cols] = np.arange(cols.size)
    travel = np.zeros((S, cols.size))
    if cols.size:
        np.cumsum(motion(cols), axis=0, out=travel[1:])
    if separation is None or exact.normals is None:
        sep = _NO_SEPARATION
    else:
        sep = (exact.normals, np.full((S, cols.size), np.nan), *separation)
    search = (lb, values, np.full((S, cols.size), np.nan), travel, at, sep)
    if clearance and closer.size:
        best = _least(search, closer, best, exact)
    margin = exact.margin
    if best > 0.0:
        return (*ok[:6], best + margin, _closest(values, names))
    while True:  # the first contact: the samples in order, each one's cells that may touch computed
        k, touch, js = compiled_call(_first_touch, *search[:5], touching, *sep)
        if touch:
            break
        if k < 0 and not clearance:  # no cell may touch: no contact
            return (*ok[:6], float("nan"), None)
        if k < 0:  # cannot happen: the cell of the smallest distance, not positive, is known
            raise RuntimeError("bounded_contact: a contact was found but not its sample")
        exact.query(np.full(js.size, k), js)
    j = int(np.argmin(np.where(values[k] <= 0.0, values[k], np.inf)))
    depth = float(np.nanmin(values[:, j]))
    if depth > best or not clearance:  # this pair's smallest distance (another pair's was the minimum), searched for
        depth = _least(search, np.array([j]), depth, exact)
    if not clearance:
        return (*_contact(k, S, names[j], -depth, status, what, margin), float("nan"), None)
    return (*_contact(k, S, names[j], -depth, status, what, margin), best + margin, _closest(values, names))


def _closest(values: FloatArray, names: list[tuple[str, str]]) -> tuple[str, str]:
    """The pair of the smallest known distance (the check's clearance is always one it computed)."""
    return names[int(np.nanargmin(values) % values.shape[1])]
