"""Where numba keeps repik's compiled kernels, chosen before any kernel is defined; and compile failures.

numba caches a ``cache=True`` kernel in the ``__pycache__`` folder next to its source file, else in a folder under
the user's home; when neither is writable it refuses to define the kernel at import time. Import this module
before any kernel is defined (every kernel module of repik does; numba re-reads its configuration when it was
imported first) and the cache goes, in this order, to:

1. ``NUMBA_CACHE_DIR`` when set (numba's own variable, respected as it is);
2. ``REPIK_CACHE_DIR`` when set;
3. the package's own ``__pycache__`` folders when they are writable (numba's default, nothing changed);
4. ``~/.cache/numba`` style user folder when the home directory is writable (numba's default fallback);
5. otherwise a folder ``repik-numba-<uid>`` in the system's temporary directory, said in one line on stderr.

:func:`compiled_call` turns a numba compile error into :class:`KernelCompileError`, a one-line message.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from repik.errors import RepikError

# OpenMP threads that spin while waiting cost ~60 ms per parallel call on a loaded machine (measured on the
# 2-core CI machine with another process running); passive waiting costs nothing measurable on large batches.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__all__ = ["KernelCompileError", "cache_dir", "compiled_call"]

_T = TypeVar("_T")


class KernelCompileError(RepikError):
    """numba could not compile one of repik's kernels (an unsupported numba/numpy pair, a broken cache)."""


def _writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (created when missing)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        return False
    return True


def _choose() -> tuple[str | None, str]:
    """The cache folder to impose (``None``: numba's default works) and why."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None, "NUMBA_CACHE_DIR"
    own = os.environ.get("REPIK_CACHE_DIR")
    if own:
        return own, "REPIK_CACHE_DIR"
    if _writable(Path(__file__).resolve().parent / "__pycache__"):
        return None, "package"
    home = os.environ.get("HOME")
    if home and _writable(Path(home) / ".cache" / "numba"):
        return str(Path(home) / ".cache" / "numba"), "home"
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    return str(Path(tempfile.gettempdir()) / f"repik-numba-{uid}"), "temporary"


def _configure() -> str | None:
    folder, why = _choose()
    if folder is None:
        return os.environ.get("NUMBA_CACHE_DIR") or None
    os.environ["NUMBA_CACHE_DIR"] = folder
    if why == "temporary":  # one line on stderr, once per process
        sys.stderr.write(
            f"repik: package folder and home not writable; compiled kernels cached in {folder} "
            "(set REPIK_CACHE_DIR to choose)\n"
        )
    if "numba" in sys.modules:  # numba read its configuration already: let it read the new folder
        from numba.core import config

        config.reload_config()
    return folder


_CACHE_DIR = _configure()


def cache_dir() -> str | None:
    """The folder repik asked numba to cache its kernels in (``None``: numba's default, next to the sources)."""
    return _CACHE_DIR


def compiled_call(fn: Callable[..., _T], *args: Any) -> _T:
    """``fn(*args)`` for a numba kernel; a compile failure raises :class:`KernelCompileError` in one line."""
    from numba.core.errors import NumbaError

    try:
        return fn(*args)
    except NumbaError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        name = getattr(fn, "__name__", "kernel")
        raise KernelCompileError(f"numba could not compile repik's kernel {name}: {first}") from None
