"""What every command shares as a process: stop signals, failed writes and memory, each one line on stderr.

- SIGINT (Ctrl-C) and SIGTERM (what batch schedulers and ``timeout`` send) unwind the command as
  :class:`Stopped`, a ``BaseException`` (so no ``except Exception`` swallows it, and click does not print its
  own blank line): every output being written is a temporary file, removed on the way (see
  :mod:`repik._atomic`), so no partial file is left; exit 130 or 143 (128 + the signal). ``repik sweep``
  installs its own handlers while it runs (a commit under way completes first).
- An ``OSError`` while a command runs (a full disk, a closed or full stdout) becomes :class:`OutputFailed`
  (click would otherwise turn a broken pipe into a silent exit): one line, exit 1.
- A ``MemoryError`` (an allocation the machine refuses although the estimate fit ``REPIK_MEMORY_LIMIT``):
  one line, exit 2.
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["OutputFailed", "Stopped", "describe_os_error", "quiet_stdout", "stdout_closed", "stop_signals"]

#: the stop signals and what the line on stderr says (the exit code is 128 + the signal)
SIGNALS = {signal.SIGINT: "interrupted", signal.SIGTERM: "stopped by SIGTERM"}


class Stopped(BaseException):
    """A stop signal received by a command (``signum``)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def message(self) -> str:
        return SIGNALS.get(signal.Signals(self.signum), f"stopped by {signal.Signals(self.signum).name}")


class OutputFailed(Exception):
    """An ``OSError`` while a command ran, carried past click to ``main``."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


def _raise_stopped(signum: int, frame: Any) -> None:
    raise Stopped(signum)


@contextlib.contextmanager
def stop_signals() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Stopped` in the block (main thread only); previous handlers restored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise_stopped) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def describe_os_error(error: OSError) -> str:
    """One line: what failed, where, and (a full disk) what it means. Outputs are written through
    :mod:`repik._atomic`, which names the file; a failed write without a file name is the standard output."""
    what = error.strerror or str(error)
    if error.errno == errno.ENOSPC:
        what = "the disk is full (No space left on device)"
    elif error.errno == errno.EDQUOT:
        what = "the disk quota is exceeded"
    if error.filename is not None:
        return f"{error.filename}: {what}"
    if error.errno in (errno.EPIPE, errno.EBADF, errno.ENOSPC, errno.EDQUOT, errno.EIO):
        return f"cannot write to the standard output: {what}"
    return what


def stdout_closed() -> bool:
    """The standard output is not open (``repik ... >&-``): nothing a command prints could be seen."""
    if sys.stdout is None:
        return True
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError, AttributeError):  # a stream without a descriptor (captured, in-memory)
        return False
    try:
        os.fstat(fd)
    except OSError:
        return True
    return False


def quiet_stdout() -> None:
    """After a failed write to stdout: point it at the null device, so that the flush at exit is quiet."""
    with contextlib.suppress(Exception):
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
        os.close(fd)
