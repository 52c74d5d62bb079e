"""Fuzzing the command line and the public API: whatever a user types, the contract holds.

CLI (run in-process through ``repik.cli.main``): exit 0 or 1 with the JSON on stdout when ``--json`` was given,
or exit 2 with exactly one line ``repik: error: ...`` on stderr and nothing written to disk; never a
traceback. The memory guard is set low (``REPIK_MEMORY_LIMIT``) so that every oversized request must be
refused by its estimate; the largest requests also run in a subprocess under ``RLIMIT_AS``.

API: bad arguments raise :class:`repik.InvalidArgumentError` with a non-empty ``argument``, nothing else.

Examples are derandomized (the repik profile of conftest) with small budgets; valid cases use few points.
"""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, optimal_loop, solve, solve_many, track_pinv
from repik.cli import main
from repik.entry import search
from repik.loops import Circle, Ellipse, Polyline, Spline3D
from repik.robots import PlanarArm, UrdfArm
from repik.robots.urdf import packaged_urdf

pytestmark = pytest.mark.slow

FUZZ = settings(
    max_examples=80,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

#: the memory guard during the in-process fuzzing: anything estimated above it must be refused
FUZZ_MEMORY = "256M"

# -- values a user might type ---------------------------------------------------------------------------------
BAD_NUMBERS = [
    "",
    " ",
    "nan",
    "inf",
    "-inf",
    "abc",
    "1e400",
    "-1",
    "0",
    "1,,2",
    ",",
    "0x10",
    "1e10",
    "10000000000",
    "-0",
    "1_0",
    "٣",
    "1e-300",
    "1e300",
    "--1",
    "3.5.1",
]
number = st.one_of(st.sampled_from(BAD_NUMBERS), st.floats(allow_nan=True, allow_infinity=True).map(repr))
int_text = st.one_of(st.sampled_from(BAD_NUMBERS), st.integers(-(2**70), 2**70).map(str))


def comma_list(elements: st.SearchStrategy[str], min_size: int = 0, max_size: int = 8) -> st.SearchStrategy[str]:
    return st.lists(elements, min_size=min_size, max_size=max_size).map(",".join)


small_float = st.floats(-400, 400, allow_nan=False).map(lambda v: f"{v:.3g}")
arm_ok = st.lists(st.floats(0.3, 2.0).map(lambda v: f"{v:.2f}"), min_size=2, max_size=5).map(",".join)
arm_text = st.one_of(arm_ok, arm_ok, comma_list(st.one_of(small_float, number), 0, 6))
circle_text = st.one_of(
    st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(0.05, 2)).map(lambda t: ",".join(f"{v:.2f}" for v in t)),
    st.just("1.5,0.5,0.9"),
    comma_list(st.one_of(small_float, number), 0, 5),
)
q_text = st.one_of(comma_list(small_float, 2, 5), comma_list(st.one_of(small_float, number), 0, 6))
points_text = st.one_of(st.sampled_from(["8", "12", "16", "24"]), int_text)
samples_text = st.one_of(st.sampled_from(["1", "4", "12"]), int_text)
small_int_text = st.one_of(st.sampled_from(["0", "1", "2", "3"]), int_text)
delta_text = st.one_of(st.sampled_from(["0.001", "0", "1"]), number)
family_text = st.sampled_from(["linear", "harmonic", "diagonal-quadratic", "quadratic", "all", "", "Linear", "x"])


def options(pairs: dict[str, st.SearchStrategy[str]]) -> st.SearchStrategy[list[str]]:
    """A random subset of ``pairs`` as ``[--opt, value, ...]`` in random order."""
    keys = sorted(pairs)
    return st.lists(st.sampled_from(keys), unique=True, max_size=len(keys)).flatmap(
        lambda chosen: st.tuples(*(pairs[k] for k in chosen)).map(
            lambda values: [item for k, v in zip(chosen, values, strict=True) for item in (k, v)]
        )
    )


# -- files ------------------------------------------------------------------------------------------------------
CSV_LINES = [
    "x,y",
    "x,y,orientation_deg",
    "x,y,z",
    "X , Y",
    "\ufeffx,y",
    "2.4,0.5",
    "1.5,1.4",
    "0.6,0.5",
    "1.5,-0.4",
    "2.4,0.5,0",
    "1,2,3,4",
    "nan,1",
    "a,b",
    "",
    ",",
    "1e300,0",
    "2.4",
]
csv_text = st.one_of(
    st.lists(st.sampled_from(CSV_LINES), max_size=8).map("\n".join).map(str.encode),
    st.binary(max_size=300),
    st.just(b"2.4,0.5\n1.5,1.4\n0.6,0.5\n1.5,-0.4\n"),
)

PENDULUM = packaged_urdf("pendulum3").read_text()
URDF_EDITS = [
    ('xyz="0 0 1"', 'xyz="0 0 0"'),
    ('xyz="0 0 1"', 'xyz="nan 0 1"'),
    ('xyz="0 0 1"', 'xyz="0 1"'),
    ('xyz="0 0 1"', 'xyz="a b c"'),
    ('type="continuous"', 'type="revolute"'),
    ('type="continuous"', 'type="prismatic"'),
    ('type="continuous"', 'type="bogus"'),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/>'),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><limit lower="nan" upper="1" effort="1" velocity="1"/>'),
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'),
    ('xyz="1 0 0"', 'xyz="1e300 0 0"'),
    ('link="link2"', 'link="missing"'),
    ("</robot>", ""),
    ("<robot", "<robo"),
]


@st.composite
def urdf_text(draw: st.DrawFn) -> bytes:
    text = PENDULUM
    for old, new in draw(st.lists(st.sampled_from(URDF_EDITS), max_size=3)):
        text = text.replace(old, new, draw(st.integers(1, 3)))
    if draw(st.booleans()):
        cut = draw(st.integers(0, len(text)))
        text = text[:cut] + draw(st.text(max_size=20)) + text[cut:]
    return text.encode("utf-8", "surrogatepass") if draw(st.booleans()) else text.encode("utf-8", "replace")


def output_path(suffix: str) -> st.SearchStrategy[str]:
    return st.sampled_from(
        [
            f"OUT/a{suffix}",
            "OUT/a.XYZ",
            "OUT",
            "OUT/",
            "/nonexistent/dir/a" + suffix,
            "OUT/noext",
            "OUT/sub/a" + suffix,
        ]
    )


# -- running the CLI ------------------------------------------------------------------------------------------
def _listing(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def check_contract(argv: list[str], capsys: pytest.CaptureFixture[str], root: Path) -> int:
    """Run ``repik argv`` in-process and assert the exit-code contract; returns the exit code."""
    argv = [a.replace("OUT", str(root / "out")) for a in argv]
    before = _listing(root)
    capsys.readouterr()
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    assert code in (0, 1, 2), (argv, code, err)
    if code == 2:
        lines = err.strip("\n").split("\n")
        assert len(lines) == 1 and lines[0].startswith("repik: error: "), (argv, err)
        assert _listing(root) == before, (argv, "wrote files on exit 2", _listing(root) - before)
    elif "--json" in argv:
        json.loads(out)
    return code


@pytest.fixture
def root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "out").mkdir()
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("REPIK_MEMORY_LIMIT", FUZZ_MEMORY)
    return tmp_path


def _fresh(root: Path) -> None:
    """Remove what an earlier example wrote (hypothesis reuses the function-scoped directory)."""
    for p in sorted((root / "out").rglob("*"), reverse=True):
        p.rmdir() if p.is_dir() else p.unlink()


#: (arm, circle, entry in degrees): problems that run (the entry suits the first arm only)
PROBLEMS = [
    ("1,1,1", "1.5,0.5,0.9", "51,-34,-52"),
    ("1,1,1,1", "2.5,0.5,1.25", "30.28,-51.58,38.14,-12.84"),
    ("0.8,1.2,1", "1.5,0.5,0.5", "-22.62,96.96,-94.69"),
    ("1,1,1", "2.5,0,0.5", "0,0,0"),
]


@st.composite
def command_line(
    draw: st.DrawFn,
    command: str,
    options: dict[str, tuple[st.SearchStrategy[str], ...]],
    *,
    flags: tuple[str, ...] = (),
) -> list[str]:
    """``[command, --opt, value, ...]``: a problem that runs, options with valid values (the first strategy of
    each pair) and, in most examples, one or more options given a bad value (the second strategy)."""
    arm, circle, q = draw(st.sampled_from(PROBLEMS))
    chosen = {"--arm": arm, "--circle": circle, "--q-init": q}
    mode = draw(st.sampled_from(["valid", "valid", "one bad", "chaos"]))
    names = sorted(options)
    for name in draw(st.lists(st.sampled_from(names), unique=True, max_size=4)):
        chosen[name] = draw(options[name][0])
    bad = []
    if mode == "one bad":
        bad = [draw(st.sampled_from(names + ["--arm", "--circle", "--q-init"]))]
    elif mode == "chaos":
        bad = draw(st.lists(st.sampled_from(names + ["--arm", "--circle", "--q-init"]), unique=True, max_size=4))
    strategies = {
        **options,
        "--arm": (arm_text, comma_list(st.one_of(small_float, number), 0, 6)),
        "--circle": (circle_text, comma_list(st.one_of(small_float, number), 0, 5)),
        "--q-init": (q_text, comma_list(st.one_of(small_float, number), 0, 6)),
    }
    for name in bad:
        chosen[name] = draw(strategies[name][1])
    argv = [command] + [item for kv in chosen.items() for item in kv if kv[0] in strategies]
    return argv + [f for f in flags if draw(st.booleans())]


bad_int = int_text
ALGO = {
    "--family": (st.sampled_from(["linear"]), family_text),
    "--region-size": (st.sampled_from(["5", "20", "100"]), bad_int),
    "--delta": (st.sampled_from(["0.001", "0", "1"]), number),
    "--max-iterations": (st.sampled_from(["1", "2", "3"]), bad_int),
}
POINTS = {"--points": (st.sampled_from(["8", "12", "24"]), bad_int)}


@FUZZ
@given(
    argv=command_line(
        "solve",
        {
            **POINTS,
            **ALGO,
            "--method": (st.sampled_from(["augmented", "pinv"]), st.text(max_size=8)),
            "--task": (st.just("position"), st.sampled_from(["pose", "x", ""])),
            "--orientation": (st.just("10"), number),
            "--plot": (output_path(".png"), output_path(".png")),
        },
        flags=("--json",),
    )
)
def test_fuzz_solve(argv: list[str], capsys, root) -> None:
    _fresh(root)
    argv = argv if "--points" in argv else [*argv, "--points", "12"]
    check_contract(argv, capsys, root)


@FUZZ
@given(
    argv=command_line(
        "search",
        {
            **POINTS,
            **ALGO,
            "--samples": (st.sampled_from(["1", "4", "12"]), bad_int),
            "--refine": (st.sampled_from(["0", "1"]), st.sampled_from(["-1", "x", "1e3"])),
            "--seed": (st.sampled_from(["0", "7"]), bad_int),
            "--method": (st.sampled_from(["random", "grid"]), st.text(max_size=8)),
            "--grid-step": (
                st.sampled_from(["90", "45"]),
                st.one_of(st.sampled_from(["1e-6", "0.01", "1e-300"]), number),
            ),
            "--joint-limit": (st.sampled_from(["90", "180"]), number),
            "--plot": (output_path(".png"),) * 2,
        },
        flags=("--no-collision-check",),
    )
)
def test_fuzz_search(argv: list[str], capsys, root) -> None:
    _fresh(root)
    if "--q-init" in argv:  # search takes no entry
        i = argv.index("--q-init")
        argv = argv[:i] + argv[i + 2 :]
    for option, default in (("--points", "12"), ("--samples", "4"), ("--refine", "0")):
        if option not in argv:
            argv += [option, default]
    for name in ("harmonic", "quadratic", "diagonal-quadratic", "all"):
        # the other families run the numpy engine: too slow for a fuzz budget (still checked when bad)
        argv = ["linear" if a == name else a for a in argv]
    check_contract([*argv, "--json"], capsys, root)


@settings(FUZZ, max_examples=50)
@given(
    argv=command_line(
        "optimal",
        {
            **POINTS,
            "--search-entries": (st.sampled_from(["1", "2"]), st.sampled_from(["0", "-1", "1e9", "x"])),
            "--seed": (st.sampled_from(["0", "3"]), bad_int),
            "--starts": (st.sampled_from(["1", "2"]), bad_int),
            "--gtol": (st.sampled_from(["1e-6"]), number),
            "--max-iterations": (st.sampled_from(["2", "5"]), bad_int),
            "--path-csv": (output_path(".csv"),) * 2,
            "--plot": (output_path(".png"),) * 2,
        },
        flags=("--fix-entry",),
    )
)
def test_fuzz_optimal(argv: list[str], capsys, root) -> None:
    _fresh(root)
    for option, default in (("--points", "12"), ("--max-iterations", "5")):
        if option not in argv:
            argv += [option, default]
    check_contract([*argv, "--json"], capsys, root)


@settings(FUZZ, max_examples=24)
@given(
    argv=command_line(
        "compare",
        {
            **POINTS,
            "--search-entries": (st.sampled_from(["1", "2"]), st.sampled_from(["0", "-3", "x"])),
            "--seed": (st.sampled_from(["0"]), bad_int),
            "--gain": (st.sampled_from(["0.5", "0.5,1"]), comma_list(st.one_of(small_float, number), 0, 3)),
            "--families": (st.sampled_from(["linear"]), st.sampled_from(["linear,,harmonic", "", "x", ","])),
            "--plot": (output_path(".png"),) * 2,
        },
    )
)
def test_fuzz_compare(argv: list[str], capsys, root) -> None:
    _fresh(root)
    for option, default in (("--points", "12"), ("--families", "linear")):
        if option not in argv:
            argv += [option, default]
    check_contract([*argv, "--json"], capsys, root)


@settings(FUZZ, max_examples=80)
@given(
    content=csv_text, task=st.sampled_from(["position", "pose"]), orient=st.sampled_from([[], ["--orientation", "10"]])
)
def test_fuzz_loop_csv(content: bytes, task: str, orient: list[str], capsys, root) -> None:
    _fresh(root)
    path = root / "loop.csv"
    path.write_bytes(content)
    argv = [
        "solve",
        "--arm",
        "1,1,1",
        "--task",
        task,
        *orient,
        "--loop-csv",
        str(path),
        "--q-init",
        "51,-34,-52",
        "--points",
        "12",
        "--max-iterations",
        "2",
        "--json",
    ]
    check_contract(argv, capsys, root)


@settings(FUZZ, max_examples=80)
@given(content=urdf_text(), axes=st.sampled_from(["xy", "xyz", "x", "xy,rz"]))
def test_fuzz_urdf(content: bytes, axes: str, capsys, root) -> None:
    _fresh(root)
    path = root / "robot.urdf"
    path.write_bytes(content)
    argv = [
        "solve",
        "--urdf",
        str(path),
        "--tip",
        "tip",
        "--axes",
        axes,
        "--circle",
        "1.5,0.5,0.9",
        "--q-init",
        "51,-34,-52",
        "--points",
        "12",
        "--max-iterations",
        "2",
        "--json",
    ]
    check_contract(argv, capsys, root)


@settings(FUZZ, max_examples=15)
@given(plot=output_path(".png"))
def test_fuzz_demo_plot(plot: str, capsys, root) -> None:
    _fresh(root)
    if plot.startswith("OUT/a.") and plot.endswith(".png"):
        return  # a good path runs the whole paper simulation: covered by the CLI tests
    assert check_contract(["demo", "--plot", plot], capsys, root) == 2


@settings(FUZZ, max_examples=60)
@given(
    argv=st.one_of(
        st.lists(
            st.sampled_from(
                [
                    "solve",
                    "search",
                    "optimal",
                    "compare",
                    "demo",
                    "reproduce",
                    "sweep",
                    "results",
                    "--arm",
                    "--circle",
                    "--points",
                    "--json",
                    "--help-me",
                    "1,1,1",
                    "-x",
                    "--",
                ]
            ),
            max_size=6,
        ),
        st.tuples(st.just("reproduce"), st.sampled_from(["tableX", "", "ALL"])).map(list),
        st.tuples(
            st.just("reproduce"),
            st.just("fig2"),
            st.just("--samples"),
            int_text.filter(lambda t: not t.strip().isdigit() or int(t) < 1),
        ).map(list),
    )
)
def test_fuzz_argument_soup(argv: list[str], capsys, root) -> None:
    """Commands and options in any order: usage errors are one line too."""
    _fresh(root)
    if argv[:1] == ["demo"] and "--plot" not in argv:
        argv = [*argv, "--plot", "OUT/a.XYZ"]
    check_contract(argv, capsys, root)


# -- the largest requests under a hard memory limit -------------------------------------------------------------
HUGE = [
    [
        "search",
        "--arm",
        "1,1,1",
        "--circle",
        "1.5,0.5,0.9",
        "--method",
        "grid",
        "--grid-step",
        "1e-6",
        "--points",
        "36",
    ],
    ["search", "--arm", "1,1,1,1,1", "--circle", "2.5,0.5,1", "--method", "grid", "--grid-step", "0.01"],
    ["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "51,-34,-52", "--points", "10000000000"],
    ["search", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--points", "10000000000"],
    ["optimal", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--points", "10000000000"],
    ["compare", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--points", "10000000000"],
    ["search", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--samples", "10000000000"],
    ["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "51,-34,-52", "--max-iterations", "10000000000"],
    ["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "51,-34,-52", "--region-size", "10000000000"],
]
#: address-space limit of the subprocess: numpy, scipy and numba load well inside it, none of the requests fits
HARD_LIMIT = 3 * 2**30


def _limited() -> None:  # pragma: no cover - runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (HARD_LIMIT, HARD_LIMIT))


@pytest.mark.parametrize("argv", HUGE, ids=lambda a: "-".join(a[:1] + a[-2:]))
def test_huge_requests_refused_under_a_memory_limit(argv: list[str], tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "REPIK_MEMORY_LIMIT": "1G"}
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from repik.cli import main; sys.exit(main(sys.argv[1:]))", *argv],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=_limited,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "would make" in lines[0], proc.stderr
    assert list(tmp_path.iterdir()) == []


# -- the public API -------------------------------------------------------------------------------------------
JUNK = [
    None,
    "x",
    "1.5",
    b"1",
    [],
    [[]],
    [1, [2, 3]],
    [[0, 0], [1]],
    {"a": 1},
    float("nan"),
    math.inf,
    -1,
    0,
    1.5,
    10**12,
    1e300,
    True,
    [1, 2],
    [[0, 0], [1, 1]],
    np.zeros((2, 2, 2)),
    object(),
]
junk = st.sampled_from(JUNK)


def api_contract(fn, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
    """``fn(*args, **kwargs)`` returns or raises InvalidArgumentError with its argument named."""
    try:
        fn(*args, **kwargs)
    except InvalidArgumentError as exc:
        assert isinstance(exc.argument, str) and exc.argument, exc
        assert isinstance(exc.message, str) and exc.message, exc


ARM = PlanarArm((1.0, 1.0, 1.0))
LOOP = Circle((1.5, 0.5), 0.9)
Q0 = np.deg2rad([51.0, -34.0, -52.0])


@settings(FUZZ, max_examples=150)
@given(a=junk, b=junk, c=junk)
def test_fuzz_api_loops(a, b, c) -> None:  # type: ignore[no-untyped-def]
    api_contract(Circle, a, b)
    api_contract(Circle, (1.5, 0.5), 0.9, orientation=a)
    api_contract(Ellipse, a, b, c)
    api_contract(Ellipse, (0, 0), (1, 2), angle=a)
    api_contract(Polyline, a, b)
    api_contract(Spline3D, a)
    api_contract(PlanarArm, a)
    api_contract(PlanarArm, (1.0, 1.0, 1.0), joint_limits=a)


@settings(FUZZ, max_examples=80)
@given(
    robot=st.sampled_from([ARM, None, "arm", 3]),
    loop=st.sampled_from([LOOP, None, "x", [[0, 0]], 3]),
    q=junk,
    points=st.sampled_from([8, 0, -1, 2.5, "8", 10**10, True]),
)
def test_fuzz_api_solvers(robot, loop, q, points) -> None:  # type: ignore[no-untyped-def]
    api_contract(track_pinv, robot, loop, q, points=points)
    api_contract(solve, robot, loop, q, points=points, max_iterations=2)
    api_contract(solve_many, robot, loop, q, points=points, max_iterations=2)


@settings(FUZZ, max_examples=60)
@given(
    seed=st.sampled_from([0, -1, 1.5, "0", None, 2**80, True]),
    samples=st.sampled_from([1, 0, 10**11, 2.0]),
    grid=st.sampled_from([90.0, 0.0, -1.0, math.nan, 1e-9, "x"]),
    method=st.sampled_from(["random", "grid", "x"]),
    limits=st.sampled_from([None, (-1.0, 1.0), (1.0, -1.0), (math.nan, 1.0), "x", (0, 1, 2)]),
)
def test_fuzz_api_search(seed, samples, grid, method, limits) -> None:  # type: ignore[no-untyped-def]
    api_contract(
        search,
        ARM,
        LOOP,
        seed=seed,
        samples=samples,
        grid_step_deg=grid,
        method=method,
        refine=0,
        joint_limits=limits,
        points=8,
        max_iterations=2,
    )


@settings(FUZZ, max_examples=40)
@given(
    seed=st.sampled_from([0, -1, 1.5, None]),
    points=st.sampled_from([8, 3, 10**10, "8"]),
    entries=st.sampled_from([1, 0, -1, 10**11]),
    starts=st.sampled_from([None, Q0, [Q0, [1.0]], "x"]),
)
def test_fuzz_api_optimal(seed, points, entries, starts) -> None:  # type: ignore[no-untyped-def]
    api_contract(
        optimal_loop,
        ARM,
        LOOP,
        seed=seed,
        points=points,
        search_entries=entries,
        starts=starts,
        max_iterations=2,
        max_starts=1,
    )


@settings(FUZZ, max_examples=100)
@given(content=urdf_text())
def test_fuzz_api_urdf(content: bytes) -> None:
    text = content.decode("utf-8", "replace")
    try:
        arm = UrdfArm.from_xml(text, "tip", axes="xy")
    except InvalidArgumentError as exc:
        assert exc.argument
        return
    # a robot that loads has finite kinematics
    assert np.all(np.isfinite(arm.fk(np.zeros(arm.n)))) and np.all(np.isfinite(arm.jacobian(np.zeros(arm.n))))
