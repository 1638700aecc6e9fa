"""The session loop of `teach` and `train` (the paper's Fig. 1 closed loop, in simulation).

For each class of the curriculum: ask the source for the next demonstrations (the learner's batch
size), update the learner, judge every class learned so far on one draw of seeded samples (all scored
as commands; in a teaching run the first K samples of the taught class and of one finished class in
turn replayed in MuJoCo through the safety layer and scored as executed, and their held-out demos
reconstructed, the other classes' figures carried from the step that measured them, ``measured_at``;
the curriculum's last step measures every class; a training run measures every class every step), and end
the class by the run's protocol:

- ``teach``: once its medium robustness has reached the target for ``consecutive`` demonstrations in a
  row, its samples' diversity is at least ``min_diversity`` and it is near its best (a best reached at a
  diversity below ``min_diversity`` does not count) and, by the default ``generalize`` stop rule, the samples
  are centred on the person's held-out demonstrations (`evaluation.generalization`) (or after
  ``max_demos``); each demonstration's log
  line says which of these conditions is missing; a finished class that slips below its best is rehearsed
  from the replay snapshot in the same step;
- ``train``: after its last training demonstration (the paper's learning-curve protocol).

A checkpoint follows every step; `resume_run` continues an interrupted run to the very report an
uninterrupted one writes (only the ``timing`` section differs).
"""

from __future__ import annotations

import importlib
import json
import logging
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from evaluation.generalization import CENTRE_SHARE
from experiments.errors import ExperimentError
from experiments.run.channels import FLAG_CHANNELS, Channels
from experiments.run.config import RunConfig
from experiments.run.judge import (
    Judge,
    carry_measured,
    executed_turn,
    judge_step,
    make_accept,
    measure_rest,
    progress_line,
)
from experiments.run.outputs import build_report, learner_settings, write_outputs, write_plots
from experiments.run.progress import BAR_FORMAT, ProgressLog, likely_left
from experiments.run.sources import JUDGE_FILE, DemoSource, make_source
from experiments.run.state import (
    CHECKPOINT_DIR,
    CONFIG_FILE,
    LEARNER_DIR,
    RunState,
    load_state,
    read_run_config,
    refuse_links,
    repair_pointer,
    resume_point,
    run_lock,
    save_checkpoint,
    sweep_run_folder,
)
from pepper_sim.files.atomic_io import write_json
from vae.config import resolve
from vae.strategies import Strategy, make_strategy

SLACK = 0.03  # a class is done only within this of its best medium robustness, and rehearsed once it is further below
REHEARSAL_CHUNK, REHEARSAL_BUDGET = 10, 60  # rehearsal updates between re-judgements; most per demonstration
# How a frontal run's learner fits each demo's phase (`vae.config.ModelConfig.phase_fit`): net of its amplitude and
# offset (measured in vae/README.md).
FRONTAL_PHASE_FIT = "affine"
# ... and how far its samples' mean poses vary (`vae.config.ModelConfig.pose_spread`; measured in vae/README.md).
FRONTAL_POSE_SPREAD = 0.7
log = logging.getLogger(__name__)


def best_medium(rows: list[dict[str, Any]], label: str, min_diversity: float = 0.0) -> float:
    """The highest medium robustness of ``label`` over curve ``rows`` (those that judged it) whose samples' diversity
    was at least ``min_diversity``: a best of samples collapsed onto one motion sets no bar (-inf when none)."""
    return max((r["robustness"][label]["medium"] for r in rows
                if label in r["robustness"] and r["diversity"][label] >= min_diversity), default=float("-inf"))


def generalizes(balance: dict[str, Any] | None, cfg: RunConfig) -> bool:
    """The ``generalize`` stop rule's condition: the samples' held-out balance (`evaluation.generalization`; None: no
    held-out demonstrations) is at least CENTRE_SHARE; always true under the paper's rule."""
    return cfg.stop_rule != "generalize" or balance is None or balance["share"] >= CENTRE_SHARE


def missing_conditions(medium: float, streak: int, diversity: float, best: float, cfg: RunConfig,
                       balance: dict[str, Any] | None = None) -> list[str]:
    """What keeps a class of a teaching run from ending, in words (empty: it ends); ``balance``: its samples'
    held-out balance (`evaluation.generalization.heldout_balance`), judged by the ``generalize`` stop rule."""
    missing = []
    if medium < cfg.target:
        missing.append(f"target: medium {medium:.2f} < {cfg.target:.2f}")
    elif streak < cfg.consecutive:
        missing.append(f"target: {streak} of {cfg.consecutive} in a row")
    if diversity < cfg.min_diversity:
        missing.append(f"diversity {diversity:.2f} < {cfg.min_diversity:.2f}")
    if medium < best - SLACK:
        missing.append(f"near its best: medium {medium:.2f} < best {best:.2f} - {SLACK:.2f}")
    if not generalizes(balance, cfg):
        missing.append(f"generalization: samples off-centre in {balance['feature']} ({balance['share']:.2f} of the "
                       f"held-out demos on one side < {CENTRE_SHARE:.2f})")
    return missing


def default_run_dir() -> Path:
    """``runs/<UTC timestamp>`` under the current folder."""
    return Path("runs") / datetime.now(UTC).strftime("%Y%m%d-%H%M%S")


def learner_configs(cfg: RunConfig, channels: Channels | None = None) -> dict[str, Any]:
    """The run's learner sections; with ``channels`` that have flags, the model also learns the flag channels
    (`experiments.run.channels`); with frontal ones (the synthetic demonstrator's), it fits each demo's phase by
    `FRONTAL_PHASE_FIT` and spreads the samples' mean poses by `FRONTAL_POSE_SPREAD` unless the run's learner
    settings name a ``phase_fit`` or a ``pose_spread``."""
    configs = cfg.learner_configs()
    if channels is not None and channels.flags:
        configs["model"] = replace(configs["model"], n_features=channels.width, flag_channels=FLAG_CHANNELS)
    named = cfg.learner.get("model") or {}
    if channels is not None and channels.representation == "frontal":
        frontal = {"phase_fit": FRONTAL_PHASE_FIT, "pose_spread": FRONTAL_POSE_SPREAD}
        configs["model"] = replace(configs["model"], **{k: v for k, v in frontal.items() if k not in named})
    return configs


def build_learner(cfg: RunConfig, channels: Channels | None = None) -> Strategy:
    """A fresh strategy of the configured kind and learner settings (`learner_configs`)."""
    configs = learner_configs(cfg, channels)
    return make_strategy(cfg.strategy, configs["model"], configs["train"], configs["replay"], seed=cfg.seed)


class Session:
    """One run: its config, demonstration source, judge, learner, simulator and state."""

    def __init__(self, cfg: RunConfig, run_dir: Path, state: RunState, learner: Path | None,
                 source: DemoSource | None = None) -> None:
        import torch

        from pepper_sim.sim.simulator import PepperSimulator

        self.started = time.perf_counter()
        torch.set_num_threads(cfg.threads)
        self.cfg, self.run_dir, self.state = cfg, run_dir, state
        self.resumed_at = state.step if learner is not None else None
        self.stages: dict[str, float] = {}  # wall-clock seconds per stage of this session (report's timing)
        self.source = source or make_source(cfg, run_dir)
        described = self.source.describe()
        log.info("judge: %s", described)
        with self.timed("judge"):
            self.judge = Judge.from_motions(self.source.judge_motions(), described, cfg.retarget, cfg.flag_channels,
                                            cfg.floored)
        self.evaluator = self.judge.evaluator(cfg.n_samples, cfg.eval_seed, cfg.temperature, cfg.balance_centres)
        self.learner = build_learner(cfg, self.judge.channels) if learner is None else Strategy.load(learner)
        if learner is not None:
            check_agreement(cfg, state, self.learner, run_dir / CONFIG_FILE, learner, self.judge.channels)
        # the replay filter: the judge's intervals at the learner's own accept level
        self.learner.accept = make_accept(self.judge, self.learner.strategy_cfg.accept_level)
        settings = {"run": cfg.to_dict(), "learner": learner_settings(self.learner)}
        log.debug("resolved settings: %s", json.dumps(settings))
        self.sim = PepperSimulator()
        if cfg.plots:  # matplotlib loads beside the loop (half a second), ready for the plots at the end
            threading.Thread(target=importlib.import_module, args=("evaluation.plots",), daemon=True).start()

    @contextmanager
    def timed(self, stage: str) -> Iterator[None]:
        """Add the block's wall-clock time to ``stages[stage]``."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.stages[stage] = self.stages.get(stage, 0.0) + time.perf_counter() - start

    def limit(self, label: str) -> int:
        """The most demonstrations of ``label`` this run presents."""
        available = self.source.count(label)
        if self.cfg.protocol == "train":
            assert available is not None  # train runs have recorded data (RunConfig checks it)
            return available
        return self.cfg.max_demos if available is None else min(self.cfg.max_demos, available)

    def run(self, progress: bool) -> dict[str, Any]:
        """Present demonstrations until the curriculum is done, checkpointing after each step; write the outputs."""
        from tqdm import tqdm

        cfg, state = self.cfg, self.state
        total = sum(f["demos"] for f in state.finished) + sum(self.limit(c) for c in cfg.classes[state.class_index:])
        log.info("%s %s: classes %s, strategy %s, %s, %d samples (%d executed, %s retargeting), seed %d%s",
                 cfg.protocol, self.run_dir, ",".join(cfg.classes), cfg.strategy, self._rule(), cfg.n_samples,
                 cfg.n_executed, cfg.retarget, cfg.seed,
                 "" if self.resumed_at is None else f", resumed at step {self.resumed_at}")
        # A bar on a terminal; elsewhere a log line every few seconds; both with an estimate of the time left.
        tty = progress and sys.stderr.isatty()
        ticker = ProgressLog("demonstrations") if progress else None
        target = None if cfg.protocol == "train" else cfg.target  # what the progress lines show beside the class
        with tqdm(total=total, initial=state.step, disable=not tty, unit="demo", leave=True, dynamic_ncols=True,
                  bar_format=BAR_FORMAT) as bar:
            while state.class_index < len(cfg.classes):
                label = cfg.classes[state.class_index]
                row = self._step(label)
                bar.update(row["presented"])
                if tty:
                    tqdm.write(progress_line(row, target))
                elif progress:
                    log.info("%s", progress_line(row, target))
                if row["class_done"]:
                    bar.total -= self.limit(label) - row["demos_seen"]
                    bar.refresh()
                if ticker is not None:
                    bound = cfg.protocol == "teach"  # a teaching run's total counts every class's most
                    likely = self._likely_left() if bound else None
                    if tty:
                        bar.set_postfix_str(ticker.estimator.text(state.step, bar.total, bound, likely))
                    else:
                        ticker.update(state.step, bar.total, bound, likely)
        return self._finish()

    def _likely_left(self) -> int | None:
        """Demonstrations the run will likely still present (`likely_left`)."""
        state, classes = self.state, self.cfg.classes[self.state.class_index:]
        return likely_left([f["demos"] for f in state.finished], state.demos_seen, [self.limit(c) for c in classes])

    def _rule(self) -> str:
        cfg = self.cfg
        if cfg.protocol == "train":
            return "every training demonstration"
        covered = f", held-out balance >= {CENTRE_SHARE}" if cfg.stop_rule == "generalize" else ""
        return (f"target {cfg.target:.2f} medium for {cfg.consecutive} in a row at diversity >= "
                f"{cfg.min_diversity:.2f}{covered}, at most {cfg.max_demos} demos per class")

    def _judge(self, label: str, losses: dict[str, float], presented: int, every: bool = False) -> dict[str, Any]:
        """The step's curve row: every class judged as commands. Executed in MuJoCo and reconstructed from its
        held-out demos: in a teaching run the taught class and one finished class in turn (`executed_turn`; the
        others' figures carried, ``measured_at``), else (or ``every``) every class."""
        state = self.state
        row: dict[str, Any] = {"step": state.step, "class": label, "demos_seen": state.demos_seen,
                               "presented": presented}
        finished = [f["class"] for f in state.finished]
        chosen = None  # a training run: every class
        if self.cfg.protocol == "teach":
            chosen = list(self.learner.classes) if every else executed_turn(label, finished, len(state.curve))
        with self.timed("evaluate"):
            row.update(judge_step(self.judge, self.evaluator, self.learner, self.cfg.n_executed, self.cfg.retarget,
                                  self.sim, state.motors, chosen))
        if chosen is not None:
            carry_measured(row, state.curve[-1] if state.curve else None, chosen)
        row.update(train_rc=losses["rc"], train_kl=losses["kl"], train_total=losses["total"])
        return row

    def _step(self, label: str) -> dict[str, Any]:
        """One step: present the next demonstrations, update, judge, apply the protocol, checkpoint; returns the
        curve row."""
        cfg, state = self.cfg, self.state
        limit = self.limit(label)
        count = min(self.learner.train_cfg.batch_size, limit - state.demos_seen)
        with self.timed("demonstrate"):
            presented = [self.judge.channels.encode(self.source.demo(label, state.demos_seen + i), 0)
                         for i in range(count)]
        with self.timed("update"):
            losses = self.learner.observe(presented, label)
        state.step += count
        state.demos_seen += count
        row = self._judge(label, losses, count)
        if cfg.protocol == "teach":
            rehearsed = self._rehearse(row, presented, label)
            before = {lab: row["robustness"][lab]["medium"] for lab in rehearsed}
            if rehearsed:
                row = self._judge(label, losses, count)
            row["rehearsed"] = {lab: {"updates": n, "medium_before": before[lab]} for lab, n in rehearsed.items()}
            medium = row["robustness"][label]["medium"]
            state.streak = state.streak + 1 if medium >= cfg.target else 0
            best = best_medium([*state.curve, row], label, cfg.min_diversity)
            balance = row["heldout_balance"].get(label)
            missing = missing_conditions(medium, state.streak, row["diversity"][label], best, cfg, balance)
            reached: bool | None = (state.streak >= cfg.consecutive and row["diversity"][label] >= cfg.min_diversity
                                    and generalizes(balance, cfg))
            done = not missing or state.demos_seen >= limit
            row["missing"] = missing
        else:
            row["rehearsed"] = {}
            done, reached = state.demos_seen >= limit, None
        row.update(class_done=done, retrained=None)  # retrained: the losses of a replay-after retraining
        if done:
            with self.timed("update"):
                retrain = self.learner.end_class(label)
            if retrain:
                row.update(self._judge(label, losses, count, every=True), class_done=True, retrained=retrain)
            elif state.class_index + 1 == len(cfg.classes):  # the report's row: every class as the final model is
                with self.timed("evaluate"):
                    measure_rest(self.judge, self.evaluator, self.learner, row, cfg.n_executed, cfg.retarget,
                                 self.sim, state.motors)
            state.finished.append({"class": label, "demos": state.demos_seen, "reached_target": reached})
            state.class_index += 1
            state.demos_seen = 0
            state.streak = 0
        state.curve.append(row)
        if done or cfg.checkpoints == "step":
            with self.timed("checkpoint"):
                save_checkpoint(self.run_dir, self.learner, state)
        return row

    def _rehearse(self, row: dict[str, Any], sequences: list[Any], label: str) -> dict[str, int]:
        """The loop's feedback on finished classes: while one's medium robustness is more than SLACK below
        its best so far, rehearse it beside the demonstrations of ``label`` just presented, all slipping classes in
        the same updates (REHEARSAL_CHUNK updates, re-judged after each chunk), up to REHEARSAL_BUDGET updates per
        step; returns the updates spent per class."""
        best = {f["class"]: best_medium([*self.state.curve, row], f["class"], self.cfg.min_diversity)
                for f in self.state.finished}
        robustness, spent = row["robustness"], {}
        for _ in range(REHEARSAL_BUDGET // REHEARSAL_CHUNK):
            slipping = [lab for lab, b in best.items() if robustness[lab]["medium"] < b - SLACK]
            if not slipping:
                break
            with self.timed("update"):
                made = self.learner.rehearse(slipping, REHEARSAL_CHUNK, sequences, label)
            if not made:
                break
            for lab in slipping:
                spent[lab] = spent.get(lab, 0) + made
            with self.timed("evaluate"):
                robustness = self.evaluator.robustness(self.learner)
        return {lab: n for lab, n in spent.items() if n}

    def _finish(self) -> dict[str, Any]:
        """Videos, plots, report.json, summary.md and report.html of the finished curriculum; returns the report.

        The plots are drawn after the videos, not beside them: the video writer forks its encoder, and a fork while
        another thread runs OpenBLAS hangs in OpenBLAS's fork handler (seen on a 12-class run)."""
        cfg = self.cfg
        videos = {}
        if cfg.videos:
            from experiments.run.video import write_class_videos

            with self.timed("videos"):
                videos = write_class_videos(self.run_dir, cfg, self.learner, self.source, self.judge, self.sim,
                                            self.state.motors)
        if cfg.plots:
            with self.timed("plots"):
                write_plots(self.run_dir, cfg, self.state.curve)
        timing = {"wall_s": round(time.perf_counter() - self.started, 3), "resumed_at_step": self.resumed_at,
                  "stages_s": {k: round(v, 3) for k, v in self.stages.items()}}
        report = build_report(cfg, self.learner, self.judge.describe(), self.state, self.evaluator.real, videos,
                              timing)
        write_outputs(self.run_dir, report)
        return report


def check_agreement(cfg: RunConfig, state: RunState, learner: Strategy, config_path: Path, learner_path: Path,
                    channels: Channels | None = None) -> None:
    """run_config.json is the source of truth: a checkpoint whose learner or state disagrees with it (with the
    judge's ``channels``, as `build_learner` built it) is refused.

    A learner field added after the run was started (its class's ``introduced``) keeps the checkpoint's value
    unless run_config.json sets it."""
    configs = learner_configs(cfg, channels)
    saved = {"model": learner.model_cfg, "train": learner.train_cfg, "replay": learner.strategy_cfg}
    for name, config in configs.items():
        given = cfg.learner.get(name) or {}
        configs[name] = replace(config, **{f: getattr(saved[name], f) for f in config.introduced if f not in given})
    expected = (cfg.strategy, cfg.seed, *resolve(cfg.strategy, *configs.values()))
    stored = (learner.name, learner.seed, *saved.values())
    names = ("strategy", "seed", "model", "train", "replay")
    for name, want, got in zip(names, expected, stored, strict=True):
        if want != got:
            raise ExperimentError(f"{config_path}: field '{name}' disagrees with the checkpoint {learner_path} "
                                  "(edited, or a learner of another run); restore it or start a new run")
    finished = [f["class"] for f in state.finished]
    if finished != list(cfg.classes[:len(finished)]) or not set(learner.classes) <= set(cfg.classes):
        raise ExperimentError(f"{config_path}: field 'classes' {list(cfg.classes)} disagrees with the checkpoint "
                              f"(finished {finished}, learned {list(learner.classes)})")


def start_run(cfg: RunConfig, run_dir: str | Path, progress: bool = True,
              source: DemoSource | None = None) -> dict[str, Any]:
    """Start a new run in ``run_dir`` (must not hold one already) and run the whole curriculum.

    The settings and the data are validated before the folder is claimed, so bad ones leave nothing behind. The
    folder is claimed atomically: the lock is taken first, then the folder is checked and written; its
    run_config.json is written once the judge is built, so a start that fails leaves nothing that blocks a restart.
    """
    run_dir = Path(run_dir)
    source = source or make_source(cfg, run_dir)
    with run_lock(run_dir):
        if (run_dir / CONFIG_FILE).exists() or (run_dir / CHECKPOINT_DIR).exists():
            raise ExperimentError(f"{run_dir}: already holds a run; continue it with --resume {run_dir} "
                                  "or choose another --out")
        refuse_links(run_dir)
        (run_dir / JUDGE_FILE).unlink(missing_ok=True)  # left by a start that failed: no run_config.json names it
        session = Session(cfg, run_dir, RunState(), None, source)
        write_json(run_dir / CONFIG_FILE, cfg.to_dict())
        return session.run(progress)


def resume_run(run_dir: str | Path, progress: bool = True) -> dict[str, Any]:
    """Continue an interrupted run from its latest complete checkpoint with the settings it was started with.

    The config, the pointer and the state are validated before anything is swept; only temporaries and steps
    older than the one resumed from are removed (`experiments.run.state.sweep_run_folder`)."""
    run_dir = Path(run_dir)
    cfg = read_run_config(run_dir)
    with run_lock(run_dir):
        refuse_links(run_dir)
        step_dir = resume_point(run_dir)
        state = None if step_dir is None else load_state(step_dir)
        sweep_run_folder(run_dir, step_dir)
        if step_dir is None:  # killed before its first complete checkpoint: start over
            return Session(cfg, run_dir, RunState(), None).run(progress)
        repair_pointer(run_dir, step_dir)  # the same pointer again, or the step resume_point fell back to
        return Session(cfg, run_dir, state, step_dir / LEARNER_DIR).run(progress)
