"""Results of deterministic fits kept on disk, beside repik's compiled kernels: the bounding capsules of a robot's
collision meshes (:func:`repik.robots.capsules.bounding_capsule`: six Nelder-Mead fits a shape, about 40 ms, the
same at every run), so that a second process loads a mesh robot's capsules instead of fitting them again.

Each kind of fit is one JSON file ``repik-fits-<kind>.json`` beside the kernels of the package's top-level modules
(:func:`repik._kernel_cache.package_cache_folder`: the package's ``__pycache__`` or its folder in the kernel
cache) mapping a SHA-256 of the fit's inputs
(and :data:`VERSION`) to the numbers of its result, written complete or not at all. A folder that cannot be
written or a file that cannot be read costs nothing but the fit: the cache is skipped.
"""

from __future__ import annotations

import hashlib
import json
import threading
from pathlib import Path
from typing import Any

from repik._atomic import atomic_write
from repik._kernel_cache import package_cache_folder

__all__ = ["VERSION", "key", "lookup", "store"]

#: part of every key: a change of a fit's algorithm changes it, so results of the old one are not used
VERSION = "1"

_LOADED: dict[str, dict[str, list[float]]] = {}
_LOCK = threading.Lock()


def _file(kind: str) -> Path:
    return package_cache_folder() / f"repik-fits-{kind}.json"


def _table(kind: str) -> dict[str, list[float]]:
    if kind not in _LOADED:
        try:
            data = json.loads(_file(kind).read_text(encoding="utf-8"))
            _LOADED[kind] = data if isinstance(data, dict) else {}
        except (OSError, ValueError):
            _LOADED[kind] = {}
    return _LOADED[kind]


def key(*parts: bytes | str) -> str:
    """The key of a fit's inputs (bytes of arrays, reprs of settings)."""
    h = hashlib.sha256(VERSION.encode())
    for p in parts:
        h.update(p if isinstance(p, bytes) else p.encode())
        h.update(b"\0")
    return h.hexdigest()


def lookup(kind: str, k: str) -> list[float] | None:
    """The stored result of fit ``k`` of ``kind``, or ``None``."""
    with _LOCK:
        found = _table(kind).get(k)
    return list(found) if isinstance(found, list) else None


def store(kind: str, k: str, values: Any) -> None:
    """Keep the result ``values`` (numbers) of fit ``k``; a cache that cannot be written is skipped."""
    with _LOCK:
        table = _table(kind)
        table[k] = [float(v) for v in values]
        try:
            path = _file(kind)
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_write(path) as fh:
                json.dump(table, fh)
        except OSError:
            pass
