"""Pseudo-inverse with null-space drift compensation (repik.baselines)."""

from __future__ import annotations

import numpy as np
import pytest

from repik import InvalidArgumentError, track_drift_compensated, track_pinv
from repik.loops import Circle
from repik.nullspace import null_space_rows
from repik.robots import PlanarArm
from repik.tracking.drift import DEFAULT_GAIN

LOOP = Circle((1.5, 0.5), 0.9)
Q4 = np.deg2rad((72.0, -23.0, -69.0, -40.0))  # Table 1, n = 4
ARM4 = PlanarArm((1.0,) * 4)


def test_zero_gain_is_the_pseudo_inverse_loop() -> None:
    dc = track_drift_compensated(ARM4, LOOP, Q4, gain=0.0, points=120)
    pinv = track_pinv(ARM4, LOOP, Q4, points=120)
    assert dc.status == "ok"
    np.testing.assert_allclose(dc.path, pinv.path, atol=1e-9)
    assert dc.closure_deg == pytest.approx(pinv.closure_deg, abs=1e-7)


def test_tracks_the_loop_at_every_sample() -> None:
    dc = track_drift_compensated(ARM4, LOOP, Q4, gain=DEFAULT_GAIN, points=120)
    s = np.linspace(0.0, 1.0, 121)
    x = np.stack([1.5 + 0.9 * np.cos(2 * np.pi * s), 0.5 + 0.9 * np.sin(2 * np.pi * s)], axis=-1)
    assert np.linalg.norm(ARM4.fk(dc.path) - x, axis=-1).max() < 1e-10
    assert dc.max_tracking_error < 1e-10


def test_closure_improves_as_the_gain_grows_and_costs_length() -> None:
    """Drift compensation closes better as k grows; the price is length. On the n = 4 Table 1 entry
    (120 samples) the closure falls by at least a factor 1.5 at each step of k = 0, 1, 5, 20, 120, while the
    loop at k = 20 and k = 120 is longer than the uncompensated one."""
    gains = np.array([0.0, 1.0, 5.0, 20.0, 120.0])
    dc = track_drift_compensated(ARM4, LOOP, np.broadcast_to(Q4, (len(gains), 4)), gain=gains, points=120)
    assert np.all(dc.status == "ok")
    closure = np.asarray(dc.closure_deg)
    assert np.all(closure[1:] <= closure[:-1] / 1.5)
    assert closure[0] > 10.0  # the pseudo-inverse drift of Table 2 (paper: ~12 deg on q4)
    assert closure[-1] < 1e-4
    length = np.asarray(dc.length_deg)
    assert length[3] > length[0] + 0.2
    assert length[4] > length[3]


@pytest.mark.slow
def test_discrete_scheme_converges_with_the_samples() -> None:
    """The discrete form integrates q' = J# x' + k (I - J# J)(q_init - q): the closure at fixed k settles as
    the number of samples grows (differences shrink at least twofold per doubling)."""
    closure = [float(track_drift_compensated(ARM4, LOOP, Q4, gain=5.0, points=p).closure) for p in (90, 180, 360, 720)]
    d = np.abs(np.diff(closure))
    assert np.all(d[1:] <= d[:-1] / 2.0)


def test_each_step_moves_the_null_space_component_by_the_gain() -> None:
    """The null-space part of each step is (k / points) N^T N (q_init - q_k), q_init the projected entry, up to
    second order in the step (the corrector of eq. 4 moves in the row space of J): checked along a finely
    sampled loop, where it is 2,000 times smaller than the compensating motion itself."""
    points, gain = 1000, 50.0
    dc = track_drift_compensated(ARM4, LOOP, Q4, gain=gain, points=points)
    q_init = dc.path[0]
    for k in (250, 500, 750):
        qk = dc.path[k]
        N = null_space_rows(ARM4.jacobian(qk))
        predicted = (gain / points) * N @ (q_init - qk)
        assert np.linalg.norm(predicted) > 1e-4
        assert np.linalg.norm(N @ (dc.path[k + 1] - qk) - predicted) <= 2e-3 * np.linalg.norm(predicted)


def test_batch_and_gain_broadcast() -> None:
    q0 = np.stack([Q4, Q4 + np.deg2rad([1.0, -1.0, 0.5, 0.0])])
    gains = np.array([[0.0], [10.0], [40.0]])
    batch = track_drift_compensated(ARM4, LOOP, q0, gain=gains, points=60)
    assert batch.path.shape == (3, 2, 61, 4)
    one = track_drift_compensated(ARM4, LOOP, q0[1], gain=40.0, points=60)
    np.testing.assert_allclose(batch.path[2, 1], one.path, atol=1e-12)
    assert batch[2, 1].length == pytest.approx(one.length, rel=1e-12)


def test_failure_is_a_status() -> None:
    res = track_drift_compensated(PlanarArm((1.0,) * 3), Circle((2.0, 0.0), 1.0), np.zeros(3), points=40)
    assert res.status == "singular_jacobian"
    assert "sample 0" in res.reason
    assert np.isnan(res.length)


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"gain": -1.0}, "gain"),
        ({"gain": 61.0}, "gain"),
        ({"gain": [1.0, 2.0, 3.0], "q_init": np.zeros((2, 4)) + Q4}, "gain"),
        ({"gain": "fast"}, "gain"),
        ({"q_init": np.zeros(3)}, "q_init"),
        ({"points": 2}, "points"),
        ({"tol": 0.0}, "tol"),
    ],
)
def test_bad_arguments_name_themselves(kwargs: dict, argument: str) -> None:  # type: ignore[type-arg]
    args = {"q_init": Q4, "points": 60, **kwargs}
    q_init = args.pop("q_init")
    with pytest.raises(InvalidArgumentError) as info:
        track_drift_compensated(ARM4, LOOP, q_init, **args)
    assert info.value.argument == argument
