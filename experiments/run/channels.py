"""The channels of the learner's sequence: what it is shown of a demonstration, and what its samples mean.

- **angles** (the paper's learner, bit for bit): the 4 columns / 180 (`vae.data.normalize`). The ICDL data and
  `reproduce` always use it; so does any run with ``flag_channels: off``.
- **angles and flags** (``flag_channels: on``; ``auto``, the default, picks it for frontal motions: the synthetic
  demonstrator and the files `demo --out` writes, and angles for the dataset's columns): 8 channels, the frontal
  angles / 180 with unsigned elbows (the dataset's side signs), then per frame the forearm's side of each arm (1 =
  turned the ``raised`` way, `pepper_sim.files.pose_angles.split_forearm`) and each hand open (1 = open; 0 where the
  data has no hand columns). They are learned with their own loss terms (``forearm``, ``hand``: `vae.losses`),
  sampled (`calibrated_flags`: the decoded values are the flags' probabilities; a sequence sets each flag in the
  round(sum) frames where it is likeliest, so a hand open in half the frames of a class at random stays open in
  about half, where a 0.5 threshold would open it in none or all), judged (`evaluation.intervals.ShareIntervals`)
  and executed: the elbow's sign comes back from the forearm channel, the hands from the hand channels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pepper_sim.files.motion_file import Motions
from pepper_sim.files.pose_angles import forearm_raised, join_forearm, split_forearm
from vae.data import denormalize, normalize

FLAG_CHANNELS = ("forearm", "forearm", "hand", "hand")  # (left, right) each, after the 4 angles


def calibrated_flags(p: np.ndarray, lengths: np.ndarray | None = None) -> np.ndarray:
    """(N, T, K) decoded flag values -> (N, T, K) bool: per sequence and flag, set in the round(sum of p clipped to
    [0, 1] over the valid frames) frames of highest p (ties: the earlier frame); padding frames stay unset."""
    p = np.clip(np.asarray(p, dtype=np.float64), 0.0, 1.0)
    n, t, _ = p.shape
    valid = np.ones((n, t), bool) if lengths is None else np.arange(t)[None, :] < np.asarray(lengths)[:, None]
    p = np.where(valid[..., None], p, -1.0)
    count = np.rint(np.where(valid[..., None], p, 0.0).sum(axis=1)).astype(int)  # (N, K)
    rank = np.argsort(np.argsort(-p, axis=1, kind="stable"), axis=1, kind="stable")  # 0 = likeliest frame
    return (rank < count[:, None, :]) & valid[..., None]


@dataclass(frozen=True)
class Channels:
    """How one run's demonstrations become learner sequences and its samples become motions."""

    flags: bool  # the forearm and hand channels are learned
    representation: str  # of the angles: "dataset" or "frontal"

    @classmethod
    def of(cls, setting: str, representation: str) -> Channels:
        """``flag_channels`` setting (`experiments.run.config.FLAG_SETTINGS`) for motions of ``representation``."""
        return cls(setting == "on" or (setting == "auto" and representation == "frontal"), representation)

    @property
    def width(self) -> int:
        """Channels per frame."""
        return 4 + (len(FLAG_CHANNELS) if self.flags else 0)

    def encode(self, motions: Motions, i: int) -> np.ndarray:
        """Sequence ``i`` of ``motions`` as the learner sees it: (T, width) float32."""
        deg = motions.sequence(i)
        if not self.flags:
            return normalize(deg)
        angles, raised = split_forearm(deg)
        n = int(motions.lengths[i])
        hand = np.zeros((n, 2), bool) if motions.hand_open is None else motions.hand_open[i, :n]
        return np.concatenate([normalize(angles), raised, hand], axis=1).astype(np.float32)

    def encode_all(self, motions: Motions) -> list[np.ndarray]:
        """Every sequence of ``motions``, encoded."""
        return [self.encode(motions, i) for i in range(len(motions))]

    def decode(self, x: np.ndarray, lengths: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
        """(N, T, width) learner units (``lengths`` valid frames; None: all) -> (N, T, 4) degrees of the
        representation and (N, T, 4) bool flags (forearm left, right, hand left, right; None without flag
        channels)."""
        if not self.flags:
            return denormalize(x), None
        flags = calibrated_flags(np.asarray(x)[..., 4:], lengths)
        return join_forearm(denormalize(np.asarray(x)[..., :4]), flags[..., :2]).astype(np.float32), flags

    def interval_angles(self, deg: np.ndarray) -> np.ndarray:
        """The angles the feature intervals judge: the dataset's as they are; frontal ones with unsigned elbows (the
        forearm's side is judged apart, by share: a robot elbow near straight shows either side)."""
        return deg if self.representation == "dataset" else split_forearm(deg)[0].astype(np.float32)

    def flags_of(self, motions: Motions) -> np.ndarray | None:
        """(N, T, 4) bool flags of ``motions`` as the judge sees them (None without flag channels): the forearm
        sides with (nearly) straight arms counted as raised (`forearm_raised`), the hands."""
        if not self.flags:
            return None
        raised = forearm_raised(motions.angles_deg)
        hand = np.zeros_like(raised) if motions.hand_open is None else motions.hand_open
        valid = np.arange(raised.shape[1])[None, :, None] < motions.lengths[:, None, None]
        return np.concatenate([raised, hand], axis=2) & valid
