"""Constraints in the runs: entries outside the limits refused, loops that leave them or collide get their
status and reason, clearances on the results, the search's counts by reason, the CLI options."""

from __future__ import annotations

import json

import numpy as np
import pytest

from repik import Circle, InvalidArgumentError, PlanarArm, UrdfArm, packaged_urdf, solve, solve_many, track_pinv
from repik.cli import main
from repik.constraints import Circle as Disc
from repik.constraints import JointLimits, Obstacles, SelfCollision
from repik.constraints.planar import circle_distances
from repik.entry import search
from repik.status import Status
from repik.tracking import track_drift_compensated

LOOP = Circle((1.5, 0.5), 0.5)
Q0 = np.deg2rad([-0.5, -28.4, 111.7])  # on x(0) of LOOP; its pinv loop spans q3 in [110.1, 165.3] deg


def _arm(upper3_deg: float = 180.0) -> PlanarArm:
    upper = (np.pi, np.pi, np.deg2rad(upper3_deg))
    return PlanarArm((1.0, 1.0, 1.0), joint_limits=((-np.pi,) * 3, upper))


def test_statuses_in_the_enum():
    assert Status("joint_limit") is Status.JOINT_LIMIT
    assert Status.SELF_COLLISION == "self_collision" and Status.COLLISION == "collision"


def test_loop_leaving_the_limits_gets_joint_limit_with_where():
    free = track_pinv(_arm(), LOOP, Q0)
    assert free.status == "ok"
    arm = _arm(150.0)
    res = track_pinv(arm, LOOP, Q0)
    q3 = free.path[:, 2]
    first = int(np.argmax(q3 > np.deg2rad(150.0)))
    assert res.status == Status.JOINT_LIMIT and res.failed_sample == first
    assert "joint 3" in res.reason and f"s = {first / 360:.4f}" in res.reason
    assert f"by {np.rad2deg(q3.max()) - 150.0:.2f} deg" in res.reason
    assert np.isfinite(res.length) and np.allclose(res.path, free.path)  # the loop itself is kept


def test_entry_outside_the_limits_is_an_error_naming_q_init_and_the_joint():
    arm = _arm(100.0)
    for run in (
        lambda: track_pinv(arm, LOOP, Q0),
        lambda: solve(arm, LOOP, Q0, max_iterations=1),
        lambda: track_drift_compensated(arm, LOOP, Q0),
    ):
        with pytest.raises(InvalidArgumentError) as e:
            run()
        assert e.value.argument == "q_init" and "joint 3" in e.value.message
    panda = UrdfArm(packaged_urdf("panda"), "panda_link8")
    q = np.array([0, -0.3, 0, 0.05, 0, 2.0, 0.8])  # panda_joint4 above its upper limit, -4 deg
    with pytest.raises(InvalidArgumentError) as e:
        track_pinv(panda, np.repeat(panda.fk(q)[None], 5, axis=0), q)
    assert e.value.argument == "q_init" and "panda_joint4" in e.value.message


def test_user_limits_replace_the_robots_in_a_run():
    loose = JointLimits.of(_arm(100.0), upper=[np.pi, np.pi, np.pi])
    assert track_pinv(_arm(100.0), LOOP, Q0, constraints=[loose]).status == "ok"


def test_solve_many_statuses_per_entry_and_solve_agrees():
    arm = _arm(150.0)
    q = np.stack([Q0, np.deg2rad([-33.0, 36.3, 77.3])])
    many = solve_many(arm, LOOP, q, max_iterations=3)
    one = solve(arm, LOOP, many.q_init[0], max_iterations=3)
    assert many.status[0] == one.status
    assert str(many.track.reason[0]) == one.reason
    for i in range(2):
        lim = JointLimits.of(arm).check(many.track.path[i])
        assert (many.status[i] == "joint_limit") == (lim.status == "joint_limit" and many[i].track.closure < 1e-6)


def test_self_collision_and_clearance_on_results():
    arm = PlanarArm((1.0, 1.0, 1.0))
    disc = Disc((0.2, 1.2), 0.15, name="ball")
    res = track_pinv(arm, LOOP, Q0, constraints=[SelfCollision(arm), Obstacles(arm, [disc])])
    d = circle_distances(arm.joint_positions(res.path), [disc.center], [disc.radius])
    seg = SelfCollision(arm).check(res.path).min_clearance
    assert res.status == "ok" and res.min_clearance_m == pytest.approx(min(d.min(), seg), abs=1e-12)
    assert res.min_obstacle_clearance_m == pytest.approx(d.min(), abs=1e-12) and res.min_self_clearance_m == seg
    assert res.obstacle_clearance_bodies[1] == "ball" and res.self_clearance_bodies == ("link 1", "link 3")
    elbow = arm.joint_positions(res.path[180])[3]  # the tip half-way round the loop, x(0.5)
    res = track_pinv(arm, LOOP, Q0, constraints=[Obstacles(arm, [Disc(elbow, 0.05, name="ball")])])
    assert res.status == Status.COLLISION and "ball" in res.reason and 0 < res.failed_sample <= 180
    assert res.min_clearance_m == pytest.approx(-0.05, abs=1e-12)


def test_no_geometry_is_said_on_the_result():
    panda = UrdfArm(packaged_urdf("panda"), "panda_link8")
    q = np.array([0, -0.3, 0, -2.2, 0, 2.0, 0.8])
    res = track_pinv(panda, np.repeat(panda.fk(q)[None], 5, axis=0), q, constraints=[SelfCollision(panda)])
    assert res.status == "ok" and "self-collision not checked" in res.unchecked and np.isnan(res.min_clearance_m)


def test_search_counts_add_up_and_name_the_reason():
    arm = _arm(150.0)
    res = search(arm, LOOP, samples=30, seed=1, refine=0, max_iterations=2)
    assert res.passed + sum(res.rejected.values()) == res.generated == 30
    assert res.rejected.get("joint_limit", 0) > 0
    tight = PlanarArm((1.0, 1.0, 1.0), joint_limits=((-0.2,) * 3, (0.2,) * 3))
    res = search(tight, LOOP, samples=10, seed=0, refine=0, max_iterations=1)
    assert res.passed == 0 and res.passed + sum(res.rejected.values()) == res.generated
    assert res.message.startswith("all 10 candidates") or "none of the 10" in res.message
    assert "joint limits" in res.message and "most often joint" in res.message


def test_search_all_leave_along_the_loop():
    arm = _arm(112.0)  # entries with q3 < 112 deg exist, every loop goes above
    entries = np.stack([Q0, Q0 + [0.0, 0.0, 0.0]])
    res = search(arm, LOOP, entries=entries[:1], refine=0, max_iterations=1)
    assert res.passed == 0 and res.rejected == {"joint_limit": 1}
    assert res.message == "all 1 candidates left the joint limits (most often joint 3)"


# -- CLI -------------------------------------------------------------------------------------------------
def test_cli_obstacle_errors_name_the_option(tmp_path, capsys):
    bad = tmp_path / "obs.toml"
    bad.write_text("[[sphere]]\ncentre = [0, 0, 0]\nradius = 1\n")
    base = ["solve", "--urdf", "panda", "--tip", "panda_link8", "--circle3d", "0.37,0,0.52,0,0,1,0.1"]
    base += ["--q-init", "0,-17.19,0,-126.05,0,114.59,44.69"]
    assert main([*base, "--obstacles", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--obstacles" in err and "'centre'" in err
    assert main([*base, "--srdf", str(tmp_path / "none.srdf")]) == 2
    assert "--srdf" in capsys.readouterr().err
    assert main(["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.5", "--q-init", "0,0,0", "--srdf", "x"]) == 2
    assert "--srdf" in capsys.readouterr().err
    assert main([*base, "--collision-shapes", "spheres"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--collision-shapes" in err and "spheres" in err
    planar = ["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.5", "--q-init", "0,0,0"]
    assert main([*planar, "--collision-shapes", "capsules"]) == 2
    assert "--collision-shapes" in capsys.readouterr().err


def test_cli_q_init_outside_the_limits(capsys):
    q_deg = np.array([0, -17.19, 0, 3, 0, 114.59, 44.69])  # panda_joint4 above its upper limit, -4 deg
    x0 = UrdfArm(packaged_urdf("panda"), "panda_link8").fk(np.deg2rad(q_deg))
    circle = ",".join(f"{v:.9f}" for v in (x0[0] - 0.1, x0[1], x0[2], 0, 0, 1, 0.1))  # x(0) = k(q)
    args = ["solve", "--urdf", "panda", "--tip", "panda_link8", "--circle3d", circle]
    assert main([*args, "--q-init", ",".join(map(str, q_deg))]) == 2
    err = capsys.readouterr().err
    assert "--q-init" in err and "panda_joint4" in err


def test_cli_json_carries_clearance_and_unchecked(tmp_path, capsys):
    obs = tmp_path / "obs.toml"
    obs.write_text("[[circle]]\ncenter = [0.2, 1.2]\nradius = 0.15\n")
    code = main(["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.5", "--q-init", "-0.5,-28.4,111.7"]
                + ["--method", "pinv", "--obstacles", str(obs), "--json"])  # fmt: skip
    payload = json.loads(capsys.readouterr().out)
    assert code == 0 and payload["status"] == "ok" and 0 < payload["min_obstacle_clearance_m"] < 1.5
    assert payload["obstacle_clearance_bodies"][1] == "circle 1" and payload["min_self_clearance_m"] > 0
    code = main(["search", "--arm", "1,1,1", "--circle", "1.5,0.5,0.5", "--samples", "12", "--refine", "0"]
                + ["--max-iterations", "1", "--obstacles", str(obs), "--json"])  # fmt: skip
    payload = json.loads(capsys.readouterr().out)
    assert payload["passed"] + sum(payload["rejected"].values()) == payload["generated"] == 12
    assert "message" in payload and "min_obstacle_clearance_m" in payload and "min_self_clearance_m" in payload


def test_optimal_loop_keeps_the_loop_inside_the_limits():
    from repik import optimal_loop

    free = optimal_loop(PlanarArm((1.0, 1.0, 1.0)), LOOP, points=120, starts=Q0)
    top = float(free.path[:, 2].max())
    assert free.ok and top > np.deg2rad(110.0)  # the unconstrained optimum goes up to 113 deg on joint 3
    upper = top - np.deg2rad(5.0)
    arm = PlanarArm((1.0, 1.0, 1.0), joint_limits=((-np.pi, -np.pi, 0.0), (np.pi, np.pi, upper)))
    res = optimal_loop(arm, LOOP, points=120, search_entries=32)
    assert res.ok and res.within_joint_limits
    assert res.path[:, 2].max() <= upper and res.path[:, 2].max() > upper - 1e-4  # on the bound, from inside
    assert res.length > free.length  # the bound costs length
    assert any(r.status == Status.JOINT_LIMIT for r in res.starts)  # starts that left the limits were dropped
    none = optimal_loop(arm, LOOP, points=60, starts=Q0)  # Q0 has q3 = 111.7 deg, above the bound
    assert none.status == Status.JOINT_LIMIT and "outside the joint limits" in none.reason


# -- studies ---------------------------------------------------------------------------------------------
STUDY = """
[[arms]]
links = [1, 1, 1]
[[loops]]
circle = { center = [1.5, 0.5], radius = 0.5 }
[entries]
samples = 12
[method]
families = ["linear"]
max_iterations = 2
"""


def test_study_obstacles_reach_the_rows():
    from repik.studies import parse_study
    from repik.studies.compute import compute_chunk

    plain = parse_study(STUDY)
    with_obstacle = parse_study(STUDY + '[[obstacles.circle]]\nname = "ball"\ncenter = [1.0, 1.0]\nradius = 0.4\n')
    assert with_obstacle.cells[0].obstacles[0].name == "ball" and plain.cells[0].obstacles == ()
    assert with_obstacle.cells[0].key != plain.cells[0].key and "obstacles" not in plain.canonical
    chunk = with_obstacle.plan().chunks[0]
    text = " ".join(str(v) for row in compute_chunk(chunk).rows for v in row)
    assert "ball" in text  # an entry or a loop met the obstacle, and its row says so
    with pytest.raises(InvalidArgumentError) as e:
        parse_study(STUDY + "[[obstacles.circle]]\ncentre = [1.0, 1.0]\nradius = 0.4\n")
    assert e.value.argument == "obstacles" and "'centre'" in e.value.message
