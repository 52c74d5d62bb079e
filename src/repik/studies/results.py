"""Reading a study database: the summary of Table 3, exports (CSV, Parquet) and plots.

:func:`read_summary` gives per cell the best and worst loops and the counts of Table 3 (generated, accepted,
passed), and the differences between families ``Delta = len(family 2) - len(family 1)`` on the entries that
passed with both; :func:`export_results` writes CSV and Parquet files, :func:`plot_results` the plots
(shortest loop length against the radius, histograms of Delta). A partial study can be read at any time.
"""

from __future__ import annotations

import csv
import json
import math
import sqlite3
from pathlib import Path
from typing import Any

import numpy as np

from repik._atomic import atomic_path, atomic_write, save_figure
from repik.studies.compute import RESULT_COLUMNS
from repik.studies.store import reading

__all__ = ["export_results", "plot_results", "read_rows", "read_summary"]

#: columns of ``cells.csv``
CELL_COLUMNS = (
    "cell_index",
    "arm_links",
    "task",
    "loop_kind",
    "radius",
    "family",
    "points",
    "region_size",
    "delta_deg",
    "generated",
    "entries",
    "accepted",
    "passed",
    "best_length_deg",
    "worst_length_deg",
    "mean_length_deg",
    "best_q_init_deg",
    "worst_q_init_deg",
    "loop",
    "cell_key",
)
#: columns of ``deltas.csv``
DELTA_COLUMNS = ("families", "arm_links", "loop", "radius", "delta_min_deg", "delta_max_deg", "delta_mean_deg",
                 "generated", "accepted", "passed_both", "group_key")  # fmt: skip


def read_rows(db: str | Path) -> list[dict[str, Any]]:
    """Every row of ``results`` as a dict (JSON columns kept as text), ordered by cell and entry.

    Parameters
    ----------
    db : str or Path
        The database written by :func:`run_sweep`.

    Returns
    -------
    list of dict
        One dict per row, keyed by :data:`RESULT_COLUMNS`.
    """
    with reading(db) as conn:
        cur = conn.execute(f"SELECT {', '.join(RESULT_COLUMNS)} FROM results ORDER BY cell_index, entry_index")
        return [dict(zip(RESULT_COLUMNS, r, strict=True)) for r in cur]


# -- the summary ---------------------------------------------------------------------------------------------
def _loop_summary(row: tuple[Any, ...] | None) -> dict[str, Any] | None:
    if row is None:
        return None
    return {"entry_index": row[0], "length_deg": row[1], "q_init_deg": json.loads(row[2]), "closure_deg": row[3]}


def _extreme(conn: sqlite3.Connection, key: str, order: str) -> dict[str, Any] | None:
    """The shortest (``order="ASC"``) or longest passed loop of a cell."""
    row = conn.execute(
        "SELECT entry_index, length_deg, q_init_deg, closure_deg FROM results"
        f" WHERE cell_key = ? AND passed = 1 ORDER BY length_deg {order}, entry_index LIMIT 1",
        (key,),
    ).fetchone()
    return _loop_summary(row)


def _cells(conn: sqlite3.Connection) -> list[dict[str, Any]]:
    """Per cell: parameters, counts (generated, entries, rows, accepted, passed), best and worst loops."""
    stats = {
        r[0]: r[1:]
        for r in conn.execute(
            "SELECT cell_key, COUNT(*), SUM(accepted), SUM(passed), AVG(CASE WHEN passed = 1 THEN length_deg END)"
            " FROM results GROUP BY cell_key"
        )
    }
    done = {r[0]: r[1] for r in conn.execute("SELECT cell_key, COUNT(*) FROM chunks GROUP BY cell_key")}
    cells = []
    for key, index, group, params_json, family, radius, generated, entries, n_chunks in conn.execute(
        "SELECT cell_key, cell_index, group_key, params, family, radius, generated, entries, chunks"
        " FROM cells ORDER BY cell_index"
    ).fetchall():
        params = json.loads(params_json)
        rows, accepted, passed, mean = stats.get(key, (0, 0, 0, None))
        best, worst = _extreme(conn, key, "ASC"), _extreme(conn, key, "DESC")
        cells.append(
            {
                "cell_index": index,
                "cell_key": key,
                "group_key": group,
                "arm_links": params["arm"]["links"],
                "task": params["arm"]["task"],
                "loop": params["loop"],
                "loop_kind": params["loop"]["kind"],
                "radius": radius,
                "family": family,
                "points": params["points"],
                "region_size": params["region_size"],
                "delta_deg": params["delta_deg"],
                "generated": generated,
                "entries": entries,
                "rows": int(rows or 0),
                "chunks": n_chunks,
                "chunks_done": int(done.get(key, 0)),
                "accepted": int(accepted or 0),
                "passed": int(passed or 0),
                "best_length_deg": None if best is None else best["length_deg"],
                "worst_length_deg": None if worst is None else worst["length_deg"],
                "mean_length_deg": mean,
                "best": best,
                "worst": worst,
            }
        )
    return cells


def _passed_lengths(conn: sqlite3.Connection, cell_key: str) -> dict[int, float]:
    query = "SELECT entry_index, length_deg FROM results WHERE cell_key = ? AND passed = 1"
    return {int(i): float(v) for i, v in conn.execute(query, (cell_key,))}


def _deltas(conn: sqlite3.Connection, cells: list[dict[str, Any]], families: list[str]) -> list[dict[str, Any]]:
    """Table 3 for every group with two or more families: Delta = len(other) - len(first family)."""
    by_group: dict[str, dict[str, dict[str, Any]]] = {}
    for c in cells:
        by_group.setdefault(c["group_key"], {})[c["family"]] = c
    out = []
    for group, fams in by_group.items():
        present = [f for f in families if f in fams]
        if len(present) < 2:
            continue
        base = fams[present[0]]
        lengths = {f: _passed_lengths(conn, fams[f]["cell_key"]) for f in present}
        for f in present[1:]:
            both = sorted(set(lengths[f]) & set(lengths[present[0]]))
            delta = np.array([lengths[f][i] - lengths[present[0]][i] for i in both])
            out.append(
                {
                    "group_key": group,
                    "arm_links": base["arm_links"],
                    "loop": base["loop"],
                    "radius": base["radius"],
                    "points": base["points"],
                    "region_size": base["region_size"],
                    "delta_deg": base["delta_deg"],
                    "families": [present[0], f],
                    "generated": base["generated"],
                    "accepted": base["accepted"],
                    "passed_both": len(both),
                    "delta_min_deg": float(delta.min()) if delta.size else None,
                    "delta_max_deg": float(delta.max()) if delta.size else None,
                    "delta_mean_deg": float(delta.mean()) if delta.size else None,
                    "delta_values_deg": delta.tolist(),
                }
            )
    return out


def read_summary(db: str | Path) -> dict[str, Any]:
    """Per cell: parameters, counts (generated, entries, rows, accepted, passed), the best and worst loops;
    per group of cells differing only in family: Delta = len(f) - len(first family) on the entries that passed
    with both (Table 3: Delta_min, Delta_max and the counts); and the state of the sweep.

    Parameters
    ----------
    db : str or Path
        A study database (:func:`run_sweep` writes it); it may be incomplete.

    Returns
    -------
    dict
        ``cells``, ``deltas`` and the sweep's state.
    """
    with reading(db) as conn:
        name, study_hash, families_json, version = conn.execute(
            "SELECT name, hash, families, repik_version FROM study WHERE id = 1"
        ).fetchone()
        families = json.loads(families_json)
        cells = _cells(conn)
        deltas = _deltas(conn, cells, families)
        n_rows = conn.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        n_chunks_done = conn.execute("SELECT COUNT(*) FROM chunks").fetchone()[0]
    chunks_total = sum(c["chunks"] for c in cells)
    return {
        "study": name,
        "hash": study_hash,
        "repik_version": version,
        "families": families,
        "entries": int(n_rows),
        "entries_total": sum(c["entries"] for c in cells),
        "chunks_done": int(n_chunks_done),
        "chunks_total": chunks_total,
        "complete": n_chunks_done == chunks_total,
        "cells": cells,
        "deltas": deltas,
    }


# -- exports -------------------------------------------------------------------------------------------------
def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    with atomic_write(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(["" if v is None else v for v in row] for row in rows)


def _write_parquet(path: Path, rows: list[dict[str, Any]]) -> str | None:
    """``results.parquet`` (typed columns); returns why it was skipped, or None."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return "results.parquet: pyarrow is not installed (pip install 'repik[study]')"
    types = {
        "entry_index": pa.int64(),
        "cell_index": pa.int64(),
        "radius": pa.float64(),
        "points": pa.int64(),
        "region_size": pa.int64(),
        "delta_deg": pa.float64(),
        "max_iterations": pa.int64(),
        "accepted": pa.bool_(),
        "passed": pa.bool_(),
        "length_deg": pa.float64(),
        "closure_deg": pa.float64(),
        "iterations": pa.int64(),
        "seconds": pa.float64(),
    }
    schema = pa.schema([(c, types.get(c, pa.string())) for c in RESULT_COLUMNS])
    data = {c: [r[c] for r in rows] for c in RESULT_COLUMNS}
    for c in ("accepted", "passed"):
        data[c] = [bool(v) for v in data[c]]
    with atomic_path(path) as tmp:
        pq.write_table(pa.Table.from_pydict(data, schema=schema), tmp)
    return None


def _cell_value(c: dict[str, Any], k: str) -> Any:
    if k in ("best_q_init_deg", "worst_q_init_deg"):
        s = c[k.split("_", 1)[0]]
        return None if s is None else json.dumps(s["q_init_deg"])
    if k in ("arm_links", "loop"):
        return json.dumps(c[k])
    return c[k]


def _delta_value(d: dict[str, Any], k: str) -> Any:
    return json.dumps(d[k]) if k in ("families", "arm_links", "loop") else d[k]


def export_results(db: str | Path, out: str | Path, *, summary: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write ``results.csv`` and ``results.parquet`` (every row), ``cells.csv`` (the summary per cell) and
    ``deltas.csv`` (Table 3) into ``out``.

    Parameters
    ----------
    db : str or Path
        The database.
    out : str or Path
        The folder to write into (created when missing).
    summary : dict, optional
        :func:`read_summary` of ``db``, when already read.

    Returns
    -------
    dict
        ``{"files": [...], "skipped": [...]}``: what was written, and what was not and why (no pyarrow).
    """
    out = Path(out)
    summary = summary if summary is not None else read_summary(db)
    rows = read_rows(db)
    files: list[str] = []
    skipped: list[str] = []
    cols: list[str] = list(RESULT_COLUMNS)
    _write_csv(out / "results.csv", cols, [[r[c] for c in cols] for r in rows])
    files.append(str(out / "results.csv"))
    why = _write_parquet(out / "results.parquet", rows)
    if why is None:
        files.append(str(out / "results.parquet"))
    else:
        skipped.append(why)
    cell_rows = [[_cell_value(c, k) for k in CELL_COLUMNS] for c in summary["cells"]]
    _write_csv(out / "cells.csv", list(CELL_COLUMNS), cell_rows)
    files.append(str(out / "cells.csv"))
    if summary["deltas"]:
        delta_rows = [[_delta_value(d, k) for k in DELTA_COLUMNS] for d in summary["deltas"]]
        _write_csv(out / "deltas.csv", list(DELTA_COLUMNS), delta_rows)
        files.append(str(out / "deltas.csv"))
    return {"files": files, "skipped": skipped}


# -- plots ---------------------------------------------------------------------------------------------------
def _series_label(c: dict[str, Any]) -> str:
    links = ",".join(f"{v:g}" for v in c["arm_links"])
    centre = c["loop"].get("center")
    where = f" c=({centre[0]:g}, {centre[1]:g})" if centre else ""
    orient = c["loop"].get("orientation_deg")
    where += f" φ={orient:g}°" if orient is not None else ""
    return f"arm ({links}){where} {c['family']}"


def _length_curves(summary: dict[str, Any]) -> dict[str, list[tuple[float, float]]]:
    """One curve (R, shortest passed loop) per arm, centre, orientation, family and method settings."""
    several = len({(x["points"], x["region_size"], x["delta_deg"]) for x in summary["cells"]}) > 1
    curves: dict[str, list[tuple[float, float]]] = {}
    for c in summary["cells"]:
        if c["radius"] is None or c["best_length_deg"] is None:
            continue
        label = _series_label(c)
        if several:
            label += f" S={c['points']} N={c['region_size']} δ={c['delta_deg']:g}"
        curves.setdefault(label, []).append((c["radius"], c["best_length_deg"]))
    return {k: sorted(v) for k, v in curves.items()}


def _plot_lengths(plt: Any, summary: dict[str, Any], path: Path) -> bool:
    curves = _length_curves(summary)
    if not curves:
        return False
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, pts in curves.items():
        r, length = zip(*pts, strict=True)
        ax.plot(r, length, "o-", lw=1.2, ms=4, label=label)
    ax.set_xlabel("circle radius R")
    ax.set_ylabel("shortest repeatable loop [deg]")
    ax.set_title(f"{summary['study']}: loop length against R", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
    return True


def _plot_deltas(plt: Any, summary: dict[str, Any], path: Path) -> bool:
    from repik.plotting import plot_histogram

    deltas = [d for d in summary["deltas"] if d["delta_values_deg"]]
    if not deltas:
        return False
    cols = min(3, len(deltas))
    rows = math.ceil(len(deltas) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    for ax, d in zip(axes.ravel(), deltas, strict=False):
        links = ",".join(f"{v:g}" for v in d["arm_links"])
        radius = "" if d["radius"] is None else f" R={d['radius']:g}"
        plot_histogram(
            ax,
            d["delta_values_deg"],
            bins=20,
            title=f"n={len(d['arm_links'])} ({links}){radius}",
            xlabel=f"Δ = len({d['families'][1]}) − len({d['families'][0]}) [deg]",
        )
    for ax in axes.ravel()[len(deltas) :]:
        ax.axis("off")
    fig.tight_layout()
    save_figure(fig, path)
    return True


def plot_results(summary: dict[str, Any], out: str | Path) -> list[str]:
    """``length_vs_radius.png`` (shortest passed loop of each circle cell against R, one line per arm,
    centre and family; the relation of Fig. 2) and ``delta_histograms.png`` (Delta per group, Fig. 5).

    Parameters
    ----------
    summary : dict
        :func:`read_summary` of a database.
    out : str or Path
        The folder to write into.

    Returns
    -------
    list of str
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    files: list[str] = []
    for name, plot in (("length_vs_radius.png", _plot_lengths), ("delta_histograms.png", _plot_deltas)):
        if plot(plt, summary, out / name):
            files.append(str(out / name))
    return files
