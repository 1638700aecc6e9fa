"""The ``train`` run: task-incremental presentation of a dataset's training demos, evaluated after each.

Used by ``pepper-imitate train`` and by the grid search. Writes ``RUN/report.json`` (config, one curve row
per presented batch in `evaluation.forgetting`'s format, summary with forgetting and the accuracy matrix),
``RUN/checkpoint/`` and the plots ``RUN/learning_curves.png`` (and ``RUN/accuracy_matrix.png``).
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from evaluation.forgetting import accuracy_matrix, forgetting
from evaluation.intervals import Intervals
from evaluation.report_page import ReportPage, write_report_page
from experiments.learner_eval import LearnerEvaluator, make_accept, sequences_of
from pepper_sim.atomic_io import write_json
from pepper_sim.importers import load_motions
from pepper_sim.motion_file import MotionFileError, Motions
from vae.config import ModelConfig, StrategyConfig, TrainConfig
from vae.data import DemoStream
from vae.strategies import Strategy, make_strategy

MILESTONES = (5, 10, 15, 20)  # the paper's S5, S10, S15, S20


def load_dataset(path: str | os.PathLike[str]) -> Motions:
    """An ICDL 2022 folder or a motion file; it must have a ``split`` with train and test sequences."""
    motions = load_motions(path)
    if motions.split is None:
        raise MotionFileError(f"{path}: field 'split' is absent (train/test split needed)")
    return motions


def _batches(stream: DemoStream, size: int) -> list[tuple[str, list[np.ndarray]]]:
    """Consecutive demos of one class grouped into presented batches of at most ``size``."""
    out: list[tuple[str, list[np.ndarray]]] = []
    for demo in stream:
        if out and out[-1][0] == demo.label and len(out[-1][1]) < size:
            out[-1][1].append(demo.sequence)
        else:
            out.append((demo.label, [demo.sequence]))
    return out


def _nan_to_none(matrix: np.ndarray) -> list[list[float | None]]:
    return [[None if np.isnan(v) else float(v) for v in row] for row in matrix]


def summarize(curve: list[dict[str, Any]], classes: list[str], real: dict[str, Any] | None = None) -> dict[str, Any]:
    """Final metrics per class, medium robustness at S5..S20, forgetting, the accuracy matrix and (``real``) what the
    real test demonstrations score on the same metrics."""
    last = curve[-1]
    milestones = {}
    for label in classes:
        seen = {r["demos_seen"]: r for r in curve if r["class"] == label}  # last row at each count
        milestones[label] = {f"S{k}": seen[k]["robustness"][label]["medium"] for k in MILESTONES if k in seen}
    return {
        "final": {label: {"robustness": last["robustness"][label], "diversity": last["diversity"][label],
                          "coverage": last["coverage"][label], "top_share": last["top_share"][label],
                          "novelty": last["novelty"][label], "class_success": last["class_success"].get(label),
                          "test_loss": last["test_loss"].get(label)} for label in classes},
        "real_test_demos": real or {},
        "medium_at": milestones,
        "forgetting": forgetting(curve, classes),
        "accuracy_matrix": _nan_to_none(accuracy_matrix(curve, classes)),
    }


def run_training(data: Motions, strategy: str, *, model_cfg: ModelConfig | None = None,
                 train_cfg: TrainConfig | None = None, strategy_cfg: StrategyConfig | None = None,
                 classes: list[str] | None = None, seed: int = 0, out: str | os.PathLike[str] | None = None,
                 n_samples: int = 100, plots: bool = True) -> dict[str, Any]:
    """Train ``strategy`` on ``data``'s train split class by class; evaluate on its test split after each batch.

    Returns the report (also written to ``out/report.json`` with the checkpoint and plots when ``out``).
    """
    start = time.perf_counter()
    train, test = data.where(split="train"), data.where(split="test")
    classes = list(classes) if classes else train.classes
    intervals = Intervals.fit(train.angles_deg, train.lengths, train.labels)
    strategy_cfg = strategy_cfg or StrategyConfig()
    learner: Strategy = make_strategy(strategy, model_cfg, train_cfg, strategy_cfg,
                                      accept=make_accept(intervals, strategy_cfg.accept_level), seed=seed)
    evaluate = LearnerEvaluator(intervals, train, test, n_samples=n_samples, seed=seed)
    stream = DemoStream(sequences_of(train), list(train.labels), seed=seed, class_order=classes)
    batches = _batches(stream, learner.train_cfg.batch_size)
    curve: list[dict[str, Any]] = []
    seen: dict[str, int] = {}
    train_s = eval_s = 0.0
    for i, (label, seqs) in enumerate(batches):
        t0 = time.perf_counter()
        terms = learner.observe(seqs, label)
        if i + 1 == len(batches) or batches[i + 1][0] != label:
            terms = learner.end_class(label) or terms
        t1 = time.perf_counter()
        seen[label] = seen.get(label, 0) + len(seqs)
        row = {"class": label, "demos_seen": seen[label], "step": sum(seen.values())}
        row.update(evaluate(learner))
        row.update({"train_rc": terms["rc"], "train_kl": terms["kl"]})
        curve.append(row)
        train_s += t1 - t0
        eval_s += time.perf_counter() - t1
    report = {
        "strategy": strategy,
        "seed": seed,
        "data": data.source,
        "classes": classes,
        "config": {"model": learner.model_cfg.to_dict(), "train": learner.train_cfg.to_dict(),
                   "strategy": learner.strategy_cfg.to_dict()},
        "curve": curve,
        "summary": summarize(curve, classes, evaluate.real),
        "timing": {"train_s": train_s, "eval_s": eval_s, "wall_s": time.perf_counter() - start},
    }
    if out is not None:
        write_outputs(Path(out), report, learner, plots)
    return report


def summary_table(report: dict[str, Any]) -> str:
    """Markdown table per class: medium robustness at S5..S20, then the final figures (real test demos in brackets)."""
    summary, real = report["summary"], report["summary"].get("real_test_demos") or {}
    lines = ["| class | S5 | S10 | S15 | S20 | final m | diversity | coverage (top share) | novelty (real) | "
             "class success | forgetting |", "|---|" + "---:|" * 10]
    for label in report["classes"]:
        at, final = summary["medium_at"][label], summary["final"][label]
        cells = " | ".join(f"{at[k]:.2f}" if k in at else "-" for k in ("S5", "S10", "S15", "S20"))
        novelty = f"{final['novelty']:.1f}" + (f" ({real[label]['novelty']:.1f})" if label in real else "")
        success = "-" if final["class_success"] is None else f"{final['class_success']:.2f}"
        lines.append(f"| {label} | {cells} | {final['robustness']['medium']:.2f} | {final['diversity']:.2f} | "
                     f"{final['coverage']} ({100 * final['top_share']:.0f} %) | {novelty} | {success} | "
                     f"{summary['forgetting'].get(label, 0.0):.2f} |")
    return "\n".join(lines)


def write_outputs(out: Path, report: dict[str, Any], learner: Strategy, plots: bool) -> None:
    """report.json, checkpoint/, report.html and (optionally) the learning-curve and accuracy-matrix plots."""
    learner.save(out / "checkpoint")
    images = []
    if plots:
        from evaluation.plots import plot_accuracy_matrix, plot_learning_curves

        title = f"{report['strategy']} (seed {report['seed']})"
        plot_learning_curves(report["curve"], out / "learning_curves.png", title=title)
        images.append(("learning curves", "learning_curves.png"))
        if len(report["classes"]) > 1:
            matrix = np.array(report["summary"]["accuracy_matrix"], dtype=float)
            plot_accuracy_matrix(matrix, report["classes"], out / "accuracy_matrix.png")
            images.append(("accuracy matrix", "accuracy_matrix.png"))
    write_json(out / "report.json", report)
    hints = [h for h in (report["curve"][-1].get("hint") or {}).values() if h] if report["curve"] else []
    settings = {k: v for k, v in report.items() if k not in ("curve", "summary", "timing")}
    write_report_page(out, ReportPage(
        title=f"Training run {out.name}: {report['strategy']}, seed {report['seed']}",
        notes="Medium robustness after the k-th demonstration of each class (S_k), then the figures after the "
              "whole run; novelty in brackets: the real test demonstrations' own.",
        tables=[("Summary per class", summary_table(report))], images=images, hints=hints, settings=settings))
