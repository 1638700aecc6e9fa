"""Grid speed-up: the same grid on a 1-worker and a 2-worker local pool (one torch thread per worker).

Prints JSON: wall time of each (pool start-up included, as a user sees it), the speed-up and whether it
meets the issue's 1.7x. The 1-worker run is the baseline, measured in the same run on the same trials;
the two alternate `--repeats` times and the best of each counts (other load on the machine only slows).
`mean_trial_s` shows whether the trials themselves slowed down (other load on the cores) in a run, and
`machine_speedup` (a pure-Python loop on 1 and on 2 processes, same run) what the cores can give right now:
`efficiency` = speedup / machine_speedup is the pool's share of it.
Needs the shared ICDL 2022 dataset. Usage: python benchmarks/bench_grid.py [--trials N] [--repeats R]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from experiments.grid.run import run_grid
from experiments.grid.spec import GridSpec
from pepper_sim.files.shared_data import icdl2022_dir

TARGET = 1.7
BURN = 20_000_000


def _burn(n: int) -> float:
    """A CPU-bound pure-Python loop; returns its wall time."""
    t0 = time.perf_counter()
    x = 0
    for i in range(n):
        x += i * i
    return time.perf_counter() - t0


def machine_speedup() -> float:
    """How much faster 2 processes finish 2 equal CPU-bound jobs than 1 process does them in turn."""
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        pool.map(_burn, [1000, 1000])  # start-up outside the timing
        t0 = time.perf_counter()
        pool.map(_burn, [BURN, BURN])
        parallel = time.perf_counter() - t0
    serial = 2 * _burn(BURN)
    return serial / parallel


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=16, help="trials in the grid (even; default 16)")
    parser.add_argument("--repeats", type=int, default=1, help="alternating runs of each pool size (default 1)")
    args = parser.parse_args()
    data = icdl2022_dir()
    if data is None:
        print(json.dumps({"error": "shared ICDL 2022 dataset not found"}))
        return 1
    seeds = tuple(range(args.trials // 2))
    spec = GridSpec(data=data, seeds=seeds, base={"strategy": "class-specific", "classes": ["dance"]},
                    grid=({"model.latent_dim": [8, 12]},), source="bench_grid")
    runs: dict[int, list[float]] = {1: [], 2: []}
    trial_s: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            for workers in (1, 2):
                t0 = time.perf_counter()
                outcome = run_grid(spec, Path(tmp) / f"w{workers}-{r}", workers=workers, log=lambda _: None)
                runs[workers].append(time.perf_counter() - t0)
                assert outcome.ran == len(spec.trials())
                trial_s[workers] += [row["time_s"] for row in outcome.rows]
    walls = {w: min(times) for w, times in runs.items()}
    speedup = walls[1] / walls[2]
    machine = machine_speedup()
    print(json.dumps({
        "benchmark": "grid_local_pool",
        "trials": len(spec.trials()),
        "trial": "class-specific dance, 20 demos, evaluation after each",
        "cpus": os.cpu_count(),
        "wall_s_1_worker": round(walls[1], 2),
        "wall_s_2_workers": round(walls[2], 2),
        "runs_s": {str(w): [round(t, 2) for t in times] for w, times in runs.items()},
        "mean_trial_s": {str(w): round(sum(t) / len(t), 3) for w, t in trial_s.items()},
        "speedup": round(speedup, 3),
        "machine_speedup": round(machine, 3),
        "efficiency": round(speedup / machine, 3),
        "target_speedup": TARGET,
        "meets_target": speedup >= TARGET,
    }, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
