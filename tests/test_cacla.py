"""CACLA on problems small enough to be sure of, and its update rules."""

from __future__ import annotations

import re

import numpy as np
import pytest

import actionwords.cacla as cacla_module
import actionwords.verb_split as verb_split
from actionwords.cacla import CaclaAgent, CaclaConfig, run_episode, train, training_plan
from helpers import AS_FIRST, AS_SECOND, saved_arrays


class PointMass1D:
    """x in [-1, 1] must reach a goal g; a in [-1, 1] moves x by 0.1 a (walls at +-1); r = -|x - g| / 0.1."""

    def __init__(self, steps: int = 20):
        self.steps = steps

    def reset(self, seed=None, options=None):
        rng = np.random.default_rng(seed)
        self.x = rng.uniform(-1, 1)
        self.g = (options or {}).get("goal", rng.uniform(-0.6, 0.6))
        self.t = 0
        return self._obs(), self._info()

    def _obs(self):
        return np.array([self.x, self.g])

    def _info(self):
        d = abs(self.x - self.g)
        return {"is_success": d < 0.05, "hand_to_goal": d}

    def step(self, a):
        last, x0 = abs(self.x - self.g), self.x
        self.x = float(np.clip(self.x + 0.1 * float(np.asarray(a)[0]), -1, 1))
        self.t += 1
        d = abs(self.x - self.g)
        r = -d / 0.1 + 10 * (last - d) / 0.1 * 0.1
        info = self._info()
        info["applied_action"] = np.array([(self.x - x0) / 0.1])  # the move carried out (the walls at +-1 stop it)
        return self._obs(), r, False, self.t >= self.steps, info


def greedy_success(env, agent, n=50, seed=1000):
    return np.mean([run_episode(env, agent, {}, seed=seed + i)["success"] for i in range(n)])


def test_cacla_learns_a_1d_reaching_task():
    env = PointMass1D()
    cfg = CaclaConfig(actor_hidden=10, critic_hidden=10, actor_lr=0.05, critic_lr=0.05, gamma=0.7)
    rng = np.random.default_rng(0)
    agent = CaclaAgent(2, 1, cfg, rng)
    before = greedy_success(env, agent)
    for ep in range(300):
        agent.sigma = 0.5 - 0.45 * ep / 299
        run_episode(env, agent, {}, rng=rng, learn=True, seed=ep)
    after = greedy_success(env, agent)
    assert before < 0.3
    assert after >= 0.9, after


def _agent(**kw):
    kw.setdefault("variance_scaled", False)  # the plain CACLA rule, one update per positive TD error, unless a test
    # asks for CACLA+Var (the default; tested on its own below)
    return CaclaAgent(3, 2, CaclaConfig(actor_hidden=5, critic_hidden=4, **kw), np.random.default_rng(1))


def test_actor_is_not_updated_when_td_error_is_not_positive():
    agent = _agent(gamma=0.9)
    s, s2 = np.array([0.1, -0.2, 0.3]), np.array([0.2, 0.0, -0.1])
    # a reward far below the value estimate makes delta negative
    before = {k: v.copy() for k, v in agent.actor.params().items()}
    critic_before = agent.critic.W2.copy()
    delta, n = agent.update(s, np.array([0.5, -0.5]), -100.0, s2, False)
    assert delta < 0 and n == 0
    for k, v in agent.actor.params().items():
        np.testing.assert_array_equal(v, before[k])
    assert not np.array_equal(agent.critic.W2, critic_before)  # the critic always learns


def test_actor_moves_towards_explored_action_when_td_error_is_positive():
    agent = _agent(gamma=0.9, actor_lr=0.1)
    s, s2 = np.array([0.1, -0.2, 0.3]), np.array([0.2, 0.0, -0.1])
    a = np.array([0.8, -0.8])
    gap_before = np.abs(a - agent.act(s)).sum()
    delta, n = agent.update(s, a, 100.0, s2, False)
    assert delta > 0 and n == 1
    assert np.abs(a - agent.act(s)).sum() < gap_before


class _Clipping:
    """One step; the environment carries out only ``applied`` of any action and pays a large reward."""

    applied = np.array([0.0, 0.3])

    def reset(self, seed=None, options=None):
        return np.array([0.1, -0.2, 0.3]), {}

    def step(self, a):
        return np.array([0.2, 0.0, -0.1]), 100.0, True, False, {"is_success": True, "hand_to_goal": 0.0,
                                                                 "applied_action": self.applied.copy()}


def test_the_actor_learns_the_applied_action_not_the_explored_one():
    s = np.array([0.1, -0.2, 0.3])
    after = {}
    for applied in (True, False):
        agent = _agent(gamma=0.9, actor_lr=0.2, learn_applied_action=applied)  # the same initial weights
        agent.sigma = 0.5
        explored = agent.explore(s, np.random.default_rng(3))  # the draw run_episode makes below
        run_episode(_Clipping(), agent, {}, rng=np.random.default_rng(3), learn=True)
        after[applied] = agent.act(s)
    assert np.abs(explored - _Clipping.applied).sum() > 0.2  # the two targets differ enough to tell apart
    gap = {k: np.abs(v - _Clipping.applied).sum() for k, v in after.items()}
    assert gap[True] < gap[False]  # learning the applied action lands nearer it ...
    assert np.abs(after[False] - explored).sum() < np.abs(after[True] - explored).sum()  # ... the other, nearer the explored


def test_critic_moves_towards_td_target():
    agent = _agent(gamma=0.5, critic_lr=0.1)
    s, s2 = np.array([0.1, -0.2, 0.3]), np.array([0.2, 0.0, -0.1])
    target = 1.0 + 0.5 * agent.value(s2)
    err_before = abs(target - agent.value(s))
    agent.update(s, np.zeros(2), 1.0, s2, False)
    assert abs(target - agent.value(s)) < err_before


def test_terminal_transition_does_not_bootstrap():
    agent = _agent(gamma=0.9)
    s, s2 = np.array([0.1, -0.2, 0.3]), np.array([0.2, 0.0, -0.1])
    v = agent.value(s)
    delta, _ = agent.update(s, np.zeros(2), 0.5, s2, True)
    assert delta == pytest.approx(0.5 - v)


def test_variance_scaled_makes_more_updates_for_large_td_errors():
    agent = _agent(variance_scaled=True, var_beta=0.001)
    agent.var = 0.01  # sd 0.1
    s, s2 = np.array([0.1, -0.2, 0.3]), np.array([0.2, 0.0, -0.1])
    delta, n = agent.update(s, np.array([0.3, 0.3]), 1.0 + agent.value(s), s2, True)
    assert n == int(np.ceil(delta / 0.1)) and n >= 10


def test_hidden_layer_is_40_units_by_default():
    agent = CaclaAgent(11, 4, CaclaConfig(), np.random.default_rng(0))
    assert agent.hidden(np.zeros(11)).shape == (40,)
    assert agent.actor.W1.shape == (40, 11) and agent.critic.W1.shape == (20, 11)
    assert np.all(np.abs(agent.act(np.ones(11))) <= 1)


def test_same_seed_same_weights_bit_for_bit():
    def run(seed):
        env = PointMass1D()
        rng = np.random.default_rng(seed)
        agent = CaclaAgent(2, 1, CaclaConfig(actor_hidden=6, critic_hidden=6), rng)
        for ep in range(20):
            run_episode(env, agent, {}, rng=rng, learn=True, seed=ep)
        return agent

    a, b, c = run(3), run(3), run(4)
    for k, v in a.actor.params().items():
        np.testing.assert_array_equal(v, b.actor.params()[k])
    assert not np.array_equal(a.actor.W1, c.actor.W1)


def test_save_load_round_trip(tmp_path):
    agent = _agent()
    path = tmp_path / "ac.npz"
    agent.save(path)
    back = CaclaAgent.load(path)
    x = np.array([0.3, 0.1, -0.4])
    np.testing.assert_array_equal(agent.act(x), back.act(x))
    assert agent.value(x) == back.value(x)
    assert list(tmp_path.iterdir()) == [path]


def test_load_rejects_corrupt_and_wrong_files(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="cannot read"):
        CaclaAgent.load(bad)
    arrays = saved_arrays(_agent(), tmp_path / "ok.npz")
    arrays["actor_W1"] = arrays["actor_W1"][:, :2]
    np.savez(tmp_path / "wrong.npz", **arrays)
    with pytest.raises(ValueError, match="actor_W1"):
        CaclaAgent.load(tmp_path / "wrong.npz")


def test_weights_saved_with_a_retired_key_load_only_at_its_inert_value(tmp_path):
    """A key removed from CaclaConfig (RETIRED_KEYS) in an old file loads where it did nothing, else is refused."""
    import json

    agent = _agent()
    arrays = saved_arrays(agent, tmp_path / "ok.npz")
    for key, value, loads in (("actor_error", "output", True), ("actor_error", "preactivation", False),
                              ("critic_state", False, True), ("critic_state", True, False),
                              ("noise_correlation", 0.0, True), ("noise_correlation", 0.5, False),
                              ("preactivation_limit", 0.5, True)):  # inert while actor_error was "output"
        config = json.loads(str(arrays["config"]))
        config[key] = value
        np.savez(tmp_path / "old.npz", **{**arrays, "config": np.array(json.dumps(config))})
        if loads:
            x = np.array([0.3, 0.1, -0.4])
            np.testing.assert_array_equal(CaclaAgent.load(tmp_path / "old.npz").act(x), agent.act(x))
        else:
            with pytest.raises(ValueError, match=key):
                CaclaAgent.load(tmp_path / "old.npz")


def test_training_plan_is_balanced_and_respects_held_out_pairs():
    rng = np.random.default_rng(0)
    plan = training_plan(30, rng)
    assert len(plan) == 90
    counts = {}
    for a, s, _ in plan:
        counts[(a, s)] = counts.get((a, s), 0) + 1
    assert set(counts.values()) == {10}
    kept = [(0, 1), (1, 2), (2, 0)]
    plan = training_plan(4, rng, combos=kept)
    assert {(a, s) for a, s, _ in plan} == set(kept)


def _record_training_episodes(monkeypatch, plan, code_slot, attend):
    """Run ``train`` with a stub episode runner; returns the options each episode was given, and the curve."""
    seen = []

    def fake_episode(env, agent, options, rng=None, learn=False, seed=None, on_step=None):
        seen.append(dict(options))
        return {"return": 0.0, "success": False, "steps": 1, "final_distance": 0.1}

    monkeypatch.setattr(cacla_module, "run_episode", fake_episode)
    agent = CaclaAgent(11, 4, CaclaConfig(), np.random.default_rng(0))
    code = lambda scene, a, s: np.eye(3)[code_slot(a, s)]  # noqa: E731 - a localizer that may be wrong
    curve = train(None, agent, plan, [None] * 36, np.random.default_rng(1), target_code=code, attend=attend)
    return seen, curve


def test_attended_training_goal_is_the_slot_the_code_points_at(monkeypatch):
    plan = [(0, 0, 3), (0, 1, 4), (1, 1, 5), (0, 2, 6)]
    wrong = lambda a, s: (s + 1) % 3  # noqa: E731 - always the next slot
    seen, curve = _record_training_episodes(monkeypatch, plan, wrong, attend=True)
    # (1, 1) -> code 2: pair (1, 2) is not in the plan (held out), so that episode keeps its slot and the true code
    assert [o["slot"] for o in seen] == [1, 2, 1, 0]
    assert [int(np.argmax(o["target_code"])) for o in seen] == [1, 2, 1, 0]
    assert [r.get("goal_slot") for r in curve] == [1, 2, None, 0]
    assert [r["slot"] for r in curve] == [0, 1, 1, 2]  # the planned (word's) slot stays in the record
    # "word": the goal is the word's object whatever the code says
    seen, curve = _record_training_episodes(monkeypatch, plan, wrong, attend=False)
    assert [o["slot"] for o in seen] == [0, 1, 1, 2]
    assert [int(np.argmax(o["target_code"])) for o in seen] == [1, 2, 2, 0]
    assert all("goal_slot" not in r for r in curve)


def test_action_shares_split_each_slots_episodes_among_the_actions():
    rng = np.random.default_rng(0)
    plan = training_plan(60, rng, shares=(1.0, 1.0, 4.0))
    counts = {}
    for a, s, _ in plan:
        counts[(a, s)] = counts.get((a, s), 0) + 1
    assert len(plan) == 180  # still 60 per slot
    assert {counts[(0, s)] for s in range(3)} == {10} and {counts[(2, s)] for s in range(3)} == {40}
    # spread over the whole plan, not in blocks: every third of it holds some of each action
    for third in (plan[:60], plan[60:120], plan[120:]):
        assert {a for a, _, _ in third} == {0, 1, 2}
    # shares that do not divide the budget: each slot still gets exactly its episodes
    for per_slot, shares in ((10, (1.0, 1.0, 2.0)), (6, (1.0, 1.0, 2.0)), (1, (1.0, 1.0, 1.5)), (7, (0.5, 1.0, 2.5))):
        plan = training_plan(per_slot, rng, shares=shares)
        assert len(plan) == 3 * per_slot
        for s in range(3):
            assert sum(1 for _, slot, _ in plan if slot == s) == per_slot


@pytest.mark.parametrize("bad", [{"gamma": 1.0}, {"actor_lr": -1}, {"actor_hidden": 0}, {"sigma_start": float("nan")},
                                 {"action_shares": (1.0, -1.0, 1.0)}, {"action_shares": (0.0, 0.0, 0.0)}])
def test_config_rejects_bad_values(bad):
    with pytest.raises(ValueError, match=list(bad)[0]):
        CaclaConfig(**bad).validate()


def test_centred_cacla_steps_on_delta_less_the_error_expected_at_the_state_and_saves_its_third_network(tmp_path):
    """With ``centred`` the actor reads delta - R(s), R learning delta's mean at s: a state whose TD error is
    always positive, whatever the action (a critic that cannot learn it), stops drawing the actor's steps; plain
    CACLA keeps stepping. The third network round-trips through save/load; off, there is none."""
    from dataclasses import replace

    rng = np.random.default_rng(3)
    obs, nxt = np.full(3, 0.2), np.full(3, 0.3)
    plain = CaclaAgent(3, 1, CaclaConfig(), np.random.default_rng(0))
    centred = CaclaAgent(3, 1, replace(CaclaConfig(), centred=True), np.random.default_rng(0))
    assert plain.residual is None and centred.residual is not None
    for a, b in ((plain.actor, centred.actor), (plain.critic, centred.critic)):  # drawn first, as without it
        for k, v in a.params().items():
            np.testing.assert_array_equal(v, b.params()[k])
    late = {}
    for name, agent in (("plain", plain), ("centred", centred)):
        agent.critic.step = lambda *args: None
        for _ in range(600):  # R learns the error to expect
            agent.update(obs, rng.uniform(-1, 1, 1), 3.0 + rng.normal(0, 0.5), nxt, False)
        late[name] = sum(agent.update(obs, rng.uniform(-1, 1, 1), 3.0 + rng.normal(0, 0.5), nxt, False)[1] > 0
                         for _ in range(100))
    assert late["plain"] == 100 and 20 < late["centred"] < 80
    path = tmp_path / "c.npz"
    centred.save(path)
    with np.load(path) as z:  # the file's names, which run folders keep
        assert {"residual_W1", "residual_b1", "residual_W2", "residual_b2"} <= set(z.files)
    back = CaclaAgent.load(path)
    np.testing.assert_array_equal(back.residual.forward(obs), centred.residual.forward(obs))


# ----------------------------------------------------------------- one learner per verb




def _per_verb(seed: int = 1):
    """Inputs [x, verb one-hot (2), y]; one learner per verb."""
    cfg = CaclaConfig(actor_hidden=5, critic_hidden=4, variance_scaled=False, per_verb=True)
    return verb_split.make_learner(4, 2, cfg, np.random.default_rng(seed), (1, 3))


def test_make_learner_gives_one_agent_unless_per_verb():
    cfg = CaclaConfig(actor_hidden=5, critic_hidden=4)
    one = verb_split.make_learner(4, 2, cfg, np.random.default_rng(1), (1, 3))
    assert type(one) is CaclaAgent
    two = _per_verb()
    assert isinstance(two, verb_split.ActorPerVerb) and len(two.agents) == 2
    with pytest.raises(ValueError, match="action block"):
        verb_split.ActorPerVerb(4, 2, cfg, np.random.default_rng(1), (3, 6))


def test_per_verb_acts_and_learns_only_with_the_commanded_verbs_learner():
    learner = _per_verb()
    first, second = learner.agents
    as_first, as_second = AS_FIRST, AS_SECOND
    np.testing.assert_array_equal(learner.act(as_first), first.act(as_first))
    np.testing.assert_array_equal(learner.act(as_second), second.act(as_second))
    np.testing.assert_array_equal(learner.hidden(as_second), second.hidden(as_second))
    def weights(agent):
        return {**agent.actor.params(), **{"c" + k: w for k, w in agent.critic.params().items()}}

    before = [{k: v.copy() for k, v in weights(a).items()} for a in learner.agents]
    delta, n = learner.update(as_second, np.array([0.9, -0.9]), 50.0, as_second, False)  # a positive TD error
    assert delta > 0 and n == 1
    after = [weights(a) for a in learner.agents]
    assert all(np.array_equal(before[0][k], after[0][k]) for k in before[0])  # the other verb's learner: untouched
    assert all(not np.array_equal(before[1][k], after[1][k]) for k in ("W1", "cW1"))  # its actor and critic moved


def test_per_verb_schedule_and_end_values_reach_every_learner():
    learner = _per_verb()
    learner.schedule(1.0)
    assert all(a.sigma == pytest.approx(a.config.sigma_end) for a in learner.agents)
    learner.sigma, learner.lr_scale = 0.33, 0.25
    assert [(a.sigma, a.lr_scale) for a in learner.agents] == [(0.33, 0.25)] * 2


def test_per_verb_save_load_round_trip_and_refusals(tmp_path):
    learner = _per_verb()
    learner.update(np.array([0.2, 1.0, 0.0, -0.3]), np.array([0.5, 0.5]), 9.0, np.zeros(4), True)
    path = tmp_path / "ac.npz"
    learner.save(path)
    back = verb_split.load_learner(path)
    assert isinstance(back, verb_split.ActorPerVerb)
    for x in (np.array([0.3, 1.0, 0.0, 0.1]), np.array([0.3, 0.0, 1.0, 0.1])):
        np.testing.assert_array_equal(learner.act(x), back.act(x))
        assert learner.value(x) == back.value(x)
    assert [a.var for a in back.agents] == [a.var for a in learner.agents]
    assert type(verb_split.load_learner(_saved_one(tmp_path))) is CaclaAgent
    arrays = saved_arrays(learner, tmp_path / "ok.npz")
    del arrays["verb1_critic_W2"]
    np.savez(tmp_path / "wrong.npz", **arrays)
    with pytest.raises(ValueError, match="verb1_critic_W2"):
        verb_split.load_learner(tmp_path / "wrong.npz")


def _saved_one(tmp_path):
    path = tmp_path / "one.npz"
    _agent().save(path)
    return path


def test_per_verb_learns_each_verbs_own_goal():
    """Two verbs on the same seen goal g ask for opposite places: x = g and x = -g. Each verb's learner learns
    its own from reward alone, and both verbs reach their goals."""

    class TwoVerbs(PointMass1D):
        def reset(self, seed=None, options=None):
            self.verb = (options or {}).get("verb", 0)
            super().reset(seed, options)
            self.seen, self.g = self.g, self.g if self.verb == 0 else -self.g
            return self._obs(), self._info()

        def _obs(self):
            return np.array([self.x, float(self.verb == 0), float(self.verb == 1), getattr(self, "seen", self.g)])

    env = TwoVerbs()
    cfg = CaclaConfig(actor_hidden=10, critic_hidden=10, actor_lr=0.05, critic_lr=0.05, gamma=0.7, per_verb=True)
    rng = np.random.default_rng(0)
    learner = verb_split.make_learner(4, 1, cfg, rng, (1, 3))
    before = [np.mean([run_episode(env, learner, {"verb": v}, seed=1000 + i)["success"] for i in range(40)])
              for v in (0, 1)]
    for ep in range(600):
        learner.sigma = 0.5 - 0.45 * ep / 599
        run_episode(env, learner, {"verb": ep % 2}, rng=rng, learn=True, seed=ep)
    after = [np.mean([run_episode(env, learner, {"verb": v}, seed=1000 + i)["success"] for i in range(40)])
             for v in (0, 1)]
    assert max(before) < 0.3 and min(after) >= 0.85, (before, after)


def test_critic_per_verb_learns_each_verbs_values_apart_and_one_shared_actor(tmp_path):
    cfg = CaclaConfig(actor_hidden=5, critic_hidden=4, variance_scaled=False, critic_per_verb=True)
    learner = verb_split.make_learner(4, 2, cfg, np.random.default_rng(1), (1, 3))
    assert isinstance(learner, verb_split.CriticPerVerb) and len(learner.critics) == 2
    as_first, as_second = AS_FIRST, AS_SECOND
    first = {k: v.copy() for k, v in learner.critics[0].params().items()}
    actor = learner.actor.W1.copy()
    v_second = learner.value(as_second)
    for x, critic in ((as_first, learner.critics[0]), (as_second, learner.critics[1])):  # each verb's own critic
        assert learner.value(x) == critic.forward(x)[0]
    delta, n = learner.update(as_second, np.array([0.9, -0.9]), 50.0, as_second, False)
    assert delta > 0 and n == 1
    # the other verb's critic is untouched
    assert all(np.array_equal(first[k], w) for k, w in learner.critics[0].params().items())
    assert learner.value(as_second) > v_second and not np.array_equal(actor, learner.actor.W1)
    np.testing.assert_array_equal(learner.act(as_first), learner.actor.forward(as_first))  # one actor for both
    learner.save(tmp_path / "ac.npz")
    back = verb_split.load_learner(tmp_path / "ac.npz")
    assert type(back) is verb_split.CriticPerVerb
    for x in (as_first, as_second):
        assert back.value(x) == learner.value(x)
        np.testing.assert_array_equal(back.act(x), learner.act(x))


SPLIT = "are different ways to split the learner by verb; choose one"


@pytest.mark.parametrize("bad, message", [
    ({"per_verb": True, "critic_per_verb": True}, f"cacla.per_verb and cacla.critic_per_verb {SPLIT}"),
    ({"critic_per_verb": True, "centred": True}, "cacla.critic_per_verb does not go with cacla.centred"),
    ({"verb_heads": True, "per_verb": True}, f"cacla.per_verb and cacla.verb_heads {SPLIT}"),
    ({"verb_heads": True, "critic_per_verb": True}, f"cacla.critic_per_verb and cacla.verb_heads {SPLIT}"),
    ({"heads_hide_verb": True}, "cacla.heads_hide_verb needs cacla.verb_heads"),
])
def test_per_verb_switches_that_do_not_go_together_are_refused(bad, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        CaclaConfig(**bad).validate()


def test_verb_heads_share_the_hidden_layer_and_learn_each_verbs_output_layer_apart(tmp_path):
    cfg = CaclaConfig(actor_hidden=5, critic_hidden=4, variance_scaled=False, verb_heads=True)
    learner = verb_split.make_learner(4, 2, cfg, np.random.default_rng(1), (1, 3))
    assert isinstance(learner, verb_split.VerbHeads) and len(learner.heads) == 2
    as_first, as_second = AS_FIRST, AS_SECOND
    heads = [(W2.copy(), b2.copy()) for W2, b2 in learner.heads]
    W1 = learner.actor.W1.copy()
    for obs, (W2, b2) in zip((as_first, as_second), heads):  # each verb acts through its own output layer
        np.testing.assert_allclose(learner.act(obs), np.tanh(W2 @ learner.hidden(obs) + b2))
    learner.update(as_second, np.array([0.9, -0.9]), 50.0, as_second, False)  # a positive TD error
    assert np.array_equal(learner.heads[0][0], heads[0][0])  # the other verb's head: untouched
    assert not np.array_equal(learner.heads[1][0], heads[1][0]) and not np.array_equal(learner.actor.W1, W1)
    learner.save(tmp_path / "ac.npz")
    back = verb_split.load_learner(tmp_path / "ac.npz")
    assert type(back) is verb_split.VerbHeads
    for x in (as_first, as_second, as_first):
        np.testing.assert_array_equal(back.act(x), learner.act(x))
        np.testing.assert_array_equal(back.hidden(x), learner.hidden(x))
    arrays = saved_arrays(learner, tmp_path / "ok.npz")
    del arrays["head1_b2"]
    np.savez(tmp_path / "wrong.npz", **arrays)
    with pytest.raises(ValueError, match="head1_b2"):
        verb_split.load_learner(tmp_path / "wrong.npz")


def test_verb_heads_that_hide_the_verb_code_a_state_alike_under_every_verb():
    cfg = CaclaConfig(actor_hidden=5, critic_hidden=4, variance_scaled=False, verb_heads=True, heads_hide_verb=True)
    learner = verb_split.make_learner(4, 2, cfg, np.random.default_rng(1), (1, 3))
    as_first, as_second = AS_FIRST, AS_SECOND
    np.testing.assert_array_equal(learner.hidden(as_first), learner.hidden(as_second))
    for x, (W2, b2) in zip((as_first, as_second), learner.heads):  # the shared blind units through each verb's head
        np.testing.assert_allclose(learner.act(x), np.tanh(W2 @ learner.hidden(x) + b2))
        learner.sigma = 0.0
        np.testing.assert_array_equal(learner.explore(x, np.random.default_rng(0)), learner.act(x))
    assert not np.array_equal(learner.act(as_first), learner.act(as_second))  # the heads tell them apart
    columns = learner.actor.W1[:, 1:3].copy()
    learner.update(as_second, np.array([0.9, -0.9]), 50.0, as_second, False)
    np.testing.assert_array_equal(learner.actor.W1[:, 1:3], columns)  # the shared layer never learns the verb
    np.testing.assert_array_equal(learner.hidden(as_first), learner.hidden(as_second))
    assert learner.value(as_first) != learner.value(as_second)  # the critic reads the verb
    with pytest.raises(ValueError, match="needs cacla.verb_heads"):
        CaclaConfig(heads_hide_verb=True).validate()


def test_step_towards_is_step_towards_the_forward_error_bit_for_bit():
    from actionwords.cacla import MLP

    rng = np.random.default_rng(0)
    for bounded, shape in ((True, (19, 40, 4)), (False, (19, 20, 1)), (True, (11, 40, 4))):
        a = MLP(*shape, np.random.default_rng(1), bounded=bounded, init_scale=0.3)
        b = MLP(*shape, np.random.default_rng(1), bounded=bounded, init_scale=0.3)
        for _ in range(200):
            x, target = rng.standard_normal(shape[0]), rng.uniform(-1, 1, shape[2])
            a.step(x, target - a.forward(x), 0.05)
            b.step_towards(x, target, 0.05)
        for k, v in a.params().items():
            assert np.array_equal(v, b.params()[k]), k
        assert not np.array_equal(a.W1, MLP(*shape, np.random.default_rng(1), bounded=bounded, init_scale=0.3).W1)
