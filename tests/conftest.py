"""Shared test settings and the paper's data (Dulęba & Karcz-Dulęba 2017, tables 1 and 2).

Hypothesis runs derandomized (the examples are a function of the test alone), without deadlines: the suite
is deterministic. The paper's tables are fixtures so that tests parametrize over row indices.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "repik",
    derandomize=True,
    deadline=None,
    max_examples=100,  # hypothesis's own default: tests that need fewer say so
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("repik")


@pytest.fixture(scope="session")
def panda_files() -> tuple[Path, Path, Path]:
    """example-robot-data's Panda: its URDF, its SRDF and the share folder the package installs; a test that asks
    for it skips, saying why, where example-robot-data is not installed."""
    from repik.errors import InvalidArgumentError
    from repik.robots.geometry import example_robot_data

    try:
        return example_robot_data("panda")
    except InvalidArgumentError as exc:
        pytest.skip(f"example-robot-data's Panda not available: {exc.message}")


@pytest.fixture(autouse=True, scope="session")
def _no_compile_notice() -> None:
    """The one-line notice of a first compile (stderr, once a process) is for users; in the test processes a
    kernel compiled by whichever test calls it first would add it to that test's output. Its own tests run
    repik in fresh processes (tests/test_kernel_cache.py), which this does not reach."""
    from repik import _kernel_cache

    _kernel_cache._SAID[0] = True

#: Table 1 (third simulation; centre (1.5, 0.5), R = 0.9, the radius that reproduces the tables: the paper's
#: printed one is a misprint): (n, q_init in degrees, printed length)
TABLE1_ROWS: list[tuple[int, tuple[float, ...], float]] = [
    (3, (51.0, -34.0, -52.0), 238.0),
    (3, (-33.8, 86.7, -37.9), 338.0),
    (4, (72.0, -23.0, -69.0, -40.0), 170.0),
    (4, (94.9, -151.8, 77.0, -20.0), 290.0),
    (5, (-106.0, 92.0, 14.0, 45.0, 45.0), 139.0),
    (5, (45.0, -112.0, -159.0, -135.0, 0.0), 309.0),
]
TABLE1_IDS = [f"n{n}-{'shortest' if i % 2 == 0 else 'longest'}" for i, (n, _, _) in enumerate(TABLE1_ROWS)]


@pytest.fixture(scope="session")
def table1_rows() -> list[tuple[int, tuple[float, ...], float]]:
    """The six rows of Table 1: ``(n, q_init_deg, length_deg)``."""
    return list(TABLE1_ROWS)


@pytest.fixture(scope="session")
def table2_n3() -> dict[str, object]:
    """Table 2, n = 3: pseudo-inverse loop from (51.3, -34.3, -52) to (56, -45.2, -41.7), length 238.1 deg."""
    return {"q_init_deg": (51.3, -34.3, -52.0), "q_end_deg": (56.0, -45.2, -41.7), "length_deg": 238.1}


@pytest.fixture(scope="session")
def paper_circle_args() -> tuple[tuple[float, float], float]:
    """Centre and radius of the circle of Tables 1 and 2 (R = 0.9 reproduces them; the paper's printed radius is
    a misprint)."""
    return (1.5, 0.5), 0.9


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20170402)


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """A test that takes ``table1_row`` runs once per row of Table 1."""
    if "table1_row" in metafunc.fixturenames:
        metafunc.parametrize("table1_row", TABLE1_ROWS, ids=TABLE1_IDS)
