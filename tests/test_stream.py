"""The command-stream protocol: window-end judging, postures, the rollout, chains, the namer's latency."""

from __future__ import annotations

import numpy as np
import pytest

from actionwords.lexicon import ACTIONS, SLOTS, Command, Vocabulary, all_scenes
from actionwords.rewards import EpisodeMemory, Goal, RewardConfig, Snapshot, judge, reward_terms, success
from actionwords.rollout import Switch, rollout
from actionwords.stream import (
    ProtocolConfig,
    chain_summary,
    heldout_rotation,
    run_chains,
    stream_naming_metrics,
    summarize_commands,
    switch_summary,
)
from actionwords.world.env import EnvConfig, ICubTableEnv

CFG = RewardConfig(push_outward=True)
TOP = np.array([0.25, -0.09, 0.606])
CENTRE = np.array([0.25, -0.09, 0.578])
SHOULDER = np.array([0.01, -0.11])
T = 1  # the cylinder
NAMES = ("red block", "green cylinder", "blue ball")


def snap(hand, *, shift=(0.0, 0.0), moved_others=0.0, arm=(False, False, False), hand_touch=(False, False, False),
         fallen=(False, False, False)):
    """The target (cylinder) shifted by ``shift`` (x, y) on the table; the others moved ``moved_others``."""
    positions = np.tile(CENTRE, (3, 1))
    positions[T, :2] += shift
    disp = np.array([moved_others, np.hypot(*shift), moved_others])
    return Snapshot(hand=np.asarray(hand, float), touch=float(any(hand_touch)), arm_contacts=np.array(arm),
                    hand_contacts=np.array(hand_touch), displacement=disp, positions=positions,
                    fallen=np.array(fallen))


def goal(action, cfg=CFG):
    return Goal.make(action, T, TOP, CENTRE, cfg, SHOULDER)


def verdict(action, s, memory=None, cfg=CFG):
    return judge(s, memory or EpisodeMemory(), goal(action, cfg), cfg, NAMES)


# ------------------------------------------------------------------ judged at the window's end
def test_push_must_end_farther_from_the_shoulder():
    away = verdict("push", snap(CENTRE, shift=(0.06, 0.0)))
    assert away.success and away.reason == ""
    pulled = verdict("push", snap(CENTRE, shift=(-0.06, 0.0)))
    assert not pulled.success and "towards the robot" in pulled.reason
    short = verdict("push", snap(CENTRE, shift=(0.04, 0.0)))
    assert not short.success and "4.0 of 5.0 cm" in short.reason
    # the same pull is a success of the direction-blind test, and not of push_outward's
    blind = RewardConfig(push_outward=False)
    assert success(snap(CENTRE, shift=(-0.06, 0.0)), EpisodeMemory(), goal("push", blind), blind)
    assert not success(snap(CENTRE, shift=(-0.06, 0.0)), EpisodeMemory(), goal("push"), CFG)


def test_push_fails_when_another_object_moved_during_the_window_or_fell():
    m = EpisodeMemory()
    m.max_displacement[0] = 0.015  # the block moved 1.5 cm at some step, then came back to rest near its start
    v = verdict("push", snap(CENTRE, shift=(0.06, 0.0)), m)
    assert not v.success and "red block moved 1.5 cm" in v.reason
    v = verdict("push", snap(CENTRE, shift=(0.06, 0.0), fallen=(False, False, True)))
    assert not v.success and "blue ball fell" in v.reason


def test_push_progress_pays_outward_motion_and_charges_a_pull():
    g = goal("push")
    out = reward_terms(snap(CENTRE, shift=(0.03, 0.0)), g, CFG)["progress"]
    back = reward_terms(snap(CENTRE, shift=(-0.03, 0.0)), g, CFG)["progress"]
    assert out > 0 > back and out == pytest.approx(-back, rel=0.05)


def test_point_is_judged_at_the_spot_with_nothing_touched_at_the_end_and_nothing_moved():
    spot = TOP + [0, 0, CFG.point_clearance]
    assert verdict("point", snap(spot + [0.029, 0, 0])).success
    v = verdict("point", snap(spot + [0.031, 0, 0]))
    assert not v.success and "3.1 cm from the spot" in v.reason
    v = verdict("point", snap(spot, arm=(True, False, False)))
    assert not v.success and "touches the red block" in v.reason
    m = EpisodeMemory()
    m.max_displacement[T] = 0.011  # even the target may not move more than 1 cm
    assert not verdict("point", snap(spot), m).success
    m.ever_touched[:] = True  # a brush during the window that left nothing moved is allowed
    m.max_displacement[:] = 0.0
    assert verdict("point", snap(spot), m).success


def test_touch_is_judged_by_contact_at_the_end():
    on = dict(hand_touch=(False, True, False), arm=(False, True, False))
    assert verdict("touch", snap(TOP, **on)).success
    v = verdict("touch", snap(TOP))
    assert not v.success and "does not touch the green cylinder" in v.reason
    v = verdict("touch", snap(TOP, shift=(0.02, 0.0), **on))
    assert not v.success and "moved 2.0 cm" in v.reason
    v = verdict("touch", snap(TOP, moved_others=0.012, **on))
    assert not v.success and "moved 1.2 cm" in v.reason


def test_hold_bonus_pays_only_while_the_judged_result_holds():
    cfg = RewardConfig(push_outward=True, hold_bonus=2.0)
    spot = TOP + [0, 0, cfg.point_clearance]
    g = goal("point", cfg)
    assert reward_terms(snap(spot), g, cfg, memory=EpisodeMemory())["hold"] == 2.0
    assert reward_terms(snap(spot + [0.05, 0, 0]), g, cfg, memory=EpisodeMemory())["hold"] == 0.0
    assert "hold" not in reward_terms(snap(spot), g, RewardConfig(hold_bonus=0.0), memory=EpisodeMemory())


# ------------------------------------------------------------------ postures and tidying up
@pytest.fixture(scope="module")
def env():
    e = ICubTableEnv(EnvConfig(init_region="workspace", terminate_on_success=False))
    yield e
    e.close()


def test_workspace_and_rest_postures_lie_in_their_regions(env):
    c = env.config
    for seed in range(5):
        env.reset(seed=seed)
        h = env.world.hand_position()
        height = h[2] - env.world.table_height
        assert c.workspace_low[0] <= h[0] <= c.workspace_high[0]
        assert c.workspace_low[2] <= height <= c.workspace_high[2]
        assert not env.world.arm_in_collision()
        env.reset(seed=seed, options={"arm": "rest"})
        assert env.in_rest_region() and env.world.hand_position()[0] <= c.rest_max_x


def test_keep_leaves_the_arm_and_tidies_the_objects(env):
    scenes = all_scenes()
    env.reset(seed=0, options={"scene": scenes[0], "action": "push", "slot": "middle"})
    for _ in range(5):
        env.step(np.array([0.5, 0.5, 0.0, -0.5]))
    q = env.world.arm_angles()
    env.world.data.qpos[env.world._obj_qadr["ball"]] += 0.03  # disturb an object
    env.reset(seed=1, options={"scene": scenes[0], "action": "point", "slot": "left", "arm": "keep"})
    np.testing.assert_allclose(env.world.arm_angles(), q)  # the arm does not move
    np.testing.assert_allclose(env.world.object_positions()[:, :2],
                               env.world.slot_xy[[scenes[0].shapes.index(s) for s in ("block", "cylinder", "ball")]],
                               atol=0.002)
    np.testing.assert_allclose(env.snapshot().displacement, 0.0)  # counted from where they settled


class _Still:
    """An actor that never moves (zero action), with a recognisable hidden layer."""

    class config:
        learn_applied_action = True

    def act(self, obs):
        return np.zeros(4)

    def hidden(self, obs):
        return obs[:3]


def test_rollout_switches_the_command_and_gives_the_new_one_a_full_window(env):
    env.reset(seed=3, options={"action": "point", "slot": "left"})
    res = rollout(env, _Still(), 12, switch=Switch(4, ACTIONS.index("push"), SLOTS.index("right")), record=True)
    assert res["steps"] == 16 and len(res["obs"]) == 16 and len(res["hand"]) == 17
    np.testing.assert_array_equal(res["command"], [0] * 4 + [1] * 12)
    assert env.goal.action == "push" and env.slot == 2
    assert res["obs"][3][5 + ACTIONS.index("point")] == 1 and res["obs"][4][5 + ACTIONS.index("push")] == 1
    assert not res["success"] and "moved 0.0 of 5.0 cm" in res["reason"]  # a still arm pushes nothing


def test_run_chains_passes_each_step_to_on_step_with_the_command_index_and_reads_the_plan_lazily(env):
    calls, read = [], []

    def plan():  # a generator: each command is asked for just before its reset
        for cmd in [(0, 0, 0), (1, 2, 0), (2, 1, 3)]:
            read.append(len(calls))
            yield cmd

    steps = env.config.episode_steps
    res = run_chains(env, _Still(), plan(), 2, all_scenes(), np.random.default_rng(0), ProtocolConfig(),
                     on_step=lambda i, t, obs, action, info: calls.append((i, t, len(obs), float(np.abs(action).sum()))))
    assert [(r["chain"], r["position"]) for r in res] == [(0, 0), (0, 1), (1, 0)]
    assert [c[:2] for c in calls] == [(i, t) for i in range(3) for t in range(steps)]
    assert {c[2:] for c in calls} == {(env.observation_space.shape[0], 0.0)}
    assert read == [0, steps, 2 * steps]


# ------------------------------------------------------------------ summaries
def _res(chain, position, ok, action=0, slot=0, outward=0.0):
    return {"chain": chain, "position": position, "success": ok, "action": action, "slot": slot,
            "target_outward": outward, "reason": "" if ok else "the red block moved 0.0 of 5.0 cm",
            "final_distance": 0.0}


def test_chains_count_the_commands_completed_in_a_row_from_the_start():
    flags = {0: [True, True, False, True, True], 1: [False, True, True, True, True], 2: [True] * 5}
    results = [_res(c, p, ok) for c, fl in flags.items() for p, ok in enumerate(fl)]
    m = chain_summary(results, 5)
    assert m["mean_completed"] == pytest.approx((2 + 0 + 5) / 3)
    assert m["by_position"] == pytest.approx([2 / 3, 1.0, 2 / 3, 1.0, 1.0])


def test_pushes_pulled_towards_the_robot_are_counted():
    push = ACTIONS.index("push")
    results = [_res(0, 0, False, push, outward=-0.06), _res(0, 1, True, push, outward=0.06),
               _res(0, 2, False, push, outward=-0.02), _res(0, 3, True, 0)]
    m = summarize_commands(results)
    assert m["push_toward_robot_rate"] == pytest.approx(1 / 3)
    assert m["by_action"]["push"] == pytest.approx(1 / 3) and m["by_action"]["point"] == 1.0


def test_switch_summary_sorts_changes_by_kind():
    rs = [dict(action=0, slot=1, old_action=0, old_slot=2, success=True),
          dict(action=1, slot=2, old_action=0, old_slot=2, success=False),
          dict(action=2, slot=0, old_action=0, old_slot=2, success=True)]
    m = switch_summary(rs)
    assert m["by_change"] == {"slot": 1.0, "action": 0.0, "both": 1.0}


def test_heldout_rotation_holds_out_one_pair_per_action_at_distinct_slots_and_covers_all_pairs():
    seen = set()
    for seed in range(3):
        pairs = heldout_rotation(seed)
        assert sorted(a for a, _ in pairs) == [0, 1, 2] and len({s for _, s in pairs}) == 3
        seen.update(pairs)
    assert len(seen) == 9 and heldout_rotation(0) == heldout_rotation(3)


class _Readout:
    """A namer stand-in that outputs its input unchanged."""

    vocab = Vocabulary()

    def outputs_batch(self, seqs):
        return seqs


def test_stream_naming_reads_each_window_end_and_the_latency_after_a_change():
    a, b = Command("point", "red"), Command("push", "ball")
    y = np.zeros((20, 9))
    y[:10] = a.sentence_code()
    y[10:13] = a.sentence_code()  # still the old sentence for 3 steps after the change
    y[13:] = b.sentence_code()
    m = stream_naming_metrics(_Readout(), [y], [[(0, a), (10, b)]])
    assert m["sentence_accuracy"] == 1.0 and m["switch_latency_steps"] == 3.0
    y[19] = a.sentence_code()  # wrong at the end of the second window: not named, no latency
    m = stream_naming_metrics(_Readout(), [y], [[(0, a), (10, b)]])
    assert m["sentence_accuracy"] == 0.5 and m["switch_latency_steps"] is None
    assert m["switch_never_named_rate"] == 1.0


def test_protocol_config_is_checked():
    ProtocolConfig(name="stream").validate()
    with pytest.raises(ValueError, match="protocol.name"):
        ProtocolConfig(name="oracle").validate()
    with pytest.raises(ValueError, match="switch_first_step"):
        ProtocolConfig(switch_first_step=40, switch_last_step=30).validate()


def test_tidying_puts_moved_objects_back_unless_the_arm_is_in_the_way(env):
    from helpers import solve_ik

    scene = all_scenes()[2]
    env.reset(seed=4, options={"scene": scene, "action": "point", "slot": "left"})
    w = env.world
    index = {s: ("block", "cylinder", "ball").index(s) for s in scene.shapes}
    adr = {s: w._obj_qadr[s] for s in scene.shapes}
    w.data.qpos[adr[scene.shapes[0]]] += 0.04  # the left object knocked 4 cm away
    assert w.tidy() == []
    np.testing.assert_allclose(w.object_positions()[index[scene.shapes[0]], :2], w.slot_xy[0], atol=1e-9)
    # the middle object knocked 20 cm away and the hand put where it belongs: it stays where it lies
    mid = scene.shapes[1]
    w.data.qpos[adr[mid] + 1] -= 0.2
    q, err = solve_ik(w, np.array([*w.slot_xy[1], w.table_height + 0.02]))
    assert err < 0.01
    w.pose_arm(q)
    before = w.object_positions()[index[mid]].copy()
    assert w.tidy() == [mid]
    np.testing.assert_allclose(w.object_positions()[index[mid]], before)
    np.testing.assert_allclose(w.arm_angles(), q)  # the arm does not move
    assert env.snapshot().displacement.max() == 0.0  # displacements count from the tidied table


def test_failure_reasons_are_sorted_into_kinds_from_the_judgements_own_words():
    on = dict(hand_touch=(False, True, False), arm=(False, True, False))
    spot = TOP + [0, 0, CFG.point_clearance]
    cases = [("point", snap(spot + [0.05, 0, 0]), "point: fingertip off the spot"),
             ("point", snap(spot, arm=(True, False, False)), "point: arm touching an object at the end"),
             ("touch", snap(TOP), "touch: no contact with the target at the end"),
             ("touch", snap(TOP, shift=(0.025, 0.0), **on), "touch: target moved"),
             ("touch", snap(TOP, moved_others=0.02, **on), "another object moved"),
             ("push", snap(CENTRE, shift=(-0.06, 0.0)), "push: target pulled towards the robot"),
             ("push", snap(CENTRE, shift=(0.03, 0.0)), "push: target moved too little"),
             ("push", snap(CENTRE, shift=(0.06, 0.0), fallen=(True, False, False)), "an object fell")]
    results = []
    for action, s, kind in cases:
        v = verdict(action, s)
        assert not v.success
        results.append({"action": ACTIONS.index(action), "slot": 1, "success": False, "reason": v.reason,
                        "target_outward": 0.0, "final_distance": 0.0})
        assert summarize_commands(results[-1:])["failures_by_reason"] == {kind: 1}, (action, v.reason)


def test_an_object_that_fell_before_the_window_does_not_fail_the_next_push():
    m = EpisodeMemory()
    m.fallen_at_start[0] = True  # left on the floor by an earlier command
    assert verdict("push", snap(CENTRE, shift=(0.06, 0.0), fallen=(True, False, False)), m).success
    assert not verdict("push", snap(CENTRE, shift=(0.06, 0.0), fallen=(True, False, True)), m).success


def test_a_short_last_chain_is_left_out_of_the_chain_figures():
    results = [_res(0, p, True) for p in range(5)] + [_res(1, p, True) for p in range(2)]
    m = chain_summary(results, 5)
    assert m["n_chains"] == 1 and m["mean_completed"] == 5.0


def test_onsets_count_only_windows_whose_word_changed():
    a, b = Command("point", "red"), Command("point", "ball")
    y = np.zeros((20, 9))
    y[:] = a.sentence_code()
    y[13:, 3:] = b.sentence_code()[3:]  # the object word follows the change 3 steps late; the verb stays
    m = stream_naming_metrics(_Readout(), [y], [[(0, a), (10, b)]])
    assert m["object_onset_step"] == pytest.approx((0 + 3) / 2) and m["verb_onset_step"] == 0.0
    assert m["switch_latency_steps"] == 3.0
