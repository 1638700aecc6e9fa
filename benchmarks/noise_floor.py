"""Noise floor of the angle extraction, per interval feature: prints JSON.

The synthetic demonstrator draws a known motion, renders it from Pepper's camera and reads the angles back from
the pixels. For every shipped class and ``--takes`` seeded demonstrations, the paper's 8 features (mean and SD of
each of the 4 angles, as the judge's intervals see them: unsigned elbows) are computed on the angles read back and
on the angles drawn; the extraction cannot resolve a feature interval narrower than twice the p95 of their
absolute difference (a demonstration drawn at the interval's centre reads inside it 95 % of the time). That width
is `evaluation.intervals.NOISE_FLOOR_DEG`; the measured figures are in evaluation/README.md (Noise floor).

Run: ``python benchmarks/noise_floor.py [--takes 4] [--seed 0]`` (about a minute on 2 cores).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from evaluation.features import FEATURES, sequence_features
from evaluation.intervals import NOISE_FLOOR_DEG
from pepper_sim.demonstrator import Demonstrator
from pepper_sim.files.motion_file import PLANAR_COLUMNS
from pepper_sim.files.pose_angles import split_forearm


def features_of(angles: list[np.ndarray]) -> np.ndarray:
    """(N, 4, 2) features of (T_i, 4) frontal angles with unsigned elbows (`split_forearm`)."""
    t = max(len(a) for a in angles)
    padded = np.zeros((len(angles), t, 4))
    for i, a in enumerate(angles):
        padded[i, : len(a)] = split_forearm(a)[0]
    return sequence_features(padded, np.array([len(a) for a in angles]))


def measure(takes: int, seed: int) -> dict:
    """Per feature: p50, p95 and max absolute feature error over every shipped class, and the floor (2 x p95)."""
    demonstrator = Demonstrator(seed=seed)
    try:
        recorded = {label: demonstrator.record(label, takes) for label in demonstrator.classes}
    finally:
        demonstrator.close()
    read = features_of([t.columns[:, :4] for ts in recorded.values() for t in ts])
    drawn = features_of([t.truth.planar_deg for ts in recorded.values() for t in ts])
    err = np.abs(read - drawn)  # (N, 4, 2)
    frame_err = np.concatenate([t.errors_deg for ts in recorded.values() for t in ts])
    per = {f"{joint} {feat}": {"p50": round(float(np.median(err[:, j, f])), 3),
                               "p95": round(float(np.percentile(err[:, j, f], 95)), 3),
                               "max": round(float(err[:, j, f].max()), 3),
                               "floor": round(float(2 * np.percentile(err[:, j, f], 95)), 3),
                               "shipped_floor": float(NOISE_FLOOR_DEG[j, f])}
           for j, joint in enumerate(PLANAR_COLUMNS) for f, feat in enumerate(FEATURES)}
    return {"classes": list(recorded), "takes_per_class": takes, "seed": seed, "sequences": len(read),
            "frame_error_p95_deg": round(float(np.percentile(frame_err, 95)), 3), "features": per}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--takes", type=int, default=4, help="demonstrations per shipped class (default 4)")
    p.add_argument("--seed", type=int, default=0, help="demonstrator seed (default 0)")
    args = p.parse_args()
    print(json.dumps(measure(args.takes, args.seed), indent=2))


if __name__ == "__main__":
    main()
