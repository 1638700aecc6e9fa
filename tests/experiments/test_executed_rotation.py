"""A teaching step executes in MuJoCo (and reconstructs the held-out demos of) the taught class and one finished class
in turn; the curriculum's last step measures all."""

from __future__ import annotations

from pathlib import Path

import pytest

from experiments.run.config import RunConfig
from experiments.run.judge import ROTATED_KEYS, executed_figures, executed_turn
from experiments.run.session import Session
from experiments.run.state import MotorRange, RunState


def test_the_rotation_takes_every_finished_class_in_turn() -> None:
    finished = ["wave", "dance", "fly"]
    turns = [executed_turn("clap", finished, t) for t in range(7, 13)]
    assert all(t[0] == "clap" and len(t) == 2 for t in turns)
    assert {t[1] for t in turns[:3]} == set(finished) == {t[1] for t in turns[3:]}
    assert executed_turn("wave", [], 5) == ["wave"]


@pytest.fixture(scope="module")
def session(icdl_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Session:
    """A finished teaching run of three recorded classes, small settings."""
    cfg = RunConfig(classes=("dance", "fly", "wave"), data=str(icdl_dir), max_demos=4, consecutive=1,
                    min_diversity=0.0, n_samples=8, n_executed=2, videos=False, plots=False, seed=1)
    s = Session(cfg, tmp_path_factory.mktemp("rotation") / "run", RunState(), None)
    s.report = s.run(progress=False)
    return s


def test_each_step_measures_the_taught_class_and_one_finished_class_and_carries_the_rest(session: Session) -> None:
    curve = session.state.curve
    for i, row in enumerate(curve):
        assert list(row["measured_at"]) == list(row["robustness"]) == list(row["executed_robustness"])
        assert list(row["class_success"]) == list(row["robustness"])  # every class has its figures, some carried
        measured = [label for label, step in row["measured_at"].items() if step == row["step"]]
        if i == len(curve) - 1:  # the report's row
            assert measured == list(row["robustness"])
            continue
        assert measured[-1] == row["class"] and len(measured) <= 2
        finished = [label for label in row["robustness"] if label != row["class"]]
        if finished:
            assert measured[0] == finished[i % len(finished)]
        for label in set(finished) - set(measured):  # carried, unchanged, from the step named
            assert row["measured_at"][label] == curve[i - 1]["measured_at"][label]
            for key in ROTATED_KEYS:
                assert row[key].get(label) == curve[i - 1][key].get(label)


def test_the_report_holds_every_class_measured_by_the_final_model(session: Session) -> None:
    final = session.state.curve[-1]
    assert set(final["measured_at"].values()) == {final["step"]}
    again = executed_figures(session.judge, session.evaluator.samples(session.learner), session.cfg.n_executed,
                             session.cfg.retarget, session.sim, MotorRange())
    held = session.evaluator.heldout_figures(session.learner, list(final["robustness"]))
    for label, s in session.report["summary"]["classes"].items():
        assert s["class_success"] == held["class_success"][label] and s["test_loss"] == held["test_loss"][label]
        assert s["executed_robustness"] == again["executed_robustness"][label]
        assert s["safety_rate"] == again["safety_rate"][label]
        assert s["measured_at_step"] == final["step"]
