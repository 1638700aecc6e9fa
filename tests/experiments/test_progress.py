"""The time-left estimate of the progress lines, on synthetic timelines (a fake clock, no waiting)."""

from __future__ import annotations

import logging
import re

import pytest

from experiments.run.progress import ProgressLog, likely_left


class Clock:
    """A clock the test moves by hand."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def seconds_left(line: str) -> float:
    return float(re.search(r"about (\d+) s left", line).group(1))


def test_nothing_is_estimated_before_a_rate_is_measured_and_start_up_does_not_count() -> None:
    """The first item carries 5 s of start-up, the next ones 1 s each: the old estimate (all time / items done)
    said 5 s x 11 = 55 s after the first; now the first line says nothing and the later ones are right."""
    clock = Clock()
    ticker = ProgressLog("items", every_s=0.0, clock=clock)
    clock.now += 5.0
    assert ticker.update(1, 12).endswith("time left not measured yet")
    for done in range(2, 12):
        clock.now += 1.0
        assert seconds_left(ticker.update(done, 12)) == pytest.approx(12 - done, abs=0.5)
    clock.now += 1.0
    assert ticker.update(12, 12).endswith("about 0 s left")


def test_lines_come_every_few_seconds_and_always_at_the_end(caplog: pytest.LogCaptureFixture) -> None:
    clock = Clock()
    ticker = ProgressLog("demonstrations", every_s=5.0, clock=clock)
    with caplog.at_level(logging.INFO, logger="experiments.run.progress"):
        lines = []
        for done in range(1, 11):
            clock.now += 2.0
            lines.append(ticker.update(done, 10))
    assert [i + 1 for i, line in enumerate(lines) if line] == [3, 6, 9, 10]
    assert caplog.messages == [line for line in lines if line]
    assert lines[-1] == "progress: 10/10 demonstrations, 20 s elapsed, about 0 s left"


def test_likely_left_uses_what_the_finished_classes_needed() -> None:
    assert likely_left([], 3, [20, 20]) is None  # nothing finished yet: only the bound is known
    assert likely_left([7], 1, [20, 20]) == 6 + 7  # the current class to 7, the next one 7
    assert likely_left([7, 3], 6, [20]) == 1  # past the mean: at least one more
    assert likely_left([7, 3], 0, [4, 20]) == 4 + 5  # within each class's limit
    assert likely_left([7], 0, []) == 0


def test_a_teaching_run_is_estimated_within_a_factor_of_two_of_its_real_time_left() -> None:
    """The timeline of a default teach (3 classes of at most 20 demos; they ended after 7, 3 and 2): seconds at
    the end of each step, from its log. The total is an upper bound, so a line gives the likely time and the
    most; the first line (1/60, 5 s elapsed) once said "about 301 s left" for 16 s."""
    ends = [5.2, 5.6, 6.4, 7.2, 7.9, 8.6, 9.4, 10.6, 12.0, 13.4, 17.4, 20.9]
    classes = [7, 3, 2]  # wave, dance, fly
    clock = Clock()
    start = clock.now
    ticker = ProgressLog("demonstrations", every_s=0.0, clock=clock)
    finished: list[int] = []
    step, lines = 0, []
    for needed in classes:
        for seen in range(1, needed + 1):
            clock.now = start + ends[step]
            step += 1
            if seen == needed:
                finished.append(needed)
            # as the session counts: every unfinished class at its limit; the current one with `seen` shown
            limits = [20] * (len(classes) - len(finished))
            likely = likely_left(finished, 0 if seen == needed else seen, limits)
            line = ticker.update(step, sum(finished) + sum(limits), bound=True, likely=likely)
            lines.append((line, ends[-1] - ends[step - 1]))
    assert lines[0][0].startswith("progress: 1/<=60 demonstrations") and lines[0][0].endswith("not measured yet")
    for line, actual in lines[1:6]:  # the first class: only the bound is known, and it holds
        most = float(re.search(r"at most (\d+) s left", line).group(1))
        assert most >= actual
    for line, actual in lines[6:-1]:  # once a class has finished: the likely time left
        assert actual / 2 <= seconds_left(line) <= 2 * actual + 1, line
    assert lines[-1][0] == "progress: 12/12 demonstrations, 21 s elapsed, about 0 s left"
