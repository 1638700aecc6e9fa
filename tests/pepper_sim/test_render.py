"""Offscreen rendering of replays and the mp4/gif writer (real MuJoCo renderer, real files read back)."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from pepper_sim.errors import PepperSimError
from pepper_sim.sim.execute import execute_planar
from pepper_sim.sim.render import VideoWriter, draw_caption, render_replay, write_video
from pepper_sim.sim.simulator import PepperSimulator

W, H = 96, 72  # small: software rendering on CI's CPUs


@pytest.fixture(scope="module")
def sim() -> PepperSimulator:
    return PepperSimulator()


@pytest.fixture(scope="module")
def raised(sim: PepperSimulator):
    """The robot-left arm raised sideways and held for 1 s."""
    return execute_planar(np.tile([85.0, -10.0, -6.0, 6.0], (10, 1)), np.array([True, False]), fps=10.0, sim=sim)


def test_frames_at_the_motion_fps_or_a_chosen_fps(sim: PepperSimulator) -> None:
    short = sim.replay(np.repeat(sim.home_rad[None], 4, axis=0), lead_in=False)  # 0.4 s
    frames = render_replay(sim, short, width=W, height=H)
    assert len(frames) == 5  # t = 0, 0.1, ..., 0.4
    assert all(f.shape == (H, W, 3) and f.dtype == np.uint8 for f in frames)
    assert len(render_replay(sim, short, width=W, height=H, fps=5.0)) == 3


def test_the_raised_left_arm_shows_on_the_right_of_the_front_view(sim: PepperSimulator, raised) -> None:
    frames = render_replay(sim, raised, width=160, height=120, fps=1.0)
    first, last = frames[0].astype(int), frames[-1].astype(int)
    changed = np.abs(last - first).sum(axis=2) > 60
    assert changed.sum() > 100  # the arm moved visibly
    cols = np.flatnonzero(changed.any(axis=0))
    assert cols.mean() > 80  # robot-left is image-right when looking at the robot from +x


def test_head_camera_sees_something_else(sim: PepperSimulator, raised) -> None:
    front = render_replay(sim, raised, width=W, height=H, fps=1.0)[0]
    head = render_replay(sim, raised, camera="head", width=W, height=H, fps=1.0)[0]
    assert np.abs(front.astype(int) - head.astype(int)).mean() > 5


def test_sizes_beyond_the_default_offscreen_buffer(sim: PepperSimulator, raised) -> None:
    scene = sim.model.vis.global_.offwidth, sim.model.vis.global_.offheight, sim.model.vis.quality.shadowsize
    wide = scene[0] + 128
    frames = render_replay(sim, raised, width=wide, height=24, fps=0.5)
    assert frames[0].shape == (24, wide, 3)
    assert (sim.model.vis.global_.offwidth, sim.model.vis.global_.offheight,
            sim.model.vis.quality.shadowsize) == scene  # the scene's settings are left as they were


def test_a_buffer_of_the_image_size_draws_the_pixels_of_the_scenes_larger_one(sim: PepperSimulator, raised) -> None:
    """`make_renderer` sizes its offscreen buffer to the image (less work for a software renderer); a renderer on
    the scene's 1920x1080 buffer, as before, draws the very same pixels."""
    import mujoco

    from pepper_sim.sim.render import camera_id, make_renderer, render_pose, shadow_size

    width, height = 160, 120
    scene_shadow = sim.model.vis.quality.shadowsize
    sim.model.vis.quality.shadowsize = shadow_size(sim.model, width, height)
    try:
        large = mujoco.Renderer(sim.model, height=height, width=width)
    finally:
        sim.model.vis.quality.shadowsize = scene_shadow
    small = make_renderer(sim.model, width, height)
    assert sim.model.vis.global_.offwidth > width  # the large one's buffer is the scene's
    data, camera = mujoco.MjData(sim.model), camera_id(sim.model, "front")
    for qpos, shadows in ((raised.qpos[0], True), (raised.qpos[-1], True), (raised.qpos[-1], False)):
        np.testing.assert_array_equal(render_pose(small, data, camera, qpos, shadows),
                                      render_pose(large, data, camera, qpos, shadows))
    small.close()
    large.close()


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"camera": "nowhere"}, "camera"), ({"width": 0}, "width"), ({"height": 10**5}, "height"), ({"fps": -1.0}, "fps"),
])
def test_bad_render_arguments_are_named(sim: PepperSimulator, raised, kwargs: dict, match: str) -> None:
    args = {"width": W, "height": H, **kwargs}
    with pytest.raises(PepperSimError, match=match):
        render_replay(sim, raised, **args)


def _frames(n: int, h: int, w: int) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
    return [np.roll(base, 3 * i, axis=1) for i in range(n)]


def test_mp4_round_trip_with_odd_size(tmp_path) -> None:
    path = write_video(tmp_path / "v.mp4", _frames(12, 41, 63), fps=12.0)
    meta = iio.immeta(path, plugin="FFMPEG")
    assert meta["fps"] == pytest.approx(12.0) and meta["size"] == (64, 42)  # padded to even
    assert iio.imread(path, plugin="FFMPEG", index=None).shape[0] == 12
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]  # atomic: no temporary left behind


def test_gif_round_trip(tmp_path) -> None:
    frames = _frames(5, 30, 40)
    path = write_video(tmp_path / "v.gif", frames, fps=5.0)
    back = iio.imread(path, index=None)
    assert back.shape[:3] == (5, 30, 40)
    assert iio.immeta(path, index=0)["duration"] == pytest.approx(200, abs=10)


@pytest.mark.parametrize(("name", "frames", "fps", "match"), [
    ("v.avi", _frames(2, 8, 8), 10.0, "suffix"),
    ("v.mp4", [], 10.0, "no frames"),
    ("v.mp4", _frames(2, 8, 8), 0.0, "fps"),
    ("v.gif", [np.zeros((8, 8), dtype=np.uint8)], 10.0, "uint8"),
])
def test_bad_video_arguments_are_named(tmp_path, name: str, frames: list, fps: float, match: str) -> None:
    with pytest.raises(PepperSimError, match=match):
        write_video(tmp_path / name, frames, fps)
    assert not any(tmp_path.iterdir())


def test_a_replay_becomes_a_video(tmp_path, sim: PepperSimulator, raised) -> None:
    frames = render_replay(sim, raised, width=W, height=H, fps=4.0)
    path = write_video(tmp_path / "replay.mp4", frames, fps=raised.fps)
    assert iio.imread(path, plugin="FFMPEG", index=None).shape == (len(frames), H, W, 3)


def test_frames_stream_into_a_video_one_at_a_time(tmp_path) -> None:
    path = tmp_path / "stream.mp4"
    with VideoWriter(path, fps=10.0) as writer:
        for frame in _frames(30, 48, 64):
            writer.append(frame)
            assert not path.exists()  # only the temporary exists until close
        writer.close()
    assert iio.imread(path, plugin="FFMPEG", index=None).shape == (30, 48, 64, 3)
    assert [p.name for p in tmp_path.iterdir()] == ["stream.mp4"]


def test_a_failed_stream_leaves_nothing(tmp_path) -> None:
    with pytest.raises(PepperSimError, match="frame 1 is"), VideoWriter(tmp_path / "bad.mp4", fps=10.0) as writer:
        writer.append(_frames(1, 16, 16)[0])
        writer.append(_frames(1, 18, 16)[0])
    assert not any(tmp_path.iterdir())


def test_a_caption_is_drawn_in_the_corner() -> None:
    frame = np.zeros((60, 200, 3), dtype=np.uint8)
    draw_caption(frame, "#3 wave safe")
    assert frame[:25, :120].max() == 255 and frame[40:, :].max() == 0


def test_shadows_can_be_left_out(sim: PepperSimulator, raised) -> None:
    from pepper_sim.sim.render import iter_replay_frames

    lit = next(iter_replay_frames(sim, raised, width=W, height=H, fps=1.0))
    flat = next(iter_replay_frames(sim, raised, width=W, height=H, fps=1.0, shadows=False))
    assert lit.shape == flat.shape and np.abs(lit.astype(int) - flat.astype(int)).mean() > 0.5
    assert np.array_equal(next(iter_replay_frames(sim, raised, width=W, height=H, fps=1.0)), lit)  # flags reset
