"""Files complete or absent: every output is written to a temporary file in the folder of its target and
renamed onto the target only once it is complete (``os.replace``, atomic on POSIX and Windows within a
filesystem). A run stopped half-way (an exception, SIGINT, SIGTERM, a full disk) leaves the old file as it
was, or none; a SIGKILL at any moment leaves the old file or the complete new one (and, at worst, a hidden
``.NAME.*.tmp`` next to it).

:func:`atomic_write` opens the temporary file for writers that take a file object; :func:`atomic_path` gives
its path, with the target's suffix, to writers that take a path (matplotlib's ``savefig``, animation writers,
``pyarrow.parquet.write_table``, ``numpy.savetxt``). :func:`check_target` refuses, before any work, a target
that is not (or cannot become) a regular file: a directory, a dangling symbolic link, a device, a FIFO.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from repik.errors import InvalidArgumentError

__all__ = ["atomic_directory", "atomic_path", "atomic_write", "check_target", "resolve_target", "save_figure"]


def resolve_target(path: str | os.PathLike[str]) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or the file an existing symbolic link names
    (the link is kept, its target replaced)."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() and p.exists() else p


def check_target(path: str | os.PathLike[str], argument: str) -> Path:
    """``path`` can be written as a regular file (checked before any work): not a directory, not a dangling
    symbolic link, not a device, FIFO or socket, in an existing writable folder. Returns the file to replace
    (see :func:`resolve_target`); errors name ``argument``."""
    p = Path(path)
    if p.is_symlink() and not p.exists():
        raise InvalidArgumentError(argument, f"{p} is a symbolic link to {os.readlink(p)}, which does not exist")
    target = resolve_target(p)
    try:
        mode = target.stat().st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise InvalidArgumentError(argument, f"cannot check {p}: {exc.strerror}") from None
    if mode is not None and stat.S_ISDIR(mode):
        raise InvalidArgumentError(argument, f"{p} is a directory; give a file name")
    if mode is not None and not stat.S_ISREG(mode):
        raise InvalidArgumentError(argument, f"{p} is not a regular file (a device, a FIFO or a socket)")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidArgumentError(argument, f"the directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InvalidArgumentError(argument, f"the directory {parent} is not writable")
    return target


def _file_mode(target: Path) -> int:
    """The permissions the new file gets: the old file's, else what ``open`` would give under the umask."""
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path next to ``path`` (same folder, same suffix) for a writer that takes a path; renamed
    onto ``path`` when the block ends without an exception, removed otherwise."""
    target = resolve_target(path)
    folder = target.parent if str(target.parent) else Path(".")
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{target.suffix}", dir=folder)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        mode = _file_mode(target)
        with open(tmp, "rb+") as fh:  # the data on disk before the name points at it
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError) and exc.filename in (None, str(tmp)):  # name the file the user asked for
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise


@contextlib.contextmanager
def atomic_write(
    path: str | os.PathLike[str], mode: str = "w", *, encoding: str | None = None, newline: str | None = None
) -> Iterator[IO[Any]]:
    """``open(path, mode)`` for writing, complete or absent: the file object writes a temporary file that
    replaces ``path`` when the block ends without an exception (``mode``: ``"w"``, ``"wb"``, ``"w"`` with
    ``encoding``/``newline`` as :func:`open` takes them)."""
    if "w" not in mode or any(c in mode for c in "ra+x"):
        raise ValueError(f"atomic_write writes a whole file: mode 'w' or 'wb', got {mode!r}")
    if "b" not in mode and encoding is None:
        encoding = "utf-8"
    with atomic_path(path) as tmp, open(tmp, mode, encoding=encoding, newline=newline) as fh:
        yield fh


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str]) -> Iterator[Path]:
    """``with atomic_directory("bag") as d: ...``: ``d`` is a folder of the same name (``d.name == "bag"``) that
    does not exist yet, inside a temporary folder beside ``path``; it is renamed onto ``path`` when the block ends
    without an exception, and the temporary folder is removed either way. ``path`` must not exist (a rosbag2,
    whose writer creates its own folder)."""
    import shutil

    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    holder = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder))
    try:
        yield holder / target.name
        os.rename(holder / target.name, target)
    finally:
        shutil.rmtree(holder, ignore_errors=True)


def save_figure(fig: Any, path: str | os.PathLike[str], *, dpi: int = 120) -> Path:
    """The matplotlib figure ``fig`` written to ``path`` (complete or absent: under a temporary name, then
    renamed) and closed."""
    import matplotlib.pyplot as plt  # the caller has drawn with it already

    out = Path(path)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    return out
