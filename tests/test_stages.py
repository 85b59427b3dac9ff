"""Staged goals (``env.stages``): the stages' points, how a stage ends, the path distance, the stage input."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from actionwords.config import Config, with_overrides
from actionwords.rewards import RewardConfig, hand_to_goal
from actionwords.tasks import Goal, Snapshot, get_task
from actionwords.tasks.base import STAGE_KINDS, Stages
from actionwords.world.env import ICubTableEnv

P = [np.array([0.0, 0.0, 0.5]), np.array([0.25, 0.0, 0.5])]
GOAL = np.array([0.25, 0.0, 0.25])


def stages(radius=0.0625, patience=5):
    return Stages([0, 1], [p.copy() for p in P], GOAL, radius, patience)


def test_the_path_distance_is_the_way_left_through_the_points():
    s = stages()
    assert s.rest == [0.5, 0.25]
    hand = np.array([0.0, 0.0, 0.25])
    assert s.distance(hand) == 0.25 + 0.5 and s.kind == 0
    s.advance(np.array([0.0, 0.0, 0.4375 + 1e-9]))  # just inside the radius of the first point
    assert s.k == 1 and s.kind == 1 and s.steps_in == 0
    assert s.distance(np.array([0.25, 0.0, 0.75])) == 0.25 + 0.25
    s.advance(P[1])
    assert s.distance(P[1]) is None and s.kind == STAGE_KINDS.index("goal")


def test_a_stage_ends_after_its_patience_and_never_comes_back():
    s = stages(patience=3)
    far = np.array([1.0, 1.0, 1.0])
    s.advance(far)
    s.advance(far)
    assert s.k == 0
    s.advance(far)  # the third step in the stage
    assert s.k == 1 and s.steps_in == 0
    s.advance(P[0])  # back at the first point: the second stage holds
    assert s.k == 1
    s.advance(far, step=False)  # no step passed: patience does not run
    assert s.steps_in == 1


def test_a_stage_ends_inside_its_radius_not_on_it():
    s = Stages([0, 1], [p.copy() for p in P], GOAL, 0.125, 20)
    s.advance(P[0] + np.array([0.125, 0.0, 0.0]), step=False)  # exactly the radius away
    assert s.k == 0
    s.advance([0.0, 0.0, 0.5 - 0.125 + 2.0 ** -20], step=False)  # a list of numbers is read as well
    assert s.k == 1
    rise = Stages([0, 1], [p.copy() for p in P], GOAL, 0.125, 20, rise_height=True)
    rise.advance(np.array([0.3, 0.2, 0.375]), step=False)  # exactly the radius under the rise's height
    assert rise.k == 0
    rise.advance(np.array([0.3, 0.2, 0.375 + 2.0 ** -20]), step=False)
    assert rise.k == 1


def test_planning_skips_the_stages_already_reached():
    s = stages()
    s.advance(P[0], step=False)
    assert s.k == 1 and s.steps_in == 0


def test_the_reward_distance_reads_the_stages_until_the_goal():
    g = Goal.make("touch", 1, np.array([0.25, 0.0, 0.25]), np.array([0.25, 0.0, 0.2]), RewardConfig())
    snap = Snapshot(hand=np.array([0.0, 0.0, 0.25]), touch=0.0, arm_contacts=np.zeros(3, bool),
                    hand_contacts=np.zeros(3, bool), displacement=np.zeros(3), positions=np.zeros((3, 3)),
                    fallen=np.zeros(3, bool))
    plain = hand_to_goal(snap, g)
    g.stages = Stages([1], [np.array([0.25, 0.0, 0.5])], g.point, 0.02, 20)
    assert hand_to_goal(snap, g) == pytest.approx(math.dist(snap.hand, [0.25, 0.0, 0.5]) + 0.5 - g.point[2])
    g.stages.advance(np.array([0.25, 0.0, 0.5]))
    assert hand_to_goal(snap, g) == plain


@pytest.mark.parametrize("action", ["point", "touch"])
def test_point_and_touch_rise_from_below_then_go_over_the_goal(action):
    cfg = RewardConfig()
    top, centre = 0.2, np.array([0.25, 0.1, 0.17])
    g = Goal.make(action, 0, np.array([0.25, 0.1, top]), centre, cfg, np.zeros(2))
    low = np.array([0.1, -0.1, 0.22])
    kinds, points = get_task(action).stages(g, low, top, centre, cfg)
    assert [STAGE_KINDS[k] for k in kinds] == ["rise", "over"]
    np.testing.assert_allclose(points[0], [0.1, -0.1, top + cfg.stage_height])
    np.testing.assert_allclose(points[1], [g.point[0], g.point[1], max(top + cfg.stage_height, g.point[2])])
    flat = RewardConfig(stage_height=0.125, stage_radius=0.0625)  # (values exact in binary)
    low_top = Goal.make(action, 0, np.array([0.25, 0.1, 0.25]), centre, flat, np.zeros(2))
    edge = np.array([0.1, -0.1, 0.25 + 0.125 - 0.0625])  # exactly a radius under the travel height: no rise
    assert [STAGE_KINDS[k] for k in get_task(action).stages(low_top, edge, 0.25, centre, flat)[0]] == ["over"]
    high = np.array([0.1, -0.1, top + cfg.stage_height])
    assert [STAGE_KINDS[k] for k in get_task(action).stages(g, high, top, centre, cfg)[0]] == ["over"]


@pytest.mark.parametrize("action", ["point", "touch", "push"])
def test_a_rise_with_a_withdrawal_climbs_back_towards_the_shoulder(action):
    cfg = RewardConfig(stage_rise_back=0.05)
    top, centre = 0.2, np.array([0.3, 0.4, 0.17])
    g = Goal.make(action, 0, np.array([*centre[:2], top]), centre, cfg, np.zeros(2))
    hand = np.array([0.3, 0.4, 0.18])  # 50 cm from the shoulder, on the line (0.6, 0.8)
    kinds, points = get_task(action).stages(g, hand, top, centre, cfg)
    assert STAGE_KINDS[kinds[0]] == "rise"
    np.testing.assert_allclose(points[0], [0.27, 0.36, top + cfg.stage_height])
    near = np.array([0.03, 0.04, 0.18])  # 5 cm from it: the point stops over the shoulder, not beyond
    np.testing.assert_allclose(get_task(action).stages(g, near, top, centre, cfg)[1][0], [0.0, 0.0, top + 0.06])
    aside = Goal.make(action, 0, np.array([*centre[:2], top]), centre, cfg, np.array([0.1, -0.2]))
    towards = np.array([0.1 - 0.3, -0.2 - 0.4]) / math.hypot(0.2, 0.6)
    np.testing.assert_allclose(get_task(action).stages(aside, hand, top, centre, cfg)[1][0],
                               [*(hand[:2] + 0.05 * towards), top + cfg.stage_height])
    over = np.array([0.1, -0.2, 0.18])  # straight over the shoulder: nowhere to withdraw to
    np.testing.assert_allclose(get_task(action).stages(aside, over, top, centre, cfg)[1][0],
                               [0.1, -0.2, top + cfg.stage_height])
    unplaced = Goal.make(action, 0, np.array([*centre[:2], top]), centre, cfg)  # no shoulder: straight up
    np.testing.assert_allclose(get_task(action).stages(unplaced, hand, top, centre, cfg)[1][0],
                               [0.3, 0.4, top + cfg.stage_height])


@pytest.mark.parametrize("action, sign", [("push", 1.0), ("pull", -1.0)])
def test_a_slide_comes_down_behind_the_target_on_the_side_it_moves_from(action, sign):
    cfg = RewardConfig()
    top, centre = 0.2, np.array([0.3, 0.4, 0.17])
    shoulder = np.array([0.0, 0.0])
    g = Goal.make(action, 0, np.array([*centre[:2], top]), centre, cfg, shoulder)
    kinds, points = get_task(action).stages(g, np.array([0.0, 0.0, 0.5]), top, centre, cfg)
    assert [STAGE_KINDS[k] for k in kinds] == ["over", "behind", "low"]
    np.testing.assert_allclose(points[0], [0.3, 0.4, top + cfg.stage_height])
    u = sign * np.array([0.6, 0.8])  # the slide's direction: away from the shoulder (push), towards it (pull)
    behind = centre[:2] - cfg.stage_behind * u
    np.testing.assert_allclose(points[1], [*behind, top + cfg.stage_behind_height])
    low = centre[2] + min(cfg.stage_low_lift, top - centre[2] - cfg.stage_low_under_top)
    np.testing.assert_allclose(points[2], [*behind, low])
    flat = top - 0.01  # a low shape: the slide starts stage_low_under_top under its top, lower than stage_low_lift
    _, points = get_task(action).stages(g, np.array([0.0, 0.0, 0.5]), flat, centre, cfg)
    np.testing.assert_allclose(points[2], [*behind, flat - cfg.stage_low_under_top])
    assert low == pytest.approx(centre[2] + 0.025)


def test_a_pull_can_have_its_own_drag_height_distance_and_line():
    top, centre = 0.2, np.array([0.3, 0.4, 0.17])
    shoulder = np.array([0.0, 0.0])
    own = dataclasses.replace(RewardConfig(), pull_stage_behind=0.04, pull_stage_low_lift=-0.01, pull_straight=True)
    for action, cfg in (("push", own), ("pull", own), ("pull", RewardConfig())):
        g = Goal.make(action, 0, np.array([*centre[:2], top]), centre, cfg, shoulder)
        _, points = get_task(action).stages(g, np.array([0.0, 0.0, 0.5]), top, centre, cfg)
        if action == "push" or cfg is not own:  # push keeps the shared stages; pull without its own keys too
            u = (1.0 if action == "push" else -1.0) * np.array([0.6, 0.8])
            np.testing.assert_allclose(points[2], [*(centre[:2] - 0.03 * u), centre[2] + 0.025])
        else:  # 4 cm beyond the centre straight along x, 1 cm below the centre; the goal on that line too
            np.testing.assert_allclose(points[2], [0.34, 0.4, 0.16])
            np.testing.assert_allclose(g.point, [0.32, 0.4, 0.17])
    with pytest.raises(ValueError, match="pull_stage_behind"):
        dataclasses.replace(RewardConfig(), pull_stage_behind=-0.01).validate()
    RewardConfig().validate()  # None: as push


def test_the_env_shows_the_stage_as_five_inputs_and_waits_out_a_stage():
    env = ICubTableEnv()  # staged goals are the default
    assert env.observation_space.shape == (19,) and env.blocks[-2:] == (("stage", 5), ("stage_offset", 3))
    obs, info = env.reset(seed=3, options={"action": "push", "slot": "left", "arm": "rest"})
    assert obs[11:16].sum() == 1.0 and STAGE_KINDS[int(np.argmax(obs[11:16]))] == info["stage"] == "rise"
    first = env.goal.stages.k
    patience = env.config.reward.stage_patience
    for step in range(patience):  # the arm held still: the stage ends by patience, on its last step
        assert env.goal.stages.k == first
        obs, _, _, _, info = env.step(np.zeros(4))
        # a stage that ends by waiting pays nothing for it: the approach is the progress towards the new stage
        assert abs(info["reward_approach"]) < 0.05
    assert env.goal.stages.k == first + 1 and info["stage"] == "over" and obs[11 + 1] == 1.0
    plain = ICubTableEnv(with_overrides(Config(), {"env.stages": False}).env)  # the paper's inputs
    obs, info = plain.reset(seed=3, options={"action": "push", "slot": "left"})
    assert obs.shape == (11,) and "stage" not in info and plain.goal.stages is None


def test_stage_settings_are_checked():
    with pytest.raises(ValueError, match="stage_patience"):
        with_overrides(Config(), {"env.reward.stage_patience": 0})
    with pytest.raises(ValueError, match="stage_radius"):
        with_overrides(Config(), {"env.reward.stage_radius": 0.0})


def test_a_run_from_before_staged_goals_loads_with_the_papers_inputs(tmp_path):
    import json

    from actionwords.experiment.runs import load_config_file

    values = json.loads(Config().to_json())
    del values["env"]["stages"]  # written before staged goals existed
    (tmp_path / "config.json").write_text(json.dumps(values))
    old = load_config_file(tmp_path / "config.json")
    assert old.env.stages is False and ICubTableEnv(old.env).observation_space.shape == (11,)
    (tmp_path / "config.json").write_text(Config().to_json())
    assert load_config_file(tmp_path / "config.json").env.stages is True


def test_a_run_from_before_the_stage_offset_loads_without_it(tmp_path):
    import json

    from actionwords.experiment.runs import load_config_file

    values = json.loads(Config().to_json())
    del values["env"]["observe_stage_offset"]  # written before the stage offset existed
    (tmp_path / "config.json").write_text(json.dumps(values))
    old = load_config_file(tmp_path / "config.json")
    assert old.env.observe_stage_offset is False and ICubTableEnv(old.env).observation_space.shape == (16,)
    (tmp_path / "config.json").write_text(Config().to_json())
    assert ICubTableEnv(load_config_file(tmp_path / "config.json").env).observation_space.shape == (19,)


def test_two_offset_scales_give_two_blocks_of_three():
    env = ICubTableEnv(with_overrides(Config(), {"env.stage_offset_scales": [0.1, 0.03]}).env)
    assert env.blocks[-1] == ("stage_offset", 6) and env.observation_space.shape == (22,)
    obs, _ = env.reset(seed=1, options={"action": "point", "slot": "left"})
    diff = env.world.hand_position() - env.goal.sent_to(env.snapshot())
    np.testing.assert_allclose(obs[-6:], np.concatenate([np.tanh(diff / 0.1), np.tanh(diff / 0.03)]))


def test_a_stage_reached_ends_and_a_changed_command_lays_out_its_own():
    env = ICubTableEnv()
    env.reset(seed=5, options={"action": "touch", "slot": "middle", "arm": "rest"})
    stages = env.goal.stages
    first = stages.k
    point = stages.points[first]
    stages.advance(point + np.array([0.0, 0.0, 0.019]), step=False)  # within the 2 cm radius
    assert stages.k == first + 1 and stages.steps_in == 0
    for _ in range(3):
        env.step(np.zeros(4))
    assert stages.steps_in == 3
    env.set_command("push", "left")  # mid-window: a new goal with stages of its own, from the hand as it is
    assert env.goal.stages is not stages and env.goal.stages.steps_in == 0
    kinds = [STAGE_KINDS[k] for k in env.goal.stages.kinds]
    assert kinds[-3:] == ["over", "behind", "low"]
    obs = env.observe()
    assert obs[11 + env.goal.stages.kind] == 1.0 and obs[11:16].sum() == 1.0


def test_a_run_folder_from_before_staged_goals_evaluates_to_its_own_metrics(tmp_path):
    """An 11-input run whose config.json has no ``env.stages`` (as one written before staged goals) loads with
    the paper's inputs and re-evaluates to its metrics.json."""
    import json
    from pathlib import Path

    from actionwords.config import load_config
    from actionwords.experiment.evaluate import evaluate_run
    from actionwords.experiment.train import train_run

    paper = Path(__file__).resolve().parents[1] / "configs" / "paper_inputs.toml"
    out = train_run(load_config(paper, seed=2, quick_budget=True), tmp_path / "run", progress=False)
    values = json.loads((out / "config.json").read_text())
    del values["env"]["stages"]
    (out / "config.json").write_text(json.dumps(values))
    from actionwords.jsonio import dumps

    assert json.loads(dumps(evaluate_run(out))) == json.loads((out / "metrics.json").read_text())


def test_with_a_stillness_test_a_stage_ends_once_the_arm_has_stopped_short():
    far = np.array([1.0, 1.0, 1.0])
    s = Stages([0, 1], [p.copy() for p in P], GOAL, 0.0625, 50, still=0.01, still_steps=2, still_after=3)
    s.advance(far)  # steps_in 1: no step to compare with yet
    s.advance(far)  # steps_in 2, one still step
    assert s.k == 0
    s.advance(far)  # steps_in 3, two still steps in a row: stopped short
    assert s.k == 1 and s.steps_in == 0 and s.still_run == 0
    moving = [far + np.array([0.02 * i, 0.0, 0.0]) for i in range(1, 6)]
    for hand in moving:  # a fingertip that keeps moving stays in its stage
        s.advance(hand)
    assert s.k == 1
    counted = Stages([0, 1], [p.copy() for p in P], GOAL, 0.0625, 50, still=0.0625, still_steps=3, still_after=1)
    for _ in range(3):  # one still step less than still_steps: the first step has nothing to compare with
        counted.advance(far)
    assert counted.k == 0 and counted.still_run == 2
    counted.advance(far)
    assert counted.k == 1
    edge = far + np.array([0.0625, 0.0, 0.0])  # exactly ``still`` from the last position: a move, not a still step
    counted.advance(edge)
    assert counted.still_run == 0
    for _ in range(2):
        counted.advance(edge)
    assert counted.k == 1 and counted.still_run == 2
    counted.advance(edge)
    assert counted.k == 2
    defaults = stages()
    assert (defaults.still, defaults.still_steps, defaults.still_after) == \
        (RewardConfig().stage_still, RewardConfig().stage_still_steps, RewardConfig().stage_still_after)
    plain = stages(patience=50)  # still = 0, the default: only the radius and the patience end a stage
    for _ in range(10):
        plain.advance(far)
    assert plain.k == 0
    with pytest.raises(ValueError, match="stage_still_steps"):
        with_overrides(Config(), {"env.reward.stage_still_steps": 0})


def test_a_slide_started_behind_its_target_may_go_straight_down_behind_it():
    cfg = RewardConfig(stage_direct_behind=True)
    top, centre = 0.2, np.array([0.3, 0.4, 0.17])
    g = Goal.make("push", 0, np.array([*centre[:2], top]), centre, cfg, np.array([0.0, 0.0]))
    near, beyond = np.array([0.15, 0.2, 0.5]), np.array([0.45, 0.6, 0.5])  # before and past it, seen from the shoulder
    kinds, _ = get_task("push").stages(g, near, top, centre, cfg)
    assert [STAGE_KINDS[k] for k in kinds] == ["behind", "low"]
    kinds, _ = get_task("push").stages(g, np.array([*centre[:2], 0.5]), top, centre, cfg)
    assert [STAGE_KINDS[k] for k in kinds] == ["over", "behind", "low"]  # level with the centre: not behind it yet
    kinds, _ = get_task("push").stages(g, beyond, top, centre, cfg)
    assert [STAGE_KINDS[k] for k in kinds] == ["over", "behind", "low"]
    kinds, _ = get_task("pull").stages(g, beyond, top, centre, cfg)  # a pull comes from beyond: already there
    assert [STAGE_KINDS[k] for k in kinds] == ["behind", "low"]
    kinds, _ = get_task("push").stages(g, near, top, centre, RewardConfig())  # off, the default
    assert [STAGE_KINDS[k] for k in kinds] == ["over", "behind", "low"]


def test_the_offset_from_where_the_fingertip_is_sent_is_plain_unless_shaped():
    g = Goal.make("touch", 0, np.array([0.25, 0.0, 0.2]), np.array([0.25, 0.0, 0.17]), RewardConfig())  # a funnel
    hand = np.array([0.1, 0.1, 0.3])
    s = Snapshot(hand=hand, touch=0.0, arm_contacts=np.zeros(3, bool), hand_contacts=np.zeros(3, bool),
                 displacement=np.zeros(3), positions=np.zeros((3, 3)), fallen=np.zeros(3, bool))
    plain = hand - g.position(s)
    np.testing.assert_array_equal(g.offset_from_sent(s), plain)
    shaped = g.offset_from_sent(s, shaped=True)
    assert shaped[:2] == pytest.approx(plain[:2]) and shaped[2] < plain[2]  # the funnel lowers the fingertip


def test_a_rise_that_asks_only_for_its_height_ends_at_that_height_wherever_the_fingertip_is():
    s = Stages([0, 1], [np.array([0.0, 0.0, 0.5]), np.array([0.3, 0.0, 0.5])], np.array([0.3, 0.0, 0.3]), 0.02, 20,
               rise_height=True)
    assert s.distance(np.array([0.0, 0.0, 0.3])) == pytest.approx(0.2 + 0.3 + 0.2)  # climb, over, down
    assert s.distance(np.array([0.1, 0.0, 0.4])) == pytest.approx(0.1 + 0.2 + 0.2)  # moving on while climbing
    s.advance(np.array([0.1, 0.0, 0.47]))
    assert s.k == 0
    s.advance(np.array([0.2, 0.0, 0.49]))  # at the height, 20 cm from the point above the start
    assert s.k == 1
    higher = Stages([0, 1], [np.array([0.0, 0.0, 0.5]), np.array([0.3, 0.0, 0.6])], np.array([0.3, 0.0, 0.3]), 0.02,
                    20, rise_height=True)  # the climb is to the rise's own height, then on to the next point
    assert higher.distance(np.array([0.0, 0.0, 0.3])) == pytest.approx(0.2 + math.hypot(0.3, 0.1) + 0.3)
    alone = Stages([0], [np.array([0.0, 0.0, 0.5])], np.array([0.3, 0.0, 0.5]), 0.02, 20, rise_height=True)
    assert alone.distance(np.array([0.0, 0.0, 0.3])) == pytest.approx(0.2 + 0.3)  # a rise alone: then the goal
    point = stages()  # the default: the point straight above the start
    point.advance(np.array([0.2, 0.0, 0.49]))
    assert point.k == 0


def test_the_target_offset_input_is_the_fingertip_from_the_targets_centre_now():
    env = ICubTableEnv(with_overrides(Config(), {"env.observe_offset": True}).env)
    assert [name for name, _ in env.blocks] == ["arm", "touch", "action", "target", "offset", "stage", "stage_offset"]
    obs, _ = env.reset(seed=2, options={"action": "push", "slot": "middle"})
    offset = obs[11:14]
    w = env.world
    expected = np.clip((w.hand_position() - w.object_positions()[env.goal.target]) / 0.25, -1.0, 1.0)
    np.testing.assert_allclose(offset, expected)
    assert obs.shape == (22,) and np.count_nonzero(offset) == 3
    # a localizer that points elsewhere: the offset is that of the object it points at, as the eye would see it
    obs, _ = env.reset(seed=2, options={"action": "push", "slot": "middle", "target_code": np.array([0.1, 0.2, 0.7])})
    seen = w.shapes.index(w.shape_in_slot(2))
    np.testing.assert_allclose(obs[11:14], np.clip((w.hand_position() - w.object_positions()[seen]) / 0.25, -1, 1))
    assert seen != env.goal.target


def test_the_stage_offset_input_is_the_fingertip_from_the_point_of_its_stage():
    env = ICubTableEnv(with_overrides(Config(), {"env.episode_steps": 100}).env)
    assert env.blocks[-2:] == (("stage", 5), ("stage_offset", 3))
    obs, _ = env.reset(seed=3, options={"action": "push", "slot": "left", "arm": "rest"})
    stages, w = env.goal.stages, env.world
    seen = []
    for _ in range(100):  # the arm held still: each stage is waited out
        point = stages.points[stages.k] if stages.k < len(stages.points) else env.goal.position(env.snapshot())
        np.testing.assert_allclose(obs[-3:], np.tanh((w.hand_position() - point) / 0.1))
        seen.append(stages.name)
        obs, *_ = env.step(np.zeros(4))
    assert {"rise", "over", "behind", "low", "goal"} <= set(seen)  # every stage, the goal's point last


def test_a_shaped_stage_offset_sees_the_goal_through_the_funnel():
    plain = ICubTableEnv(Config().env)
    shaped = ICubTableEnv(with_overrides(Config(), {"env.stage_offset_shaped": True}).env)
    obs = {}
    for name, env in (("plain", plain), ("shaped", shaped)):
        env.reset(seed=2, options={"action": "touch", "slot": "right", "arm": "rest"})
        before = env.observe()[-3:]
        env.goal.stages.k = len(env.goal.stages.points)  # the goal stage
        obs[name] = (before, env.observe()[-3:])
    np.testing.assert_array_equal(obs["plain"][0], obs["shaped"][0])  # before the goal stage: the same
    hand, goal = plain.world.hand_position(), plain.goal
    diff = hand - goal.point
    lift = goal.cone * (math.hypot(diff[0], diff[1]) - goal.cone_radius)
    assert lift > 0.05  # the hand starts far from the target: the funnel lifts the goal
    np.testing.assert_allclose(obs["plain"][1], np.tanh(diff / 0.1))
    np.testing.assert_allclose(obs["shaped"][1], np.tanh((diff - [0.0, 0.0, lift]) / 0.1))


def test_the_stage_offset_follows_the_object_the_target_code_points_at():
    env = ICubTableEnv(Config().env)
    told = {"action": "touch", "slot": "middle", "scene": env.vocab.scene_at(4)}
    wrong, _ = env.reset(seed=2, options={**told, "target_code": np.array([0.1, 0.2, 0.7])})
    right, _ = env.reset(seed=2, options={**told, "slot": "right"})
    np.testing.assert_array_equal(wrong[-3:], right[-3:])  # the sub-goals of the right slot, not of the truth
    truth, _ = env.reset(seed=2, options=told)
    assert not np.allclose(truth[-3:], wrong[-3:])
    env2 = ICubTableEnv(Config().env)
    env.reset(seed=2, options={**told, "target_code": np.array([0.1, 0.2, 0.7])})
    env2.reset(seed=2, options={**told, "slot": "right"})
    a = np.array([0.3, -0.2, 0.1, 0.2])
    for _ in range(25):  # the seen goal's stages advance as the arm moves, into the goal stage
        wrong, *_ = env.step(a)
        right, *_ = env2.step(a)
        np.testing.assert_array_equal(wrong[-3:], right[-3:])
    assert env2.goal.stages.name == "goal"


def test_without_stages_there_is_no_stage_offset_and_the_observation_is_the_papers():
    env = ICubTableEnv(with_overrides(Config(), {"env.stages": False}).env)
    assert env.config.observe_stage_offset  # the default, which needs a stage to read
    assert [name for name, _ in env.blocks] == ["arm", "touch", "action", "target"]
    assert env.observation_space.shape == (11,)


def test_the_stage_time_input_counts_the_steps_in_the_stage_against_its_patience():
    env = ICubTableEnv(with_overrides(Config(), {"env.observe_stage_time": True}).env)
    assert env.blocks[-3:] == (("stage", 5), ("stage_time", 1), ("stage_offset", 3))
    obs, _ = env.reset(seed=3, options={"action": "push", "slot": "left", "arm": "rest"})
    at = env._slices["stage_time"].start
    assert obs[at] == 0.0
    for step in range(1, 6):
        obs, *_ = env.step(np.zeros(4))
        assert obs[at] == pytest.approx(step / env.config.reward.stage_patience)


def test_the_target_motion_input_is_how_far_the_seen_object_moved_since_the_command():
    env = ICubTableEnv(with_overrides(Config(), {"env.observe_target_motion": True}).env)
    assert env.blocks[-1] == ("target_motion", 3)
    told = {"action": "touch", "slot": "middle", "scene": env.vocab.scene_at(4), "arm": "rest"}
    obs, _ = env.reset(seed=2, options=told)
    w = env.world
    np.testing.assert_allclose(obs[-3:], 0.0, atol=1e-6)  # nothing has moved yet
    for slot, code in (("middle", None), ("right", np.array([0.1, 0.2, 0.7]))):  # the commanded object, then the
        obs, _ = env.reset(seed=2, options={**told, "target_code": code})   # one a wrong code points at
        seen = w.shapes.index(w.shape_in_slot(slot))
        adr = w._obj_qadr[w.shapes[seen]]
        w.data.qpos[adr:adr + 2] += (0.03, -0.01)  # it slid 3 cm away from the robot and 1 cm to its right
        mujoco.mj_forward(w.model, w.data)
        moved = w.object_positions()[seen] - w.start_positions[seen]
        np.testing.assert_allclose(moved[:2], (0.03, -0.01), atol=1e-9)
        np.testing.assert_allclose(env.observe()[-3:], np.tanh(moved / 0.02))
    with pytest.raises(ValueError, match="target_motion_scale"):
        with_overrides(Config(), {"env.target_motion_scale": 0.0})


def test_the_obstacle_input_is_the_fingertip_from_the_nearest_object_that_is_not_the_seen_one():
    env = ICubTableEnv(with_overrides(Config(), {"env.observe_obstacle": True, "env.obstacle_scale": 0.05}).env)
    assert env.blocks[-1] == ("obstacle", 3)
    told = {"action": "touch", "slot": "middle", "scene": env.vocab.scene_at(4), "arm": "rest"}
    obs, _ = env.reset(seed=2, options=told)
    w = env.world
    hand, centres = w.hand_position(), w.object_positions()
    seen = w.shapes.index(w.shape_in_slot("middle"))
    others = [i for i in range(len(centres)) if i != seen]
    near = min(others, key=lambda i: np.linalg.norm(hand - centres[i]))
    np.testing.assert_allclose(obs[-3:], np.tanh((hand - centres[near]) / 0.05))
    # the object the code points at is left out even when it is the nearest: a command for the nearest one's slot
    slot = w.layout.slot_names[w.scene.shapes.index(w.shapes[near])]
    obs, _ = env.reset(seed=2, options={**told, "slot": slot})
    second = min((i for i in range(len(centres)) if i != near), key=lambda i: np.linalg.norm(hand - centres[i]))
    np.testing.assert_allclose(obs[-3:], np.tanh((hand - centres[second]) / 0.05))
    assert not np.allclose(obs[-3:], np.tanh((hand - centres[near]) / 0.05))
    with pytest.raises(ValueError, match="obstacle_scale"):
        with_overrides(Config(), {"env.obstacle_scale": -1.0})


def test_a_following_touch_goal_moves_with_its_target_up_to_its_limit():
    fixed = RewardConfig()
    follows = RewardConfig(touch_goal_follows=True, touch_follow_max=0.03)
    top, centre = np.array([0.25, 0.0, 0.6]), np.array([0.25, 0.0, 0.57])
    positions = np.zeros((3, 3))
    for moved, expected in (((0.01, 0.0), (0.01, 0.0)), ((0.06, 0.08), (0.018, 0.024))):  # the second capped at 3 cm
        positions[1] = centre + (*moved, 0.0)
        snap = Snapshot(hand=np.zeros(3), touch=0.0, arm_contacts=np.zeros(3, bool), hand_contacts=np.zeros(3, bool),
                        displacement=np.zeros(3), positions=positions.copy(), fallen=np.zeros(3, bool))
        g = Goal.make("touch", 1, top, centre, follows)
        np.testing.assert_allclose(g.position(snap), g.point + (*expected, 0.0))
        np.testing.assert_array_equal(Goal.make("touch", 1, top, centre, fixed).position(snap), g.point)
