"""One video of many replays: rendered in this process or by worker processes, the same frames and the same bytes."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from pepper_sim.errors import PepperSimError
from pepper_sim.sim.replay_video import CHUNK, write_replays_video
from pepper_sim.sim.simulator import PepperSimulator


@pytest.fixture(scope="module")
def replays():
    """Three replays of 25, 10 and 20 video frames (lead-ins left out): chunks that cross replays."""
    sim = PepperSimulator()
    rng = np.random.default_rng(0)
    trajectories = []
    for frames in (24, 9, 19):
        steps = np.cumsum(rng.normal(0.0, 0.05, (frames, 10)), axis=0)
        trajectories.append(np.clip(sim.home_rad + steps, sim.filter.limits.low, sim.filter.limits.high))
    return sim, sim.replay_many(trajectories, fps=10.0)


def test_workers_write_the_same_bytes_as_this_process(replays, tmp_path) -> None:
    sim, results = replays
    captions = [f"#{i}" for i in range(len(results))]
    videos, finished = {}, {}
    for workers in (1, 2):
        finished[workers] = []
        videos[workers] = write_replays_video(tmp_path / f"w{workers}.mp4", sim, results, captions, width=96,
                                              height=72, shadows=False, workers=workers,
                                              done=finished[workers].append).read_bytes()
    assert videos[1] == videos[2]
    assert finished[1] == finished[2] == [0, 1, 2]  # each replay reported once, after its last chunk
    frames = iio.imread(tmp_path / "w2.mp4", plugin="FFMPEG", index=None)
    assert frames.shape == (25 + 10 + 20, 72, 96, 3) and len(frames) > 2 * CHUNK


def test_bad_settings_fail_before_any_worker_starts(replays, tmp_path) -> None:
    sim, results = replays
    with pytest.raises(PepperSimError, match="'workers'"):
        write_replays_video(tmp_path / "a.mp4", sim, results, ["a", "b", "c"], workers=-1)
    with pytest.raises(PepperSimError, match="'width'"):
        write_replays_video(tmp_path / "b.mp4", sim, results, ["a", "b", "c"], width=0, workers=2)
    with pytest.raises(PepperSimError, match="'camera'"):
        write_replays_video(tmp_path / "c.mp4", sim, results, ["a", "b", "c"], camera="side", workers=2)
    assert not list(tmp_path.iterdir())  # nothing left behind
