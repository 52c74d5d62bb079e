"""Task-space loops: the circle of eq. (41), ellipses, closed polylines by arc length, CSV input."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError
from repik.loops import Circle, Ellipse, Loop, Polyline, sample_loop

S_VALUES = st.lists(st.floats(0.0, 1.0, allow_nan=False), min_size=1, max_size=20)


def shoelace(points: np.ndarray) -> float:
    """Signed area of a closed polygon (positive when counter-clockwise)."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


# -- circle, eq. (41) ----------------------------------------------------------------------------------
@settings(max_examples=40)
@given(
    cx=st.floats(-5, 5),
    cy=st.floats(-5, 5),
    radius=st.floats(0.01, 5),
    s=S_VALUES,
)
def test_circle_is_eq41(cx: float, cy: float, radius: float, s: list[float]) -> None:
    loop = Circle((cx, cy), radius)
    x = loop(np.array(s))
    expected = np.stack([[cx + radius * math.cos(2 * math.pi * v), cy + radius * math.sin(2 * math.pi * v)] for v in s])
    np.testing.assert_allclose(x, expected, rtol=0, atol=1e-13)


def test_circle_starts_at_angle_zero_and_runs_counter_clockwise() -> None:
    loop = Circle((1.5, 0.5), 0.9)
    assert isinstance(loop, Loop)
    assert loop.dim == 2
    np.testing.assert_allclose(loop(0.0), [2.4, 0.5], atol=1e-15)
    np.testing.assert_allclose(loop(0.25), [1.5, 1.4], atol=1e-15)
    np.testing.assert_allclose(loop(0.5), [0.6, 0.5], atol=1e-15)
    np.testing.assert_allclose(loop(1.0), loop(0.0), atol=1e-15)
    pts = loop(np.linspace(0, 1, 721)[:-1])
    assert shoelace(pts) == pytest.approx(math.pi * 0.81, rel=1e-4)  # positive: counter-clockwise


def test_circle_batch_shape_and_orientation() -> None:
    loop = Circle((0.0, 1.0), 2.0, orientation=0.3)
    assert loop.dim == 3
    s = np.linspace(0, 1, 12).reshape(3, 4)
    x = loop(s)
    assert x.shape == (3, 4, 3)
    np.testing.assert_array_equal(x[..., 2], np.full((3, 4), 0.3))
    np.testing.assert_allclose(x[..., :2], Circle((0.0, 1.0), 2.0)(s), atol=0)


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"center": (0.0, 0.0), "radius": 0.0}, "radius"),
        ({"center": (0.0, 0.0), "radius": -1.0}, "radius"),
        ({"center": (0.0, 0.0), "radius": float("nan")}, "radius"),
        ({"center": (0.0, 0.0, 1.0), "radius": 1.0}, "center"),
        ({"center": (0.0, float("nan")), "radius": 1.0}, "center"),
        ({"center": (0.0, 0.0), "radius": 1.0, "orientation": float("inf")}, "orientation"),
    ],
)
def test_bad_circle_names_the_argument(kwargs: dict[str, object], argument: str) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        Circle(**kwargs)  # type: ignore[arg-type]
    assert info.value.argument == argument


# -- ellipse ---------------------------------------------------------------------------------------------
@settings(max_examples=30)
@given(
    a=st.floats(0.1, 3),
    b=st.floats(0.1, 3),
    angle=st.floats(-math.pi, math.pi),
    s=S_VALUES,
)
def test_ellipse_points_satisfy_its_equation(a: float, b: float, angle: float, s: list[float]) -> None:
    c = np.array([1.0, -0.5])
    loop = Ellipse(tuple(c), (a, b), angle=angle)  # type: ignore[arg-type]
    x = loop(np.array(s)) - c
    rot = np.array([[math.cos(angle), math.sin(angle)], [-math.sin(angle), math.cos(angle)]])
    u, v = (x @ rot.T).T  # coordinates in the ellipse's own axes
    np.testing.assert_allclose((u / a) ** 2 + (v / b) ** 2, 1.0, atol=1e-12)
    # s = 0 at the end of the a axis, x(1) = x(0)
    np.testing.assert_allclose(loop(0.0), c + a * np.array([math.cos(angle), math.sin(angle)]), atol=1e-14)
    np.testing.assert_allclose(loop(1.0), loop(0.0), atol=1e-13)


def test_ellipse_runs_counter_clockwise_and_circle_is_a_special_case() -> None:
    loop = Ellipse((0.0, 0.0), (2.0, 0.5), angle=0.7)
    pts = loop(np.linspace(0, 1, 2001)[:-1])
    assert shoelace(pts) == pytest.approx(math.pi * 2.0 * 0.5, rel=1e-5)
    s = np.linspace(0, 1, 17)
    np.testing.assert_allclose(Ellipse((1.0, 2.0), (0.7, 0.7))(s), Circle((1.0, 2.0), 0.7)(s), atol=1e-15)
    with pytest.raises(InvalidArgumentError) as info:
        Ellipse((0.0, 0.0), (1.0, 0.0))
    assert info.value.argument == "semi_axes"


# -- polyline by normalised arc length ---------------------------------------------------------------------
@st.composite
def convex_polygons(draw: st.DrawFn) -> np.ndarray:
    """Vertices of a convex polygon, counter-clockwise: points on a circle at sorted, distinct angles."""
    k = draw(st.integers(3, 9))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi), min_size=k, max_size=k)))
    gaps = np.diff(np.r_[angles, angles[0] + 2 * math.pi])
    assume(gaps.min() > 0.05 and gaps.max() < math.pi - 0.05)
    radius = draw(st.floats(0.2, 3))
    center = np.array([draw(st.floats(-2, 2)), draw(st.floats(-2, 2))])
    return center + radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def arc_position(point: np.ndarray, vertices: np.ndarray) -> float:
    """Arc length from the first vertex to ``point`` along the closed polygon (``point`` lies on it)."""
    closed = np.vstack([vertices, vertices[:1]])
    best, arc, done = np.inf, 0.0, 0.0
    for a, b in itertools.pairwise(closed):
        seg = b - a
        t = float(np.clip(np.dot(point - a, seg) / np.dot(seg, seg), 0.0, 1.0))
        dist = float(np.linalg.norm(a + t * seg - point))
        if dist < best:
            best, arc = dist, done + t * float(np.linalg.norm(seg))
        done += float(np.linalg.norm(seg))
    assert best < 1e-9, "the sample is not on the polygon"
    return arc


@settings(max_examples=30)
@given(convex_polygons(), st.integers(7, 60))
def test_polyline_equal_steps_in_s_are_equal_arc_steps(vertices: np.ndarray, steps: int) -> None:
    loop = Polyline(vertices)
    perimeter = float(np.sum(np.linalg.norm(np.diff(np.vstack([vertices, vertices[:1]]), axis=0), axis=1)))
    assert loop.perimeter == pytest.approx(perimeter, rel=1e-12)
    x = loop(np.linspace(0.0, 1.0, steps + 1))
    arcs = np.array([arc_position(p, vertices) for p in x[:-1]])
    np.testing.assert_allclose(np.diff(arcs), perimeter / steps, rtol=0, atol=1e-9 * perimeter)
    # closes back to the first waypoint, exactly
    np.testing.assert_array_equal(x[-1], vertices[0])
    np.testing.assert_array_equal(x[0], vertices[0])


@settings(max_examples=30)
@given(convex_polygons())
def test_polyline_reaches_each_waypoint_at_its_arc_length(vertices: np.ndarray) -> None:
    loop = Polyline(vertices)
    seg = np.linalg.norm(np.diff(np.vstack([vertices, vertices[:1]]), axis=0), axis=1)
    knots = np.r_[0.0, np.cumsum(seg)][:-1] / seg.sum()
    np.testing.assert_allclose(loop(knots), vertices, atol=1e-12)
    # explicitly closed waypoints give the same loop
    s = np.linspace(0, 1, 37)
    np.testing.assert_allclose(Polyline(np.vstack([vertices, vertices[:1]]))(s), loop(s), atol=1e-15)


def test_polyline_batch_shape_and_periodicity() -> None:
    loop = Polyline(np.array([[2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 0.0]]))
    assert loop.dim == 2
    s = np.array([[0.0, 0.125], [0.5, 1.0]])
    np.testing.assert_allclose(loop(s), [[[2.0, 0.0], [2.0, 0.5]], [[1.0, 1.0], [2.0, 0.0]]], atol=1e-15)


def test_polyline_orientation_takes_the_short_way_round() -> None:
    square = np.array([[2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    loop = Polyline(square, np.deg2rad([170.0, -170.0, -170.0, 170.0]))
    assert loop.dim == 3
    mid = loop(0.125)  # halfway along the first side: between 170 and -170 deg, through 180
    assert math.cos(mid[2]) == pytest.approx(-1.0, abs=1e-12)
    x = loop(np.linspace(0, 1, 101))
    assert np.all(np.cos(x[:, 2]) <= math.cos(np.deg2rad(170.0)) + 1e-12)
    assert math.cos(x[-1, 2] - x[0, 2]) == pytest.approx(1.0)


# -- CSV ---------------------------------------------------------------------------------------------------
SQUARE = [(2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 0.0)]


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_from_csv_with_and_without_header(tmp_path: Path) -> None:
    body = "\n".join(f"{x},{y}" for x, y in SQUARE) + "\n"
    plain = Polyline.from_csv(write(tmp_path, "plain.csv", body))
    header = Polyline.from_csv(write(tmp_path, "header.csv", "x,y\n" + body))
    swapped = Polyline.from_csv(write(tmp_path, "swapped.csv", "y,x\n" + "\n".join(f"{y},{x}" for x, y in SQUARE)))
    s = np.linspace(0, 1, 41)
    direct = Polyline(np.array(SQUARE))(s)
    for loop in (plain, header, swapped):
        assert loop.dim == 2
        np.testing.assert_allclose(loop(s), direct, atol=1e-15)
        np.testing.assert_array_equal(loop(0.0), SQUARE[0])


def test_from_csv_orientation_column(tmp_path: Path) -> None:
    text = "x,y,orientation_deg\n" + "\n".join(f"{x},{y},{10 * i}" for i, (x, y) in enumerate(SQUARE))
    loop = Polyline.from_csv(write(tmp_path, "pose.csv", text))
    assert loop.dim == 3
    np.testing.assert_allclose(loop(0.0), [2.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(loop(0.25), [2.0, 1.0, np.deg2rad(10.0)], atol=1e-15)
    no_header = Polyline.from_csv(
        write(tmp_path, "pose2.csv", "\n".join(f"{x},{y},{10 * i}" for i, (x, y) in enumerate(SQUARE)))
    )
    np.testing.assert_allclose(no_header(np.linspace(0, 1, 9)), loop(np.linspace(0, 1, 9)), atol=1e-15)


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("non_numeric.csv", "2,0\n2,one\n1,1\n"),
        ("missing_column.csv", "x,z\n2,0\n2,1\n1,1\n"),
        ("one_column.csv", "2\n2\n1\n"),
        ("ragged.csv", "2,0\n2,1,3\n1,1\n"),
        ("empty.csv", "\n\n"),
        ("two_rows.csv", "x,y\n2,0\n2,1\n"),
        ("two_rows_no_header.csv", "2,0\n2,1\n"),
        ("nan.csv", "2,0\n2,nan\n1,1\n"),
        ("repeated_row.csv", "2,0\n2,1\n2,1\n1,1\n"),
    ],
)
def test_bad_csv_names_loop_csv(tmp_path: Path, name: str, text: str) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        Polyline.from_csv(write(tmp_path, name, text))
    assert info.value.argument == "loop_csv", str(info.value)


def test_missing_csv_names_loop_csv(tmp_path: Path) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        Polyline.from_csv(tmp_path / "nowhere.csv")
    assert info.value.argument == "loop_csv"
    assert "nowhere.csv" in str(info.value)


def test_bad_waypoints() -> None:
    with pytest.raises(InvalidArgumentError) as info:
        Polyline(np.array([[0.0, 0.0], [1.0, 0.0]]))
    assert info.value.argument == "waypoints"
    with pytest.raises(InvalidArgumentError) as info:
        Polyline(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    assert info.value.argument == "waypoints"
    with pytest.raises(InvalidArgumentError) as info:
        Polyline(np.array(SQUARE), np.zeros(2))
    assert info.value.argument == "orientations"


# -- sampling ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "loop",
    [
        Circle((1.5, 0.5), 0.9),
        Circle((0.3, -0.2), 1.7, orientation=0.4),
        Ellipse((0.0, 0.0), (2.0, 0.5), angle=0.3),
        Polyline(np.array(SQUARE)),
    ],
    ids=["circle", "circle-pose", "ellipse", "polyline"],
)
@pytest.mark.parametrize("points", [3, 90, 360, 361])
def test_sample_loop_last_is_exactly_the_first(loop: Loop, points: int) -> None:
    x = sample_loop(loop, points)
    assert x.shape == (points + 1, loop.dim)
    np.testing.assert_array_equal(x[-1], x[0])
    np.testing.assert_allclose(x[:-1], loop(np.arange(points) / points), atol=1e-14)


@pytest.mark.parametrize("points", [0, 2, -5, 2.5, True])
def test_sample_loop_bad_points(points: object) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        sample_loop(Circle((0.0, 0.0), 1.0), points)  # type: ignore[arg-type]
    assert info.value.argument == "points"
