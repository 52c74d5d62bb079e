"""The optimal closed loop (repik.optimal): the mathematics of the reduced problem, the properties of its
result (forward kinematics at every sample, periodicity, stationarity, never longer than its start) and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, optimal_loop, solve, track_pinv
from repik.loops import Circle
from repik.optimal import close_up
from repik.optimal.problem import Problem, band_layout, decrease, min_eigen
from repik.robots import PlanarArm
from repik.task import prepare_loop, project_to_task
from repik.tracking import loop_length

LOOP = Circle((1.5, 0.5), 0.9)
#: Table 1 of the paper, shortest loops (degrees)
TABLE1 = {3: (51.0, -34.0, -52.0), 4: (72.0, -23.0, -69.0, -40.0), 5: (-106.0, 92.0, 14.0, 45.0, 45.0)}
POINTS = 60


def _fk_error(arm: PlanarArm, path: np.ndarray, points: int) -> np.ndarray:
    """Independent check: |x(s_k) - k(q_k)| at every sample, from the loop's own formula (eq. 41)."""
    s = np.linspace(0.0, 1.0, points + 1)
    x = np.stack([1.5 + 0.9 * np.cos(2 * np.pi * s), 0.5 + 0.9 * np.sin(2 * np.pi * s)], axis=-1)
    return np.linalg.norm(arm.fk(path) - x, axis=-1)


def _kkt_residual(arm: PlanarArm, path: np.ndarray) -> np.ndarray:
    """Independent check of stationarity: per sample, the part of dL/dq_k = u_{k-1} - u_k that no multiplier
    of the constraint k(q_k) = x_k can absorb (least squares over J_k^T lambda)."""
    Q = path[:-1]
    D = np.roll(Q, -1, axis=0) - Q
    U = D / np.linalg.norm(D, axis=-1, keepdims=True)
    g = np.roll(U, 1, axis=0) - U
    J = arm.jacobian(Q)
    res = []
    for Jk, gk in zip(J, g, strict=True):
        lam = np.linalg.lstsq(Jk.T, gk, rcond=None)[0]
        res.append(np.linalg.norm(gk - Jk.T @ lam))
    return np.asarray(res)


def _problem(n: int, points: int = POINTS, *, perturb: float = 0.0) -> tuple[Problem, np.ndarray]:
    arm = PlanarArm((1.0,) * n)
    x = prepare_loop(arm, LOOP, points)
    res = solve(arm, x, np.deg2rad(TABLE1[n]))
    prob = Problem(arm, x[:-1], False, 1e-14)
    Q, ok = prob.project(res.path[:-1])
    assert ok
    if perturb:
        geo = prob.evaluate(Q)
        Q, ok = prob.retract(Q, geo, perturb * np.random.default_rng(5).standard_normal(geo.G.shape))
        assert ok
    return prob, Q


# -- the reduced problem ---------------------------------------------------------------------------------
@pytest.mark.parametrize("S", [7, 8, 30])
@pytest.mark.parametrize("r", [1, 3])
def testband_layout_holds_the_block_cyclic_matrix(S: int, r: int) -> None:
    rng = np.random.default_rng(S + r)
    diag = rng.standard_normal((S, r, r))
    diag = diag + np.swapaxes(diag, -1, -2)
    off = rng.standard_normal((S, r, r))
    dense = np.zeros((S * r, S * r))
    for k in range(S):
        j = (k + 1) % S
        dense[k * r : (k + 1) * r, k * r : (k + 1) * r] = diag[k]
        dense[k * r : (k + 1) * r, j * r : (j + 1) * r] = off[k]
        dense[j * r : (j + 1) * r, k * r : (k + 1) * r] = off[k].T

    class Geo:
        pass

    geo = Geo()
    geo.diag, geo.off = diag, off  # type: ignore[attr-defined]
    prob = Problem(PlanarArm((1.0,) * (r + 2)), np.zeros((S, 2)), False, 1e-12)
    ab = prob.band(geo, 0.0)  # type: ignore[arg-type]
    kd = ab.shape[0] - 1
    assert kd == 3 * r - 1
    # back from band storage, in sample order
    var = band_layout(S, r)[-1]
    perm = np.empty(S * r, dtype=int)
    perm[var] = np.arange(S * r)
    banded = np.zeros((S * r, S * r))
    for d in range(kd + 1):
        idx = np.arange(S * r - d)
        banded[idx + d, idx] = ab[d, : S * r - d]
        banded[idx, idx + d] = ab[d, : S * r - d]
    back = banded[np.ix_(var, var)]
    np.testing.assert_allclose(back, dense, atol=0, rtol=0)
    v = rng.standard_normal((S, r))
    np.testing.assert_allclose(prob.hess_vec(geo, v).ravel(), dense @ v.ravel(), atol=1e-12)  # type: ignore[arg-type]


@pytest.mark.parametrize("n", [3, 4, 5])
def test_projected_gradient_is_the_kkt_residual(n: int) -> None:
    prob, Q = _problem(n, perturb=0.05)
    geo = prob.evaluate(Q)
    path = np.concatenate([Q, Q[:1]])
    np.testing.assert_allclose(np.linalg.norm(geo.G, axis=-1), _kkt_residual(prob.robot, path), atol=1e-12)  # type: ignore[arg-type]


@pytest.mark.parametrize("n", [3, 4, 5])
@pytest.mark.parametrize("seed", [0, 1])
def test_gradient_and_hessian_are_the_derivatives_along_the_retraction(n: int, seed: int) -> None:
    """Along the retraction curve c(t) = R(t v) (tangent step, then Newton back onto FK), central differences
    of L(c(t)) give G.v and v^T H v. The retraction is second order, so the Richardson-extrapolated second
    difference matches the reduced Hessian of the Lagrangian to ~1e-7 relative; leaving out the curvature term
    sum lambda . d^2 k (about 1e-3 relative here) fails this."""
    prob, Q = _problem(n, perturb=0.05)
    geo = prob.evaluate(Q)
    assert geo.gnorm > 1.0  # a point far from stationary: the curvature term matters
    v = np.random.default_rng(seed).standard_normal(geo.G.shape)
    v /= np.linalg.norm(v)
    first, second = [], []
    for eps in (2e-3, 1e-3):
        Qp, okp = prob.retract(Q, geo, eps * v)
        Qm, okm = prob.retract(Q, geo, -eps * v)
        assert okp and okm
        up, down = -decrease(Q, Qp, geo), -decrease(Q, Qm, geo)  # L(c(+eps)) - L, L(c(-eps)) - L
        first.append((up - down) / (2 * eps))
        second.append((up + down) / eps**2)
    grad_dir = float(np.sum(geo.G * v))
    hess_dir = float(np.sum(v * prob.hess_vec(geo, v)))
    richardson1 = (4 * first[1] - first[0]) / 3
    richardson2 = (4 * second[1] - second[0]) / 3
    assert abs(richardson1 - grad_dir) <= 1e-7 * max(1.0, abs(grad_dir))
    assert abs(richardson2 - hess_dir) <= 1e-6 * abs(hess_dir)


# -- the optimal loop ------------------------------------------------------------------------------------
@pytest.fixture(scope="module", params=[3, 4, 5])
def table1_optimum(request: pytest.FixtureRequest) -> tuple[int, PlanarArm, object]:
    n = request.param
    arm = PlanarArm((1.0,) * n)
    return n, arm, optimal_loop(arm, LOOP, points=POINTS, starts=np.deg2rad(TABLE1[n]))


def test_optimal_loop_satisfies_fk_at_every_sample_and_is_periodic(table1_optimum) -> None:  # type: ignore[no-untyped-def]
    n, arm, res = table1_optimum
    assert res.status == "ok", res.reason
    assert res.path.shape == (POINTS + 1, n)
    assert np.array_equal(res.path[-1], res.path[0])  # periodic by construction
    assert res.closure_deg <= 1e-9 and res.closure <= 1e-9
    err = _fk_error(arm, res.path, POINTS)
    assert err.max() <= 1e-9
    assert res.max_tracking_error <= 1e-9
    assert res.max_tracking_error == pytest.approx(err.max(), abs=1e-12)
    assert res.length == pytest.approx(float(loop_length(res.path)), rel=1e-14)
    assert res.max_joint_step == pytest.approx(float(np.abs(np.diff(res.path, axis=0)).max()))


def test_optimal_loop_is_a_strict_local_minimum(table1_optimum) -> None:  # type: ignore[no-untyped-def]
    n, arm, res = table1_optimum
    assert res.optimality <= 1e-9
    assert _kkt_residual(arm, res.path).max() <= 1e-9  # independent stationarity check
    assert res.min_hessian_eigenvalue > 0
    # second order: random feasible perturbations (projected back onto FK) make the loop longer
    x = prepare_loop(arm, LOOP, POINTS)
    rng = np.random.default_rng(n)
    for _ in range(5):
        Q = res.path[:-1] + 1e-3 * rng.standard_normal((POINTS, n))
        Qp, ok = project_to_task(arm, Q, x[:-1], tol=1e-13)
        assert np.all(ok)
        assert loop_length(np.concatenate([Qp, Qp[:1]])) > res.length


def test_optimal_loop_is_never_longer_than_its_starts(table1_optimum) -> None:  # type: ignore[no-untyped-def]
    n, arm, res = table1_optimum
    started = [r for r in res.starts if np.isfinite(r.initial_length)]
    assert len(started) == 2  # the linear loop and the closed-up pseudo-inverse loop
    for r in started:
        assert r.length <= r.initial_length
    assert res.length <= res.start.initial_length
    assert res.length <= min(r.initial_length for r in started)
    linear = solve(arm, LOOP, np.deg2rad(TABLE1[n]), points=POINTS)
    assert res.length < linear.length


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), n=st.sampled_from([3, 4]))
def test_never_longer_than_a_given_start_path(seed: int, n: int) -> None:
    """From any closed loop given as a path (here: a pseudo-inverse loop from a random entry, closed up)."""
    arm = PlanarArm((1.0,) * n)
    points = 40
    x = prepare_loop(arm, LOOP, points)
    q, ok = project_to_task(arm, np.random.default_rng(seed).uniform(-np.pi, np.pi, n), x[0])
    assume(bool(ok))
    pinv = track_pinv(arm, x, q)
    assume(pinv.status == "ok")
    path, closed = close_up(arm, x, pinv.path)
    assume(bool(closed))
    res = optimal_loop(arm, x, starts=[path], max_iterations=40)
    assert res.start is not None
    assert res.length <= res.start.initial_length
    assert res.length <= loop_length(path) + 1e-9  # the start is re-projected onto FK to 1e-12 first
    assert np.array_equal(res.path[0], res.path[-1])
    assert res.max_tracking_error <= 1e-9


def test_acceptance_bar_of_the_paper_arms() -> None:
    """n = 3, 4 no longer than the paper's 238 and 170 deg plus 0.5; n = 5 at most 133 deg.
    (Fewer samples than the 360 of the acceptance, which docs/COMPARISON.md measures; the discrete length
    changes by less than 0.01 deg between 120 and 360 samples.)"""
    bars = {3: 238.5, 4: 170.5, 5: 133.0}
    for n, bar in bars.items():
        res = optimal_loop(PlanarArm((1.0,) * n), LOOP, points=120, starts=np.deg2rad(TABLE1[n]))
        assert res.ok, res.reason
        assert res.length_deg <= bar


def test_fix_entry_keeps_the_entry_and_the_free_loop_is_shorter() -> None:
    arm = PlanarArm((1.0,) * 5)
    q0 = np.deg2rad(TABLE1[5])
    fixed = optimal_loop(arm, LOOP, points=POINTS, starts=q0, fix_entry=True)
    assert fixed.ok and fixed.fix_entry
    x0 = LOOP(0.0)
    entry, _ = project_to_task(arm, q0, x0, tol=1e-10)
    np.testing.assert_allclose(fixed.q_init, entry, atol=1e-9)
    residual = _kkt_residual(arm, fixed.path)
    assert residual[1:].max() <= 1e-9  # stationary in every sample but the fixed one
    assert residual[0] > 1e-6  # the entry itself would move if it could
    free = optimal_loop(arm, LOOP, points=POINTS, starts=[q0, fixed.path])
    assert free.length < fixed.length - np.deg2rad(1.0)
    assert fixed.length <= fixed.start.initial_length


def test_results_and_paths_are_accepted_as_starts() -> None:
    arm = PlanarArm((1.0,) * 3)
    points = 40
    q0 = np.deg2rad(TABLE1[3])
    sol = solve(arm, LOOP, q0, points=points)
    by_result = optimal_loop(arm, LOOP, points=points, starts=[sol])
    assert optimal_loop(arm, LOOP, points=points, starts=sol).length == by_result.length  # a bare result too
    with pytest.raises(InvalidArgumentError, match="does not match points") as info:
        optimal_loop(arm, LOOP, points=points + 5, starts=sol)
    assert info.value.argument == "starts"
    by_array = optimal_loop(arm, LOOP, points=points, starts=sol.path[None])
    by_entry = optimal_loop(arm, LOOP, points=points, starts=q0)
    assert by_result.starts[0].label == "path 0"
    assert by_result.length == pytest.approx(by_array.length, abs=1e-12)
    assert by_result.length == pytest.approx(by_entry.length, abs=1e-9)
    again = optimal_loop(arm, LOOP, points=points, starts=[by_result])  # an optimum is its own fixed point
    assert again.iterations == 0 and again.length <= by_result.length


def test_default_search_is_deterministic_and_wraps_the_entry() -> None:
    arm = PlanarArm((1.0,) * 3)
    a = optimal_loop(arm, LOOP, points=40, search_entries=8)
    b = optimal_loop(arm, LOOP, points=40, search_entries=8)
    assert a.ok
    assert np.array_equal(a.path, b.path)
    assert np.all((a.q_init >= -np.pi) & (a.q_init < np.pi))
    assert sum(r.label.startswith(("linear from search", "pinv closed up from search")) for r in a.starts) >= 8


def test_max_iterations_is_reported_honestly() -> None:
    arm = PlanarArm((1.0,) * 4)
    res = optimal_loop(arm, LOOP, points=POINTS, starts=np.deg2rad(TABLE1[4]), max_iterations=1)
    assert res.status == "max_iterations" and not res.ok
    assert res.optimality > 1e-9
    assert res.iterations == 1
    assert res.length < res.start.initial_length  # one Newton step still shortens it
    assert res.max_tracking_error <= 1e-9


def test_no_start_is_a_status() -> None:
    """The circle touches the outer reach at x(0): the only entry is the stretched, singular arm."""
    arm = PlanarArm((1.0, 1.0, 1.0))
    res = optimal_loop(arm, Circle((2.0, 0.0), 1.0), points=40, starts=np.zeros(3))
    assert res.status == "no_start" and not res.ok
    assert "singular" in res.reason
    assert np.all(np.isnan(res.path))


def test_close_up_closes_and_tracks() -> None:
    arm = PlanarArm((1.0,) * 4)
    x = prepare_loop(arm, LOOP, POINTS)
    pinv = track_pinv(arm, x, np.deg2rad(TABLE1[4]))
    assert pinv.closure_deg > 1.0
    closed, ok = close_up(arm, x, pinv.path)
    assert ok
    assert np.array_equal(closed[0], closed[-1])
    assert _fk_error(arm, closed, POINTS).max() <= 1e-11
    assert np.abs(closed - pinv.path).max() <= 1.01 * np.abs(pinv.path[-1] - pinv.path[0]).max()


def test_any_kinematics_the_urdf_pendulum_gives_the_same_optimum() -> None:
    pytest.importorskip("pinocchio", reason="URDF arms need Pinocchio (PyPI package pin)")
    from repik.robots.urdf import UrdfArm, packaged_urdf

    planar = PlanarArm((1.0,) * 4)
    chain = UrdfArm(packaged_urdf("pendulum4"), "tip", axes="xy")
    q0 = np.deg2rad(TABLE1[4])
    a = optimal_loop(planar, LOOP, points=40, starts=q0)
    b = optimal_loop(chain, LOOP, points=40, starts=q0)
    assert b.ok, b.reason
    assert b.length == pytest.approx(a.length, abs=1e-8)
    assert b.max_tracking_error <= 1e-9


# -- bad input -------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"starts": np.zeros(4)}, "starts"),
        ({"starts": [np.zeros((5, 3))]}, "starts"),  # a path of the wrong number of samples is read as entries
        ({"starts": np.zeros((2, 5, 3))}, "starts"),
        ({"points": 3}, "points"),
        ({"gtol": 0.0}, "gtol"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"max_starts": 0}, "max_starts"),
        ({"search_entries": 0}, "search_entries"),
        ({"seed": 1.5}, "seed"),
        ({"fix_entry": "yes"}, "fix_entry"),
        ({"family": "cubic"}, "family"),
    ],
)
def test_bad_arguments_name_themselves(kwargs: dict, argument: str) -> None:  # type: ignore[type-arg]
    arm = PlanarArm((1.0, 1.0, 1.0))
    with pytest.raises(InvalidArgumentError) as info:
        optimal_loop(arm, LOOP, **{"points": 20, **kwargs})
    assert info.value.argument == argument


def test_bad_start_paths() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    points = 20
    sol = solve(arm, LOOP, np.deg2rad(TABLE1[3]), points=points)
    with pytest.raises(InvalidArgumentError, match="looks like a path") as info:
        optimal_loop(arm, LOOP, points=points, starts=sol.path)  # bare 2-D array: ambiguous
    assert info.value.argument == "starts"
    off = sol.path.copy()
    off[7] += 0.5
    with pytest.raises(InvalidArgumentError, match="misses the X-loop"):
        optimal_loop(arm, LOOP, points=points, starts=[off])
    opened = sol.path.copy()
    opened[-1] = track_pinv(arm, LOOP, np.deg2rad(TABLE1[3]), points=points).path[-1]
    with pytest.raises(InvalidArgumentError, match="not closed"):
        optimal_loop(arm, LOOP, points=points, starts=[opened])
    with pytest.raises(InvalidArgumentError) as info:
        optimal_loop(PlanarArm((1.0, 1.0)), Circle((1.0, 0.5), 0.3), points=points)
    assert info.value.argument == "robot"


class _Ellipses:
    """A Kinematics that is not an arm: k(q) = q1^2 + 4 q2^2 (m = 1, n = 2), whose self-motion manifolds are
    concentric ellipses. A loop x(s) = 1 + 0.5 sin(2 pi s) moves radially out and back; along the q1 axis
    (length 2 (sqrt 1.5 - sqrt 0.5)) it is stationary by symmetry but a saddle: turning it towards the short
    axis q2 halves its length, the global minimum sqrt 1.5 - sqrt 0.5."""

    n = 2
    m = 1

    def fk(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return q[..., :1] ** 2 + 4.0 * q[..., 1:2] ** 2

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return np.stack([2.0 * q[..., 0], 8.0 * q[..., 1]], axis=-1)[..., None, :]

    def task_error(self, x_target: np.ndarray, x: np.ndarray) -> np.ndarray:
        return np.asarray(x_target) - np.asarray(x)


def test_a_saddle_is_left_along_negative_curvature() -> None:
    robot = _Ellipses()
    S = 40
    s = np.linspace(0.0, 1.0, S + 1)
    x = (1.0 + 0.5 * np.sin(2 * np.pi * s))[:, None]
    x[-1] = x[0]
    saddle = np.stack([np.sqrt(x[:, 0]), np.zeros(S + 1)], axis=-1)
    prob = Problem(robot, x[:-1], False, 1e-12)  # type: ignore[arg-type]
    geo = prob.evaluate(saddle[:-1])
    assert geo.gnorm < 1e-12  # stationary
    assert min_eigen(prob, geo)[0] < -0.1  # but not a minimum
    res = optimal_loop(robot, x, starts=[saddle])  # type: ignore[arg-type]
    assert res.ok and "saddle" not in res.reason
    assert res.start.initial_length == pytest.approx(2 * (np.sqrt(1.5) - np.sqrt(0.5)), abs=1e-12)
    assert res.length == pytest.approx(np.sqrt(1.5) - np.sqrt(0.5), abs=1e-9)
    assert res.min_hessian_eigenvalue > 0
    assert np.abs(res.path[:, 0]).max() < 1e-6  # on the short axis


class _Limited:
    """A planar arm with joint limits (the Kinematics convention ``joint_limits = (lower, upper)``)."""

    def __init__(self, n: int, limit: float) -> None:
        self._arm = PlanarArm((1.0,) * n)
        self.n, self.m = n, 2
        self.joint_limits = (np.full(n, -limit), np.full(n, limit))

    def fk(self, q: np.ndarray) -> np.ndarray:
        return self._arm.fk(q)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return self._arm.jacobian(q)

    def task_error(self, x_target: np.ndarray, x: np.ndarray) -> np.ndarray:
        return self._arm.task_error(x_target, x)


def test_joint_limits_are_imposed() -> None:
    q0 = np.deg2rad(TABLE1[3])
    wide = optimal_loop(_Limited(3, np.pi), LOOP, points=40, starts=q0)  # type: ignore[arg-type]
    assert wide.within_joint_limits is True
    assert np.all(np.abs(wide.path) <= np.pi)
    # the unconstrained optimum reaches q1 = 111 deg, q3 = -124 deg: with |q| <= 55 deg no start stays inside
    tight = optimal_loop(_Limited(3, np.deg2rad(55.0)), LOOP, points=40, starts=q0)  # type: ignore[arg-type]
    assert tight.status == "joint_limit" and not tight.ok
    assert optimal_loop(PlanarArm((1.0,) * 3), LOOP, points=40, starts=q0).within_joint_limits is None


class _WithIdleJoint:
    """A planar arm with a fourth joint that moves nothing (like a flange rotation under a position task):
    its column of the Jacobian is zero everywhere, so the free problem is unchanged by a shift of that joint."""

    def __init__(self, n: int) -> None:
        self._arm = PlanarArm((1.0,) * n)
        self.n, self.m = n + 1, 2

    def fk(self, q: np.ndarray) -> np.ndarray:
        return self._arm.fk(np.asarray(q)[..., :-1])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        J = self._arm.jacobian(np.asarray(q)[..., :-1])
        return np.concatenate([J, np.zeros(J.shape[:-1] + (1,))], axis=-1)

    def task_error(self, x_target: np.ndarray, x: np.ndarray) -> np.ndarray:
        return self._arm.task_error(x_target, x)


@pytest.mark.parametrize("fix_entry", [False, True])
def test_a_joint_that_moves_nothing_keeps_its_value(fix_entry: bool) -> None:
    """The shift of the idle joint is a continuum of optima (a singular Hessian); the descent must not wander
    along it (the Panda's joint 7 once drifted six turns): it keeps the start's value, and the optimum of
    the other joints is the arm's own."""
    q0 = np.deg2rad(TABLE1[3])
    plain = optimal_loop(PlanarArm((1.0,) * 3), LOOP, points=40, starts=q0, fix_entry=fix_entry)
    idle = optimal_loop(_WithIdleJoint(3), LOOP, points=40, starts=np.append(q0, 0.7), fix_entry=fix_entry)  # type: ignore[arg-type]
    assert idle.ok, idle.reason
    np.testing.assert_allclose(idle.path[:, -1], 0.7, atol=1e-12)
    assert idle.length == pytest.approx(plain.length, abs=1e-9)
    np.testing.assert_allclose(idle.path[:, :-1], plain.path, atol=1e-6)
    assert idle.min_hessian_eigenvalue > 1e-6  # a strict local minimum (unpinned, the shift gave 3e-15)


def test_start_entries_and_the_optimum_respect_the_joint_limits() -> None:
    """Random entries are drawn inside the limits and stay there; whole turns bring a joint value into its
    limits where they can, and never take one out of them."""
    from repik.entry import wrap_entries
    from repik.optimal import start_entries

    robot = _Limited(3, np.deg2rad(80.0))
    x0 = prepare_loop(robot, LOOP, 40)[0]  # type: ignore[arg-type]
    entries = start_entries(robot, x0, count=64, seed=1)  # type: ignore[arg-type]
    assert 0 < len(entries) <= 64  # drawn inside the limits from the start (the curve traced there)
    assert np.all(np.abs(entries) <= np.deg2rad(80.0))
    np.testing.assert_allclose(robot.fk(entries), np.broadcast_to(x0, (len(entries), 2)), atol=1e-11)
    none = optimal_loop(_Limited(3, np.deg2rad(5.0)), LOOP, points=40, search_entries=8)  # type: ignore[arg-type]
    assert none.status == "no_start" and "none of 8 random configurations" in none.reason
    # a joint value inside its limits is never wrapped outside them (200 deg in [-10, 250] deg stays; 550 deg in
    # [500, 600] deg has no representative in [-180, 180) within them and stays), one outside is turned in
    asym = _Limited(3, np.pi)
    asym.joint_limits = (np.deg2rad([-10.0, -180.0, 500.0]), np.deg2rad([250.0, 180.0, 600.0]))
    q = np.deg2rad([[200.0, 190.0, -30.0], [-120.0, 10.0, 550.0]])
    wrapped = np.rad2deg(wrap_entries(asym, q))  # type: ignore[arg-type]
    np.testing.assert_allclose(wrapped, [[200.0, -170.0, -30.0], [240.0, 10.0, 550.0]], atol=1e-9)
