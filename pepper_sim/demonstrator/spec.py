"""Class specs of the synthetic demonstrator, read from YAML (`pepper_sim/specs/*.yaml`).

A spec describes one action class: per planar joint (the dataset's 4 columns, degrees) a keyframe
template over normalised time and/or a sinusoid, and the per-demonstration variability the paper
names (speed, amplitude, offset and phase deviations, small noise). Ranges ``[lo, hi]`` are
uniform; the generator draws them stratified (see `generator`). A new class is a new YAML file.
Example (``wave.yaml`` ships with the package)::

    label: wave
    frames: [27, 33]
    joints:
      LElbowRoll: {keyframes: [[0, -31], [0.25, -120], [0.5, -33], [0.9, -133], [1, -133]], offset: [-8, 8]}
"""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pepper_sim.errors import PepperSimError
from pepper_sim.files.labels import LABEL_RULE, is_label
from pepper_sim.files.motion_file import PLANAR_COLUMNS
from pepper_sim.files.yaml_reader import YamlFileError, read_yaml

SPECS_DIR = Path(__file__).resolve().parents[1] / "specs"
FOREARM_MODES = ("raised", "lowered")
_TOP_KEYS = {"label", "description", "frames", "time_shift", "repeat_prob", "noise_deg", "hand_open", "forearm",
             "joints", "styles"}
_JOINT_KEYS = {"keyframes", "offset", "scale", "sine"}
_STYLE_EFFECTS = ("offset", "scale", "sine")


class SpecError(PepperSimError):
    """A class spec is malformed; the message names the file, the field and the value (the parser adds the file and
    the joint to the errors of the parts it reads)."""


def _range(value: Any, where: str, lo: float = -1e9, hi: float = 1e9) -> tuple[float, float]:
    ok = (isinstance(value, list | tuple) and len(value) == 2
          and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value))
    if not ok or not lo <= value[0] <= value[1] <= hi:
        raise SpecError(f"{where}: {value!r} is not a range [low, high] within [{lo}, {hi}]")
    return float(value[0]), float(value[1])


def _number(value: Any, where: str, lo: float, hi: float) -> float:
    if not isinstance(value, int | float) or isinstance(value, bool) or not lo <= value <= hi:
        raise SpecError(f"{where}: {value!r} is not a number in [{lo}, {hi}]")
    return float(value)


def _unknown(doc: dict, allowed: set[str], where: str) -> None:
    extra = sorted(set(doc) - allowed)
    if extra:
        raise SpecError(f"{where}.{extra[0]}: unknown field (allowed: {sorted(allowed)})")


@dataclass(frozen=True)
class Sine:
    """An extra oscillation ``amplitude * sin(2 pi periods t + phase)`` over normalised time t in [0, 1]."""

    amplitude: tuple[float, float]  # degrees, uniform range per demonstration
    periods: float  # fixed number of periods over the sequence
    phase: tuple[float, float] = (0.0, 1.0)  # fraction of a period, uniform range

    def __post_init__(self) -> None:
        if self.periods <= 0 or self.amplitude[0] < 0:
            raise SpecError(f"field 'sine': periods {self.periods} must be > 0, amplitude {self.amplitude} >= 0")


@dataclass(frozen=True)
class JointSpec:
    """One planar joint: template (keyframes) + offset/scale deviations + optional sinusoid."""

    keyframes: tuple[tuple[float, float], ...]  # (normalised time 0..1, degrees), times increasing
    offset: tuple[float, float] = (0.0, 0.0)  # degrees added to the whole curve, uniform range
    scale: tuple[float, float] = (1.0, 1.0)  # factor on the template's deviation from its mean (amplitude)
    sine: Sine | None = None  # optional extra oscillation

    def __post_init__(self) -> None:
        times = [k[0] for k in self.keyframes]
        rising = all(b > a for a, b in itertools.pairwise(times))
        if not self.keyframes or times[0] != 0.0 or times[-1] != 1.0 or not rising:
            raise SpecError(f"field 'keyframes': times {times} must rise strictly from 0 to 1")


@dataclass(frozen=True)
class ClassSpec:
    """One action class of the demonstrator (see the module docstring)."""

    label: str  # class label written to the motion file
    joints: dict[str, JointSpec]  # planar column name -> joint spec (all 4 columns)
    description: str = ""  # one line for people
    frames: tuple[int, int] = (27, 33)  # sequence length range at 10 fps (the paper: 27-33 poses)
    time_shift: float = 0.0  # max |shift| of the template in normalised time (phase deviation)
    repeat_prob: float = 0.0  # mean share of frames repeating the previous (fresh) image (the real camera: ~28 %)
    noise_deg: float = 1.0  # SD of Gaussian noise per frame and joint, degrees
    hand_open_fraction: float = 0.5  # share of frames with open hands (both hands together, as in the data)
    hand_open_run: float = 4.0  # mean length in frames of an open-hand run
    forearm: dict[str, str] = field(default_factory=lambda: {"L": "raised", "R": "raised"})  # elbow fold side
    styles: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)  # style -> joint -> effect
    style_share: dict[str, float] = field(default_factory=dict)  # style -> share of the demos that show it
    source: str = "<memory>"  # file the spec came from

    def __post_init__(self) -> None:
        if sorted(self.joints) != sorted(PLANAR_COLUMNS):
            raise SpecError(f"{self.source}: field 'joints': needs exactly {list(PLANAR_COLUMNS)}, "
                            f"got {list(self.joints)}")
        if not 2 <= self.frames[0] <= self.frames[1] <= 1000:
            raise SpecError(f"{self.source}: field 'frames': {list(self.frames)} is not a range within 2..1000")
        if set(self.forearm) != {"L", "R"} or any(v not in FOREARM_MODES for v in self.forearm.values()):
            raise SpecError(f"{self.source}: field 'forearm': {self.forearm!r} needs L and R in {FOREARM_MODES}")


def _joint(doc: Any, where: str) -> JointSpec:
    if not isinstance(doc, dict):
        raise SpecError(f"{where}: must be a mapping")
    _unknown(doc, _JOINT_KEYS, where)
    frames = doc.get("keyframes")
    if not isinstance(frames, list) or not frames:
        raise SpecError(f"{where}.keyframes: {frames!r} is not a list of [time, degrees]")
    keys = tuple(_pair(k, f"{where}.keyframes[{i}]") for i, k in enumerate(frames))
    sine = doc.get("sine")
    if sine is not None:
        if not isinstance(sine, dict):
            raise SpecError(f"{where}.sine: must be a mapping")
        _unknown(sine, {"amplitude", "periods", "phase"}, f"{where}.sine")
        sine = Sine(_range(sine.get("amplitude"), f"{where}.sine.amplitude", 0, 180),
                    _number(sine.get("periods"), f"{where}.sine.periods", 0.01, 100),
                    _range(sine.get("phase", [0.0, 1.0]), f"{where}.sine.phase", -1, 2))
    offset = _range(doc.get("offset", [0, 0]), f"{where}.offset", -180, 180)
    scale = _range(doc.get("scale", [1, 1]), f"{where}.scale", 0, 5)
    try:
        return JointSpec(keys, offset, scale, sine)
    except SpecError as exc:
        raise SpecError(f"{where}: {exc}") from None


def _pair(value: Any, where: str) -> tuple[float, float]:
    ok = (isinstance(value, list | tuple) and len(value) == 2
          and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value))
    if not ok or not 0 <= value[0] <= 1 or not -180 <= value[1] <= 180:
        raise SpecError(f"{where}: {value!r} is not [time in 0..1, degrees in -180..180]")
    return float(value[0]), float(value[1])


def _styles(doc: Any, where: str) -> tuple[dict, dict]:
    if doc is None:
        return {}, {}
    if not isinstance(doc, dict):
        raise SpecError(f"{where}: must be a mapping of style -> {{share, joint: {{effect: amount}}}}")
    effects, shares = {}, {}
    for name, body in doc.items():
        w = f"{where}.{name}"
        if not isinstance(body, dict):
            raise SpecError(f"{w}: must be a mapping")
        shares[name] = _number(body.get("share"), f"{w}.share", 0.0, 1.0)
        effects[name] = {}
        for joint, eff in body.items():
            if joint == "share":
                continue
            if joint not in PLANAR_COLUMNS or not isinstance(eff, dict):
                raise SpecError(f"{w}.{joint}: not a planar column {list(PLANAR_COLUMNS)} with effects")
            _unknown(eff, set(_STYLE_EFFECTS), f"{w}.{joint}")
            effects[name][joint] = {k: _number(v, f"{w}.{joint}.{k}", -180, 180) for k, v in eff.items()}
    return effects, shares


def parse_spec(doc: Any, source: str = "<memory>") -> ClassSpec:
    """A YAML document (already parsed) -> validated ClassSpec; errors name ``source`` and the field."""
    if not isinstance(doc, dict):
        raise SpecError(f"{source}: the document must be a mapping")
    _unknown(doc, _TOP_KEYS, source)
    label = doc.get("label")
    if not is_label(label):
        raise SpecError(f"{source}: field 'label': {label!r} is not a valid label (ASCII {LABEL_RULE})")
    joints = doc.get("joints")
    if not isinstance(joints, dict):
        raise SpecError(f"{source}: field 'joints': must map {list(PLANAR_COLUMNS)} to joint specs")
    frames = _range(doc.get("frames", [27, 33]), f"{source}: field 'frames'", 2, 1000)
    if frames[0] != int(frames[0]) or frames[1] != int(frames[1]):
        raise SpecError(f"{source}: field 'frames': {list(frames)} must be integers")
    hand = doc.get("hand_open", {})
    if not isinstance(hand, dict):
        raise SpecError(f"{source}: field 'hand_open': must be a mapping {{fraction, mean_run}}")
    _unknown(hand, {"fraction", "mean_run"}, f"{source}: field hand_open")
    styles, shares = _styles(doc.get("styles"), f"{source}: field styles")
    forearm = doc.get("forearm", {"L": "raised", "R": "raised"})
    if not isinstance(forearm, dict):
        raise SpecError(f"{source}: field 'forearm': must be a mapping {{L, R}} of {FOREARM_MODES}")
    try:
        return ClassSpec(
            label=label,
            joints={name: _joint(j, f"{source}: field joints.{name}") for name, j in joints.items()},
            description=str(doc.get("description", "")),
            frames=(int(frames[0]), int(frames[1])),
            time_shift=_number(doc.get("time_shift", 0.0), f"{source}: field 'time_shift'", 0, 0.5),
            repeat_prob=_number(doc.get("repeat_prob", 0.0), f"{source}: field 'repeat_prob'", 0, 0.9),
            noise_deg=_number(doc.get("noise_deg", 1.0), f"{source}: field 'noise_deg'", 0, 30),
            hand_open_fraction=_number(hand.get("fraction", 0.5), f"{source}: field 'hand_open.fraction'", 0, 1),
            hand_open_run=_number(hand.get("mean_run", 4.0), f"{source}: field 'hand_open.mean_run'", 1, 1000),
            forearm=dict(forearm),
            styles=styles,
            style_share=shares,
            source=source,
        )
    except SpecError as exc:
        if str(exc).startswith(source):
            raise
        raise SpecError(f"{source}: {exc}") from None


def load_spec(path: str | os.PathLike[str]) -> ClassSpec:
    """Read and validate one spec file."""
    path = Path(path)
    try:
        doc = read_yaml(path, "spec file")
    except YamlFileError as exc:
        raise SpecError(str(exc)) from None
    return parse_spec(doc, str(path))


def load_specs(folder: str | os.PathLike[str] | None = None) -> dict[str, ClassSpec]:
    """All ``*.yaml`` specs of ``folder`` (default: the shipped `SPECS_DIR`), keyed by label, in file-name order."""
    folder = Path(folder) if folder is not None else SPECS_DIR
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: spec folder not found")
    specs: dict[str, ClassSpec] = {}
    for path in sorted(folder.glob("*.yaml")):
        spec = load_spec(path)
        if spec.label in specs:
            raise SpecError(f"{path}: field 'label': {spec.label!r} is already defined by {specs[spec.label].source}")
        specs[spec.label] = spec
    if not specs:
        raise SpecError(f"{folder}: no *.yaml class spec found")
    return specs
