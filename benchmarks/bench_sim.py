"""Simulator benchmark: prints JSON, each figure beside a bare baseline measured in the same run.

- physics steps/s of the scene as the simulator runs it (``mujoco.rollout``, monitoring sensors)
  vs a bare Python ``mj_step`` loop on the same scene;
- retargeting a 3 s, 10 fps motion (planar angles -> joints) on one core: the 3D method vs the planar
  closed form; goal <= 2 ms;
- real-time factor of replaying a 3 s action (safety filter, rollout, report, inverse retargeting)
  vs the bare rollout of the same controls, and with the retargeting included (3D vs planar); goal >= 1000;
- actions per second over 300 actions: ``replay_many`` (threads) vs one ``replay`` after another, and the real-time
  factor of the ``replay`` command's path over them (all retargeted, then one threaded rollout), 3D vs planar;
- render fps at 640x480: ``render_replay`` vs a bare ``mujoco.Renderer`` loop; goal overhead <= 10 %.

Run: ``python benchmarks/bench_sim.py`` (about 10 s on 2 cores).
"""

from __future__ import annotations

import json
import os
import time

import pepper_sim  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split
import mujoco
import numpy as np
from mujoco import rollout

from pepper_sim.retarget.frontal import planar_to_joints
from pepper_sim.robot.joints import scene_path
from pepper_sim.sim.render import make_renderer, render_replay
from pepper_sim.sim.simulator import PepperSimulator


def best_of(fn, repeats: int) -> float:
    """Fastest wall time (s) of ``repeats`` calls."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


FLAGS = np.array([True, False])  # a wave: left arm up


def planar_action(seconds: float = 3.0, fps: float = 10.0, phase: float = 0.0) -> np.ndarray:
    """A 3 s wave-like motion (T, 4) planar degrees; the left elbow folds to 140 deg, past the planar reach."""
    t = np.arange(int(seconds * fps)) / fps
    wave = np.sin(2 * np.pi * (t + phase))
    return np.stack([60 + 15 * wave, -90 + 50 * wave, -20 - 5 * wave, 20 + 5 * wave], axis=1)


def action(seconds: float = 3.0, fps: float = 10.0, phase: float = 0.0) -> np.ndarray:
    """The wave-like action (T, 10), 3D retargeting."""
    return planar_to_joints(planar_action(seconds, fps, phase), FLAGS, fps=fps)


def bench_physics(sim: PepperSimulator, steps: int = 3000) -> dict:
    bare = mujoco.MjModel.from_xml_path(str(scene_path()))
    data = mujoco.MjData(bare)
    mujoco.mj_resetDataKeyframe(bare, data, 0)

    def loop() -> None:
        for _ in range(steps):
            mujoco.mj_step(bare, data)

    sim.reset()
    start = sim._state()
    ctrl = np.repeat(sim.data.ctrl[None, None], steps, axis=1)
    ours = best_of(lambda: sim._rollout([sim._scratch], start[None], ctrl), 5)
    base = best_of(loop, 5)
    return {"sim_steps_per_s": steps / ours, "bare_mj_step_loop_steps_per_s": steps / base,
            "ratio": base / ours}


def bench_retarget(repeats: int = 200) -> dict:
    planar = planar_action()
    planar_to_joints(planar, FLAGS)  # the model geometry is read once per process
    ours = best_of(lambda: planar_to_joints(planar, FLAGS, method="3d"), repeats)
    base = best_of(lambda: planar_to_joints(planar, FLAGS, method="planar"), repeats)
    return {"frames": len(planar), "retarget_3d_ms": 1e3 * ours, "retarget_planar_ms": 1e3 * base,
            "goal_3d_ms": 2.0}


def bench_replay(sim: PepperSimulator) -> dict:
    targets = action()
    planar = planar_action()
    seconds = len(targets) / 10.0
    ours = best_of(lambda: sim.replay(targets, lead_in=False), 20)
    with_3d = best_of(lambda: sim.replay(planar_to_joints(planar, FLAGS, method="3d"), lead_in=False), 20)
    with_planar = best_of(lambda: sim.replay(planar_to_joints(planar, FLAGS, method="planar"), lead_in=False), 20)
    sim.reset()
    start = sim._state()
    plan = sim._plan_replay(targets, 10.0, lead_in=False)
    base = best_of(lambda: rollout.rollout(sim.model, sim._scratch, start[None], plan.ctrl[None]), 20)
    with_lead = sim.replay(targets)
    lead_wall = best_of(lambda: sim.replay(targets), 10)
    return {"action_s": seconds, "real_time_factor": seconds / ours, "bare_rollout_real_time_factor": seconds / base,
            "with_3d_retargeting_real_time_factor": seconds / with_3d,
            "with_planar_retargeting_real_time_factor": seconds / with_planar,
            "with_lead_in_real_time_factor": with_lead.duration / lead_wall, "goal_real_time_factor": 1000}


def bench_many(sim: PepperSimulator, n: int = 300) -> dict:
    actions = [action(phase=k / n) for k in range(n)]
    threads = os.cpu_count() or 1
    batch = best_of(lambda: sim.replay_many(actions, threads=threads), 1)
    sequential = best_of(lambda: [sim.replay(a) for a in actions], 1)
    # what `pepper-imitate replay` does with a file of motions: retarget them all, then one threaded rollout
    planars = [planar_action(phase=k / n) for k in range(n)]
    seconds = sum(len(p) / 10.0 for p in planars)

    def command(method: str) -> None:
        sim.replay_many([planar_to_joints(p, FLAGS, method=method, fps=10.0) for p in planars], threads=threads,
                        lead_in=False)

    return {"actions": n, "replay_many_actions_per_s": n / batch, "threads": threads,
            "sequential_replay_actions_per_s": n / sequential,
            "command_with_3d_retargeting_real_time_factor": seconds / best_of(lambda: command("3d"), 2),
            "command_with_planar_retargeting_real_time_factor": seconds / best_of(lambda: command("planar"), 2)}


def bench_render(sim: PepperSimulator, frames: int = 12) -> dict:
    result = sim.replay(action())
    fps = (frames - 1) / result.duration
    render_replay(sim, result, width=640, height=480, fps=fps)  # warm the cached renderer
    ours = best_of(lambda: render_replay(sim, result, width=640, height=480, fps=fps), 2)
    data = mujoco.MjData(sim.model)
    mujoco.mj_resetDataKeyframe(sim.model, data, sim.home_key)
    mujoco.mj_forward(sim.model, data)
    with make_renderer(sim.model, 640, 480) as renderer:  # same shadow map and buffer as render_replay

        def loop() -> None:
            for _ in range(frames):
                renderer.update_scene(data, camera="front")
                renderer.render()

        loop()
        base = best_of(loop, 2)
    return {"render_replay_fps": frames / ours, "bare_renderer_fps": frames / base,
            "overhead_fraction": ours / base - 1.0, "goal_overhead_fraction": 0.10}


def main() -> None:
    sim = PepperSimulator()
    report = {
        "physics": bench_physics(sim),
        "retarget_3s_motion": bench_retarget(),
        "replay_3s_action": bench_replay(sim),
        "actions_300": bench_many(sim),
        "render_640x480": bench_render(sim),
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
