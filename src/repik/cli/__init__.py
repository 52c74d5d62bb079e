"""Command-line interface: ``repik solve | demo | ...``.

Exit codes: 0 for a run whose status is ok, 1 for a failed run (its JSON is still printed), 2 for bad input
(one line on stderr, no traceback).
"""

from __future__ import annotations

import importlib
import sys

import click
import typer

from repik.errors import RepikError

app = typer.Typer(
    name="repik",
    help="Repeatable inverse kinematics of redundant manipulators.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)

#: modules that register commands on ``app`` (one concept a module)
COMMAND_MODULES = ["solve", "search", "reproduce", "compare"]

for _name in COMMAND_MODULES:
    importlib.import_module(f"repik.cli.{_name}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``repik`` script; returns the exit code."""
    args = sys.argv[1:] if argv is None else argv
    try:
        rv = app(args=args, prog_name="repik", standalone_mode=False)
    except click.exceptions.UsageError as exc:
        msg = exc.format_message().replace("\n", " ")
        print(f"repik: error: {msg}", file=sys.stderr)
        return 2
    except click.exceptions.Exit as exc:
        return int(exc.exit_code)
    except click.exceptions.Abort:
        print("repik: aborted", file=sys.stderr)
        return 130
    except RepikError as exc:
        print(f"repik: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("repik: interrupted", file=sys.stderr)
        return 130
    return int(rv or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
