"""What a finished teaching run leaves in its folder: report.json, summary.md, plots, videos.

``report.json`` holds the config, the judge, every curve row, the per-class summary, the accuracy
matrix, the extremes of every command that reached the simulated motors and the videos. Everything
in it is a function of the config and the seed except the ``timing`` section (wall-clock seconds
and how often the run was resumed), which is the only part allowed to differ between an
uninterrupted run and a resumed one.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from evaluation.forgetting import accuracy_matrix, forgetting
from evaluation.plots import plot_accuracy_matrix, plot_learning_curves
from evaluation.report_page import ReportPage, write_report_page
from experiments.teach_state import MotorRange
from pepper_sim.atomic_io import write_json, write_text

if TYPE_CHECKING:
    from experiments.teach import TeachSession

REPORT_FILE = "report.json"
SUMMARY_FILE = "summary.md"
PLOTS = {"learning_curves": "plots/learning_curves.png", "accuracy_matrix": "plots/accuracy_matrix.png"}


def class_summary(session: TeachSession, forgot: dict[str, float]) -> dict[str, dict[str, Any]]:
    """Per class: demonstrations needed, target reached, and the final row's metrics."""
    curve = session.state.curve
    final = curve[-1]
    out = {}
    for done in session.state.finished:
        label = done["class"]
        last_taught = [row for row in curve if row["class"] == label][-1]
        out[label] = {
            "demos": done["demos"],
            "reached_target": done["reached_target"],
            "medium_when_done": last_taught["robustness"][label]["medium"],
            "robustness": final["robustness"][label],
            "executed_robustness": final["executed_robustness"][label],
            "executed_reachable": final["executed_reachable"][label],
            "diversity": final["diversity"][label],
            "coverage": final["coverage"][label],
            "top_share": final["top_share"][label],
            "novelty": final["novelty"][label],
            "novelty_real": session.evaluator.real.get(label, {}).get("novelty"),
            "class_success": final["class_success"][label],
            "test_loss": final["test_loss"][label],
            "safety_rate": final["safety_rate"][label],
            "forgetting": forgot[label],
        }
    return out


def summary_table(classes: dict[str, dict[str, Any]]) -> str:
    """The per-class summary as a Markdown table (also what `teach` prints)."""
    lines = ["| class | demos | target reached | m when done | robustness d / m / e | executed m | in reach m "
             "| diversity | coverage (top share) | novelty (real) | class success | safety rate | forgetting |",
             "|---|---:|:---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for label, s in classes.items():
        r = s["robustness"]
        lines.append(f"| {label} | {s['demos']} | {'yes' if s['reached_target'] else 'no'} | "
                     f"{s['medium_when_done']:.2f} | "
                     f"{r['difficult']:.2f} / {r['medium']:.2f} / {r['easy']:.2f} | "
                     f"{s['executed_robustness']['medium']:.2f} | {s['executed_reachable']['medium']:.2f} | "
                     f"{s['diversity']:.2f} | {s['coverage']} ({100 * s['top_share']:.0f} %) | "
                     f"{s['novelty']:.1f} ({_one(s['novelty_real'])}) | {s['class_success']:.2f} | "
                     f"{s['safety_rate']:.2f} | {s['forgetting']:.2f} |")
    return "\n".join(lines)


def _one(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"


def summary_markdown(report: dict[str, Any]) -> str:
    """summary.md: settings, the table, the judge, motor commands, outputs."""
    cfg, s, motors = report["config"], report["summary"], report["motor_commands"]
    source = cfg["data"] or "synthetic demonstrator"
    lines = [
        "# Teaching run",
        "",
        f"Curriculum {', '.join(cfg['classes'])}; strategy `{cfg['strategy']}`; seed {cfg['seed']}; demonstrations "
        f"from {source}. A class ends when its medium robustness is >= {cfg['target']} for {cfg['consecutive']} "
        f"demonstrations in a row, or after {cfg['max_demos']}.",
        "",
        s["table"],
        "",
        f"Demonstrations in all: {s['demos_total']}; every class reached the target: "
        f"{'yes' if s['all_reached'] else 'no'}.",
        "",
        f"Robustness: {cfg['n_samples']} class-conditioned samples per class judged as commands; executed: the first "
        f"{cfg['n_executed']} replayed in MuJoCo through the safety layer and judged on the measured motion (in "
        "reach: against intervals of the judge's demonstrations clipped to the angles Pepper can show); safety "
        "rate: fraction of those the safety layer passed unchanged and without self-collision; class success: "
        "reconstructions of the held-out demonstrations (medium); coverage: distinct demonstrations of the judge that "
        "are some sample's nearest (top share: the most any one takes); novelty: median distance in degrees from a "
        "sample to its nearest demonstration (copies score 0; in brackets the held-out demonstrations' own); m when "
        "done: medium robustness when the class ended; the other columns are after the whole curriculum; forgetting: "
        "best minus final medium robustness.",
        "",
        f"Judge: {report['judge']['source']}.",
        "",
        f"Motor commands: {motors['frames']} frames reached the simulated motors; per joint [min, max] rad: "
        + ", ".join(f"{j} [{lo:.3f}, {hi:.3f}]" for j, lo, hi in zip(motors["joints"], motors["low"], motors["high"],
                                                                      strict=True)) + ".",
        "",
        f"Wall time of this session: {report['timing']['wall_s']:.0f} s.",
        "",
        "Outputs: `report.html`, `report.json`, " + ", ".join(f"`{p}`" for p in report["plots"].values())
        + "".join(f", `{v['path']}`" for v in report["videos"].values()) + ", `checkpoint/`.",
        "",
    ]
    return "\n".join(lines)


VIDEO_CAPTION = "the first demonstration (mirrored), the robot performing its reconstruction, and a new sample"


def write_outputs(session: TeachSession) -> dict[str, Any]:
    """Write videos, plots, report.json and summary.md for a finished curriculum; return the report."""
    from experiments.teach_video import write_class_video
    from pepper_sim.joints import ARM_JOINTS

    cfg, state, run_dir = session.cfg, session.state, session.run_dir
    motors = MotorRange(list(state.motors.low), list(state.motors.high), state.motors.frames)
    videos = {}
    if cfg.videos:
        with session.timed("videos"):
            for label in cfg.classes:
                videos[label] = write_class_video(session, label, motors)
    classes = list(cfg.classes)
    forgot = forgetting(state.curve, classes)
    matrix = accuracy_matrix(state.curve, classes)
    plot_learning_curves(state.curve, run_dir / PLOTS["learning_curves"])
    plot_accuracy_matrix(matrix, classes, run_dir / PLOTS["accuracy_matrix"])
    per_class = class_summary(session, forgot)
    report: dict[str, Any] = {
        "config": cfg.to_dict(),
        "learner": {"model": session.learner.model_cfg.to_dict(), "train": session.learner.train_cfg.to_dict(),
                    "strategy": session.learner.strategy_cfg.to_dict()},
        "judge": session.judge.describe(),
        "curve": state.curve,
        "summary": {
            "classes": per_class,
            "demos_total": state.step,
            "all_reached": all(s["reached_target"] for s in per_class.values()),
            "table": summary_table(per_class),
        },
        "accuracy_matrix": {"classes": classes, "level": "medium",
                            "robustness": [[None if np.isnan(v) else float(v) for v in r] for r in matrix]},
        "motor_commands": {"joints": list(ARM_JOINTS), "low": motors.low, "high": motors.high,
                           "frames": motors.frames},
        "plots": dict(PLOTS),
        "videos": videos,
        "timing": {"wall_s": None, "resumed_at_step": session.resumed_at,
                   "stages_s": {k: round(v, 3) for k, v in session.stages.items()}},
    }
    report["timing"]["wall_s"] = round(time.perf_counter() - session.started, 3)
    write_json(run_dir / REPORT_FILE, report)
    write_text(run_dir / SUMMARY_FILE, summary_markdown(report))
    write_report_page(run_dir, teach_page(report, run_dir))
    return report


def teach_page(report: dict[str, Any], run_dir: Path) -> ReportPage:
    """What ``report.html`` shows of a teaching run: summary, hints of the last evaluation, plots, videos."""
    last = report["curve"][-1] if report["curve"] else {}
    hints = [h for h in (last.get("hint") or {}).values() if h]
    return ReportPage(
        title=f"Teaching run {run_dir.name}",
        notes=f"{report['summary']['demos_total']} demonstrations; judge: {report['judge']['source']}. "
              "See summary.md for what each column means.",
        tables=[("Summary per class", report["summary"]["table"])],
        images=[(name.replace("_", " "), rel) for name, rel in report["plots"].items()],
        videos=[(f"{label}: {VIDEO_CAPTION}", v["path"]) for label, v in report["videos"].items()],
        hints=hints,
        settings={"teach": report["config"], "learner": report["learner"]},
    )
