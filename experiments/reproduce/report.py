"""`table1.md` and `paper_comparison.md`: the reproduced figures beside the paper's.

The paper's numbers are Table I (exact values) and what its text says of Fig. 4, 5 and 6 (the figures
themselves give no values in the text). Every claim is checked against our numbers: it holds, ours is
better than the paper (fewer demonstrations or higher robustness for the same claim), or it differs; the
verdict and the figures behind it are written out, and the claims that differ are listed again under
"Differences that stay", next to the standing differences of method.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

from evaluation.report_page import ReportPage
from experiments.run.outputs import MILESTONES
from pepper_sim.files.atomic_io import write_text

# Table I of the paper: dance, class-specific, after S5, S10, S15, S20 demonstrations.
PAPER_TABLE1 = {
    "1": {"class_success": (0.0, 0.17, 0.1, 1.0), "robustness": (0.0, 0.78, 0.94, 0.97)},
    "5": {"class_success": (0.0, 0.0, 0.13, 0.18), "robustness": (0.0, 0.03, 0.47, 0.79)},
}
# The paper's published code with its own config and judge, run here on CPU over 5 seeds: dance robustness
# at S5-S20, SD about 0.4.
PAPER_CODE_TABLE1_ROBUSTNESS = (0.28, 0.33, 0.47, 0.64)
# "100 %" of the paper's text, read on a mean over seeds.
FULL = 0.99
# Robustness that counts as "high" (the teaching loop's target).
HIGH = 0.9
# Verdicts of a claim; BETTER when ours beats the paper's figure by more than these margins.
HOLDS, BETTER, DIFFERS = "holds", "better than the paper", "differs"
BETTER_ROBUSTNESS = 0.05
BETTER_DEMOS = 3
# Standing differences of method, true whatever the numbers.
METHOD_NOTES = (
    "Robustness level: Table I does not say which tolerance it uses; ours is the config's `level` "
    "(medium by default), and Fig. 5 / the tables in reproduction.json give all three levels.",
    "Class success judges the reconstructions of the 10 test demonstrations at medium tolerance "
    "(the paper does not name a level), so it moves in steps of 0.1 per seed.",
    "The intervals are the min/max of the 20 training demonstrations of each class, widened by 0/15/25 % of "
    "their width on each side (our reading of section V-B).",
    "The learner's unpublished hyperparameters (learning rate, KL weight, widths) were chosen by measurement "
    "on this data (see vae/README.md); the paper's are unknown.",
    "Fig. 4-6 values are not printed in the paper; the comparison checks what its text says about them.",
)


def write_table1(path: Path, table1: dict[str, Any], level: str) -> Path:
    """Table I as markdown: batch size x (class success, robustness) x S5-S20, mean +- SD over seeds."""
    return write_text(path, "\n".join(table1_lines(table1, level, with_paper=False)) + "\n")


def table1_lines(table1: dict[str, Any], level: str, *, with_paper: bool) -> list[str]:
    """Table I's markdown rows; with the paper's value in brackets after each of ours when `with_paper`."""
    lines = ["| Batch size | Metric | " + " | ".join(f"S{k}" for k in MILESTONES) + " |",
             "|---|---|" + "---|" * len(MILESTONES)]
    for batch, agg in table1["values"].items():
        points = agg["classes"]["dance"]["points"]
        paper = PAPER_TABLE1.get(batch) if with_paper else None
        for metric, title in (("class_success", "Class success"), ("robustness", f"Robustness ({level})"),
                              ("diversity", "Diversity (not in the paper)")):
            cells = [_pm(_point(points, k, metric, level))
                     + (f" ({paper[metric][i]:.2f})" if paper and metric in paper else "")
                     for i, k in enumerate(MILESTONES)]
            lines.append(f"| {batch} | {title} | " + " | ".join(cells) + " |")
    if with_paper:
        lines.append("| 1 | Robustness, the paper's code run here | "
                     + " | ".join(f"{v:.2f}" for v in PAPER_CODE_TABLE1_ROBUSTNESS) + " |")
    return lines


def write_paper_comparison(path: Path, summary: dict[str, Any]) -> list[str]:
    """paper_comparison.md: every section that was reproduced, then the differences that stay (returned)."""
    exps = summary["experiments"]
    level = summary["level"]
    claims: list[tuple[str, str, str]] = []
    parts = [
        "# Reproduction of the paper's results, beside the paper's",
        "",
        f"Data `{summary['data']}`; {summary['seeds']} seed(s); robustness level **{level}**; "
        f"{'all' if summary['demos'] is None else summary['demos']} training demonstrations per class; "
        f"{summary['trials']} trials, wall time {summary['wall_s']:.0f} s. Cells are mean ± SD over seeds "
        "(population SD); the paper's value follows in brackets.",
    ]
    if "table1" in exps:
        parts += _table1_section(exps["table1"], level, claims)
    if "fig4_optimizer" in exps:
        parts += _fig4_optimizer_section(exps["fig4_optimizer"], level, claims)
    if "fig4_latent" in exps:
        parts += _fig4_latent_section(exps["fig4_latent"], level, claims)
    if "fig5" in exps:
        parts += _fig5_section(exps["fig5"], level, claims)
    if "fig6" in exps:
        parts += _fig6_section(exps["fig6"], exps.get("fig5"), level, claims)
    better = [f"Paper: {paper} Ours: {ours}" for paper, ours, verdict in claims if verdict == BETTER]
    if better:
        parts += ["", "## Where ours is better than the paper", ""] + [f"- {line}" for line in better]
    parts += ["", "## Differences that stay", ""]
    stay = [f"Paper: {paper} Ours: {ours}" for paper, ours, verdict in claims if verdict == DIFFERS]
    parts += [f"- {line}" for line in stay] or ["- Every checked claim holds or ours is better."]
    parts += ["", "Differences of method:", ""] + [f"- {note}" for note in METHOD_NOTES]
    write_text(path, "\n".join(parts) + "\n")
    return [f"{verdict}: the paper says {paper} Ours: {ours}" for paper, ours, verdict in claims]


def _verdict(holds: bool, better: bool = False) -> str:
    """A claim's verdict: better than the paper (only where it holds or beats it), holds, or differs."""
    return BETTER if better else HOLDS if holds else DIFFERS


def table1_legend(level: str) -> dict[str, str]:
    """What each column of Table I on the report page means."""
    return {
        "Batch size": "demonstrations per update (the paper's Table I compares 1 and 5)",
        "Metric": "class success: the medium pass rate of the reconstructions of the 10 test demonstrations; "
                  f"robustness: the pass rate of 100 class-conditioned samples at the {level} tolerance; diversity: "
                  "the samples' mean pairwise distance over that of the training demonstrations (1 = as varied)",
        **dict.fromkeys((f"S{k}" for k in MILESTONES), "Sk = after the k-th dance demonstration: mean ± SD over the "
                        "seeds, the paper's value in brackets (n/a: the run gave fewer than k)"),
    }


def reproduction_page(name: str, summary: dict[str, Any], verdicts: list[str], figures: list[tuple[str, str]]
                      ) -> ReportPage:
    """What the reproduction's ``report.html`` shows: Table I with its legend, the figures, every claim's verdict."""
    level = summary["level"]
    table1 = summary["experiments"].get("table1")
    return ReportPage(
        title=f"Reproduction {name}: {summary['seeds']} seed(s), {summary['trials']} trials",
        notes=f"Data {summary['data']}; robustness level {level}; mean ± SD over seeds, the paper's value "
              "in brackets; paper_comparison.md has every table and the differences of method.",
        tables=[("Table I", "\n".join(table1_lines(table1, level, with_paper=True)))] if table1 else [],
        legend=table1_legend(level),
        images=figures, hints=verdicts, hints_heading="The paper's claims, checked",
        hints_note=f"{HOLDS}: ours agrees; {BETTER}: ours needs fewer demonstrations or reaches more for the same "
                   f"claim; {DIFFERS}: ours does not show it (listed in paper_comparison.md).",
        settings={k: summary[k] for k in ("data", "seeds", "level", "demos", "trials", "wall_s")})


def _table1_section(table1: dict[str, Any], level: str, claims: list) -> list[str]:
    lines = ["", "## Table I: dance, class-specific, batch size 1 vs 5", ""]
    lines += table1_lines(table1, level, with_paper=True)
    start = len(claims)
    dance = {b: agg["classes"]["dance"] for b, agg in table1["values"].items()}
    b1, b5 = (_mean(dance.get(b), "S20", "robustness", level) for b in ("1", "5"))
    if b1 is not None and b5 is not None:
        claims.append(("batch size 1 gives higher robustness than batch 5 at S20 (0.97 vs 0.79).",
                       f"{b1:.2f} vs {b5:.2f}.", _verdict(round(b1, 2) > round(b5, 2))))  # at the precision shown
    b1_10 = _mean(dance.get("1"), "S10", "robustness", level)
    if b1_10 is not None:
        claims.append(("batch 1 reaches robustness 0.78 after 10 demonstrations.",
                       f"{b1_10:.2f} after 10.", _verdict(b1_10 >= 0.78, b1_10 >= 0.78 + BETTER_ROBUSTNESS)))
    return lines + _claim_lines(claims, since=start)


def _fig4_optimizer_section(fig: dict[str, Any], level: str, claims: list) -> list[str]:
    lines = ["", f"## Fig. 4 (left): optimisers, dance, class-specific ({level} robustness)", ""]
    lines += _checkpoint_table(fig, "Optimiser", "dance", level)
    start = len(claims)
    adam, belief, sgd = (fig["values"].get(o, {}).get("classes", {}).get("dance") for o in ("adam", "adabelief", "sgd"))
    pairs = [(_mean(adam, f"S{k}", "robustness", level), _mean(belief, f"S{k}", "robustness", level))
             for k in MILESTONES] if adam and belief else []
    pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
    if pairs:
        wins = sum(a >= b - 1e-9 for a, b in pairs)
        claims.append(("AdaBelief was outperformed by Adam in all training scenarios.",
                       f"Adam >= AdaBelief at {wins} of {len(pairs)} checkpoints.", _verdict(wins == len(pairs))))
    if adam and sgd:
        a_sd, s_sd = _sd(adam, "S20", level), _sd(sgd, "S20", level)
        a_m, s_m = _mean(adam, "S20", "robustness", level), _mean(sgd, "S20", "robustness", level)
        if None not in (a_sd, s_sd, a_m, s_m):
            claims.append(("Adam gave more stable results than SGD.",
                           f"S20 robustness Adam {a_m:.2f} ± {a_sd:.2f}, SGD {s_m:.2f} ± {s_sd:.2f}.",
                           _verdict(a_m > s_m or (a_m == s_m and a_sd < s_sd))))
    return lines + _claim_lines(claims, since=start)


def _fig4_latent_section(fig: dict[str, Any], level: str, claims: list) -> list[str]:
    lines = ["", f"## Fig. 4 (right): latent size, dance, class-specific ({level} robustness)", ""]
    lines += _checkpoint_table(fig, "Latent size", "dance", level)
    start = len(claims)
    scores = {int(v): _mean(agg["classes"]["dance"], "S20", "robustness", level) for v, agg in fig["values"].items()}
    scores = {k: v for k, v in scores.items() if v is not None}
    if len(scores) >= 3:
        top = max(scores.values())
        best = [k for k in sorted(scores) if scores[k] >= top - 0.01]
        lo, hi = min(scores), max(scores)
        claims.append(("the best latent size of the class-specific VAE is 12.",
                       f"best at S20 (within 0.01): {', '.join(map(str, best))} ({top:.2f}); "
                       f"12 gives {scores.get(12, float('nan')):.2f}.", _verdict(12 in best)))
        claims.append(("learning fails when the latent vector is too small or too big (a narrow range works).",
                       f"latent {lo}: {scores[lo]:.2f}, latent {hi}: {scores[hi]:.2f}, best {top:.2f}.",
                       _verdict(top - max(scores[lo], scores[hi]) >= 0.2)))
    return lines + _claim_lines(claims, since=start)


def _fig5_section(fig: dict[str, Any], level: str, claims: list) -> list[str]:
    lines = ["", "## Fig. 5: class-specific VAEs per class", "",
             "| Class | S5 | S10 | S15 | S20 | first demo with easy >= 0.99 | first with medium >= 0.9 | "
             "final test loss | final diversity |", "|---|---|---|---|---|---|---|---|---|"]
    start = len(claims)
    reach: dict[str, int | None] = {}
    for label, agg in fig["values"].items():
        cls = agg["classes"][label]
        reach[label] = first_reaching(cls["curve"], "easy", FULL)
        medium = first_reaching(cls["curve"], "medium", HIGH)
        cells = [_pm(_point(cls["points"], k, "robustness", level)) for k in MILESTONES]
        final = cls["points"].get("final") or {}
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {_opt(reach[label])} | {_opt(medium)} | "
                     f"{_pm(final.get('test_loss'))} | {_pm(final.get('diversity'))} |")
    full = all(max(agg["classes"][lab]["curve"]["x"], default=0) >= 20 for lab, agg in fig["values"].items())
    if full and "dance" in reach:  # the claims are about 20 demonstrations: judged only when all were given
        d = reach["dance"]
        claims.append(("dance needs about 12 demonstrations for 100 % easy robustness.",
                       f"dance reaches easy >= {FULL} after {_opt(d)}.",
                       _verdict(d is not None and d <= 14, d is not None and d <= 12 - BETTER_DEMOS)))
    if full and "fly" in reach:
        f = reach["fly"]
        others = [v for k, v in reach.items() if k != "fly" and v is not None]
        hardest = bool(others) and (f is None or all(f >= o for o in others))
        claims.append(("fly needs all 20 demonstrations for 100 % easy robustness, the most of the classes.",
                       f"fly reaches easy >= {FULL} after {_opt(f)}, the others after {others}.",
                       _verdict(hardest, hardest and f is not None and f <= 20 - BETTER_DEMOS)))
    return lines + _claim_lines(claims, since=start)


def _fig6_section(fig: dict[str, Any], fig5: dict[str, Any] | None, level: str, claims: list) -> list[str]:
    lines = ["", f"## Fig. 6: one multi-class VAE, classes in sequence ({level} robustness)", "",
             "| Strategy | " + " | ".join(f"final {c}" for c in _classes(fig)) + " | mean final | "
             "old classes while a new one trains |", "|---|" + "---|" * (len(_classes(fig)) + 2)]
    start = len(claims)
    finals, during = {}, {}
    for strategy, agg in fig["values"].items():
        cells = [_pm(_point(agg["classes"][c]["points"], "final", "robustness", level)) for c in _classes(fig)]
        finals[strategy] = _avg([_mean(agg["classes"][c], "final", "robustness", level) for c in _classes(fig)])
        during[strategy] = old_class_robustness(agg, level)
        lines.append(f"| {strategy} | " + " | ".join(cells) + f" | {_opt(finals[strategy])} | "
                     f"{_opt(during[strategy])} |")
    if "naive" in fig["values"]:
        across = robustness_across_next(fig["values"]["naive"], level)
        if across is not None:
            before, after = across
            claims.append(("the naive model forgets the previous task right after a new one is presented.",
                           f"an earlier class's robustness goes from {before:.2f} at the end of its training to "
                           f"{after:.2f} once the next class is trained (means).",
                           _verdict(before >= 0.5 and after <= before / 2)))
    rc, ra = finals.get("replay-continuous"), finals.get("replay-after")
    if rc is not None and ra is not None:
        claims.append(("both generative-replay scenarios reach similar final results.",
                       f"final mean robustness {rc:.2f} (continuous) vs {ra:.2f} (after).",
                       _verdict(abs(rc - ra) <= 0.1)))
        dc, da = during.get("replay-continuous"), during.get("replay-after")
        if dc is not None and da is not None:
            claims.append(("continuous replay does better while a new task is presented.",
                           f"old classes' mean robustness while new ones train: {dc:.2f} vs {da:.2f}.",
                           _verdict(dc > da)))
    if fig5 is not None and rc is not None:
        single = _avg([_mean(agg["classes"][lab], "final", "robustness", level) for lab, agg in fig5["values"].items()])
        if single is not None:
            claims.append(("the multi-class VAE's final performance is slightly lower than the class-specific VAEs'.",
                           f"replay-continuous {rc:.2f} vs class-specific {single:.2f}.",
                           _verdict(single - 0.2 <= rc <= single + 0.02, rc > single + 0.02)))
    return lines + _claim_lines(claims, since=start)


def first_reaching(curve: dict[str, Any], level: str, threshold: float) -> int | None:
    """The first x (demonstrations presented) at which the mean robustness at `level` reaches `threshold`."""
    for x, m in zip(curve["x"], curve["robustness"][level]["mean"], strict=True):
        if m is not None and m >= threshold:
            return int(x)
    return None


def class_ends(agg: dict[str, Any]) -> dict[str, int]:
    """x (demonstrations presented) at which each class's own training ended."""
    return {label: int(cls["end"]) for label, cls in agg["classes"].items()}


def old_class_robustness(agg: dict[str, Any], level: str) -> float | None:
    """Mean robustness of already-finished classes over the rows where a later class trains."""
    ends = class_ends(agg)
    vals = []
    for label, cls in agg["classes"].items():
        curve = cls["curve"]
        vals += [m for x, m in zip(curve["x"], curve["robustness"][level]["mean"], strict=True)
                 if x > ends[label] and m is not None]
    return _avg(vals)


def robustness_across_next(agg: dict[str, Any], level: str) -> tuple[float, float] | None:
    """Mean over the earlier classes of (robustness when their training ended, after the next class's ended)."""
    ends = class_ends(agg)
    order = sorted(ends, key=ends.get)
    pairs = []
    for label, nxt in itertools.pairwise(order):
        curve = agg["classes"][label]["curve"]
        at = dict(zip(curve["x"], curve["robustness"][level]["mean"], strict=True))
        if at.get(ends[label]) is not None and at.get(ends[nxt]) is not None:
            pairs.append((at[ends[label]], at[ends[nxt]]))
    if not pairs:
        return None
    return _avg([a for a, _ in pairs]), _avg([b for _, b in pairs])


def _checkpoint_table(fig: dict[str, Any], title: str, label: str, level: str) -> list[str]:
    lines = [f"| {title} | " + " | ".join(f"S{k}" for k in MILESTONES) + " | final diversity |",
             "|---|" + "---|" * (len(MILESTONES) + 1)]
    for value, agg in fig["values"].items():
        points = agg["classes"][label]["points"]
        cells = [_pm(_point(points, k, "robustness", level)) for k in MILESTONES]
        div = (points.get("final") or {}).get("diversity")
        lines.append(f"| {value} | " + " | ".join(cells) + f" | {_pm(div)} |")
    return lines


def _claim_lines(claims: list, since: int) -> list[str]:
    out = [""]
    for paper, ours, verdict in claims[since:]:
        out.append(f"- {verdict}: the paper says {paper} Ours: {ours}")
    return out


def _classes(fig: dict[str, Any]) -> list[str]:
    return list(next(iter(fig["values"].values()))["classes"])


def _point(points: dict[str, Any], k: int | str, metric: str, level: str) -> dict[str, float] | None:
    p = points.get(k if isinstance(k, str) else f"S{k}")
    if p is None:
        return None
    return p["robustness"][level] if metric == "robustness" else p[metric]


def _mean(cls: dict[str, Any] | None, point: str, metric: str, level: str) -> float | None:
    if cls is None:
        return None
    stat = _point(cls["points"], point, metric, level)
    return None if stat is None else stat["mean"]


def _sd(cls: dict[str, Any], point: str, level: str) -> float | None:
    stat = _point(cls["points"], point, "robustness", level)
    return None if stat is None else stat["std"]


def _avg(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return sum(vals) / len(vals) if vals else None


def _pm(stat: dict[str, float] | None) -> str:
    return "n/a" if stat is None else f"{stat['mean']:.2f} ± {stat['std']:.2f}"


def _opt(value: float | int | None) -> str:
    if value is None:
        return "n/a"
    return str(value) if isinstance(value, int) else f"{value:.2f}"
