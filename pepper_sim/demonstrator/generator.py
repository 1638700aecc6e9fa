"""Parametric motion generator: a class spec + a seed + an index -> one ground-truth performance.

Every random draw is seeded by (seed, label, index), so a demonstration does not depend on what
else was generated. The spec's uniform ranges are drawn **stratified** in blocks of `BLOCK`
consecutive demonstrations of a class: each block covers every range evenly (a demonstrator who
deliberately varies his style), so 20 demonstrations span the class like the real 20 do.
"""

from __future__ import annotations

import dataclasses
import zlib
from dataclasses import dataclass

import numpy as np

from pepper_sim.demonstrator.skeleton import planar_keypoints
from pepper_sim.demonstrator.spec import ELBOW_MAX, ClassSpec
from pepper_sim.files.motion_file import PLANAR_COLUMNS
from pepper_sim.files.pose_angles import keypoints_to_columns

BLOCK = 20  # demonstrations per stratification block (the paper's 20 training demos per class)
MAX_REPEAT_SHARE = 0.5  # repeated frames come in pairs, so at most every other frame repeats


@dataclass(frozen=True)
class Performance:
    """The ground truth of one demonstration."""

    label: str
    hinge_deg: np.ndarray  # (T, 4) figure joints: R shoulder, R elbow, L shoulder, L elbow (person's sides)
    hand_open: np.ndarray  # (T, 2) bool, (left, right) in the robot's naming (= person's right, left)
    columns: np.ndarray  # (T, 8) frontal columns computed from the exact frontal-plane keypoints
    image_index: np.ndarray  # (T,) int: frame i shows the image of frame image_index[i] (camera repeats)

    @property
    def planar_deg(self) -> np.ndarray:
        """(T, 4) ground-truth frontal angles (columns 0-3)."""
        return self.columns[:, :4]


def smooth_keyframes(keys: tuple[tuple[float, float], ...], t: np.ndarray) -> np.ndarray:
    """Interpolate (time, value) keyframes at times ``t`` with smoothstep segments (zero velocity at keys)."""
    times = np.array([k[0] for k in keys])
    values = np.array([k[1] for k in keys])
    if len(keys) == 1:
        return np.full(len(t), values[0])
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(keys) - 2)
    s = np.clip((t - times[i]) / (times[i + 1] - times[i]), 0.0, 1.0)
    return values[i] + (values[i + 1] - values[i]) * s * s * (3.0 - 2.0 * s)


def parameter_names(spec: ClassSpec) -> list[str]:
    """The stratified draws of one demonstration, in a fixed order."""
    names = ["frames", "time_shift", "repeats"]
    for joint in PLANAR_COLUMNS:
        names += [f"{joint}.offset", f"{joint}.scale", f"{joint}.sine.amplitude", f"{joint}.sine.phase"]
    return names + [f"style.{s}" for s in spec.styles]


def stratified_draws(spec: ClassSpec, seed: int, index: int) -> dict[str, float]:
    """Uniform [0, 1) draws of demonstration ``index``: stratum ``perm[index % BLOCK]`` of each parameter."""
    key = zlib.crc32(spec.label.encode())
    block, slot = divmod(index, BLOCK)
    block_rng = np.random.default_rng([seed, key, 1, block])
    demo_rng = np.random.default_rng([seed, key, 2, index])
    return {name: (block_rng.permutation(BLOCK)[slot] + demo_rng.random()) / BLOCK for name in parameter_names(spec)}


def _lerp(r: tuple[float, float], u: float) -> float:
    return r[0] + (r[1] - r[0]) * u


def _hand_chain(spec: ClassSpec, n: int, rng: np.random.Generator) -> np.ndarray:
    f = spec.hand_open_fraction
    if f in (0.0, 1.0):
        return np.full(n, f == 1.0)
    leave = (1.0 / spec.hand_open_run, 1.0 / max(spec.hand_open_run * (1.0 - f) / f, 1.0))  # from open, closed
    state = np.empty(n, dtype=bool)
    state[0] = rng.random() < f
    for i in range(1, n):
        p = leave[0] if state[i - 1] else leave[1]
        state[i] = not state[i - 1] if rng.random() < p else state[i - 1]
    return state


def generate(spec: ClassSpec, seed: int, index: int) -> Performance:
    """Demonstration ``index`` of ``spec``'s class for ``seed`` (deterministic)."""
    u = stratified_draws(spec, seed, index)
    rng = np.random.default_rng([seed, zlib.crc32(spec.label.encode()), 3, index])
    return perform(spec, u, rng)


def template(spec: ClassSpec) -> Performance:
    """The class's template: every range at its middle, no style, noise or repeated frame (what ``--preview``
    shows)."""
    u = dict.fromkeys(parameter_names(spec), 0.5) | {"repeats": 0.0}
    u |= {f"style.{name}": 0.0 for name in spec.styles}
    return perform(dataclasses.replace(spec, noise_deg=0.0), u, np.random.default_rng(0))


def perform(spec: ClassSpec, u: dict[str, float], rng: np.random.Generator) -> Performance:
    """The performance of the draws ``u`` (`stratified_draws`) with noise, repeats and hands from ``rng``.

    The shoulders stop at the spec's ``shoulder_stop`` and the elbows between straight and `ELBOW_MAX`
    (the person's joint stops: a spec's own values are checked against them when it is read)."""
    lo, hi = spec.frames
    n = min(lo + int(u["frames"] * (hi - lo + 1)), hi)
    tau = np.clip(np.linspace(0.0, 1.0, n) + (2.0 * u["time_shift"] - 1.0) * spec.time_shift, 0.0, 1.0)
    style = {name: float(u[f"style.{name}"] >= 1.0 - spec.style_share[name]) for name in spec.styles}
    planar = np.empty((n, 4))
    for j, joint in enumerate(PLANAR_COLUMNS):
        js = spec.joints[joint]

        def effect(kind: str, joint: str = joint) -> float:
            return sum(v * spec.styles[s].get(joint, {}).get(kind, 0.0) for s, v in style.items())

        mean = float(smooth_keyframes(js.keyframes, np.linspace(0.0, 1.0, 201)).mean())
        scale = _lerp(js.scale, u[f"{joint}.scale"]) + effect("scale")
        curve = mean + (smooth_keyframes(js.keyframes, tau) - mean) * scale
        curve += _lerp(js.offset, u[f"{joint}.offset"]) + effect("offset")
        if js.sine is not None:
            amp = _lerp(js.sine.amplitude, u[f"{joint}.sine.amplitude"]) + effect("sine")
            phase = _lerp(js.sine.phase, u[f"{joint}.sine.phase"])
            curve += amp * np.sin(2.0 * np.pi * (js.sine.periods * tau + phase))
        planar[:, j] = curve + spec.noise_deg * rng.standard_normal(n)
    planar[:, [0, 2]] = np.clip(planar[:, [0, 2]], -spec.shoulder_stop, spec.shoulder_stop)
    planar[:, 1] = np.clip(planar[:, 1], -ELBOW_MAX, 0.0)
    planar[:, 3] = np.clip(planar[:, 3], 0.0, ELBOW_MAX)
    raised = {side: 1.0 if mode == "raised" else -1.0 for side, mode in spec.forearm.items()}
    hinge = np.stack([planar[:, 0], -raised["L"] * planar[:, 1], -planar[:, 2], raised["R"] * planar[:, 3]], axis=1)
    share = min(spec.repeat_prob * 2.0 * u["repeats"], MAX_REPEAT_SHARE)  # this demo's share of repeated frames
    draws = rng.random(n) < share / (1.0 - share)  # a frame repeats only a fresh one: pairs, like the real camera
    image_index = np.arange(n)
    for i in range(1, n):
        if draws[i] and image_index[i - 1] == i - 1:
            image_index[i] = i - 1
    hand = np.repeat(_hand_chain(spec, n, rng)[:, None], 2, axis=1)
    hinge, hand = hinge[image_index], hand[image_index]
    columns = keypoints_to_columns(planar_keypoints(hinge), representation="frontal")
    columns[:, 6:8] = np.where(hand, 100.0, 0.0)
    return Performance(spec.label, hinge, hand, columns, image_index)
