"""The robustness / diversity trade-off over sampling temperatures, from a reproduction's trained checkpoints.

For class-specific (Fig. 5's trials) and replay-continuous (Fig. 6's), every seed's final checkpoint draws
the evaluation's 100 samples per class at each temperature; robustness (medium) and diversity are averaged
over seeds and classes. The real test demonstrations are the reference point: their pass rate and their
diversity against the training demonstrations.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from evaluation.diversity import diversity
from evaluation.intervals import DEFAULT_LEVEL, Intervals
from experiments.grid.spec import Trial
from experiments.run.config import N_SAMPLES
from experiments.run.state import learner_dir
from pepper_sim.files.motion_file import Motions
from vae.data import denormalize
from vae.strategies import Strategy

TEMPERATURES = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0)


def tradeoff(runs: dict[str, list[tuple[Trial, dict[str, Any]]]], data: Motions,
             temperatures: tuple[float, ...] = TEMPERATURES) -> dict[str, Any]:
    """{"temperatures", "strategies": {name: {"robustness", "diversity"} per temperature (mean over seeds and
    classes), "real": {"robustness", "diversity"} of the test demos of those classes} from the trials'
    checkpoints (``runs``: strategy -> trials)."""
    train, test = data.where(split="train"), data.where(split="test")
    intervals = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    reference = {c: train.where(label=c) for c in train.classes}
    out: dict[str, Any] = {"temperatures": list(temperatures), "level": DEFAULT_LEVEL, "strategies": {}}
    for name, members in runs.items():
        points = {t: {"robustness": [], "diversity": []} for t in temperatures}
        for trial, result in members:
            learner = Strategy.load(learner_dir(result["run_dir"]))
            for label in trial.params["classes"]:
                ref = reference[label]
                for t in temperatures:
                    x, lengths = learner.sample(label, N_SAMPLES, trial.params["seed"], temperature=t)
                    deg = denormalize(x)
                    points[t]["robustness"].append(intervals.sample_accuracy(label, deg, lengths, DEFAULT_LEVEL))
                    points[t]["diversity"].append(diversity(deg, lengths, ref.angles_deg, ref.lengths))
        out["strategies"][name] = {key: [float(np.mean(points[t][key])) for t in temperatures]
                                   for key in ("robustness", "diversity")}
    classes = dict.fromkeys(c for members in runs.values() for trial, _ in members for c in trial.params["classes"])
    real = [(intervals.sample_accuracy(c, m.angles_deg, m.lengths, DEFAULT_LEVEL),
             diversity(m.angles_deg, m.lengths, reference[c].angles_deg, reference[c].lengths))
            for c in classes if c in test.classes and len(m := test.where(label=c)) > 1]
    out["real"] = {"robustness": float(np.mean([r for r, _ in real])),
                   "diversity": float(np.mean([d for _, d in real]))}
    return out
