"""Slides along the table: push and pull share one task with opposite directions."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from actionwords.rewards import EpisodeMemory, Goal, RewardConfig, Snapshot, judge
from actionwords.tasks import get_task

SHOULDER = np.array([0.0, -0.09])
CENTRE = np.array([0.25, -0.09, 0.578])  # straight ahead of the shoulder: the slide runs along +x
TOP = CENTRE + np.array([0.0, 0.0, 0.028])
TARGET = 1
NAMES = ("red block", "green cylinder", "blue ball")


def snap(hand, target_dx=0.0, other_moved=0.0):
    positions = np.tile(CENTRE, (3, 1))
    positions[TARGET, 0] += target_dx
    disp = np.array([other_moved, abs(target_dx), 0.0])
    return Snapshot(hand=np.asarray(hand, float), touch=0.0, arm_contacts=np.zeros(3, bool),
                    hand_contacts=np.zeros(3, bool), displacement=disp, positions=positions,
                    fallen=np.zeros(3, bool))


def goal(action, **changes):
    cfg = dataclasses.replace(RewardConfig(), **changes)
    return Goal.make(action, TARGET, TOP, CENTRE, cfg, np.array([*SHOULDER, 0.8])), cfg


@pytest.mark.parametrize("action,sign", [("push", 1.0), ("pull", -1.0)])
def test_push_and_pull_are_judged_by_the_direction_of_the_slide(action, sign):
    g, cfg = goal(action)
    far = cfg.push_min_displacement + 0.001
    assert judge(snap(CENTRE, sign * far), EpisodeMemory(), g, cfg, NAMES).success
    wrong = judge(snap(CENTRE, -sign * far), EpisodeMemory(), g, cfg, NAMES)
    assert not wrong.success
    assert ("not pushed away" if action == "push" else "not pulled") in wrong.reason
    short = judge(snap(CENTRE, sign * (cfg.push_min_displacement - 0.001)), EpisodeMemory(), g, cfg, NAMES)
    assert not short.success and "of 5.0 cm" in short.reason
    moved_other = judge(snap(CENTRE, sign * far, other_moved=0.011), EpisodeMemory(), g, cfg, NAMES)
    assert not moved_other.success and "red block" in moved_other.reason


@pytest.mark.parametrize("action,sign", [("push", 1.0), ("pull", -1.0)])
def test_the_slide_goal_sits_on_the_side_the_slide_comes_from(action, sign):
    g, cfg = goal(action)
    assert g.point[0] == pytest.approx(CENTRE[0] + sign * cfg.push_reach)  # push_reach < 0: behind the centre
    terms = {}
    get_task(action).terms(terms, snap(CENTRE, sign * 0.03), g, cfg, None)
    assert terms["progress"] == pytest.approx(cfg.push_progress_weight * 0.03)
    terms = {}
    get_task(action).terms(terms, snap(CENTRE, -sign * 0.03), g, cfg, None)
    assert terms["progress"] == pytest.approx(-cfg.push_progress_weight * 0.03)


def test_a_pull_failure_is_filed_under_pull():
    from actionwords.stream import _reason_kind

    g, cfg = goal("pull")
    wrong = judge(snap(CENTRE, 0.06), EpisodeMemory(), g, cfg, NAMES).reason
    short = judge(snap(CENTRE, -0.03), EpisodeMemory(), g, cfg, NAMES).reason
    assert _reason_kind(wrong, "pull") == "pull: target pushed away from the robot"
    assert _reason_kind(short, "pull") == "pull: target moved too little"
    g, cfg = goal("push")
    assert _reason_kind(judge(snap(CENTRE, -0.06), EpisodeMemory(), g, cfg, NAMES).reason, "push") == \
        "push: target pulled towards the robot"


@pytest.mark.parametrize("action,sign", [("push", 1.0), ("pull", -1.0)])
def test_with_push_lift_the_goal_rises_once_the_slide_is_done_and_stays_up(action, sign):
    g, cfg = goal(action, push_lift=0.06)
    plain, _ = goal(action, push_lift=0.0)  # the default lifts too (push_lift 0.10)
    need = cfg.push_min_displacement
    for dx in (0.0, sign * (need - 0.002), -sign * (need + 0.01)):  # not yet, or the wrong way: the goal stays low
        s = snap(CENTRE, dx)
        assert np.array_equal(g.position(s), plain.position(s)) and not g.lifted
    done = snap(CENTRE, sign * (need + 0.001))
    assert g.position(done)[2] == pytest.approx(TOP[2] + 0.06)
    assert g.position(done)[:2] == pytest.approx(plain.position(done)[:2])  # straight up from where it was
    back = snap(CENTRE, sign * 0.01)  # the target pushed back afterwards: the goal stays up for the command
    assert g.lifted and g.position(back)[2] == pytest.approx(TOP[2] + 0.06)


def test_push_lift_margin_waits_for_that_much_more_slide():
    g, cfg = goal("push", push_lift=0.06, push_lift_margin=0.02)
    need = cfg.push_min_displacement
    assert not g.lifted and g.position(snap(CENTRE, need + 0.01))[2] < TOP[2]  # past the judge's 5 cm, not the margin
    assert g.position(snap(CENTRE, need + 0.021))[2] == pytest.approx(TOP[2] + 0.06) and g.lifted


def test_a_lifting_goal_asks_whether_to_lift_once_a_snapshot():
    g, cfg = goal("push")
    asked = []
    when = g.lift_when
    g.lift_when = lambda s, goal: asked.append(s) or when(s, goal)
    s = snap(CENTRE, 0.01)
    first = g.position(s)
    assert g.position(s) is first and len(asked) == 1  # read back, not asked again
    g.position(snap(CENTRE, 0.02))
    assert len(asked) == 2  # another snapshot asks again


@pytest.mark.parametrize("action,sign", [("push", 1.0), ("pull", -1.0)])
def test_the_goal_lifts_when_the_slide_reaches_exactly_what_it_needs(action, sign):
    g, cfg = goal(action, push_lift=0.06, push_min_displacement=0.0625)  # 0.3125 - 0.25: exact in binary
    assert g.position(snap(CENTRE, sign * 0.0625))[2] == pytest.approx(TOP[2] + 0.06) and g.lifted


@pytest.mark.parametrize("action", ["push", "pull"])
def test_without_push_outward_the_slide_goal_stays_on_the_x_axis(action):
    aside = np.array([0.1, -0.3, 0.8])  # a shoulder off the slide's x axis
    cfg = dataclasses.replace(RewardConfig(), push_outward=False)
    kept = Goal.make(action, TARGET, TOP, CENTRE, cfg, aside)
    np.testing.assert_array_equal(kept.point, Goal.make(action, TARGET, TOP, CENTRE, cfg).point)
    aimed = Goal.make(action, TARGET, TOP, CENTRE, RewardConfig(), aside)
    assert not np.allclose(aimed.point, kept.point)


def test_the_start_distance_is_computed_again_when_the_start_or_the_shoulder_is_replaced():
    from actionwords.tasks.push import start_distance

    g, _ = goal("push")
    assert start_distance(g) == pytest.approx(0.25)
    g.start = CENTRE + np.array([0.05, 0.0, 0.0])
    assert start_distance(g) == pytest.approx(0.3)
    g.shoulder = np.array([0.1, -0.09])
    assert start_distance(g) == pytest.approx(0.2)
