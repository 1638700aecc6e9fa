"""Judge setup benchmark: prints JSON, the set-up of a recorded source of 80000 sequences beside that of the real
data (90 sequences) measured in the same run.

What `teach --data` does before its first demonstration: read the motion file, split it into the stream of
training demonstrations and the held-out ones (`experiments.run.sources.RecordedDemos`), fit the judge's intervals
and its reachable intervals (`experiments.run.judge.Judge.from_motions`) and build the evaluator with the real
demonstrations' yardsticks. Goal: linear in the sequences and within seconds at 80000 (it took about 27 ms per
sequence, 35 minutes, when the yardsticks compared every pair).

Run: ``python benchmarks/bench_judge_setup.py`` (about a minute on 2 cores).
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np

from experiments.run.judge import Judge
from experiments.run.sources import RecordedDemos
from pepper_sim.files.importers import load_motions
from pepper_sim.files.motion_file import write_motions
from pepper_sim.files.shared_data import icdl2022_dir

SEQUENCES = 80_000


def set_up(path: Path) -> dict[str, float]:
    """Seconds of each part of the set-up of ``path``."""
    t0 = time.perf_counter()
    source = RecordedDemos(path, ("dance", "fly", "wave"))
    t1 = time.perf_counter()
    judge = Judge.from_motions(source.judge_motions(), "bench", "3d")
    t2 = time.perf_counter()
    judge.evaluator(100, 0)
    t3 = time.perf_counter()
    return {"source_s": round(t1 - t0, 3), "judge_s": round(t2 - t1, 3), "evaluator_s": round(t3 - t2, 3),
            "total_s": round(t3 - t0, 3)}


def main() -> None:
    real = load_motions(icdl2022_dir())
    with tempfile.TemporaryDirectory() as tmp:
        small = write_motions(Path(tmp) / "real.npz", real)
        big = write_motions(Path(tmp) / "big.npz", real.select(np.resize(np.arange(len(real)), SEQUENCES)))
        baseline, measured = set_up(small), set_up(big)
    per = {name: round(1000 * s["total_s"] / n, 4) for name, s, n in (("real", baseline, len(real)),
                                                                       ("big", measured, SEQUENCES))}
    print(json.dumps({"sequences": {"real": len(real), "big": SEQUENCES}, "real": baseline, "big": measured,
                      "ms_per_sequence": per}, indent=2))


if __name__ == "__main__":
    main()
