"""Judging the learner after each step: samples scored as commands and as executed in MuJoCo.

`LearnerEvaluator` scores a strategy's seeded samples as commands (robustness at 3 levels, diversity,
coverage, novelty, class success of the reconstructed held-out demos, test loss); `make_accept` is the
replay filter the learner is given. Arrays in, arrays out: ``vae`` never imports ``evaluation``.
`judge_step` draws the samples once per class, scores them, explains what fails, replays the first K
of every class through the safety layer in one batched rollout and scores the trajectories it measured
(mapped back to planar angles).

The executed motion is judged twice: against the same intervals as the commands (what the person
did), and against ``reachable`` intervals, fit on the pictures of the judge's demonstrations as the
robot can show them (retargeted by the run's method and clamped into the joint ranges): does the
robot perform the class as well as its body allows? With the planar method (elbows in the frontal
plane stop at 89.5 deg, people fold to 180) the two differ; with the 3D method they nearly agree.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from evaluation.coverage import spread
from evaluation.diversity import diversity
from evaluation.failures import describe_failures, failure_breakdown
from evaluation.intervals import DEFAULT_LEVEL, LEVELS, Intervals
from experiments.run.config import N_SAMPLES
from experiments.run.state import MotorRange
from pepper_sim.files.motion_file import Motions
from pepper_sim.retarget.frontal import arm_up_from_majority, picture_deg
from pepper_sim.retarget.methods import DEFAULT_METHOD
from pepper_sim.robot.joints import limit_arrays
from pepper_sim.sim.safety import summarize_reports
from pepper_sim.sim.simulator import PepperSimulator
from vae.config import DEFAULT_TEMPERATURE
from vae.data import denormalize, normalize

HINT_LEVEL = DEFAULT_LEVEL  # failures are explained at the level of the stop rule
# Class success (reconstructions of the test demos) is judged at this level; the paper does not say which.
CLASS_SUCCESS_LEVEL = DEFAULT_LEVEL
# What costs more than linear time in the demonstrations of a class uses at most this many of them, evenly spread
# over the class's rows: the reachable intervals (retargeting one takes about 15 ms) and the yardsticks of diversity
# and coverage (pairwise distances). The intervals use every demonstration. The real data has 20 per class.
YARDSTICK_DEMOS = 100


def spread_rows(motions: Motions, limit: int = YARDSTICK_DEMOS) -> Motions:
    """At most ``limit`` sequences per label, evenly spread over that label's rows (all when fewer)."""
    keep = []
    for label in motions.classes:
        rows = np.flatnonzero(motions.labels == label)
        keep.append(rows if len(rows) <= limit else rows[np.linspace(0, len(rows) - 1, limit).round().astype(int)])
    return motions.select(np.sort(np.concatenate(keep)))


def make_accept(intervals: Intervals,
                level: str = DEFAULT_LEVEL) -> Callable[[str, np.ndarray, np.ndarray], np.ndarray]:
    """``accept(label, x_norm (N, T, 4), lengths) -> bool (N,)``: samples inside the class's intervals at level."""
    def accept(label: str, x_norm: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        return intervals.accepts(label, denormalize(x_norm), np.asarray(lengths), level)
    return accept


def sequences_of(motions: Motions) -> list[np.ndarray]:
    """The valid frames of every sequence, normalised (degrees / 180)."""
    return [normalize(motions.sequence(i)) for i in range(len(motions))]


class LearnerEvaluator:
    """After a demonstration: robustness (3 levels), diversity, coverage and novelty of the samples, class success
    and test loss.

    ``reference`` holds the training demonstrations (diversity's yardstick); ``test`` the held-out ones
    (class success, test loss). Each class is judged on the samples ``strategy.sample(label, n, seed)``
    with the same seed every time, so successive rows differ only by what the model learned.
    """

    def __init__(self, intervals: Intervals, reference: Motions, test: Motions | None, *, n_samples: int = N_SAMPLES,
                 seed: int = 0, temperature: float = DEFAULT_TEMPERATURE) -> None:
        self.intervals = intervals
        self.n_samples = int(n_samples)
        self.seed = int(seed)
        self.temperature = float(temperature)
        self.reference = {c: spread_rows(reference.where(label=c)) for c in reference.classes}
        self.test = {} if test is None else {c: test.where(label=c) for c in test.classes}
        self.test_seqs = {c: sequences_of(m) for c, m in self.test.items()}
        self.real = {c: self.real_figures(c) for c in self.test if c in self.reference and len(self.test[c]) > 1}

    def real_figures(self, label: str) -> dict[str, float]:
        """What the held-out real demonstrations of ``label`` score: the yardstick beside the samples' figures."""
        ref, test = self.reference[label], spread_rows(self.test[label])
        figures = spread(test.angles_deg, test.lengths, ref.angles_deg, ref.lengths)
        return {"diversity": diversity(test.angles_deg, test.lengths, ref.angles_deg, ref.lengths),
                "coverage": figures["coverage"], "top_share": figures["top_share"], "novelty": figures["novelty"],
                "medium": self.intervals.sample_accuracy(label, test.angles_deg, test.lengths, "medium")}

    def judge(self, label: str, deg: np.ndarray, lengths: np.ndarray) -> dict[str, float]:
        """Sample accuracy of sequences (degrees) at every level."""
        verdicts = self.intervals.verdicts(label, deg, lengths, LEVELS)
        return {level: float(v.mean()) for level, v in verdicts.items()}

    def robustness(self, strategy: Any) -> dict[str, dict[str, float]]:
        """Only the robustness (3 levels) of every class the strategy has learned, on the same seeded samples."""
        return {label: self.judge(label, deg, lengths) for label, (deg, lengths) in self.samples(strategy).items()}

    def samples(self, strategy: Any) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The seeded samples of every class the strategy has learned, in degrees: {label: (deg, lengths)}."""
        drawn = {label: strategy.sample(label, self.n_samples, self.seed, temperature=self.temperature)
                 for label in strategy.classes}
        return {label: (denormalize(x), lengths) for label, (x, lengths) in drawn.items()}

    def __call__(self, strategy: Any, samples: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
                 ) -> dict[str, dict[str, Any]]:
        """Metrics of every class the strategy has learned: {robustness, diversity, coverage, top_share, novelty,
        class_success, test_loss}; ``samples``: those of `samples` when already drawn."""
        row: dict[str, dict[str, Any]] = {key: {} for key in ("robustness", "diversity", "coverage", "top_share",
                                                              "novelty", "class_success", "test_loss")}
        for label, (deg, lengths) in (samples or self.samples(strategy)).items():
            row["robustness"][label] = self.judge(label, deg, lengths)
            ref = self.reference[label]
            row["diversity"][label] = diversity(deg, lengths, ref.angles_deg, ref.lengths)
            figures = spread(deg, lengths, ref.angles_deg, ref.lengths)
            for key in ("coverage", "top_share", "novelty"):
                row[key][label] = figures[key]
            if label in self.test_seqs:
                rx, rl, terms = strategy.heldout(self.test_seqs[label], label)
                row["class_success"][label] = self.judge(label, denormalize(rx), rl)[CLASS_SUCCESS_LEVEL]
                row["test_loss"][label] = terms["total"]
        return row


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
    def from_motions(cls, motions: Motions, source: str, method: str = DEFAULT_METHOD) -> Judge:
        """Fit the intervals on the ``train`` split; hold out the ``test`` split; ``method``: the retargeting
        whose reach the ``reachable`` intervals describe."""
        from pepper_sim.sim.execute import retarget_motions

        train = motions.where(split="train")
        majority = arm_up_from_majority(train)
        limits = limit_arrays()
        fitted = spread_rows(train)
        shown = [picture_deg(np.clip(q, limits["lower"], limits["upper"]))[0]
                 for q in retarget_motions(fitted, majority, method)]
        reachable = Motions.from_sequences(shown, fitted.labels.tolist(), fps=train.fps)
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

    def evaluator(self, n_samples: int, seed: int, temperature: float = DEFAULT_TEMPERATURE) -> LearnerEvaluator:
        """The learner's evaluation callback on this judge's data."""
        return LearnerEvaluator(self.intervals, self.reference, self.heldout, n_samples=n_samples, seed=seed,
                                temperature=temperature)


def execute(judge: Judge, samples: dict[str, tuple[np.ndarray, np.ndarray]], k: int, method: str,
            sim: PepperSimulator, motors: MotorRange) -> dict[str, dict[str, Any]]:
    """Replay the first ``k`` samples (degrees) of every class through the safety layer in one rollout; per class:
    robustness of the measured motion, the same against the reachable intervals, and the safety summary."""
    from pepper_sim.sim.execute import execute_all

    jobs = [(label, deg[i, :n]) for label, (deg, lengths) in samples.items()
            for i, n in enumerate(lengths[:k].tolist())]
    results = execute_all([planar for _, planar in jobs], [judge.arm_up[label] for label, _ in jobs], judge.fps, sim,
                          method)
    out: dict[str, dict[str, Any]] = {}
    for label, (deg, lengths) in samples.items():
        mine = [r for (lab, _), r in zip(jobs, results, strict=True) if lab == label]
        measured = np.zeros_like(deg[:k], dtype=np.float32)
        for i, result in enumerate(mine):
            n = int(lengths[i])
            measured[i, :n] = result.planar_deg[:n]
            motors.add(result.commanded_rad)
        used = lengths[:k]
        out[label] = {"robustness": _accuracy(judge.intervals.verdicts(label, measured, used, LEVELS)),
                      "reachable": _accuracy(judge.reachable.verdicts(label, measured, used, LEVELS)),
                      "safety": summarize_reports([r.safety for r in mine])}
    return out


def _accuracy(verdicts: dict[str, np.ndarray]) -> dict[str, float]:
    return {level: float(v.mean()) for level, v in verdicts.items()}


def judge_step(judge: Judge, evaluator: LearnerEvaluator, learner: Any, n_executed: int, method: str,
               sim: PepperSimulator, motors: MotorRange) -> dict[str, Any]:
    """Every learned class judged on one draw of its seeded samples: the command metrics, the failure breakdown
    and hint, and (``n_executed`` > 0) the first ``n_executed`` executed; the motor range grows by what was sent."""
    deg = evaluator.samples(learner)
    row: dict[str, Any] = evaluator(learner, deg)
    row["failures"] = {label: failure_breakdown(judge.intervals, label, d, n, HINT_LEVEL)
                       for label, (d, n) in deg.items()}
    row["hint"] = {label: describe_failures(row["failures"][label], top_share=row["top_share"][label])
                   for label in deg}
    executed = execute(judge, deg, n_executed, method, sim, motors) if n_executed > 0 else {}
    row["executed_robustness"] = {label: e["robustness"] for label, e in executed.items()}
    row["executed_reachable"] = {label: e["reachable"] for label, e in executed.items()}
    row["safety_rate"] = {label: e["safety"]["safe_fraction"] for label, e in executed.items()}
    row["safety"] = {label: e["safety"] for label, e in executed.items()}
    return row


def progress_line(row: dict[str, Any], target: float | None) -> str:
    """One line per demonstration: the taught class's numbers, the other classes' medium, what fails."""
    label = row["class"]
    r = row["robustness"][label]
    others = " ".join(f"{c} {v['medium']:.2f}" for c, v in row["robustness"].items() if c != label)
    line = (f"#{row['step']:>3} {label:<8} demo {row['demos_seen']:>2}  robustness d/m/e {r['difficult']:.2f}/"
            f"{r['medium']:.2f}/{r['easy']:.2f}" + ("" if target is None else f" (target {target:.2f})"))
    if label in row["executed_robustness"]:
        line += (f"  executed m {row['executed_robustness'][label]['medium']:.2f}"
                 f"  safe {row['safety_rate'][label]:.2f}")
    line += f"  diversity {row['diversity'][label]:.2f}"
    if others:
        line += f"  | others m: {others}"
    if row.get("rehearsed"):
        line += "  | rehearsed " + " ".join(f"{c} {v['medium_before']:.2f}->{row['robustness'][c]['medium']:.2f} "
                                            f"({v['updates']} updates)" for c, v in row["rehearsed"].items())
    line = f"{line}  | {row['hint'][label]}"
    missing = row.get("missing")  # teaching runs: the conditions that keep the class from ending
    if row.get("class_done"):
        return line + ("  -> done" if not missing else f"  -> done at the most demos, missing {'; '.join(missing)}")
    return line + (f"  -> not done: {'; '.join(missing)}" if missing else "")
