"""Read untrusted files with bounds: regular files only (no FIFO, device or directory), size capped."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from pepper_sim.errors import PepperSimError

MAX_TEXT_BYTES = 4 * 1024 * 1024  # one OpenPose frame is about 10 kB, a config a few kB


def read_bounded(path: str | os.PathLike[str], max_bytes: int, what: str = "file") -> bytes:
    """The bytes of regular file ``path``, refusing anything larger than ``max_bytes``.

    The file is opened non-blocking and checked with ``fstat`` on the open descriptor, so a FIFO
    never hangs, a link to ``/dev/zero`` is refused, and a file that grows after the check is still
    read only up to the cap.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: {what} not found") from None
    except OSError as exc:
        raise PepperSimError(f"{path}: cannot open {what} ({exc.strerror})") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode) or info.st_size > max_bytes:
        os.close(fd)
        if not stat.S_ISREG(info.st_mode):
            raise PepperSimError(f"{path}: {what} is not a regular file")
        raise PepperSimError(f"{path}: {what} is {info.st_size} bytes, more than the {max_bytes} allowed")
    with os.fdopen(fd, "rb") as f:
        data = f.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise PepperSimError(f"{path}: {what} is more than the {max_bytes} bytes allowed")
    return data


def read_bounded_text(path: str | os.PathLike[str], max_bytes: int = MAX_TEXT_BYTES, what: str = "file") -> str:
    """``read_bounded`` decoded as UTF-8; undecodable bytes are one error naming the file."""
    try:
        return read_bounded(path, max_bytes, what).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PepperSimError(f"{path}: {what} is not UTF-8 text (byte {exc.start})") from None
