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

Kernels compiled from other sources than the installed ones are dropped on import (:func:`drop_stale_kernels`).
:func:`compiled_call` turns a numba compile error into :class:`KernelCompileError`, a one-line message.
"""

from __future__ import annotations

import hashlib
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

__all__ = ["KernelCompileError", "announce_compile", "cache_dir", "compiled_call", "is_cached"]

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

#: next to the cached kernels: the fingerprint of the kernel sources they were compiled from
FINGERPRINT_FILE = "repik-kernels.sha256"
#: the package's folder, as numba names the source files of its kernels
PACKAGE_ROOT = Path(os.path.abspath(os.path.dirname(__file__)))


def _cache_folder(source_dir: Path, cache_dir: str | None) -> Path:
    """Where numba caches the kernels of the modules in ``source_dir``: its ``__pycache__`` (``cache_dir`` None,
    numba's in-tree locator) or the subfolder of ``cache_dir`` numba's user-provided locator names after it."""
    if cache_dir is None:
        return source_dir / "__pycache__"
    digest = hashlib.sha1(str(source_dir).encode()).hexdigest()
    return Path(cache_dir) / f"{source_dir.name}_{digest}"


def drop_stale_kernels(cache_dir: str | None, root: Path | None = None) -> bool:
    """Remove repik's cached kernels when they were compiled from other sources than these; True when it did.

    numba checks a cached kernel against its own source file only, while repik's kernels inline functions of
    other modules (the chain's evaluation into every tracker): after an edit or an upgrade that changes only
    those, numba would load machine code compiled from the old ones. So the cache keeps the SHA-256 of every
    kernel module of the package (the modules that define numba functions) in :data:`FINGERPRINT_FILE`; when it
    differs, the kernels cached for those modules are removed (numba compiles them again, once) and the new
    fingerprint is written first, so that a process started at the same time does not remove them again. A
    cache that cannot be written is left as it is."""
    root = root or PACKAGE_ROOT
    sources = {p: p.read_bytes() for p in sorted(root.rglob("*.py"))}
    modules = [p for p, text in sources.items() if b"njit" in text]
    digest = hashlib.sha256()
    for m in modules:
        digest.update(m.relative_to(root).as_posix().encode() + b"\0" + sources[m])
    marker = _cache_folder(root, cache_dir) / FINGERPRINT_FILE
    try:
        if marker.read_text().strip() == digest.hexdigest():
            return False
    except OSError:
        pass
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text(digest.hexdigest() + "\n")
    except OSError:
        return False
    for m in modules:
        for cached in _cache_folder(m.parent, cache_dir).glob(f"{m.stem}.*.nb[ic]*"):
            cached.unlink(missing_ok=True)
    return True


drop_stale_kernels(_CACHE_DIR)


def package_cache_folder() -> Path:
    """Where the kernels of the package's top-level modules are cached: the folder for repik's other cached
    files (:mod:`repik._fit_cache`, the kernel fingerprint)."""
    return _cache_folder(PACKAGE_ROOT, _CACHE_DIR)


def cache_dir() -> str | None:
    """The folder repik asked numba to cache its kernels in (``None``: numba's default, next to the sources)."""
    return _CACHE_DIR


#: compile seconds of the kernels that take long: measured with numba's compile events (process CPU time) in an
#: empty ``NUMBA_CACHE_DIR``, a first Panda ``solve`` on the 2-core machine (11 s of CPU in all); any other kernel
#: counts ``_OTHER_SECONDS``
COMPILE_SECONDS = {
    "track_range": 7.0,
    "_polar_newton": 1.5,
    "_null_rows": 1.3,
    "_batch": 2.0,
    "walk_range": 8.0,
}
_OTHER_SECONDS = 1.0
#: kernels every run on a robot needs (module, name[, arguments of a factory that gives it]): the cold ones among
#: them count in the estimate (the tracker: a spatial chain's position task, augmented)
_USUAL: tuple[tuple[Any, ...], ...] = (
    ("repik._linalg_kernels", "_null_rows"),
    ("repik.robots.chain", "_batch"),
    ("repik.tracking.compiled", "tracker_kernel", (False, 0, True, 3)),
)
_SEEN: set[int] = set()
_SAID: list[bool] = [False]


def _index(fn: Any) -> str | None:
    """The path of numba's cache index of ``fn`` (``None``: a kernel without a cache)."""
    return getattr(getattr(getattr(fn, "_cache", None), "_cache_file", None), "_index_path", None)


def _variant_mark(fn: Any, index: str) -> str | None:
    """For a kernel built by a factory (one numba index for all its variants; repik names the variant in the
    attribute ``repik_variant``): the file that says this variant is in the cache, next to the index."""
    variant = getattr(fn, "repik_variant", None)
    return None if variant is None else f"{index}.{variant}"


def is_cached(fn: Any) -> bool:
    """Whether numba's on-disk cache holds ``fn``: its index file exists, and for a factory's variant the mark
    that :func:`compiled_call` leaves after its first call (one or two ``stat``; a kernel without a cache counts
    as cached, there is nothing to say about it)."""
    index = _index(fn)
    if index is None:
        return True
    mark = _variant_mark(fn, index)
    return os.path.exists(index) and (mark is None or os.path.exists(mark))


def _mark_cached(fn: Any) -> None:
    """After a factory variant's first call in this process: its mark next to numba's index (once)."""
    index = _index(fn)
    mark = None if index is None else _variant_mark(fn, index)
    if mark is not None and os.path.exists(index or "") and not os.path.exists(mark):
        try:
            Path(mark).touch()
        except OSError:  # a read-only cache: the notice may come again, nothing else changes
            pass


def compile_estimate(fn: Any) -> float:
    """Seconds to compile ``fn`` and the usual kernels that are not cached yet."""
    name = getattr(getattr(fn, "py_func", fn), "__name__", "")
    cold = {name} if not is_cached(fn) else set()
    import importlib

    for module, kernel, *factory in _USUAL:  # defined on import, compiled on first call: no compile here
        other = getattr(importlib.import_module(module), kernel, None)
        if other is not None and factory:
            other = other(*factory[0])
        name_of = getattr(getattr(other, "py_func", other), "__name__", kernel)
        if other is not None and not is_cached(other):
            cold.add(name_of)
    return sum(COMPILE_SECONDS.get(k, _OTHER_SECONDS) for k in cold)


def announce_compile(fn: Any) -> None:
    """On a kernel's first call in this process: one line on stderr when it is not cached (once a process)."""
    key = id(fn)
    if key in _SEEN:
        return
    _SEEN.add(key)
    if _SAID[0] or is_cached(fn):
        return
    _SAID[0] = True
    where = _CACHE_DIR or "numba's __pycache__ folders next to repik's sources"
    sys.stderr.write(
        f"repik: compiling repik's kernels, once: ~{compile_estimate(fn):.0f} s (then cached in {where}; "
        "`repik warm-up` compiles them all)\n"
    )
    sys.stderr.flush()


def compiled_call(fn: Callable[..., _T], *args: Any) -> _T:
    """``fn(*args)`` for a numba kernel; a compile failure raises :class:`KernelCompileError` in one line. The
    first call of a kernel that is not in the cache says so on stderr (:func:`announce_compile`)."""
    from numba.core.errors import NumbaError

    first_call = id(fn) not in _SEEN
    announce_compile(fn)
    try:
        result = fn(*args)
    except NumbaError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        name = getattr(fn, "__name__", "kernel")
        raise KernelCompileError(f"numba could not compile repik's kernel {name}: {first}") from None
    if first_call:
        _mark_cached(fn)
    return result
