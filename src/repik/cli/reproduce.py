"""``repik reproduce``: every table and figure of section 5, one command each."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from repik.cli import app
from repik.cli._common import console, err_console, print_json, progress_bar
from repik.cli.options import prepare_output_dir
from repik.errors import InvalidArgumentError
from repik.limits import check_samples
from repik.paper.reproduce import TARGETS, Reproduction, summary


@app.command("reproduce")
def reproduce_cmd(
    target: Annotated[str, typer.Argument(help="fig2 | table1 | table2 | table3 | fig3 | fig4 | fig5 | all")],
    out: Annotated[Path, typer.Option("--out", help="Folder for the tables (Markdown, CSV) and figures (PNG).")] = Path(
        "reproduction"
    ),
    samples: Annotated[int, typer.Option("--samples", help="Random entries per entry search.")] = 300,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the entry searches.")] = 0,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object with the numbers.")] = False,
) -> int:
    """Regenerate the paper's section 5 (tables as Markdown and CSV, figures as PNG)."""
    targets = list(TARGETS) if target == "all" else [target]
    if any(t not in TARGETS for t in targets):
        raise InvalidArgumentError("TARGET", f"unknown target {target!r}; choose one of {', '.join(TARGETS)}, all")
    if samples < 1:
        raise InvalidArgumentError("--samples", f"must be at least 1, got {samples}")
    if seed < 0:
        raise InvalidArgumentError("--seed", f"must be at least 0, got {seed}")
    # the largest searches of section 5 (n = 5, a planar position task): refused before --out is created
    check_samples("--samples", samples, count=samples, n=5, m=2)
    prepare_output_dir(out, "--out")
    results: dict[str, Any] = {}
    with progress_bar(err_console.is_terminal) as update:
        rep = Reproduction(out, samples=samples, seed=seed, progress=update)
        for i, t in enumerate(targets):
            results[t] = summary(rep.run(t))
            if update is not None:
                update("targets", i + 1, len(targets))
            if not json_out:
                files = ", ".join(str(out / f) for f in results[t].get("files", []))
                console.print(f"[bold]{t}[/bold] done in {results[t]['seconds']:.1f} s: {files}")
    if json_out:
        print_json(results)
    return 0
