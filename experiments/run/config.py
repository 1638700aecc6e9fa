"""Settings of one run of the session loop: a teaching run (`pepper-imitate teach`) or a training run (`train`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

from experiments.config_io import learner_configs
from experiments.errors import ExperimentError
from pepper_sim.files.labels import LABEL_RULE, is_label
from pepper_sim.retarget.methods import DEFAULT_METHOD
from pepper_sim.retarget.methods import METHODS as RETARGET_METHODS
from vae.config import DEFAULT_TEMPERATURE, STRATEGIES, TEMPERATURE, ConfigError, check_budget, resolve
from validation import Rule, Validated, boolean, checked, choice, integer, number, optional

PROTOCOLS = ("teach", "train")
# Tags that keep the seeds of the different random streams of a run apart.
STREAM_TAG, JUDGE_TAG, VIDEO_TAG, EVAL_TAG = 1, 2, 3, 4
# The classes in the order the paper names them in (section V). A train run without `classes` takes its data's own
# order instead (the ICDL folder's: dance, fly, wave), the order of the paper's learning-curve figures.
DEFAULT_CLASSES = ("wave", "dance", "fly")
N_SAMPLES = 100  # class-conditioned samples judged per class (the paper's N)
FLAG_SETTINGS = ("auto", "on", "off")  # RunConfig.flag_channels (`experiments.run.channels`)
FLOOR_SETTINGS = ("auto", "on", "off")  # RunConfig.noise_floor
STOP_RULES = ("generalize", "paper")  # RunConfig.stop_rule
BALANCE_CENTRES = ("median-or-mean", "median")  # RunConfig.balance_centre


def _valid_learner(value: Any) -> bool:
    """Learner sections that build valid learner configs; their own error names the section, field and value."""
    try:
        learner_configs(value, "RunConfig.learner")
    except ConfigError as exc:
        raise ExperimentError(str(exc)) from None
    return True


def derive_seed(seed: int, *keys: int) -> int:
    """A 32-bit seed for one (run seed, keys...) stream; stable across numpy versions."""
    import numpy as np  # here, so that the CLI's start-up (it reads this module's defaults) stays light

    return int(np.random.SeedSequence([seed, *keys]).generate_state(1)[0])


def labels_rule() -> Rule:
    """A curriculum: one or more distinct labels (stored as a tuple)."""
    return Rule(lambda v: isinstance(v, tuple | list) and len(v) > 0 and all(is_label(c) for c in v)
                and len(set(v)) == len(v), f"must be distinct labels (ASCII {LABEL_RULE})", tuple)


@dataclass(frozen=True)
class RunConfig(Validated):
    """Every setting of one run; stored in RUN/run_config.json and used again by `--resume`."""

    error = ExperimentError
    introduced: ClassVar[dict[str, Any]] = {"min_diversity": 0.0, "flag_channels": "off", "noise_floor": "off",
                                            "stop_rule": "paper", "balance_centre": "median"}

    # "teach": the feedback loop (a class ends at its target; finished classes are rehearsed; demonstrations in
    # file order). "train": the paper's protocol (every training demonstration, in an order shuffled by the seed;
    # samples judged with the run seed itself).
    protocol: str = checked("teach", choice(*PROTOCOLS))
    # Curriculum: the classes taught one after another (task-incremental, paper section V).
    classes: tuple[str, ...] = checked(DEFAULT_CLASSES, labels_rule())
    # Incremental strategy of the learner: replay-continuous, the paper's best learner of a whole curriculum (a grid
    # defaults to class-specific, the learner of the paper's hyperparameter search).
    strategy: str = checked("replay-continuous", choice(*STRATEGIES))
    # Stop teaching a class once its medium robustness reaches this value ...
    target: float = checked(0.9, number(0.0, 1.0, low_open=True))
    # ... for this many consecutive demonstrations (beyond the paper, which always shows 20).
    consecutive: int = checked(2, integer(1))
    # ... and its samples' diversity (`evaluation.diversity`) is at least this: the loop asks for more
    # demonstrations while its samples collapse onto one motion (0: robustness alone, the paper's rule).
    min_diversity: float = checked(0.5, number(0.0, 10.0))
    # ... and (teach) by this rule: "generalize" also asks the samples to be centred on the person's held-out
    # demonstrations (`evaluation.generalization`: at least 2 of 10 on each side of the samples' median mean angle
    # of every joint); "paper": the intervals alone (robustness, diversity, near its best).
    stop_rule: str = checked("generalize", choice(*STOP_RULES))
    # ... where the held-out demonstrations are counted around the person's median or mean ("median-or-mean": a
    # learner fit by squared error centres on the mean, which a skewed feature puts outside the band around the
    # median) or around the median alone ("median").
    balance_centre: str = checked("median-or-mean", choice(*BALANCE_CENTRES))
    # Most demonstrations asked for one class (the dataset's 20 training demonstrations per class).
    max_demos: int = checked(20, integer(1))
    # Class-conditioned samples scored as commands after every demonstration (paper: N = 100).
    n_samples: int = checked(N_SAMPLES, integer(2, 10_000))
    # Latent and phase spread of those samples (`vae.strategies.Strategy.sample`): 0 = the class template.
    temperature: float = checked(DEFAULT_TEMPERATURE, TEMPERATURE)
    # Of those, how many are replayed in MuJoCo through the safety layer and scored as executed.
    n_executed: int = checked(10, integer(0))
    # Seed of the whole run: demonstrations, learner, sampling (same seed => same report on CPU).
    seed: int = checked(0, integer(0, 2**32 - 1))
    # Real demonstrations (ICDL folder or motion file with a split) instead of the synthetic demonstrator.
    data: str | None = checked(None, optional(Rule(lambda v: isinstance(v, str) and v != "", "must be a path")))
    # Recorded data only: present only the first this many training demonstrations of each class (None: all).
    demos: int | None = checked(None, optional(integer(1)))
    # Synthetic only: a folder of the user's class specs, added to the shipped ones (`pepper_sim/specs/README.md`).
    specs: str | None = checked(None, optional(Rule(lambda v: isinstance(v, str) and v != "", "must be a path")))
    # Synthetic only: seeded demonstrations per class the judge's intervals are fit on (the dataset's 20).
    reference_demos: int = checked(20, integer(2))
    # Synthetic only: held-out demonstrations per class for class success and test loss (the dataset's 10).
    heldout_demos: int = checked(10, integer(1))
    # Learner settings that differ from its defaults: sections model / train / replay of plain values (a learner
    # YAML's content, `experiments.config_io`), kept here so that the run folder alone can be resumed.
    learner: Mapping[str, Any] = checked(None, Rule(_valid_learner, "must be learner sections"), factory=dict)
    # When to checkpoint: after every "step", or only when a "class" ends (a killed run then resumes from the last
    # finished class, to the same report; a train run's 60 checkpoints cost a third of its time).
    checkpoints: str = checked("step", choice("step", "class"))
    # Write RUN/videos/<label>.mp4 (demonstration | robot reconstruction | robot sample) at the end.
    videos: bool = checked(True, boolean())
    # Write RUN/plots/ (learning curves, accuracy matrix) at the end.
    plots: bool = checked(True, boolean())
    # Size of each video panel in pixels (the video is three panels wide).
    video_width: int = checked(320, integer(16, 4096))
    # Height of each video panel in pixels.
    video_height: int = checked(240, integer(16, 4096))
    # Torch intra-op threads (1 keeps runs bit-for-bit reproducible and leaves cores to the simulator).
    threads: int = checked(1, integer(1, 1024))
    # Retargeting of the performed samples: "3d" (the picture in 3D) or "planar" (arms in the frontal plane).
    retarget: str = checked(DEFAULT_METHOD, choice(*RETARGET_METHODS))
    # The learner's flag channels (`experiments.run.channels`: the forearm's side and the hand open per frame):
    # "auto" learns them from frontal motions (the synthetic demonstrator, files `demo --out` writes) and not from
    # the dataset's columns (the ICDL data: the paper's learner, bit for bit); "on" / "off" force it.
    flag_channels: str = checked("auto", choice(*FLAG_SETTINGS))
    # The judge's intervals are never narrower than the angle extraction's noise floor
    # (`evaluation.intervals.NOISE_FLOOR_DEG`): "auto" in teaching runs (synthetic and recorded judges) and not in
    # train runs (the paper's learning curves, bit for bit); "on" / "off" force it.
    noise_floor: str = checked("auto", choice(*FLOOR_SETTINGS))

    def check(self) -> None:
        """Rules across fields."""
        self.require(self.n_executed <= self.n_samples, "n_executed", f"exceeds n_samples={self.n_samples}")
        self.require(self.consecutive <= self.max_demos, "consecutive", f"exceeds max_demos={self.max_demos}")
        self.require(self.data is not None or (self.protocol == "teach" and self.demos is None), "data",
                     f"a {self.protocol} run with demos={self.demos!r} needs recorded demonstrations")
        self.require(self.data is None or self.specs is None, "specs",
                     "class specs are for the synthetic demonstrator; recorded data (data) brings its own classes")
        try:  # the learner's memory budget, for its updates and for the samples judged after every step
            model = resolve(self.strategy, *self.learner_configs().values())[0]
            check_budget(model, self.n_samples, "RunConfig.n_samples")
        except ConfigError as exc:
            raise ExperimentError(f"RunConfig.learner: {exc}") from None

    @property
    def balance_centres(self) -> tuple[str, ...]:
        """The person's centres of the held-out balance (`evaluation.generalization.CENTRES`)."""
        return ("median", "mean") if self.balance_centre == "median-or-mean" else ("median",)

    @property
    def floored(self) -> bool:
        """The judge's intervals have the noise floor (``noise_floor``, "auto" resolved by the protocol)."""
        return self.noise_floor == "on" or (self.noise_floor == "auto" and self.protocol == "teach")

    @property
    def eval_seed(self) -> int:
        """Seed of the samples judged after every step: the run seed itself in train runs (the learning-curve
        protocol), a stream of its own in teaching runs."""
        return self.seed if self.protocol == "train" else derive_seed(self.seed, EVAL_TAG)

    def learner_configs(self) -> dict[str, Any]:
        """The learner's {"model", "train", "replay"} config objects."""
        return learner_configs(self.learner, "RunConfig.learner")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (tuples as lists)."""
        return {**super().to_dict(), "classes": list(self.classes)}


# Every field's default (the options of `teach`, and of `train` with TRAIN_DEFAULTS over them).
FIELD_DEFAULTS: dict[str, Any] = {f.name: f.default for f in fields(RunConfig)}
# A training run's settings where they differ from RunConfig's (a teaching run's): the paper's protocol scores the
# samples as commands only, writes no videos and checkpoints when a class ends (`train`, grid trials).
TRAIN_DEFAULTS: dict[str, Any] = {"protocol": "train", "n_executed": 0, "videos": False, "checkpoints": "class"}
