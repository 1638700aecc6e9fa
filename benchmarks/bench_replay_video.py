"""Replay-video benchmark, printing JSON: pepper_sim/README.md's ``replay motions.npz --video out.mp4``, 90 real demos.

- ``cli_90``: wall time and peak memory (resident set of the command and its ffmpeg encoder, sampled from
  /proc every 50 ms) of ``pepper-imitate replay`` on all 90 real demonstrations (a video of several sequences
  is rendered without shadows unless ``--shadows``); goals <= 120 s, < 1 GB;
- ``baseline_10`` vs ``streamed_10``, measured in the same run on the first 10 sequences: every frame rendered
  into a list and then encoded (how the command worked before) against frames streamed to the encoder as
  they are rendered (``write_replays_video``, shadows on, lead-ins left out); the list grows with the video,
  the stream does not.

Run: ``python benchmarks/bench_replay_video.py`` (a few minutes on 2 cores; needs ../shared).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pepper_sim  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.motion_file import write_motions
from pepper_sim.files.shared_data import icdl2022_dir
from pepper_sim.sim.execute import retarget_motions
from pepper_sim.sim.render import render_replay, write_replays_video, write_video
from pepper_sim.sim.simulator import PepperSimulator

PAGE = os.sysconf("SC_PAGE_SIZE")


def _tree_rss(root: int) -> int:
    """Resident bytes of ``root`` and all its descendants, from /proc."""
    parents: dict[int, int] = {}
    rss: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            parents[int(entry.name)] = int(fields[1])
            rss[int(entry.name)] = int(fields[21]) * PAGE
        except (OSError, IndexError, ValueError):
            continue
    tree, frontier = {root}, [root]
    while frontier:
        pid = frontier.pop()
        children = [p for p, parent in parents.items() if parent == pid and p not in tree]
        tree.update(children)
        frontier += children
    return sum(rss.get(p, 0) for p in tree)


def peak_memory_run(cmd: list[str]) -> tuple[float, int, int]:
    """Run ``cmd``; returns (wall s, peak resident bytes of its process tree, exit code)."""
    peak = [0]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def sample() -> None:
        while proc.poll() is None:
            peak[0] = max(peak[0], _tree_rss(proc.pid))
            time.sleep(0.05)

    watcher = threading.Thread(target=sample, daemon=True)
    watcher.start()
    proc.wait()
    watcher.join()
    return time.perf_counter() - t0, peak[0], proc.returncode


def _self_rss() -> int:
    return _tree_rss(os.getpid())


def main() -> None:
    data_dir = icdl2022_dir()
    if data_dir is None:
        sys.exit("the real data (../shared or PEPPER_IMITATION_SHARED) is needed")
    motions = load_icdl2022(data_dir)
    out: dict[str, object] = {"sequences": len(motions)}
    with tempfile.TemporaryDirectory() as tmp:
        path = write_motions(Path(tmp) / "motions.npz", motions)
        wall, peak, rc = peak_memory_run([sys.executable, "-m", "experiments.cli", "replay", str(path),
                                          "--video", str(Path(tmp) / "all.mp4")])
        out["cli_90"] = {"wall_s": round(wall, 1), "peak_mb": round(peak / 2**20), "exit": rc,
                         "goal_wall_s": 120, "goal_peak_mb": 1024}
        sim = PepperSimulator()
        first = motions.select(list(range(10)))
        results = sim.replay_many(retarget_motions(first, None, "3d"), fps=first.fps)
        before = _self_rss()
        t0 = time.perf_counter()
        frames = [f for r in results for f in render_replay(sim, r)]
        write_video(Path(tmp) / "listed.mp4", frames, fps=first.fps)
        out["baseline_10"] = {"wall_s": round(time.perf_counter() - t0, 1), "frames": len(frames),
                              "held_mb": round(sum(f.nbytes for f in frames) / 2**20),
                              "rss_growth_mb": round((_self_rss() - before) / 2**20)}
        del frames
        before = _self_rss()
        t0 = time.perf_counter()
        write_replays_video(Path(tmp) / "streamed.mp4", sim, results, [f"#{i}" for i in range(10)])
        out["streamed_10"] = {"wall_s": round(time.perf_counter() - t0, 1),
                              "rss_growth_mb": round((_self_rss() - before) / 2**20)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
