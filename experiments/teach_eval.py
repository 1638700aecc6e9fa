"""Judging the robot after each demonstration: samples scored as commands and as executed in MuJoCo.

The command metrics (robustness at 3 levels, diversity, class success, test loss) come from the
learner's evaluation callback (`experiments.learner_eval.LearnerEvaluator`). On top, the loop takes
the same seeded samples again, replays the first K through the safety layer on the simulated Pepper
and scores the trajectories it measured (mapped back to planar angles), and explains what fails.

The executed motion is judged twice: against the same intervals as the commands (what the person
did), and against ``reachable`` intervals, fit on the pictures of the judge's demonstrations as the
robot can show them (retargeted by the run's method and clamped into the joint ranges): does the
robot perform the class as well as its body allows? With the planar method (elbows in the frontal
plane stop at 89.5 deg, people fold to 180) the two differ; with the 3D method they nearly agree.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from evaluation.failures import describe_failures, failure_breakdown
from evaluation.intervals import LEVELS, Intervals
from experiments.learner_eval import LearnerEvaluator
from pepper_sim.joints import limit_arrays
from pepper_sim.motion_file import Motions
from pepper_sim.retarget import arm_up_from_majority, picture_deg
from pepper_sim.safety import summarize_reports
from vae.data import denormalize

if TYPE_CHECKING:
    from experiments.teach import TeachSession

HINT_LEVEL = "medium"  # failures are explained at the level of the stop rule


@dataclass
class Judge:
    """The intervals and demonstrations every sample is judged against."""

    intervals: Intervals
    reference: Motions  # the judge's training split: intervals and diversity's yardstick
    heldout: Motions  # held-out demonstrations: class success and test loss
    arm_up: dict[str, np.ndarray]  # per class (2,) bool: the robot's arms up or down (training-frame majority)
    source: str  # where the judge's demonstrations come from, in words
    reachable: Intervals  # the same demonstrations as the robot's retargeting can show them

    @classmethod
    def from_motions(cls, motions: Motions, source: str, method: str = "3d") -> Judge:
        """Fit the intervals on the ``train`` split; hold out the ``test`` split; ``method``: the retargeting
        whose reach the ``reachable`` intervals describe."""
        from pepper_sim.execute import retarget_motions

        train = motions.where(split="train")
        majority = arm_up_from_majority(train)
        limits = limit_arrays()
        shown = [picture_deg(np.clip(q, limits["lower"], limits["upper"]))[0]
                 for q in retarget_motions(train, majority, method)]
        reachable = Motions.from_sequences(shown, train.labels.tolist(), fps=train.fps)
        return cls(Intervals.fit(train.angles_deg, train.lengths, train.labels), train,
                   motions.where(split="test"), majority, source,
                   Intervals.fit(reachable.angles_deg, reachable.lengths, reachable.labels))

    @property
    def fps(self) -> float:
        """Frame rate of the demonstrations (the robot replays samples at it)."""
        return self.reference.fps

    def describe(self) -> dict[str, Any]:
        """The judge in report.json: source, demonstrations per class and split, the intervals."""
        def counts(m: Motions) -> dict[str, int]:
            return {c: int(np.sum(m.labels == c)) for c in m.classes}

        return {"source": self.source, "train": counts(self.reference), "test": counts(self.heldout),
                "arm_up": {c: v.tolist() for c, v in self.arm_up.items()}, "intervals": self.intervals.to_dict()}

    def evaluator(self, n_samples: int, seed: int) -> LearnerEvaluator:
        """The learner's evaluation callback on this judge's data."""
        return LearnerEvaluator(self.intervals, self.reference, self.heldout, n_samples=n_samples, seed=seed)


def execute(session: TeachSession, label: str, deg: np.ndarray, lengths: np.ndarray) -> dict[str, Any]:
    """Replay samples through the safety layer: robustness of the measured motion and the safety summary."""
    from pepper_sim.execute import execute_planar

    up = session.judge.arm_up[label]
    measured = np.zeros_like(deg, dtype=np.float32)
    reports = []
    for i, n in enumerate(lengths.tolist()):
        result = execute_planar(deg[i, :n], up, fps=session.judge.fps, sim=session.sim, method=session.cfg.retarget)
        measured[i, :n] = result.planar_deg[:n]
        reports.append(result.safety)
        session.state.motors.add(result.commanded_rad)
    judge = session.judge
    return {"robustness": _accuracy(judge.intervals.verdicts(label, measured, lengths, LEVELS)),
            "reachable": _accuracy(judge.reachable.verdicts(label, measured, lengths, LEVELS)),
            "safety": summarize_reports(reports)}


def _accuracy(verdicts: dict[str, np.ndarray]) -> dict[str, float]:
    return {level: float(v.mean()) for level, v in verdicts.items()}


def evaluate_step(session: TeachSession, label: str, losses: dict[str, float]) -> dict[str, Any]:
    """The curve row after one demonstration of ``label``: every learned class judged."""
    cfg, state = session.cfg, session.state
    seed = session.evaluator.seed
    row: dict[str, Any] = {"step": state.step, "class": label, "demos_seen": state.demos_seen}
    with session.timed("judge_commands"):
        row.update(session.evaluator(session.learner))
    row.update(train_rc=losses["rc"], train_kl=losses["kl"], train_total=losses["total"])
    extra: dict[str, dict[str, Any]] = {"executed_robustness": {}, "executed_reachable": {}, "safety_rate": {},
                                        "safety": {}, "failures": {}, "hint": {}}
    for lab in session.learner.classes:
        with session.timed("judge_commands"):
            x, lengths = session.learner.sample(lab, cfg.n_samples, seed)
            deg = denormalize(x)
            breakdown = failure_breakdown(session.judge.intervals, lab, deg, lengths, HINT_LEVEL)
        extra["failures"][lab] = breakdown
        extra["hint"][lab] = describe_failures(breakdown, top_share=row["top_share"][lab])
        k = cfg.n_executed
        with session.timed("execute"):
            executed = execute(session, lab, deg[:k], lengths[:k])
        extra["executed_robustness"][lab] = executed["robustness"]
        extra["executed_reachable"][lab] = executed["reachable"]
        extra["safety_rate"][lab] = executed["safety"]["safe_fraction"]
        extra["safety"][lab] = executed["safety"]
    row.update(extra)
    return row


def progress_line(row: dict[str, Any], target: float) -> str:
    """One line per demonstration: the taught class's numbers, the other classes' medium, what fails."""
    label = row["class"]
    r = row["robustness"][label]
    others = " ".join(f"{c} {v['medium']:.2f}" for c, v in row["robustness"].items() if c != label)
    executed = row["executed_robustness"][label]["medium"]
    line = (f"#{row['step']:>3} {label:<8} demo {row['demos_seen']:>2}  robustness d/m/e {r['difficult']:.2f}/"
            f"{r['medium']:.2f}/{r['easy']:.2f} (target {target:.2f})  executed m {executed:.2f}"
            f"  diversity {row['diversity'][label]:.2f}  safe {row['safety_rate'][label]:.2f}")
    if others:
        line += f"  | others m: {others}"
    if row.get("rehearsed"):
        line += "  | rehearsed " + " ".join(f"{c} {v['medium_before']:.2f}->{row['robustness'][c]['medium']:.2f} "
                                            f"({v['updates']} updates)" for c, v in row["rehearsed"].items())
    return f"{line}  | {row['hint'][label]}" + ("  -> done" if row.get("class_done") else "")
