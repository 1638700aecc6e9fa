"""The feedback-driven teaching loop (the paper's Fig. 1 closed loop, in simulation).

For each class of the curriculum: ask the demonstrator for one demonstration, update the learner,
have the simulated Pepper perform class-conditioned samples (all scored as commands, K replayed in
MuJoCo through the safety layer and scored as executed), judge every class learned so far, print one
progress line, and stop the class once its medium robustness has reached the target for
``consecutive`` demonstrations in a row and is near its best (or after ``max_demos``). A finished class
that slips below its best is rehearsed from the replay snapshot in the same step. A checkpoint follows every
demonstration; `resume_teach` continues an interrupted run to the very report an uninterrupted one
writes (only the ``timing`` section differs).
"""

from __future__ import annotations

import json
import logging
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from tqdm import tqdm

from experiments.progress import ProgressLog
from experiments.teach_config import TeachConfig
from experiments.teach_eval import Judge, evaluate_step, progress_line
from experiments.teach_sources import EVAL_TAG, DemoSource, derive_seed, make_source
from experiments.teach_state import (
    CHECKPOINT_DIR,
    LEARNER_DIR,
    ResumeError,
    TeachState,
    has_checkpoint,
    latest_step_dir,
    load_state,
    run_lock,
    save_checkpoint,
    sweep_run_folder,
)
from pepper_sim.atomic_io import write_json
from vae.data import normalize
from vae.strategies import Strategy, make_strategy

CONFIG_FILE = "teach_config.json"
SLACK = 0.03  # a class is done only within this of its best medium robustness, and rehearsed once it is further below
REHEARSAL_CHUNK, REHEARSAL_BUDGET = 10, 60  # rehearsal updates between re-judgements; most per class and demo
log = logging.getLogger(__name__)


def best_medium(rows: list[dict[str, Any]], label: str) -> float:
    """The highest medium robustness of ``label`` over curve ``rows`` (those that judged it)."""
    return max(r["robustness"][label]["medium"] for r in rows if label in r["robustness"])


def default_run_dir() -> Path:
    """``runs/<UTC timestamp>`` under the current folder."""
    return Path("runs") / datetime.now(UTC).strftime("%Y%m%d-%H%M%S")


def build_learner(cfg: TeachConfig, accept: Any) -> Strategy:
    """A fresh strategy of the configured kind (learner YAML settings, else the learner's defaults)."""
    configs: dict[str, Any] = {}
    if cfg.learner_config is not None:
        from experiments.config_io import load_learner_config

        configs = load_learner_config(cfg.learner_config)
    return make_strategy(cfg.strategy, configs.get("model"), configs.get("train"), configs.get("strategy"),
                         accept=accept, seed=cfg.seed)


class TeachSession:
    """One run: its config, demonstration source, judge, learner, simulator and state."""

    def __init__(self, cfg: TeachConfig, run_dir: Path, state: TeachState, learner: Path | None,
                 source: DemoSource | None = None) -> None:
        import torch

        from experiments.learner_eval import make_accept
        from pepper_sim.simulator import PepperSimulator

        self.started = time.perf_counter()
        torch.set_num_threads(cfg.threads)
        self.cfg, self.run_dir, self.state = cfg, run_dir, state
        self.resumed_at = state.step if learner is not None else None
        self.stages: dict[str, float] = {}  # wall-clock seconds per stage of this session (report's timing)
        self.source = source or make_source(cfg.data, cfg.seed, cfg.classes, cfg.reference_demos,
                                            cfg.heldout_demos, run_dir)
        log.info("judge: %s", self.source.describe())
        with self.timed("judge"):
            self.judge = Judge.from_motions(self.source.judge_motions(), self.source.describe(), cfg.retarget)
        self.evaluator = self.judge.evaluator(cfg.n_samples, derive_seed(cfg.seed, EVAL_TAG))
        self.learner = build_learner(cfg, None) if learner is None else Strategy.load(learner)
        # the replay filter: the judge's intervals at the learner's own accept level
        self.learner.accept = make_accept(self.judge.intervals, self.learner.strategy_cfg.accept_level)
        self.sim = PepperSimulator()

    @contextmanager
    def timed(self, stage: str) -> Iterator[None]:
        """Add the block's wall-clock time to ``stages[stage]``."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.stages[stage] = self.stages.get(stage, 0.0) + time.perf_counter() - start

    def teach(self, progress: bool) -> dict[str, Any]:
        """Present demonstrations until the curriculum is done, checkpointing after each; then write the outputs."""
        from experiments.teach_outputs import write_outputs

        cfg, state = self.cfg, self.state
        total = sum(f["demos"] for f in state.finished) + (len(cfg.classes) - len(state.finished)) * cfg.max_demos
        log.info("teach %s: classes %s, strategy %s, target %.2f medium for %d in a row, at most %d demos per class, "
                 "%d samples (%d executed, %s retargeting), seed %d%s", self.run_dir, ",".join(cfg.classes),
                 cfg.strategy, cfg.target, cfg.consecutive, cfg.max_demos, cfg.n_samples, cfg.n_executed,
                 cfg.retarget, cfg.seed, "" if self.resumed_at is None else f", resumed at step {self.resumed_at}")
        # A bar on a terminal; elsewhere a log line every few seconds with an estimate of the time left.
        tty = progress and sys.stderr.isatty()
        ticker = ProgressLog(len(state.curve), "demonstrations (at most)") if progress and not tty else None
        with tqdm(total=total, initial=len(state.curve), disable=not tty, unit="demo", leave=True,
                  dynamic_ncols=True) as bar:
            while state.class_index < len(cfg.classes):
                label = cfg.classes[state.class_index]
                row = self._present(label)
                bar.update(1)
                if tty:
                    tqdm.write(progress_line(row, cfg.target))
                elif progress:
                    log.info("%s", progress_line(row, cfg.target))
                if row["class_done"]:
                    bar.total -= cfg.max_demos - row["demos_seen"]
                    bar.refresh()
                if ticker is not None:
                    ticker.update(len(state.curve), bar.total)
        return write_outputs(self)

    def _present(self, label: str) -> dict[str, Any]:
        """One demonstration: update, evaluate, apply the stop rule, checkpoint; returns the curve row."""
        cfg, state = self.cfg, self.state
        with self.timed("demonstrate"):
            demo = self.source.demo(label, state.demos_seen)
        presented = [normalize(demo.sequence(0))]
        with self.timed("update"):
            losses = self.learner.observe(presented, label)
        state.step += 1
        state.demos_seen += 1
        row = evaluate_step(self, label, losses)
        rehearsed = self._rehearse(row, presented, label)
        before = {lab: row["robustness"][lab]["medium"] for lab in rehearsed}
        if rehearsed:
            row = evaluate_step(self, label, losses)
        row["rehearsed"] = {lab: {"updates": n, "medium_before": before[lab]} for lab, n in rehearsed.items()}
        medium = row["robustness"][label]["medium"]
        state.streak = state.streak + 1 if medium >= cfg.target else 0
        available = self.source.count(label)
        limit = cfg.max_demos if available is None else min(cfg.max_demos, available)
        near_best = medium >= best_medium([*state.curve, row], label) - SLACK
        done = (state.streak >= cfg.consecutive and near_best) or state.demos_seen >= limit
        row.update(class_done=done, retrained=None)  # retrained: the losses of a replay-after retraining
        if done:
            with self.timed("update"):
                retrain = self.learner.end_class(label)
            if retrain:
                row.update(evaluate_step(self, label, losses), class_done=True, retrained=retrain)
            state.finished.append({"class": label, "demos": state.demos_seen,
                                   "reached_target": state.streak >= cfg.consecutive})
            state.class_index += 1
            state.demos_seen = 0
            state.streak = 0
        state.curve.append(row)
        with self.timed("checkpoint"):
            save_checkpoint(self.run_dir, self.learner, state)
        return row

    def _rehearse(self, row: dict[str, Any], sequences: list[Any], label: str) -> dict[str, int]:
        """The loop's feedback on finished classes: while one's medium robustness is more than SLACK below
        its best so far, rehearse it beside the demonstration of ``label`` just presented (REHEARSAL_CHUNK updates,
        re-judged after each chunk), up to REHEARSAL_BUDGET updates per class; returns the updates spent per class."""
        best = {f["class"]: best_medium([*self.state.curve, row], f["class"]) for f in self.state.finished}
        robustness, spent = row["robustness"], {}
        for _ in range(REHEARSAL_BUDGET // REHEARSAL_CHUNK):
            slipping = [lab for lab, b in best.items() if robustness[lab]["medium"] < b - SLACK]
            with self.timed("update"):
                made = {lab: self.learner.rehearse(lab, REHEARSAL_CHUNK, sequences, label) for lab in slipping}
            if not any(made.values()):
                break
            for lab, n in made.items():
                spent[lab] = spent.get(lab, 0) + n
            with self.timed("judge_commands"):
                robustness = self.evaluator(self.learner)["robustness"]
        return {lab: n for lab, n in spent.items() if n}


def run_teach(cfg: TeachConfig, run_dir: str | Path, progress: bool = True) -> dict[str, Any]:
    """Start a new run in ``run_dir`` (must not hold one already) and teach the whole curriculum.

    Everything is validated before the folder is claimed, so bad settings leave nothing behind.
    """
    run_dir = Path(run_dir)
    if (run_dir / CONFIG_FILE).exists() or (run_dir / CHECKPOINT_DIR).exists():
        raise ResumeError(f"{run_dir}: already holds a teaching run; continue it with --resume {run_dir} "
                          "or choose another --out")
    if cfg.learner_config is not None:
        from experiments.config_io import load_learner_config

        load_learner_config(cfg.learner_config)
    source = make_source(cfg.data, cfg.seed, cfg.classes, cfg.reference_demos, cfg.heldout_demos, run_dir)
    with run_lock(run_dir):
        write_json(run_dir / CONFIG_FILE, cfg.to_dict())
        return TeachSession(cfg, run_dir, TeachState(), None, source).teach(progress)


def read_run_config(run_dir: Path) -> TeachConfig:
    """The settings a run was started with (RUN/teach_config.json)."""
    path = run_dir / CONFIG_FILE
    if not path.is_file():
        raise ResumeError(f"{path}: not found; {run_dir} is not a teaching run")
    try:
        return TeachConfig.from_dict(json.loads(path.read_text()), str(path))
    except json.JSONDecodeError as exc:
        raise ResumeError(f"{path}: not valid JSON ({exc})") from exc


def resume_teach(run_dir: str | Path, progress: bool = True) -> dict[str, Any]:
    """Continue an interrupted run from its latest checkpoint with the settings it was started with."""
    run_dir = Path(run_dir)
    cfg = read_run_config(run_dir)
    with run_lock(run_dir):
        sweep_run_folder(run_dir)
        if not has_checkpoint(run_dir):  # killed before its first complete checkpoint: start over
            return TeachSession(cfg, run_dir, TeachState(), None).teach(progress)
        step_dir = latest_step_dir(run_dir)
        return TeachSession(cfg, run_dir, load_state(step_dir), step_dir / LEARNER_DIR).teach(progress)
