"""Console and logging: --version, -v/-q, a settings header and progress that stays in a log file."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from experiments.cli import main

REPO = Path(__file__).resolve().parents[2]


def test_version_is_printed(capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.startswith("pepper-imitate 0.")


def test_teach_logs_a_header_and_progress_when_not_on_a_terminal(icdl_dir: Path, tmp_path: Path) -> None:
    args = [sys.executable, "-m", "experiments.cli", "teach", "--data", str(icdl_dir), "--classes", "fly",
            "--max-demos", "2", "--samples", "8", "-k", "1", "--no-video", "--seed", "3", "--out", str(tmp_path / "r")]
    proc = subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    log = proc.stderr.splitlines()
    header = [line for line in log if "INFO experiments.run.session: teach " in line]
    assert len(header) == 1 and "classes fly" in header[0] and "seed 3" in header[0]
    assert sum(" fly      demo " in line for line in log) == 2  # one line per demonstration
    assert any("progress: 2/2 demonstrations" in line and "left" in line for line in log)
    assert "| class |" in proc.stdout  # the result table stays on stdout
    # other libraries' information (OpenGL's "No OpenGL_accelerate module loaded", ...) stays out by default
    assert "OpenGL" not in proc.stderr
    info = [line for line in log if re.match(r"\d\d:\d\d:\d\d (DEBUG|INFO) ", line)]
    assert info and all(re.search(r" INFO (experiments|pepper_sim|vae|evaluation)\.", line) for line in info), info


def test_quiet_log_keeps_only_warnings_and_verbose_adds_debug(icdl_dir: Path, tmp_path: Path) -> None:
    run = [sys.executable, "-m", "experiments.cli"]
    teach = ["teach", "--data", str(icdl_dir), "--classes", "fly", "--max-demos", "1", "--consecutive", "1",
             "--samples", "8", "-k", "1", "--no-video"]
    quiet = subprocess.run([*run, "-q", *teach, "--out", str(tmp_path / "q")], cwd=REPO, capture_output=True,
                           text=True, timeout=300)
    assert quiet.returncode == 0 and " INFO " not in quiet.stderr, quiet.stderr
    loud = subprocess.run([*run, "-v", *teach, "--out", str(tmp_path / "v")], cwd=REPO, capture_output=True,
                          text=True, timeout=300)
    assert loud.returncode == 0 and " INFO experiments.run.session: teach " in loud.stderr
    assert "DEBUG experiments.run.state: checkpoint " in loud.stderr
    settings = next(line for line in loud.stderr.splitlines() if "resolved settings: " in line)
    resolved = json.loads(settings.split("resolved settings: ", 1)[1])
    assert resolved["run"]["max_demos"] == 1 and resolved["learner"]["train"]["lr"] > 0  # every learner field
