"""Serial chains as flat arrays, and compiled (numba) forward kinematics and Jacobian over batches.

A :class:`Chain` is what the kernels need of a robot: per joint whether it turns (revolute, continuous) or slides
(prismatic), its unit axis in the joint frame and the placement of the joint frame in its parent's (rotation,
translation; fixed joints already folded in by Pinocchio's model); the tip frame's offset in the last joint's frame
and the inverse of the base frame's placement. The pose of the tip is

    T(q) = B^-1 prod_i (M_i exp(a_i q_i)) F_tip

and the Jacobian columns are ``(z_i x (p - o_i), z_i)`` for a revolute joint, ``(z_i, 0)`` for a prismatic one
(linear part first, in the base frame: Pinocchio's LOCAL_WORLD_ALIGNED). A planar arm of the paper (eq. 40) is the
chain of z-revolute joints with links along x, and has a closed-form kernel of its own (``planar=True``).

The per-configuration kernel :func:`chain_state` is inlined into the tracker kernels of
:mod:`repik.tracking.compiled`; :func:`chain_states` evaluates a batch.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)

__all__ = ["Chain", "chain_states", "planar_chain"]

FloatArray = NDArray[np.float64]

#: a batch at least this large (configurations x joints) is evaluated in parallel threads
_PARALLEL_WORK = 4096


@dataclass(frozen=True)
class Chain:
    """A serial chain as arrays (see the module docstring); ``planar``: a z-revolute chain with links along x of
    lengths ``trans[1:, 0]`` and ``tip_t[0]``, evaluated by the closed form of eq. (40)."""

    revolute: NDArray[np.bool_]  # (n,)
    rot: FloatArray  # (n, 3, 3) joint placement rotations
    trans: FloatArray  # (n, 3) joint placement translations
    axis: FloatArray  # (n, 3) unit joint axes, joint frame
    base_R: FloatArray  # (3, 3) inverse of the base frame's rotation
    base_t: FloatArray  # (3,)
    tip_R: FloatArray  # (3, 3) tip frame in the last joint's frame
    tip_t: FloatArray  # (3,)
    planar: bool = False

    @property
    def n(self) -> int:
        return int(self.revolute.shape[0])

    @property
    def link_lengths(self) -> FloatArray:
        """For a planar chain: the link lengths ``a_1..a_n``."""
        return np.append(self.trans[1:, 0], self.tip_t[0])

    @functools.cached_property
    def arrays(self) -> tuple[object, ...]:
        """The arguments the kernels take, contiguous float64 (revolute as 0/1 floats)."""
        return (
            self.planar,
            np.ascontiguousarray(self.revolute, dtype=np.float64),
            np.ascontiguousarray(self.rot, dtype=np.float64),
            np.ascontiguousarray(self.trans, dtype=np.float64),
            np.ascontiguousarray(self.axis, dtype=np.float64),
            np.ascontiguousarray(self.base_R, dtype=np.float64),
            np.ascontiguousarray(self.base_t, dtype=np.float64),
            np.ascontiguousarray(self.tip_R, dtype=np.float64),
            np.ascontiguousarray(self.tip_t, dtype=np.float64),
        )


def planar_chain(link_lengths: FloatArray) -> Chain:
    """The planar pendulum of eq. (40) as a chain: joint i at the end of link i - 1, all turning about z."""
    a = np.asarray(link_lengths, dtype=np.float64)
    n = a.size
    trans = np.zeros((n, 3))
    trans[1:, 0] = a[:-1]
    axis = np.zeros((n, 3))
    axis[:, 2] = 1.0
    return Chain(
        revolute=np.ones(n, dtype=bool),
        rot=np.broadcast_to(np.eye(3), (n, 3, 3)).copy(),
        trans=trans,
        axis=axis,
        base_R=np.eye(3),
        base_t=np.zeros(3),
        tip_R=np.eye(3),
        tip_t=np.array([a[-1], 0.0, 0.0]),
        planar=True,
    )


@nb.njit(cache=True)
def chain_state(
    planar, revolute, rot, trans, axis, base_R, base_t, tip_R, tip_t, q, origins, zs, p, R, T, E
):  # pragma: no cover - compiled
    """Joint origins ``origins`` (n, 3), axes ``zs`` (n, 3), tip position ``p`` (3,) and rotation ``R`` (3, 3) of
    one configuration ``q`` (n,), written in place (base frame); ``T``, ``E`` (3, 3) work arrays."""
    n = q.shape[0]
    if planar:
        th = 0.0
        px = 0.0
        py = 0.0
        for i in range(n):
            origins[i, 0] = px
            origins[i, 1] = py
            origins[i, 2] = 0.0
            zs[i, 0] = 0.0
            zs[i, 1] = 0.0
            zs[i, 2] = 1.0
            th += q[i]
            ai = trans[i + 1, 0] if i + 1 < n else tip_t[0]
            px += ai * math.cos(th)
            py += ai * math.sin(th)
        c = math.cos(th)
        s = math.sin(th)
        p[0] = px
        p[1] = py
        p[2] = 0.0
        R[0, 0] = c
        R[0, 1] = -s
        R[0, 2] = 0.0
        R[1, 0] = s
        R[1, 1] = c
        R[1, 2] = 0.0
        R[2, 0] = 0.0
        R[2, 1] = 0.0
        R[2, 2] = 1.0
        return
    for a in range(3):
        p[a] = base_t[a]
        for b in range(3):
            R[a, b] = base_R[a, b]
    for i in range(n):
        # p += R t_i; R = R M_i
        for a in range(3):
            p[a] += R[a, 0] * trans[i, 0] + R[a, 1] * trans[i, 1] + R[a, 2] * trans[i, 2]
        for a in range(3):
            for b in range(3):
                T[a, b] = R[a, 0] * rot[i, 0, b] + R[a, 1] * rot[i, 1, b] + R[a, 2] * rot[i, 2, b]
        if revolute[i] != 0.0 and axis[i, 0] == 0.0 and axis[i, 1] == 0.0 and axis[i, 2] == 1.0:
            # the usual URDF joint, about its frame's z: R = T Rz(q), the axis T's third column (half the work)
            c = math.cos(q[i])
            s = math.sin(q[i])
            for a in range(3):
                origins[i, a] = p[a]
                zs[i, a] = T[a, 2]
                R[a, 0] = c * T[a, 0] + s * T[a, 1]
                R[a, 1] = c * T[a, 1] - s * T[a, 0]
                R[a, 2] = T[a, 2]
            continue
        for a in range(3):
            origins[i, a] = p[a]
            zs[i, a] = T[a, 0] * axis[i, 0] + T[a, 1] * axis[i, 1] + T[a, 2] * axis[i, 2]
        if revolute[i] != 0.0:
            # R = T exp([a] q): Rodrigues, c I + s [a]x + (1 - c) a a^T
            c = math.cos(q[i])
            s = math.sin(q[i])
            v = 1.0 - c
            x, y, z = axis[i, 0], axis[i, 1], axis[i, 2]
            E[0, 0] = c + v * x * x
            E[0, 1] = v * x * y - s * z
            E[0, 2] = v * x * z + s * y
            E[1, 0] = v * x * y + s * z
            E[1, 1] = c + v * y * y
            E[1, 2] = v * y * z - s * x
            E[2, 0] = v * x * z - s * y
            E[2, 1] = v * y * z + s * x
            E[2, 2] = c + v * z * z
            for a in range(3):
                for b in range(3):
                    R[a, b] = T[a, 0] * E[0, b] + T[a, 1] * E[1, b] + T[a, 2] * E[2, b]
        else:
            for a in range(3):
                p[a] += zs[i, a] * q[i]
                for b in range(3):
                    R[a, b] = T[a, b]
    for a in range(3):
        p[a] += R[a, 0] * tip_t[0] + R[a, 1] * tip_t[1] + R[a, 2] * tip_t[2]
    for a in range(3):
        for b in range(3):
            T[a, b] = R[a, 0] * tip_R[0, b] + R[a, 1] * tip_R[1, b] + R[a, 2] * tip_R[2, b]
    for a in range(3):
        for b in range(3):
            R[a, b] = T[a, b]


@nb.njit(cache=True)
def jacobian_rows(revolute, origins, zs, p, rows, J):  # pragma: no cover - compiled
    """The rows ``rows`` (indices into linear x, y, z, angular x, y, z) of the geometric Jacobian, into ``J``."""
    n = origins.shape[0]
    for c in range(n):
        rev = revolute[c] != 0.0
        dx = p[0] - origins[c, 0]
        dy = p[1] - origins[c, 1]
        dz = p[2] - origins[c, 2]
        for k in range(rows.shape[0]):
            row = rows[k]
            if row >= 3:
                J[k, c] = zs[c, row - 3] if rev else 0.0
            elif not rev:
                J[k, c] = zs[c, row]
            elif row == 0:
                J[k, c] = zs[c, 1] * dz - zs[c, 2] * dy
            elif row == 1:
                J[k, c] = zs[c, 2] * dx - zs[c, 0] * dz
            else:
                J[k, c] = zs[c, 0] * dy - zs[c, 1] * dx


@nb.njit(cache=True, nogil=True)
def _batch(
    planar, revolute, rot, trans, axis, base_R, base_t, tip_R, tip_t, Q, rows, origins, zs, p, R, J, b0, b1
):  # pragma: no cover - compiled
    """:func:`chain_state` (and, when ``J`` has rows, :func:`jacobian_rows`) of ``Q[b0:b1]`` into the stacks."""
    T = np.empty((3, 3))
    E = np.empty((3, 3))
    for b in range(b0, b1):
        chain_state(
            planar, revolute, rot, trans, axis, base_R, base_t, tip_R, tip_t, Q[b], origins[b], zs[b], p[b], R[b],
            T, E,
        )  # fmt: skip
        if J.shape[0]:
            jacobian_rows(revolute, origins[b], zs[b], p[b], rows, J[b])


def chain_states(
    chain: Chain, q: FloatArray, rows: tuple[int, ...] | None = None
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray | None]:
    """Joint origins ``(..., n, 3)``, joint axes ``(..., n, 3)``, tip position ``(..., 3)`` and rotation
    ``(..., 3, 3)`` of configurations ``q`` ``(..., n)``, base frame; with ``rows`` also those Jacobian rows
    ``(..., len(rows), n)`` (0-2 linear, 3-5 angular)."""
    from repik._threads import run_chunks

    batch = q.shape[:-1]
    n = chain.n
    Q = np.ascontiguousarray(q.reshape(-1, n), dtype=np.float64)
    want = rows is not None
    r = np.asarray(rows if want else (), dtype=np.int64)
    B = Q.shape[0]
    origins, zs, p, R = np.empty((B, n, 3)), np.empty((B, n, 3)), np.empty((B, 3)), np.empty((B, 3, 3))
    J = np.empty((B if want else 0, len(r), n))
    run_chunks(_batch, (*chain.arrays, Q, r, origins, zs, p, R, J), B, serial=B * n < _PARALLEL_WORK)
    out_J = J.reshape(batch + (len(r), n)) if want else None
    return (origins.reshape(batch + (n, 3)), zs.reshape(batch + (n, 3)), p.reshape(batch + (3,)),
            R.reshape(batch + (3, 3)), out_J)  # fmt: skip
