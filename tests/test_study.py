"""The study file: parsing, validation naming the field, cells, entries and chunk keys."""

from __future__ import annotations

import itertools
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError
from repik.limits import memory_limit
from repik.robots import PlanarArm
from repik.studies.parse import load_study, parse_study
from repik.studies.sizes import format_bytes
from repik.studies.spec import stable_hash

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "radius-sweep.toml"

BASE = """
[[arms]]
links = [1, 1, 1]

[[loops]]
circle = { center = [1.5, 0.5], radius = 0.5 }

[entries]
samples = 6
chunk_size = 4

[method]
points = 90
"""


def test_the_example_study() -> None:
    study = load_study(EXAMPLE)
    assert study.name == "radius-sweep"
    assert study.families == ("linear", "diagonal-quadratic")
    assert len(study.cells) == 5 * 2
    radii = [c.loop.radius for c in study.cells]
    assert radii == [r for r in (0.25, 0.5, 0.75, 1.0, 1.25) for _ in range(2)]
    assert [c.family for c in study.cells[:2]] == ["linear", "diagonal-quadratic"]
    assert all(c.arm.links == (1.0,) * 4 and c.points == 360 and c.region_size == 100 for c in study.cells)
    assert len({c.key for c in study.cells}) == 10
    # the two families of a radius form a group and share their entries; radii do not
    assert len({c.group_key for c in study.cells}) == 5
    assert len({c.geometry_key for c in study.cells}) == 5
    assert study.cells[0].entry_seed == study.cells[1].entry_seed != study.cells[2].entry_seed
    assert len(study.hash) == 64


def test_plan_is_deterministic_and_chunks_partition_the_entries() -> None:
    study = parse_study(BASE.replace("samples = 6", "samples = 10"))
    a, b = study.plan(), parse_study(BASE.replace("samples = 6", "samples = 10")).plan()
    assert [c.key for c in a.chunks] == [c.key for c in b.chunks]
    for ca, cb in zip(a.cells, b.cells, strict=True):
        assert np.array_equal(ca.q, cb.q)
    cp = a.cells[0]
    assert cp.generated == 10 and cp.entries == len(cp.q) > 0
    indices = [i for ch in cp.chunks for i in ch.entry_indices]
    assert indices == list(range(cp.entries))
    assert [len(ch) for ch in cp.chunks[:-1]] == [4] * (len(cp.chunks) - 1)
    arm = PlanarArm((1.0, 1.0, 1.0))
    x0 = cp.cell.loop.make()(0.0)
    np.testing.assert_allclose(arm.fk(cp.q), np.broadcast_to(x0, cp.q.shape[:-1] + (2,)), atol=1e-9)
    assert len({c.key for c in a.chunks}) == len(a.chunks)


def test_seed_changes_the_entries_and_the_keys() -> None:
    a = parse_study(BASE).plan()
    b = parse_study(BASE.replace("samples = 6", "samples = 6\nseed = 1")).plan()
    assert not np.array_equal(a.cells[0].q[:3], b.cells[0].q[:3])
    assert a.cells[0].cell.key != b.cells[0].cell.key
    assert parse_study(BASE).hash != parse_study(BASE.replace("samples = 6", "samples = 6\nseed = 1")).hash


def test_families_and_method_settings_share_the_entries_of_a_geometry() -> None:
    text = BASE.replace("points = 90", 'points = [60, 90]\nfamilies = ["linear", "harmonic"]')
    plan = parse_study(text).plan()
    assert len(plan.cells) == 4
    assert len({cp.cell.group_key for cp in plan.cells}) == 2  # one group per points value
    for cp in plan.cells[1:]:
        assert np.array_equal(cp.q, plan.cells[0].q)


@settings(max_examples=25, deadline=None)
@given(
    radii=st.lists(st.sampled_from([0.2, 0.3, 0.4, 0.5, 0.6, 0.7]), min_size=1, max_size=4, unique=True),
    centres=st.lists(st.sampled_from([(1.5, 0.5), (1.2, 0.8), (0.5, 1.5)]), min_size=1, max_size=2, unique=True),
    families=st.lists(
        st.sampled_from(["linear", "diagonal-quadratic", "harmonic"]), min_size=1, max_size=3, unique=True
    ),
    points=st.lists(st.sampled_from([60, 90, 120]), min_size=1, max_size=2, unique=True),
    arms=st.integers(1, 2),
)
def test_cells_are_the_cartesian_product_with_stable_keys(
    radii: list[float], centres: list[tuple[float, float]], families: list[str], points: list[int], arms: int
) -> None:
    def text(rs: list[float]) -> str:
        centre_list = ", ".join(f"[{c[0]}, {c[1]}]" for c in centres)
        arm_tables = "".join(f"[[arms]]\nlinks = {[1] * (3 + k)}\n" for k in range(arms))
        return (
            f"{arm_tables}[[loops]]\ncircle = {{ center = [{centre_list}], radius = {rs} }}\n"
            f"[method]\nfamilies = {families}\npoints = {points}\n".replace("'", '"')
        )

    study = parse_study(text(radii))
    assert len(study.cells) == arms * len(centres) * len(radii) * len(families) * len(points)
    assert [c.index for c in study.cells] == list(range(len(study.cells)))
    keys = {c.key for c in study.cells}
    assert len(keys) == len(study.cells)
    combos = {(c.arm.links, tuple(c.loop.params["center"]), c.loop.radius, c.family, c.points) for c in study.cells}
    assert combos == set(itertools.product([(1.0,) * (3 + k) for k in range(arms)], centres, radii, families, points))
    # a cell's key is its parameters', not its position: reversing the sweep keeps the set of keys
    assert {c.key for c in parse_study(text(radii[::-1])).cells} == keys
    # families of a geometry: one group per (arm, loop, points)
    assert len({c.group_key for c in study.cells}) == len(study.cells) // len(families)


def test_stable_hash_ignores_key_order() -> None:
    assert stable_hash({"a": 1, "b": [1.5, 2]}) == stable_hash({"b": [1.5, 2], "a": 1})
    assert stable_hash({"a": 1}) != stable_hash({"a": 1.5})


def test_ellipse_polyline_and_csv_loops(tmp_path: Path) -> None:
    (tmp_path / "loop.csv").write_text("x,y\n1.2,0.3\n1.6,0.4\n1.5,0.9\n1.1,0.8\n")
    text = BASE.replace(
        "circle = { center = [1.5, 0.5], radius = 0.5 }",
        "ellipse = { center = [1.5, 0.5], semi_axes = [[0.4, 0.2], [0.3, 0.3]], angle_deg = [0, 30] }\n"
        "[[loops]]\npolyline = { waypoints = [[1.2, 0.3], [1.6, 0.4], [1.5, 0.9]] }\n"
        '[[loops]]\npolyline = { csv = "loop.csv" }',
    )
    path = tmp_path / "s.toml"
    path.write_text(text)
    study = load_study(path)
    kinds = [c.loop.kind for c in study.cells]
    assert kinds == ["ellipse"] * 4 + ["polyline"] * 2
    assert study.cells[-1].loop.params["waypoints"] == [[1.2, 0.3], [1.6, 0.4], [1.5, 0.9], [1.1, 0.8]]
    assert study.name == "s"  # from the file name
    plan = study.plan()
    for cp in plan.cells:
        x0 = cp.cell.loop.make()(0.0)
        np.testing.assert_allclose(PlanarArm((1.0,) * 3).fk(cp.q), np.broadcast_to(x0, (cp.entries, 2)), atol=1e-9)


def test_pose_task_needs_and_uses_the_orientation() -> None:
    pose = BASE.replace("links = [1, 1, 1]", 'links = [1, 1, 1, 1]\ntask = "pose"')
    with pytest.raises(InvalidArgumentError) as exc:
        parse_study(pose)
    assert exc.value.argument == "loops[0].circle.orientation_deg"
    study = parse_study(pose.replace("radius = 0.5 }", "radius = 0.5, orientation_deg = [0, 30] }"))
    assert len(study.cells) == 2
    cp = study.plan().cells[1]
    arm = PlanarArm((1.0,) * 4, task="pose")
    err = arm.task_error(cp.cell.loop.make()(0.0), arm.fk(cp.q))
    assert np.max(np.abs(err)) < 1e-9
    # a position-task arm ignores the orientation: the sweep collapses to one cell
    both = BASE.replace("radius = 0.5 }", "radius = 0.5, orientation_deg = [0, 30] }")
    assert len(parse_study(both).cells) == 1


def test_joint_limits_restrict_the_entries() -> None:
    text = BASE.replace("links = [1, 1, 1]", "links = [1, 1, 1]\njoint_limits_deg = [-150, 150]")
    cp = parse_study(text.replace("samples = 6", "samples = 40")).plan().cells[0]
    assert np.all(np.abs(np.rad2deg(cp.q)) <= 150 + 1e-9)
    assert cp.cell.arm.robot().joint_limits is not None


@pytest.mark.parametrize(
    ("edit", "field", "words"),
    [
        (("[method]", "[sweep]\nx = 1\n[method]"), "sweep", "unknown key"),
        (("samples = 6", "sample = 6"), "entries.sample", "unknown key"),
        (("samples = 6", 'samples = "many"'), "entries.samples", "expected an integer"),
        (("samples = 6", "samples = 0"), "entries.samples", "at least 1"),
        (("radius = 0.5", "radius = []"), "loops[0].circle.radius", "empty list"),
        (("radius = 0.5", "radius = [0.5, -1]"), "loops[0].circle.radius[1]", "greater than 0"),
        (("radius = 0.5", 'radius = "big"'), "loops[0].circle.radius", "expected a number"),
        (("radius = 0.5", "radius = 0.5, colour = 1"), "loops[0].circle.colour", "unknown key"),
        (("center = [1.5, 0.5]", "center = [1.5]"), "loops[0].circle.center", "pair"),
        (("radius = 0.5", "radius = 1.8"), "loops[0].circle", "out of reach of arms[0]"),
        (("circle = {", "ellipse = { center = [1, 1], semi_axes = [1, 1] }\ncircle = {"), "loops[0]", "exactly one"),
        (("points = 90", "points = 90.5"), "method.points", "expected an integer"),
        (("points = 90", "points = 90\nfamilies = []"), "method.families", "empty list"),
        (("points = 90", 'points = 90\nfamilies = ["cubic"]'), "method.families[0]", "unknown value"),
        (("points = 90", 'points = 90\nfamilies = "linear"'), "method.families", "expected an array"),
        (("points = 90", 'points = 90\nfamilies = ["linear", "linear"]'), "method.families", "twice"),
        (("links = [1, 1, 1]", "links = [1, 1]"), "arms[0].links", "not redundant"),
        (("links = [1, 1, 1]", "links = [1, 0, 1]"), "arms[0].links[1]", "greater than 0"),
        (("links = [1, 1, 1]", 'links = [1, 1, 1]\ntask = "orbit"'), "arms[0].task", "unknown value"),
        (("[[arms]]", "[arms]"), "arms", "[[arms]]"),
        (("[method]", "[acceptability]\nself_collision = 1\n[method]"), "acceptability.self_collision", "true or"),
        (("[[arms]]", "[study]\nname = 3\n[[arms]]"), "study.name", "string"),
        (("chunk_size = 4", "chunk_size = 0"), "entries.chunk_size", "at least 1"),
        (("samples = 6", 'method = "lattice"'), "entries.method", "unknown value"),
        (("points = 90", "points = 90 = 1"), "STUDY", "not valid TOML"),
    ],
)
def test_a_wrong_field_is_named(edit: tuple[str, str], field: str, words: str) -> None:
    old, new = edit
    assert old in BASE
    with pytest.raises(InvalidArgumentError) as exc:
        parse_study(BASE.replace(old, new, 1))
    assert exc.value.argument == field
    assert words in str(exc.value)
    assert "\n" not in str(exc.value)


def test_missing_sections_are_named() -> None:
    with pytest.raises(InvalidArgumentError) as exc:
        parse_study("[[arms]]\nlinks = [1, 1, 1]\n")
    assert exc.value.argument == "loops"
    with pytest.raises(InvalidArgumentError) as exc:
        parse_study("[[loops]]\ncircle = { center = [1.5, 0.5], radius = 0.5 }\n")
    assert exc.value.argument == "arms"


def test_a_geometry_without_entries_is_named_before_any_work() -> None:
    """A grid too coarse to reach x(0): the plan says which field, and which arm and loop."""
    text = BASE.replace("center = [1.5, 0.5], radius = 0.5", "center = [0.0, 2.7], radius = 0.2").replace(
        "samples = 6", 'method = "grid"\ngrid_step_deg = 170'
    )
    study = parse_study(text)
    with pytest.raises(InvalidArgumentError, match="arms\\[0\\] and loops\\[0\\]") as exc:
        study.plan()
    assert exc.value.argument == "entries.grid_step_deg"


def test_load_study_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace("radius = 0.5", "radius = []"))
    with pytest.raises(InvalidArgumentError, match=r"\(in bad.toml\)") as exc:
        load_study(path)
    assert exc.value.argument == "loops[0].circle.radius"
    with pytest.raises(InvalidArgumentError) as exc:
        load_study(tmp_path / "missing.toml")
    assert exc.value.argument == "STUDY"


# -- sizes: refused before anything is allocated ---------------------------------------------------------------
@pytest.mark.parametrize(
    ("edit", "field", "words"),
    [
        # the paper's grid on a 5-link arm at 1e-4 deg: (3.6e6)^3 points, two branches each
        (("samples = 6", 'method = "grid"\ngrid_step_deg = 0.0001'), "entries.grid_step_deg", "9.33e+19 grid"),
        (("points = 90", "points = 10000000000"), "method.points", "10000000000 steps"),
        (("points = 90", "points = [90, 10000000000]"), "method.points", "10000000000 steps"),
        (("points = 90", "points = 90\nregion_size = 10000000000"), "method.region_size", "10000000000 region points"),
        (("samples = 6", "samples = 10000000000"), "entries.samples", "10000000000 draws"),
        # each entry is small, a chunk of 10^6 entries at 10^5 steps is not
        (("samples = 6\nchunk_size = 4", "samples = 1000000\nchunk_size = 1000000"), None, None),
        # 5 x 10^6 chunks of one entry: the plan alone
        (("samples = 6\nchunk_size = 4", "samples = 1000000\nchunk_size = 1"), "entries.chunk_size", "chunks over"),
    ],
)
def test_a_study_too_big_is_refused_when_parsed(
    edit: tuple[str, str], field: str | None, words: str | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The error names the field and gives the estimate and the limit; it comes from parse_study, before any
    sampling (a grid of 1e20 candidates would otherwise be allocated by the plan). The limit is set to 4 GiB,
    whatever this machine's memory."""
    monkeypatch.setenv("REPIK_MEMORY_LIMIT", "4G")
    old, new = edit
    text = BASE.replace("points = 90", "points = 100000") if field is None else BASE
    text = text.replace("radius = 0.5", "radius = [0.3, 0.4, 0.5, 0.6, 0.7]")
    text = text.replace("links = [1, 1, 1]", "links = [1, 1, 1, 1, 1]").replace("[1.5, 0.5]", "[2.5, 0.5]")
    assert old in text
    with pytest.raises(InvalidArgumentError) as exc:
        parse_study(text.replace(old, new, 1))
    assert exc.value.argument == (field or "entries.chunk_size")
    message = exc.value.message
    assert words is None or words in message
    assert f"the limit is {format_bytes(memory_limit())}" in message and "about " in message
    assert re.search(r"about [0-9.]+ [KMGTPEZY]iB", message), message


def test_sizes_at_the_limit_are_accepted() -> None:
    """The example study and a fine grid of a 3-link arm (0.01 deg: 72 000 candidates) are far below it."""
    assert len(load_study(EXAMPLE).cells) == 10
    text = BASE.replace("samples = 6", 'method = "grid"\ngrid_step_deg = 0.01')
    assert parse_study(text).entries.grid_step_deg == 0.01


def test_format_bytes() -> None:
    assert format_bytes(512) == "512 B"
    assert format_bytes(4 * 2**30) == "4 GiB"
    assert format_bytes(1.5 * 2**40) == "1.5 TiB"
    assert format_bytes(float("inf")).startswith("more than")


@pytest.mark.slow
@pytest.mark.parametrize(("n", "family"), [(3, "quadratic"), (4, "harmonic"), (5, "linear")])
def test_memory_estimates_bound_what_numpy_allocates(n: int, family: str) -> None:
    """The estimates of the size checks are upper bounds of the peak that tracemalloc sees (numpy's arrays)
    while sampling the entries and computing a chunk, so a refused study would really not have fitted."""
    import tracemalloc

    from repik.entry import grid_entries, random_entries
    from repik.studies.compute import compute_chunk
    from repik.studies.sizes import GRID_BYTES_PER_JOINT, RANDOM_BYTES_PER_JOINT, chunk_bytes, grid_candidates
    from repik.studies.spec import ArmSpec

    def peak(run: Any) -> int:
        tracemalloc.start()
        try:
            run()
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    centre = (1.5, 0.5) if n == 3 else (2.5, 0.5)
    text = (
        f"[[arms]]\nlinks = {[1] * n}\n[[loops]]\ncircle = {{ center = [{centre[0]}, {centre[1]}], radius = 0.5 }}\n"
        f'[entries]\nsamples = 3\nchunk_size = 3\n[method]\nfamilies = ["{family}"]\npoints = 100\nregion_size = 200\n'
        "max_iterations = 3\n"
    )
    chunk = parse_study(text).plan().chunks[0]
    compute_chunk(chunk)  # compiled kernels and caches first
    assert peak(lambda: compute_chunk(chunk)) <= chunk_bytes(n, len(chunk), points=100, region_size=200)
    arm, x0 = PlanarArm((1.0,) * n), np.array(centre) + [0.5, 0.0]
    step = {3: 0.05, 4: 2.0, 5: 12.0}[n]
    grid_need = grid_candidates(ArmSpec((1.0,) * n), step) * GRID_BYTES_PER_JOINT * n
    assert peak(lambda: grid_entries(arm, x0, step_deg=step)) <= grid_need
    assert peak(lambda: random_entries(arm, x0, samples=5000)) <= 5000 * RANDOM_BYTES_PER_JOINT * n
