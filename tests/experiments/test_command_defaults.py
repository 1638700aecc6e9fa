"""Each command's defaults come from the one place of their concept: the run's config dataclass, the retargeting
method, the frame rate, the sample count; the grid's class order is the teaching curriculum's, sorted."""

from __future__ import annotations

from dataclasses import fields

import pytest

from experiments.cli import build_parser
from experiments.grid.spec import TrialSettings
from experiments.run.config import DEFAULT_CLASSES, N_SAMPLES, TRAIN_DEFAULTS, RunConfig
from pepper_sim.files.motion_file import FPS, Motions
from pepper_sim.retarget.methods import DEFAULT_METHOD
from pepper_sim.retarget.solve3d import MARGIN_RAD
from pepper_sim.sim.safety import SafetyLimits

RUN = {f.name: f.default for f in fields(RunConfig)}


def _parsed(*argv: str):
    return build_parser().parse_args(list(argv))


def test_train_takes_the_run_config_defaults_and_the_training_protocol_s() -> None:
    args = _parsed("train", "data.npz", "--strategy", "naive", "--out", "run")
    train = {**RUN, **TRAIN_DEFAULTS}
    assert (args.seed, args.samples, args.temperature, args.executed, args.checkpoints) == (
        train["seed"], train["n_samples"], train["temperature"], train["n_executed"], train["checkpoints"])
    assert RunConfig(**TRAIN_DEFAULTS, data="data.npz").protocol == "train"


@pytest.mark.parametrize("argv,option,value", [
    (("sample", "run", "--label", "wave", "--out", "s.npz"), "n", N_SAMPLES),
    (("evaluate", "run", "--data", "d"), "samples", N_SAMPLES),
    (("replay", "m.npz"), "retarget", DEFAULT_METHOD),
    (("stats", "m.npz"), "retarget", DEFAULT_METHOD),
    (("import", "src", "--format", "openpose", "--out", "m.npz"), "fps", FPS),
])
def test_command_defaults_come_from_one_place(argv: tuple[str, ...], option: str, value: object) -> None:
    assert getattr(_parsed(*argv), option) == value


def test_the_shared_defaults_agree_with_their_users() -> None:
    assert (RUN["n_samples"], RUN["retarget"], RUN["classes"]) == (N_SAMPLES, DEFAULT_METHOD, DEFAULT_CLASSES)
    assert TrialSettings().classes == tuple(sorted(DEFAULT_CLASSES)) == ("dance", "fly", "wave")
    assert Motions.__dataclass_fields__["fps"].default == FPS
    assert 2 * SafetyLimits.from_urdf().margin == MARGIN_RAD
