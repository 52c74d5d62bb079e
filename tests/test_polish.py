"""Length-optimal coefficients of the augmenting function (``search(polish=True)``, ``repik search --polish``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from repik import InvalidArgumentError, solve
from repik.cli import main
from repik.constraints import JointLimits
from repik.entry import search
from repik.entry.polish import polish_coefficients
from repik.loops import Circle
from repik.options import TrackerOptions
from repik.robots import PlanarArm
from repik.task import prepare_loop

ARM = PlanarArm((1.0, 1.0, 1.0))
LOOP = Circle((1.5, 0.5), 0.9)
#: the entry of the default search's best loop on this arm (linear family, 238.487 deg)
ENTRY_DEG = (52.23942253401965, -36.36938008772894, -50.20520110023635)


def _fitted(family: str = "linear"):
    return solve(ARM, LOOP, np.deg2rad(ENTRY_DEG), family=family)


def test_polished_loop_is_shorter_closed_and_a_level_set_of_the_new_function() -> None:
    tracker = TrackerOptions()
    x = prepare_loop(ARM, LOOP, tracker.points)
    fitted = _fitted()
    polished, summary = polish_coefficients(ARM, x, fitted, tracker=tracker)
    assert summary["accepted"], summary
    assert polished.ok
    # the fit of eq. (24) is not the shortest loop of its family: the polish finds one at least 0.1 deg shorter
    assert polished.length_deg <= fitted.length_deg - 0.1
    assert summary["polished_length_deg"] == pytest.approx(polished.length_deg, abs=1e-12)
    assert summary["fitted_length_deg"] == pytest.approx(fitted.length_deg, abs=1e-12)
    assert polished.closure_deg <= 1e-8
    assert polished.track.max_tracking_error <= 1e-9
    np.testing.assert_allclose(polished.q_init, fitted.q_init, atol=0)  # the entry is kept
    assert not np.allclose(polished.augmentation.coefficients, fitted.augmentation.coefficients)
    # the loop is the level set of the polished k_add through the entry, and its length is eq. (38) of its path
    k = polished.augmentation(polished.path)
    assert np.max(np.abs(k - k[0])) <= 1e-8
    chords = np.linalg.norm(np.diff(polished.path, axis=0), axis=-1).sum()
    assert chords == pytest.approx(polished.length, rel=1e-12)
    assert polished.iterations == fitted.iterations + 1
    assert polished.history[-1].length == pytest.approx(polished.length, rel=1e-12)
    assert np.isfinite(polished.history[-1].criterion)
    assert "polished" in polished.stop_reason


def test_polished_loop_that_breaks_a_constraint_is_not_taken() -> None:
    tracker = TrackerOptions()
    x = prepare_loop(ARM, LOOP, tracker.points)
    fitted = _fitted()
    # limits that the entry meets but the loop (fitted or polished) leaves: joint 1 within 1 deg of the entry
    q1 = fitted.q_init[0]
    one = np.deg2rad(1.0)
    limits = JointLimits.of(ARM, lower=[q1 - one, -np.pi, -np.pi], upper=[q1 + one, np.pi, np.pi])
    result, summary = polish_coefficients(ARM, x, fitted, tracker=tracker, constraints=(limits,))
    assert result is fitted
    assert not summary["accepted"]
    assert "joint_limit" in summary["why"]


def test_polish_needs_the_length_objective() -> None:
    with pytest.raises(InvalidArgumentError) as exc:
        search(ARM, LOOP, samples=5, polish=True, objective="cycle-time")
    assert exc.value.argument == "polish"


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"polish_family": "diagonal-quadratic"}, "only together with polish"),
        ({"polish": True, "polish_family": "cubic"}, "unknown family"),
        ({"polish": True, "polish_family": "quadratic", "family": "all"}, "'linear'"),
    ],
)
def test_polish_family_is_checked_first(kwargs: dict, words: str) -> None:
    with pytest.raises(InvalidArgumentError) as exc:
        search(ARM, LOOP, samples=5, **kwargs)
    assert exc.value.argument == "polish_family"
    assert words in exc.value.message


def test_linear_loop_written_in_a_richer_family_starts_from_the_same_loop() -> None:
    """The start of a polish in another family: the linear function with zero non-linear coefficients traces the
    same loop in every family (tracked by the numpy engine, the linear one by the compiled kernel)."""
    from repik.augmentation import Augmentation
    from repik.families import FAMILIES
    from repik.tracking.trackers import run_tracker

    tracker = TrackerOptions()
    x = prepare_loop(ARM, LOOP, tracker.points)
    fitted = _fitted()
    p = fitted.augmentation.coefficients
    for name, cls in FAMILIES.items():
        fam = cls()
        start = np.zeros((1, fam.n_features(3)))
        start[:, :3] = p
        np.testing.assert_allclose(fam.gradient(start, fitted.path), fitted.augmentation.gradient(fitted.path))
        tr = run_tracker(ARM, x, fitted.q_init, Augmentation(fam, start), tracker)
        assert tr.status == "ok", name
        np.testing.assert_allclose(tr.path, fitted.path, atol=1e-9, err_msg=name)


def test_cli_polish_json_and_bad_combination(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["search", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--samples", "20", "--refine", "0"]
    code = main([*args, "--polish", "--json"])
    out, _ = capsys.readouterr()
    assert code == 0
    data = json.loads(out)
    p = data["polish"]
    assert p["accepted"]
    assert p["polished_length_deg"] < p["fitted_length_deg"]
    assert data["best"]["length_deg"] == pytest.approx(p["polished_length_deg"], abs=1e-12)
    assert data["best"]["closure_deg"] <= 1e-8
    code = main([*args, "--polish", "--objective", "cycle-time"])
    _, err = capsys.readouterr()
    assert code == 2
    assert err.strip().startswith("repik: error: --polish:")
    assert len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_search_three_links_within_a_tenth_of_a_degree_of_the_optimum() -> None:
    """The paper's 3-link arm: the shortest closed loop is 238.079 deg (``repik optimal``). The search's fit
    alone gives 238.487 (linear) or 238.217 (diagonal-quadratic); polished in the diagonal-quadratic family it
    comes within 0.04 deg of the optimum (about 10 s; ``family="diagonal-quadratic"`` gets 238.117 in about 30 s)."""
    result = search(ARM, LOOP, polish=True, polish_family="diagonal-quadratic")
    assert result.polish is not None and result.polish["accepted"]
    assert result.best is not None and result.best.ok
    assert result.best.length_deg <= 238.2
    assert result.polish["fitted_length_deg"] > 238.4  # the linear fit: the polish is what gets it there
    assert result.best.closure_deg <= 1e-8
    assert result.best.family == "diagonal-quadratic"
