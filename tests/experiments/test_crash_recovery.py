"""A run folder survives a crash at any write: kill -9 or a full disk at every checkpoint write point.

Every write point of a small real teaching run (`tests/helpers/crash_points.py`: each fsync, each rename before
and after, each removal of an old step) is hit once, by SIGKILL in a subprocess and by an injected ENOSPC
in-process. Each folder must then resume to the report of the uninterrupted run (only the ``timing``
section differs), with no temporary left behind. Settings are validated before the folder is claimed,
and a second writer is refused while the first holds the folder, or once the folder holds a run (a writer
paused before its claim). A damaged pointer resumes from the newest complete step and deletes nothing; links
out of the run folder and run_config.json edits that disagree with the checkpoint are refused.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from experiments.cli import main
from experiments.run.state import run_lock
from tests.helpers.crash_points import WritePoints

REPO = Path(__file__).resolve().parents[2]
WALL_CLOCK = "timing"


def _args(icdl_dir: Path) -> list[str]:
    return ["teach", "--data", str(icdl_dir), "--classes", "fly", "--max-demos", "2", "--samples", "8", "-k", "1",
            "--no-video", "--seed", "3", "--quiet"]


def _report(run: Path) -> dict:
    report = json.loads((run / "report.json").read_text())
    del report[WALL_CLOCK]
    return report


def _leftovers(run: Path) -> list[str]:
    return sorted(str(p.relative_to(run)) for p in run.rglob(".*") if p.name.endswith((".tmp", ".old")))


@pytest.fixture(scope="module")
def reference(icdl_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, int]:
    """The uninterrupted report and the number of write points under checkpoint/."""
    run = tmp_path_factory.mktemp("reference") / "run"
    points = WritePoints(run / "checkpoint").install()
    try:
        assert main([*_args(icdl_dir), "--out", str(run)]) == 0
    finally:
        points.uninstall()
    assert points.count >= 20  # two steps: learner files, state, pointer, removal of the older step
    return _report(run), points.count


def _resume(run: Path) -> dict:
    assert main(["teach", "--resume", str(run), "--quiet"]) == 0, run
    assert _leftovers(run) == []
    return _report(run)


@pytest.mark.slow
def test_kill_9_at_every_checkpoint_write_point_resumes_to_the_same_report(icdl_dir, reference, tmp_path) -> None:
    expected, count = reference
    env = {**os.environ, "PYTHONPATH": str(REPO)}

    def killed(k: int) -> tuple[int, Path, str]:
        run = tmp_path / f"kill{k:02d}"
        proc = subprocess.run([sys.executable, str(REPO / "tests" / "helpers" / "crash_points.py"), str(k), "kill",
                               str(run / "checkpoint"), "--", *_args(icdl_dir), "--out", str(run)],
                              cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        return proc.returncode, run, proc.stderr[-2000:]

    with ThreadPoolExecutor(max_workers=2) as pool:
        outcomes = list(pool.map(killed, range(1, count + 1)))
    for rc, run, stderr in outcomes:
        assert rc == -9, (run, stderr)
        assert not (run / "report.json").exists()
        assert _resume(run) == expected, run


def test_a_full_disk_at_every_checkpoint_write_point_is_one_error_then_resumes(icdl_dir, reference, tmp_path,
                                                                                capsys) -> None:
    expected, count = reference
    for k in range(1, count + 1):
        run = tmp_path / f"full{k:02d}"
        points = WritePoints(run / "checkpoint", fail_at=k).install()
        try:
            assert main([*_args(icdl_dir), "--out", str(run)]) == 2
        finally:
            points.uninstall()
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "No space left on device" in err[0], err
        assert _leftovers(run) == [], k
        assert _resume(run) == expected, k


def test_a_full_disk_while_writing_the_outputs_resumes_to_the_same_report(icdl_dir, reference, tmp_path,
                                                                          capsys) -> None:
    expected, _ = reference
    for name in ("report.json", "summary.md", "plots"):
        run = tmp_path / name
        points = WritePoints(run / name, fail_at=1).install()
        try:
            assert main([*_args(icdl_dir), "--out", str(run)]) == 2
        finally:
            points.uninstall()
        assert "No space left on device" in capsys.readouterr().err
        assert _resume(run) == expected, name


def test_bad_learner_config_leaves_no_run_folder(icdl_dir, tmp_path, capsys) -> None:
    config = tmp_path / "learner.yaml"
    config.write_text("model:\n  latent_dim: -3\n")
    run = tmp_path / "run"
    assert main([*_args(icdl_dir), "--config", str(config), "--out", str(run)]) == 2
    assert "latent_dim" in capsys.readouterr().err
    assert not run.exists()


def test_a_second_writer_is_refused_with_the_holder_named(icdl_dir, tmp_path, capsys) -> None:
    run = tmp_path / "run"
    with run_lock(run):
        assert main([*_args(icdl_dir), "--out", str(run)]) == 2
        err = capsys.readouterr().err
        assert f"is being written by pid {os.getpid()} on " in err, err
    assert not (run / "run_config.json").exists()
    assert main([*_args(icdl_dir), "--out", str(run)]) == 0


def test_a_full_disk_inside_the_safetensors_writer_is_one_error_then_resumes(icdl_dir, reference, tmp_path,
                                                                             monkeypatch, capsys) -> None:
    from safetensors import SafetensorError

    import vae.checkpoint

    def full_disk(tensors: dict, path: str) -> None:
        raise SafetensorError(f"Error while serializing: IoError(No space left on device) {path}")

    run = tmp_path / "run"
    with monkeypatch.context() as patch:
        patch.setattr(vae.checkpoint, "save_file", full_disk)
        assert main([*_args(icdl_dir), "--out", str(run)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "model.safetensors: cannot write" in err[0], err
    assert _resume(run) == reference[0]


@pytest.fixture(scope="module")
def finished(icdl_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished run folder (its last checkpoint: step_0002) to copy and damage."""
    run = tmp_path_factory.mktemp("finished") / "run"
    assert main([*_args(icdl_dir), "--out", str(run)]) == 0
    assert sorted(p.name for p in (run / "checkpoint").iterdir()) == ["latest.json", "step_0002"]
    return run


POINTER_DAMAGE = {
    "older step": b'{"step": 1, "dir": "step_0001"}',
    "newer step": b'{"step": 3, "dir": "step_0003"}',
    "unparsable": b'{"step": 2, "dir": ',
    "empty": b"",
    "wrong types": b'{"step": "2", "dir": ["step_0002"]}',
    "deep": b"[" * 100_000,
}


@pytest.mark.parametrize("damage", [*POINTER_DAMAGE, "missing"])
def test_a_damaged_pointer_resumes_from_the_newest_complete_step(finished, reference, tmp_path, damage) -> None:
    run = tmp_path / "run"
    shutil.copytree(finished, run)
    pointer = run / "checkpoint" / "latest.json"
    if damage == "missing":
        pointer.unlink()
    else:
        pointer.write_bytes(POINTER_DAMAGE[damage])
    assert _resume(run) == reference[0]
    assert json.loads(pointer.read_text()) == {"step": 2, "dir": "step_0002"}  # repaired
    assert (run / "checkpoint" / "step_0002" / "run_state.json").is_file()


def test_a_damaged_pointer_without_a_complete_step_deletes_nothing(finished, tmp_path, capsys) -> None:
    run = tmp_path / "run"
    shutil.copytree(finished, run)
    (run / "checkpoint" / "latest.json").write_bytes(POINTER_DAMAGE["older step"])
    (run / "checkpoint" / "step_0002" / "run_state.json").write_text("{")  # damaged too
    before = sorted(str(p.relative_to(run)) for p in run.rglob("*"))
    assert main(["teach", "--resume", str(run), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no complete step to resume from (step folders: ['step_0002'])" in err[0], err
    assert sorted(str(p.relative_to(run)) for p in run.rglob("*")) == before


def test_the_paused_writer_is_refused_and_the_finished_run_untouched(icdl_dir, tmp_path, monkeypatch, capsys) -> None:
    """Writer A is paused while it loads its data; B claims the same folder and finishes; A then goes on."""
    import experiments.run.sources

    run = tmp_path / "run"
    loading, resume = threading.Event(), threading.Event()
    load = experiments.run.sources.load_dataset

    def paused_for_a(path):
        if threading.current_thread().name == "writer-a":
            loading.set()
            assert resume.wait(600)
        return load(path)

    monkeypatch.setattr(experiments.run.sources, "load_dataset", paused_for_a)
    outcome = {}
    writer_a = threading.Thread(target=lambda: outcome.update(a=main([*_args(icdl_dir), "--out", str(run)])),
                                name="writer-a")
    writer_a.start()
    assert loading.wait(600)
    assert main([*_args(icdl_dir), "--out", str(run)]) == 0  # B
    files = {p: p.read_bytes() for p in run.rglob("*") if p.is_file() and p.name not in (".lock", ".lock.owner")}
    capsys.readouterr()
    resume.set()
    writer_a.join(600)
    assert outcome["a"] == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "already holds a run" in err[0], err
    assert {p: p.read_bytes() for p in files} == files
    assert sorted(p for p in run.rglob("*") if p.is_file() and p.name not in (".lock", ".lock.owner")) == sorted(files)


def test_a_failed_start_leaves_nothing_that_blocks_a_restart(icdl_dir, tmp_path, capsys) -> None:
    from dataclasses import replace

    from pepper_sim.files.importers import load_motions
    from pepper_sim.files.motion_file import write_motions

    no_flags = write_motions(tmp_path / "no_arm_up.npz", replace(load_motions(icdl_dir), arm_up=None))
    run = tmp_path / "run"
    args = [a if a != str(icdl_dir) else str(no_flags) for a in _args(icdl_dir)]
    assert main([*args, "--out", str(run)]) == 2
    assert "field 'arm_up' is absent" in capsys.readouterr().err
    assert not (run / "run_config.json").exists()
    assert main([*_args(icdl_dir), "--out", str(run)]) == 0


def test_a_symlink_in_the_run_folder_is_refused(finished, tmp_path, capsys) -> None:
    run, outside = tmp_path / "run", tmp_path / "outside"
    shutil.copytree(finished, run)
    outside.mkdir()
    shutil.rmtree(run / "plots")
    (run / "plots").symlink_to(outside)
    assert main(["teach", "--resume", str(run), "--quiet"]) == 2
    assert "plots: is a symbolic link" in capsys.readouterr().err
    assert list(outside.iterdir()) == []


@pytest.mark.parametrize(("field", "value"), [("strategy", "naive"), ("seed", 4),
                                              ("learner", {"train": {"lr": 0.01}})])
def test_run_config_edits_that_disagree_with_the_checkpoint_are_refused(finished, tmp_path, capsys, field,
                                                                         value) -> None:
    run = tmp_path / "run"
    shutil.copytree(finished, run)
    config = json.loads((run / "run_config.json").read_text())
    (run / "run_config.json").write_text(json.dumps({**config, field: value}))
    assert main(["teach", "--resume", str(run), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"run_config.json: field '{'train' if field == 'learner' else field}' disagrees with the checkpoint" in err
