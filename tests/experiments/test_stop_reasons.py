"""A class that does not end says why; a best reached by collapsed samples sets no "near its best" bar."""

from __future__ import annotations

from experiments.run.config import RunConfig
from experiments.run.judge import progress_line
from experiments.run.session import SLACK, best_medium, missing_conditions


def _row(step: int, medium: float, diversity: float, label: str = "mine", **extra) -> dict:
    return {"step": step, "class": label, "demos_seen": step, "robustness": {label: {
        "difficult": medium, "medium": medium, "easy": medium}}, "executed_robustness": {}, "diversity": {
        label: diversity}, "hint": {label: f"{label}: all samples inside"}, **extra}


def test_a_best_of_collapsed_samples_sets_no_bar():
    rows = [_row(1, 1.00, 0.23), _row(2, 0.93, 0.60), _row(3, 0.95, 0.55)]
    assert best_medium(rows, "mine") == 1.00  # the paper's rule (min_diversity 0): every row counts
    assert best_medium(rows, "mine", 0.5) == 0.95
    assert best_medium(rows[:1], "mine", 0.5) == float("-inf")
    cfg = RunConfig()
    # the stalled class of the issue: 0.93 at diversity 0.6, after a 1.00 at diversity 0.23
    assert missing_conditions(0.93, 2, 0.60, best_medium(rows[:2], "mine", cfg.min_diversity), cfg) == []
    stalled = missing_conditions(0.93, 2, 0.60, best_medium(rows[:2], "mine"), cfg)
    assert stalled == [f"near its best: medium 0.93 < best 1.00 - {SLACK:.2f}"]


def test_every_missing_condition_is_named():
    cfg = RunConfig()
    assert missing_conditions(0.80, 0, 0.3, 0.99, cfg) == [
        "target: medium 0.80 < 0.90", "diversity 0.30 < 0.50", "near its best: medium 0.80 < best 0.99 - 0.03"]
    assert missing_conditions(0.95, 1, 0.7, 0.95, cfg) == ["target: 1 of 2 in a row"]
    assert missing_conditions(0.95, 2, 0.7, 0.96, cfg) == []


def test_the_log_line_says_why_a_class_goes_on():
    going = progress_line(_row(4, 0.93, 0.2, missing=["diversity 0.20 < 0.50"], class_done=False), 0.9)
    assert going.endswith("-> not done: diversity 0.20 < 0.50")
    done = progress_line(_row(5, 0.95, 0.7, missing=[], class_done=True), 0.9)
    assert done.endswith("-> done")
    capped = progress_line(_row(20, 0.5, 0.7, missing=["target: medium 0.50 < 0.90"], class_done=True), 0.9)
    assert capped.endswith("-> done at the most demos, missing target: medium 0.50 < 0.90")
    trained = progress_line(_row(3, 0.5, 0.7, class_done=False), None)  # train runs: no stop rule, nothing to say
    assert "done" not in trained


def test_the_generalize_rule_waits_for_samples_centred_on_the_heldout_demos():
    cfg = RunConfig()
    assert cfg.stop_rule == "generalize"
    edge = {"share": 0.1, "feature": "RShoulderRoll mean"}
    assert missing_conditions(0.95, 2, 0.7, 0.96, cfg, edge) == [
        "generalization: samples off-centre in RShoulderRoll mean (0.10 of the held-out demos on one side < 0.20)"]
    assert missing_conditions(0.95, 2, 0.7, 0.96, cfg, {"share": 0.2, "feature": "LElbowRoll sd"}) == []
    assert missing_conditions(0.95, 2, 0.7, 0.96, cfg, None) == []  # no held-out demonstrations: nothing to ask
    # the paper's rule: the same numbers, the balance ignored
    assert missing_conditions(0.95, 2, 0.7, 0.96, RunConfig(stop_rule="paper"), edge) == []
    line = progress_line(_row(6, 0.95, 0.7, missing=missing_conditions(0.95, 2, 0.7, 0.96, cfg, edge),
                              class_done=False), 0.9)
    assert line.endswith("-> not done: generalization: samples off-centre in RShoulderRoll mean (0.10 of the "
                         "held-out demos on one side < 0.20)")


def test_runs_started_before_the_rule_and_the_floor_resume_with_their_old_behaviour():
    old = {k: v for k, v in RunConfig().to_dict().items() if k not in ("stop_rule", "noise_floor")}
    cfg = RunConfig.from_stored(old)
    assert (cfg.stop_rule, cfg.noise_floor, cfg.floored) == ("paper", "off", False)
    # a run of the former generalize rule: the held-out demonstrations counted around their median alone
    former = {k: v for k, v in RunConfig().to_dict().items() if k != "balance_centre"}
    cfg = RunConfig.from_stored(former)
    assert (cfg.stop_rule, cfg.balance_centres) == ("generalize", ("median",))
    assert RunConfig().balance_centres == ("median", "mean")
    assert RunConfig().floored and not RunConfig(protocol="train", data="x.npz").floored
    assert RunConfig(protocol="train", data="x.npz", noise_floor="on").floored
    assert not RunConfig(noise_floor="off").floored
