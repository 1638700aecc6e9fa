"""Reproduce the paper's Table I and Fig. 4, 5, 6 on the real dataset, as mean +- std over seeds.

Each experiment of `experiments/configs/reproduce.yaml` varies one axis over the paper's final
setting; all of them run as one grid (`experiments.grid.run.run_trials`, so trials shared by two
experiments run once and an interrupted reproduction resumes). The seeds' learning curves are then
aggregated per experiment and axis value, and written under the output folder:

- ``reproduction.json``: every aggregated figure and curve (mean and population SD over seeds);
- ``table1.md``; ``fig4.png``, ``fig5.png``, ``fig6.png``;
- ``tradeoff.png``: robustness (medium) against diversity over sampling temperatures for class-specific and
  replay-continuous, with the real test demonstrations as a point (`experiments.reproduce.tradeoff`);
- ``paper_comparison.md``: our numbers beside the paper's, and the differences that stay;
- ``trials/``, ``results.csv``, ``results.json``: the underlying grid.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from evaluation.intervals import DEFAULT_LEVEL, LEVELS
from experiments.errors import ExperimentError
from experiments.grid.run import run_trials
from experiments.grid.spec import SECTIONS, GridSpec, Trial, read_yaml_mapping
from experiments.run.outputs import MILESTONES
from pepper_sim.files.atomic_io import write_json
from validation import REQUIRED, Rule, Validated, checked, choice, integer, optional

EXPERIMENTS = ("table1", "fig4_optimizer", "fig4_latent", "fig5", "fig6")
DEFAULT_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "reproduce.yaml"


def _values(value: Any) -> bool:
    return isinstance(value, tuple | list) and len(value) > 0


@dataclass(frozen=True)
class Experiment(Validated):
    """One of the paper's experiments: a single axis varied over fixed base settings."""

    error = ExperimentError

    # Which experiment; decides the table or figure it feeds.
    name: str = checked(REQUIRED, choice(*EXPERIMENTS))
    # The varied key (a grid-spec axis key, e.g. "train.batch_size").
    axis: str = checked(REQUIRED, Rule(lambda v: isinstance(v, str), "must be an axis key"))
    # The values the axis takes.
    values: tuple[Any, ...] = checked(REQUIRED, Rule(_values, "must be a non-empty list", tuple))
    # Settings shared by its trials (strategy, classes, config sections), as in a grid spec's `base`.
    base: Mapping[str, Any] = checked(None, Rule(lambda v: isinstance(v, dict), "must be a mapping"), factory=dict)


@dataclass(frozen=True)
class ReproduceConfig(Validated):
    """Which experiments to reproduce, judged at which level, on how many demonstrations."""

    error = ExperimentError

    # The experiments, in file order.
    experiments: tuple[Experiment, ...] = checked(REQUIRED, Rule(_values, "must name one or more experiments",
                                                                 tuple))
    # Robustness level of the tables (the figures show all three where the paper does).
    level: str = checked(DEFAULT_LEVEL, choice(*LEVELS))
    # Training demonstrations per class (None: all of the dataset's, 20 in ICDL 2022).
    demos: int | None = checked(None, optional(integer(1)))
    # Where the config came from (for error messages).
    source: str = "<memory>"

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the experiments, in file order."""
        return tuple(e.name for e in self.experiments)

    def spec(self, name: str, data: Path, seeds: int) -> GridSpec:
        """The grid spec of experiment `name`: its axis over its base, seeds 0..seeds-1."""
        exp = self.experiments[self.names.index(name)]
        base = dict(exp.base)
        if self.demos is not None:
            base["demos"] = self.demos
        return GridSpec(data=data, level=self.level, seeds=tuple(range(seeds)), base=base,
                        grid=({exp.axis: list(exp.values)},), source=f"{self.source}: experiments.{name}")


def load_reproduce_config(path: str | os.PathLike[str] | None = None, demos: int | None = None) -> ReproduceConfig:
    """Read a reproduce YAML (default: the shipped `configs/reproduce.yaml`); `demos` overrides its field."""
    path = Path(path) if path is not None else DEFAULT_CONFIG
    src = str(path)
    raw = read_yaml_mapping(path, "reproduce config", ("demos", "experiments", "level"))
    if not isinstance(raw.get("experiments"), dict):
        raise ExperimentError(f"{src}: field 'experiments': must be a mapping of experiment name -> {{base, grid}}")
    experiments = []
    for name, body in raw["experiments"].items():
        where = f"{src}: field 'experiments.{name}'"
        grid = body.get("grid") if isinstance(body, dict) else None
        if not isinstance(grid, dict) or len(grid) != 1 or set(body) - {"base", "grid"}:
            raise ExperimentError(f"{where}: must be a mapping with 'base' and a 'grid' of exactly one axis, got "
                                  f"{body!r}")
        (axis, values), = grid.items()
        experiments.append(Experiment.from_dict({"name": name, "base": dict(body.get("base") or {}), "axis": axis,
                                                 "values": values}, where))
    return ReproduceConfig.from_dict({"experiments": experiments, "level": raw.get("level", DEFAULT_LEVEL),
                                      "demos": demos if demos is not None else raw.get("demos"), "source": src}, src)


def reproduce(
    config: ReproduceConfig,
    data: Path,
    out: str | os.PathLike[str],
    *,
    seeds: int = 5,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run every experiment of `config` over `seeds` seeds on `data`; write the tables, figures and comparison."""
    from evaluation.report_page import write_report_page
    from experiments.reproduce.plots import CAPTIONS, plot_fig4, plot_fig5, plot_fig6, plot_tradeoff
    from experiments.reproduce.report import reproduction_page, write_paper_comparison, write_table1

    if seeds < 1:
        raise ExperimentError(f"seeds: {seeds} must be >= 1")
    out = Path(out).resolve()
    t0 = time.perf_counter()
    per_exp = {name: config.spec(name, data, seeds).trials() for name in config.names}
    union = list({t.trial_id: t for trials in per_exp.values() for t in trials}.values())
    outcome = run_trials(union, out, data=data, level=config.level, source=config.source, backend=backend,
                         workers=workers, address=address, log=log)
    experiments = {}
    for exp in config.experiments:
        experiments[exp.name] = aggregate_experiment(exp, per_exp[exp.name], outcome.results)
    summary = {
        "data": str(data),
        "seeds": seeds,
        "level": config.level,
        "demos": config.demos,
        "trials": len(union),
        "ran_now": outcome.ran,
        "wall_s": round(time.perf_counter() - t0, 3),
        "experiments": experiments,
    }
    runs = tradeoff_runs(per_exp, outcome.results)
    if runs:
        from experiments.reproduce.tradeoff import tradeoff
        from experiments.run.sources import first_demos, load_dataset

        summary["tradeoff"] = tradeoff(runs, first_demos(load_dataset(data), config.demos))
        plot_tradeoff(out / "tradeoff.png", summary["tradeoff"])
    write_json(out / "reproduction.json", summary)
    if "table1" in experiments:
        write_table1(out / "table1.md", experiments["table1"], config.level)
    if "fig4_optimizer" in experiments or "fig4_latent" in experiments:
        plot_fig4(out / "fig4.png", experiments.get("fig4_optimizer"), experiments.get("fig4_latent"), config.level)
    if "fig5" in experiments:
        plot_fig5(out / "fig5.png", experiments["fig5"])
    if "fig6" in experiments:
        plot_fig6(out / "fig6.png", experiments["fig6"], config.level)
    verdicts = write_paper_comparison(out / "paper_comparison.md", summary)
    figures = [(caption, f"{name}.png") for name, caption in CAPTIONS.items() if (out / f"{name}.png").is_file()]
    write_report_page(out, reproduction_page(out.name, summary, verdicts, figures))
    return summary


def tradeoff_runs(per_exp: dict[str, list[Trial]],
                  results: dict[str, dict[str, Any]]) -> dict[str, list[tuple[Trial, dict[str, Any]]]]:
    """The trials the trade-off curve samples: Fig. 5's class-specific VAEs and Fig. 6's replay-continuous runs."""
    runs = {"class-specific": [t for t in per_exp.get("fig5", []) if t.params["strategy"] == "class-specific"],
            "replay-continuous": [t for t in per_exp.get("fig6", []) if t.params["strategy"] == "replay-continuous"]}
    return {name: [(t, results[t.trial_id]) for t in trials] for name, trials in runs.items() if trials}


def aggregate_experiment(exp: Experiment, trials: list[Trial], results: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Per axis value: the seeds' checkpoint figures and learning curves, as mean and SD."""
    by_value: dict[str, list[dict[str, Any]]] = {}
    for trial in trials:
        by_value.setdefault(axis_label(exp, trial.params), []).append(results[trial.trial_id])
    return {
        "axis": exp.axis,
        "values": {label: aggregate_seeds(members) for label, members in by_value.items()},
    }


def axis_label(exp: Experiment, params: dict[str, Any]) -> str:
    """The text naming a trial's value of the experiment's axis (e.g. "5", "adam", "dance")."""
    section, _, name = exp.axis.partition(".")
    value = params[section].get(name, SECTIONS[section]().to_dict()[name]) if name else params[section]
    return "+".join(value) if isinstance(value, list) else str(value)


def aggregate_seeds(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean and SD over the seeds of one config: checkpoints S5-S20 and final per class, and the curves."""
    classes = results[0]["params"]["classes"]
    out: dict[str, Any] = {"seeds": sorted(r["params"]["seed"] for r in results),
                           "time_s": _stat([r["time_s"] for r in results]), "classes": {}}
    for label in classes:
        figs = [r["summary"]["per_class"][label] for r in results]
        points = {}
        for point in [*(f"S{k}" for k in MILESTONES), "final"]:
            present = [f[point] for f in figs if f[point] is not None]
            if not present:
                points[point] = None
                continue
            points[point] = {
                "robustness": {lv: _stat([p["robustness"][lv] for p in present if p["robustness"]]) for lv in LEVELS},
                "class_success": _stat([p["class_success"] for p in present]),
                "diversity": _stat([p["diversity"] for p in present]),
                "test_loss": _stat([p["test_loss"] for p in present]),
            }
        end = [int(row["step"]) for row in results[0]["curve"] if row["class"] == label]
        out["classes"][label] = {"points": points, "curve": _curve_stats([r["curve"] for r in results], label),
                                 "end": end[-1] if end else None}
    return out


def _curve_stats(curves: list[list[dict[str, Any]]], label: str) -> dict[str, Any]:
    """Mean/SD over seeds, row by row, of a class's robustness (3 levels) and test loss from when it is learned."""
    n = min(len(c) for c in curves)
    xs = [int(row["step"]) for row in curves[0][:n]]
    keep = [i for i in range(n) if label in curves[0][i]["robustness"]]
    stats: dict[str, Any] = {"x": [xs[i] for i in keep], "robustness": {}, "test_loss": {}}
    for lv in LEVELS:
        stats["robustness"][lv] = _series([[c[i]["robustness"][label][lv] for c in curves] for i in keep])
    stats["test_loss"] = _series([[c[i]["test_loss"].get(label) for c in curves] for i in keep])
    return stats


def _series(columns: list[list[float | None]]) -> dict[str, list[float | None]]:
    stats = [_stat(col) for col in columns]
    return {"mean": [None if s is None else s["mean"] for s in stats],
            "std": [None if s is None else s["std"] for s in stats]}


def _stat(values: list[float | None]) -> dict[str, float] | None:
    """{"mean", "std" (population SD), "n"} of the values that are not None; None when there are none."""
    vals = np.array([v for v in values if v is not None], dtype=float)
    if vals.size == 0:
        return None
    return {"mean": float(vals.mean()), "std": float(vals.std()), "n": int(vals.size)}
