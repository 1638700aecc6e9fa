"""Replay-video benchmark, printing JSON: pepper_sim/README.md's ``replay motions.npz --video out.mp4``, 90 real demos.

- ``cli_90``: wall time and peak memory (resident set of the command and its ffmpeg encoder, sampled from
  /proc every 50 ms) of ``pepper-imitate replay`` on all 90 real demonstrations (a video of several sequences
  is rendered without shadows unless ``--shadows``); goals <= 120 s, < 1 GB;
- ``buffer_30`` (the first 30 sequences, 640x480, no shadows, as the command renders them): wall and CPU
  seconds of rendering every frame with a renderer on the scene's 1920x1080 offscreen buffer (how
  `make_renderer` made them before) against one on a buffer of the image's size (`make_renderer` now),
  sequence by sequence in turns, so that a busy machine slows both alike; the frames must be identical;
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

import numpy as np

import pepper_sim  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split
from pepper_sim.files.importers import load_icdl2022
from pepper_sim.files.motion_file import write_motions
from pepper_sim.files.shared_data import icdl2022_dir
from pepper_sim.sim.execute import retarget_motions
from pepper_sim.sim.render import (
    iter_replay_frames,
    make_renderer,
    render_replay,
    shadow_size,
    write_replays_video,
    write_video,
)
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


def scene_buffer_renderer(model, width: int, height: int):
    """A renderer as `make_renderer` made it before: on the scene's offscreen buffer (1920x1080)."""
    import mujoco

    scene_shadow = model.vis.quality.shadowsize
    model.vis.quality.shadowsize = shadow_size(model, width, height)
    try:
        return mujoco.Renderer(model, height=height, width=width)
    finally:
        model.vis.quality.shadowsize = scene_shadow


def compare_buffers(sim: PepperSimulator, results: list) -> dict[str, object]:
    """Render every frame of ``results`` with both renderers in turns; wall and CPU seconds of each."""
    renderers = {"scene_buffer": scene_buffer_renderer(sim.model, 640, 480),
                 "image_buffer": make_renderer(sim.model, 640, 480)}
    spent = {name: [0.0, 0.0] for name in renderers}
    identical, frames = True, 0
    for i, result in enumerate(results):
        order = list(renderers) if i % 2 == 0 else list(reversed(renderers))
        drawn = {}
        for name in order:
            sim.renderers[(640, 480, True)] = renderers[name]  # the cached renderer iter_replay_frames uses
            t0, c0 = time.perf_counter(), time.process_time()
            drawn[name] = np.stack(list(iter_replay_frames(sim, result, start_s=result.lead_in_s, shadows=False)))
            spent[name][0] += time.perf_counter() - t0
            spent[name][1] += time.process_time() - c0
        identical &= bool(np.array_equal(drawn["scene_buffer"], drawn["image_buffer"]))
        frames += len(drawn["image_buffer"])
    sim.renderers.pop((640, 480, True))
    out: dict[str, object] = {name: {"wall_s": round(w, 1), "cpu_s": round(c, 1)} for name, (w, c) in spent.items()}
    out.update(frames=frames, identical_frames=identical,
               cpu_ratio=round(spent["image_buffer"][1] / spent["scene_buffer"][1], 3),
               wall_ratio=round(spent["image_buffer"][0] / spent["scene_buffer"][0], 3))
    return out


def main() -> None:
    data_dir = icdl2022_dir()
    if data_dir is None:
        sys.exit("the real data (../shared or PEPPER_IMITATION_SHARED) is needed")
    motions = load_icdl2022(data_dir)
    out: dict[str, object] = {"sequences": len(motions), "load_average_1min_before": round(os.getloadavg()[0], 1)}
    with tempfile.TemporaryDirectory() as tmp:
        path = write_motions(Path(tmp) / "motions.npz", motions)
        wall, peak, rc = peak_memory_run([sys.executable, "-m", "experiments.cli", "replay", str(path),
                                          "--video", str(Path(tmp) / "all.mp4")])
        out["cli_90"] = {"wall_s": round(wall, 1), "peak_mb": round(peak / 2**20), "exit": rc,
                         "goal_wall_s": 120, "goal_peak_mb": 1024}
        sim = PepperSimulator()
        some = motions.select(list(range(30)))
        out["buffer_30"] = compare_buffers(sim, sim.replay_many(retarget_motions(some, None, "3d"), fps=some.fps))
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
    out["load_average_1min_after"] = round(os.getloadavg()[0], 1)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
