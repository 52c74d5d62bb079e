"""``repik robots``: the robots ``--robot NAME`` knows (example-robot-data's fixed-base arms), with their joints,
tip frame, ready configuration and source, and whether example-robot-data is installed."""

from __future__ import annotations

from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from repik.cli._common import console, print_json
from repik.cli.options import command
from repik.robots.registry import ERD_VERSION, INSTALL_HINT, ROBOTS, RobotSpec, erd_version


def _ready_text(spec: RobotSpec) -> str:
    """The ready configuration as the command line reads it (degrees, metres for a track's joint, the first),
    to 0.01 (the JSON has every digit)."""
    parts = [f"{v:.2f}".rstrip("0").rstrip(".") for v in spec.ready]
    if spec.track is not None:
        parts[0] += " m"
    return ", ".join(parts)


def robots_payload() -> dict[str, Any]:
    """The JSON of ``repik robots``: the installed example-robot-data (None if absent) and one record a robot."""
    version = erd_version()
    return {
        "example_robot_data": version,
        "table_made_from": f"example-robot-data {ERD_VERSION}",
        "install": None if version is not None else INSTALL_HINT,
        "robots": [
            {
                "name": spec.name,
                "description": spec.description,
                "n": spec.n,
                "tip": spec.tip,
                "joint_units": ["m" if spec.track is not None and i == 0 else "deg" for i in range(spec.n)],
                "ready": list(spec.ready),
                "ready_source": spec.ready_source,
                "urdf": spec.urdf,
                "srdf": spec.srdf,
                "source": spec.source,
            }
            for spec in ROBOTS.values()
        ],
    }


@command("robots")
def robots_cmd(
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    verbose: Annotated[bool, typer.Option("--verbose", help="Add where each ready configuration comes from.")] = False,
) -> int:
    """The robots --robot NAME knows: joints, tip frame, ready configuration (deg; m for a track) and source."""
    payload = robots_payload()
    if json_out:
        print_json(payload)
        return 0
    version = payload["example_robot_data"]
    title = f"repik robots: example-robot-data {version} installed" if version else "repik robots"
    table = Table(title=title, title_justify="left")
    for column in ("name", "n", "tip", "ready [deg]", "SRDF", f"URDF (example-robot-data {ERD_VERSION})"):
        table.add_column(escape(column), overflow="fold")
    if verbose:
        table.add_column("ready from", overflow="fold")
    for spec in ROBOTS.values():
        row = [spec.name, str(spec.n), spec.tip, _ready_text(spec), "yes" if spec.srdf else "no", spec.urdf]
        table.add_row(*(escape(c) for c in row), *([escape(spec.ready_source)] if verbose else []))
    console.print(table)
    if version is None:
        console.print(f"example-robot-data is not installed: {escape(INSTALL_HINT)}")
    return 0
