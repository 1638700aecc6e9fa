"""Configuration of the feedback-driven teaching loop (`pepper-imitate teach`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from pepper_sim.labels import LABEL_RULE, is_label
from pepper_sim.retarget_methods import METHODS as RETARGET_METHODS
from vae.config import STRATEGIES


class TeachConfigError(ValueError):
    """A teaching-loop setting is invalid; the message names the field and the value."""


@dataclass(frozen=True)
class TeachConfig:
    """Every setting of one teaching run; stored in report.json and used again by `--resume`."""

    # Curriculum: the classes taught one after another (task-incremental, paper section V).
    classes: tuple[str, ...] = ("wave", "dance", "fly")
    # Incremental strategy of the learner: one of STRATEGIES (the paper's best multi-class one by default).
    strategy: str = "replay-continuous"
    # Stop teaching a class once its medium robustness reaches this value ...
    target: float = 0.9
    # ... for this many consecutive demonstrations (beyond the paper, which always shows 20).
    consecutive: int = 2
    # Most demonstrations asked for one class (the dataset's 20 training demonstrations per class).
    max_demos: int = 20
    # Class-conditioned samples scored as commands after every demonstration (paper: N = 100).
    n_samples: int = 100
    # Of those, how many are replayed in MuJoCo through the safety layer and scored as executed.
    n_executed: int = 10
    # Seed of the whole run: demonstrations, learner, sampling (same seed => same report on CPU).
    seed: int = 0
    # Real demonstrations (ICDL folder or motion file with a split) instead of the synthetic demonstrator.
    data: str | None = None
    # Synthetic only: seeded demonstrations per class the judge's intervals are fit on (the dataset's 20).
    reference_demos: int = 20
    # Synthetic only: held-out demonstrations per class for class success and test loss (the dataset's 10).
    heldout_demos: int = 10
    # Optional learner YAML (model/train/strategy sections, read by experiments.config_io).
    learner_config: str | None = None
    # Write RUN/videos/<label>.mp4 (demonstration | robot reconstruction | robot sample) at the end.
    videos: bool = True
    # Size of each video panel in pixels (the video is twice as wide).
    video_width: int = 320
    # Height of each video panel in pixels.
    video_height: int = 240
    # Torch intra-op threads (1 keeps runs bit-for-bit reproducible and leaves cores to the simulator).
    threads: int = 1
    # Retargeting of the performed samples: "3d" (the picture in 3D) or "planar" (arms in the frontal plane).
    retarget: str = "3d"

    def __post_init__(self) -> None:
        object.__setattr__(self, "classes", tuple(self.classes))
        if not self.classes or not all(is_label(c) for c in self.classes):
            raise TeachConfigError(f"field 'classes': need one or more labels (ASCII {LABEL_RULE}), got "
                                   f"{self.classes!r}")
        if len(set(self.classes)) != len(self.classes):
            raise TeachConfigError(f"field 'classes': labels repeat in {self.classes!r}")
        if self.strategy not in STRATEGIES:
            raise TeachConfigError(f"field 'strategy': {self.strategy!r} is not one of {STRATEGIES}")
        if not 0.0 < self.target <= 1.0:
            raise TeachConfigError(f"field 'target': {self.target!r} is not in (0, 1]")
        for name, low in (("consecutive", 1), ("max_demos", 1), ("n_samples", 2), ("n_executed", 1),
                          ("reference_demos", 2), ("heldout_demos", 1), ("video_width", 16),
                          ("video_height", 16), ("threads", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise TeachConfigError(f"field {name!r}: {value!r} must be an integer >= {low}")
        if self.retarget not in RETARGET_METHODS:
            raise TeachConfigError(f"field 'retarget': {self.retarget!r} is not one of {RETARGET_METHODS}")
        if self.n_executed > self.n_samples:
            raise TeachConfigError(f"field 'n_executed': {self.n_executed} exceeds n_samples={self.n_samples}")
        if self.consecutive > self.max_demos:
            raise TeachConfigError(f"field 'consecutive': {self.consecutive} exceeds max_demos={self.max_demos}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (tuples as lists)."""
        d = asdict(self)
        d["classes"] = list(self.classes)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str = "<dict>") -> TeachConfig:
        """Rebuild from `to_dict()` output; unknown or mistyped fields raise TeachConfigError naming the source."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise TeachConfigError(f"{source}: field {unknown[0]!r}: unknown teach setting")
        try:
            return cls(**d)
        except TeachConfigError as exc:
            raise TeachConfigError(f"{source}: {exc}") from exc
        except TypeError as exc:
            raise TeachConfigError(f"{source}: {exc}") from exc
