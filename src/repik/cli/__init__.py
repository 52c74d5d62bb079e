"""Command-line interface: ``repik solve | demo | ...``.

Exit codes: 0 for a run whose status is ok, 1 for a failed run (its JSON is still printed), 2 for bad input
(one line on stderr, no traceback).
"""

from __future__ import annotations

import importlib
import os
import sys

import typer

from repik.cli._process import OutputFailed, Stopped, describe_os_error, quiet_stdout, stdout_closed, stop_signals
from repik.errors import InvalidArgumentError, RepikError
from repik.limits import MEMORY_LIMIT_ENV

app = typer.Typer(
    name="repik",
    help="Repeatable inverse kinematics of redundant manipulators.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)

#: modules that register commands on ``app`` (one concept a module)
COMMAND_MODULES = ["solve", "search", "reproduce", "compare", "study", "trajectory", "robots"]

for _name in COMMAND_MODULES:
    importlib.import_module(f"repik.cli.{_name}")


#: library argument names -> command-line options, for error messages
#: (the one place where library names become option names: commands pass the library's errors through)
_OPTION_NAMES = {
    "q_init": "--q-init",
    "q_inits": "--q-init",
    "loop": "loop (--circle/--circle3d/--loop-csv)",
    "loop_csv": "--loop-csv",
    "link_lengths": "--arm",
    "entries": "--samples",
    "samples": "--samples",
    "seed": "--seed",
    "method": "--method",
    "grid_step_deg": "--grid-step",
    "refine": "--refine",
    "points": "--points",
    "region_size": "--region-size",
    "max_iterations": "--max-iterations",
    "family": "--family",
    "gain": "--gain",
    "families": "--families",
    "search_entries": "--search-entries",
    "max_starts": "--starts",
    "gtol": "--gtol",
    "starts": "--q-init",
    "joint_limits": "--joint-limit",
    "step_deg": "--grid-step",
    "region": "--region-size",
    "obstacles": "--obstacles",
    "package_dir": "--package-dir",
    "srdf": "--srdf",
    "tool_direction": "--tool-direction",
    "tool_axis": "--tool-axis",
    "tcp": "--tcp",
    "cycles": "--cycles",
}

# typer's exceptions come from click (older typer) or from its own copy of click (typer >= 0.2x): take them
# from typer itself, so that both work without importing click
_CLICK_ERRORS = tuple(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")
_EXITS = (typer.Exit,)
_ABORTS = (typer.Abort,)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``repik`` script; returns the exit code. Every failure is one line on stderr:
    bad input 2, a failed write (a full disk, a closed stdout) 1, SIGINT 130, SIGTERM 143."""
    args = sys.argv[1:] if argv is None else argv
    if stdout_closed():
        print("repik: error: the standard output is closed (nothing the command prints could be read)", file=sys.stderr)
        return 2
    try:
        with stop_signals():
            rv = app(args=args, prog_name="repik", standalone_mode=False)
    except Stopped as exc:
        print(f"repik: {exc.message}", file=sys.stderr)
        return 128 + exc.signum
    except _EXITS as exc:
        return int(getattr(exc, "exit_code", 0))
    except _ABORTS:
        print("repik: aborted", file=sys.stderr)
        return 130
    except _CLICK_ERRORS as exc:
        msg = " ".join(exc.format_message().split())
        # an empty message (no arguments at all): the usage was printed already; still one line on stderr
        print(f"repik: error: {msg or 'no command given (see repik --help)'}", file=sys.stderr)
        return int(getattr(exc, "exit_code", 2))
    except InvalidArgumentError as exc:
        # name the command-line option rather than the library's argument where they differ
        option = _OPTION_NAMES.get(exc.argument, exc.argument)
        print(f"repik: error: {option}: {' '.join(exc.message.split())}", file=sys.stderr)
        return 2
    except RepikError as exc:
        print(f"repik: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except OutputFailed as exc:
        if exc.error.filename is None:
            quiet_stdout()
        print(f"repik: error: {describe_os_error(exc.error)}", file=sys.stderr)
        return 1
    except MemoryError:
        print(
            f"repik: error: out of memory: the machine refused an allocation within the size limit "
            f"({MEMORY_LIMIT_ENV}={os.environ.get(MEMORY_LIMIT_ENV, 'unset')}); lower the sizes or the limit",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        print("repik: interrupted", file=sys.stderr)
        return 130
    return int(rv or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
