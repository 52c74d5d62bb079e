"""MkDocs hook: the environment the pages' executed code blocks run in.

The ``repik`` command of the shell blocks is the one of the Python running MkDocs (its ``bin`` folder first on
``PATH``), rich tables are 110 columns wide, matplotlib draws without a display, and the helpers of
``docs/_scripts`` are importable.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

SCRIPTS = Path(__file__).resolve().parents[1] / "_scripts"


def on_config(config: Any, **_: Any) -> Any:
    """Set the variables before any page runs its code."""
    bindir = str(Path(sys.executable).parent)
    os.environ["PATH"] = bindir + os.pathsep + os.environ.get("PATH", "")
    os.environ["COLUMNS"] = "110"
    os.environ["MPLBACKEND"] = "Agg"
    os.environ.setdefault("NO_COLOR", "1")
    src = str(Path(config["config_file_path"]).resolve().parent / "src")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (src, os.environ.get("PYTHONPATH")) if p)
    if str(SCRIPTS) not in sys.path:
        sys.path.insert(0, str(SCRIPTS))
    return config
