"""Judging the learner after each step: samples scored as commands and as executed in MuJoCo.

`LearnerEvaluator` scores a strategy's seeded samples as commands (robustness at 3 levels, diversity,
coverage, novelty, class success of the reconstructed held-out demos, test loss); `make_accept` is the
replay filter the learner is given. Arrays in, arrays out: ``vae`` never imports ``evaluation``.
`judge_step` draws the samples once per class, scores them, explains what fails, replays the first K
of every class (or of the classes a teaching step measures, `executed_turn`; the others are carried,
`carry_measured`, and measured at the curriculum's end, `measure_rest`) through the safety layer in one
batched rollout and scores the trajectories it measured (mapped back to planar angles).

The executed motion is judged twice: against the same intervals as the commands (what the person
did), and against ``reachable`` intervals, fit on the pictures of the judge's demonstrations as the
robot can show them (retargeted by the run's method and clamped into the joint ranges): does the
robot perform the class as well as its body allows? With the planar method (elbows in the frontal
plane stop at 89.5 deg, people fold to 180) the two differ; with the 3D method they nearly agree.

With flag channels (`experiments.run.channels`) a sample is accepted only when the share of its frames with each
flag set (the forearm's side, the hand open) also lies in the class's `ShareIntervals`; the executed motion's
forearm sides are read from the robot's picture. Frontal runs also compare the robot's frontal picture with the
sample's, frame by frame (`pepper_sim.files.pose_angles.picture_error_pct`): elbow and wrist with unit limbs, in
% of the arm's length, so a forearm shown up where the sample's was down is a large error even where the planar
angles agree.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from evaluation.coverage import spread
from evaluation.diversity import diversity
from evaluation.failures import describe_failures, failure_breakdown
from evaluation.features import FEATURES
from evaluation.generalization import CENTRES, heldout_balance
from evaluation.intervals import DEFAULT_LEVEL, LEVELS, NOISE_FLOOR_DEG, Intervals, ShareIntervals
from experiments.run.channels import FLAG_CHANNELS, Channels
from experiments.run.config import N_SAMPLES
from experiments.run.state import MotorRange
from pepper_sim.files.motion_file import PLANAR_COLUMNS, Motions
from pepper_sim.files.pose_angles import forearm_raised, picture_error_pct, picture_summary_pct
from pepper_sim.retarget.frontal import arm_up_from_majority, picture_deg
from pepper_sim.retarget.methods import DEFAULT_METHOD
from pepper_sim.robot.joints import hand_targets, limit_arrays
from pepper_sim.sim.safety import summarize_reports
from pepper_sim.sim.simulator import PepperSimulator
from vae.config import DEFAULT_TEMPERATURE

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


PICTURE_MISS = 10.0  # % of the arm's length: a frame whose elbow or wrist is farther off is a picture miss
Drawn = tuple[np.ndarray, np.ndarray, np.ndarray | None]  # degrees (N, T, 4), lengths (N,), flags (N, T, 4) or None


def sequences_of(motions: Motions) -> list[np.ndarray]:
    """The valid frames of every sequence as the paper's learner sees them (degrees / 180)."""
    return Channels(False, motions.representation).encode_all(motions)


def make_accept(judge: Judge, level: str = DEFAULT_LEVEL) -> Callable[[str, np.ndarray, np.ndarray], np.ndarray]:
    """``accept(label, x_norm (N, T, F), lengths) -> bool (N,)``: samples inside the class's intervals at level."""
    def accept(label: str, x_norm: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        deg, flags = judge.channels.decode(x_norm, lengths)
        return verdicts_of(judge.intervals, judge.shares, judge.channels, label, deg, np.asarray(lengths), flags,
                           {level: 0})[level]
    return accept


def verdicts_of(intervals: Intervals, shares: ShareIntervals | None, channels: Channels, label: str,
                deg: np.ndarray, lengths: np.ndarray, flags: np.ndarray | None,
                levels: dict[str, float] | None = None) -> dict[str, np.ndarray]:
    """{level: (N,) bool}: the angles' features (`Channels.interval_angles`) inside the intervals and (with ``shares``
    and ``flags``) every flag's share of frames inside its share interval; ``levels``: names of LEVELS (their values
    are not used).

    The forearm sides are read from the (frontal) angles themselves (`forearm_raised`), the hands from ``flags``."""
    names = LEVELS if levels is None else {name: LEVELS[name] for name in levels}
    verdicts = intervals.verdicts(label, channels.interval_angles(deg), lengths, names)
    if shares is None or flags is None:
        return verdicts
    judged = judged_flags(deg, flags)
    return {level: v & shares.accepts(label, judged, lengths, level) for level, v in verdicts.items()}


def judged_flags(deg: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """(..., 4) bool flags as the share intervals judge them: the forearm sides read from the frontal angles
    (`forearm_raised`), the hands from ``flags``."""
    return np.concatenate([forearm_raised(deg), flags[..., 2:]], axis=-1)


class LearnerEvaluator:
    """After a demonstration: robustness (3 levels), diversity, coverage and novelty of the samples, class success
    and test loss.

    ``reference`` holds the training demonstrations (diversity's yardstick); ``test`` the held-out ones
    (class success, test loss, and the samples' held-out balance around the person's ``centres``,
    `evaluation.generalization.CENTRES`). Each class is judged on the samples ``strategy.sample(label, n, seed)``
    with the same seed every time, so successive rows differ only by what the model learned.
    """

    def __init__(self, intervals: Intervals, reference: Motions, test: Motions | None, *, n_samples: int = N_SAMPLES,
                 seed: int = 0, temperature: float = DEFAULT_TEMPERATURE, channels: Channels | None = None,
                 shares: ShareIntervals | None = None, floor: np.ndarray | None = None,
                 centres: tuple[str, ...] = CENTRES) -> None:
        self.intervals = intervals
        self.floor = floor  # the judge's noise floor, also the held-out balance's tolerance
        self.channels = channels or Channels(False, reference.representation)
        self.shares = shares
        self.n_samples = int(n_samples)
        self.seed = int(seed)
        self.temperature = float(temperature)
        self.reference = {c: spread_rows(reference.where(label=c)) for c in reference.classes}
        self.test = {} if test is None else {c: test.where(label=c) for c in test.classes}
        self.test_seqs = {c: self.channels.encode_all(m) for c, m in self.test.items()}
        self.centres = centres
        self.real = {c: self.real_figures(c) for c in self.test if c in self.reference and len(self.test[c]) > 1}

    def real_figures(self, label: str) -> dict[str, float]:
        """What the held-out real demonstrations of ``label`` score: the yardstick beside the samples' figures."""
        ref, test = self.reference[label], spread_rows(self.test[label])
        figures = spread(test.angles_deg, test.lengths, ref.angles_deg, ref.lengths)
        return {"diversity": diversity(test.angles_deg, test.lengths, ref.angles_deg, ref.lengths),
                "coverage": figures["coverage"], "top_share": figures["top_share"], "novelty": figures["novelty"],
                "medium": self.intervals.sample_accuracy(label, self.channels.interval_angles(test.angles_deg),
                                                         test.lengths, "medium")}

    def judge(self, label: str, deg: np.ndarray, lengths: np.ndarray,
              flags: np.ndarray | None = None) -> dict[str, float]:
        """Sample accuracy of sequences (degrees, and their flags when the run has flag channels) at every level."""
        verdicts = verdicts_of(self.intervals, self.shares, self.channels, label, deg, lengths, flags)
        return {level: float(v.mean()) for level, v in verdicts.items()}

    def robustness(self, strategy: Any) -> dict[str, dict[str, float]]:
        """Only the robustness (3 levels) of every class the strategy has learned, on the same seeded samples."""
        return {label: self.judge(label, *drawn) for label, drawn in self.samples(strategy).items()}

    def samples(self, strategy: Any, labels: list[str] | None = None) -> dict[str, Drawn]:
        """The seeded samples of every class the strategy has learned (or of ``labels``; a class's draw does not
        depend on the others): {label: (degrees, lengths, flags)}."""
        drawn = {label: strategy.sample(label, self.n_samples, self.seed, temperature=self.temperature)
                 for label in (strategy.classes if labels is None else labels)}
        return {label: self.decoded(x, lengths) for label, (x, lengths) in drawn.items()}

    def decoded(self, x: np.ndarray, lengths: np.ndarray) -> Drawn:
        """Learner units -> (degrees, lengths, flags)."""
        deg, flags = self.channels.decode(x, lengths)
        return deg, lengths, flags

    def __call__(self, strategy: Any, samples: dict[str, Drawn] | None = None,
                 heldout: list[str] | None = None) -> dict[str, dict[str, Any]]:
        """Metrics of every class the strategy has learned: {robustness, diversity, coverage, top_share, novelty,
        class_success, test_loss, heldout_balance}; ``samples``: those of `samples` when already drawn; ``heldout``:
        the classes whose held-out figures (class success, test loss) are measured (None: all)."""
        row: dict[str, dict[str, Any]] = {key: {} for key in ("robustness", "diversity", "coverage", "top_share",
                                                              "novelty", "heldout_balance")}
        drawn = samples or self.samples(strategy)
        for label, (deg, lengths, flags) in drawn.items():
            row["robustness"][label] = self.judge(label, deg, lengths, flags)
            ref = self.reference[label]
            row["diversity"][label] = diversity(deg, lengths, ref.angles_deg, ref.lengths)
            figures = spread(deg, lengths, ref.angles_deg, ref.lengths)
            for key in ("coverage", "top_share", "novelty"):
                row[key][label] = figures[key]
            if label in self.test:  # the samples' centre among the held-out demos
                test = self.test[label]
                row["heldout_balance"][label] = heldout_balance(
                    self.channels.interval_angles(deg), lengths, self.channels.interval_angles(test.angles_deg),
                    test.lengths, self.floor, self.centres)
        return {**row, **self.heldout_figures(strategy, list(drawn) if heldout is None else heldout)}

    def heldout_figures(self, strategy: Any, labels: list[str]) -> dict[str, dict[str, float]]:
        """{class_success, test_loss} of ``labels`` (those with held-out demonstrations): the reconstructions of the
        held-out demos judged at CLASS_SUCCESS_LEVEL, and the ELBO on them."""
        out: dict[str, dict[str, float]] = {"class_success": {}, "test_loss": {}}
        for label in labels:
            if label in self.test_seqs:
                rx, rl, terms = strategy.heldout(self.test_seqs[label], label)
                out["class_success"][label] = self.judge(label, *self.decoded(rx, rl))[CLASS_SUCCESS_LEVEL]
                out["test_loss"][label] = terms["total"]
        return out


@dataclass
class Judge:
    """The intervals and demonstrations every sample is judged against."""

    intervals: Intervals
    reference: Motions  # the judge's training split: intervals and diversity's yardstick
    heldout: Motions  # held-out demonstrations: class success and test loss
    arm_up: dict[str, np.ndarray]  # per class (2,) bool: the robot's arms up or down (training-frame majority)
    source: str  # where the judge's demonstrations come from, in words
    reachable: Intervals  # the same demonstrations as the robot's retargeting can show them
    channels: Channels  # what the learner's sequences hold (`experiments.run.channels`)
    shares: ShareIntervals | None  # with flag channels: the share of frames with each flag set, per class
    floor: np.ndarray | None = None  # (4, 2) degrees: the narrowest interval (the noise floor), None: min/max alone

    @classmethod
    def from_motions(cls, motions: Motions, source: str, method: str = DEFAULT_METHOD,
                     flag_channels: str = "auto", noise_floor: bool = False) -> Judge:
        """Fit the intervals on the ``train`` split; hold out the ``test`` split; ``method``: the retargeting
        whose reach the ``reachable`` intervals describe; ``flag_channels``: `experiments.run.channels.SETTINGS`;
        ``noise_floor``: no interval narrower than `NOISE_FLOOR_DEG` (`Intervals.with_floor`)."""
        from pepper_sim.sim.execute import retarget_motions

        train = motions.where(split="train")
        majority = arm_up_from_majority(train)
        limits = limit_arrays()
        fitted = spread_rows(train)
        shown = [picture_deg(np.clip(q, limits["lower"], limits["upper"]), train.representation)[0]
                 for q in retarget_motions(fitted, majority, method)]
        reachable = Motions.from_sequences(shown, fitted.labels.tolist(), fps=train.fps)
        channels = Channels.of(flag_channels, train.representation)
        flags = channels.flags_of(train)
        shares = None if flags is None else ShareIntervals.fit(flags, train.lengths, train.labels, FLAG_CHANNELS)
        floor = NOISE_FLOOR_DEG if noise_floor else None

        def fit(m: Motions) -> Intervals:
            fitted = Intervals.fit(channels.interval_angles(m.angles_deg), m.lengths, m.labels)
            return fitted if floor is None else fitted.with_floor(floor)

        return cls(fit(train), train, motions.where(split="test"), majority, source, fit(reachable), channels, shares,
                   floor)

    @property
    def fps(self) -> float:
        """Frame rate of the demonstrations (the robot replays samples at it)."""
        return self.reference.fps

    def describe(self) -> dict[str, Any]:
        """The judge in report.json: source, demonstrations per class and split, the intervals."""
        def counts(m: Motions) -> dict[str, int]:
            return {c: int(np.sum(m.labels == c)) for c in m.classes}

        out = {"source": self.source, "train": counts(self.reference), "test": counts(self.heldout),
               "arm_up": {c: v.tolist() for c, v in self.arm_up.items()}, "intervals": self.intervals.to_dict(),
               "representation": self.channels.representation, "flag_channels": self.channels.flags,
               "noise_floor": None if self.floor is None else {
                   joint: {feat: float(self.floor[j, f]) for f, feat in enumerate(FEATURES)}
                   for j, joint in enumerate(PLANAR_COLUMNS)}}
        if self.shares is not None:
            out["share_intervals"] = self.shares.to_dict()
        return out

    @property
    def frontal(self) -> bool:
        """The angles are frontal ones (they name the picture; the robot needs no arm-up flags)."""
        return self.channels.representation == "frontal"

    def evaluator(self, n_samples: int, seed: int, temperature: float = DEFAULT_TEMPERATURE,
                  centres: tuple[str, ...] = CENTRES) -> LearnerEvaluator:
        """The learner's evaluation callback on this judge's data; ``centres``: the person's centres of the
        held-out balance (`evaluation.generalization.CENTRES`)."""
        return LearnerEvaluator(self.intervals, self.reference, self.heldout, n_samples=n_samples, seed=seed,
                                temperature=temperature, channels=self.channels, shares=self.shares, floor=self.floor,
                                centres=centres)

    def targets(self, label: str, planar: np.ndarray, flags: np.ndarray | None,
                method: str) -> tuple[np.ndarray, np.ndarray | None]:
        """(T, 10) arm joint targets of one sample (degrees, flags (T, 4) or None) by ``method``, and (T, 2) hand
        targets from its hand channels (None without flag channels: the hands hold)."""
        from pepper_sim.retarget.frontal import planar_to_joints

        joints = planar_to_joints(planar, self.arm_up[label], method=method, fps=self.fps,
                                  representation=self.channels.representation)
        return joints, None if flags is None else hand_targets(flags[:, 2:])


def executed_flags(result: Any, n: int, flags: np.ndarray) -> np.ndarray:
    """(n, 4) bool flags the robot showed: its forearm sides read from its frontal picture, its hands measured
    (``ReplayResult.hand_open``; as commanded on a model without hand joints)."""
    hands = flags[:n, 2:] if result.hand_open is None else result.hand_open[:n]
    return np.concatenate([forearm_raised(result.frontal_deg[:n]), hands], axis=1)


def execute(judge: Judge, samples: dict[str, Drawn], k: int, method: str, sim: PepperSimulator,
            motors: MotorRange) -> dict[str, dict[str, Any]]:
    """Replay the first ``k`` samples of every class through the safety layer in one rollout; per class:
    robustness of the measured motion, the same against the reachable intervals, the safety summary and (frontal
    runs) the picture error per frame."""
    jobs = [(label, deg[i, :n], None if flags is None else flags[i, :n])
            for label, (deg, lengths, flags) in samples.items() for i, n in enumerate(lengths[:k].tolist())]
    targets = [judge.targets(label, planar, flags, method) for label, planar, flags in jobs]
    results = sim.replay_many([q for q, _ in targets], fps=judge.fps, hands=[h for _, h in targets])
    out: dict[str, dict[str, Any]] = {}
    for label, (deg, lengths, flags) in samples.items():
        mine = [r for (lab, _, _), r in zip(jobs, results, strict=True) if lab == label]
        measured = np.zeros_like(deg[:k], dtype=np.float32)
        shown = None if flags is None else np.zeros_like(flags[:k])
        errors = []
        for i, result in enumerate(mine):
            n = int(lengths[i])
            measured[i, :n] = (result.frontal_deg if judge.frontal else result.planar_deg)[:n]
            if shown is not None:
                shown[i, :n] = executed_flags(result, n, flags[i])
            if judge.frontal:
                errors.append(picture_error_pct(deg[i, :n], result.frontal_deg[:n]))
            motors.add(result.commanded_rad)
        used = lengths[:k]
        out[label] = {"robustness": _accuracy(verdicts_of(judge.intervals, judge.shares, judge.channels, label,
                                                          measured, used, shown)),
                      "reachable": _accuracy(judge.reachable.verdicts(label, judge.channels.interval_angles(measured),
                                                                      used, LEVELS)),
                      "safety": summarize_reports([r.safety for r in mine])}
        if errors:
            out[label]["picture"] = picture_summary_pct(errors, PICTURE_MISS)
        if shown is not None and judge.shares is not None:
            out[label]["hands"] = float(judge.shares.accepts(label, shown, used, "medium", "hand").mean())
            out[label]["forearm"] = float(judge.shares.accepts(label, shown, used, "medium", "forearm").mean())
    return out


def _accuracy(verdicts: dict[str, np.ndarray]) -> dict[str, float]:
    return {level: float(v.mean()) for level, v in verdicts.items()}


# The curve row's figures of the executed samples, {label: ...} each (`executed_figures`).
EXECUTED_KEYS = ("executed_robustness", "executed_reachable", "safety_rate", "safety", "executed_picture",
                 "executed_hands")
# What a teaching step measures for some classes only (`executed_turn`), the others carried (`carry_measured`).
ROTATED_KEYS = (*EXECUTED_KEYS, "class_success", "test_loss")


def judge_step(judge: Judge, evaluator: LearnerEvaluator, learner: Any, n_executed: int, method: str,
               sim: PepperSimulator, motors: MotorRange, measured: list[str] | None = None) -> dict[str, Any]:
    """Every learned class judged on one draw of its seeded samples: the command metrics, the failure breakdown
    and hint; the held-out figures and (``n_executed`` > 0) the first ``n_executed`` executed, of the classes
    ``measured`` (None: all); the motor range grows by what was sent."""
    deg = evaluator.samples(learner)
    row: dict[str, Any] = evaluator(learner, deg, measured)
    row["failures"] = {label: failure_breakdown(judge.intervals, label, judge.channels.interval_angles(d), n,
                                                HINT_LEVEL) for label, (d, n, _) in deg.items()}
    row["hint"] = {label: describe_failures(row["failures"][label], top_share=row["top_share"][label])
                   + share_hint(judge, label, *drawn) for label, drawn in deg.items()}
    chosen = deg if measured is None else {label: deg[label] for label in deg if label in measured}
    row.update(executed_figures(judge, chosen, n_executed, method, sim, motors))
    return row


def executed_figures(judge: Judge, samples: dict[str, Drawn], k: int, method: str, sim: PepperSimulator,
                     motors: MotorRange) -> dict[str, dict[str, Any]]:
    """{key of EXECUTED_KEYS: {label: figure}} of the first ``k`` of each class's ``samples`` replayed in MuJoCo
    (`execute`; all empty when ``k`` is 0)."""
    executed = execute(judge, samples, k, method, sim, motors) if k > 0 and samples else {}
    return {"executed_robustness": {label: e["robustness"] for label, e in executed.items()},
            "executed_reachable": {label: e["reachable"] for label, e in executed.items()},
            "safety_rate": {label: e["safety"]["safe_fraction"] for label, e in executed.items()},
            "safety": {label: e["safety"] for label, e in executed.items()},
            "executed_picture": {label: e["picture"] for label, e in executed.items() if "picture" in e},
            "executed_hands": {label: e["hands"] for label, e in executed.items() if "hands" in e}}


def executed_turn(taught: str, finished: list[str], turn: int) -> list[str]:
    """The classes a teaching step executes in MuJoCo and reconstructs the held-out demos of: the one being taught
    and finished class ``turn`` modulo their number (a rotation: every finished class once in ``len(finished)``
    steps)."""
    return [taught] + ([finished[turn % len(finished)]] if finished else [])


def carry_measured(row: dict[str, Any], previous: dict[str, Any] | None, measured: list[str]) -> None:
    """Complete a curve row whose ROTATED_KEYS figures cover only the classes ``measured``: every other class's are
    carried from ``previous`` (the curve's last row), and ``row["measured_at"]`` names, per class, the step whose
    model measured them (a row without it measured every class it holds at its own step)."""
    before: dict[str, int] = {}
    if previous is not None:
        before = previous.get("measured_at", dict.fromkeys(previous["robustness"], previous["step"]))
        _merge(row, {key: {**previous.get(key, {}), **row[key]} for key in ROTATED_KEYS})
    row["measured_at"] = {label: row["step"] if label in measured else before[label] for label in row["robustness"]}


def measure_rest(judge: Judge, evaluator: LearnerEvaluator, learner: Any, row: dict[str, Any], n_executed: int,
                 method: str, sim: PepperSimulator, motors: MotorRange) -> None:
    """Measure the ROTATED_KEYS figures of every class of ``row`` that were carried (`carry_measured`), on the same
    seeded samples: the row's figures are then all of the current model."""
    rest = [label for label, step in row.get("measured_at", {}).items() if step != row["step"]]
    if not rest:
        return
    figures = executed_figures(judge, evaluator.samples(learner, rest), n_executed, method, sim, motors)
    figures.update(evaluator.heldout_figures(learner, rest))
    _merge(row, {key: {**row[key], **figures[key]} for key in ROTATED_KEYS})
    row["measured_at"] = dict.fromkeys(row["robustness"], row["step"])


def _merge(row: dict[str, Any], figures: dict[str, dict[str, Any]]) -> None:
    """Set the row's figures to ``figures``, each in the order of the row's classes."""
    for key, values in figures.items():
        row[key] = {label: values[label] for label in row["robustness"] if label in values}


def share_hint(judge: Judge, label: str, deg: np.ndarray, lengths: np.ndarray, flags: np.ndarray | None) -> str:
    """``; forearm share outside in 12 %`` for each flag name whose share interval rejects samples (at HINT_LEVEL),
    or nothing (without flag channels too)."""
    if judge.shares is None or flags is None:
        return ""
    judged = judged_flags(deg, flags)
    out = ""
    for name in dict.fromkeys(judge.shares.names):
        missed = 1.0 - float(judge.shares.accepts(label, judged, lengths, HINT_LEVEL, name).mean())
        out += f"; {name} share outside in {100 * missed:.0f} %" if missed > 0 else ""
    return out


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
        if label in row.get("executed_picture", {}):
            line += f"  picture {row['executed_picture'][label]['median_pct']:.1f}%"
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
