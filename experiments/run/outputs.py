"""What a finished run leaves in its folder: report.json, summary.md, report.html, plots, videos.

One format for teaching and training runs. ``report.json`` holds the config, the learner's settings,
the judge, every curve row, the per-class summary (S5..S20, the final figures, forgetting), the
accuracy matrix, the extremes of every command that reached the simulated motors and the videos.
Everything in it is a function of the config and the seed except the ``timing`` section (wall-clock
seconds and how often the run was resumed), the only part allowed to differ between an uninterrupted
run and a resumed one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from evaluation.forgetting import accuracy_matrix, forgetting
from evaluation.report_page import ReportPage, legend_groups, write_report_page
from experiments.run.config import RunConfig
from experiments.run.state import MotorRange, RunState
from pepper_sim.files.atomic_io import write_json, write_text

REPORT_FILE = "report.json"
SUMMARY_FILE = "summary.md"
PLOTS = {"learning_curves": "plots/learning_curves.png", "accuracy_matrix": "plots/accuracy_matrix.png"}
MILESTONES = (5, 10, 15, 20)  # the paper's S5, S10, S15, S20
VIDEO_CAPTION = "the first demonstration (mirrored), the robot performing its reconstruction, and a new sample"
PLOT_CAPTIONS = {
    "learning_curves": "learning curves: per class, robustness at the three tolerances, the samples' diversity and "
                       "the test loss after each demonstration presented (blue: while the class itself was taught, "
                       "grey: while another one was)",
    "accuracy_matrix": "accuracy matrix: medium robustness of each class (row) once each class (column) had finished "
                       "(-: not taught yet)",
}


def row_at(curve: list[dict[str, Any]], label: str, k: int) -> dict[str, Any] | None:
    """S_k of ``label``: the curve row after its k-th demonstration, i.e. the last row of the class with
    ``demos_seen <= k``; None when the class never got k demonstrations."""
    rows = [r for r in curve if r["class"] == label]
    if not rows or max(int(r["demos_seen"]) for r in rows) < k:
        return None
    before = [r for r in rows if int(r["demos_seen"]) <= k]
    return before[-1] if before else None


def class_summary(curve: list[dict[str, Any]], finished: list[dict[str, Any]],
                  real: dict[str, dict[str, float]]) -> dict[str, dict[str, Any]]:
    """Per finished class: demonstrations, target reached, medium robustness at S5..S20 and when done, and the
    final row's metrics (executed ones None where nothing was executed)."""
    final = curve[-1]
    forgot = forgetting(curve, [f["class"] for f in finished])
    out = {}
    for done in finished:
        label = done["class"]
        last_taught = [row for row in curve if row["class"] == label][-1]
        at = {f"S{k}": row_at(curve, label, k) for k in MILESTONES}
        out[label] = {
            "demos": done["demos"],
            "reached_target": done["reached_target"],
            "medium_at": {k: r["robustness"][label]["medium"] for k, r in at.items() if r is not None},
            "medium_when_done": last_taught["robustness"][label]["medium"],
            "robustness": final["robustness"][label],
            "executed_robustness": final["executed_robustness"].get(label),
            "executed_reachable": final["executed_reachable"].get(label),
            "measured_at_step": final.get("measured_at", {}).get(label),  # whose model the executed figures are
            "diversity": final["diversity"][label],
            "coverage": final["coverage"][label],
            "top_share": final["top_share"][label],
            "novelty": final["novelty"][label],
            "novelty_real": real.get(label, {}).get("novelty"),
            "class_success": final["class_success"].get(label),
            "test_loss": final["test_loss"].get(label),
            "safety_rate": final["safety_rate"].get(label),
            "forgetting": forgot[label],
            "executed_picture": final.get("executed_picture", {}).get(label),
            "executed_hands": final.get("executed_hands", {}).get(label),
            "heldout_balance": final.get("heldout_balance", {}).get(label),  # `evaluation.generalization`
        }
    return out


def summary_table(classes: dict[str, dict[str, Any]]) -> str:
    """The per-class summary as a Markdown table (also what `teach` and `train` print)."""
    lines = ["| class | demos | target reached | S5 | S10 | S15 | S20 | robustness d / m / e | executed m | in reach m "
             "| diversity | coverage (top share) | novelty (held-out) | class success | safety rate | forgetting "
             "| picture error | hands |",
             "|---|---:|:---:|" + "---:|" * 15]
    for label, s in classes.items():
        r = s["robustness"]
        reached = "-" if s["reached_target"] is None else "yes" if s["reached_target"] else "no"
        at = " | ".join(_two(s["medium_at"].get(f"S{k}")) for k in MILESTONES)
        lines.append(f"| {label} | {s['demos']} | {reached} | {at} | "
                     f"{r['difficult']:.2f} / {r['medium']:.2f} / {r['easy']:.2f} | "
                     f"{_two(_medium(s['executed_robustness']))} | {_two(_medium(s['executed_reachable']))} | "
                     f"{s['diversity']:.2f} | {s['coverage']} ({100 * s['top_share']:.0f} %) | "
                     f"{s['novelty']:.1f} ({_one(s['novelty_real'])}) | {_two(s['class_success'])} | "
                     f"{_two(s['safety_rate'])} | {s['forgetting']:.2f} | {_picture(s.get('executed_picture'))} | "
                     f"{_two(s.get('executed_hands'))} |")
    return "\n".join(lines)


def column_legend(cfg: dict[str, Any]) -> dict[str, str]:
    """What each column of the summary table means, for the run's settings (``cfg``: `RunConfig.to_dict`)."""
    return {
        "class": "the class, in the order it was taught",
        "demos": "demonstrations presented until the class ended",
        "target reached": f"whether the class's medium robustness reached the target ({cfg['target']:.2f}) before "
                          "it ended (teach runs only)",
        **dict.fromkeys((f"S{k}" for k in MILESTONES), "Sk = medium robustness after the class's k-th "
                        "demonstration (- when it got fewer than k)"),
        "robustness d / m / e": f"after the whole curriculum: the fraction of {cfg['n_samples']} class-conditioned "
                                "samples whose 8 features (mean and SD of each planar angle) lie inside the judge's "
                                "intervals at the difficult / medium / easy tolerance (each interval widened by "
                                "0 / 15 / 25 % of its width on each side)",
        "executed m": f"medium robustness of the first {cfg['n_executed']} samples replayed in MuJoCo through the "
                      "safety layer, judged on the motion measured there",
        "in reach m": "the same replays judged against intervals of the judge's demonstrations as Pepper can show "
                      "them (retargeted and clamped): a miss here is the learner's, not the limit of the arm's reach",
        "diversity": "mean pairwise distance among the samples over that among the judge's demonstrations "
                     "(1 = as varied as the person, 0 = copies of one motion)",
        "coverage (top share)": "how many distinct judge demonstrations are some sample's nearest; in brackets the "
                                "share of the samples that the most frequent one takes",
        "novelty (held-out)": "median distance in degrees from a sample to its nearest judge demonstration (copies "
                              "score 0); in brackets the same for the held-out demonstrations, the yardstick",
        "class success": "medium pass rate of the reconstructions of the held-out demonstrations",
        "safety rate": "fraction of the replays that the safety layer passed unchanged and without self-collision",
        "forgetting": "best minus final medium robustness of the class",
        "picture error": "frontal runs: median over the executed frames of the larger distance of an elbow or wrist "
                         "of the robot's frontal picture from the sample's (limbs of unit length), in % of the arm's "
                         "length",
        "hands": "frontal runs: share of the executed samples whose hands were open in a share of frames inside the "
                 "class's interval (medium)",
    }


def failed_classes(report: dict[str, Any]) -> list[str]:
    """The classes that missed their target or ended below it (final medium robustness < the run's target)."""
    target = report["config"]["target"]
    return [label for label, s in report["summary"]["classes"].items()
            if s["reached_target"] is False or s["robustness"]["medium"] < target]


def _medium(levels: dict[str, float] | None) -> float | None:
    return None if levels is None else levels["medium"]


def _picture(picture: dict[str, float] | None) -> str:
    return "-" if picture is None else f"{picture['median_pct']:.1f} %"


def _one(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"


def _two(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def summary_markdown(report: dict[str, Any]) -> str:
    """summary.md: settings, the table, the judge, motor commands, outputs."""
    cfg, s, motors = report["config"], report["summary"], report["motor_commands"]
    legend = column_legend(cfg)
    source = cfg["data"] or "synthetic demonstrator"
    if cfg["protocol"] == "train":
        rule = "Every training demonstration is presented, class after class, in an order shuffled by the seed."
    else:
        rule = (f"A class ends when its medium robustness is >= {cfg['target']} for {cfg['consecutive']} "
                f"demonstrations in a row at diversity >= {cfg['min_diversity']}, or after "
                f"{cfg['max_demos']}.")
    ranges = ", ".join(f"{j} [{lo:.3f}, {hi:.3f}]" for j, lo, hi in zip(motors["joints"], motors["low"],
                                                                        motors["high"], strict=False))
    lines = [
        f"# {cfg['protocol'].capitalize()} run",
        "",
        f"Curriculum {', '.join(cfg['classes'])}; strategy `{cfg['strategy']}`; seed {cfg['seed']}; demonstrations "
        f"from {source}. {rule}",
        "",
        s["table"],
        "",
        f"Demonstrations in all: {s['demos_total']}; every class reached the target: "
        f"{'-' if s['all_reached'] is None else 'yes' if s['all_reached'] else 'no'}.",
        "",
        "What the columns mean (\"-\": not measured in this run):",
        "",
        *(f"- **{', '.join(columns)}**: {meaning}" for columns, meaning in legend_groups(list(legend), legend)),
        "",
        f"Judge: {report['judge']['source']}.",
        "",
        f"Motor commands: {motors['frames']} frames reached the simulated motors"
        + (f"; per joint [min, max] rad: {ranges}." if motors["frames"] else "."),
        "",
        f"Wall time of this session: {report['timing']['wall_s']:.0f} s.",
        "",
        "Outputs: `report.html`, `report.json`, " + ", ".join(f"`{p}`" for p in report["plots"].values())
        + "".join(f", `{v['path']}`" for v in report["videos"].values()) + ", `checkpoint/`.",
        "",
    ]
    return "\n".join(lines)


def learner_settings(learner: Any) -> dict[str, Any]:
    """The resolved model / train / replay settings a learner (a `vae.strategies.Strategy`) runs with."""
    return {"model": learner.model_cfg.to_dict(), "train": learner.train_cfg.to_dict(),
            "replay": learner.strategy_cfg.to_dict()}


def build_report(cfg: RunConfig, learner: Any, judge: dict[str, Any], state: RunState,
                 real: dict[str, dict[str, float]], videos: dict[str, Any], timing: dict[str, Any]) -> dict[str, Any]:
    """The report of a finished curriculum (``judge``: `Judge.describe`; ``real``: the held-out demos' figures)."""
    from pepper_sim.robot.joints import ARM_JOINTS

    classes = list(cfg.classes)
    matrix = accuracy_matrix(state.curve, classes)
    per_class = class_summary(state.curve, state.finished, real)
    motors: MotorRange = state.motors
    return {
        "config": cfg.to_dict(),
        "learner": learner_settings(learner),
        "judge": judge,
        "curve": state.curve,
        "summary": {
            "classes": per_class,
            "real_test_demos": real,
            "demos_total": sum(f["demos"] for f in state.finished),
            "all_reached": None if cfg.protocol == "train" else all(s["reached_target"] for s in per_class.values()),
            "forgetting": {label: s["forgetting"] for label, s in per_class.items()},
            "table": summary_table(per_class),
        },
        "accuracy_matrix": {"classes": classes, "level": "medium",
                            "robustness": [[None if np.isnan(v) else float(v) for v in r] for r in matrix]},
        "motor_commands": {"joints": list(ARM_JOINTS), "low": motors.low, "high": motors.high,
                           "frames": motors.frames},
        "plots": dict(PLOTS) if cfg.plots else {},
        "videos": videos,
        "timing": timing,
    }


def write_plots(run_dir: Path, cfg: RunConfig, curve: list[dict[str, Any]]) -> None:
    """RUN/plots/: the learning curves and the accuracy matrix of a finished curriculum."""
    from evaluation.plots import plot_accuracy_matrix, plot_learning_curves

    classes = list(cfg.classes)
    plot_learning_curves(curve, run_dir / PLOTS["learning_curves"], title=f"{cfg.strategy} (seed {cfg.seed})")
    plot_accuracy_matrix(accuracy_matrix(curve, classes), classes, run_dir / PLOTS["accuracy_matrix"])


def write_outputs(run_dir: Path, report: dict[str, Any]) -> None:
    """report.json, summary.md and report.html (the plots and videos they list are written by then)."""
    write_json(run_dir / REPORT_FILE, report)
    write_text(run_dir / SUMMARY_FILE, summary_markdown(report))
    write_report_page(run_dir, report_page(report, run_dir))


def report_page(report: dict[str, Any], run_dir: Path) -> ReportPage:
    """What ``report.html`` shows of a run: summary with its legend, the hints of the classes that failed (from the
    last evaluation), plots, videos."""
    last = report["curve"][-1] if report["curve"] else {}
    cfg = report["config"]
    failed = failed_classes(report)
    hints = [h for label, h in (last.get("hint") or {}).items() if h and label in failed]
    target = f"medium robustness >= {cfg['target']:.2f}"
    note = (f"Why these classes are below their target ({target}), from the last evaluation:" if failed else
            f"Every class ended at its target ({target}): no failure to explain.")
    return ReportPage(
        title=f"{cfg['protocol'].capitalize()} run {run_dir.name}: {cfg['strategy']}, seed {cfg['seed']}",
        notes=f"{report['summary']['demos_total']} demonstrations; judge: {report['judge']['source']}. "
              "Hover a column's header or read the legend under the table for what it means; columns with no "
              "value in this run are left out.",
        tables=[("Summary per class", report["summary"]["table"])],
        legend=column_legend(cfg),
        images=[(PLOT_CAPTIONS.get(name, name.replace("_", " ")), rel) for name, rel in report["plots"].items()],
        videos=[(f"{label}: {VIDEO_CAPTION}", v["path"]) for label, v in report["videos"].items()],
        hints=hints, hints_note=note,
        settings={"run": report["config"], "learner": report["learner"]},
    )
