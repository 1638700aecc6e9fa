"""Progress for long commands: a bar on a terminal, a log line every few seconds elsewhere (a file, CI).

The time left is estimated from a measured rate only: the first item carries the start-up costs (imports,
renderers, the first update's warm-up), so the rate is timed from its end on and nothing is estimated until a
second item has finished. Where the total is an upper bound (`teach` ends a class when it is learned), the
estimate uses the demonstrations the finished classes needed (`likely_left`) and says "at most" for the bound.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

from tqdm import tqdm

log = logging.getLogger(__name__)
# tqdm's bar without its own estimate (which trusts the total); ours goes in the postfix
BAR_FORMAT = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]"


def likely_left(finished: Sequence[int], seen: int, limits: Sequence[int]) -> int | None:
    """Demonstrations a teaching run will likely still ask for: each class left (the current one first, of which
    ``seen`` were shown; ``limits`` its and the later classes' most) as many as the finished classes needed on
    average, within its limit; None before a class has finished."""
    if not finished:
        return None
    if not limits:
        return 0
    mean = sum(finished) / len(finished)
    current = min(max(round(mean) - seen, 1), limits[0] - seen)
    return max(current, 0) + sum(min(round(mean), limit) for limit in limits[1:])


class Estimator:
    """Seconds left at the rate measured since the first item finished (`update` is called after every item)."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self.clock, self.start = clock, clock()
        self.first: tuple[float, int] | None = None  # (time, items done) when the first update came

    def rate(self, done: int) -> float | None:
        """Seconds per item since the first update, None before a later update counted more items."""
        now = self.clock()
        if self.first is None:
            self.first = (now, done)
            return None
        t0, done0 = self.first
        return (now - t0) / (done - done0) if done > done0 else None

    def text(self, done: int, total: int, bound: bool = False, likely: int | None = None) -> str:
        """What the line says of the time left: "about N s left", "at most N s left" (an upper bound ``total``),
        both, or that the rate is not measured yet."""
        rate = self.rate(done)
        bound = bound and done < total  # the last line's total is what was done
        if rate is None:
            return "time left not measured yet"
        most = rate * (total - done)
        if not bound:
            return f"about {most:.0f} s left"
        if likely is None:
            return f"at most {most:.0f} s left"
        return f"about {rate * min(likely, total - done):.0f} s left (at most {most:.0f} s)"


class ProgressLog:
    """Progress for a log file: at most one line every ``every_s`` seconds (and the last), with the time left."""

    def __init__(self, unit: str, every_s: float = 5.0, clock: Callable[[], float] = time.monotonic) -> None:
        self.unit, self.every_s, self.clock = unit, every_s, clock
        self.estimator = Estimator(clock)
        self.last = self.estimator.start

    def update(self, done: int, total: int, bound: bool = False, likely: int | None = None) -> str | None:
        """Log ``done / total`` if the last line is ``every_s`` old (and always at the end); returns the line."""
        left = self.estimator.text(done, total, bound, likely)  # every update times the rate
        now = self.clock()
        if now - self.last < self.every_s and done < total:
            return None
        self.last = now
        most = "<=" if bound and done < total else ""
        line = f"progress: {done}/{most}{total} {self.unit}, {now - self.estimator.start:.0f} s elapsed, {left}"
        log.info("%s", line)
        return line


@contextmanager
def progress_bar(total: int, unit: str) -> Iterator[Callable[[int], None]]:
    """A callback ``done(i)`` for item i finished: a tqdm bar on a terminal (kept at the end), log lines otherwise."""
    tty = sys.stderr.isatty()
    ticker = None if tty else ProgressLog(unit)
    with tqdm(total=total, unit=unit.split()[0], disable=not tty, leave=True, dynamic_ncols=True) as bar:
        def done(i: int) -> None:
            bar.update(1)
            if ticker is not None:
                ticker.update(i + 1, total)

        yield done
