"""CACLA's rules to the number, on networks of a few units: each test pins one rule's arithmetic.

The update is recomputed here by hand from copies of the networks (``copy.deepcopy``), so a changed
sign, rate, condition or count in ``cacla.py`` shows as a different weight, not only as slower learning.
"""

from __future__ import annotations

import copy
import json
from types import SimpleNamespace

import numpy as np
import pytest

from actionwords.cacla import MLP, CaclaAgent, CaclaConfig, evaluate, run_episode, train, training_plan
from helpers import saved_arrays

S = np.array([0.3, -0.5, 0.8])
S2 = np.array([-0.2, 0.4, 0.1])


def agent(**kw) -> CaclaAgent:
    kw.setdefault("variance_scaled", False)
    return CaclaAgent(3, 2, CaclaConfig(actor_hidden=4, critic_hidden=3, init_scale=0.5, **kw),
                      np.random.default_rng(7))


def params(net: MLP) -> dict[str, np.ndarray]:
    return {k: v.copy() for k, v in net.params().items()}


def assert_same(net: MLP, ref: MLP) -> None:
    for k, v in net.params().items():
        np.testing.assert_allclose(v, ref.params()[k], rtol=0, atol=1e-13, err_msg=k)


# ------------------------------------------------------------------ the networks
def test_mlp_starts_with_uniform_weights_and_zero_biases():
    net = MLP(3, 5, 2, np.random.default_rng(0), bounded=True, init_scale=0.2)
    assert net.W1.shape == (5, 3) and net.W2.shape == (2, 5)
    np.testing.assert_array_equal(net.b1, np.zeros(5))
    np.testing.assert_array_equal(net.b2, np.zeros(2))
    rng = np.random.default_rng(0)  # the same draws, in the same order
    np.testing.assert_array_equal(net.W1, rng.uniform(-0.2, 0.2, (5, 3)))
    np.testing.assert_array_equal(net.W2, rng.uniform(-0.2, 0.2, (2, 5)))
    assert set(net.params()) == {"W1", "b1", "W2", "b2"} and net.params()["W2"] is net.W2


@pytest.mark.parametrize("bounded", [True, False])
def test_mlp_forward_is_tanh_hidden_then_tanh_or_linear_output(bounded):
    net = MLP(3, 4, 2, np.random.default_rng(1), bounded=bounded, init_scale=1.0)
    net.b1[:] = [0.1, -0.2, 0.3, 0.05]
    net.b2[:] = [0.4, -0.7]
    h = np.tanh(net.W1 @ S + net.b1)
    z = net.W2 @ h + net.b2
    np.testing.assert_allclose(net.hidden(S), h, atol=1e-15)
    np.testing.assert_allclose(net.forward(S), np.tanh(z) if bounded else z, atol=1e-15)
    batch = np.stack([S, S2])  # (N, n_in) in, (N, n_out) out
    np.testing.assert_allclose(net.forward(batch)[0], net.forward(S), atol=1e-15)


@pytest.mark.parametrize("bounded", [True, False])
def test_mlp_step_is_one_gradient_step_of_the_squared_error(bounded):
    net = MLP(3, 4, 2, np.random.default_rng(2), bounded=bounded, init_scale=1.0)
    net.b1[:] = [0.2, -0.1, 0.0, 0.3]
    net.b2[:] = [-0.3, 0.2]
    target = np.array([0.5, -0.4])
    lr = 1e-6  # small enough that the step equals lr x the negative gradient to a part in 10^6

    def loss(n):
        return 0.5 * float(np.sum((target - n.forward(S)) ** 2))

    grads = {}
    for k, v in net.params().items():  # central differences
        g = np.zeros_like(v)
        for i in np.ndindex(v.shape):
            old = v[i]
            v[i] = old + 1e-6
            up = loss(net)
            v[i] = old - 1e-6
            down = loss(net)
            v[i] = old
            g[i] = (up - down) / 2e-6
        grads[k] = g
    before = params(net)
    net.step(S, target - net.forward(S), lr)
    for k, v in net.params().items():
        np.testing.assert_allclose((v - before[k]) / lr, -grads[k], rtol=1e-4, atol=1e-7, err_msg=k)
    assert all(np.abs(grads[k]).max() > 1e-3 for k in grads)  # every layer really moved


# ------------------------------------------------------------------ the agent
def test_a_new_agent_explores_at_sigma_start_with_full_rates_and_unit_variance():
    a = agent(sigma_start=0.37)
    assert a.sigma == 0.37 and a.lr_scale == 1.0 and a.var == 1.0
    assert a.n_obs == 3 and a.n_act == 2
    assert a.actor.bounded and not a.critic.bounded
    assert a.actor.W1.shape == (4, 3) and a.critic.W1.shape == (3, 3) and a.critic.W2.shape == (1, 3)
    assert np.abs(a.actor.W1).max() <= 0.5 and np.abs(a.actor.W1).max() > 0.25  # init_scale reaches the nets
    np.testing.assert_array_equal(a.hidden(S), a.actor.hidden(S))
    assert a.value(S) == pytest.approx(float(a.critic.forward(S)[0]))


def test_exploration_is_gaussian_of_width_sigma_around_the_actor_and_clipped():
    a = agent()
    a.sigma = 0.25
    noise = np.random.default_rng(5).standard_normal(2)
    np.testing.assert_allclose(a.explore(S, np.random.default_rng(5)), np.clip(a.act(S) + 0.25 * noise, -1, 1))
    a.sigma = 50.0  # so wide that both components leave the box, one on each side

    class Draw:
        def standard_normal(self, n):
            return np.array([1.0, -1.0])

    np.testing.assert_array_equal(a.explore(S, Draw()), [1.0, -1.0])


@pytest.mark.parametrize("frac, sigma, lr_scale", [(0.0, 0.6, 1.0), (0.5, 0.35, 0.6), (1.0, 0.1, 0.2)])
def test_schedule_decays_sigma_and_the_rates_linearly(frac, sigma, lr_scale):
    a = agent(sigma_start=0.6, sigma_end=0.1, lr_end_fraction=0.2)
    a.schedule(frac)
    assert a.sigma == pytest.approx(sigma) and a.lr_scale == pytest.approx(lr_scale)


def hand_update(a: CaclaAgent, action, reward, terminated, n_updates=None):
    """The CACLA update recomputed on copies of the networks: (actor, critic, delta)."""
    actor, critic, c = copy.deepcopy(a.actor), copy.deepcopy(a.critic), a.config
    v = float(critic.forward(S)[0])
    v_next = 0.0 if terminated else float(critic.forward(S2)[0])
    delta = reward + c.gamma * v_next - v
    critic.step(S, np.array([delta]), c.critic_lr * a.lr_scale)
    n = (1 if delta > 0 else 0) if n_updates is None else n_updates
    for _ in range(n):
        actor.step(S, action - actor.forward(S), c.actor_lr * a.lr_scale)
    return actor, critic, delta


@pytest.mark.parametrize("terminated", [False, True])
def test_a_positive_td_error_moves_the_actor_once_towards_the_action_at_the_scaled_rates(terminated):
    a = agent(gamma=0.8, actor_lr=0.3, critic_lr=0.2)
    a.lr_scale = 0.5
    action = np.array([0.9, -0.6])
    actor, critic, want = hand_update(a, action, 2.0, terminated)
    assert want > 0
    gap = np.abs(action - a.act(S)).sum()
    delta, n = a.update(S, action, 2.0, S2, terminated)
    assert delta == pytest.approx(want, abs=1e-14) and n == 1
    assert_same(a.actor, actor)
    assert_same(a.critic, critic)
    assert np.abs(action - a.act(S)).sum() < gap
    assert a.var == 1.0  # the plain rule keeps no variance


def test_td_error_bootstraps_from_the_next_state_unless_terminated():
    a = agent(gamma=0.8)
    v, v2 = a.value(S), a.value(S2)
    assert abs(v2) > 0.01
    delta, _ = copy.deepcopy(a).update(S, np.zeros(2), 0.25, S2, False)
    assert delta == pytest.approx(0.25 + 0.8 * v2 - v, abs=1e-14)
    delta, _ = copy.deepcopy(a).update(S, np.zeros(2), 0.25, S2, True)
    assert delta == pytest.approx(0.25 - v, abs=1e-14)


def test_no_positive_td_error_leaves_the_actor_and_still_teaches_the_critic():
    a = agent(gamma=0.8)
    before = params(a.actor)
    actor, critic, want = hand_update(a, np.array([0.9, -0.6]), -3.0, False)
    delta, n = a.update(S, np.array([0.9, -0.6]), -3.0, S2, False)
    assert delta == pytest.approx(want) and delta < 0 and n == 0
    for k, v in a.actor.params().items():
        np.testing.assert_array_equal(v, before[k])
    assert_same(a.critic, critic)
    # delta exactly 0 is no reason to move the actor either
    b = agent(gamma=0.0)
    before = params(b.actor)
    delta, n = b.update(S, np.array([0.9, -0.6]), b.value(S), S2, False)
    assert delta == 0.0 and n == 0
    for k, v in b.actor.params().items():
        np.testing.assert_array_equal(v, before[k])


@pytest.mark.parametrize("ratio, updates", [(0.5, 1), (2.3, 3), (2.9, 3), (3.1, 4)])
def test_variance_scaled_makes_ceil_delta_over_sd_updates_and_tracks_the_variance(ratio, updates):
    a = agent(variance_scaled=True, var_beta=0.1, gamma=0.5)
    a.var = 0.04  # sd 0.2
    reward = ratio * 0.2 + a.value(S)  # terminal: delta = reward - V(s) = ratio x sd
    actor, critic, want = hand_update(a, np.array([0.4, 0.7]), reward, True, n_updates=updates)
    delta, n = a.update(S, np.array([0.4, 0.7]), reward, S2, True)
    assert delta == pytest.approx(ratio * 0.2) and n == updates
    assert_same(a.actor, actor)
    assert_same(a.critic, critic)
    assert a.var == pytest.approx(0.9 * 0.04 + 0.1 * delta * delta)


def test_the_variance_also_tracks_negative_td_errors():
    a = agent(variance_scaled=True, var_beta=0.25)
    a.var = 2.0
    delta, n = a.update(S, np.zeros(2), -1.5 + a.value(S), S2, True)
    assert n == 0 and delta == pytest.approx(-1.5)
    assert a.var == pytest.approx(0.75 * 2.0 + 0.25 * 2.25)


def test_save_and_load_keep_weights_and_variance_and_load_explores_at_sigma_end(tmp_path):
    a = agent(sigma_end=0.07, gamma=0.65)
    a.var = 0.123
    a.sigma = 0.5
    a.save(tmp_path / "w.npz")
    with np.load(tmp_path / "w.npz") as z:
        assert json.loads(str(z["config"]))["gamma"] == 0.65
        assert list(z["shape"]) == [3, 2]
    b = CaclaAgent.load(tmp_path / "w.npz")
    assert b.var == 0.123 and b.sigma == 0.07 and b.config.gamma == 0.65
    for net, ref in ((b.actor, a.actor), (b.critic, a.critic)):
        for k, v in net.params().items():
            np.testing.assert_array_equal(v, ref.params()[k])


def test_load_reads_an_old_file_without_variance_as_unit_variance_and_never_unpickles(tmp_path):
    a = agent()
    a.var = 0.3
    arrays = saved_arrays(a, tmp_path / "w.npz")
    np.savez(tmp_path / "old.npz", **{k: v for k, v in arrays.items() if k != "var"})
    assert CaclaAgent.load(tmp_path / "old.npz").var == 1.0
    arrays["config"] = np.array(str(arrays["config"]), dtype=object)  # readable only by unpickling
    np.savez(tmp_path / "pickled.npz", **arrays)
    with pytest.raises(ValueError, match="cannot read action learner weights"):
        CaclaAgent.load(tmp_path / "pickled.npz")


def test_load_names_a_missing_array(tmp_path):
    arrays = saved_arrays(agent(), tmp_path / "w.npz")
    del arrays["critic_b2"]
    np.savez(tmp_path / "cut.npz", **arrays)
    with pytest.raises(ValueError, match="critic_b2 missing"):
        CaclaAgent.load(tmp_path / "cut.npz")


@pytest.mark.parametrize("bad, key", [
    ({"critic_hidden": 0}, "critic_hidden"), ({"episodes_per_slot": 0}, "episodes_per_slot"),
    ({"critic_lr": -0.1}, "critic_lr"), ({"sigma_end": -0.1}, "sigma_end"), ({"init_scale": float("inf")}, "init_scale"),
    ({"lr_end_fraction": -1.0}, "lr_end_fraction"), ({"gamma": -0.1}, "gamma"),
    ({"action_shares": (1.0, -1.0, 1.0)}, "action_shares"), ({"action_shares": (1.0, float("nan"), 1.0)}, "action_shares"),
    ({"var_beta": 0.0, "variance_scaled": True}, "var_beta"), ({"var_beta": 1.5, "variance_scaled": True}, "var_beta"),
])
def test_config_names_the_bad_value(bad, key):
    with pytest.raises(ValueError, match=f"^cacla.{key} must be "):
        CaclaConfig(**bad).validate()


@pytest.mark.parametrize("good", [{"gamma": 0.0}, {"var_beta": 1.0}, {"var_beta": 0.0, "variance_scaled": False},
                                  {"action_shares": (0.0, 0.0, 1.0)}, {"actor_lr": 0.0, "sigma_end": 0.0},
                                  {"actor_hidden": 1, "critic_hidden": 1, "episodes_per_slot": 1}])
def test_config_accepts_the_edges(good):
    CaclaConfig(**good).validate()


# ------------------------------------------------------------------ episodes and the plan
class Line:
    """x moves by the action's first component; the env stops the move at +-0.5 and reports it as applied."""

    episode_steps = 4
    met = False  # True: every step reports the command met

    def __init__(self, terminate_at=None):
        self.terminate_at, self.calls = terminate_at, []

    def reset(self, seed=None, options=None):
        self.x, self.t, self.options = 0.0, 0, options
        return self._obs(), {"is_success": False, "hand_to_goal": 9.0}

    def _obs(self):
        return np.array([self.x, 1.0, -1.0])

    def step(self, a):
        x0 = self.x
        self.x = float(np.clip(self.x + a[0], -0.5, 0.5))
        self.t += 1
        self.calls.append(np.array(a))
        info = {"is_success": self.met or self.x > 0.45, "hand_to_goal": abs(0.5 - self.x), "applied_action": np.array([self.x - x0, 0.0])}
        return self._obs(), 1.5 * self.t, self.t == self.terminate_at, self.t >= self.episode_steps, info


def test_an_episode_sums_its_rewards_and_reports_the_last_step():
    a = agent()
    seen = []
    env = Line()
    res = run_episode(env, a, {"x": 1}, on_step=lambda o, act, info: seen.append((o, act, info)))
    assert env.options == {"x": 1}
    assert res["steps"] == 4 and res["return"] == pytest.approx(1.5 * (1 + 2 + 3 + 4))
    assert res["final_distance"] == seen[-1][2]["hand_to_goal"] and len(seen) == 4
    assert res["success"] is seen[-1][2]["is_success"]
    # on_step sees the observation the action was chosen from, and the action sent
    for (o, act, _), sent in zip(seen, env.calls):
        np.testing.assert_array_equal(act, sent)
        np.testing.assert_array_equal(act, a.act(o))
    assert seen[0][0][0] == 0.0 and seen[1][0][0] == env.calls[0][0]
    res = run_episode(Line(terminate_at=2), a, {})
    assert res["steps"] == 2 and res["return"] == pytest.approx(4.5)


@pytest.mark.parametrize("applied", [True, False])
def test_a_learning_episode_teaches_the_applied_or_the_explored_action(applied, monkeypatch):
    a = agent(learn_applied_action=applied)
    a.sigma = 3.0  # the first explored move hits the wall
    env = Line(terminate_at=1)
    learned = []
    monkeypatch.setattr(a, "update", lambda obs, act, r, nxt, term: learned.append((np.array(act), r, term)))
    run_episode(env, a, {}, rng=np.random.default_rng(0), learn=True)
    explored = env.calls[0]
    want = np.array([env.x, 0.0]) if applied else explored
    assert len(learned) == 1 and learned[0][1] == 1.5 and learned[0][2] is True
    np.testing.assert_allclose(learned[0][0], want)
    assert not np.allclose(explored, [env.x, 0.0])


def test_greedy_episodes_do_not_learn():
    a = agent()
    before = params(a.actor)
    run_episode(Line(), a, {})
    for k, v in a.actor.params().items():
        np.testing.assert_array_equal(v, before[k])


def test_training_schedules_each_episode_by_its_place_in_the_plan_and_ends_at_the_final_values(monkeypatch):
    a = agent(sigma_start=0.6, sigma_end=0.1, lr_end_fraction=0.2)
    fracs = []
    orig = a.schedule
    monkeypatch.setattr(a, "schedule", lambda f: (fracs.append(f), orig(f)))
    plan = [(0, 0, 0), (1, 2, 1), (2, 1, 0), (0, 1, 1), (1, 0, 0)]
    curve = train(Line(), a, plan, ["s0", "s1"], np.random.default_rng(0))
    assert fracs == pytest.approx([0, 0.25, 0.5, 0.75, 1.0])
    assert a.sigma == 0.1 and a.lr_scale == 0.2
    assert [(r["episode"], r["action"], r["slot"], r["scene"]) for r in curve] == [(i, *p) for i, p in enumerate(plan)]
    assert all(r["return"] == pytest.approx(15.0) for r in curve)
    # one episode: frac 0; two: 0 and 1
    for n, want in ((1, [0.0]), (2, [0.0, 1.0])):
        fracs.clear()
        train(Line(), a, plan[:n], ["s0", "s1"], np.random.default_rng(0))
        assert fracs == want


def test_training_runs_each_planned_episode_learning_with_its_own_seed(monkeypatch):
    import actionwords.cacla as cacla_module

    calls = []

    def fake_episode(env, agent, options, rng=None, learn=False, seed=None, on_step=None):
        calls.append((dict(options), rng, learn, seed))
        return {"return": 2.5 * len(calls), "success": len(calls) == 2, "steps": 3, "final_distance": 0.01 * len(calls)}

    monkeypatch.setattr(cacla_module, "run_episode", fake_episode)
    a = agent()
    plan = [(0, 1, 1), (2, 0, 0), (1, 2, 1)]
    rng = np.random.default_rng(11)
    progress = []
    code = lambda scene, act, slot: np.array([act, slot, len(scene)], float)  # noqa: E731
    curve = train(None, a, plan, ["s0", "s1"], rng, target_code=code, progress=progress.append)
    draws = np.random.default_rng(11)
    for (options, r, learn, seed), (act, slot, si) in zip(calls, plan):
        assert r is rng and learn is True and seed == int(draws.integers(2**31))
        assert set(options) == {"action", "slot", "scene", "target_code"}  # attend is off by default:
        assert options["action"] == act and options["slot"] == slot and options["scene"] == ["s0", "s1"][si]
        np.testing.assert_array_equal(options["target_code"], code(["s0", "s1"][si], act, slot))
    assert curve == progress
    assert curve[1] == {"episode": 1, "action": 2, "slot": 0, "scene": 0, "return": 5.0, "success": True,
                        "final_distance": 0.02}


def test_training_plan_keeps_the_budget_per_pair_and_draws_every_scene_index():
    plan = training_plan(6, np.random.default_rng(0), n_scenes=4)
    assert len(plan) == 18 and {si for *_, si in plan} == {0, 1, 2, 3}
    counts = {}
    for a, s, _ in plan:
        counts[(a, s)] = counts.get((a, s), 0) + 1
    assert counts == {(a, s): 2 for a in range(3) for s in range(3)}
    # rounds: every pair appears once in each round of 9
    assert all(len({(a, s) for a, s, _ in plan[i:i + 9]}) == 9 for i in (0, 9))
    # equal shares are the plain plan
    same = training_plan(6, np.random.default_rng(0), n_scenes=4, shares=(2.0, 2.0, 2.0))
    assert same == plan
    # a plan over 4 pairs: 4 x 4 // 3 = 5 episodes, the budget per pair kept
    assert len(training_plan(4, np.random.default_rng(0), combos=[(0, 0), (1, 1), (2, 2), (0, 2)])) == 5
    # the scenes are drawn among 36 by default
    assert training_plan(6, np.random.default_rng(3)) == training_plan(6, np.random.default_rng(3), n_scenes=36)
    # largest remainders: 10 x (1, 1, 1.5) / 3.5 = 2.86, 2.86, 4.29 -> 3, 3, 4
    plan = training_plan(10, np.random.default_rng(1), shares=(1.0, 1.0, 1.5), combos=[(0, 0), (1, 0), (2, 0)])
    assert [sum(1 for a, *_ in plan if a == k) for k in range(3)] == [3, 3, 4]
    plan = training_plan(10, np.random.default_rng(1), shares=(1.0, 2.0, 1.0), combos=[(0, 0), (1, 0), (2, 0)])
    assert [sum(1 for a, *_ in plan if a == k) for k in range(3)] == [3, 5, 2]  # a tie goes to the first action


def test_shares_give_the_number_of_verbs_unless_it_is_named():
    plan = training_plan(8, np.random.default_rng(0), shares=(1.0, 1.0, 1.0, 1.0))  # four verbs, three slots
    assert len(plan) == 8 * 12 // 4 and {a for a, _, _ in plan} == {0, 1, 2, 3}
    assert len(training_plan(8, np.random.default_rng(0), shares=(1.0, 1.0, 2.0, 2.0), n_slots=2)) == 16
    with pytest.raises(ValueError, match=r"^training_plan: 2 shares for 3 actions$"):
        training_plan(8, np.random.default_rng(0), shares=(1.0, 2.0), n_actions=3)


class Half:
    """A generator stand-in: every uniform draw is 0.5, every integer 0."""

    def random(self):
        return 0.5

    def integers(self, n):
        return 0


def test_unequal_shares_put_a_pairs_ith_episode_at_i_plus_jitter_over_its_count():
    # shares (1, 1, 2) of 4: one point, one touch, two pushes; keys point 0.5, touch 0.5, push 0.25 and 0.75
    plan = training_plan(4, Half(), combos=[(0, 0), (1, 0), (2, 0)], shares=(1.0, 1.0, 2.0))
    assert [a for a, _, _ in plan] == [2, 0, 1, 2]


class Stage(Line):
    """``Line`` with what ``evaluate`` needs of an ``ICubTableEnv``."""

    def __init__(self):
        super().__init__()
        self.allow_termination = True
        self.commands, self.seeds, self.resets = [], [], []
        self.world = self
        self.steps = 6

    @property
    def config(self):
        return SimpleNamespace(episode_steps=self.steps)

    @property
    def episode_steps(self):
        return self.steps

    @episode_steps.setter
    def episode_steps(self, value):
        pass

    def reset(self, seed=None, options=None):
        self.seeds.append(seed)
        self.resets[:] = [options]
        return super().reset(seed, options)

    def hand_position(self):
        return np.array([self.x, 0.0, 0.0])

    def set_command(self, a, s, code):
        self.commands.append((self.t, a, s, code, self.allow_termination))

    def observe(self):
        return self._obs() * 2.0

    # what rollout.rollout reads at the end of an episode (the window-end judgement is not evaluate's)
    goal = SimpleNamespace(target=0, start=np.zeros(3), shoulder=np.zeros(2))

    def snapshot(self):
        return SimpleNamespace(displacement=np.zeros(1), positions=np.zeros((1, 3)))

    def judge(self, snap=None):
        return SimpleNamespace(success=False, reason="not judged here")

    def step(self, a):
        obs, r, term, trunc, info = super().step(a)
        return obs, r, term and self.allow_termination, trunc, info


def test_evaluate_runs_greedy_episodes_and_switches_the_command_half_way():
    a = agent()
    env = Stage()
    res = evaluate(env, a, [(1, 2, 0), (0, 1, 1)], ["s0", "s1"], np.random.default_rng(0), record=True)
    assert [(r["action"], r["slot"], r["scene"]) for r in res] == [(1, 2, 0), (0, 1, 1)]
    assert env.resets == [({"action": 0, "slot": 1, "scene": "s1"})]  # the last one
    r = res[0]
    assert r["return"] == pytest.approx(1.5 * 21) and r["obs"].shape == (6, 3) and r["al_hid"].shape == (6, 4)
    assert r["hand"].shape == (7, 3)  # the start and after each step
    np.testing.assert_allclose(r["al_hid"][0], a.hidden(r["obs"][0]))
    assert r["final_distance"] == pytest.approx(abs(0.5 - env.x)) and "new_action" not in r
    assert r["success"] is (env.x > 0.45)
    env = Stage()
    res = evaluate(env, a, [(1, 2, 0)], ["s0"], np.random.default_rng(0), switch=[(2, 0)], record=True)
    assert env.commands == [(3, 2, 0, None, False)]  # at step 6 // 2, while the first command could not end it
    assert env.allow_termination is True
    assert res[0]["new_action"] == 2 and res[0]["new_slot"] == 0
    assert res[0]["obs"][3][1] == 2.0  # the observation after the change is the env's new one
    assert len(res[0]["obs"]) == 6  # a changed command keeps the episode's 6 steps (not 6 + 3)
    assert set(evaluate(Stage(), a, [(1, 2, 0)], ["s0"], np.random.default_rng(0))[0]) == \
        {"action", "slot", "scene", "success", "return", "final_distance"}  # no traces unless recorded


def test_evaluate_draws_each_posture_seed_and_passes_the_target_code():
    a = agent()
    env = Stage()
    env.steps = 7  # odd: the change comes at 7 // 2 = 3
    code = lambda scene, act, slot: np.array([act, slot, len(scene)], float)  # noqa: E731
    evaluate(env, a, [(1, 2, 0), (0, 1, 1)], ["s0", "s11"], np.random.default_rng(4), target_code=code,
             switch=[(2, 0), (1, 1)])
    draws = np.random.default_rng(4)
    assert env.seeds == [int(draws.integers(2**31)), int(draws.integers(2**31))]
    np.testing.assert_array_equal(env.resets[0]["target_code"], [0, 1, 3])
    assert env.resets[0]["action"] == 0 and env.resets[0]["scene"] == "s11"
    assert [c[:3] for c in env.commands] == [(3, 2, 0), (3, 1, 1)]
    np.testing.assert_array_equal(env.commands[0][3], [2, 0, 2])
    np.testing.assert_array_equal(env.commands[1][3], [1, 1, 3])
    env = Stage()
    env.terminate_at = 2  # ends the episode at its second step, met
    env.met = True
    res = evaluate(env, a, [(1, 2, 0)], ["s0"], np.random.default_rng(0))
    assert env.t == 2 and res[0]["return"] == pytest.approx(4.5) and res[0]["success"] is True
