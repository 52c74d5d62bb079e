"""Screenshots of a page in headless Chromium (the browser test and the README picture use them).

Chromium runs with a fresh, empty profile, without a sandbox or GPU (WebGL through its software renderer),
without network services, and with a *virtual time budget*: the page's clocks run for that many milliseconds
of virtual time before the screenshot, so two budgets show two times of an animation.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from repik._atomic import atomic_path
from repik.errors import InvalidArgumentError

__all__ = ["CHROMIUM_NAMES", "find_chromium", "screenshot"]

#: program names tried, in order
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--enable-unsafe-swiftshader",
)


def find_chromium() -> str | None:
    """The path of a Chromium (or Chrome) program on ``PATH``, or None."""
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    page: str | os.PathLike[str],
    png: str | os.PathLike[str],
    *,
    virtual_time_ms: int = 2000,
    size: tuple[int, int] = (1200, 800),
    timeout: float = 180.0,
) -> Path:
    """Open ``page`` (a local HTML file) in headless Chromium and save what it shows after ``virtual_time_ms``
    of virtual time to ``png`` (``size`` = width, height in pixels). Raises :class:`InvalidArgumentError`
    naming ``page`` or ``png`` for bad paths, ``RuntimeError`` when Chromium is missing or fails."""
    src = Path(page).resolve()
    if not src.is_file():
        raise InvalidArgumentError("page", f"no file at {src}")
    out = Path(png).resolve()
    if out.suffix.lower() != ".png" or not out.parent.is_dir():
        raise InvalidArgumentError("png", f"{out} must be a .png file in an existing folder")
    program = find_chromium()
    if program is None:
        raise RuntimeError(f"no Chromium on PATH (tried {', '.join(CHROMIUM_NAMES)})")
    with tempfile.TemporaryDirectory(prefix="repik-chromium-") as profile, atomic_path(out) as tmp:
        cmd = [
            program,
            *_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={int(virtual_time_ms)}",
            f"--screenshot={tmp}",
            src.as_uri(),
        ]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
        if not tmp.is_file() or tmp.stat().st_size == 0:  # the old screenshot, if any, stays
            tail = "\n".join((done.stderr or "").strip().splitlines()[-5:])
            raise RuntimeError(f"Chromium wrote no screenshot (exit {done.returncode}): {tail}")
    return out
