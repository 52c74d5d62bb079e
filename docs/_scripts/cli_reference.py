"""The command-line reference, made from the typer app when the site is built (markdown-exec runs this)."""

from __future__ import annotations

import html

import typer

from repik.cli import app


def _cell(text: str) -> str:
    return html.escape(" ".join(text.split())).replace("|", "\\|")


def _option_rows(command: object, ctx: object) -> list[str]:
    rows = []
    for param in command.params:  # type: ignore[attr-defined]
        if getattr(param, "hidden", False):
            continue
        record = param.get_help_record(ctx)
        if record is None:  # an argument
            rows.append(f"| `{param.name.upper()}` | argument{' (required)' if param.required else ''} |")
            continue
        names, help_text = record
        rows.append(f"| `{' '.join(names.split())}` | {_cell(help_text)} |")
    return rows


def render() -> str:
    """Markdown: one section for each command, its help, usage and options."""
    group = typer.main.get_command(app)
    root = typer.Context(group, info_name="repik")
    out = [f"{_cell(group.help or '')}\n"]
    for name in sorted(group.commands):
        command = group.commands[name]
        ctx = typer.Context(command, info_name=name, parent=root)
        usage = " ".join(command.collect_usage_pieces(ctx))
        out.append(f"## `repik {name}`\n\n{command.help or ''}\n\n```\nrepik {name} {usage}\n```\n")
        out.append("| option | description |\n|---|---|\n" + "\n".join(_option_rows(command, ctx)) + "\n")
    return "\n".join(out)


if __name__ == "__main__":
    print(render())
