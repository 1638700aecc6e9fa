"""Fault injection for tests: number every write point under a folder and fail at the k-th.

A write point is each ``os.fsync`` of a file (written, not yet renamed), each ``os.replace`` (before and
after the rename) and each ``shutil.rmtree`` whose path lies under the folder. ``kill`` ends the process
with SIGKILL there (no ``finally`` runs, as with ``kill -9``); ``enospc`` raises the OSError of a full disk.
Run as a script, it wraps the CLI: ``python tests/helpers/crash_points.py K MODE FOLDER -- ARGS``; mode ``count``
prints the number of write points of an undisturbed run instead.
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import sys
from collections.abc import Callable
from pathlib import Path


class WritePoints:
    """Counts the write points under ``root`` and fails at point ``fail_at`` (0: never)."""

    def __init__(self, root: Path, fail_at: int = 0, mode: str = "enospc") -> None:
        self.root, self.fail_at, self.mode, self.count = str(Path(root).resolve()), fail_at, mode, 0
        self.saved: dict[str, Callable] = {}

    def _point(self, path: object) -> None:
        if not os.path.realpath(os.fspath(path)).startswith(self.root):
            return
        self.count += 1
        if self.count == self.fail_at:
            if self.mode == "kill":
                os.kill(os.getpid(), signal.SIGKILL)
            raise OSError(errno.ENOSPC, "No space left on device (injected)", os.fspath(path))

    def install(self) -> WritePoints:
        """Patch os.fsync, os.replace and shutil.rmtree; `uninstall` restores them."""
        fsync, replace, rmtree = os.fsync, os.replace, shutil.rmtree
        self.saved = {"fsync": fsync, "replace": replace, "rmtree": rmtree}

        def _fsync(fd: int) -> None:
            self._point(os.readlink(f"/proc/self/fd/{fd}"))
            fsync(fd)

        def _replace(src: object, dst: object, **kwargs: object) -> None:
            self._point(dst)
            replace(src, dst, **kwargs)
            self._point(dst)

        def _rmtree(path: object, *args: object, **kwargs: object) -> None:
            self._point(path)
            rmtree(path, *args, **kwargs)

        os.fsync, os.replace, shutil.rmtree = _fsync, _replace, _rmtree
        return self

    def uninstall(self) -> None:
        """Undo `install`."""
        os.fsync, os.replace, shutil.rmtree = self.saved["fsync"], self.saved["replace"], self.saved["rmtree"]


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from experiments.cli import main

    k, mode, folder, sep, *cli_args = sys.argv[1:]
    points = WritePoints(Path(folder), int(k), "kill" if mode == "count" else mode).install()
    rc = main(cli_args)
    if mode == "count":
        print(f"points {points.count}")
    sys.exit(rc)
