"""``repik sweep`` and ``repik results``: a study file run into an SQLite database, and its results."""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from repik.cli._common import console, err_console, kv_table, print_json, progress_bar
from repik.cli.options import command, named_errors, prepare_output_dir
from repik.errors import InvalidArgumentError
from repik.studies import (
    SweepInterrupted,
    SweepReport,
    export_results,
    load_study,
    plot_results,
    read_summary,
    run_sweep,
)

#: library argument names -> options of these commands
_OPTIONS = {"db": "--db", "dask": "--dask", "workers": "--workers", "max_chunks": "--max-chunks"}


@command("sweep")
def sweep_cmd(
    study: Annotated[Path, typer.Argument(help="The study file (TOML), e.g. examples/radius-sweep.toml.")],
    db: Annotated[Path | None, typer.Option("--db", help="SQLite database (default: STUDY with .db).")] = None,
    dask: Annotated[
        str | None, typer.Option("--dask", help="'local' (a LocalCluster here) or a scheduler, tcp://host:8786.")
    ] = None,
    workers: Annotated[int | None, typer.Option("--workers", help="Workers of --dask local (default: CPUs).")] = None,
    max_chunks: Annotated[int | None, typer.Option("--max-chunks", help="Stop after N chunks this run.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> int:
    """Run a study into an SQLite database: resumable (rerun the same command), safe to kill, on Dask if asked."""
    spec = load_study(study)
    db_path = db if db is not None else study.with_suffix(".db")
    if workers is not None and dask != "local":
        raise InvalidArgumentError("--workers", "is for --dask local")
    if max_chunks is not None and max_chunks < 0:
        raise InvalidArgumentError("--max-chunks", f"must be non-negative, got {max_chunks}")
    try:
        with progress_bar(err_console.is_terminal, entries=True) as progress:
            update = None if progress is None else (lambda done, total: progress(f"sweep {spec.name}", done, total))
            report = named_errors(
                lambda: run_sweep(spec, db_path, dask=dask, workers=workers, max_chunks=max_chunks, progress=update),
                _OPTIONS,
            )
    except SweepInterrupted as exc:  # before the first chunk: nothing was committed
        print(f"repik: {_stopped_by(exc.signal_name)} before any chunk was committed", file=sys.stderr)
        return 128 + exc.signal_number
    if json_out:
        print_json(report.as_dict())
    else:
        _print_report(report)
    if report.interrupted:
        print(
            f"repik: {_stopped_by(report.stopped_by)} after committing {report.chunks_run} chunk(s) this run; "
            "rerun the same command to resume",
            file=sys.stderr,
        )
        return 128 + int(getattr(signal, report.stopped_by or "SIGINT"))
    return 0


def _stopped_by(signal_name: str | None) -> str:
    return "interrupted" if signal_name in (None, "SIGINT") else f"stopped by {signal_name}"


def _print_report(report: SweepReport) -> None:
    rows = [
        ("study", report.study),
        ("database", report.db),
        ("backend", f"{report.backend} ({report.workers} worker{'s' if report.workers != 1 else ''})"),
        ("cells", str(report.cells)),
        ("chunks done / total", f"{report.chunks_done} / {report.chunks_total} ({report.chunks_run} this run)"),
        ("entries done / total", f"{report.entries_done} / {report.entries_total}"),
        ("time this run [s]", f"{report.seconds:.1f}"),
    ]
    if report.entries_run:
        rows.append(("entries per second", f"{report.entries_per_second:.2f}"))
    console.print(kv_table("repik sweep", rows))


def _fmt(v: Any, digits: int = 2) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def _cells_table(summary: dict[str, Any]) -> Table:
    table = Table(title=f"{summary['study']}: cells", title_justify="left")
    for col in ("#", "arm", "loop", "family", "generated", "accepted", "passed", "best [deg]", "worst [deg]"):
        table.add_column(escape(col), justify="right" if col not in ("arm", "loop", "family") else "left")
    for c in summary["cells"]:
        loop = c["loop"]
        if c["loop_kind"] == "circle":
            where = f"circle ({loop['center'][0]:g},{loop['center'][1]:g}) R={loop['radius']:g}"
        elif c["loop_kind"] == "ellipse":
            where = f"ellipse ({loop['center'][0]:g}, {loop['center'][1]:g}) {loop['semi_axes']}"
        else:
            where = f"polyline ({len(loop['waypoints'])} points)"
        done = "" if c["rows"] == c["entries"] else f" ({c['rows']}/{c['entries']} rows)"
        table.add_row(
            str(c["cell_index"]),
            ",".join(f"{v:g}" for v in c["arm_links"]),
            escape(where),
            c["family"] + done,
            str(c["generated"]),
            str(c["accepted"]),
            str(c["passed"]),
            _fmt(c["best_length_deg"]),
            _fmt(c["worst_length_deg"]),
        )
    return table


def _deltas_table(summary: dict[str, Any]) -> Table:
    table = Table(title="Δ = len(family 2) − len(family 1) on the same entries (Table 3)", title_justify="left")
    for col in ("n", "loop", "families", "Δmin [deg]", "Δmax [deg]", "generated", "accepted", "passed both"):
        table.add_column(escape(col), justify="left" if col in ("loop", "families") else "right")
    for d in summary["deltas"]:
        loop = d["loop"]
        where = f"R={loop['radius']:g}" if "radius" in loop else loop["kind"]
        table.add_row(
            str(len(d["arm_links"])),
            where,
            " → ".join(d["families"]),
            _fmt(d["delta_min_deg"]),
            _fmt(d["delta_max_deg"]),
            str(d["generated"]),
            str(d["accepted"]),
            str(d["passed_both"]),
        )
    return table


@command("results")
def results_cmd(
    db: Annotated[Path, typer.Argument(help="The database written by repik sweep.")],
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    out: Annotated[Path | None, typer.Option("--out", help="Folder for CSV, Parquet and the plots (PNG).")] = None,
) -> int:
    """Per cell the best and worst loops and the counts; Δ between families; exports and plots with --out."""
    summary = named_errors(lambda: read_summary(db), {"db": "DB"})
    files, skipped = ([], []) if out is None else named_errors(lambda: _write_out(db, out, summary), {"db": "DB"})
    if json_out:
        payload = dict(summary)
        payload["deltas"] = [{k: v for k, v in d.items() if k != "delta_values_deg"} for d in summary["deltas"]]
        payload["files"] = files
        payload["skipped"] = skipped
        print_json(payload)
        return 0
    state = "complete" if summary["complete"] else f"{summary['chunks_done']}/{summary['chunks_total']} chunks done"
    console.print(f"[bold]{escape(summary['study'])}[/bold]: {summary['entries']} rows, {state}", highlight=False)
    console.print(_cells_table(summary))
    if summary["deltas"]:
        console.print(_deltas_table(summary))
    for f in files:
        console.print(f"wrote {escape(f)}", highlight=False)
    for s in skipped:
        console.print(f"skipped {escape(s)}", highlight=False)
    return 0


def _write_out(db: Path, out: Path, summary: dict[str, Any]) -> tuple[list[str], list[str]]:
    """The exports and plots of ``--out`` (the folder is checked first): files written, files skipped."""
    prepare_output_dir(out, "--out")
    exported = export_results(db, out, summary=summary)
    return exported["files"] + plot_results(summary, out), exported["skipped"]
