"""Tables 1 and 2 of the paper, through the Python API and through ``repik solve``.

Settings: centre (1.5, 0.5), R = 0.9 (the radius that reproduces the paper's tables; its printed one is a
misprint), 360 equal steps in s, Newton to 1e-10,
length eq. (38) as the sum of chords, region N = 100, delta = 1e-3 deg; printed q_init projected onto x(0).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from repik import SolveResult, solve, track_pinv
from repik.cli import main
from repik.families import FAMILIES
from repik.loops import Circle, sample_loop
from repik.robots import PlanarArm

pytestmark = pytest.mark.slow

LOOP = Circle((1.5, 0.5), 0.9)
#: honest failures of a run: numerical ones, and a loop that crosses itself as a chain of segments (the CLI checks
#: planar self-collision by default; the paper's Table 1 does not)
FAILURES = {
    "no_convergence",
    "singular_jacobian",
    "singular_augmented_jacobian",
    "joint_jump",
    "not_closed",
    "self_collision",
}
NONLINEAR = sorted(set(FAMILIES) - {"linear"})


def cli_json(capsys: pytest.CaptureFixture[str], args: list[str]) -> tuple[int, dict[str, object]]:
    code = main([*args, "--json"])
    out, err = capsys.readouterr()
    assert code in (0, 1), err
    return code, json.loads(out)


def csv(values: tuple[float, ...] | list[float]) -> str:
    return ",".join(str(v) for v in values)


# -- Table 2: pseudo-inverse Newton, eq. (4) -----------------------------------------------------------------
def test_table2_n3_api(table2_n3: dict[str, object]) -> None:
    res = track_pinv(PlanarArm((1.0, 1.0, 1.0)), LOOP, np.deg2rad(table2_n3["q_init_deg"]))  # type: ignore[arg-type]
    assert res.status == "ok"
    assert res.path.shape == (361, 3)
    assert abs(res.length_deg - 238.1) / 238.1 <= 0.01, res.length_deg
    assert np.max(np.abs(np.rad2deg(res.q_end) - table2_n3["q_end_deg"])) <= 1.0, np.rad2deg(res.q_end)  # type: ignore[operator]


def test_table2_n3_cli(capsys: pytest.CaptureFixture[str], table2_n3: dict[str, object]) -> None:
    """The acceptance command, verbatim."""
    args = ["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "51.3,-34.3,-52", "--method", "pinv"]
    code, payload = cli_json(capsys, args)
    assert code == 0
    assert payload["status"] == "ok"
    assert abs(payload["length_deg"] - 238.1) / 238.1 <= 0.01, payload["length_deg"]  # type: ignore[operator]
    np.testing.assert_allclose(payload["q_end_deg"], table2_n3["q_end_deg"], atol=1.0)  # type: ignore[arg-type]
    # the loop does not close: Table 2's q(0) != q(1)
    assert payload["closure_deg"] > 5.0  # type: ignore[operator]


def test_table2_n4_as_in_notes() -> None:
    """n = 4 from (-60.4, 45.4, 55, 40): about 171 deg (paper 170.4), end near (-51.4, 33.7, 53.5, 53.5)."""
    res = track_pinv(PlanarArm((1.0,) * 4), LOOP, np.deg2rad([-60.4, 45.4, 55.0, 40.0]))
    assert res.status == "ok"
    assert abs(res.length_deg - 170.4) / 170.4 <= 0.01, res.length_deg
    assert np.max(np.abs(np.rad2deg(res.q_end) - [-51.4, 33.7, 53.5, 53.5])) <= 1.0, np.rad2deg(res.q_end)


# -- Table 1: augmented Newton, linear family (eq. 25, 27), the algorithm of section 4 ------------------------
def test_table1_api(table1_row: tuple[int, tuple[float, ...], float]) -> None:
    n, q_deg, printed = table1_row
    arm = PlanarArm((1.0,) * n)
    res = solve(arm, LOOP, np.deg2rad(q_deg), family="linear")
    assert isinstance(res, SolveResult)
    assert res.status == "ok", res.reason
    assert res.closure_deg <= 1e-8, res.closure_deg
    assert abs(res.length_deg - printed) / printed <= 0.015, res.length_deg
    assert np.max(np.linalg.norm(arm.fk(res.path) - sample_loop(LOOP, 360), axis=-1)) < 1e-10


def test_table1_cli(capsys: pytest.CaptureFixture[str], table1_row: tuple[int, tuple[float, ...], float]) -> None:
    """The paper's Table 1 applies no self-collision test: its longest loops cross themselves as a chain of
    segments (for n = 4, 5 at a sample, for n = 3 between two samples), which the CLI reports by default; without
    the check they reproduce the printed lengths."""
    n, q_deg, printed = table1_row
    args = ["solve", "--arm", csv([1] * n), "--circle", "1.5,0.5,0.9", "--q-init", csv(q_deg)]
    code, checked = cli_json(capsys, [*args, "--method", "augmented", "--family", "linear"])
    if checked["status"] != "ok":
        assert code == 1 and checked["status"] == "self_collision", checked["reason"]
        why = checked["reason"]
        assert "self-collision" in why and "link" in why and ("cross at s = " in why or "between samples" in why)
    code, payload = cli_json(capsys, [*args, "--method", "augmented", "--family", "linear", "--no-collision-check"])
    assert code == 0
    assert payload["status"] == "ok", payload["reason"]
    assert payload["closure_deg"] <= 1e-8, payload["closure_deg"]  # type: ignore[operator]
    assert abs(payload["length_deg"] - printed) / printed <= 0.015, payload["length_deg"]  # type: ignore[operator]
    assert np.array(payload["coefficients"]).shape == (n - 2, n)


def test_table1_shortest_entries_beat_the_longest(table1_rows: list[tuple[int, tuple[float, ...], float]]) -> None:
    """Table 1's point: the entry configuration matters; the shortest and longest rows keep their order."""
    lengths = {}
    for n, q_deg, _ in table1_rows:
        res = solve(PlanarArm((1.0,) * n), LOOP, np.deg2rad(q_deg), points=90)
        assert isinstance(res, SolveResult) and res.ok
        lengths.setdefault(n, []).append(res.length_deg)
    for n, (shortest, longest) in lengths.items():
        assert shortest < longest - 50.0, (n, shortest, longest)


# -- every family on the Table 1 cases --------------------------------------------------------------------------
def check_honest(status: object, reason: object, closure_deg: object) -> None:
    """A closed loop, or a failure that says where and why."""
    if status == "ok":
        assert closure_deg is not None and closure_deg <= 1e-8, closure_deg  # type: ignore[operator]
    else:
        assert status in FAILURES, status
        assert isinstance(reason, str) and reason, reason


@pytest.mark.parametrize("family", NONLINEAR)
def test_every_family_through_solve(family: str, table1_row: tuple[int, tuple[float, ...], float]) -> None:
    n, q_deg, _ = table1_row
    arm = PlanarArm((1.0,) * n)
    res = solve(arm, LOOP, np.deg2rad(q_deg), family=family)
    assert isinstance(res, SolveResult)
    check_honest(res.status, res.reason, res.closure_deg)
    if res.ok:
        assert np.max(np.linalg.norm(arm.fk(res.path) - sample_loop(LOOP, 360), axis=-1)) < 1e-10
        assert res.augmentation.coefficients.shape == (n - 2, FAMILIES[family]().n_features(n))


@pytest.mark.parametrize("family", NONLINEAR)
def test_every_family_through_the_cli(
    capsys: pytest.CaptureFixture[str], family: str, table1_row: tuple[int, tuple[float, ...], float]
) -> None:
    n, q_deg, _ = table1_row
    args = ["solve", "--arm", csv([1] * n), "--circle", "1.5,0.5,0.9", "--q-init", csv(q_deg), "--family", family]
    code, payload = cli_json(capsys, args)
    assert code == (0 if payload["status"] == "ok" else 1)
    check_honest(payload["status"], payload["reason"], payload["closure_deg"])
    assert payload["family"] == family
