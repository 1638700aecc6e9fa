"""Progress for long commands: a bar on a terminal, a log line every few seconds elsewhere (a file, CI)."""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from tqdm import tqdm

log = logging.getLogger(__name__)


class ProgressLog:
    """Progress for a log file: at most one line every ``every_s`` seconds, with the time left estimated."""

    def __init__(self, done: int, unit: str, every_s: float = 5.0) -> None:
        self.start, self.start_done, self.unit, self.every_s = time.monotonic(), done, unit, every_s
        self.last = self.start

    def update(self, done: int, total: int) -> None:
        """Log ``done / total`` if the last line is ``every_s`` old (and always at the end)."""
        now = time.monotonic()
        if now - self.last < self.every_s and done < total:
            return
        self.last = now
        rate = (now - self.start) / max(done - self.start_done, 1)
        log.info("progress: %d/%d %s, %.0f s elapsed, about %.0f s left", done, total, self.unit, now - self.start,
                 rate * (total - done))


@contextmanager
def progress_bar(total: int, unit: str) -> Iterator[Callable[[int], None]]:
    """A callback ``done(i)`` for item i finished: a tqdm bar on a terminal (kept at the end), log lines otherwise."""
    tty = sys.stderr.isatty()
    ticker = None if tty else ProgressLog(0, unit)
    with tqdm(total=total, unit=unit.split()[0], disable=not tty, leave=True, dynamic_ncols=True) as bar:
        def done(i: int) -> None:
            bar.update(1)
            if ticker is not None:
                ticker.update(i + 1, total)

        yield done
