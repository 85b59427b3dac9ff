"""Success criteria at their thresholds, and the reward's shape, on hand-made snapshots."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers import first_success_config

from actionwords.rewards import EpisodeMemory, Goal, RewardConfig, Snapshot, hand_to_goal, reward_terms, success

CFG = first_success_config().env.reward  # the first-success protocol's rewards and success tests
EPS = 1e-4
TOP = np.array([0.25, -0.09, 0.606])
CENTRE = np.array([0.25, -0.09, 0.578])
TARGET = 1  # cylinder, in SHAPES order


def snap(hand, *, moved=(0.0, 0.0, 0.0), arm=(False, False, False), hand_touch=(False, False, False),
         fallen=(False, False, False)):
    positions = np.tile(CENTRE, (3, 1))
    positions[:, 0] -= np.asarray(moved)  # moved towards the robot along x
    return Snapshot(hand=np.asarray(hand, float), touch=float(any(hand_touch)), arm_contacts=np.array(arm),
                    hand_contacts=np.array(hand_touch), displacement=np.asarray(moved, float),
                    positions=positions, fallen=np.array(fallen))


def goal(action):
    return Goal.make(action, TARGET, TOP, CENTRE, CFG)


def memory(touched=(False, False, False)):
    m = EpisodeMemory()
    m.ever_touched = np.array(touched)
    return m


# ---------------------------------------------------------------------- point
def test_point_success_is_within_3_cm_of_the_spot_and_nothing_ever_touched():
    g = goal("point")
    spot = TOP + [0, 0, CFG.point_clearance]
    np.testing.assert_allclose(g.point, spot)
    assert success(snap(spot + [CFG.point_tolerance - EPS, 0, 0]), memory(), g, CFG)
    assert not success(snap(spot + [CFG.point_tolerance + EPS, 0, 0]), memory(), g, CFG)
    assert not success(snap(spot), memory(touched=(True, False, False)), g, CFG)


def test_point_distance_is_manhattan_touch_and_push_euclidean():
    s = snap(TOP + [CFG.point_clearance + 0.03, 0.04, 0])
    plain = Goal.make("point", TARGET, TOP, CENTRE, dataclasses.replace(CFG, point_cone=0.0))  # point without its funnel
    d = s.hand - plain.point
    assert hand_to_goal(s, plain) == pytest.approx(np.abs(d).sum())
    d = s.hand - goal("push").point
    assert hand_to_goal(s, goal("push")) == pytest.approx(np.linalg.norm(d))
    flat = Goal.make("touch", TARGET, TOP, CENTRE, dataclasses.replace(CFG, touch_cone=0.0))  # touch without its funnel
    assert hand_to_goal(s, flat) == pytest.approx(np.linalg.norm(s.hand - flat.point))


def test_point_funnel_raises_the_spot_with_horizontal_distance_and_leaves_success_alone():
    g = goal("point")
    assert CFG.point_cone > 0
    spot = g.point
    near = spot + [CFG.cone_radius - EPS, 0, 0]  # inside the flat centre: the plain Manhattan distance
    assert hand_to_goal(snap(near), g) == pytest.approx(CFG.cone_radius - EPS)
    far = spot + [0.10, 0, 0]  # 10 cm beyond: the spot the distance sees is cone x (10 - 2) cm higher
    rise = CFG.point_cone * (0.10 - CFG.cone_radius)
    assert hand_to_goal(snap(far), g) == pytest.approx(0.10 + rise)
    assert hand_to_goal(snap(far + [0, 0, rise]), g) == pytest.approx(0.10)  # at the raised spot's height
    # from 10 cm out, being high is better than being at the spot's own height
    assert hand_to_goal(snap(far + [0, 0, 0.04]), g) < hand_to_goal(snap(far), g)
    # success is judged at the spot itself, not at the raised one: 2.8 cm to the side is a success,
    # though the funnel's distance there (2.8 cm + 0.8 cm of rise) is beyond the 3 cm tolerance
    side = snap(spot + [0.028, 0, 0])
    assert hand_to_goal(side, g) > CFG.point_tolerance
    assert success(side, memory(), g, CFG)
    assert success(snap(spot + [0, 0, CFG.point_tolerance - EPS]), memory(), g, CFG)
    assert not success(snap(far + [0, 0, rise]), memory(), g, CFG)


# ---------------------------------------------------------------------- touch
def test_touch_success_needs_hand_contact_with_an_unmoved_target():
    g = goal("touch")
    on = dict(hand_touch=(False, True, False), arm=(False, True, False))
    assert success(snap(g.point, **on), memory((False, True, False)), g, CFG)
    assert not success(snap(g.point), memory(), g, CFG)  # no contact
    moved = (0.0, CFG.touch_max_displacement + EPS, 0.0)
    assert not success(snap(g.point, moved=moved, **on), memory((False, True, False)), g, CFG)
    almost = (0.0, CFG.touch_max_displacement - EPS, 0.0)
    assert success(snap(g.point, moved=almost, **on), memory((False, True, False)), g, CFG)


def test_touch_fails_if_another_object_was_touched_or_moved():
    g = goal("touch")
    on = dict(hand_touch=(False, True, False), arm=(False, True, False))
    assert not success(snap(g.point, **on), memory((True, True, False)), g, CFG)
    other = (CFG.touch_other_max_displacement + EPS, 0.0, 0.0)
    assert not success(snap(g.point, moved=other, **on), memory((False, True, False)), g, CFG)


# ----------------------------------------------------------------------- push
def test_push_success_is_5_cm_of_target_motion_with_the_others_in_place():
    g = goal("push")
    hand = CENTRE + [0.03, 0, 0]
    assert success(snap(hand, moved=(0.0, CFG.push_min_displacement + EPS, 0.0)), memory(), g, CFG)
    assert not success(snap(hand, moved=(0.0, CFG.push_min_displacement - EPS, 0.0)), memory(), g, CFG)
    other = (CFG.push_other_max_displacement + EPS, 0.06, 0.0)
    assert not success(snap(hand, moved=other), memory(), g, CFG)
    assert not success(snap(hand, moved=(0, 0.06, 0), fallen=(False, True, False)), memory(), g, CFG)


def test_push_goal_follows_the_target():
    g = goal("push")
    s0, s1 = snap(CENTRE), snap(CENTRE, moved=(0.0, 0.04, 0.0))
    np.testing.assert_allclose(g.position(s1) - g.position(s0), [-0.04, 0, 0])


# ------------------------------------------------------------------- rewards
def test_reward_grows_as_the_hand_nears_the_goal():
    for action in ("point", "touch", "push"):
        g = goal(action)
        far, near = snap(g.point + [0.1, 0, 0.05]), snap(g.point + [0.01, 0, 0])
        r_far = sum(reward_terms(far, g, CFG).values())
        r_near = sum(reward_terms(near, g, CFG).values())
        assert r_near > r_far, action


def test_penalties_of_the_paper():
    # point: any contact
    g = goal("point")
    assert reward_terms(snap(g.point, arm=(True, False, False)), g, CFG)["contact"] < 0
    # touch: wrong object, and pushing the target
    g = goal("touch")
    assert reward_terms(snap(g.point, arm=(True, False, False)), g, CFG)["wrong_object"] < 0
    assert reward_terms(snap(g.point, moved=(0, 0.03, 0)), g, CFG)["pushed_target"] < 0
    # push: touched but not pushed is penalised; pushed beyond the threshold at the goal pays
    g = goal("push")
    stuck = reward_terms(snap(g.point, arm=(False, True, False)), g, CFG)
    assert stuck["stuck"] < 0 and stuck["pushed"] == 0
    done = snap(g.point + [-0.06, 0, 0], moved=(0, 0.06, 0), arm=(False, True, False))
    assert reward_terms(done, g, CFG)["pushed"] > 0


def test_approach_term_rewards_the_step_towards_the_goal():
    g = goal("touch")
    s = snap(g.point + [0.05, 0, 0])
    assert reward_terms(s, g, CFG, last_distance=0.06)["approach"] > 0
    assert reward_terms(s, g, CFG, last_distance=0.04)["approach"] < 0


def test_approach_gamma_makes_the_approach_term_potential_based():
    """At approach_gamma = g the term is g Phi(s') - Phi(s) with Phi = -w_approach d / d_scale: it sums to
    the potential's ends over any path, so a detour and a straight approach between the same ends earn the same
    discounted total; at 1 a detour costs (1 - g) Phi a step more."""
    g = goal("push")  # no funnel: the distance is the plain one
    gamma = 0.7
    cfg = dataclasses.replace(CFG, approach_gamma=gamma)
    phi = lambda d: -cfg.w_approach * d / cfg.distance_scale  # noqa: E731

    def discounted(path, config):
        total, last = 0.0, path[0]
        for k, up in enumerate(path[1:]):
            s = snap(g.point + [0, 0, up])
            assert hand_to_goal(s, g) == pytest.approx(up)
            total += gamma ** k * reward_terms(s, g, config, last_distance=last)["approach"]
            last = hand_to_goal(s, g)
        return total

    straight, detour = [0.10, 0.05, 0.02, 0.02], [0.10, 0.14, 0.06, 0.02]
    ends = gamma ** 3 * phi(0.02) - phi(0.10)
    assert discounted(straight, cfg) == pytest.approx(ends)
    assert discounted(detour, cfg) == pytest.approx(ends)
    assert discounted(detour, CFG) < discounted(straight, CFG)  # the default charges the detour
    with pytest.raises(ValueError, match="approach_gamma"):
        dataclasses.replace(CFG, approach_gamma=1.5).validate()


def test_touch_cone_makes_the_goal_rise_with_horizontal_distance_beyond_its_radius():
    cfg = dataclasses.replace(CFG, touch_cone=1.0, cone_radius=0.02)
    g = Goal.make("touch", TARGET, TOP, CENTRE, cfg)
    # within the radius the funnel is flat: the distance is the plain Euclidean one
    near = snap(g.point + [0.015, 0.0, 0.01])
    assert hand_to_goal(near, g) == pytest.approx(np.linalg.norm([0.015, 0.0, 0.01]))
    # 6 cm away horizontally the goal sits 4 cm higher: a hand there, 4 cm up, is on the funnel
    above = snap(g.point + [0.0, 0.06, 0.04])
    level = snap(g.point + [0.0, 0.06, 0.0])
    assert hand_to_goal(above, g) == pytest.approx(0.06)
    assert hand_to_goal(level, g) > hand_to_goal(above, g)  # coming in at the top's height is worse
    # success does not read the funnel
    on = dict(hand_touch=(False, True, False), arm=(False, True, False))
    assert success(snap(g.point, **on), memory((False, True, False)), g, cfg)
    # each action reads its own funnel
    assert Goal.make("point", TARGET, TOP, CENTRE, dataclasses.replace(CFG, point_cone=0.0)).cone == 0.0
    assert Goal.make("push", TARGET, TOP, CENTRE, cfg).cone == 0.0  # push has no funnel


def test_push_contact_is_taxed_only_in_steps_where_the_target_does_not_move():
    g = goal("push")
    on = dict(arm=(False, True, False))
    before = np.array([0.0, 0.02, 0.0])
    moving = snap(g.point, moved=(0.0, 0.02 + 2 * CFG.push_stuck_step, 0.0), **on)
    still = snap(g.point, moved=(0.0, 0.02, 0.0), **on)
    assert reward_terms(moving, g, CFG, last_displacement=before)["stuck"] == 0
    assert reward_terms(still, g, CFG, last_displacement=before)["stuck"] < 0
    # with push_stuck_step = 0 every step of contact below the threshold is taxed
    every = dataclasses.replace(CFG, push_stuck_step=0.0)
    assert reward_terms(moving, Goal.make("push", TARGET, TOP, CENTRE, every), every, last_displacement=before)["stuck"] < 0


def test_a_brush_within_the_step_is_penalised_like_the_success_test_counts_it():
    brushed = snap(TOP + [0, 0, 0.05])
    brushed.arm_contacts_step = np.array([True, False, False])  # touched the block in mid-step only
    for action, term in (("point", "contact"), ("touch", "wrong_object"), ("push", "wrong_object")):
        assert reward_terms(brushed, goal(action), CFG)[term] < 0, action
    m = memory()
    m.update(brushed)
    assert m.ever_touched[0]


# -- the config's ranges at their edges, and its messages word for word ------------------------------------------


def test_reward_config_offsets_may_be_negative_and_nothing_else():
    for key in ("touch_clearance", "push_reach", "push_height", "pull_stage_low_lift"):
        dataclasses.replace(RewardConfig(), **{key: -0.01}).validate()
    # the keys after the optional pull offsets (left at None) are checked too
    for key in ("point_tolerance", "stage_rise_back", "window_other_max_displacement", "point_clearance"):
        with pytest.raises(ValueError) as err:
            dataclasses.replace(RewardConfig(), **{key: -0.01}).validate()
        assert str(err.value) == f"reward.{key} must be a finite number >= 0, got -0.01"
    with pytest.raises(ValueError) as err:
        dataclasses.replace(RewardConfig(), stage_still=float("nan")).validate()
    assert str(err.value) == "reward.stage_still must be a finite number >= 0, got nan"


@pytest.mark.parametrize("key", ["distance_scale", "near_scale", "touch_roll_step"])
def test_reward_config_scales_must_be_positive(key):
    with pytest.raises(ValueError) as err:
        dataclasses.replace(RewardConfig(), **{key: 0.0}).validate()
    assert str(err.value) == ("reward.distance_scale, reward.near_scale and reward.touch_roll_step must be > 0")
    dataclasses.replace(RewardConfig(), **{key: 1e-6}).validate()


def test_reward_config_stage_counts_start_at_one():
    base = RewardConfig()
    dataclasses.replace(base, stage_patience=1, stage_still_steps=1, stage_still_after=1).validate()
    for bad in ({"stage_patience": 0}, {"stage_patience": 2.5}, {"stage_radius": 0.0}):
        with pytest.raises(ValueError) as err:
            dataclasses.replace(base, **bad).validate()
        assert str(err.value) == "reward.stage_radius must be > 0 and reward.stage_patience a whole number >= 1"
    for key in ("stage_still_steps", "stage_still_after"):
        for value in (0, 1.5):
            with pytest.raises(ValueError) as err:
                dataclasses.replace(base, **{key: value}).validate()
            assert str(err.value) == f"reward.{key} must be a whole number >= 1"


def test_judge_without_names_names_the_papers_shapes():
    from actionwords.rewards import SHAPES, judge

    g = goal("touch")
    far = snap([0.5, 0.5, 0.5], moved=(0.0, 0.03, 0.0))  # the hand far from its target; the cylinder moved
    assert judge(far, memory(), g, CFG) == judge(far, memory(), g, CFG, SHAPES)
    assert not judge(far, memory(), g, CFG).success
