"""The world: MJCF, physics measurements, the Gymnasium env, vision and the localizer's data set."""

from __future__ import annotations

import json

import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import actionwords
from actionwords import dataset
from actionwords.lexicon import SHAPES, Command, Scene, all_scenes
from actionwords.cacla import evaluate
from actionwords.world.env import EnvConfig, ICubTableEnv
from actionwords.world.kinematics import end_effector_pose
from actionwords.world.physics import TableWorld, scene_xml_path
from helpers import drive_through, first_success_config, first_success_env, solve_ik

SCENE = "red block, green cylinder, blue ball"


# ------------------------------------------------------------------- the model
def test_scene_loads_and_steps_two_seconds_without_warnings():
    model = mujoco.MjModel.from_xml_path(scene_xml_path())
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    n = int(round(2.0 / model.opt.timestep))
    for i in range(n):
        if i % 20 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert data.time == pytest.approx(2.0)
    assert all(int(w.number) == 0 for w in data.warning), [(i, int(w.number)) for i, w in enumerate(data.warning)]
    assert np.all(np.isfinite(data.qpos))


def test_arm_follows_the_ikin_dh_chain():
    """MuJoCo's hand frame equals iKin's end effector for random postures."""
    world = TableWorld()
    world.reset(Scene.parse(SCENE), np.radians([-30, 30, 20, 50]))
    rng = np.random.default_rng(1)
    hand = world.model.body("r_hand").id
    for _ in range(20):
        q = rng.uniform(world.joint_low, world.joint_high)
        world.pose_arm(q)
        np.testing.assert_allclose(world.data.xpos[hand], end_effector_pose(q)[:3, 3], atol=1e-5)


def test_link_lengths_are_the_icubs():
    world = TableWorld()
    world.reset(Scene.parse(SCENE), np.zeros(4) + 0.3)
    d = world.data
    shoulder = d.xpos[world.model.body("r_upper_arm").id]
    elbow = d.xpos[world.model.body("r_elbow_link").id]
    wrist = d.xpos[world.model.body("r_forearm").id]
    hand = d.xpos[world.model.body("r_hand").id]
    assert np.linalg.norm(elbow - shoulder) == pytest.approx(0.152, abs=0.002)  # sqrt(0.15228^2 + 0.015^2)
    assert np.linalg.norm(hand - wrist) == pytest.approx(0.141 + 0.068, abs=0.005)  # forearm + hand


def test_joint_limits_are_the_simulators():
    world = TableWorld()
    np.testing.assert_allclose(np.degrees(world.joint_low), [-95, 0, -37, 15.5], atol=1e-6)
    np.testing.assert_allclose(np.degrees(world.joint_high), [10, 160.8, 80, 106], atol=1e-6)


@pytest.mark.parametrize("slot", [0, 1, 2])
def test_hand_reaches_above_onto_and_beside_every_slot(slot):
    """Point, touch and push are physically possible at every slot (IK is test-only)."""
    world = TableWorld()
    world.reset(Scene.parse(SCENE), np.radians([-30, 30, 20, 50]))
    x, y = world.slot_xy[slot]
    z = world.table_height
    for offset in [(0, 0, 0.10), (0, 0, 0.05), (-0.06, 0, 0.025), (0.06, 0, 0.025)]:
        goal = np.array([x, y, z]) + offset
        _, err = solve_ik(world, goal)
        assert err < 0.015, (slot, offset, err)


# -------------------------------------------------------------------- physics
def _asleep_first(env, sleep: bool) -> None:
    """With sleeping objects: hold the arm still until every object sleeps (the arm never does)."""
    if sleep:
        for _ in range(5):  # they fall asleep after the fourth control step
            env.step(np.zeros(4))
        assert env.world.data.ntree_awake == 1


@pytest.mark.parametrize("sleep", [False, True], ids=["awake", "asleep"])
@pytest.mark.parametrize("slot", [0, 1, 2])
def test_pressing_down_on_an_object_turns_touch_on_and_names_it(slot, sleep):
    env = ICubTableEnv(first_success_env(sleep=sleep))
    env.reset(seed=0, options={"scene": SCENE, "slot": slot, "action": "touch"})
    _asleep_first(env, sleep)
    shape = env.world.shape_in_slot(slot)
    top = env.world.object_top(shape)
    # down onto the touch goal (5 mm above the top: the 9 mm finger then presses on it)
    snap = drive_through(env, [top + [0, 0, 0.06], env.goal.point])
    assert snap.touch == 1.0
    assert snap.hand_contacts[SHAPES.index(shape)]
    assert snap.hand_contacts.sum() == 1
    assert snap.displacement.max() < 0.01
    assert env.is_success()


#: hand waypoints relative to the target's centre: drag it towards the robot from behind, or
#: (the default push, reward.push_reach < 0) come down in front of it and press it away along x
PUSH_PATHS = {
    "towards": ([0.07, 0, 0.06], [0.06, 0, 0.0], [-0.06, 0, 0.0]),
    "away": ([-0.08, 0, 0.06], [-0.08, 0, -0.005], [0.12, 0, -0.005]),
}


@pytest.mark.parametrize("sleep", [False, True], ids=["awake", "asleep"])
@pytest.mark.parametrize("slot", [0, 1, 2])
@pytest.mark.parametrize("direction", sorted(PUSH_PATHS))
def test_driving_through_an_object_moves_it_and_leaves_the_others(direction, slot, sleep):
    env = ICubTableEnv(first_success_env(sleep=sleep))
    env.reset(seed=0, options={"scene": SCENE, "slot": slot, "action": "push"})
    _asleep_first(env, sleep)
    target = env.goal.target
    c = env.world.start_positions[target]
    snap = drive_through(env, [c + p for p in PUSH_PATHS[direction]])
    moved = snap.displacement
    assert moved[target] > 0.05, moved
    others = [i for i in range(3) if i != target]
    assert moved[others].max() < 0.01, moved
    assert not snap.fallen.any()
    assert env.is_success()  # a 5 cm push is physically possible at every slot, both ways


def test_contacts_between_control_steps_are_counted():
    # a fast sweep of the arm across the objects: some step must touch one only in mid-step
    env = ICubTableEnv(first_success_env(max_joint_delta_deg=30.0))
    env.reset(seed=0, options={"scene": SCENE, "slot": 1, "action": "point"})
    w = env.world
    caught = False
    for q_deg in ([-20, 30, 60, 80], [-5, 20, 60, 60], [-5, 20, 10, 60], [-5, 20, 60, 60], [-5, 20, 10, 60]):
        w.step(np.radians(q_deg), 8)
        snap = env.snapshot()
        assert not (snap.arm_contacts & ~snap.arm_contacts_step).any()  # the end of the step is one of its moments
        caught |= bool((snap.arm_contacts_step & ~snap.arm_contacts).any())
        env.memory.update(snap)
    assert caught
    assert env.memory.ever_touched.any()


def test_no_contact_when_the_hand_is_in_the_air():
    env = ICubTableEnv(first_success_env())
    env.reset(seed=0, options={"scene": SCENE, "slot": 0, "action": "point"})
    snap = env.snapshot()
    assert snap.touch == 0.0 and not snap.arm_contacts.any()


# ------------------------------------------------------------------------ env
def test_env_is_registered_and_passes_check_env():
    env = gym.make(actionwords.ENV_ID)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    ours = [str(w.message) for w in caught if "space" in str(w.message).lower() or "obs" in str(w.message).lower()]
    assert not ours, ours
    env.close()


def test_same_seed_gives_identical_rollouts():
    envs = [ICubTableEnv(first_success_env()), ICubTableEnv(first_success_env())]
    rng = np.random.default_rng(5)
    actions = rng.uniform(-1, 1, (50, 4))
    traces = []
    for env in envs:
        obs, _ = env.reset(seed=42)
        trace = [obs]
        for a in actions:
            obs, *_ = env.step(a)
            trace.append(obs)
        traces.append(np.array(trace))
    np.testing.assert_array_equal(traces[0], traces[1])


def test_observation_layout_and_truncation():
    env = ICubTableEnv(first_success_env(episode_steps=5))
    obs, info = env.reset(seed=1, options={"scene": SCENE, "action": "push", "slot": "right"})
    assert obs.shape == (11,)
    np.testing.assert_array_equal(obs[5:8], [0, 0, 1])
    np.testing.assert_array_equal(obs[8:11], [0, 0, 1])
    assert np.all(np.abs(obs[:4]) <= 1)
    for i in range(5):
        obs, r, term, trunc, info = env.step(np.zeros(4))
        assert not term
        assert trunc == (i == 4)
    assert "reward_distance" in info and "is_success" in info
    assert sum(v for k, v in info.items() if k.startswith("reward_")) == pytest.approx(r)


@pytest.mark.parametrize("terminate, allow", [(True, True), (True, False), (False, True)])
def test_an_episode_ends_on_the_step_the_command_succeeds(terminate, allow):
    env = ICubTableEnv(first_success_env(terminate_on_success=terminate))
    env.reset(seed=0, options={"scene": SCENE, "slot": 1, "action": "touch"})
    top = env.world.object_top(env.world.shape_in_slot(1))
    drive_through(env, [top + [0, 0, 0.06]])  # above the target: not yet a success
    _, _, term, trunc, info = env.step(np.zeros(4))
    assert not info["is_success"] and not term and "reward_success" not in info
    drive_through(env, [env.goal.point])  # down onto it, by test-only IK
    env.allow_termination = allow  # what the changed-command experiment sets before its switch
    _, r, term, trunc, info = env.step(np.zeros(4))
    assert info["is_success"]
    assert term == (terminate and allow) and not trunc
    assert ("reward_success" in info) == (terminate and allow)
    if term:
        assert info["reward_success"] == env.config.reward.success_bonus
    assert sum(v for k, v in info.items() if k.startswith("reward_")) == pytest.approx(r)


def test_a_success_on_the_last_step_is_terminated_not_truncated():
    env = ICubTableEnv(first_success_env(episode_steps=1))
    env.reset(seed=0, options={"scene": SCENE, "slot": 1, "action": "touch"})
    drive_through(env, [env.world.object_top(env.world.shape_in_slot(1)) + [0, 0, 0.06], env.goal.point])
    _, _, term, trunc, info = env.step(np.zeros(4))
    assert info["is_success"] and term and not trunc


def test_an_old_run_config_keeps_the_episodes_it_was_made_with(tmp_path):
    from actionwords.config import Config
    from actionwords.experiment.runs import load_config_file

    values = json.loads(first_success_config().to_json())
    del values["env"]["terminate_on_success"], values["env"]["terminate_actions"]  # written before they existed
    (tmp_path / "config.json").write_text(json.dumps(values))
    assert load_config_file(tmp_path / "config.json").env.terminate_on_success is False
    (tmp_path / "config.json").write_text(first_success_config().to_json())
    assert load_config_file(tmp_path / "config.json").env.terminate_on_success is True
    (tmp_path / "config.json").write_text(Config().to_json())
    assert load_config_file(tmp_path / "config.json") == Config()


def test_a_run_from_before_the_command_stream_loads_with_its_own_protocol(tmp_path):
    """No [protocol] section, none of the stream's keys, and the retired reward knobs at their inert values."""
    from actionwords.experiment.runs import load_config_file

    values = json.loads(first_success_config().to_json())
    del values["protocol"], values["env"]["init_region"], values["experiment"]["heldout_rotation"]
    for key in ("push_outward", "hold_bonus", "push_follow_max", "touch_clearance", "disturb_penalty"):
        del values["env"]["reward"][key]
    values["env"]["reward"].update(push_cone=0.0, push_drive=0.0)
    (tmp_path / "config.json").write_text(json.dumps(values))
    assert load_config_file(tmp_path / "config.json") == first_success_config()
    values["env"]["reward"]["push_drive"] = 80.0  # a retired knob that did something cannot be reproduced
    (tmp_path / "config.json").write_text(json.dumps(values))
    with pytest.raises(ValueError, match="push_drive = 80.0, which no longer exists"):
        load_config_file(tmp_path / "config.json")


#: knobs measured on the command stream and not adopted, as a run written before their removal has them
REJECTED_KNOBS = {"env.reward": {"push_path": False, "push_approach_back": 0.045, "push_slide": 0.08,
                                 "push_approach_radius": 0.02, "push_corridor": 0.04, "push_approach_cone": 2.0,
                                 "history_as_changes": False, "lift_weight": 0.0,
                                 "lift_height": 0.06, "w_effort": 0.0, "approach_cap": 0.0},
                  "env": {"observe_target": False, "observe_phase": False, "action_exponent": 1.0,
                          "governor_radius": 0.0, "touch_input": "binary", "touch_scale": 0.5, "hold_gate": False,
                          "observe_last_action": False},
                  "protocol": {"train_box_fraction": 0.0, "train_end_when_held": 0, "train_near_share": 0.0,
                               "train_near_radius": [0.05, 0.05]},
                  "cacla": {"actor_error": "output", "preactivation_limit": 0.99, "critic_state": False,
                            "noise_correlation": 0.0}}


def _old_config(changes: dict) -> dict:
    from actionwords.config import Config

    values = json.loads(Config().to_json())
    for dotted, knobs in REJECTED_KNOBS.items():
        section = values
        for key in dotted.split("."):
            section = section[key]
        section.update(knobs)
    values["lift"] = {"enabled": False, "height": 0.08, "episodes": 600}
    for dotted, v in changes.items():
        *head, last = dotted.split(".")
        node = values
        for key in head:
            node = node[key]
        node[last] = v
    return values


@pytest.mark.parametrize("key,used", [("env.reward.push_path", True),
                                      ("env.reward.history_as_changes", True), ("protocol.train_box_fraction", 0.5),
                                      ("cacla.actor_error", "preactivation"), ("cacla.critic_state", True),
                                      ("cacla.noise_correlation", 0.5), ("protocol.train_end_when_held", 10),
                                      ("env.reward.lift_weight", 3.0), ("lift.enabled", True),
                                      ("env.observe_target", True), ("env.observe_phase", True),
                                      ("env.action_exponent", 2.0), ("env.governor_radius", 0.06),
                                      ("env.reward.w_effort", 3.0), ("protocol.train_near_share", 0.3),
                                      ("env.touch_input", "graded"), ("env.reward.approach_cap", 0.02),
                                      ("env.hold_gate", True), ("env.observe_last_action", True)])
def test_a_run_with_the_rejected_knobs_off_loads_and_one_that_used_them_is_refused(tmp_path, key, used):
    from actionwords.config import Config
    from actionwords.experiment.runs import load_config_file

    (tmp_path / "config.json").write_text(json.dumps(_old_config({})))
    assert load_config_file(tmp_path / "config.json") == Config()
    (tmp_path / "config.json").write_text(json.dumps(_old_config({key: used})))
    with pytest.raises(ValueError, match=f"{key} = {used!r}, which no longer exists"):
        load_config_file(tmp_path / "config.json")


@pytest.mark.parametrize("key,value", [("env.reward.push_slide", 0.1), ("cacla.preactivation_limit", 0.5),
                                       ("env.reward.lift_height", 0.08), ("lift.episodes", 300),
                                       ("protocol.train_near_radius", [0.04, 0.2]), ("env.touch_scale", 2.0)])
def test_a_retired_setting_of_a_switch_that_was_off_loads_whatever_its_value(tmp_path, key, value):
    """A retired parameter did nothing while its retired switch was off (push_path, actor_error, lift_weight, the
    lift section's enabled), so an old run that set it otherwise loads as well."""
    from actionwords.config import Config
    from actionwords.experiment.runs import load_config_file

    (tmp_path / "config.json").write_text(json.dumps(_old_config({key: value})))
    assert load_config_file(tmp_path / "config.json") == Config()


def test_an_old_run_config_keeps_its_rewards_and_training_goal(tmp_path):
    from actionwords.config import Config
    from actionwords.experiment.runs import load_config_file

    values = json.loads(Config().to_json())
    del values["env"]["reward"]["point_cone"], values["experiment"]["train_goal"]  # written before they existed
    del values["cacla"]["learn_applied_action"]
    (tmp_path / "config.json").write_text(json.dumps(values))
    old = load_config_file(tmp_path / "config.json")
    assert old.env.reward.point_cone == 0.0 and old.experiment.train_goal == "word"
    assert old.cacla.learn_applied_action is False
    (tmp_path / "config.json").write_text(Config().to_json())
    new = load_config_file(tmp_path / "config.json")
    assert new.env.reward.point_cone == 1.0 and new.experiment.train_goal == "attended"
    assert new.cacla.learn_applied_action is True and new.cacla.variance_scaled is True


@pytest.mark.parametrize("base", ["position", "target"])
def test_applied_action_is_the_command_inside_the_limits_and_zero_pressing_a_limit(base):
    env = ICubTableEnv(first_success_env(action_base=base))
    w = env.world
    mid = (w.joint_low + w.joint_high) / 2
    env.reset(seed=0, options={"scene": SCENE, "action": "touch", "slot": "middle", "arm": mid})
    a = np.array([0.5, -0.3, 0.2, -0.7])
    *_, info = env.step(a)
    np.testing.assert_allclose(info["applied_action"], a, atol=1e-12)  # far from every limit: as commanded
    *_, info = env.step(np.array([2.0, 0.0, 0.0, 0.0]))  # outside the action box: clipped to it
    assert info["applied_action"][0] == pytest.approx(1.0)
    at_limit = mid.copy()
    at_limit[0] = w.joint_high[0]  # shoulder pitch at its upper limit
    env.reset(seed=0, options={"scene": SCENE, "action": "touch", "slot": "middle", "arm": at_limit})
    for _ in range(3):
        *_, info = env.step(np.array([0.8, 0.0, 0.0, 0.4]))  # press it further
    # the arm cannot go there: nothing of it is sent (in "position" mode, where the step starts from the measured
    # angle, only the hair's breadth between that angle and the limit)
    assert abs(info["applied_action"][0]) < 0.05
    if base == "target":
        assert info["applied_action"][0] == 0.0
    assert info["applied_action"][3] == pytest.approx(0.4)  # the elbow, inside its range, moves as asked


def test_a_bad_run_config_names_its_file(tmp_path):
    from actionwords.config import Config
    from actionwords.experiment.runs import load_config_file

    values = json.loads(Config().to_json())
    values["cacla"]["gamma"] = 5
    (tmp_path / "config.json").write_text(json.dumps(values))
    with pytest.raises(ValueError, match=r"run config '.*config\.json' is invalid: cacla\.gamma"):
        load_config_file(tmp_path / "config.json")


def test_terminate_actions_limits_which_commands_end_early():
    env = ICubTableEnv(first_success_env(terminate_actions=("push",)))
    env.reset(seed=0, options={"scene": SCENE, "slot": 1, "action": "touch"})
    drive_through(env, [env.world.object_top(env.world.shape_in_slot(1)) + [0, 0, 0.06], env.goal.point])
    _, _, term, _, info = env.step(np.zeros(4))
    assert info["is_success"] and not term
    with pytest.raises(ValueError, match="terminate_actions"):
        first_success_env(terminate_actions=("juggle",)).validate()


def test_a_changed_command_cannot_end_the_episode_before_the_switch():
    env = ICubTableEnv(first_success_env(episode_steps=6))
    allowed = []
    step = env.step

    def recording_step(action):
        allowed.append((env.action_index, env.allow_termination))
        return step(action)

    env.step = recording_step

    class Still:
        def act(self, obs):
            return np.zeros(4)

    scenes = [Scene.parse(SCENE)]
    evaluate(env, Still(), [(1, 1, 0)], scenes, np.random.default_rng(0), switch=[(0, 2)])
    assert allowed == [(1, False)] * 3 + [(0, True)] * 3  # held off under the first command, not after the switch
    allowed.clear()
    env.allow_termination = False  # reset() must allow it again
    evaluate(env, Still(), [(1, 1, 0)], scenes, np.random.default_rng(0))
    assert allowed == [(1, True)] * 6


def test_target_code_is_what_the_actor_sees_and_success_uses_the_true_slot():
    env = ICubTableEnv(first_success_env())
    obs, _ = env.reset(seed=1, options={"scene": SCENE, "action": "touch", "slot": 0, "target_code": [0.1, 0.8, 0.1]})
    np.testing.assert_allclose(obs[8:11], [0.1, 0.8, 0.1])
    assert env.slot == 0 and env.goal.target == SHAPES.index("block")


def test_render_rgb_array():
    env = ICubTableEnv(render_mode="rgb_array", render_size=(64, 48))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


def test_initial_postures_are_clear_of_the_table():
    env = ICubTableEnv(first_success_env())
    for seed in range(10):
        env.reset(seed=seed)
        assert env.world.hand_position()[2] > env.world.table_height + env.config.init_min_hand_height - 1e-9
        assert not env.world.arm_in_collision()


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("text,named", [("jump red", "'jump'"), ("push purple", "'purple'"),
                                        ("push", "'push'"), ("push red ball", "'push red ball'")])
def test_bad_command_raises_naming_the_value(text, named):
    with pytest.raises(ValueError, match=named):
        Command.parse(text)


@pytest.mark.parametrize("text,bad", [("red ball, red block, blue cylinder", "red"),
                                      ("red ball, green ball, blue cylinder", "ball"),
                                      ("red ball, green block", "3 objects"),
                                      ("red cube, green block, blue ball", "cube")])
def test_bad_scene_raises_naming_the_value(text, bad):
    with pytest.raises(ValueError, match=bad):
        Scene.parse(text)


def test_bad_slot_raises():
    env = ICubTableEnv(first_success_env())
    with pytest.raises(ValueError, match="7"):
        env.reset(seed=0, options={"slot": 7})
    with pytest.raises(ValueError, match="top"):
        env.reset(seed=0, options={"slot": "top"})


# ------------------------------------------------------------------- data set
@pytest.fixture(scope="module")
def data():
    return dataset.build()


def test_dataset_has_216_distinct_inputs(data):
    assert data.X.shape == (216, 1215) and data.Y.shape == (216, 3)
    assert len(np.unique(data.X, axis=0)) == 216
    np.testing.assert_array_equal(data.Y.sum(axis=1), 1)
    assert np.all(data.X[:, 1200:1209].sum(axis=1) == 3) and np.all(data.X[:, 1209:].sum(axis=1) == 1)


def test_images_are_in_unit_interval_and_shapes_differ(data):
    assert data.images.shape == (36, 20, 60)
    assert data.images.min() >= 0 and data.images.max() <= 1
    for i, a in enumerate(data.scenes):
        for j in range(i + 1, len(data.scenes)):
            if a.shapes != data.scenes[j].shapes:
                assert not np.array_equal(data.images[i], data.images[j])


def test_split_is_seeded(data):
    tr1, te1 = data.split(np.random.default_rng(3))
    tr2, te2 = data.split(np.random.default_rng(3))
    np.testing.assert_array_equal(tr1, tr2)
    assert len(tr1) == 144 and len(te1) == 72 and not set(tr1) & set(te1)
    assert not np.array_equal(tr1, data.split(np.random.default_rng(4))[0])


def test_labels_follow_the_scene(data):
    scenes = all_scenes()
    for row in range(0, 216, 17):
        scene = scenes[data.scene_index[row]]
        assert data.Y[row].argmax() == data.slot[row]
        word = ("red", "green", "blue", "block", "cylinder", "ball")[data.word_index[row]]
        assert scene.slot_of(word) == data.slot[row]


def test_the_target_as_a_position_is_the_slot_centre_its_code_points_at():
    """env.target_input = "position": 2 target inputs, the slots' centres weighted by the code, relative to the
    table's centre in units of 25 cm; the paper's one-hot block otherwise (the paper's inputs, where the target
    block comes last)."""
    from actionwords.world.env import EnvConfig, obs_size

    env = ICubTableEnv(EnvConfig(target_input="position", stages=False))
    assert env.observation_space.shape == (obs_size(EnvConfig(stages=False)) - 1,)  # 3 slot inputs -> 2 position inputs
    xy = env.world.slot_xy
    for s in range(3):
        obs, _ = env.reset(seed=s, options={"action": 0, "slot": s})
        np.testing.assert_allclose(obs[-2:], (xy[s] - xy.mean(axis=0)) / 0.25, atol=1e-12)
    obs, _ = env.reset(seed=0, options={"action": 0, "slot": 0, "target_code": np.array([0.5, 0.5, -0.2])})
    np.testing.assert_allclose(obs[-2:], ((xy[0] + xy[1]) / 2 - xy.mean(axis=0)) / 0.25, atol=1e-12)
    assert not np.allclose(obs[-2:], ICubTableEnv(EnvConfig(stages=False)).reset(seed=0)[0][-2:])
    with pytest.raises(ValueError, match="target_input"):
        EnvConfig(target_input="coordinates").validate()


def test_the_speed_governor_scales_a_fast_step_down_keeping_its_direction():
    """``env.max_hand_step``: a change that would carry the fingertip farther than the limit in one step is
    scaled down to it (to first order), its direction kept and reported in ``applied_action``; a slow one
    passes as commanded; 0 (the paper's arm) leaves every action alone."""
    limit = 0.02
    env = ICubTableEnv(first_success_env(max_hand_step=limit))
    w = env.world
    mid = (w.joint_low + w.joint_high) / 2
    env.reset(seed=0, options={"scene": SCENE, "action": "point", "slot": "middle", "arm": mid})
    fast = np.array([1.0, -1.0, 1.0, 1.0])
    reach = np.linalg.norm(w.fingertip_jacobian() @ (env._delta * fast))
    assert reach > 2 * limit  # this change would move the fingertip more than twice the limit
    *_, info = env.step(fast)
    applied = info["applied_action"]
    np.testing.assert_allclose(applied / np.linalg.norm(applied), fast / np.linalg.norm(fast), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(applied), np.linalg.norm(fast) * limit / reach, rtol=1e-9)
    assert info["governor_scale"] == pytest.approx(limit / reach, rel=1e-12)
    slow = 0.05 * fast
    assert np.linalg.norm(w.fingertip_jacobian() @ (env._delta * slow)) < limit
    *_, info = env.step(slow)
    np.testing.assert_allclose(info["applied_action"], slow, atol=1e-12)
    assert info["governor_scale"] == 1.0
    free = ICubTableEnv(first_success_env())
    free.reset(seed=0, options={"scene": SCENE, "action": "point", "slot": "middle", "arm": mid})
    *_, info = free.step(fast)
    np.testing.assert_allclose(info["applied_action"], fast, atol=1e-12)
    assert "governor_scale" not in info  # the paper's arm reports no governor
    touch_only = ICubTableEnv(first_success_env(max_hand_step=limit, governed_actions=("touch",)))
    touch_only.reset(seed=0, options={"scene": SCENE, "action": "point", "slot": "middle", "arm": mid})
    *_, info = touch_only.step(fast)  # pointing is not governed
    np.testing.assert_allclose(info["applied_action"], fast, atol=1e-12)
    touch_only.set_command("touch", "middle")
    *_, info = touch_only.step(fast)
    assert np.linalg.norm(info["applied_action"]) < np.linalg.norm(fast)
    with pytest.raises(ValueError, match="max_hand_step"):
        EnvConfig(max_hand_step=-0.01).validate()
    with pytest.raises(ValueError, match="governed_actions must be a list of verbs"):
        EnvConfig(governed_actions="touch").validate()
    with pytest.raises(ValueError, match="governed_actions: 'juggle' is not a verb"):
        ICubTableEnv(first_success_env(max_hand_step=limit, governed_actions=("juggle",)))
    from actionwords.config import Config

    cfg = Config()
    cfg.env.governed_actions = ("push", "juggle")
    with pytest.raises(ValueError, match=r"env.governed_actions: 'juggle' is not a verb of a registered task"):
        cfg.validate()  # at load time, before anything is trained
    cfg.env.governed_actions = ("poke", "juggle")
    with pytest.raises(ValueError, match=r"'poke', 'juggle' are not verbs of a registered task"):
        cfg.validate()
    cfg.env.governed_actions = ("pull",)  # a verb of a registered task, but not of this world: a slip
    with pytest.raises(ValueError, match=r"env.governed_actions: 'pull' is not a verb of world.actions"):
        cfg.validate()
    from actionwords.config import with_overrides

    without_point = with_overrides(Config(), {"world.actions": ["push", "pull"]})
    without_point.validate()  # the default names point and touch, which this world lacks: never in force
    off = ICubTableEnv(first_success_env(max_hand_step=0.0, governed_actions=("point", "touch")))
    off.reset(seed=0, options={"scene": SCENE, "action": "point", "slot": "middle", "arm": mid})
    *_, info = off.step(fast)  # 0 switches the governor off whatever verbs it names
    np.testing.assert_allclose(info["applied_action"], fast, atol=1e-12)


def test_the_fingertip_jacobian_predicts_a_small_joint_change():
    w = TableWorld()
    mid = (w.joint_low + w.joint_high) / 2
    w.pose_arm(mid)
    before, jac = w.hand_position(), w.fingertip_jacobian()
    dq = np.radians([0.2, -0.1, 0.15, 0.1])
    w.pose_arm(mid + dq)
    np.testing.assert_allclose(w.hand_position() - before, jac @ dq, atol=2e-5)


def test_the_env_s_physics_settings_reach_the_world_and_bad_ones_are_refused():
    env = ICubTableEnv(EnvConfig(timestep=0.01, frame_skip=4, sleep=True))
    assert env.world.model.opt.timestep == 0.01
    assert env.world.model.opt.enableflags & int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    env.reset(seed=0)
    t0 = env.world.data.time
    env.step(np.zeros(4))
    assert env.world.data.time - t0 == pytest.approx(0.04)  # a control step lasts frame_skip x timestep
    for bad, named in (({"timestep": 0.0}, "env.timestep"), ({"timestep": 1e-9}, "env.timestep"),
                       ({"timestep": 0.05}, "env.timestep"),
                       ({"sleep": "yes"}, "env.sleep")):
        with pytest.raises(ValueError, match=named):
            EnvConfig(**bad).validate()


# -- the kinematic reference and the observation's goal blocks, rule by rule ----------------------------------


def test_a_dh_link_is_rz_tz_tx_rx():
    from actionwords.world.kinematics import dh_transform

    def rot(axis: int, angle: float) -> np.ndarray:
        c, s = np.cos(angle), np.sin(angle)
        i, j = [(1, 2), (0, 2), (0, 1)][axis]
        R = np.eye(4)
        R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        if axis == 1:
            R[i, j], R[j, i] = s, -s
        return R

    def shift(axis: int, length: float) -> np.ndarray:
        T = np.eye(4)
        T[axis, 3] = length
        return T

    a, d, alpha, theta = 0.05, -0.1, 0.3, 0.7
    want = rot(2, theta) @ shift(2, d) @ shift(0, a) @ rot(0, alpha)
    np.testing.assert_allclose(dh_transform(a, d, alpha, theta), want, atol=1e-15)


def _views(**blocks):
    from actionwords.world.observation import GoalViews

    return GoalViews(**{k: blocks.get(k) for k in GoalViews._fields})


def test_the_offset_block_is_clipped_to_one_either_way():
    from types import SimpleNamespace

    from actionwords.world.observation import write_goal_blocks

    offset = np.zeros(3)
    positions = np.array([[0.3, 0.0, 0.6], [0.3, -0.1, 0.6]])
    snap = SimpleNamespace(hand=np.array([0.9, -0.5, 0.65]), positions=positions)  # 60 cm on, 40 back, 5 up
    write_goal_blocks(_views(offset=offset), None, 1, snap, None, positions)
    np.testing.assert_allclose(offset, [1.0, -1.0, 0.2])


def test_the_stage_offset_block_has_one_triple_per_scale():
    from types import SimpleNamespace

    from actionwords.world.observation import write_goal_blocks

    diff = np.array([0.02, -0.05, 0.1])
    goal = SimpleNamespace(offset_from_sent=lambda snap, shaped: diff)
    config = SimpleNamespace(stage_offset_scales=(0.1, 0.5, 0.02), stage_offset_shaped=False)
    block = np.full(9, 7.0)
    write_goal_blocks(_views(stage_offset=block), goal, 0, None, config, None)
    np.testing.assert_allclose(block, np.concatenate([np.tanh(diff / s) for s in (0.1, 0.5, 0.02)]))


def test_the_stage_time_stops_at_one():
    from types import SimpleNamespace

    from actionwords.world.observation import stage_time

    assert stage_time(SimpleNamespace(steps_in=10, patience=20)) == 0.5
    assert stage_time(SimpleNamespace(steps_in=50, patience=20)) == 1.0  # the last stage lasts past its patience


def test_the_nearest_other_object():
    from actionwords.world.observation import nearest_other

    hand = np.array([0.0, 0.0, 0.0])
    positions = np.array([[0.01, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.2]])
    np.testing.assert_array_equal(nearest_other(hand, positions, 0), [0.0, -0.1, 0.0])  # not the first other
    np.testing.assert_array_equal(nearest_other(hand, positions, 2), [-0.01, 0.0, 0.0])
    alone = nearest_other(hand, positions[:1], 0)
    assert alone.shape == (3,) and not alone.any()
