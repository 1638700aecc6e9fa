"""`pepper-imitate benchmark` end to end: a tiny curriculum of real teaching runs, tables, resume, kill, bad input."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from evaluation.continual import continual_figures
from experiments.benchmark.plan import BenchmarkPlan
from experiments.benchmark.run import run_benchmark
from experiments.cli import main
from experiments.run.state import LEARNER_DIR, latest_step_dir
from tests.helpers.user_specs import MINE, spec_folder
from vae.strategies import Strategy

REPO = Path(__file__).resolve().parents[2]
TINY = ["--classes", "wave,fly", "--strategies", "exemplar-replay,joint", "--seeds", "0", "--orders", "2",
        "--max-demos", "2", "--consecutive", "1", "--judge-demos", "4,2", "--samples", "8", "-k", "2",
        "--exemplars", "1"]
PLAN = BenchmarkPlan(classes=("wave", "fly"), strategies=("exemplar-replay", "joint"), seeds=(0,), orders=2,
                     max_demos=2, consecutive=1, reference_demos=4, heldout_demos=2, n_samples=8, n_executed=2,
                     exemplars_per_class=1)
TIMED = ("wall_s", "peak_rss_mib", "run_dir")  # what differs between two runs of the same benchmark


def _untimed(doc: dict) -> tuple[dict, dict]:
    """Per run its figures, per strategy its table figures, without the timed ones."""
    runs = {r["trial_id"]: {k: v for k, v in r.items() if k not in TIMED} for r in doc["results"]}
    table = {s: {k: v for k, v in f.items() if k not in ("wall_s", "peak_rss_mib")}
             for s, f in doc["strategies"].items()}
    return runs, table


def _cut_runs(out: Path) -> list[Path]:
    """The trial folders of runs part way: a checkpoint and no result."""
    return [p.parents[2] for p in out.glob("trials/*/run/checkpoint/latest.json")
            if not (p.parents[2] / "result.json").exists()]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny benchmark run once through the CLI on a 2-worker local pool."""
    out = tmp_path_factory.mktemp("bench") / "out"
    assert main(["benchmark", *TINY, "--workers", "2", "--out", str(out)]) == 0
    return out


def test_every_run_is_tabulated_from_its_own_teaching_run(tiny: Path) -> None:
    doc = json.loads((tiny / "benchmark.json").read_text())
    assert doc["runs"] == 4 and doc["ran"] == 4 and doc["backend"] == "local"
    orders = {tuple(r["params"]["classes"]) for r in doc["results"]}
    assert orders == {("wave", "fly"), ("fly", "wave")}
    for result in doc["results"]:
        run = Path(result["run_dir"])
        report = json.loads((run / "report.json").read_text())
        assert result["accuracy_matrix"] == report["accuracy_matrix"]["robustness"]
        assert report["config"]["classes"] == result["params"]["classes"]
        matrix = [[float("nan") if v is None else v for v in row] for row in result["accuracy_matrix"]]
        assert {k: result[k] for k in ("average_accuracy", "forgetting", "backward_transfer")} == {
            k: v for k, v in continual_figures(matrix).items() if k != "final_average_accuracy"}
        for label, s in report["summary"]["classes"].items():
            assert result["per_class"][label]["demos"] == s["demos"] <= 2
            assert result["per_class"][label]["final_medium"] == s["robustness"]["medium"]
        learner = Strategy.load(latest_step_dir(run) / LEARNER_DIR)
        lengths = learner.learners[0].lengths
        # joint stores every presented demonstration, exemplar-replay the first of each class (float32 channels)
        frames = sum(sum(n) if result["params"]["strategy"] == "joint" else n[0] for n in lengths)
        assert result["memory_bytes"] == frames * learner.model_cfg.n_features * 4
        assert result["wall_s"] > 0 and result["peak_rss_mib"] > 0
    for strategy, f in doc["strategies"].items():
        mine = [r for r in doc["results"] if r["params"]["strategy"] == strategy]
        assert f["runs"] == 2
        assert f["final_average_accuracy"]["mean"] == pytest.approx(
            sum(r["final_average_accuracy"] for r in mine) / 2)
    md = (tiny / "benchmark.md").read_text()
    assert "| exemplar-replay | 2 |" in md and "| joint | 2 |" in md and " ± " in md
    page = (tiny / "benchmark.html").read_text()
    assert "<table>" in page and "plots/average_accuracy.png" in page
    for rel in doc["plots"].values():
        assert (tiny / rel).read_bytes()[:4] == b"\x89PNG"
    assert set(doc["plots"].values()) == {"plots/average_accuracy.png", "plots/accuracy_matrix_exemplar-replay.png",
                                          "plots/accuracy_matrix_joint.png"}


def test_a_rerun_runs_nothing_and_writes_the_same_tables(tiny: Path) -> None:
    before = json.loads((tiny / "benchmark.json").read_text())
    doc = run_benchmark(PLAN, tiny, workers=1, log=lambda _: None)
    assert doc["ran"] == 0 and doc["runs"] == 4
    assert doc["table"] == before["table"] and doc["results"] == before["results"]


def test_a_killed_benchmark_resumes_to_the_same_table(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "experiments.cli", "benchmark", *TINY, "--workers", "1", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 300
    # kill once a run is part way: it has a checkpoint and no result
    while time.monotonic() < deadline and proc.poll() is None and not _cut_runs(out):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "benchmark.json").exists()
    cut = _cut_runs(out)
    assert len(cut) == 1
    finished = len(list(out.glob("trials/*/result.json")))
    doc = run_benchmark(PLAN, out, workers=1, log=lambda _: None)
    assert doc["ran"] == 4 - finished
    assert _untimed(doc) == _untimed(json.loads((tiny / "benchmark.json").read_text()))
    resumed = json.loads((cut[0] / "run" / "report.json").read_text())
    assert resumed["timing"]["resumed_at_step"] is not None  # the cut-off run continued from its checkpoint


@pytest.mark.parametrize(("args", "message"), [
    (["--strategies", "naive,ewc"], "BenchmarkPlan.strategies: ('naive', 'ewc') is invalid"),
    (["--classes", "wave,nope"], "field 'classes': 'nope' is not a class of the shipped class specs"),
    (["--classes", "wave,fly", "--orders", "3"], "BenchmarkPlan.orders: 3 is invalid (exceeds the 2 orders"),
    (["--classes", "wave", "--orders", "1", "--max-demos", "1", "--consecutive", "2"],
     "RunConfig.consecutive: 2 is invalid"),
])
def test_bad_input_is_one_line_and_exit_2(args: list[str], message: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["benchmark", *args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "out").exists()


def test_the_default_curriculum_is_every_shipped_class_spec() -> None:
    from experiments.benchmark.plan import shipped_classes

    assert set(shipped_classes()) == {p.stem for p in (REPO / "pepper_sim" / "specs").glob("*.yaml")}


def test_the_ray_backend_gives_the_local_numbers(tiny: Path, tmp_path: Path) -> None:
    pytest.importorskip("ray")
    one = dataclasses.replace(PLAN, strategies=("exemplar-replay",))
    doc = run_benchmark(one, tmp_path / "ray_out", backend="ray", workers=2, log=lambda _: None)
    assert doc["ran"] == 2 and doc["backend"] == "ray"
    local = _untimed(json.loads((tiny / "benchmark.json").read_text()))[0]
    assert _untimed(doc)[0] == {tid: r for tid, r in local.items() if r["params"]["strategy"] == "exemplar-replay"}


def test_a_recorded_curriculum_defaults_to_the_files_classes(icdl_dir: Path, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["benchmark", "--data", str(icdl_dir), "--strategies", "naive", "--orders", "1", "--max-demos", "2",
                 "--consecutive", "1", "--samples", "8", "-k", "0", "--workers", "1", "--out", str(out)]) == 0
    doc = json.loads((out / "benchmark.json").read_text())
    assert doc["plan"]["classes"] == ["dance", "fly", "wave"] and doc["plan"]["data"] == str(icdl_dir.resolve())
    (result,) = doc["results"]
    assert result["data"] == str(icdl_dir.resolve()) and list(result["per_class"]) == ["dance", "fly", "wave"]
    assert all(c["executed_medium"] is None and 1 <= c["demos"] <= 2 for c in result["per_class"].values())
    capsys.readouterr()
    assert main(["benchmark", "--data", str(icdl_dir), "--classes", "dance,clap", "--out", str(tmp_path / "x")]) == 2
    assert f"'clap' is not a class of {icdl_dir.resolve()}" in capsys.readouterr().err


def test_a_benchmark_of_your_own_specs_stores_them_and_reruns_only_what_changed(tmp_path: Path,
                                                                                 capsys: pytest.CaptureFixture[str]
                                                                                 ) -> None:
    folder, out = spec_folder(tmp_path), tmp_path / "out"
    args = ["benchmark", "--specs", str(folder), "--classes", "mine,wave", "--strategies", "naive", "--orders", "1",
            "--max-demos", "2", "--consecutive", "1", "--judge-demos", "4,2", "--samples", "8", "-k", "2",
            "--workers", "1", "--out", str(out)]
    assert main(args) == 0
    doc = json.loads((out / "benchmark.json").read_text())
    assert doc["plan"]["specs"] == str(folder.resolve()) and doc["ran"] == 1
    (result,) = doc["results"]
    assert list(result["per_class"]) == ["mine", "wave"] and set(result["params"]["spec_digests"]) == {"mine"}
    run_cfg = json.loads((Path(result["run_dir"]) / "run_config.json").read_text())
    assert run_cfg["specs"] == str(folder.resolve()) and run_cfg["classes"] == ["mine", "wave"]
    assert main(args) == 0 and json.loads((out / "benchmark.json").read_text())["ran"] == 0  # resumed: nothing left
    spec_folder(tmp_path, MINE | {"description": "both arms up, edited"})
    assert main(args) == 0 and json.loads((out / "benchmark.json").read_text())["ran"] == 1  # an edited spec reruns
    capsys.readouterr()
    assert main(["benchmark", "--specs", str(folder), "--data", str(tmp_path), "--classes", "wave", "--out",
                 str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "BenchmarkPlan.specs" in err[0]
    assert main(["benchmark", "--specs", str(tmp_path / "none"), "--out", str(tmp_path / "y")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_the_default_curriculum_with_specs_adds_yours_after_the_shipped_ones(tmp_path: Path) -> None:
    from experiments.benchmark.plan import shipped_classes

    assert shipped_classes(spec_folder(tmp_path)) == (*shipped_classes(), "mine")
