"""repik benchmarks (``make bench``): loops per second of the engine against a reference implementation.

Prints one table: the full algorithm of section 4 (linear family, 360 steps, N = 100, delta = 1e-3 deg) and
the pseudo-inverse tracker alone, for n = 3, 4, 5 and B = 1, 100, 2000 entry configurations (random entries
on the self-motion manifold of x(0), circle (1.5, 0.5), R = 0.9, seed 0); the reference implementation of
benchmarks/reference.py on the same entries, with the check that both give the same lengths and the speed
ratio; ``optimal_loop`` for n = 5; and the peak memory of a B = 10,000 run (in a subprocess).

Then the row of entries drawn uniformly in [-pi, pi)^5 and projected onto x(0) by Newton, no other filter
(n = 5, B = 2,000, the workload as users run it; about half of them fail), with the time of the failing and
the closing entries apart;
the "serial chains" table of benchmarks/serial_chains.py (example-robot-data's Panda, pink in the same run) and
the "tool axis" table of benchmarks/tool_axis.py (example-robot-data's UR5 with a bent tool: repik, pink and mink
on the same points; the tool-axis cycle against the position task's), when the ``bench`` extra is installed;
the collision check's table (benchmarks/collision.py);
the whole timed motion of the Panda planned and exported (benchmarks/motion.py, target at most 3 s warm).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

sys.path.insert(0, str(Path(__file__).parent))

from reference import reference_solve
from repik import solve_many, track_pinv
from repik.entry import random_entries
from repik.loops import Circle, sample_loop
from repik.robots import PlanarArm

LOOP = Circle((1.5, 0.5), 0.9)


def entries(n: int, B: int, seed: int = 0) -> np.ndarray:
    arm = PlanarArm((1.0,) * n)
    draws = max(B, 16)
    q = random_entries(arm, LOOP(0.0), samples=draws, seed=seed).q
    while len(q) < B:  # the manifold of n = 3 is a curve: top up with more draws
        draws *= 2
        q = random_entries(arm, LOOP(0.0), samples=draws, seed=seed).q
    return q[:B]


def timed(fn, *args, repeat: int = 1) -> tuple[float, object]:
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best, out


def reference_lengths(arm: PlanarArm, x: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.array([reference_solve(arm, x, qi) for qi in q])


def peak_memory_subprocess(B: int) -> float:
    code = f"""
import resource, numpy as np
from repik import solve_many
from repik.loops import Circle
from repik.robots import PlanarArm
from repik.entry import random_entries
arm = PlanarArm((1.0,) * 5); loop = Circle((1.5, 0.5), 0.9)
q = random_entries(arm, loop(0.0), samples={B}, seed=0).q
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
r = solve_many(arm, loop, q)
print(len(q), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, before, int(r.ok.sum()))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    return int(out[0]), int(out[1]) / 1024.0, int(out[2]) / 1024.0, int(out[3])


def uniform_projected(arm: PlanarArm, B: int, seed: int = 0) -> np.ndarray:
    """The entries as users make them: ``B`` draws uniform in [-pi, pi)^n projected onto x(0) by Newton
    (:func:`repik.task.project_to_task`), no other filter (not wrapped, not deduplicated)."""
    from repik.task import project_to_task

    q = np.random.default_rng(seed).uniform(-np.pi, np.pi, size=(B, arm.n))
    qp, ok = project_to_task(arm, q, LOOP(0.0))
    return qp[ok]


def uniform_entries_row(console: Console, B: int) -> dict[str, float]:
    """n = 5: entries drawn uniformly in joint space, projected onto x(0); loops/s of all, of those that fail
    and of those that close (each subset run alone): a failing entry must cost no more than a closing one."""
    arm = PlanarArm((1.0,) * 5)
    q = uniform_projected(arm, B)
    c0 = time.process_time()
    t_all, res = timed(solve_many, arm, LOOP, q, repeat=3)
    cpu = (time.process_time() - c0) / 3  # all threads: on a shared machine wall above cpu shows the load
    ok = np.asarray(res.ok)
    t_ok, _ = timed(solve_many, arm, LOOP, q[ok], repeat=3)
    t_bad, _ = timed(solve_many, arm, LOOP, q[~ok], repeat=3)
    row = {
        "B": len(q),
        "loops_per_s": len(q) / t_all,
        "cpu_seconds": cpu,
        "load_average": os.getloadavg()[0],
        "failed": int((~ok).sum()),
        "failed_ms_per_entry": 1e3 * t_bad / max(int((~ok).sum()), 1),
        "closed_ms_per_entry": 1e3 * t_ok / max(int(ok.sum()), 1),
    }
    console.print(
        f"uniform joint-space entries projected onto x(0), n = 5, B = {row['B']}: {row['loops_per_s']:.0f} loops/s "
        f"(target 1,500; cpu {row['cpu_seconds']:.2f} s a run, load {row['load_average']:.1f}); "
        f"{row['failed']} fail, {row['failed_ms_per_entry']:.3f} ms per failing entry against "
        f"{row['closed_ms_per_entry']:.3f} ms per closed one"
    )
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="smaller batches (a smoke run)")
    parser.add_argument("--json", type=Path, help="also write the numbers to this JSON file")
    parser.add_argument("--no-serial", action="store_true", help="skip the serial-chains (Panda, pink) table")
    parser.add_argument("--no-cold", action="store_true", help="skip the cold-compile process of that table")
    parser.add_argument("--no-tool-axis", action="store_true", help="skip the tool-axis (UR5, pink, mink) table")
    args = parser.parse_args()
    sizes = [1, 100] if args.quick else [1, 100, 2000]
    ref_count = 3 if args.quick else 8
    console = Console(width=140)
    solve_many(PlanarArm((1.0,) * 3), LOOP, entries(3, 2), points=36)  # compile / load the kernels
    rows = []
    record: dict[str, object] = {
        "machine": f"{platform.processor() or platform.machine()}, "
        f"{platform.python_implementation()} {platform.python_version()}"
    }
    for n in (3, 4, 5):
        arm = PlanarArm((1.0,) * n)
        x = sample_loop(LOOP, 360)
        for B in sizes:
            q = entries(n, B)
            t_alg, res = timed(solve_many, arm, LOOP, q, repeat=3 if B == 1 else 1)
            t_pinv, _ = timed(track_pinv, arm, LOOP, q, repeat=3 if B == 1 else 1)
            rows.append(
                {
                    "n": n,
                    "B": B,
                    "algorithm_loops_per_s": B / t_alg,
                    "pinv_loops_per_s": B / t_pinv,
                    "passed": int(res.ok.sum()),
                }
            )
        # the reference implementation on the first entries of the B = 100 set, same lengths?
        q = entries(n, 100)[:ref_count]
        t_ref, ref_len = timed(reference_lengths, arm, x, q)
        eng = solve_many(arm, LOOP, q)
        eng_len = np.where(eng.ok, eng.length, np.nan)
        same = bool(np.all(np.isnan(ref_len) == np.isnan(eng_len)))
        diff = float(np.nanmax(np.abs(ref_len - eng_len))) if np.any(np.isfinite(ref_len)) else 0.0
        for row in rows:
            if row["n"] == n:
                row["reference_loops_per_s"] = ref_count / t_ref
                row["same_lengths"] = same and diff < 1e-6
                row["max_length_difference_deg"] = float(np.rad2deg(diff))
    table = Table(title="repik engine: loops per second (full algorithm of section 4, linear, 360 steps, N = 100)")
    for col in (
        "n",
        "B",
        "algorithm loops/s",
        "pinv loops/s",
        "reference loops/s",
        "speed-up vs reference",
        "same lengths",
        "passed",
    ):
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(
            str(r["n"]),
            str(r["B"]),
            f"{r['algorithm_loops_per_s']:.1f}",
            f"{r['pinv_loops_per_s']:.1f}",
            f"{r['reference_loops_per_s']:.2f}",
            f"{r['algorithm_loops_per_s'] / r['reference_loops_per_s']:.0f}x",
            f"{r['same_lengths']} ({r['max_length_difference_deg']:.1e} deg)",
            f"{r['passed']}/{r['B']}",
        )
    console.print(table)
    record["rows"] = rows
    try:
        from repik.optimal import optimal_loop
    except ImportError:
        console.print("optimal_loop: not available")
    else:
        arm = PlanarArm((1.0,) * 5)
        t_opt, opt = timed(functools.partial(optimal_loop, points=180), arm, LOOP)
        console.print(f"optimal_loop, n = 5, 180 samples: {t_opt:.2f} s, length {opt.length_deg:.2f} deg")
        record["optimal_loop_seconds"] = t_opt
        record["optimal_loop_length_deg"] = opt.length_deg
    record["uniform_entries"] = uniform_entries_row(console, 200 if args.quick else 2000)
    if not args.no_serial:
        import serial_chains

        if serial_chains.panda_urdf() is None:
            console.print("serial chains: example-robot-data is not installed (pip install 'repik[bench]'); skipped")
        else:
            chains = serial_chains.run(quick=args.quick, cold=not args.no_cold)
            serial_chains.print_table(chains, console)
            record["serial_chains"] = chains
    if not args.no_tool_axis:
        import tool_axis

        if tool_axis.ur5_urdf() is None:
            console.print("tool axis: example-robot-data is not installed (pip install 'repik[bench]'); skipped")
        else:
            axis_rec = tool_axis.run(quick=args.quick)
            tool_axis.print_table(axis_rec, console)
            record["tool_axis"] = axis_rec
    from collision import collision_benchmark

    record["collision_check"] = collision_benchmark(console, repeat=1 if args.quick else 100)
    from motion import motion_benchmark

    record["motion"] = motion_benchmark(console, repeat=1 if args.quick else 5)
    if not args.quick:
        count, peak, before, ok = peak_memory_subprocess(10_000)
        console.print(
            f"peak memory, n = 5, B = {count} entries: {peak:.0f} MiB (process peak; {before:.0f} MiB "
            f"before the run; {ok} closed loops)"
        )
        record["peak_memory_mib_B10000"] = peak
    console.print(
        f"machine: {record['machine']}; self-peak RSS of this run "
        f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB"
    )
    if args.json:
        args.json.write_text(json.dumps(record, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
