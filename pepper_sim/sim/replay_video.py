"""One captioned video of many replays, its frames rendered by worker processes where there are cores to spare.

A software renderer (Mesa's llvmpipe) draws each frame in a burst that its own threads share poorly: on 2 cores
two single-threaded workers render more frames per second than one process with two render threads. The workers
draw the very frames the simulator's own renderer draws (same model, size and settings), and the encoder gets
them in order, so the video's bytes do not depend on the number of workers.
"""

from __future__ import annotations

import multiprocessing
import os
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from pepper_sim.errors import PepperSimError
from pepper_sim.sim.render import (
    VideoWriter,
    camera_id,
    check_size,
    draw_caption,
    make_renderer,
    render_pose,
    renderer_for,
    replay_frame_qpos,
)

if TYPE_CHECKING:
    from pepper_sim.sim.simulator import PepperSimulator, ReplayResult

CHUNK = 16  # frames per task of a worker
MIN_POOL_FRAMES = 120  # fewer frames render in-process: starting a worker costs about as much as 20 frames
MAX_WORKERS = 8

# Per worker process: the renderer state `_start_worker` made (one camera, size and shadow setting per pool).
_worker: dict[str, object] = {}


def render_workers(frames: int) -> int:
    """Worker processes for a video of ``frames`` frames: one per usable core, none (1: in-process) for few."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return min(cores, MAX_WORKERS) if frames >= MIN_POOL_FRAMES else 1


def _start_worker(model: mujoco.MjModel, camera: int, width: int, height: int, shadows: bool) -> None:
    # Mesa's llvmpipe rasterises in the calling thread: the workers, not its threads, share the cores.
    os.environ.setdefault("LP_NUM_THREADS", "0")
    _worker.update(renderer=make_renderer(model, width, height), data=mujoco.MjData(model), camera=camera,
                   shadows=shadows)


def _draw(renderer: mujoco.Renderer, data: mujoco.MjData, camera: int, shadows: bool, poses: np.ndarray,
          caption: str) -> np.ndarray:
    """(len(poses), H, W, 3) captioned frames."""
    return np.stack([draw_caption(render_pose(renderer, data, camera, q, shadows), caption) for q in poses])


def _worker_draw(poses: np.ndarray, caption: str) -> np.ndarray:
    w = _worker
    return _draw(w["renderer"], w["data"], w["camera"], w["shadows"], poses, caption)  # type: ignore[arg-type]


def _pooled(model: mujoco.MjModel, tasks: list[tuple[np.ndarray, str]], workers: int, camera: int, width: int,
            height: int, shadows: bool) -> Iterator[np.ndarray]:
    """The tasks' frames in task order, at most two tasks per worker in flight (memory stays bounded)."""
    # spawn: a forked worker would inherit the parent's GL state
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=_start_worker,
                               initargs=(model, camera, width, height, shadows))
    queue, pending = iter(tasks), deque[Future]()
    try:
        for poses, caption in queue:
            pending.append(pool.submit(_worker_draw, poses, caption))
            if len(pending) == 2 * workers:
                break
        while pending:
            frames = pending.popleft().result()
            task = next(queue, None)
            if task is not None:
                pending.append(pool.submit(_worker_draw, *task))
            yield frames
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def write_replays_video(path: str | os.PathLike[str], sim: PepperSimulator, results: list[ReplayResult],
                        captions: list[str], camera: str = "front", width: int = 640, height: int = 480,
                        fps: float | None = None, done: Callable[[int], None] | None = None,
                        shadows: bool = True, workers: int = 1) -> Path:
    """One video of many replays, each from its first frame (lead-in left out) and captioned, streamed to the
    encoder chunk by chunk (memory does not grow with the number of replays); ``done(i)`` after replay i.

    ``workers``: processes that render (1: this process, with the simulator's renderer; 0: as many as pay off,
    `render_workers`). More than one are started with multiprocessing's spawn, so a calling script needs the
    ``if __name__ == "__main__":`` guard.
    """
    if len(captions) != len(results) or not results:
        raise PepperSimError(f"{path}: field 'captions': need one per replay ({len(results)}), got {len(captions)}")
    if not (isinstance(workers, int) and 0 <= workers <= MAX_WORKERS):
        raise PepperSimError(f"{path}: field 'workers': must be an integer in 0..{MAX_WORKERS}, got {workers!r}")
    with VideoWriter(path, results[0].fps if fps is None else fps) as writer:
        cid = camera_id(sim.model, camera)
        width, height = check_size(width, height)
        poses = [replay_frame_qpos(sim.model, r, writer.fps, r.lead_in_s) for r in results]
        tasks = [(q[k:k + CHUNK], caption) for q, caption in zip(poses, captions, strict=True)
                 for k in range(0, len(q), CHUNK)]
        owner = [i for i, q in enumerate(poses) for _ in range(0, len(q), CHUNK)]  # the replay of each task
        workers = workers or render_workers(sum(map(len, poses)))
        if workers == 1:
            renderer, data = renderer_for(sim, width, height), mujoco.MjData(sim.model)
            chunks = (_draw(renderer, data, cid, shadows, q, c) for q, c in tasks)
        else:
            chunks = _pooled(sim.model, tasks, workers, cid, width, height, shadows)
        for t, frames in enumerate(chunks):  # a pool's chunks come in task order
            for frame in frames:
                writer.append(frame)
            if done is not None and (t + 1 == len(tasks) or owner[t + 1] != owner[t]):
                done(owner[t])
        return writer.close()
