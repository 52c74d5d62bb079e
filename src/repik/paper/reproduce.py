"""Reproduction of section 5 of the paper: every table and figure, one function each.

Each target returns a plain dict (the numbers, the paper's numbers beside them, and the settings) and writes
its files (Markdown and CSV tables, PNG figures) into an output folder. :class:`Reproduction` caches the
searches that several targets share (Table 1 feeds Fig. 4, Table 3 feeds Fig. 5).
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from repik._atomic import atomic_path, atomic_write
from repik.algorithm import solve_many
from repik.entry import SearchResult, check_configurations, check_paths, grid_entries, search
from repik.loops import Circle, sample_loop
from repik.robots.planar import PlanarArm
from repik.tracking.trackers import track_pinv

__all__ = ["PAPER", "TARGETS", "Reproduction"]

TARGETS = ("fig2", "table1", "table2", "table3", "fig3", "fig4", "fig5")

#: the paper's printed numbers (degrees). Tables 1 and 2 use the centre (1.5, 0.5): the text misprints it as
#: (0.5, 1.5), but every printed q_init reaches x(0) = (2.4, 0.5)
PAPER: dict[str, Any] = {
    "table1": {
        3: {"shortest": ((51, -34, -52), 238), "longest": ((-33.8, 86.7, -37.9), 338)},
        4: {"shortest": ((72, -23, -69, -40), 170), "longest": ((94.9, -151.8, 77, -20), 290)},
        5: {"shortest": ((-106, 92, 14, 45, 45), 139), "longest": ((45, -112, -159, -135, 0), 309)},
    },
    "table2": {
        3: ((51.3, -34.3, -52), (56, -45.2, -41.7), 238.1),
        4: ((-60.4, 45.4, 55, 40), (-51.4, 33.7, 53.5, 53.5), 170.4),
        5: ((24, -63, -51, 180, -45), (58, -11.7, -117, -19, None), 130.2),
    },
    "table3": [
        # n, R, delta_min, delta_max, all, accepted, passed
        (3, 0.9, -3.0, 10.8, 288, 84, 38),
        (3, 0.5, -0.07, 3.2, 288, 116, 116),
        (4, 1.2, -7.3, 11, 648, 116, 41),
        (4, 0.6, -0.77, 18.65, 648, 216, 151),
        (5, 1.2, -49, 34, 2000, 400, 93),
        (5, 0.7, -3.4, 27, 2000, 646, 325),
    ],
    "fig3": {"shortest": ((28.3, -6.7, -21.6, -20), 242.3), "longest": ((29.7, -49.4, 39.7, -20), 411.8), "items": 214},
}

#: grid steps that give Table 3's candidate counts (grid points x 2 elbow branches)
TABLE3_GRID_STEP = {3: 2.5, 4: 20.0, 5: 36.0}
CENTRE = (1.5, 0.5)
FIG2_CENTRE = (2.5, 0.5)


def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    with atomic_write(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in rows:
            w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])


def _write_text(path: Path, text: str) -> None:
    with atomic_write(path) as fh:
        fh.write(text)


def _savefig(fig: Any, path: Path, *, dpi: int) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi)


def _md_table(header: list[str], rows: list[list[Any]]) -> str:
    def fmt(v: Any) -> str:
        if isinstance(v, float):
            return "—" if not np.isfinite(v) else f"{v:.2f}"
        return str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _deg(q: Any) -> str:
    if q is None:
        return "—"
    return "(" + ", ".join(f"{v:.1f}" for v in np.rad2deg(np.asarray(q))) + ")"


@dataclass
class Reproduction:
    """Runs the targets, writes files to ``out``; ``samples``/``refine`` size the entry searches."""

    out: Path
    samples: int = 300
    refine: int = 6
    seed: int = 0
    progress: Callable[[str, int, int], None] | None = None
    _searches: dict[tuple[Any, ...], SearchResult] = field(default_factory=dict)
    _cache: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.out = Path(self.out)
        self.out.mkdir(parents=True, exist_ok=True)

    def _tick(self, stage: str, done: int, total: int) -> None:
        if self.progress is not None:
            self.progress(stage, done, total)

    def _search(
        self,
        n: int,
        centre: tuple[float, float],
        radius: float,
        *,
        samples: int | None = None,
        refine: int | None = None,
        rounds: int = 40,
    ) -> SearchResult:
        key = (n, centre, radius, samples, refine, rounds)
        if key not in self._searches:
            self._searches[key] = search(
                PlanarArm((1.0,) * n),
                Circle(centre, radius),
                samples=samples or self.samples,
                seed=self.seed,
                refine=self.refine if refine is None else refine,
                refine_rounds=rounds,
            )
        return self._searches[key]

    def run(self, target: str) -> dict[str, Any]:
        if target not in self._cache:
            t0 = time.perf_counter()
            result = getattr(self, f"_{target}")()
            result["seconds"] = time.perf_counter() - t0
            self._cache[target] = result
        return self._cache[target]

    # -- Fig. 2 ---------------------------------------------------------------------------------------------
    def _fig2(self) -> dict[str, Any]:
        """Shortest repeatable loop against R, 4 links, centre (2.5, 0.5), free entry configuration."""
        import matplotlib.pyplot as plt

        arm = PlanarArm((1.0,) * 4)
        r_max = arm.reach - float(np.hypot(*FIG2_CENTRE))  # the whole circle inside the reach
        radii = np.round(np.linspace(0.25, r_max - 0.01, 13), 4)
        rows = []
        for i, R in enumerate(radii):
            res = self._search(4, FIG2_CENTRE, float(R), samples=max(60, self.samples // 3), refine=3, rounds=20)
            rows.append([float(R), res.best_length_deg, res.passed, res.accepted])
            self._tick("fig2 radii", i + 1, len(radii))
        R_arr = np.array([r[0] for r in rows])
        L_arr = np.array([r[1] for r in rows])
        good = np.isfinite(L_arr)
        slope, intercept = np.polyfit(R_arr[good], L_arr[good], 1)
        pred = slope * R_arr[good] + intercept
        ss_res = float(np.sum((L_arr[good] - pred) ** 2))
        ss_tot = float(np.sum((L_arr[good] - L_arr[good].mean()) ** 2))
        r2 = 1.0 - ss_res / ss_tot
        # length per unit of X-loop length: slope / (2 pi) deg per unit of circumference
        _write_csv(self.out / "fig2.csv", ["R", "shortest_length_deg", "passed", "accepted"], rows)
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(R_arr, L_arr, "o-", label="shortest repeatable loop")
        ax.plot(R_arr[good], pred, "--", color="gray", label=f"fit: {slope:.1f} deg per unit R, R^2 = {r2:.4f}")
        ax.set_xlabel("circle radius R")
        ax.set_ylabel("length of the Q-loop [deg]")
        ax.set_title("Fig. 2: 4-link pendulum, centre (2.5, 0.5), free q_init")
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        _savefig(fig, self.out / "fig2.png", dpi=120)
        plt.close(fig)
        md = _md_table(["R", "shortest length [deg]", "passed", "accepted"], rows)
        md += (
            f"\nLinear fit: length = {slope:.2f} R + {intercept:.2f} deg, R^2 = {r2:.5f}, reach limit R = {r_max:.4f}\n"
        )
        _write_text(self.out / "fig2.md", md)
        return {
            "radii": R_arr,
            "shortest_length_deg": L_arr,
            "slope_deg_per_unit": slope,
            "intercept_deg": intercept,
            "r_squared": r2,
            "reach_limit": r_max,
            "files": ["fig2.png", "fig2.csv", "fig2.md"],
        }

    # -- Table 1 --------------------------------------------------------------------------------------------
    def _table1(self) -> dict[str, Any]:
        rows = []
        out_rows = []
        for i, n in enumerate((3, 4, 5)):
            res = self._search(n, CENTRE, 0.9)
            paper = PAPER["table1"][n]
            row = {
                "n": n,
                "shortest_length_deg": res.best_length_deg,
                "shortest_q_init_deg": np.rad2deg(res.best.q_init) if res.best else None,
                "longest_length_deg": res.worst.length_deg if res.worst else float("nan"),
                "longest_q_init_deg": np.rad2deg(res.worst.q_init) if res.worst else None,
                "ratio_longest_shortest": (res.worst.length_deg / res.best_length_deg) if res.worst else float("nan"),
                "paper_shortest_deg": paper["shortest"][1],
                "paper_longest_deg": paper["longest"][1],
                "generated": res.generated,
                "passed": res.passed,
            }
            # the paper's own printed entries, run through the same algorithm
            printed = solve_many(
                PlanarArm((1.0,) * n), Circle(CENTRE, 0.9), np.deg2rad([paper["shortest"][0], paper["longest"][0]])
            )
            row["paper_entries_our_length_deg"] = printed.length_deg
            rows.append(row)
            out_rows.append(
                [
                    n,
                    _deg(res.best.q_init if res.best else None),
                    row["shortest_length_deg"],
                    str(paper["shortest"][0]),
                    float(paper["shortest"][1]),
                    float(printed.length_deg[0]),
                    _deg(res.worst.q_init if res.worst else None),
                    row["longest_length_deg"],
                    str(paper["longest"][0]),
                    float(paper["longest"][1]),
                    float(printed.length_deg[1]),
                ]
            )
            self._tick("table1", i + 1, 3)
        header = [
            "n",
            "shortest q_init (ours) [deg]",
            "len (ours)",
            "shortest q_init (paper)",
            "len (paper)",
            "len (ours, paper's q_init)",
            "longest q_init (ours)",
            "len (ours)",
            "longest q_init (paper)",
            "len (paper)",
            "len (ours, paper's q_init)",
        ]
        _write_csv(self.out / "table1.csv", header, out_rows)
        _write_text(self.out / "table1.md", _md_table(header, out_rows))
        return {"rows": rows, "files": ["table1.md", "table1.csv"]}

    # -- Table 2 --------------------------------------------------------------------------------------------
    def _table2(self) -> dict[str, Any]:
        rows = []
        out_rows = []
        for i, n in enumerate((3, 4, 5)):
            arm = PlanarArm((1.0,) * n)
            loop = Circle(CENTRE, 0.9)
            q0_paper, q1_paper, len_paper = PAPER["table2"][n]
            tr = track_pinv(arm, loop, np.deg2rad(q0_paper))
            # the shortest pseudo-inverse loop over the entry candidates of Table 1's search
            res = self._search(n, CENTRE, 0.9)
            ok_entries = res.entries
            all_tr = track_pinv(arm, loop, ok_entries)
            okp, _ = check_paths(arm, all_tr.path)
            L = np.where(np.asarray(all_tr.ok) & okp, np.asarray(all_tr.length_deg), np.nan)
            j = int(np.nanargmin(L)) if np.any(np.isfinite(L)) else None
            best = all_tr[j] if j is not None else None
            row = {
                "n": n,
                "paper_q0_deg": q0_paper,
                "paper_q1_deg": q1_paper,
                "paper_length_deg": len_paper,
                "q0_deg": np.rad2deg(tr.q_init),
                "q1_deg": np.rad2deg(tr.q_end),
                "length_deg": tr.length_deg,
                "status": tr.status,
                "drift_deg": tr.closure_deg,
                "shortest_pinv_length_deg": best.length_deg if best else float("nan"),
                "shortest_pinv_q0_deg": np.rad2deg(best.q_init) if best else None,
                "shortest_pinv_drift_deg": best.closure_deg if best else float("nan"),
            }
            rows.append(row)
            q1p = "(" + ", ".join("?" if v is None else str(v) for v in q1_paper) + ")"
            out_rows.append(
                [
                    n,
                    str(q0_paper),
                    q1p,
                    float(len_paper),
                    _deg(tr.q_init),
                    _deg(tr.q_end),
                    float(tr.length_deg),
                    float(tr.closure_deg),
                    _deg(best.q_init if best else None),
                    row["shortest_pinv_length_deg"],
                ]
            )
            self._tick("table2", i + 1, 3)
        header = [
            "n",
            "q(0) paper [deg]",
            "q(1) paper",
            "len paper",
            "q(0) ours (projected)",
            "q(1) ours",
            "len ours",
            "drift max abs(q(1) - q(0))",
            "shortest pinv entry (our candidates)",
            "its len",
        ]
        _write_csv(self.out / "table2.csv", header, out_rows)
        _write_text(self.out / "table2.md", _md_table(header, out_rows))
        return {"rows": rows, "files": ["table2.md", "table2.csv"]}

    # -- Table 3 --------------------------------------------------------------------------------------------
    def _table3(self) -> dict[str, Any]:
        """Linear against diagonal quadratic on the same grid entries (the paper's last simulation).

        The paper's "accepted" counts equal the number of *reachable* grid entries in all six cells, so the
        primary columns use the reachable entries and count as passed an entry for which both families give a
        closed loop. The self-collision check of :mod:`repik.entry` (at the entry and along the loop) is
        reported beside them.
        """
        rows = []
        cells = PAPER["table3"]
        for i, cell in enumerate(cells):
            rows.append(_table3_cell(*cell))
            self._tick("table3 cells", i + 1, len(cells))
        out_rows = [_table3_line(row) for row in rows]
        _write_csv(self.out / "table3.csv", TABLE3_HEADER, out_rows)
        _write_text(self.out / "table3.md", _md_table(TABLE3_HEADER, out_rows))
        return {"rows": rows, "files": ["table3.md", "table3.csv"]}

    # -- Figures 3, 4, 5 ------------------------------------------------------------------------------------
    def _fig3(self) -> dict[str, Any]:
        from repik.plotting import save_stroboscopic

        arm = PlanarArm((1.0,) * 4)
        loop = Circle(FIG2_CENTRE, 1.25)
        res = self._search(4, FIG2_CENTRE, 1.25)
        paper = PAPER["fig3"]
        printed = solve_many(arm, loop, np.deg2rad([paper["shortest"][0], paper["longest"][0]]))
        x = sample_loop(loop, 360)
        loops = [res.best.path, res.worst.path, printed[0].path, printed[1].path]
        titles = [
            f"shortest found: {res.best.length_deg:.1f} deg",
            f"longest found: {res.worst.length_deg:.1f} deg",
            f"paper's shortest q_init: {printed[0].length_deg:.1f} deg (paper 242.3)",
            f"paper's longest q_init: {printed[1].length_deg:.1f} deg (paper 411.8)",
        ]
        save_stroboscopic(self.out / "fig3.png", arm, loops, titles=titles, x_loop=x)
        return {
            "shortest_length_deg": res.best.length_deg,
            "shortest_q_init_deg": np.rad2deg(res.best.q_init),
            "longest_length_deg": res.worst.length_deg,
            "longest_q_init_deg": np.rad2deg(res.worst.q_init),
            "paper_entries_length_deg": printed.length_deg,
            "passed": res.passed,
            "generated": res.generated,
            "files": ["fig3.png"],
        }

    def _fig4(self) -> dict[str, Any]:
        import matplotlib.pyplot as plt

        from repik.plotting import plot_stroboscopic

        fig, axes = plt.subplots(2, 3, figsize=(15, 10))
        lengths = {}
        for j, n in enumerate((3, 4, 5)):
            res = self._search(n, CENTRE, 0.9)
            arm = PlanarArm((1.0,) * n)
            x = sample_loop(Circle(CENTRE, 0.9), 360)
            plot_stroboscopic(
                axes[0, j], arm, res.best.path, x_loop=x, title=f"n = {n}, shortest: {res.best.length_deg:.1f} deg"
            )
            plot_stroboscopic(
                axes[1, j], arm, res.worst.path, x_loop=x, title=f"n = {n}, longest: {res.worst.length_deg:.1f} deg"
            )
            lengths[n] = (res.best.length_deg, res.worst.length_deg)
        fig.tight_layout()
        _savefig(fig, self.out / "fig4.png", dpi=110)
        plt.close(fig)
        return {"lengths_deg": {str(k): v for k, v in lengths.items()}, "files": ["fig4.png"]}

    def _fig5(self) -> dict[str, Any]:
        import matplotlib.pyplot as plt

        from repik.plotting import plot_histogram

        t3 = self.run("table3")
        fig, axes = plt.subplots(2, 3, figsize=(14, 7))
        for ax, row in zip(axes.T.ravel(), t3["rows"], strict=True):
            plot_histogram(
                ax,
                row["delta_deg"],
                title=f"n = {row['n']}, R = {row['R']} ({row['passed']} loops)",
                xlabel="Δ = len(quadratic) - len(linear) [deg]",
            )
        fig.tight_layout()
        _savefig(fig, self.out / "fig5.png", dpi=110)
        plt.close(fig)
        return {"files": ["fig5.png"]}


def summary(result: dict[str, Any]) -> dict[str, Any]:
    """Drop the bulky arrays (per-entry Δ) from a target's result for JSON output."""
    out = dict(result)
    if "rows" in out:
        out["rows"] = [{k: v for k, v in row.items() if k != "delta_deg"} for row in out["rows"]]
    return out


TABLE3_HEADER = [
    "n",
    "R",
    "Δmin ours",
    "Δmin paper",
    "Δmax ours",
    "Δmax paper",
    "all q_init ours (paper)",
    "accepted ours (paper)",
    "passed ours (paper)",
    "Δ > 0 (linear shorter)",
    "collision-free entries",
    "passed, collision-free loops",
    "Δmin collision-free",
    "Δmax collision-free",
]


def _stat(v: np.ndarray, fn: Any) -> float:
    return float(fn(v)) if v.size else float("nan")


def _table3_cell(n: int, R: float, dmin_p: float, dmax_p: float, all_p: int, acc_p: int, pass_p: int) -> dict[str, Any]:
    """One cell of Table 3: both families on the reachable grid entries of one arm and radius."""
    arm = PlanarArm((1.0,) * n)
    loop = Circle(CENTRE, R)
    entries = grid_entries(arm, sample_loop(loop, 360)[0], step_deg=TABLE3_GRID_STEP[n])
    q = entries.q
    free_entry, _ = check_configurations(arm, q)
    lengths = {}
    free_loop = np.ones(len(q), dtype=bool)
    for fam in ("linear", "diagonal-quadratic"):
        res = solve_many(arm, loop, q, family=fam)
        okp, _ = check_paths(arm, res.track.path)
        free_loop &= okp
        lengths[fam] = np.where(res.ok, res.length_deg, np.nan)
    both = np.isfinite(lengths["linear"]) & np.isfinite(lengths["diagonal-quadratic"])
    free = both & free_entry & free_loop
    delta_all = lengths["diagonal-quadratic"] - lengths["linear"]
    delta, delta_free = delta_all[both], delta_all[free]
    return {
        "n": n,
        "R": R,
        "generated": entries.generated,
        "accepted": len(q),
        "accepted_collision_free": int(free_entry.sum()),
        "passed": int(both.sum()),
        "passed_collision_free": int(free.sum()),
        "passed_linear": int(np.isfinite(lengths["linear"]).sum()),
        "passed_quadratic": int(np.isfinite(lengths["diagonal-quadratic"]).sum()),
        "delta_min_deg": _stat(delta, np.min),
        "delta_max_deg": _stat(delta, np.max),
        "delta_median_deg": _stat(delta, np.median),
        "delta_min_collision_free_deg": _stat(delta_free, np.min),
        "delta_max_collision_free_deg": _stat(delta_free, np.max),
        "fraction_linear_shorter": _stat(delta, lambda v: np.mean(v > 0)),
        "delta_deg": delta,
        "paper": {"delta_min": dmin_p, "delta_max": dmax_p, "all": all_p, "accepted": acc_p, "passed": pass_p},
    }


def _table3_line(row: dict[str, Any]) -> list[Any]:
    p = row["paper"]
    return [
        row["n"],
        row["R"],
        row["delta_min_deg"],
        float(p["delta_min"]),
        row["delta_max_deg"],
        float(p["delta_max"]),
        f"{row['generated']} ({p['all']})",
        f"{row['accepted']} ({p['accepted']})",
        f"{row['passed']} ({p['passed']})",
        f"{100 * row['fraction_linear_shorter']:.0f} %",
        row["accepted_collision_free"],
        row["passed_collision_free"],
        row["delta_min_collision_free_deg"],
        row["delta_max_collision_free_deg"],
    ]
