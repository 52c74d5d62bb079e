"""The single writer of a study database: an exclusive advisory lock on ``DB.lock`` beside it.

The lock (``fcntl.flock``) is released by the operating system when its process dies, SIGKILL included, so a
stale ``DB.lock`` never blocks a later sweep. The writer removes the file when it closes, while it still
holds the lock; a process that opened the old file meanwhile sees that the path names another file and
tries again. Where ``fcntl`` is missing (not POSIX) there is no lock; the database's primary keys still
make a duplicate row impossible.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import IO, Any

from repik.errors import InvalidArgumentError

__all__ = ["WriterLock", "held_by_another", "lock_path"]


def lock_path(path: Path) -> Path:
    """``DB.lock`` beside the database ``DB``: it exists while a writer has the database open."""
    return path.with_name(path.name + ".lock")


def _fcntl() -> Any:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        return None
    return fcntl


def _busy(path: Path) -> InvalidArgumentError:
    return InvalidArgumentError("db", f"{path} is being written by another repik sweep (lock {lock_path(path)})")


def held_by_another(path: Path) -> bool:
    """Whether another process holds the writer's lock of ``path`` (tested without creating the lock file)."""
    fcntl = _fcntl()
    if fcntl is None:  # pragma: no cover - not POSIX
        return False
    try:
        fh = open(lock_path(path))
    except OSError:
        return False
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        fh.close()  # closing releases a lock taken here
    return False


class WriterLock:
    """The writer's lock on ``DB.lock``, held from :meth:`acquire` to :meth:`release`."""

    def __init__(self, path: Path, handle: IO[str]) -> None:
        self.path = path
        self._handle: IO[str] | None = handle

    @classmethod
    def acquire(cls, database: Path) -> WriterLock | None:
        """Take the lock of ``database`` (creating ``DB.lock``), or raise :class:`InvalidArgumentError`
        naming ``db`` when another sweep holds it; ``None`` where there are no locks (not POSIX)."""
        fcntl = _fcntl()
        if fcntl is None:  # pragma: no cover - not POSIX
            return None
        path = lock_path(database)
        for _ in range(20):
            try:
                fh = open(path, "a+")  # held until release()
            except OSError as exc:
                raise InvalidArgumentError("db", f"cannot write next to {database}: {exc.strerror}") from None
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                raise _busy(database) from None
            # the writer before may have removed the file between our open and our lock: hold the file that is there
            with contextlib.suppress(FileNotFoundError):
                if os.stat(path).st_ino == os.fstat(fh.fileno()).st_ino:
                    return cls(path, fh)
            fh.close()
        raise InvalidArgumentError("db", f"cannot lock {path}: it keeps being replaced")  # pragma: no cover

    def release(self) -> None:
        """Remove ``DB.lock`` (still locked) and release the lock."""
        if self._handle is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()
        self._handle.close()
        self._handle = None
