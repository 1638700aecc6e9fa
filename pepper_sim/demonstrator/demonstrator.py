"""The synthetic demonstrator: generate a performance, render it from Pepper's camera, read the angles back.

``Demonstrator(seed=0).perform("wave", n=20)`` returns `Motions` whose angles, arm-up and hand-open
flags were extracted from the rendered pixels (markers -> COCO keypoints -> the frontal representation of
`pepper_sim.files.pose_angles`: full-circle shoulders, signed elbows), never copied from the generator.
`record` also returns the ground truth and, when asked, the frames (for a video).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pepper_sim.demonstrator.generator import Performance, generate
from pepper_sim.demonstrator.markers import detect
from pepper_sim.demonstrator.skeleton import pose_to_qpos
from pepper_sim.demonstrator.spec import ClassSpec, SpecError, load_specs
from pepper_sim.demonstrator.stage import CAMERA, HEIGHT, WIDTH, Stage
from pepper_sim.files.motion_file import FPS, Motions
from pepper_sim.files.pose_angles import keypoints_to_columns, wrap_deg


@dataclass(frozen=True)
class Take:
    """One recorded demonstration: what was performed, what was seen, what was read."""

    truth: Performance  # generator ground truth
    columns: np.ndarray  # (T, 8) frontal columns extracted from the pixels
    keypoints: np.ndarray  # (T, 18, 3) detected COCO-18 keypoints (x, y, confidence)
    frames: np.ndarray | None  # (T, H, W, 3) uint8 RGB, when kept

    @property
    def errors_deg(self) -> np.ndarray:
        """(T, 4) absolute extraction error of the frontal angles against the ground truth."""
        return np.abs(wrap_deg(self.columns[:, :4] - self.truth.planar_deg))


def takes_to_motions(label: str, takes: list[Take], split: list[str] | None = None) -> Motions:
    """Extracted columns of ``takes`` -> Motions (angles, arm_up and hand_open from the pixels)."""
    return Motions.from_sequences(
        [t.columns[:, :4].astype(np.float32) for t in takes],
        [label] * len(takes),
        fps=FPS,
        arm_up=[t.columns[:, 4:6] >= 50 for t in takes],
        hand_open=[t.columns[:, 6:8] >= 50 for t in takes],
        split=split,
        source=f"<demonstrator:{label}>",
        representation="frontal",
    )


class Demonstrator:
    """A seeded synthetic demonstrator of the shipped classes and those of the spec folder ``specs`` (or of a dict
    of specs, as given).

    Demonstrations of a class are numbered in the order they are asked for; number k of a class
    is the same for the same seed whatever else was performed before.
    """

    def __init__(self, seed: int = 0, specs: str | os.PathLike[str] | dict[str, ClassSpec] | None = None,
                 scene: str | os.PathLike[str] | None = None, camera: str = CAMERA, width: int = WIDTH,
                 height: int = HEIGHT) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise SpecError(f"field 'seed': {seed!r} is not a non-negative integer")
        self.seed = int(seed)
        self.specs = dict(specs) if isinstance(specs, dict) else load_specs(specs)
        self._scene = Path(scene) if scene is not None else None
        self._camera, self._size = camera, (int(width), int(height))
        self._stage: Stage | None = None
        self._count = dict.fromkeys(self.specs, 0)

    @property
    def classes(self) -> list[str]:
        """Labels this demonstrator can perform, in spec-file order."""
        return list(self.specs)

    @property
    def stage(self) -> Stage:
        """The rendered scene (built on first use)."""
        if self._stage is None:
            self._stage = Stage(self._scene, self._camera, *self._size)
        return self._stage

    def _spec(self, label: str) -> ClassSpec:
        if label not in self.specs:
            raise SpecError(f"field 'label': {label!r} is not one of {self.classes}")
        return self.specs[label]

    def take(self, truth: Performance, keep_frames: bool = False) -> Take:
        """Render ``truth`` and extract its angles from the frames (repeated camera frames rendered once)."""
        source, where = np.unique(truth.image_index, return_inverse=True)
        frames = self.stage.render(pose_to_qpos(truth.hinge_deg[source], truth.hand_open[source]))
        body, hands = detect(frames)
        body, hands = body[where], hands[where]
        columns = keypoints_to_columns(body, "coco18", hands=hands, representation="frontal")
        return Take(truth, columns, body, frames[where] if keep_frames else None)

    def record(self, label: str, n: int = 1, keep_frames: bool = False) -> list[Take]:
        """The next ``n`` demonstrations of ``label``, with ground truth (and frames if ``keep_frames``)."""
        spec = self._spec(label)
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise SpecError(f"field 'n': {n!r} is not a positive integer")
        start = self._count[label]
        self._count[label] += int(n)
        return [self.take(generate(spec, self.seed, start + i), keep_frames) for i in range(int(n))]

    def perform(self, label: str, n: int = 1) -> Motions:
        """The next ``n`` demonstrations of ``label`` as Motions extracted from the pixels."""
        return takes_to_motions(label, self.record(label, n))

    def close(self) -> None:
        """Release the renderer."""
        if self._stage is not None:
            self._stage.close()
            self._stage = None
