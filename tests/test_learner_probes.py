"""The learner probes of stream_probe.py behind docs/action.md's "Why CACLA lets go of it": n-step TD errors, a
threshold on the TD error, the coin control, self-imitation, the batch learner, the greedy critic, and
advantage_probe.py's twins and its script's critic."""

import math

import numpy as np
import pytest

from actionwords.cacla import CaclaAgent, CaclaConfig

pytestmark = pytest.mark.usefixtures("benchmarks_on_path")  # tests/conftest.py


def walk(agent, seed: int, steps: int = 80, jump: float = 0.1):
    """Random transitions, the stream jumping (a new command) with probability ``jump``."""
    rng = np.random.default_rng(seed)
    obs = rng.uniform(-1, 1, 11)
    for _ in range(steps):
        nxt = rng.uniform(-1, 1, 11) if rng.random() < jump else np.clip(obs + rng.normal(0, 0.05, 11), -1, 1)
        agent.update(obs, rng.uniform(-1, 1, 4), float(rng.normal()), nxt, False)
        obs = nxt
    return agent


def same_weights(a, b):
    for na, nb in ((a.actor, b.actor), (a.critic, b.critic)):
        for k, v in na.params().items():
            np.testing.assert_array_equal(nb.params()[k], v)


def first_state_gain(agent) -> float:
    """One pass along a chain of six one-hot states paying 10 at its end, then a jump of the stream (the steps
    still waiting learn): how much the first state's value rose."""
    states = [np.eye(11)[i] for i in range(6)]
    before = agent.value(states[0])
    for i, (s, s_next) in enumerate(zip(states, states[1:])):
        agent.update(s, np.zeros(4), 10.0 * (i == 4), s_next, False)
    agent.update(states[0], np.zeros(4), 0.0, states[1], False)
    assert len(agent.pending) <= 1  # only the step after the jump waits
    return agent.value(states[0]) - before


def test_one_step_nstep_cacla_is_cacla_and_longer_ones_carry_a_late_reward_back():
    from stream_probe import NStepCacla

    same_weights(walk(CaclaAgent(11, 4, CaclaConfig(), np.random.default_rng(0)), 1),
                 walk(NStepCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 1), 1))
    # a chain of five states paying only at its end: after one pass a 5-step learner has raised the first state's
    # value several times more than a one-step learner, whose error has not reached it yet
    gains = {n: first_state_gain(NStepCacla(11, 4, CaclaConfig(), np.random.default_rng(0), n)) for n in (1, 5)}
    assert gains[5] > 3 * abs(gains[1])  # (the one-step learner moves it a little: the states share biases)


def test_the_threshold_keeps_only_the_actor_steps_whose_td_error_stands_out():
    from stream_probe import ThresholdCacla

    same_weights(walk(CaclaAgent(11, 4, CaclaConfig(), np.random.default_rng(0)), 2),
                 walk(ThresholdCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 0.0), 2))
    obs, action = np.full(11, 0.2), np.array([0.9, -0.9, 0.5, -0.5])
    agent = ThresholdCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 2.0)  # var starts at 1: sd 1
    assert agent.actor_update(obs, action, 1.5) == 0  # above 0, below 2 sd: no step
    assert agent.actor_update(obs, action, 2.5) >= 3  # above: CACLA+Var's ceil(delta / sd) steps
    assert agent.var != 1.0  # the variance is tracked either way


def test_the_coin_control_steps_as_often_as_delta_is_positive_but_whatever_its_sign():
    from stream_probe import CoinCacla

    agent = CoinCacla(11, 4, CaclaConfig(), np.random.default_rng(0), True)
    rng = np.random.default_rng(5)
    obs, action = np.full(11, 0.2), np.zeros(4)
    late = []
    for i in range(6000):
        delta = float(rng.choice([-2.0, 2.0], p=[0.7, 0.3]))  # positive three times in ten
        stepped = agent.actor_update(obs, action, delta) > 0
        if i >= 4000:
            late.append((delta > 0, stepped))
    late = np.array(late)
    assert abs(late[:, 1].mean() - 0.3) < 0.05  # as often as delta > 0 ...
    assert abs(late[late[:, 1], 0].mean() - 0.3) < 0.1  # ... but on negative deltas as often as on positive


def test_the_advantage_probes_twins_part_only_at_the_perturbation():
    from advantage_probe import twin_returns

    from actionwords.config import Config
    from actionwords.lexicon import all_scenes

    cfg = Config()
    options = {"action": 1, "slot": 0, "scene": all_scenes()[0], "arm": None}
    none = np.zeros((1, 4))
    state, r1, nxt, ret, terms = twin_returns(cfg, 7, options, 3, none, 4, 0.7)
    assert r1[0] == r1[1] and ret[0] == ret[1] and np.array_equal(nxt[0], nxt[1])  # a zero perturbation: twins
    state2, r2, nxt2, ret2, _ = twin_returns(cfg, 7, options, 3, np.full((1, 4), 0.8), 4, 0.7)
    assert np.array_equal(state, state2) and ret2[0] == ret[0]  # the same state, the same script's return
    assert not np.array_equal(nxt2[1], nxt2[0])  # the perturbed twin went elsewhere
    assert set(terms[0]) >= {"distance", "approach"}
    from stream_probe import N_CRITIC_STATE  # a critic that sees the state reads it after each observation
    state3, r3, nxt3, ret3, _ = twin_returns(cfg, 7, options, 3, np.full((1, 4), 0.8), 4, 0.7, sees_state=True)
    assert state3.size == state.size + N_CRITIC_STATE and np.array_equal(state3[:state.size], state)
    assert np.array_equal(nxt3[1][:state.size], nxt2[1]) and np.array_equal(ret3, ret2)
    assert state3[state.size + 11] == 3 / cfg.env.episode_steps  # three steps into the window



def test_the_centred_probe_learner_is_the_packages_centred_cacla():
    from dataclasses import replace

    from stream_probe import CentredCacla

    same_weights(walk(CaclaAgent(11, 4, replace(CaclaConfig(), centred=True), np.random.default_rng(0)), 6),
                 walk(CentredCacla(11, 4, CaclaConfig(), np.random.default_rng(0), True), 6))


def test_success_imitation_keeps_only_successful_windows_and_pulls_the_actor_back_to_them():
    from stream_probe import SuccessImitation

    rng = np.random.default_rng(4)
    agent = SuccessImitation(11, 4, CaclaConfig(), np.random.default_rng(0), 4, capacity=30)
    good, bad = np.full(11, 0.3), np.full(11, -0.3)
    target = np.array([0.8, -0.8, 0.5, -0.5])
    for _ in range(10):
        agent.update(bad, rng.uniform(-1, 1, 4), -1.0, bad, False)
    agent.window_done(False)  # a failed window is dropped
    assert agent.buffer == [] and agent.window == []
    for _ in range(5):
        agent.update(bad, rng.uniform(-1, 1, 4), -1.0, bad, False)
    agent.new_command()  # a changed command: the steps before it are not the judged command's
    for _ in range(10):
        agent.update(good, target, 0.0, good, False)
    agent.window_done(True)
    assert len(agent.buffer) == 10 and all(np.array_equal(o, good) for o, _ in agent.buffer)
    before = np.linalg.norm(agent.act(good) - target)
    for _ in range(50):  # steps whose TD error is negative: CACLA leaves the actor, the kept window pulls it
        agent.update(bad, rng.uniform(-1, 1, 4), -5.0, bad, False)
    assert np.linalg.norm(agent.act(good) - target) < 0.5 * before
    for w in range(3):  # the last ``capacity`` pairs are kept, the oldest replaced first
        agent.window = [(np.full(11, float(w)), target)] * 10
        agent.window_done(True)
    assert sorted({float(o[0]) for o, _ in agent.buffer}) == [0.0, 1.0, 2.0]


def test_greedy_success_imitation_keeps_the_actors_own_change_not_the_explored_one():
    from stream_probe import GreedySuccessImitation

    agent = GreedySuccessImitation(11, 4, CaclaConfig(), np.random.default_rng(0), 1)
    obs = np.full(11, 0.2)
    greedy = agent.act(obs)
    agent.update(obs, np.array([1.0, -1.0, 1.0, -1.0]), 5.0, obs, False)  # explored far from the actor
    agent.window_done(True)
    np.testing.assert_array_equal(agent.buffer[0][1], greedy)


def test_the_batch_learner_waits_for_its_batch_and_sums_td_errors_along_each_stretch_of_the_stream():
    from stream_probe import BatchCacla

    cfg = CaclaConfig()
    agent = BatchCacla(11, 4, cfg, np.random.default_rng(0), 5)
    for v in agent.critic.params().values():
        v[...] = 0.0  # V = 0: each TD error is its reward
    s = [np.eye(11)[i] for i in range(6)]
    # a stretch s0 -> s1 -> s2, then a jump (s3 does not follow from s2's next state s5), s3 -> s4
    for o, r, n in ((s[0], 1.0, s[1]), (s[1], 0.0, s[2]), (s[2], 2.0, s[5]), (s[3], 4.0, s[4])):
        agent.update(o, np.zeros(4), r, n, False)
    adv, ret = agent.advantages()
    gl = cfg.gamma * agent.lam
    np.testing.assert_allclose(adv, [1.0 + gl * (0.0 + gl * 2.0), gl * 2.0, 2.0, 4.0])
    np.testing.assert_allclose(ret, adv)  # lambda-returns: A + V, V = 0
    weights = {k: v.copy() for k, v in agent.actor.params().items()}
    assert len(agent.steps) == 4  # nothing learned yet
    agent.update(s[4], np.zeros(4), -1.0, s[5], True)  # the fifth step fills the batch: it is fitted
    assert agent.steps == [] and any(not np.array_equal(v, agent.actor.params()[k]) for k, v in weights.items())
    assert agent.fits[0]["positive"] == 0.8  # four of the five steps paid or carried a later pay back


def test_the_batch_learner_moves_the_actor_where_a_change_did_better_and_holds_it_elsewhere():
    from stream_probe import BatchCacla

    rng = np.random.default_rng(1)
    good, bad = rng.uniform(-1, 1, (2, 11))
    agent = BatchCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 10 ** 6)
    target = np.array([0.8, -0.8, 0.8, -0.8])
    before = {"good": agent.act(good), "bad": agent.act(bad)}
    for _ in range(50):  # each state its own stretch: its advantage is its reward less its value
        agent.update(good, target, 5.0, rng.uniform(-1, 1, 11), True)
        agent.update(bad, -target, -5.0, rng.uniform(-1, 1, 11), True)
    agent.fit()
    moved_good = np.linalg.norm(agent.act(good) - before["good"])
    assert np.linalg.norm(agent.act(good) - target) < np.linalg.norm(before["good"] - target)
    assert np.linalg.norm(agent.act(bad) - before["bad"]) < 0.2 * moved_good  # anchored, not pushed to -target
    assert agent.value(good) > agent.value(bad)  # the critic fitted to the returns


def test_the_greedy_critic_learns_only_from_greedy_steps_and_the_actor_from_explored_ones():
    from stream_probe import GreedyCriticCacla

    obs, nxt = np.full(11, 0.2), np.full(11, -0.2)
    rng = np.random.default_rng(0)
    never = GreedyCriticCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 0.0)
    np.testing.assert_array_equal(never.explore(obs, rng), never.act(obs))  # no noise at a greedy step
    critic = {k: v.copy() for k, v in never.critic.params().items()}
    never.update(obs, never.act(obs), 1.0, nxt, False)
    assert any(not np.array_equal(v, never.critic.params()[k]) for k, v in critic.items())

    always = GreedyCriticCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 1.0)
    explored = always.explore(obs, rng)
    assert not np.array_equal(explored, always.act(obs))
    critic = {k: v.copy() for k, v in always.critic.params().items()}
    before = np.linalg.norm(always.act(obs) - explored)
    delta, steps = always.update(obs, explored, 10.0, nxt, False)  # an explored change that paid
    assert delta > 0 and steps >= 1 and np.linalg.norm(always.act(obs) - explored) < before
    for k, v in critic.items():  # an exploring step teaches the critic nothing
        np.testing.assert_array_equal(always.critic.params()[k], v)


def test_the_advantage_probes_script_critic_learns_from_greedy_steps_only_when_it_explores_at_a_share():
    from advantage_probe import NoisyScript

    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv()
    obs, _ = env.reset(seed=0, options={"action": "touch", "slot": 0, "arm": "box"})
    for share, explored, learns in ((1.0, True, True), (0.5, True, False), (0.5, False, True)):
        agent = NoisyScript(env, CaclaConfig(), np.random.default_rng(0), share)
        agent.explored = explored
        before = agent.critic.W2.copy()
        agent.update(obs, np.zeros(4), 1.0, obs, False)
        assert (not np.array_equal(before, agent.critic.W2)) == learns
    plain, draws = NoisyScript(env, CaclaConfig(), np.random.default_rng(0)), np.random.default_rng(5)
    plain.explore(obs, draws)
    same = np.random.default_rng(5)
    same.standard_normal(4)  # at a share of 1, exploring draws only its noise, as before the option existed
    assert draws.bit_generator.state == same.bit_generator.state
    greedy = NoisyScript(env, CaclaConfig(), np.random.default_rng(0), 0.0)
    np.testing.assert_array_equal(greedy.explore(obs, np.random.default_rng(1)), greedy.script.act(obs))
    assert not greedy.explored


def test_the_asymmetric_critic_reads_what_the_reward_depends_on_and_the_actor_does_not_see():
    from stream_probe import N_CRITIC_STATE, AsymmetricCacla, critic_state

    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv()
    obs, _ = env.reset(seed=0, options={"action": "touch", "slot": 1, "arm": "box"})
    x = critic_state(env)
    assert x.shape == (N_CRITIC_STATE,) and np.all(np.abs(x) <= 1.0)
    assert x[8] == 0.0 and x[11] == 0.0 and x[-1] == 0.0  # not touched, at the window's start, not met
    np.testing.assert_array_equal(x[3:6], 0.0)  # the target has not moved
    agent = AsymmetricCacla(obs.size, 4, CaclaConfig(), np.random.default_rng(0), True)
    agent.attach(env)
    assert agent.critic.W1.shape[1] == obs.size + N_CRITIC_STATE and agent.actor.W1.shape[1] == obs.size
    a = agent.explore(obs, np.random.default_rng(1))
    np.testing.assert_array_equal(agent._x, np.concatenate([obs, x]))
    before = agent.critic.W1.copy()
    nxt, r, term, _, info = env.step(a)
    agent.update(obs, info["applied_action"], r, nxt, term)
    assert not np.array_equal(before, agent.critic.W1)
    assert critic_state(env)[11] == 1 / env.config.episode_steps  # one step into the window


def test_the_advantage_probes_q_critic_learns_towards_the_reward_and_the_next_value_and_is_summarised():
    from advantage_probe import NoisyScript, summary

    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv()
    obs, _ = env.reset(seed=0, options={"action": "point", "slot": 2, "arm": "box"})
    agent = NoisyScript(env, CaclaConfig(), np.random.default_rng(0), q_critic=True)
    a = np.full(4, 0.3)
    target = lambda: 2.0 + 0.7 * agent.value(obs)  # noqa: E731  (a state that steps to itself, paying 2)
    before = abs(agent.q_value(obs, a) - target())
    for _ in range(300):
        agent.update(obs, a, 2.0, obs, False)
    assert abs(agent.q_value(obs, a) - target()) < 0.1 * before
    rows = [{"advantage": adv, "delta": d, "delta_script": 0.0, "expected_delta": 0.0, "reward_gap": float(q),
             "term_advantage": {}, "q_gap": q} for adv, d, q in ((1, 1, 1), (-1, 1, -1), (1, -1, -2), (-1, -1, 1))]
    out = summary(rows)
    assert out["better_given_q_gap_positive"] == 0.5 and out["q_sign_agreement"] == 0.5
    assert "q_gap_positive" not in summary([{k: v for k, v in r.items() if k != "q_gap"} for r in rows])


def test_a_synced_twin_steps_as_the_env_does_and_the_paired_learner_compares_with_the_greedy_change():
    from stream_probe import PairedCacla, sync_twin

    from actionwords.world.env import ICubTableEnv

    env, twin = ICubTableEnv(), ICubTableEnv()
    twin.reset(seed=9)
    rng = np.random.default_rng(0)
    for command in range(3):
        env.reset(seed=command, options={"action": command, "slot": 2 - command, "arm": "workspace"})
        for t in range(25):
            if t == 12:
                env.set_command((command + 1) % 3, command)  # a changed command, its memory and goal anew
            a = np.clip(rng.normal(0, 0.6, 4), -1, 1)
            sync_twin(twin, env)
            o2, r2, *_ = twin.step(a)
            o1, r1, *_ = env.step(a)
            assert np.array_equal(o1, o2) and r1 == r2

    obs, _ = env.reset(seed=4, options={"action": "touch", "slot": 1, "arm": "box"})
    agent = PairedCacla(obs.size, 4, CaclaConfig(sigma_start=0.0), np.random.default_rng(0), True)
    agent.attach(env)
    for _ in range(5):
        a = agent.explore(obs, np.random.default_rng(1))  # no noise: the explored change is the greedy one
        nxt, r, term, _, info = env.step(a)
        assert agent._greedy[0] == r and np.array_equal(agent._greedy[1], nxt)
        td, steps = agent.update(obs, a, r, nxt, term)
        assert agent.pair_signal == 0.0 and steps == 0 and td != 0.0  # no better than itself, whatever V
        obs = nxt
    a = agent.explore(obs, np.random.default_rng(1))
    nxt, r, term, _, info = env.step(a)
    agent.update(obs, a, r + 1.0, nxt, term)  # as if the explored change had paid 1 more than the greedy one
    assert agent.pair_signal == pytest.approx(1.0, abs=1e-12)  # (r + 1) - r, rounded


def test_the_paired_learner_behind_the_script_inputs_reads_the_twins_extra_inputs_too():
    from imitation_probe import ScriptInputs

    from actionwords.world.env import EnvConfig, ICubTableEnv

    env = ICubTableEnv(EnvConfig(stages=False))  # the paper's 11 inputs, as the probe's figures were measured
    obs, _ = env.reset(seed=2, options={"action": "push", "slot": 0, "arm": "box"})
    agent = ScriptInputs(env, CaclaConfig(sigma_start=0.0), np.random.default_rng(0), ("target", "phase"),
                         ("paired", True))
    phases = set()
    for _ in range(40):  # no noise: the env takes the twin's change, so both must read the same next inputs
        a = agent.explore(obs, np.random.default_rng(1))
        r_twin, x_twin, _ = agent.agent._greedy
        nxt, r, term, _, info = env.step(a)
        agent.update(obs, info["applied_action"], r, nxt, term)
        np.testing.assert_array_equal(x_twin, agent._inputs(nxt))  # the fingertip and the phase, from the twin
        assert agent.agent.pair_signal == 0.0
        phases.add(int(x_twin[-6:].argmax()))
        obs = nxt
    assert len(phases) >= 2  # the script's plan moved on a waypoint in between


def test_the_oracle_behind_the_script_inputs_rolls_its_twins_out_on_the_twins_own_extra_inputs():
    from imitation_probe import ScriptInputs

    from actionwords.world.env import EnvConfig, ICubTableEnv

    env = ICubTableEnv(EnvConfig(stages=False))  # the paper's 11 inputs, as the probe's figures were measured
    obs, _ = env.reset(seed=2, options={"action": "push", "slot": 0, "arm": "box"})
    agent = ScriptInputs(env, CaclaConfig(sigma_start=0.0), np.random.default_rng(0), ("target", "phase"),
                         ("oracle", 30))
    agent.agent.new_command()  # the command was given before the agent was hooked to the env
    seen, make = [], agent.agent.rollout_inputs

    def spy(twin):
        inputs = make(twin)
        return lambda o: seen.append((twin, inputs(o))) or seen[-1][1]

    agent.agent.rollout_inputs = spy
    a = agent.explore(obs, np.random.default_rng(1))
    assert agent.agent.oracle == 0.0  # no noise: both twins take the greedy change and follow the same path
    rolled = [x for twin, x in seen if twin is agent.agent.twin]
    assert len(rolled) == 30
    for x in rolled:  # the env, following the same greedy actor, reads what the twin read
        obs, *_ = env.step(a)
        a = agent.act(obs)
        np.testing.assert_array_equal(agent._inputs(obs), x)
    assert len({int(x[-6:].argmax()) for x in rolled}) >= 2  # the twin's script moved on a waypoint in between
    env.close()


def test_one_joint_exploration_changes_one_joint_and_the_actor_steps_only_along_it():
    from stream_probe import OneJointCacla

    agent = OneJointCacla(11, 4, CaclaConfig(), np.random.default_rng(0), True)
    obs, rng = np.full(11, 0.3), np.random.default_rng(2)
    for _ in range(20):
        a = agent.explore(obs, rng)
        assert np.count_nonzero(a != agent.act(obs)) == 1  # one joint explored, the others the actor's own
    explored = agent.act(obs)
    explored[2] += 0.5
    before = agent.act(obs)
    agent.actor_update(obs, explored, 3.0)
    moved = np.abs(agent.act(obs) - before)
    assert moved[2] > 5 * max(moved[0], moved[1], moved[3])  # towards the change tried, on its joint


def test_the_paired_threshold_steps_only_where_the_paired_signal_stands_out():
    from stream_probe import PairedThresholdCacla

    agent = PairedThresholdCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 2.0)  # var starts at 1: rms 1
    obs, action = np.full(11, 0.2), np.array([0.9, -0.9, 0.5, -0.5])
    assert agent.actor_update(obs, action, 1.5) == 0  # better, but not by 2 rms: no step
    assert agent.actor_update(obs, action, 2.5) >= 3  # above: CACLA+Var's steps


def test_the_averaged_actor_acts_with_a_running_average_of_the_learning_actors_weights():
    from stream_probe import AveragedCacla

    agent = AveragedCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 0.25)
    obs, nxt = np.full(11, 0.2), np.full(11, -0.1)
    agent.actor.params()["b2"][...] = 0.5  # written in before learning (as a fitted actor is): the average starts there
    start = {k: v.copy() for k, v in agent.actor.params().items()}
    assert np.array_equal(agent.act(obs), agent.actor.forward(obs))  # no update yet: the actor itself
    agent.update(obs, np.array([0.9, -0.9, 0.5, -0.5]), 10.0, nxt, False)  # a large reward: the actor steps
    live, avg = agent.actor.params(), agent.average.params()
    for k in live:
        assert np.allclose(avg[k], start[k] + 0.25 * (live[k] - start[k]))  # a quarter of the way
    assert not np.allclose(agent.act(obs), agent.actor.forward(obs))
    assert np.array_equal(agent.act(obs), agent.average.forward(obs))
    assert np.array_equal(agent.hidden(obs), agent.average.hidden(obs))
    assert np.array_equal(agent.explore(obs, np.random.default_rng(1)),
                          np.clip(agent.actor.forward(obs) + agent.sigma * np.random.default_rng(1).standard_normal(4),
                                  -1, 1))  # training explores around the learning actor


def test_the_scaled_reward_learner_learns_from_the_reward_times_its_scale():
    from stream_probe import ScaledRewardCacla

    obs, nxt, action = np.full(11, 0.2), np.full(11, -0.1), np.array([0.9, -0.9, 0.5, -0.5])
    scaled = ScaledRewardCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 0.1)
    plain = CaclaAgent(11, 4, CaclaConfig(), np.random.default_rng(0))
    assert scaled.update(obs, action, 10.0, nxt, False) == plain.update(obs, action, 1.0, nxt, False)
    assert np.array_equal(scaled.critic.W1, plain.critic.W1) and np.array_equal(scaled.actor.W1, plain.actor.W1)


def test_checkpoints_copy_the_actor_at_even_points_of_the_plan_and_measure_each_after_training():
    from stream_probe import Checkpoints

    from actionwords.cacla import MLP

    actor = MLP(3, 4, 2, np.random.default_rng(0), bounded=True, init_scale=0.3)
    told = []
    saved = Checkpoints(actor, 10, 4, then=told.append)
    assert saved.at == [2, 5, 8, 10]  # round(10 i / 4), i = 1..4
    for i in range(10):
        actor.b2[...] = i + 1  # the weights after the (i + 1)-th command
        saved({"command": i})
    assert told == [{"command": i} for i in range(10)]  # the progress it wraps still hears every command
    trained = actor.b2.copy()
    curve = saved.curve(lambda: {"b2": float(actor.b2[0])})
    assert curve == [{"commands": 0, "b2": 0.0}, {"commands": 2, "b2": 2.0}, {"commands": 5, "b2": 5.0},
                     {"commands": 8, "b2": 8.0}, {"commands": 10, "b2": 10.0}]
    assert np.array_equal(actor.b2, trained)  # the trained weights are back


def test_the_probe_refuses_checkpoints_with_a_learner_variant():
    from stream_probe import train_agent

    with pytest.raises(ValueError, match="checkpoints go with one actor that acts as CACLA"):
        train_agent(0, {"cacla.episodes_per_slot": 1}, checkpoints=2, average=0.01)


def test_the_output_step_learner_moves_the_output_a_set_share_of_the_way_whatever_the_gradient():
    from stream_probe import OutputStepCacla

    obs, action = np.full(11, 0.3), np.array([0.9, -0.9, 0.5, -0.5])
    for scale in (0.3, 1.0):  # larger weights, larger gradients (and outputs near saturation): the same share
        agent = OutputStepCacla(11, 4, CaclaConfig(init_scale=scale), np.random.default_rng(0), 0.01)
        before = agent.act(obs)
        assert agent.actor_update(obs, action, 0.5) == 1  # delta / sqrt(var) = 0.5: one step
        moved = agent.act(obs) - before
        share = moved @ (action - before) / ((action - before) @ (action - before))
        assert share == pytest.approx(0.01, rel=0.05)  # to first order: exactly
        assert agent.actor_update(obs, action, -1.0) == 0  # delta <= 0: no step
    agent = OutputStepCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 0.01)
    agent.schedule(0.5)  # half way through training: the rates at 55%, the share too
    err = action - agent.act(obs)
    fresh = OutputStepCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 0.01)  # the same weights, factor 1
    assert agent.rate(obs, err) == pytest.approx(0.55 * fresh.rate(obs, err))
    agent = OutputStepCacla(11, 4, CaclaConfig(), np.random.default_rng(0), 0.5)
    agent.actor.b2[...] = 8.0  # outputs saturated at +1: the share's rate would be huge; CACLA's own caps it
    assert agent.rate(obs, -np.ones(4)) == agent.config.actor_lr


def test_the_oracle_learner_reads_the_difference_of_two_twins_discounted_futures_to_the_windows_end():
    from stream_probe import OracleCacla, hook_new_command, sync_twin

    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv()
    agent = OracleCacla(env.observation_space.shape[0], 4, CaclaConfig(), np.random.default_rng(0), 3)
    agent.attach(env)
    hook_new_command(env, agent)
    obs, _ = env.reset(seed=3)
    assert agent.window_end == env.config.episode_steps  # the command given at the reset: a full window
    twin = ICubTableEnv()
    twin.reset(seed=0)

    def future(change, steps):  # by hand: a fresh twin from the env's state, discounted at gamma
        sync_twin(twin, env)
        o, g = None, 0.0
        for k in range(steps):
            o, r, *_ = twin.step(change if k == 0 else agent.act(o))
            g += agent.config.gamma ** k * r
        return g

    before = env.world.data.qpos.copy()
    a = agent.explore(obs, np.random.default_rng(1))
    assert np.array_equal(env.world.data.qpos, before)  # only the twins moved
    assert agent.oracle == future(a, 4) - future(agent.act(obs), 4)  # the change and 3 steps of the actor
    agent.window_end = env.steps + 2  # two steps left in the window: the futures stop there
    a = agent.explore(obs, np.random.default_rng(2))
    assert agent.oracle == future(a, 2) - future(agent.act(obs), 2)
    env.set_command("touch", "left")  # a changed command: a full window from the change
    assert agent.window_end == env.steps + env.config.episode_steps
    # the actor steps on the oracle's sign, not the TD error's (var starts at 1: ceil(signal) steps)
    nxt = obs.copy()
    agent.oracle = 2.0
    delta, n = agent.update(obs, a, -100.0, nxt, False)
    assert delta < 0 and n == 2
    agent.oracle = -2.0
    delta, n = agent.update(obs, a, 100.0, nxt, False)
    assert delta > 0 and n == 0
    env.close()
    twin.close()

def test_checkpoints_refuse_more_points_than_the_plan_has_commands():
    from stream_probe import Checkpoints

    from actionwords.cacla import MLP

    actor = MLP(3, 4, 2, np.random.default_rng(0), bounded=True, init_scale=0.3)
    assert len(Checkpoints(actor, 3, 3).at) == 3
    for k in (0, 4):
        with pytest.raises(ValueError, match="K must be 1..3"):
            Checkpoints(actor, 3, k)


def test_the_imitation_probes_checkpoints_refuse_a_learner_that_acts_otherwise_and_take_one_that_acts_as_cacla():
    from imitation_probe import ScriptInputs, train

    from actionwords.config import Config
    from actionwords.world.env import ICubTableEnv

    cfg = Config()
    env = ICubTableEnv(cfg.env)
    env.reset(seed=0)
    averaged = ScriptInputs(env, cfg.cacla, np.random.default_rng(0), (), ("average", 0.01))
    with pytest.raises(ValueError, match="acts as CACLA's does"):
        train(env, averaged, [], [], np.random.default_rng(0), cfg.protocol, checkpoints=2)
    env.close()


@pytest.mark.parametrize("part", ["input", "reward"])
def test_a_stage_ablation_takes_out_only_its_half(part):
    from stream_probe import stages_ablated

    from actionwords.config import Config, with_overrides
    from actionwords.tasks import get_task
    from actionwords.world.env import ICubTableEnv

    with pytest.raises(ValueError, match="observe_stage_offset"):
        stages_ablated(ICubTableEnv(Config().env), part)  # the probes ran before the stage offset
    cfg = with_overrides(Config(), {"env.stages": True, "env.observe_stage_offset": False}).env
    full, cut = ICubTableEnv(cfg), ICubTableEnv(cfg)
    stages_ablated(cut, part)
    options = {"action": "push", "slot": "middle", "arm": "rest"}
    a, _ = full.reset(seed=4, options=options)
    b, _ = cut.reset(seed=4, options=options)
    rng = np.random.default_rng(0)
    for step in range(25):
        np.testing.assert_array_equal(a[:11], b[:11])
        if part == "input":
            assert not b[11:].any()
        else:
            np.testing.assert_array_equal(a[11:], b[11:])  # the stage shown ends as it would
        act = rng.uniform(-1, 1, 4)
        a, ra, *_, ia = full.step(act)
        b, rb, *_, ib = cut.step(act)
        plain = get_task("push").distance(cut.snapshot(), cut.goal)
        if part == "input":
            assert rb == ra and ib["hand_to_goal"] == ia["hand_to_goal"]
        else:
            assert ib["hand_to_goal"] == plain and ib["stage"] == ia["stage"]
            if ia["stage"] != "goal":
                assert ia["hand_to_goal"] > plain  # the full env's reward measured along the stages
    with pytest.raises(ValueError, match="env.stages"):
        stages_ablated(ICubTableEnv(with_overrides(Config(), {"env.stages": False}).env), part)
