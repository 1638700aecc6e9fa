"""Where a run's demonstrations and its judge come from.

Two sources, one interface (`DemoSource`: `count`, `demo`, `judge_motions`, `clip`, `describe`):

- **recorded** (`--data DIR|motions.npz`): the training split of each class is the stream of
  demonstrations, in file order or (train runs) shuffled within each class by the seed; the judge's
  intervals are fit on that training split (the paper) and class success / test loss use the test split.
- **synthetic** (the default): the built-in demonstrator performs each demonstration, seeded by
  (run seed, class, demonstration index), so a resumed run sees exactly the demonstrations an
  uninterrupted one would. The judge is a separate seeded batch of synthetic demonstrations made
  up front (``reference_demos`` per class for the intervals, ``heldout_demos`` for class success),
  saved as ``RUN/judge_demos.npz`` and read back on resume. Both are kept in `experiments.run.cache`, so a
  second run with the same seed renders nothing it rendered before. The demonstrator is calibrated so that
  these intervals agree with the real dataset's (pepper_sim/README.md, Synthetic demonstrator); a fresh laptop
  needs no shared data, and a run's judge never depends on whether the shared data happens to be present.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Protocol

import numpy as np

from experiments.errors import ExperimentError
from experiments.run.cache import cached_motions
from experiments.run.config import JUDGE_TAG, STREAM_TAG, RunConfig, derive_seed
from pepper_sim.files.motion_file import MotionFileError, Motions, read_motions, write_motions
from vae.data import DemoStream

JUDGE_FILE = "judge_demos.npz"
SPECS_COPY = "specs"  # RUN/specs: the run's copy of the user's spec folder (``--specs DIR``)


class DemoSource(Protocol):
    """What the loop asks of a source of demonstrations."""

    def count(self, label: str) -> int | None:
        """Demonstrations available for a class (None: unlimited)."""

    def demo(self, label: str, index: int) -> Motions:
        """The index-th demonstration of a class (one sequence)."""

    def judge_motions(self) -> Motions:
        """Judge data of every curriculum class: split ``train`` fits the intervals, ``test`` is held out."""

    def clip(self, label: str) -> list[np.ndarray]:
        """RGB frames of the class's first demonstration (``demo(label, 0)``), for the teaching video."""

    def describe(self) -> str:
        """Where the demonstrations and the judge come from, in words (for the report)."""


def check_judge_motions(motions: Motions, classes: tuple[str, ...]) -> Motions:
    """Every class needs >= 2 train and >= 1 test sequences; raise MotionFileError naming the field."""
    if motions.split is None:
        raise MotionFileError(f"{motions.source}: field 'split': absent; teach needs train demonstrations to "
                              "present and test demonstrations to hold out")
    for label in classes:
        n_train = int(np.sum((motions.labels == label) & (motions.split == "train")))
        n_test = int(np.sum((motions.labels == label) & (motions.split == "test")))
        if n_train < 2 or n_test < 1:
            raise MotionFileError(f"{motions.source}: field 'labels': class {label!r} has {n_train} train and "
                                  f"{n_test} test demonstrations (need >= 2 and >= 1)")
    return motions


def load_dataset(path: str | Path) -> Motions:
    """An ICDL 2022 folder or a motion file; it must have a ``split`` with train and test sequences."""
    from pepper_sim.files.importers import load_motions

    motions = load_motions(path)
    if motions.split is None:
        raise MotionFileError(f"{path}: field 'split' is absent (train/test split needed)")
    return motions


def first_demos(motions: Motions, demos: int | None) -> Motions:
    """Keep the first ``demos`` training demonstrations of each class (file order) and the whole test split."""
    if demos is None:
        return motions
    keep = np.zeros(len(motions), dtype=bool)
    for label in motions.classes:
        train = np.flatnonzero((motions.labels == label) & (motions.split == "train"))
        keep[train[:demos]] = True
    keep |= motions.split == "test"
    return motions.select(keep)


class RecordedDemos:
    """Real demonstrations from an ICDL 2022 folder or a motion file with a train/test split."""

    def __init__(self, data: str | Path, classes: tuple[str, ...], demos: int | None = None,
                 order_seed: int | None = None) -> None:
        motions = first_demos(load_dataset(data), demos)
        if not np.isin(classes, motions.labels).all():
            missing = [c for c in classes if c not in motions.classes]
            raise MotionFileError(f"{motions.source}: field 'labels': no class {missing[0]!r} "
                                  f"(the data holds {motions.classes})")
        self._motions = check_judge_motions(motions.select(np.isin(motions.labels, classes)), classes)
        self._train = self._motions.where(split="train")
        # rows of each class: in file order, or the learner's task-incremental stream shuffled by the seed
        labels = self._train.labels
        if order_seed is None:
            order = list(range(len(self._train)))
        else:
            sequences = [self._train.sequence(i) for i in range(len(self._train))]
            order = DemoStream(sequences, labels.tolist(), seed=order_seed, class_order=classes).order
        self._rows = {label: [i for i in order if labels[i] == label] for label in classes}

    def count(self, label: str) -> int | None:
        """Training demonstrations of the class."""
        return len(self._rows[label])

    def demo(self, label: str, index: int) -> Motions:
        """The class's index-th training demonstration in the stream's order."""
        return self._train.select([self._rows[label][index]])

    def judge_motions(self) -> Motions:
        """The data itself: its own split."""
        return self._motions

    def describe(self) -> str:
        """The data path and what each split is used for."""
        return (f"{self._motions.source}: demonstrations and intervals from its train split, class success and "
                "test loss on its test split")

    def clip(self, label: str) -> list[np.ndarray]:
        """A stick figure of the first training demonstration, drawn from its planar angles."""
        from experiments.run.video import stick_figure_clip

        first = self.demo(label, 0)
        n = int(first.lengths[0])
        return stick_figure_clip(first.sequence(0), None if first.arm_up is None else first.arm_up[0, :n],
                                 first.representation, None if first.hand_open is None else first.hand_open[0, :n])


def run_specs(specs: str | None, run_dir: Path) -> str | None:
    """The folder the run reads the user's specs from: ``RUN/specs``, copied from ``specs`` (its ``*.yaml``, checked
    first) when the run starts, all at once (a temporary folder renamed), and read as it is on resume, so a spec
    edited after the start does not change a resumed run; None without ``specs``."""
    if specs is None:
        return None
    copy = run_dir / SPECS_COPY
    if not copy.is_dir():
        from pepper_sim.demonstrator.spec import load_specs

        load_specs(specs)  # a bad folder (or a label clash with a shipped class) is refused under its own name
        run_dir.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{SPECS_COPY}.", suffix=".tmp", dir=run_dir))
        for path in sorted(Path(specs).glob("*.yaml")):
            shutil.copyfile(path, tmp / path.name)
        os.replace(tmp, copy)
    return str(copy)


class SyntheticDemos:
    """The built-in demonstrator: rendered human, angles extracted from its pixels."""

    def __init__(self, seed: int, classes: tuple[str, ...], reference_demos: int, heldout_demos: int,
                 run_dir: Path, specs: str | None = None) -> None:
        from pepper_sim.demonstrator import Demonstrator

        self._stream_seed = derive_seed(seed, STREAM_TAG)
        self._judge_seed = derive_seed(seed, JUDGE_TAG)
        self._reference = reference_demos
        self._heldout = heldout_demos
        self._classes = classes
        self._judge_path = run_dir / JUDGE_FILE
        self._demonstrator = Demonstrator(seed=self._stream_seed, specs=specs)
        missing = [c for c in classes if c not in self._demonstrator.classes]
        if missing:
            raise ExperimentError(f"field 'classes': the synthetic demonstrator has no class {missing[0]!r} "
                                  f"(it performs {self._demonstrator.classes}; --specs DIR adds your own)")
        # the cache keys carry each class's spec: a user's spec edited under the same label is performed anew
        self._digests = {c: self._demonstrator.specs[c].digest() for c in classes}

    def count(self, label: str) -> int | None:
        """Unlimited."""
        return None

    def _takes(self, label: str, seed: int, indices: range, keep_frames: bool = False) -> list:
        from pepper_sim.demonstrator.generator import generate

        d = self._demonstrator
        return [d.take(generate(d.specs[label], seed, i), keep_frames) for i in indices]

    def demo(self, label: str, index: int) -> Motions:
        """Demonstration ``index`` of the class for the run's stream seed (independent of all others)."""
        from pepper_sim.demonstrator import takes_to_motions

        return cached_motions("demos", {"seed": self._stream_seed, "label": label, "index": index,
                                        "spec": self._digests[label]},
                              lambda: takes_to_motions(label, self._takes(label, self._stream_seed,
                                                                          range(index, index + 1))))

    def _judge_batch(self) -> Motions:
        from pepper_sim.demonstrator import takes_to_motions

        split = ["train"] * self._reference + ["test"] * self._heldout
        return Motions.concatenate([takes_to_motions(label, self._takes(label, self._judge_seed, range(len(split))),
                                                     split) for label in self._classes])

    def judge_motions(self) -> Motions:
        """Read RUN/judge_demos.npz, or perform the seeded reference and held-out batches (or read them from the
        cache) and write it."""
        if not self._judge_path.is_file():
            key = {"seed": self._judge_seed, "classes": list(self._classes), "reference": self._reference,
                   "heldout": self._heldout, "specs": [self._digests[c] for c in self._classes]}
            write_motions(self._judge_path, cached_motions("judge", key, self._judge_batch))
        motions = check_judge_motions(read_motions(self._judge_path), self._classes)
        for label in self._classes:  # a file of another run's settings is refused
            counts = [int(np.sum((motions.labels == label) & (motions.split == s))) for s in ("train", "test")]
            if counts != [self._reference, self._heldout] or set(motions.classes) != set(self._classes):
                raise ExperimentError(f"{self._judge_path}: field 'labels': {motions.classes} with {counts} train "
                                      f"and test demonstrations of {label!r} do not match the run's classes "
                                      f"{list(self._classes)} and reference_demos={self._reference}, "
                                      f"heldout_demos={self._heldout}")
        return motions

    def describe(self) -> str:
        """The seeded judge batch."""
        return (f"synthetic demonstrator: intervals fit on {self._reference} seeded demonstrations per class, "
                f"{self._heldout} more held out for class success and test loss ({JUDGE_FILE})")

    def clip(self, label: str) -> list[np.ndarray]:
        """The frames of the class's first demonstration as Pepper's camera saw them, with the detected skeleton."""
        from pepper_sim.demonstrator.overlay import draw_detections

        take = self._takes(label, self._stream_seed, range(1), keep_frames=True)[0]
        return draw_detections(take.frames, take.keypoints)


def make_source(cfg: RunConfig, run_dir: Path) -> DemoSource:
    """Recorded demonstrations when ``cfg.data`` is given, else the synthetic demonstrator."""
    if cfg.data is not None:
        return RecordedDemos(cfg.data, cfg.classes, cfg.demos, cfg.seed if cfg.protocol == "train" else None)
    return SyntheticDemos(cfg.seed, cfg.classes, cfg.reference_demos, cfg.heldout_demos, run_dir,
                          run_specs(cfg.specs, run_dir))
