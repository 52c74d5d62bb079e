"""The exact collision check of a URDF arm along one joint path, with as few exact distance queries as bounds allow.

Two kinds of bound spare the exact (coal, through Pinocchio) queries:

* **volume bounds** ``lb`` ``(S, P)``: for every sample and pair, from bounding spheres and capsules
  (:mod:`repik.robots.sweep`), a lower bound on the pair's distance where the bodies are apart, not positive where
  they touch;
* **motion bounds**: a signed distance between two rigid bodies changes by no more than one of them moves in the
  frame of the other (it is 1-Lipschitz in the Hausdorff distance), and between two samples no point of a body
  moves farther than its capsule's end points do plus its radius times the turn of its frame (``motion``
  ``(S - 1, P)``; against an obstacle, the body's motion in the world). So an exact distance at one sample bounds
  the pair's distance at the samples around it: ``d(k) >= d(k') - |travel(k) - travel(k')|``, ``travel`` the
  cumulative motion bound along the path.

The check answers three questions with a branch and bound over the ``(sample, pair)`` cells, each cell's bound the
larger of its volume bound and the motion bounds from the cells computed so far:

1. the **minimum clearance**, the smallest distance over all cells: the pairs' cells of least volume bound first
   (in the order of those bounds, while one is below the smallest distance found), then, in rounds, a spread of
   the cells whose bound is below the smallest distance found so far (every 64th sample, then every 16th, 4th,
   2nd, every one), until no cell's bound is below it;
2. when that minimum is not positive, the **first contact**: the samples in order, each one's cells whose bound is
   not positive computed, until one of them touches (an exact distance at one sample rules out the samples after
   it that it bounds above zero);
3. the **depth** of the pair touching there, its smallest distance along the path (the same search as 1, on its
   cells only).

The result equals an exhaustive check of every pair at every sample (the tests compare them); it typically
queries a small fraction of the cells.
"""

from __future__ import annotations

from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call

__all__ = ["ExactDistances", "bounded_contact", "first_contact"]

FloatArray = NDArray[np.float64]

#: sample strides of the clearance search's rounds (the last one queries every remaining candidate)
STRIDES = (32, 8, 2, 1)


def first_contact(dist: FloatArray, names: list[tuple[str, str]], status: str, what: str) -> tuple[NDArray[Any], ...]:
    """From distances ``(B, S, P)`` (NaN cells skipped): the first sample where a pair touches (``<= 0``)."""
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
    hit = np.nan_to_num(dist, nan=1.0) <= 0.0
    for b in np.flatnonzero(hit.any(axis=(1, 2))):
        k = int(np.argmax(hit[b].any(axis=-1)))
        j = int(np.argmin(np.where(hit[b, k], dist[b, k], np.inf)))
        depth = float(-np.nanmin(dist[b, :, j]))
        st[b], reason[b], sample[b], s[b], bodies[b], amount[b] = _contact(k, S, names[j], depth, status, what)
    return st, reason, sample, s, bodies, amount, clearance


def _contact(k: int, S: int, pair: tuple[str, str], depth: float, status: str, what: str) -> tuple[Any, ...]:
    """Status, reason, sample, s, bodies and depth of a contact of ``pair`` first at sample ``k`` of ``S``."""
    from repik.constraints.base import s_of

    s = s_of(k, S)
    depth = max(depth, 0.0)
    reason = f"{what} between {pair[0]} and {pair[1]} at s = {s:.4f} (sample {k}), {1000 * depth:.1f} mm deep at most"
    return status, reason, k, s, pair, depth


class ExactDistances:
    """Signed distances (metres, negative inside) of the pairs of a Pinocchio ``geometry_model`` at the
    configurations ``q`` ``(S, model.nq)`` of one path of the Pinocchio ``model``, computed on demand by coal
    and kept in :attr:`values` ``(S, P)`` (NaN: not computed). Pair ``j`` is ``geometry_model.collisionPairs[j]``.
    ``workspace``: the ``(data, geometry_data)`` of an earlier instance on the same models, reused."""

    def __init__(
        self, model: Any, geometry_model: Any, q: FloatArray, workspace: tuple[Any, Any] | None = None
    ) -> None:
        self.model = model
        self.geometry_model = geometry_model
        self.workspace = workspace or (model.createData(), geometry_model.createData())
        self.data, self.geometry_data = self.workspace
        self.q = q
        self.values = np.full((q.shape[0], len(geometry_model.collisionPairs)), np.nan)
        self.queries = 0

    def query(self, ks: NDArray[np.intp], js: NDArray[np.intp]) -> float:
        """Compute the distances of the cells ``(ks[i], js[i])`` (sorted by sample; cells already known are
        computed again), the placements once a sample; returns the smallest of them (``inf`` for none)."""
        import pinocchio as pin

        current = -1
        gm, gd, values = self.geometry_model, self.geometry_data, self.values
        least = np.inf
        for k, j in zip(ks.tolist(), js.tolist(), strict=True):
            if k != current:
                pin.updateGeometryPlacements(self.model, self.data, gm, gd, self.q[k])
                current = k
            d = pin.computeDistance(gm, gd, j).min_distance
            values[k, j] = d
            least = min(least, d)
        self.queries += len(ks)
        return least


@nb.njit(cache=True)
def _bounds(lb, values, travel, cols):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The bounds ``(S, len(cols))`` of the cells of the pairs ``cols``: the larger of the volume bound ``lb`` and
    the motion bounds from the known ``values`` (NaN: unknown) and the cumulative motion ``travel``."""
    S = lb.shape[0]
    out = np.empty((S, cols.shape[0]))
    for i in range(cols.shape[0]):
        c = cols[i]
        run = -np.inf
        for k in range(S):
            v = values[k, c]
            if v == v:
                run = max(run, v + travel[k, c])
            out[k, i] = max(lb[k, c], run - travel[k, c])
        run = -np.inf
        for k in range(S - 1, -1, -1):
            v = values[k, c]
            if v == v:
                run = max(run, v - travel[k, c])
            out[k, i] = max(out[k, i], run + travel[k, c])
    return out


@nb.njit(cache=True)
def _below(lb, values, travel, cols, level, stride):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The unknown cells ``(ks, js)`` of the pairs ``cols`` whose bound is below ``level``, on the samples that are
    multiples of ``stride``, sorted by sample."""
    bound = _bounds(lb, values, travel, cols)
    S, C = bound.shape
    ks = np.empty(S * C, dtype=np.intp)
    js = np.empty(S * C, dtype=np.intp)
    n = 0
    for k in range(0, S, stride):
        for i in range(C):
            if bound[k, i] < level and values[k, cols[i]] != values[k, cols[i]]:
                ks[n], js[n] = k, cols[i]
                n += 1
    return ks[:n], js[:n]


@nb.njit(cache=True)
def _first_touch(lb, values, travel, cols):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The first sample ``k`` where a pair of ``cols`` may touch: ``touch`` True when a known value there is not
    positive and no unknown cell there can be deeper; otherwise ``js``, the unknown cells whose bound is not
    positive (nor above the deepest known value there). ``k = -1``: no sample."""
    bound = _bounds(lb, values, travel, cols)
    S, C = bound.shape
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
            if values[k, cols[i]] != values[k, cols[i]] and bound[k, i] <= level:
                js[n] = cols[i]
                n += 1
        if n or deepest <= 0.0:
            return k, n == 0, js[:n]
    return -1, False, js[:0]


def _least(lb: FloatArray, values: FloatArray, travel: FloatArray, cols: NDArray[np.intp], best: float,
           exact: ExactDistances) -> float:  # fmt: skip
    """The smallest distance of the cells of the pairs ``cols`` (``best``: the smallest known so far): the
    rounds of the module docstring, until no unknown cell's bound is below it."""
    for stride in STRIDES:
        ks, js = compiled_call(_below, lb, values, travel, cols, best, stride)
        if ks.size:
            best = min(best, exact.query(ks, js))
    return best


@nb.njit(cache=True)
def _seeds(lb, rows):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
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


@nb.njit(cache=True)
def _live(lb, values, best):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The pairs with an unknown cell whose bound is below ``best`` (``closer``), and those that may touch: an
    unknown cell whose bound is not positive, or a known value that is not (``touching``)."""
    S, P = lb.shape
    closer = np.zeros(P, dtype=np.bool_)
    touching = np.zeros(P, dtype=np.bool_)
    for j in range(P):
        for k in range(S):
            v = values[k, j]
            if v != v:
                closer[j] |= lb[k, j] < best
                touching[j] |= lb[k, j] <= 0.0
            else:
                touching[j] |= v <= 0.0
    return np.flatnonzero(closer), np.flatnonzero(touching), np.flatnonzero(closer | touching)


#: seeds queried together (one placement update and one Python round trip for several)
SEED_BATCH = 4


def bounded_contact(
    volume: Any, motion: Any, exact: ExactDistances, names: list[tuple[str, str]], status: str, what: str
) -> tuple[Any, ...]:
    """The result of :func:`first_contact` for one path (status, reason, sample, s, bodies, depth, clearance)
    from the volume bounds ``volume`` (a :class:`~repik.robots.sweep.VolumeBounds`, ``inf`` for samples that do
    not exist, at least one sample that does), the motion bounds ``motion(pairs)`` ``(S - 1, len(pairs))`` of
    the pairs asked for and the exact distances on demand (module docstring)."""
    lb = volume.lb
    S, P = lb.shape
    ok = ("ok", "", -1, float("nan"), None, float("nan"), float("nan"))
    if P == 0:
        return ok
    values = exact.values
    # the pairs' most likely closest cells first (among the samples where every volume bound is known), in the
    # order of their bounds, while a bound is below the smallest distance found: they set the bar the other
    # cells' bounds must reach; then the volume bounds of the cells below that bar, or touching
    rows, order, least = compiled_call(_seeds, lb, volume.rows)
    best, i = np.inf, 0
    while i < P and least[i] < best:
        take = np.flatnonzero(least[i : i + SEED_BATCH] < best) + i
        sort = np.argsort(rows[take], kind="stable")
        best = min(best, exact.query(rows[take][sort], order[take][sort]))
        i += SEED_BATCH
    volume.refine(best)
    # the pairs that may hold a closer cell (their rounds), or a contact: their motion bounds only
    closer, touching, cols = compiled_call(_live, lb, values, best)
    travel = np.zeros((S, P))
    if cols.size:
        travel[1:, cols] = np.cumsum(motion(cols), axis=0)
    if closer.size:
        best = _least(lb, values, travel, closer, best, exact)
    if best > 0.0:
        return (*ok[:6], best)
    while True:  # the first contact: the samples in order, each one's cells that may touch computed
        k, touch, js = compiled_call(_first_touch, lb, values, travel, touching)
        if touch:
            break
        if k < 0:  # cannot happen: the cell of the smallest distance, not positive, is known
            raise RuntimeError("bounded_contact: a contact was found but not its sample")
        exact.query(np.full(js.size, k), js)
    j = int(np.argmin(np.where(values[k] <= 0.0, values[k], np.inf)))
    depth = float(np.nanmin(values[:, j]))
    if depth > best:  # another pair holds the smallest distance: this one's smallest, searched for
        depth = _least(lb, values, travel, np.array([j]), depth, exact)
    return (*_contact(k, S, names[j], -depth, status, what), best)
