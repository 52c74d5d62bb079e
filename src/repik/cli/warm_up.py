"""``repik warm-up``: compile repik's kernels once, before the first real run."""

from __future__ import annotations

from typing import Annotated

import typer

from repik.cli._common import console, err_console, kv_table, print_json, progress_bar
from repik.cli.options import command


@command("warm-up")
def warm_up_cmd(
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object with the stages.")] = False,
) -> int:
    """Compile (or load from numba's cache) every kernel repik runs: planar arms, URDF arms (position and pose
    tasks), the self-collision check. Later runs in any process then start without compiling."""
    from repik._kernel_cache import cache_dir
    from repik.warmup import warm_up

    with progress_bar(err_console.is_terminal) as update:
        stages = warm_up(progress=update)
    where = cache_dir() or "numba's __pycache__ folders next to repik's sources"
    if json_out:
        print_json(
            {
                "cache": where,
                "stages": [{"name": s.name, "seconds": s.seconds, "compiled": s.compiled} for s in stages],
                "seconds": sum(s.seconds for s in stages),
            }
        )
        return 0
    rows = []
    for s in stages:
        done = f"compiled {len(s.compiled)} kernels" if s.compiled else "from the cache"
        rows.append((s.name, f"{s.seconds:.1f} s ({done})"))
    rows.append(("total", f"{sum(s.seconds for s in stages):.1f} s; kernels cached in {where}"))
    console.print(kv_table("repik warm-up", rows))
    return 0
