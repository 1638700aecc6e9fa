"""The grid on the real dataset: tables, best config, resume, both backends, failures, a killed run."""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from experiments.cli import main
from experiments.errors import ExperimentError
from experiments.grid.run import run_grid
from experiments.grid.spec import load_grid_spec
from experiments.grid.table import result_path

REPO = Path(__file__).resolve().parents[2]
TINY = "seeds: [0]\nbase: {strategy: class-specific, classes: [dance], demos: 3}\ngrid: {model.latent_dim: [4, 8]}\n"
FIGURES = ("final_robustness_difficult", "final_robustness_medium", "final_robustness_easy", "final_class_success")


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _rows(out: Path) -> list[dict[str, str]]:
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def _numbers(rows: list[dict]) -> dict[str, dict]:
    """Per trial, everything but the wall-clock time."""
    return {r["trial_id"]: {k: v for k, v in r.items() if k != "time_s"} for r in rows}


@pytest.fixture(scope="module")
def local_grid(tmp_path_factory: pytest.TempPathFactory, icdl_dir: Path) -> Path:
    """The tiny grid run once through the CLI on a 2-worker local pool."""
    root = tmp_path_factory.mktemp("grid")
    spec = _write(root / "tiny.yaml", TINY)
    out = root / "out"
    assert main(["grid", str(spec), "--workers", "2", "--data", str(icdl_dir), "--out", str(out)]) == 0
    return out


def test_local_grid_writes_tables_consistent_with_the_train_runs(local_grid: Path) -> None:
    rows = _rows(local_grid)
    assert sorted(int(r["model.latent_dim"]) for r in rows) == [4, 8]
    doc = json.loads((local_grid / "results.json").read_text())
    assert doc["backend"] == "local" and doc["trials"] == 2 and doc["ran"] == 2
    for row in doc["rows"]:
        for key in FIGURES:
            assert 0.0 <= row[key] <= 1.0
        assert math.isfinite(row["final_test_loss"]) and row["final_diversity"] >= 0 and row["time_s"] > 0
        assert row["robustness_S5"] is None  # 3 demonstrations never reach S5
        # the table's figures are the train run's own final curve row
        report = json.loads((local_grid / "trials" / row["trial_id"] / "run" / "report.json").read_text())
        last = report["curve"][-1]
        assert report["curve"][-1]["demos_seen"] == 3
        assert row["final_robustness_medium"] == last["robustness"]["dance"]["medium"]
        assert row["final_test_loss"] == pytest.approx(last["test_loss"]["dance"])
    best = doc["best"]["class-specific"]
    ranked = max(doc["rows"], key=lambda r: (r["final_robustness_medium"], r["final_class_success"],
                                             -r["final_test_loss"]))
    assert best["params"]["model.latent_dim"] == ranked["model.latent_dim"]
    assert best["seeds"] == [0]


def test_resume_runs_only_unfinished_trials(local_grid: Path, icdl_dir: Path, tmp_path: Path) -> None:
    before = _numbers(_rows(local_grid))
    stamps = {tid: result_path(local_grid, tid).stat().st_mtime_ns for tid in before}
    spec = load_grid_spec(_write(tmp_path / "wider.yaml", TINY.replace("[4, 8]", "[4, 8, 12]")), data=icdl_dir)
    outcome = run_grid(spec, local_grid, workers=1, log=lambda _: None)
    assert (outcome.ran, outcome.skipped) == (1, 2)
    assert {tid: result_path(local_grid, tid).stat().st_mtime_ns for tid in before} == stamps
    after = _numbers(_rows(local_grid))
    assert len(after) == 3 and all(after[tid] == before[tid] for tid in before)
    # a trial whose result is missing (killed before it finished) reruns, with the same numbers (same seed)
    gone = next(iter(before))
    result_path(local_grid, gone).unlink()
    stale = local_grid / "trials" / gone / "run" / ".report.json.k1ll3d.tmp"  # what a killed writer leaves
    stale.write_text("{half")
    outcome = run_grid(spec, local_grid, workers=1, log=lambda _: None)
    assert (outcome.ran, outcome.skipped) == (1, 2)
    assert _numbers(_rows(local_grid))[gone] == before[gone]
    assert not stale.exists()


def test_a_grid_trial_run_folder_works_with_sample_evaluate_and_export(local_grid: Path, icdl_dir: Path,
                                                                         tmp_path: Path) -> None:
    run = next((local_grid / "trials").iterdir()) / "run"
    assert main(["sample", str(run), "--label", "dance", "-n", "3", "--out", str(tmp_path / "s.npz")]) == 0
    assert main(["evaluate", str(run), "--data", str(icdl_dir), "--samples", "4", "--out",
                 str(tmp_path / "e.json")]) == 0
    assert main(["export", str(run), "--label", "dance", "--out", str(tmp_path / "x.json")]) == 0
    assert json.loads((tmp_path / "x.json").read_text())["checkpoint"] == "checkpoint/step_0003/learner"


def test_stored_results_that_do_not_fit_are_refused(local_grid: Path, icdl_dir: Path, tmp_path: Path) -> None:
    out = shutil.copytree(local_grid, tmp_path / "copy")
    spec_path = _write(tmp_path / "tiny.yaml", TINY)
    other = tmp_path / "other_data"
    other.mkdir()
    with pytest.raises(ExperimentError, match=r"field 'data': .* is another dataset"):
        run_grid(load_grid_spec(spec_path, data=other), out, workers=1, log=lambda _: None)
    spec = load_grid_spec(spec_path, data=icdl_dir)
    victim = result_path(out, spec.trials()[0].trial_id)
    victim.write_text('{"params": ')
    with pytest.raises(ExperimentError, match=rf"{victim}: not valid JSON"):
        run_grid(spec, out, workers=1, log=lambda _: None)


def test_ray_backend_gives_the_local_numbers(local_grid: Path, icdl_dir: Path, tmp_path: Path) -> None:
    spec = load_grid_spec(_write(tmp_path / "tiny.yaml", TINY), data=icdl_dir)
    outcome = run_grid(spec, tmp_path / "ray_out", backend="ray", workers=2, log=lambda _: None)
    assert outcome.ran == 2
    local = _numbers(_rows(local_grid))
    ray_rows = _numbers(_rows(tmp_path / "ray_out"))
    assert ray_rows == {tid: local[tid] for tid in ray_rows}
    assert json.loads((tmp_path / "ray_out" / "results.json").read_text())["backend"] == "ray"
    assert (tmp_path / "ray_out" / "ray").is_dir()  # Ray Tune's own experiment folder


@pytest.mark.slow
def test_two_node_ray_cluster_survives_a_killed_trial_worker(local_grid: Path, icdl_dir: Path, tmp_path: Path) -> None:
    # The cluster runs in its own network namespace (loopback only) and is stopped by the helper at the end.
    spec = _write(tmp_path / "tiny.yaml", TINY)
    out, report = tmp_path / "ray_out", tmp_path / "cluster.json"
    helper = f"{sys.executable} {REPO / 'tests' / 'helpers' / 'ray_cluster_run.py'} {spec} {icdl_dir} {out} {report}"
    proc = subprocess.run(["unshare", "--net", "sh", "-c", f"ip link set lo up && exec {helper}"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    cluster = json.loads(report.read_text())
    assert cluster["nodes"] == ["127.0.0.1", "127.0.0.1"]
    assert len(cluster["killed"]) == 1  # one trial worker died mid-trial and its trial was retried
    assert cluster["ran"] == 2
    local = _numbers(_rows(local_grid))  # (a wider grid may have joined the local folder since)
    ray_rows = _numbers(_rows(out))
    assert len(ray_rows) == 2 and ray_rows == {tid: local[tid] for tid in ray_rows}  # each once, the same numbers
    assert cluster["stopped"]  # nothing listens on the head's port after `ray stop`


def test_failed_trial_is_reported_and_the_others_kept(icdl_dir: Path, tmp_path: Path) -> None:
    text = "base: {strategy: class-specific, demos: 2}\ngrid: {classes: [[dance], [jump]]}\n"
    spec = load_grid_spec(_write(tmp_path / "bad.yaml", text), data=icdl_dir)
    jump = next(t for t in spec.trials() if t.params["classes"] == ["jump"])
    with pytest.raises(ExperimentError, match=rf"1 of 2 trials failed \({jump.trial_id}: .*jump"):
        run_grid(spec, tmp_path / "out", workers=2, log=lambda _: None)
    rows = _rows(tmp_path / "out")
    assert [r["classes"] for r in rows] == ["dance"]
    assert not result_path(tmp_path / "out", jump.trial_id).exists()


def test_killed_grid_resumes_where_it_stopped(icdl_dir: Path, tmp_path: Path) -> None:
    spec_path = _write(tmp_path / "three.yaml", TINY.replace("[4, 8]", "[4, 8, 16]"))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "experiments.cli", "grid", str(spec_path), "--workers", "1",
           "--data", str(icdl_dir), "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while not list(out.glob("trials/*/result.json")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = len(list(out.glob("trials/*/result.json")))
    assert 1 <= finished < 3
    outcome = run_grid(load_grid_spec(spec_path, data=icdl_dir), out, workers=1, log=lambda _: None)
    assert (outcome.skipped, outcome.ran) == (finished, 3 - finished)
    assert len(_rows(out)) == 3


def _children(pid: int) -> set[int]:
    """The live child processes of ``pid`` (Linux /proc)."""
    try:
        return {int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()}
    except FileNotFoundError:
        return set()


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_a_killed_driver_takes_its_local_workers_with_it(icdl_dir: Path, tmp_path: Path) -> None:
    """A driver killed by a signal runs no clean-up; its spawned pool workers must still end, not compute on."""
    spec_path = _write(tmp_path / "three.yaml", TINY.replace("[4, 8]", "[4, 8, 16]"))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "experiments.cli", "grid", str(spec_path), "--workers", "1",
           "--data", str(icdl_dir), "--out", str(tmp_path / "out")]
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    workers: set[int] = set()
    while not workers and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
        workers = _children(proc.pid)
    assert workers, "the grid started no worker"
    time.sleep(1.0)  # the worker is past its start-up and inside a trial
    workers |= _children(proc.pid)
    proc.kill()  # the driver only, not its process group
    proc.wait()
    try:
        deadline = time.monotonic() + 60
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not [w for w in workers if _alive(w)]
    finally:
        for w in workers:
            if _alive(w):
                os.kill(w, signal.SIGKILL)
