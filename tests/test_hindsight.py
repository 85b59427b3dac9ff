"""Hindsight commands (``cacla.hindsight``): what a step would have paid under a command not given, and the
actor-only rule that learns from it."""

from __future__ import annotations

import numpy as np
import pytest

from actionwords.cacla import CaclaAgent, CaclaConfig
from actionwords.config import Config, with_overrides
from actionwords.rollout import rollout
from actionwords.world.env import ICubTableEnv


@pytest.mark.parametrize("overrides", [{}, {"env.observe_offset": True, "env.observe_stage_time": True,
                                        "env.stage_offset_shaped": True},
                                       {"env.stages": False}, {"env.target_input": "position"}])
def test_a_followed_command_is_paid_and_seen_as_if_it_had_been_given(overrides):
    env_config = with_overrides(Config(), overrides).env
    env_config.max_hand_step = 0.0  # the governor slows point and not push: the same actions would move the arm
    # differently under the two commands (hindsight follows the movement that was made)
    rng = np.random.default_rng(7)
    actions = [rng.uniform(-1, 1, 4) for _ in range(25)]
    given = ICubTableEnv(env_config)
    obs, _ = given.reset(seed=5, options={"action": "point", "slot": "left", "scene": given.vocab.scene_at(0)})
    other = given.other_command("push", "middle", obs)
    followed = []
    for a in actions:
        obs, *_ = given.step(a)
        followed.append(given.other_step(other, obs))
    truth = ICubTableEnv(env_config)  # the same movement, the push given
    obs, _ = truth.reset(seed=5, options={"action": "push", "slot": "middle", "scene": given.vocab.scene_at(0)})
    np.testing.assert_array_equal(followed[0][0], obs)
    for a, (before, after, r) in zip(actions, followed):
        np.testing.assert_array_equal(before, obs)
        obs, reward, *_ = truth.step(a)
        np.testing.assert_array_equal(after, obs)
        assert r == pytest.approx(reward, abs=1e-12)
    if truth.goal.stages is not None:
        assert truth.goal.stages.k > 0  # the test passed through more than one stage


def test_the_hindsight_rule_moves_only_the_actor_and_only_on_a_positive_td_error():
    agent = CaclaAgent(3, 2, CaclaConfig(actor_hidden=5, critic_hidden=4), np.random.default_rng(0))
    s, s2, a = np.array([0.1, 0.2, 0.3]), np.array([0.3, 0.2, 0.1]), np.array([0.5, -0.5])
    critic, actor, var = agent.critic.W1.copy(), agent.actor.W1.copy(), agent.var
    assert agent.hindsight_update(s, a, -100.0, s2) == 0
    np.testing.assert_array_equal(agent.actor.W1, actor)
    before = np.abs(a - agent.act(s)).sum()
    assert agent.hindsight_update(s, a, 100.0, s2) >= 1
    assert np.abs(a - agent.act(s)).sum() < before
    np.testing.assert_array_equal(agent.critic.W1, critic)
    assert agent.var == var


def test_a_training_window_follows_its_hindsight_commands(monkeypatch):
    env = ICubTableEnv()
    agent = CaclaAgent(env.observation_space.shape[0], 4, CaclaConfig(hindsight=2), np.random.default_rng(0))
    seen = []
    monkeypatch.setattr(CaclaAgent, "hindsight_update", lambda self, *args: seen.append(args) or 0)
    env.reset(seed=1, options={"action": 0, "slot": 1})
    rollout(env, agent, 10, rng=np.random.default_rng(0), learn=True, others=[(1, 0), (2, 2)])
    assert len(seen) == 20
    with pytest.raises(ValueError, match="hindsight"):
        with_overrides(Config(), {"cacla.hindsight": -1})


def test_hindsight_needs_the_stream_and_a_step_to_follow(tmp_path):
    with pytest.raises(ValueError, match="hindsight"):
        with_overrides(Config(), {"cacla.hindsight": 2, "protocol.name": "first_success",
                                  "env.terminate_on_success": True})
    env = ICubTableEnv()
    obs, _ = env.reset(seed=1, options={"action": "touch", "slot": "left"})
    other = env.other_command("push", "right", obs)
    with pytest.raises(ValueError, match="other_step follows a step"):
        env.other_step(other, obs)


def test_training_draws_hindsight_commands_only_when_asked(monkeypatch):
    from actionwords import stream as S
    from actionwords.lexicon import all_scenes

    cfg = Config()
    drawn = []
    real = S._hindsight
    monkeypatch.setattr(S, "_hindsight",
                        lambda rng, combos, given, k: drawn.append((given, k)) or real(rng, combos, given, k))
    plan = [(0, 1, 0), (2, 0, 1), (1, 2, 2)]
    for k in (0, 2):
        env = ICubTableEnv(cfg.env)
        agent = CaclaAgent(env.observation_space.shape[0], 4, CaclaConfig(hindsight=k), np.random.default_rng(0))
        calls = []
        monkeypatch.setattr(agent, "hindsight_update", lambda *args: calls.append(args) or 0)
        S.train_stream(env, agent, plan, all_scenes(), np.random.default_rng(3), cfg.protocol)
        assert bool(calls) == (k > 0)
    assert drawn and all(k == 2 for _, k in drawn)
    assert real(np.random.default_rng(0), [(0, 0), (0, 1), (1, 1)], (0, 1), 5) == [(0, 0), (1, 1)]  # all others
    others = real(np.random.default_rng(0), [(a, s) for a in range(3) for s in range(3)], (0, 1), 2)
    assert len(others) == 2 and (0, 1) not in others and len(set(others)) == 2


@pytest.mark.parametrize("variance_scaled, steps", [(True, 2), (False, 1)])
def test_the_hindsight_rule_by_hand(variance_scaled, steps):
    """delta = r + gamma V(s') - V(s) with the critic's values; no step at delta <= 0; otherwise ceil(delta / sd)
    actor steps towards the action (CACLA+Var) or one, each the actor's own step."""
    cfg = CaclaConfig(actor_hidden=5, critic_hidden=4, gamma=0.5, variance_scaled=variance_scaled)
    agent = CaclaAgent(3, 2, cfg, np.random.default_rng(0))
    agent.var = 0.0625  # sd 0.25
    s, s2, a = np.array([0.1, 0.2, 0.3]), np.array([0.3, 0.2, 0.1]), np.array([0.5, -0.5])
    agent.value = lambda x: 0.5 if x is s else 0.2 if x is s2 else float("nan")  # V(s) = 0.5, V(s') = 0.2
    twin = CaclaAgent(3, 2, cfg, np.random.default_rng(0))
    critic, var = agent.critic.W1.copy(), agent.var
    for reward in (0.4, -0.3):  # delta = 0.4 + 0.1 - 0.5 = 0 exactly, then below 0: no step
        assert agent.hindsight_update(s, a, reward, s2) == 0
        np.testing.assert_array_equal(agent.actor.W1, twin.actor.W1)
    assert agent.hindsight_update(s, a, 0.7, s2) == steps  # delta = 0.3: 0.3 / 0.25 = 1.2, two steps with Var
    for _ in range(steps):
        twin.actor_step(s, a)
    for name in ("W1", "b1", "W2", "b2"):
        np.testing.assert_array_equal(getattr(agent.actor, name), getattr(twin.actor, name))
    np.testing.assert_array_equal(agent.critic.W1, critic)
    assert agent.var == var


def test_the_hindsight_commands_are_distinct_others_and_all_of_them_leave_the_draws_alone():
    from actionwords import stream as S

    combos = [(a, s) for a in range(3) for s in range(3)]
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    assert S._hindsight(rng, combos, (0, 1), 8) == [c for c in combos if c != (0, 1)]  # k = all the others
    assert rng.bit_generator.state == state  # taking all of them draws nothing
    for _ in range(300):
        others = S._hindsight(rng, combos, (1, 1), 7)
        assert len(set(others)) == 7 and (1, 1) not in others and others == sorted(others)
