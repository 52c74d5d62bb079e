"""The exact collision check of a URDF arm along one joint path, with as few exact distance queries as bounds allow.

Two kinds of bound spare the exact (coal, through Pinocchio) queries:

* **volume bounds** ``lb`` ``(S, P)``: for every sample and pair, from bounding spheres and capsules
  (:mod:`repik.robots.sweep`), a lower bound on the pair's distance where the bodies are apart, not positive where
  they touch;
* **motion bounds**: a signed distance between two rigid bodies changes by no more than one of them moves in the
  frame of the other (it is 1-Lipschitz in the Hausdorff distance), and between two samples no point of a body
  moves farther than its capsule's end points do plus its radius times the turn of its frame (``motion``
  ``(S - 1, P)``; against an obstacle, the body's motion in the world). So an exact distance at one sample bounds
  the pair's distance at the samples around it.

The first contact (the earliest sample where a pair's distance is not positive) needs the exact distance of the
cells whose volume bound is not positive, and only those; they are queried first, so every touching cell (and its
depth) is exact, and every other cell's bound is a true lower bound. The minimum clearance is the smallest exact
distance over all cells: the search first queries the pairs' cells of least bound (in the order of those bounds,
while one is below the smallest distance found), then, in rounds, a spread of the cells whose bound is below the
smallest distance found so far (every 64th sample, then every 16th, every 4th, every one), tightening the bounds of
the others with the motion bounds, and stops when no cell's bound is below it. The result equals an exhaustive check
of every pair at every sample (the tests compare them); it typically queries a small fraction of the cells.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["ExactDistances", "bounded_contact", "first_contact"]

FloatArray = NDArray[np.float64]

#: sample strides of the clearance search's rounds (the last one queries every remaining candidate)
STRIDES = (64, 16, 4, 1)


def first_contact(dist: FloatArray, names: list[tuple[str, str]], status: str, what: str) -> tuple[NDArray[Any], ...]:
    """From distances ``(B, S, P)`` (NaN cells skipped): the first sample where a pair touches (``<= 0``)."""
    from repik.constraints.base import s_of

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
        st[b], sample[b], s[b], bodies[b], amount[b] = status, k, s_of(k, S), names[j], max(depth, 0.0)
        reason[b] = (
            f"{what} between {names[j][0]} and {names[j][1]} at s = {s[b]:.4f} (sample {k}), "
            f"{1000 * max(depth, 0.0):.1f} mm deep at most"
        )
    return st, reason, sample, s, bodies, amount, clearance


class ExactDistances:
    """Signed distances (metres, negative inside) of the pairs of a Pinocchio ``geometry_model`` at the
    configurations ``q`` ``(S, n)`` of one path of ``arm``, computed on demand by coal and kept in
    :attr:`values` ``(S, P)`` (NaN: not computed). Pair ``j`` is ``geometry_model.collisionPairs[j]``.
    ``workspace``: the ``(data, geometry_data)`` of an earlier instance on the same models, reused."""

    def __init__(self, arm: Any, geometry_model: Any, q: FloatArray, workspace: tuple[Any, Any] | None = None) -> None:
        self.model = arm.model
        self.geometry_model = geometry_model
        self.workspace = workspace or (arm.model.createData(), geometry_model.createData())
        self.data, self.geometry_data = self.workspace
        self.q = arm.to_pinocchio(q)
        self.values = np.full((q.shape[0], len(geometry_model.collisionPairs)), np.nan)
        self.queries = 0

    def query(self, cells: NDArray[np.bool_], columns: NDArray[np.intp] | None = None) -> None:
        """Compute the distances of the ``cells`` ``(S, P)`` not computed yet (``columns``: ``cells`` holds only
        those columns of the table), the placements once a sample."""
        import pinocchio as pin

        known = self.values if columns is None else self.values[:, columns]
        ks, js = np.nonzero(cells & np.isnan(known))
        if columns is not None:
            js = columns[js]
        current = -1
        gm, gd = self.geometry_model, self.geometry_data
        for k, j in zip(ks.tolist(), js.tolist(), strict=True):
            if k != current:
                pin.updateGeometryPlacements(self.model, self.data, gm, gd, self.q[k])
                current = k
            self.values[k, j] = pin.computeDistance(gm, gd, j).min_distance
        self.queries += len(ks)

    def query_cell(self, k: int, j: int) -> float:
        """The distance of pair ``j`` at sample ``k`` (computed now unless known)."""
        import pinocchio as pin

        if np.isnan(self.values[k, j]):
            gm, gd = self.geometry_model, self.geometry_data
            pin.updateGeometryPlacements(self.model, self.data, gm, gd, self.q[k])
            self.values[k, j] = pin.computeDistance(gm, gd, j).min_distance
            self.queries += 1
        return float(self.values[k, j])


def _motion_bounds(values: FloatArray, travel: FloatArray) -> FloatArray:
    """Lower bounds ``(S, P)`` from the computed ``values`` (NaN elsewhere) and the cumulative motion bound
    ``travel`` ``(S, P)`` of each pair along the path: ``d(k) >= d(k') - |travel(k) - travel(k')|``."""
    known = ~np.isnan(values)
    ahead = np.maximum.accumulate(np.where(known, values + travel, -np.inf), axis=0) - travel
    behind = np.maximum.accumulate(np.where(known, values - travel, -np.inf)[::-1], axis=0)[::-1] + travel
    return np.maximum(ahead, behind)


def bounded_contact(
    lb: FloatArray, motion: Any, exact: ExactDistances, names: list[tuple[str, str]], status: str, what: str
) -> tuple[Any, ...]:
    """The result of :func:`first_contact` for one path (status, reason, sample, s, bodies, depth, clearance)
    from the volume bounds ``lb`` ``(S, P)`` (``inf`` for samples that do not exist), the motion bounds
    ``motion(pairs)`` ``(S - 1, len(pairs))`` of the pairs asked for and the exact distances on demand (module
    docstring)."""
    S, P = lb.shape
    touching = lb <= 0.0
    if touching.any():
        exact.query(touching)
        parts = tuple(a[0] for a in first_contact(exact.values[None], names, status, what))
    else:
        parts = ("ok", "", -1, float("nan"), None, float("nan"), float("nan"))
    if not np.isfinite(lb).any():
        return parts
    values = exact.values
    columns = np.arange(P)
    # the pairs' most likely closest cells first, in the order of their bounds, while a bound is below the
    # smallest distance found: they set the bar the other cells' bounds must reach
    best = np.nanmin(values) if not np.isnan(values).all() else np.inf
    tightest = np.argmin(lb, axis=0)
    least = lb[tightest, columns]
    for j in np.argsort(least, kind="stable").tolist():
        if not least[j] < best:
            break
        best = min(best, exact.query_cell(int(tightest[j]), j))
    live = np.flatnonzero(((lb < best) & np.isnan(values)).any(axis=0))  # pairs that may hold a closer cell
    if live.size:  # the rounds, on the columns of those pairs only
        travel = np.concatenate([np.zeros((1, live.size)), np.cumsum(motion(live), axis=0)], axis=0)
        bound = lb[:, live]
        samples = np.arange(S)[:, None]
        for stride in STRIDES:
            sub = values[:, live]
            bound = np.maximum(bound, _motion_bounds(sub, travel))
            candidates = (bound < best) & np.isnan(sub)
            if not candidates.any():
                break
            exact.query(candidates & (samples % stride == 0) if stride > 1 else candidates, live)
            best = float(np.nanmin(values))
    return (*parts[:6], float(np.nanmin(values)))
