"""Class specs of the synthetic demonstrator, read from YAML (`pepper_sim/specs/*.yaml`).

A spec describes one action class: per planar joint (the dataset's 4 columns, degrees) a keyframe
template over normalised time and/or a sinusoid, and the per-demonstration variability the paper
names (speed, amplitude, offset and phase deviations, small noise). Ranges ``[lo, hi]`` are
uniform; the generator draws them stratified (see `generator`). Every field, its unit, range and
effect, and the angle convention: `pepper_sim/specs/README.md`. Example (``wave.yaml`` ships with the
package)::

    label: wave
    frames: [27, 33]
    joints:
      LElbowRoll: {keyframes: [[0, -31], [0.25, -120], [0.5, -33], [0.9, -133], [1, -133]], offset: [-8, 8]}

A user's specs live in a folder of their own and are added to the shipped ones (`load_specs`); a label
defined twice is an error naming both files. Every value out of its range is an error naming the file,
the field and the value; nothing is clipped silently.
"""

from __future__ import annotations

import dataclasses
import hashlib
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
SHOULDER_LIMIT = 180.0  # degrees: +-180 is an arm straight up (0 hanging, 90 horizontal outward)
HORIZONTAL = 90.0  # degrees: the default shoulder stop of a spec that never lifts an arm above horizontal
ELBOW_MAX = 179.0  # degrees, the largest elbow fold
# Keyframe range per column: shoulders over the full circle (narrowed by an explicit shoulder_stop), elbows
# from straight (0) to folded, with the dataset's signs (LElbowRoll negative, RElbowRoll positive).
KEYFRAME_RANGE = {"LShoulderRoll": (-SHOULDER_LIMIT, SHOULDER_LIMIT), "LElbowRoll": (-ELBOW_MAX, 0.0),
                  "RShoulderRoll": (-SHOULDER_LIMIT, SHOULDER_LIMIT), "RElbowRoll": (0.0, ELBOW_MAX)}
_SHOULDERS = ("LShoulderRoll", "RShoulderRoll")
_TOP_KEYS = {"label", "description", "frames", "time_shift", "repeat_prob", "noise_deg", "hand_open", "forearm",
             "shoulder_stop", "joints", "styles"}
_JOINT_KEYS = {"keyframes", "offset", "scale", "sine"}
_STYLE_EFFECTS = ("offset", "scale", "sine")


class SpecError(PepperSimError):
    """A class spec is malformed; the message names the file, the field and the value."""


def _fail(source: str, where: str, value: Any, why: str) -> SpecError:
    return SpecError(f"{source}: field '{where}': {value!r} {why}")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number(value: Any, source: str, where: str, lo: float, hi: float) -> float:
    if not _is_number(value) or not lo <= value <= hi:
        raise _fail(source, where, value, f"is not a number in [{lo:g}, {hi:g}]")
    return float(value)


def _range(value: Any, source: str, where: str, lo: float, hi: float) -> tuple[float, float]:
    ok = isinstance(value, list | tuple) and len(value) == 2 and all(_is_number(v) for v in value)
    if not ok or not lo <= value[0] <= value[1] <= hi:
        raise _fail(source, where, value, f"is not a range [low, high] within [{lo:g}, {hi:g}]")
    return float(value[0]), float(value[1])


def _mapping(value: Any, source: str, where: str, what: str) -> dict:
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise _fail(source, where, value, f"is not a mapping of {what}")
    return value


def _known(doc: dict, allowed: set[str], source: str, prefix: str = "") -> None:
    extra = sorted(set(doc) - allowed)
    if extra:
        raise _fail(source, f"{prefix}{extra[0]}", doc[extra[0]], f"is an unknown field (allowed: {sorted(allowed)})")


@dataclass(frozen=True)
class Sine:
    """An extra oscillation ``amplitude * sin(2 pi periods t + phase)`` over normalised time t in [0, 1]."""

    amplitude: tuple[float, float]  # degrees, uniform range per demonstration
    periods: float  # fixed number of periods over the sequence
    phase: tuple[float, float] = (0.0, 1.0)  # fraction of a period, uniform range


@dataclass(frozen=True)
class JointSpec:
    """One planar joint: template (keyframes) + offset/scale deviations + optional sinusoid."""

    keyframes: tuple[tuple[float, float], ...]  # (normalised time 0..1, degrees), times increasing
    offset: tuple[float, float] = (0.0, 0.0)  # degrees added to the whole curve, uniform range
    scale: tuple[float, float] = (1.0, 1.0)  # factor on the template's deviation from its mean (amplitude)
    sine: Sine | None = None  # optional extra oscillation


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
    shoulder_stop: float = HORIZONTAL  # degrees: the performed shoulder angles stay within +-this
    styles: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)  # style -> joint -> effect
    style_share: dict[str, float] = field(default_factory=dict)  # style -> share of the demos that show it
    source: str = "<memory>"  # file the spec came from

    def digest(self) -> str:
        """A digest of everything the demonstrations depend on (not the file it came from)."""
        return hashlib.sha256(repr(dataclasses.replace(self, source="")).encode()).hexdigest()[:16]


def _keyframes(value: Any, source: str, where: str, lo: float, hi: float) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list) or not value:
        raise _fail(source, where, value, "is not a list of [time, degrees]")
    keys = []
    for i, k in enumerate(value):
        if not (isinstance(k, list | tuple) and len(k) == 2 and all(_is_number(v) for v in k)):
            raise _fail(source, f"{where}[{i}]", k, "is not [time, degrees]")
        if not 0 <= k[0] <= 1:
            raise _fail(source, f"{where}[{i}]", k, "has a time outside [0, 1]")
        if not lo <= k[1] <= hi:
            raise _fail(source, f"{where}[{i}]", k, f"has an angle outside [{lo:g}, {hi:g}] degrees")
        keys.append((float(k[0]), float(k[1])))
    times = [k[0] for k in keys]
    if times[0] != 0.0 or times[-1] != 1.0 or not all(b > a for a, b in itertools.pairwise(times)):
        raise _fail(source, where, value, "needs times rising strictly from 0 to 1")
    return tuple(keys)


def _joint(doc: Any, source: str, name: str, stop: float | None) -> JointSpec:
    where = f"joints.{name}"
    doc = _mapping(doc, source, where, f"{sorted(_JOINT_KEYS)}")
    _known(doc, _JOINT_KEYS, source, f"{where}.")
    lo, hi = KEYFRAME_RANGE[name]
    if stop is not None and name in _SHOULDERS:
        lo, hi = -stop, stop
    keys = _keyframes(doc.get("keyframes"), source, f"{where}.keyframes", lo, hi)
    sine = doc.get("sine")
    if sine is not None:
        sine = _mapping(sine, source, f"{where}.sine", "amplitude, periods, phase")
        _known(sine, {"amplitude", "periods", "phase"}, source, f"{where}.sine.")
        sine = Sine(_range(sine.get("amplitude"), source, f"{where}.sine.amplitude", 0, 180),
                    _number(sine.get("periods"), source, f"{where}.sine.periods", 0.01, 100),
                    _range(sine.get("phase", [0.0, 1.0]), source, f"{where}.sine.phase", -1, 2))
    return JointSpec(keys, _range(doc.get("offset", [0, 0]), source, f"{where}.offset", -180, 180),
                     _range(doc.get("scale", [1, 1]), source, f"{where}.scale", 0, 5), sine)


def _styles(doc: Any, source: str) -> tuple[dict, dict]:
    if doc is None:
        return {}, {}
    doc = _mapping(doc, source, "styles", "style -> {share, joint: {effect: amount}}")
    effects, shares = {}, {}
    for name, body in doc.items():
        w = f"styles.{name}"
        body = _mapping(body, source, w, "share and joints")
        shares[name] = _number(body.get("share"), source, f"{w}.share", 0.0, 1.0)
        effects[name] = {}
        for joint, eff in body.items():
            if joint == "share":
                continue
            if joint not in PLANAR_COLUMNS:
                raise _fail(source, f"{w}.{joint}", eff, f"is not under a planar column {list(PLANAR_COLUMNS)}")
            eff = _mapping(eff, source, f"{w}.{joint}", f"effects {list(_STYLE_EFFECTS)}")
            _known(eff, set(_STYLE_EFFECTS), source, f"{w}.{joint}.")
            effects[name][joint] = {k: _number(v, source, f"{w}.{joint}.{k}", -180, 180) for k, v in eff.items()}
    return effects, shares


def _forearm(doc: Any, source: str) -> dict[str, str]:
    doc = _mapping(doc, source, "forearm", f"L and R to {list(FOREARM_MODES)}")
    _known(doc, {"L", "R"}, source, "forearm.")
    for side in ("L", "R"):
        if doc.get(side) not in FOREARM_MODES:
            raise _fail(source, f"forearm.{side}", doc.get(side), f"is not one of {list(FOREARM_MODES)}")
    return {"L": doc["L"], "R": doc["R"]}


def _shoulder_stop(doc: dict, source: str) -> float | None:
    """The explicit ``shoulder_stop``, or None (then the keyframes decide: `parse_spec`)."""
    if "shoulder_stop" not in doc:
        return None
    return _number(doc["shoulder_stop"], source, "shoulder_stop", HORIZONTAL, SHOULDER_LIMIT)


def parse_spec(doc: Any, source: str = "<memory>") -> ClassSpec:
    """A YAML document (already parsed) -> validated ClassSpec; errors name ``source``, the field and the value."""
    if not isinstance(doc, dict):
        raise SpecError(f"{source}: the document must be a mapping of fields, got {type(doc).__name__}")
    doc = _mapping(doc, source, "<document>", "fields")
    _known(doc, _TOP_KEYS, source)
    label = doc.get("label")
    if not is_label(label):
        raise _fail(source, "label", label, f"is not a valid label (ASCII {LABEL_RULE})")
    description = doc.get("description", "")
    if not isinstance(description, str) or "\n" in description.strip():
        raise _fail(source, "description", description, "is not one line of text")
    joints = _mapping(doc.get("joints"), source, "joints", f"{list(PLANAR_COLUMNS)} to joint specs")
    missing = [c for c in PLANAR_COLUMNS if c not in joints]
    if missing:
        raise _fail(source, f"joints.{missing[0]}", None, f"is missing (joints needs {list(PLANAR_COLUMNS)})")
    _known(joints, set(PLANAR_COLUMNS), source, "joints.")
    frames = _range(doc.get("frames", [27, 33]), source, "frames", 2, 1000)
    if frames[0] != int(frames[0]) or frames[1] != int(frames[1]):
        raise _fail(source, "frames", doc.get("frames"), "must be integers")
    hand = _mapping(doc.get("hand_open", {}), source, "hand_open", "fraction, mean_run")
    _known(hand, {"fraction", "mean_run"}, source, "hand_open.")
    stop = _shoulder_stop(doc, source)
    parsed = {name: _joint(joints[name], source, name, stop) for name in PLANAR_COLUMNS}
    if stop is None:  # a spec that never lifts an arm above horizontal keeps its variations below it too
        highest = max(abs(k[1]) for name in _SHOULDERS for k in parsed[name].keyframes)
        stop = HORIZONTAL if highest <= HORIZONTAL else SHOULDER_LIMIT
    styles, shares = _styles(doc.get("styles"), source)
    return ClassSpec(
        label=label,
        joints={name: parsed[name] for name in joints},
        description=description.strip(),
        frames=(int(frames[0]), int(frames[1])),
        time_shift=_number(doc.get("time_shift", 0.0), source, "time_shift", 0, 0.5),
        repeat_prob=_number(doc.get("repeat_prob", 0.0), source, "repeat_prob", 0, 0.9),
        noise_deg=_number(doc.get("noise_deg", 1.0), source, "noise_deg", 0, 30),
        hand_open_fraction=_number(hand.get("fraction", 0.5), source, "hand_open.fraction", 0, 1),
        hand_open_run=_number(hand.get("mean_run", 4.0), source, "hand_open.mean_run", 1, 1000),
        forearm=_forearm(doc.get("forearm", {"L": "raised", "R": "raised"}), source),
        shoulder_stop=stop,
        styles=styles,
        style_share=shares,
        source=source,
    )


def load_spec(path: str | os.PathLike[str]) -> ClassSpec:
    """Read and validate one spec file."""
    path = Path(path)
    try:
        doc = read_yaml(path, "spec file")
    except YamlFileError as exc:
        raise SpecError(str(exc)) from None
    return parse_spec(doc, str(path))


def read_spec_folder(folder: str | os.PathLike[str], known: dict[str, ClassSpec] | None = None,
                     ) -> dict[str, ClassSpec]:
    """The ``*.yaml`` specs of one folder, keyed by label in file-name order, after those of ``known``; a label
    defined twice (in the folder or in ``known``) is an error naming both files."""
    folder = Path(folder)
    if not folder.is_dir():
        raise SpecError(f"{folder}: field 'specs': {str(folder)!r} is not a folder of class specs")
    specs = dict(known or {})
    paths = sorted(folder.glob("*.yaml"))
    if not paths:
        raise SpecError(f"{folder}: field 'specs': {str(folder)!r} holds no *.yaml class spec")
    for path in paths:
        spec = load_spec(path)
        if spec.label in specs:
            raise SpecError(f"{path}: field 'label': {spec.label!r} is already defined by {specs[spec.label].source}")
        specs[spec.label] = spec
    return specs


def load_specs(extra: str | os.PathLike[str] | None = None) -> dict[str, ClassSpec]:
    """The shipped specs (`SPECS_DIR`), plus those of the user's folder ``extra`` when given, keyed by label in
    file-name order (the shipped ones first)."""
    shipped = read_spec_folder(SPECS_DIR)
    return shipped if extra is None else read_spec_folder(extra, shipped)
