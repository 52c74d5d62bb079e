"""The optimum when the start leaves the joint limits: pushed inside, or a clear status; the first-run notice."""

from __future__ import annotations

import numpy as np
import pytest

from repik._kernel_cache import announce_compile, is_cached
from repik.loops import Circle, Circle3D
from repik.optimal import optimal_loop
from repik.optimal.starts import PUSH_MARGIN, push_inside
from repik.robots import PlanarArm, UrdfArm
from repik.robots.urdf import packaged_urdf
from repik.status import Status
from repik.tracking.trackers import track_pinv

LOOP = Circle((1.5, 0.5), 0.9)


def test_push_inside_keeps_every_sample_on_the_loop_and_inside() -> None:
    arm = PlanarArm((1.0,) * 4)
    from repik.entry import random_entries
    from repik.task import prepare_loop

    x = prepare_loop(arm, LOOP, 90)
    q0 = random_entries(arm, x[0], samples=4, seed=0).q[0]
    path = np.asarray(track_pinv(arm, LOOP, q0, points=90).path)
    lower, upper = np.full(4, -np.inf), np.full(4, np.inf)
    lower[1] = path[:, 1].min() + 0.05  # the loop leaves the lower limit of joint 2
    pushed, miss = push_inside(arm, x, path, lower, upper)
    assert miss == 0.0
    assert np.all(pushed[:, 1] >= lower[1] + PUSH_MARGIN - 1e-12)
    np.testing.assert_allclose(arm.fk(pushed), x, atol=1e-10)
    np.testing.assert_array_equal(pushed[0], pushed[-1])


def test_no_loop_inside_says_how_far_outside() -> None:
    upper = 0.05  # the elbow cannot stay this straight along the circle
    arm = PlanarArm((1.0, 1.0, 1.0), joint_limits=((-np.pi, -np.pi, -np.pi), (np.pi, np.pi, upper)))
    res = optimal_loop(arm, LOOP, points=60, search_entries=8)
    if res.ok:  # a loop was found inside: then it keeps them
        assert res.within_joint_limits
        return
    assert res.status in (Status.JOINT_LIMIT, Status.NO_START)
    assert "deg" in res.reason


@pytest.mark.slow
def test_panda_entry_near_its_limit_gives_a_loop_inside() -> None:
    """Joint 1 at 160 deg (limit 166): the section-4 loop leaves the limit; the optimum is found inside."""
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    q = np.deg2rad([160.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    T = arm.frame_pose(q)
    loop = Circle3D(center=tuple(T[:3, 3] - np.array([0.1, 0.0, 0.0])), normal=(0.0, 0.0, 1.0), radius=0.1)
    res = optimal_loop(arm, loop, starts=q, search_entries=0, points=120)
    assert res.ok and res.within_joint_limits
    assert all(r.status != "skipped" for r in res.starts)  # every start given is used
    assert any("pushed inside" in r.label for r in res.starts)


class _Fake:
    """Stands for a numba dispatcher: its cache index file is ``path``."""

    def __init__(self, path: str) -> None:
        from types import SimpleNamespace

        self._cache = SimpleNamespace(_cache_file=SimpleNamespace(_index_path=path))
        self.py_func = self.__init__


def test_a_cold_kernel_is_announced_once(tmp_path, capsys, monkeypatch) -> None:
    import repik._kernel_cache as kc

    monkeypatch.setattr(kc, "_SEEN", set())
    monkeypatch.setattr(kc, "_SAID", [False])
    warm = tmp_path / "warm.nbi"
    warm.write_text("")
    assert is_cached(_Fake(str(warm))) and not is_cached(_Fake(str(tmp_path / "cold.nbi")))
    announce_compile(_Fake(str(warm)))
    assert capsys.readouterr().err == ""
    cold = _Fake(str(tmp_path / "cold.nbi"))
    announce_compile(cold)
    announce_compile(_Fake(str(tmp_path / "other.nbi")))
    err = capsys.readouterr().err
    assert err.count("compiling repik's kernels, once: ~") == 1
