"""Files that are complete or absent: written under a temporary name in the same folder, then renamed.

A reader (or a crash) never sees half a file: :func:`atomic_write` yields a file object on a temporary file
beside ``path`` and renames it onto ``path`` when the block ends without an error (``os.replace``, atomic on
POSIX within one file system); on an error the temporary file is removed and ``path`` is left as it was.
:func:`atomic_directory` does the same for a folder (e.g. a rosbag2): the block fills a temporary folder, which
is renamed onto ``path`` (which must not exist).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_directory", "atomic_write"]


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """``with atomic_write("out.csv", "w") as fh: fh.write(...)``: ``mode`` ``"w"`` (text, UTF-8 unless
    ``encoding`` says otherwise) or ``"wb"``; other keywords go to :func:`open`."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write writes whole files: mode 'w' or 'wb', not {mode!r}")
    target = Path(path)
    if "b" not in mode:
        kwargs.setdefault("encoding", "utf-8")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str]) -> Iterator[Path]:
    """``with atomic_directory("bag") as d: ...``: ``d`` is a folder of the same name (``d.name == "bag"``)
    that does not exist yet, inside a temporary folder beside ``path``; it becomes ``path`` when the block ends
    without an error. ``path`` must not exist."""
    target = Path(path)
    holder = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    try:
        yield holder / target.name
        os.rename(holder / target.name, target)
    finally:
        shutil.rmtree(holder, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
