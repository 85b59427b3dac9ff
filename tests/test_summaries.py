"""The summary figures to the number on hand-made records: success tables, intervals, chains, switches,
the namer's window-end readings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from actionwords.analysis import stats
from actionwords.lexicon import Command, Vocabulary
from actionwords.stream import (
    _reason_kind,
    chain_summary,
    heldout_rotation,
    stream_naming_metrics,
    summarize_commands,
    switch_summary,
)


def rec(action, slot, ok, dist=0.0, ret=0.0, **kw):
    return {"action": action, "slot": slot, "success": ok, "final_distance": dist, "return": ret, **kw}


# ------------------------------------------------------------------ success tables
def test_rate_is_the_share_of_true_flags_or_none():
    assert stats._rate([]) is None and stats._rate(iter([])) is None
    assert stats._rate([True, False, True, True]) == 0.75
    assert stats._rate(x > 1 for x in (0, 2, 3)) == pytest.approx(2 / 3)


def test_summarize_by_action_slot_and_pair():
    rs = [rec(0, 0, True, 0.1, 1.0), rec(0, 1, False, 0.3, -1.0), rec(2, 1, True, 0.2, 3.0), rec(2, 1, True, 0.6, 5.0),
          rec(1, 2, False, 0.3, 2.0)]
    m = stats.summarize(rs)
    assert m["success_rate"] == pytest.approx(0.6)
    assert m["by_action"] == pytest.approx({"point": 0.5, "touch": 0.0, "push": 1.0})
    assert m["by_position"] == pytest.approx({"left": 1.0, "middle": 2 / 3, "right": 0.0})
    assert m["by_pair"] == pytest.approx({"point left": 1.0, "point middle": 0.0, "touch right": 0.0, "push middle": 1.0})
    assert list(m["by_pair"]) == ["point left", "point middle", "touch right", "push middle"]  # table order
    assert m["mean_final_distance"] == pytest.approx(0.3) and m["mean_return"] == pytest.approx(2.0)
    assert m["eval_episodes"] == 5
    empty = stats.summarize([])
    assert empty["success_rate"] is None and empty["by_pair"] == {} and empty["by_action"]["push"] is None
    assert empty["mean_final_distance"] is None and empty["mean_return"] is None and empty["eval_episodes"] == 0


def test_training_summary_reads_the_last_fifth():
    curve = [rec(i % 3, 0, i >= 8, ret=float(i), episode=i) for i in range(10)]
    curve[1]["goal_slot"] = 2
    curve[4]["goal_slot"] = 0
    m = stats.training_summary(curve)
    assert m["episodes"] == 10 and m["episodes_goal_moved_to_attended_slot"] == 2
    assert m["final_fifth_success_rate"] == 1.0 and m["final_fifth_mean_return"] == pytest.approx(8.5)  # 8, 9
    assert m["final_fifth_by_action"] == {"point": 1.0, "touch": None, "push": 1.0}  # 8 % 3 = 2, 9 % 3 = 0
    short = stats.training_summary(curve[:4])  # fewer than five: the last one
    assert short["final_fifth_mean_return"] == 3.0 and short["final_fifth_success_rate"] == 0.0
    empty = stats.training_summary([])
    assert empty["episodes"] == 0 and empty["final_fifth_mean_return"] is None


# ------------------------------------------------------------------ intervals
def test_t_quantiles():
    assert math.isnan(stats.t_quantile(0)) and math.isnan(stats.t_quantile(-1))
    assert stats.t_quantile(1) == 12.706 and stats.t_quantile(2) == 4.303 and stats.t_quantile(30) == 2.042
    assert stats.t_quantile(31) == pytest.approx(1.96 + 2.4 / 31) and stats.t_quantile(240) == pytest.approx(1.97)


def test_mean_ci_is_mean_plus_minus_t_sd_over_root_n():
    s = stats.mean_ci([0.2, None, 0.6])
    sd = math.sqrt(0.08)  # ddof 1
    assert s["n"] == 2 and s["mean"] == pytest.approx(0.4) and s["std"] == pytest.approx(sd)
    half = 12.706 * sd / math.sqrt(2)
    assert s["ci95"] == pytest.approx([0.4 - half, 0.4 + half])
    assert stats.mean_ci([0.7]) == {"n": 1, "mean": 0.7, "std": None, "ci95": [None, None]}
    assert stats.mean_ci([]) == {"n": 0, "mean": None, "std": None, "ci95": [None, None]}


def test_summarize_runs_and_its_table():
    runs = [{"a": {"b": 0.5}, "c": 1.0}, {"a": {"b": 0.7}}, {"a": {"b": 0.9}, "c": 3.0}]
    s = stats.summarize_runs(runs, [4, 5, 6], keys=("a.b", "c", "localizer.test_accuracy"))
    assert s["seeds"] == [4, 5, 6] and s["n_runs"] == 3 and list(s["metrics"]) == ["a.b", "c", "localizer.test_accuracy"]
    ab = s["metrics"]["a.b"]
    assert ab["values"] == [0.5, 0.7, 0.9] and ab["mean"] == pytest.approx(0.7) and ab["paper"] is None
    assert ab["ci95"] == pytest.approx([0.7 - 4.303 * 0.2 / math.sqrt(3), 0.7 + 4.303 * 0.2 / math.sqrt(3)])
    assert s["metrics"]["c"]["values"] == [1.0, None, 3.0] and s["metrics"]["c"]["n"] == 2
    assert s["metrics"]["localizer.test_accuracy"]["paper"] == 0.95
    s["commit"] = "0123456789abcdef"
    s["failed"] = [7, 9]
    s["metrics"]["naming.verb_onset_step"] = dict(stats.mean_ci([2.0]), paper=stats.PAPER["naming.verb_onset_step"])
    s["metrics"]["c"]["paper"] = 0.125  # a float paper value: two decimals
    md = stats.summary_markdown(s, "actionwords sweep --seeds 3")
    lines = md.splitlines()
    assert lines[0] == "# actionwords: 3 seeds (4, 5, 6)"
    assert lines[2] == ("Made by `actionwords sweep --seeds 3` at commit 0123456789 (the resolved config is in "
                        "summary.json).")
    lo, hi = ab["ci95"]
    assert f"| a.b | 0.700 | 0.200 | [{lo:.3f}, {hi:.3f}] |  |" in lines
    assert "| localizer.test_accuracy | – | – | – | 0.95 |" in lines
    assert "| naming.verb_onset_step | 2.000 | – | – | a few steps after the movement starts |" in lines
    assert "Failed seeds (not in the table): 7, 9." in lines
    assert md.endswith("sd / sqrt(n).\n")
    c = s["metrics"]["c"]
    assert md == "\n".join([
        "# actionwords: 3 seeds (4, 5, 6)", "", lines[2], "",
        "| metric | mean | std | 95% CI | paper |", "|---|---|---|---|---|",
        f"| a.b | 0.700 | 0.200 | [{lo:.3f}, {hi:.3f}] |  |",
        f"| c | 2.000 | 1.414 | [{c['ci95'][0]:.3f}, {c['ci95'][1]:.3f}] | 0.12 |",
        "| localizer.test_accuracy | – | – | – | 0.95 |",
        "| naming.verb_onset_step | 2.000 | – | – | a few steps after the movement starts |",
        "", "Failed seeds (not in the table): 7, 9.",
        "", "Onset steps count from 0 (the first step of the episode); CI: mean +- t(0.975, n-1) sd / sqrt(n).", ""])
    del s["commit"], s["failed"]
    md = stats.summary_markdown(s, "x")
    assert "Made by `x` (the resolved" in md and "Failed seeds" not in md


# ------------------------------------------------------------------ the command stream
def test_summarize_commands_tables_reasons_and_pulled_pushes():
    push = 2
    rs = [rec(0, 0, True, 0.1), rec(0, 0, False, 0.3, reason="fingertip 4.0 cm from the spot above the red block"),
          rec(1, 2, False, 0.2, reason="the hand does not touch the blue ball at the end"),
          rec(push, 1, False, 0.4, target_outward=-0.05, reason="the green cylinder was pulled 5.0 cm towards the robot"),
          rec(push, 1, True, 0.0, target_outward=0.06),
          rec(push, 2, False, 0.5, target_outward=-0.049, reason="the ball moved 2.0 of 5.0 cm"),
          rec(0, 1, False, 0.3, reason="fingertip 5.0 cm from the spot above the ball"),
          rec(1, 0, False, 0.2, reason="the hand does not touch the red block at the end"),
          rec(1, 1, False, 0.3, reason="the hand does not touch the ball at the end")]
    m = summarize_commands(rs)
    assert m["success_rate"] == pytest.approx(2 / 9) and m["eval_episodes"] == 9
    assert m["by_action"] == pytest.approx({"point": 1 / 3, "touch": 0.0, "push": 1 / 3})
    assert m["by_position"] == pytest.approx({"left": 1 / 3, "middle": 1 / 4, "right": 0.0})
    assert m["by_pair"] == pytest.approx({"point left": 0.5, "point middle": 0.0, "touch left": 0.0,
                                          "touch middle": 0.0, "touch right": 0.0, "push middle": 0.5,
                                          "push right": 0.0})
    assert list(m["by_pair"])[:2] == ["point left", "point middle"]
    assert m["push_toward_robot_rate"] == pytest.approx(1 / 3)  # -0.05 counts, -0.049 does not
    # the commonest first, ties in the order first met
    assert list(m["failures_by_reason"].items()) == [("touch: no contact with the target at the end", 3),
                                                     ("point: fingertip off the spot", 2),
                                                     ("push: target pulled towards the robot", 1),
                                                     ("push: target moved too little", 1)]
    assert m["mean_final_distance"] == pytest.approx(2.3 / 9)
    empty = summarize_commands([])
    assert empty["success_rate"] is None and empty["push_toward_robot_rate"] is None
    assert empty["mean_final_distance"] is None and empty["failures_by_reason"] == {} and empty["by_pair"] == {}


def test_a_slide_that_moved_too_little_is_named_by_its_own_verb():
    vocab = Vocabulary(actions=("point", "touch", "push", "pull"))
    rs = [rec(3, 0, False, reason="the ball moved 2.0 of 5.0 cm", target_outward=-0.02),
          rec(3, 1, False, reason="the red block moved 1.0 of 5.0 cm", target_outward=-0.01),
          rec(2, 2, False, reason="the ball moved 3.0 of 5.0 cm", target_outward=0.03)]
    assert summarize_commands(rs, vocab)["failures_by_reason"] == {"pull: target moved too little": 2,
                                                                    "push: target moved too little": 1}


@pytest.mark.parametrize("reason, kind", [
    ("fingertip 4.0 cm from the spot above the red block (at most 3.0 allowed)", "point: fingertip off the spot"),
    ("the arm touches the red block at the end", "point: arm touching an object at the end"),
    ("the hand does not touch the ball at the end", "touch: no contact with the target at the end"),
    ("the ball moved 2.5 cm (a touch must move it less than 2.0)", "touch: target moved"),
    ("the ball was pulled 3.0 cm towards the robot", "push: target pulled towards the robot"),
    ("the ball moved 3.0 of 5.0 cm", "push: target moved too little"),
    ("the blue ball fell off the table", "an object fell"),
    ("the red block moved 1.2 cm (at most 1.0 allowed)", "another object moved"),
    ("the episode ran out", "other"),
])
def test_each_failure_reason_has_its_kind(reason, kind):
    assert _reason_kind(reason) == kind


def chain_rec(chain, position, ok):
    return {"chain": chain, "position": position, "success": ok}


def test_chain_summary_counts_the_run_of_successes_from_each_chains_start():
    flags = {0: [True, True, True, False], 1: [False, True, True, True], 2: [True, False, True, True],
             3: [True, True, True, True], 4: [True, True]}  # chain 4 is short: left out
    rs = [chain_rec(c, p, ok) for c, fl in flags.items() for p, ok in enumerate(fl)]
    m = chain_summary(rs, 4)
    assert m["length"] == 4 and m["n_chains"] == 4
    assert m["mean_completed"] == pytest.approx((3 + 0 + 1 + 4) / 4)
    assert m["by_position"] == pytest.approx([0.75, 0.75, 1.0, 0.75])
    m = chain_summary([chain_rec(0, 0, True), chain_rec(0, 1, False)], 3)
    assert m["n_chains"] == 0 and m["mean_completed"] is None and m["by_position"] == [None, None, None]


def test_switch_summary_labels_each_change():
    rs = [dict(action=0, slot=1, old_action=0, old_slot=2, success=True),  # the slot changed
          dict(action=0, slot=0, old_action=0, old_slot=2, success=False),
          dict(action=1, slot=2, old_action=0, old_slot=2, success=True),  # the action changed
          dict(action=2, slot=0, old_action=1, old_slot=1, success=False)]  # both
    m = switch_summary(rs)
    assert m["by_change"] == {"action": 1.0, "slot": 0.5, "both": 0.0}
    assert m["success_rate"] == 0.5 and m["eval_episodes"] == 4
    assert m["by_new_action"] == {"point": 0.5, "touch": 1.0, "push": 0.0}
    assert switch_summary([])["by_change"] == {"action": None, "slot": None, "both": None}


def test_heldout_rotation_by_seed():
    assert heldout_rotation(0) == [(0, 0), (1, 1), (2, 2)]
    assert heldout_rotation(1) == [(0, 1), (1, 2), (2, 0)]
    assert heldout_rotation(5) == [(0, 2), (1, 0), (2, 1)]


class _Readout:
    vocab = Vocabulary()  # the paper's words

    def outputs_batch(self, seqs):
        return seqs


def test_stream_naming_metrics_on_two_chains():
    a, b, c = Command("point", "red"), Command("point", "ball"), Command("push", "ball")
    # chain 0: a for 6 steps, then b (object late by 2), then c (verb late by 1, but wrong at the end)
    y0 = np.zeros((18, 9))
    y0[:6] = a.sentence_code()
    y0[6:12] = b.sentence_code()
    y0[6:8, 3:] = a.sentence_code()[3:]
    y0[12:] = c.sentence_code()
    y0[12, :3] = a.sentence_code()[:3]
    y0[17, 3:] = a.sentence_code()[3:]  # the window ends on the wrong object
    # chain 1: c alone, right from the start, with two object units on at its end
    y1 = np.tile(c.sentence_code(), (5, 1))
    y1[4, 3] = 0.6  # "red" on beside "ball"; argmax stays "ball" (1.0)
    y1[3, 4] = 0.9  # a unit on before the end does not count
    m = stream_naming_metrics(_Readout(), [y0, y1], [[(0, a), (6, b), (12, c)], [(0, c)]])
    assert m["n_windows"] == 4 and m["n_chains"] == 2
    assert m["sentence_accuracy"] == 0.75 and m["verb_accuracy"] == 1.0 and m["object_accuracy"] == 0.75
    assert m["indecisive_rate"] == 0.25
    # verb onsets: a (0), c (1; b keeps a's verb), chain 1's c (0)
    assert m["verb_onset_step"] == pytest.approx(1 / 3)
    # object onsets: a (0), b (2); c keeps b's object and ends wrong; chain 1's c (0)
    assert m["object_onset_step"] == pytest.approx(2 / 3)
    # changes: b named after 2 steps; c never named at its end
    assert m["switch_latency_steps"] == 2.0 and m["switch_never_named_rate"] == 0.5
    # exactly 0.5 is not on
    y1[4, 3] = 0.5
    assert stream_naming_metrics(_Readout(), [y1], [[(0, c)]])["indecisive_rate"] == 0.0
    m = stream_naming_metrics(_Readout(), [y1], [[(0, c)]])
    assert m["switch_latency_steps"] is None and m["switch_never_named_rate"] is None
    assert m["verb_onset_step"] == 0.0


def test_stream_naming_reads_the_last_step_of_each_window():
    a, b = Command("point", "red"), Command("touch", "ball")
    # one window of a, right everywhere but at its last step, where verb and object are both wrong
    y = np.tile(a.sentence_code(), (4, 1))
    y[3] = b.sentence_code()
    m = stream_naming_metrics(_Readout(), [y], [[(0, a)]])
    assert m["verb_accuracy"] == 0.0 and m["object_accuracy"] == 0.0 and m["sentence_accuracy"] == 0.0
    assert m["verb_onset_step"] is None and m["object_onset_step"] is None  # no window ends right
    # wrong only just before its last step: the onset is the last step
    y = np.tile(a.sentence_code(), (4, 1))
    y[2] = b.sentence_code()
    m = stream_naming_metrics(_Readout(), [y], [[(0, a)]])
    assert m["verb_onset_step"] == 3.0 and m["object_onset_step"] == 3.0


def test_every_change_never_named_counts():
    a, b, c, d = Command("point", "red"), Command("touch", "ball"), Command("push", "green"), Command("push", "red")
    windows = [[(0, a), (3, b), (6, c), (9, d)]]
    y = np.tile(a.sentence_code(), (12, 1))  # a named throughout: b, c and d never are
    m = stream_naming_metrics(_Readout(), [y], windows)
    assert m["switch_never_named_rate"] == 1.0 and m["switch_latency_steps"] is None
    y[11] = d.sentence_code()  # d named at its last step
    m = stream_naming_metrics(_Readout(), [y], windows)
    assert m["switch_never_named_rate"] == pytest.approx(2 / 3) and m["switch_latency_steps"] == 2.0
