"""Helpers for the pages' executed blocks: a command with what it printed, figures inlined.

Everything a page shows as output comes from running it while the site is built: :func:`shell` runs a command
line and prints it with its output (and the pictures it wrote, inlined); :func:`figure` inlines a matplotlib
figure as SVG.
"""

from __future__ import annotations

import base64
import io
import os
import shlex
import subprocess
import tempfile
from pathlib import Path

#: a folder for the files the pages' commands write (pictures, pages, CSV): outside the docs tree
WORK = Path(tempfile.mkdtemp(prefix="repik-docs-"))
#: the repository's folders that the pages' commands read files from (linked into :data:`WORK`)
READ_FOLDERS = ("examples", "tests")


def img(path: Path, alt: str) -> str:
    """An ``<img>`` element with the PNG at ``path`` inlined."""
    return _img(path, alt)


def browser_picture(page: Path, alt: str, *, virtual_time_ms: int = 4000) -> str:
    """A screenshot of the web page ``page`` in headless Chromium, inlined; a note when Chromium is missing."""
    from repik.viewer.browser import screenshot

    try:
        png = screenshot(page, page.with_suffix(".png"), virtual_time_ms=virtual_time_ms, size=(1200, 700))
    except RuntimeError as err:
        return f'!!! note "No picture"\n    The screenshot needs Chromium: {err}'
    return _img(png, alt)


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{alt}" src="data:image/png;base64,{data}" style="max-width:100%">'


def shell(
    command: str,
    *,
    images: tuple[str, ...] = (),
    check: int | None = 0,
    alt: str = "",
    env: dict[str, str] | None = None,
) -> str:
    """Run ``command`` (a shell line; ``$WORK`` is the folder :data:`WORK`): Markdown of it with its output.

    (The pages print what the helpers return: markdown-exec captures the ``print`` of the block itself.)

    ``images``: files (relative to ``$WORK``) the command writes, shown after the output. ``check``: the exit
    code the command must return (``None``: any); another code stops the build with the output. ``env``:
    variables the command line uses (shown by name, as the reader would have set them).
    """
    env = dict(os.environ, WORK=str(WORK), **(env or {}))
    shown = command.replace("$WORK/", "")
    # run in WORK with the command as shown, so that what it prints (a rich table's cells too) names its files
    # as the reader's command does; the repository's files are reached through links in WORK
    _link_repository(Path.cwd())
    proc = subprocess.run(["bash", "-c", shown], capture_output=True, text=True, env=env, cwd=WORK, check=False)
    output = (proc.stdout + proc.stderr).rstrip()
    if check is not None and proc.returncode != check:
        raise RuntimeError(f"{command!r} exited {proc.returncode} (expected {check}):\n{output}")
    parts = [f"```console\n$ {shown}\n{output}\n```\n"]
    parts += [_img(WORK / name, alt or name) + "\n" for name in images]
    return "\n".join(parts)


def _link_repository(root: Path) -> None:
    """Links in :data:`WORK` to the repository's folders the commands read (:data:`READ_FOLDERS` of ``root``):
    ``examples/...`` resolves there as it does in a checkout."""
    for name in READ_FOLDERS:
        link = WORK / name
        if (root / name).is_dir() and not link.is_symlink():
            link.symlink_to(root / name, target_is_directory=True)


def figure(fig: object) -> str:
    """A matplotlib figure as inline SVG; the figure is closed."""
    import matplotlib.pyplot as plt

    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight")  # type: ignore[attr-defined]
    plt.close(fig)  # type: ignore[arg-type]
    svg = buf.getvalue()
    return svg[svg.index("<svg"):]


def quote(path: str | Path) -> str:
    """``path`` quoted for a shell line."""
    return shlex.quote(str(path))
