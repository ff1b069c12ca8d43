"""pybullet without its 'pybullet build time' banner (printed on import; on
a command line it would make a one-line error two lines, and it must never
reach the JSON a tool prints)."""
from __future__ import annotations

import contextlib
import ctypes
import os
import sys

_LIBC = None
try:
    _LIBC = ctypes.CDLL(None)
except OSError:  # pragma: no cover - no C library to flush
    pass


@contextlib.contextmanager
def quiet_stdout():
    """Send what C code prints to stdout or stderr inside the block to /dev/null."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        if _LIBC is not None:
            _LIBC.fflush(None)
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [devnull]:
            os.close(fd)


with quiet_stdout():
    import pybullet as pb


def connect_direct() -> int:
    with quiet_stdout():
        return pb.connect(pb.DIRECT)


__all__ = ["pb", "connect_direct", "quiet_stdout"]
