"""The benchmark scripts behind the docs' tables: pool_runs.py, probe_table.py, probe_failures.py, stream_probe.py's
actors, stream_ceiling.py's scripted arm and imitation_probe.py's fits."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


PAIRS = [f"{a} {s}" for a in ("point", "touch", "push") for s in ("left", "middle", "right")]


def run(script, *args):
    return subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def fake_run(folder: Path, seed: int, overall: float, truth: float, push_left: float) -> Path:
    pairs = {k: 1.0 for k in PAIRS}
    pairs["push left"] = push_left
    folder.mkdir(parents=True)
    metrics = {"seed": seed, "action": {"success_rate": overall, "by_pair": pairs,
                                        "with_truth": {"success_rate": truth, "by_pair": pairs}}}
    (folder / "metrics.json").write_text(json.dumps(metrics))
    return folder


def table_row(text: str, first_cell: str) -> list[str]:
    line = next(ln for ln in text.splitlines() if ln.startswith(f"| {first_cell} |"))
    return [c.strip() for c in line.strip("|").split("|")]


def test_pool_runs_pools_counts_worst_pairs_and_pairs_by_seed(tmp_path):
    a = [fake_run(tmp_path / f"a{s}", s, o, t, pl) for s, o, t, pl in ((0, 0.8, 0.9, 0.5), (1, 0.9, 0.9, 1.0))]
    b = [fake_run(tmp_path / f"b{s}", s, o, t, 1.0) for s, o, t in ((1, 0.95, 0.9), (0, 0.7, 1.0))]
    proc = run("pool_runs.py", *a, "--against", *b)
    assert proc.returncode == 0, proc.stderr
    row = table_row(proc.stdout, "action.success_rate")
    assert row[1:3] == ["0.850", "0.071"]  # mean and sd (ddof 1) of 0.8 and 0.9
    # seed 0's push left (0.5) is its only lowest pair; seed 1 has all nine pairs tied
    assert table_row(proc.stdout, "push left")[1:] == ["1", "1"]
    assert table_row(proc.stdout, "point left")[1:] == ["0", "1"]
    # matched by seed, not by order: seed 0 -0.1, seed 1 +0.05
    diff = [ln for ln in proc.stdout.splitlines() if ln.startswith("| action.success_rate | 2 |")][0]
    assert [c.strip() for c in diff.strip("|").split("|")][2:] == ["-0.025", "0.075", "1", "1"]
    again = run("pool_runs.py", a[0], a[0])
    assert again.returncode == 2 and again.stderr.startswith("error:") and again.stderr.count("\n") == 1


@pytest.mark.parametrize("baseline", [None, "base"])
def test_probe_table_means_and_paired_differences(tmp_path, baseline):
    def line(name, seed, overall, push_left):
        pairs = {k: 1.0 for k in PAIRS}
        pairs["push left"] = push_left
        return {"name": name, "seed": seed, "overall": overall, "by_pair": pairs,
                "by_action": {"point": 1.0, "touch": 1.0, "push": (push_left + 2) / 3}}

    f = tmp_path / "probe.jsonl"
    f.write_text("\n".join(json.dumps(d) for d in (line("base", 0, 0.9, 0.7), line("base", 1, 0.8, 0.5),
                                                    line("x", 1, 0.9, 1.0), line("x", 0, 0.85, 0.4))) + "\n")
    proc = run("probe_table.py", f, *(["--baseline", baseline] if baseline else []))
    assert proc.returncode == 0, proc.stderr
    row = table_row(proc.stdout, "x")
    assert row[1:3] == ["2", "0.875 ± 0.025"]  # ddof 0
    assert row[6] == "0.70 / 1.00 / 1.00"
    assert row[7] == ("+0.025 (1/1)" if baseline else "")  # seed 1 +0.1, seed 0 -0.05
    bad = run("probe_table.py", f, "--baseline", "nope")
    assert bad.returncode == 2 and bad.stderr.startswith("error:") and bad.stderr.count("\n") == 1


def test_cacla_probe_draws_the_same_balanced_episodes_and_runs_them_in_order():
    """benchmarks/cacla_probe.py's evaluation episodes, which the probe scripts share."""
    import numpy as np

    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from cacla_probe import greedy, probe_episodes
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    from actionwords.cacla import CaclaAgent, CaclaConfig
    from actionwords.lexicon import all_scenes
    from actionwords.world.env import ICubTableEnv

    episodes = probe_episodes(3, [0, 2], 2, 36)
    assert episodes == probe_episodes(3, [0, 2], 2, 36) != probe_episodes(4, [0, 2], 2, 36)
    assert [(a, s) for a, s, _, _ in episodes] == [(a, s) for a in (0, 2) for s in range(3) for _ in range(2)]
    assert all(0 <= si < 36 for _, _, si, _ in episodes)
    seen = []
    env = ICubTableEnv()
    agent = CaclaAgent(env.observation_space.shape[0], 4, CaclaConfig(), np.random.default_rng(0))
    results = greedy(env, agent, episodes[:2], all_scenes(), after=lambda env, r: seen.append(env.slot))
    assert [(r["action"], r["slot"]) for r in results] == [(0, 0), (0, 0)] and seen == [0, 0]


def test_probe_failures_sums_each_probes_failures_over_its_seeds_and_refuses_an_unknown_probe(tmp_path):
    lines = [
        {"probe": "a", "seed": 0, "overall": 0.2, "point": 0.4, "touch": 0.1, "push": 0.1,
         "fails": {"another object moved": 3, "push: target moved too little": 1}},
        {"probe": "a", "seed": 1, "overall": 0.4, "point": 0.6, "touch": 0.3, "push": 0.3,
         "fails": {"another object moved": 2}},
        {"probe": "b", "seed": 0, "overall": 0.5, "point": 0.5, "touch": 0.5, "push": 0.5,
         "fails": {"push: target moved too little": 7}},
        {"probe": "c", "seed": 0, "overall": 0.0, "point": 0.0, "touch": 0.0, "push": 0.0, "fails": {"x": 99}},
    ]
    results = tmp_path / "probes.jsonl"
    results.write_text("".join(json.dumps(ln) + "\n" for ln in lines))
    proc = run("probe_failures.py", "a", "b", "--results", results, "--png", tmp_path / "f.png")
    assert proc.returncode == 0, proc.stderr
    head = table_row(proc.stdout, "probe")
    assert head[-2:] == ["push: target moved too little", "another object moved"]  # most common first; c left out
    assert table_row(proc.stdout, "a") == ["a", "2", "0.30", "0.50", "0.20", "0.20", "1", "5"]
    assert table_row(proc.stdout, "b") == ["b", "1", "0.50", "0.50", "0.50", "0.50", "7", "0"]
    assert (tmp_path / "f.png").stat().st_size > 0
    proc = run("probe_failures.py", "a", "nope", "--results", results)
    assert proc.returncode == 2 and "no probe named nope" in proc.stderr and proc.stdout == ""


def test_the_per_verb_learner_reads_the_verb_where_the_env_writes_it():
    """ActorPerVerb (cacla.per_verb, and the probe's --actor-per-verb) on the env's own observation: the action
    block it reads is the env's, so a touch command acts and learns with the touch learner only."""
    import numpy as np

    from actionwords.cacla import CaclaConfig
    from actionwords.verb_split import ActorPerVerb
    from actionwords.world.env import EnvConfig, ICubTableEnv
    from actionwords.world.env_config import action_block

    env = ICubTableEnv(EnvConfig())
    block = action_block(env.config)
    assert slice(*block) == env._slices["action"]
    agent = ActorPerVerb(env.observation_space.shape[0], 4, CaclaConfig(), np.random.default_rng(0), block)
    assert len(agent.agents) == 3
    obs, _ = env.reset(seed=0, options={"action": "touch", "slot": "left"})
    touch = agent.agents[1]
    np.testing.assert_array_equal(agent.act(obs), touch.act(obs))
    assert not np.array_equal(agent.act(obs), agent.agents[0].act(obs))
    before = [a.actor.W1.copy() for a in agent.agents]
    for _ in range(20):  # large rewards: some TD error is positive, so the touch actor moves
        agent.update(obs, np.ones(3 + 1), 50.0, obs, False)
    changed = [not np.array_equal(b, a.actor.W1) for b, a in zip(before, agent.agents)]
    assert changed == [False, True, False]
    agent.schedule(1.0)
    agent.sigma = 0.01
    assert [a.sigma for a in agent.agents] == [0.01] * 3


def test_the_commanded_change_probe_undoes_the_governors_scaling_only(benchmarks_on_path):
    import numpy as np
    from stream_probe import learn_commanded

    from actionwords.world.env import EnvConfig, ICubTableEnv

    env = ICubTableEnv(EnvConfig(max_hand_step=0.01))
    learn_commanded(env)
    env.reset(seed=0, options={"action": "point", "slot": "middle"})
    fast = np.array([0.9, -0.9, 0.9, 0.9])
    *_, info = env.step(fast)
    assert info["governor_scale"] < 0.5  # the governor slowed it
    np.testing.assert_allclose(info["applied_action"], fast, atol=1e-9)  # the actor learns what it asked for


def test_the_scripted_arm_points_and_touches_from_above_and_is_judged_as_the_actor_is(benchmarks_on_path):
    """The measuring stick of benchmarks/stream_ceiling.py: from postures above the objects its point, touch and
    push succeed at the end of the window, no faster than the actor's arm; a command changed mid-way is
    re-planned."""
    import numpy as np
    from stream_ceiling import ScriptedArm

    from actionwords.rollout import Switch, rollout
    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv()
    arm = ScriptedArm(env)
    ok = []
    for k, verb in enumerate(["point", "touch"] * 3):
        env.reset(seed=k, options={"action": verb, "slot": k % 3, "arm": "box"})
        res = rollout(env, arm, env.config.episode_steps)
        ok.append(res["success"])
        assert np.max(np.abs(arm.act(env.observe()))) <= 1.0 + 1e-12
    assert sum(ok) >= 5, ok
    env.reset(seed=7, options={"action": "point", "slot": "left", "arm": "box"})
    res = rollout(env, arm, env.config.episode_steps, switch=Switch(10, 1, 2, None))  # touch right
    assert (env.vocab.actions[env.action_index], env.slot) == ("touch", 2) and res["success"]
    # push at every slot, the middle one too, where a way down aimed above and behind the target stalls
    pushed = []
    for k in range(6):
        env.reset(seed=k, options={"action": "push", "slot": k % 3, "arm": "box"})
        res = rollout(env, arm, env.config.episode_steps)
        pushed.append(res["success"] and res["target_outward"] >= 0.05)
    assert pushed[1] and pushed[4] and sum(pushed) >= 5, pushed


def test_the_scripted_arm_pushes_and_pulls_every_shape_of_the_scaled_world_holding_joints_at_their_limits(
        benchmarks_on_path):
    """On the scaled world (4 slots, the low capsule among the shapes) the script's push and pull move the target
    5 cm the right way from postures above the objects; with two joints at their limits, a step asks neither past
    it but moves the other two (the env would clip it and bend the hand's path)."""
    import numpy as np
    from stream_ceiling import ScriptedArm

    from actionwords.config import load_config, with_overrides
    from actionwords.rollout import rollout
    from actionwords.world.env import ICubTableEnv

    cfg = with_overrides(load_config(ROOT / "configs" / "scaled.toml"), {"env.action_space": "joints"})  # the
    # script sends joint changes (as stream_ceiling.py runs it)
    env = ICubTableEnv(cfg.env, vocab=cfg.vocabulary)
    arm, w = ScriptedArm(env), env.world
    for verb in ("push", "pull"):
        done, shapes = [], set()
        for k in range(8):
            env.reset(seed=k, options={"action": verb, "slot": k % 4, "arm": "box",
                                       "scene": env.vocab.scene_at(k * 37 % env.vocab.n_scenes)})
            shapes.add(w.shapes[env.goal.target])
            res = rollout(env, arm, env.config.episode_steps)
            done.append(res["success"] and res["target_moved"] >= 0.05)
        assert shapes == set(w.shapes) and sum(done) >= 7, (verb, done)
    # the elbow at its upper limit, the shoulder pitch near its own: a step the elbow would take past its limit
    # (the env would clip it) is asked of the other joints instead, the elbow held
    env.reset(seed=0, options={"action": "pull", "slot": 0, "arm": np.radians([9.0, 89.0, 4.0, 106.0])})
    a = arm.act(env.observe())
    nxt = w.arm_angles() + np.radians(env.config.max_joint_delta_deg) * a
    assert np.all(nxt <= w.joint_high + 1e-9) and np.all(nxt >= w.joint_low - 1e-9), np.degrees(nxt)
    assert a[3] == 0.0 and np.max(np.abs(a)) == pytest.approx(1.0)


def test_the_td_lambda_probe_critic_is_cacla_at_lambda_0_and_carries_credit_back_above_it(benchmarks_on_path):
    import numpy as np
    from stream_probe import CriticTraces

    from actionwords.cacla import CaclaAgent, CaclaConfig

    def run(agent, rng):
        obs = rng.uniform(-1, 1, 11)
        for _ in range(100):
            nxt = rng.uniform(-1, 1, 11) if rng.random() < 0.1 else np.clip(obs + rng.normal(0, 0.05, 11), -1, 1)
            agent.update(obs, rng.uniform(-1, 1, 4), float(rng.normal()), nxt, False)
            obs = nxt
        return agent

    plain = run(CaclaAgent(11, 4, CaclaConfig(), np.random.default_rng(0)), np.random.default_rng(1))
    zero = run(CriticTraces(11, 4, CaclaConfig(), np.random.default_rng(0), 0.0), np.random.default_rng(1))
    for a, b in ((plain.critic, zero.critic), (plain.actor, zero.actor)):
        for k, v in a.params().items():
            np.testing.assert_allclose(b.params()[k], v, atol=1e-9)
    # a chain of five states with its one reward at the end: the traces carry it back to the first faster
    states = [np.eye(11)[i] for i in range(6)]
    gains = {}
    for lam in (0.0, 0.9):
        agent = CriticTraces(11, 4, CaclaConfig(), np.random.default_rng(0), lam)
        before = agent.value(states[0])
        for _ in range(3):
            for i in range(5):
                agent.update(states[i], np.zeros(4), float(i == 4), states[i + 1], i == 4)
        gains[lam] = agent.value(states[0]) - before
    assert gains[0.9] > 2 * gains[0.0] > 0


def test_paired_against_summary_matches_seeds_by_number_and_refuses_no_common_seed(benchmarks_on_path):
    from paired_against_summary import paired

    summary = {"seeds": [3, 5, 7], "metrics": {"action.success_rate": {"values": [0.2, 0.4, 0.3]}}}
    runs = {7: {"action": {"success_rate": 0.5}}, 3: {"action": {"success_rate": 0.1}}}
    r = paired(runs, summary)["action.success_rate"]
    assert r["seeds"] == 2 and r["better"] == 1 and r["worse"] == 1
    assert abs(r["difference"] - 0.05) < 1e-12 and abs(r["summary"] - 0.25) < 1e-12
    assert abs(r["ci95_half"] - 12.706 * 0.15) < 1e-3  # t(1) x sd / sqrt(2), sd = 0.15 sqrt(2)
    with pytest.raises(ValueError, match="no seed in common"):
        paired({1: {}}, summary)


def test_the_replay_probe_is_cacla_without_replays_and_moves_further_towards_a_paid_action(benchmarks_on_path):
    import numpy as np
    from stream_probe import FullReplay

    from actionwords.cacla import CaclaAgent, CaclaConfig

    obs, nxt, action = np.full(11, 0.2), np.full(11, 0.3), np.array([0.9, -0.9, 0.5, -0.5])
    plain = CaclaAgent(11, 4, CaclaConfig(), np.random.default_rng(0))
    none = FullReplay(11, 4, CaclaConfig(), np.random.default_rng(0), 0)
    replayed = FullReplay(11, 4, CaclaConfig(), np.random.default_rng(0), 4)
    before = np.linalg.norm(plain.actor.forward(obs) - action)
    for agent in (plain, none, replayed):
        agent.update(obs, action, 5.0, nxt, False)  # a paid step: its TD error stays > 0 under the critic
    for k, v in plain.actor.params().items():
        np.testing.assert_array_equal(none.actor.params()[k], v)
    gap_plain = np.linalg.norm(plain.actor.forward(obs) - action)
    gap_replayed = np.linalg.norm(replayed.actor.forward(obs) - action)
    assert gap_replayed < gap_plain < before
    assert len(replayed.buffer) == 1


def test_the_imitation_probe_fits_a_map_and_labels_states_with_the_script(benchmarks_on_path):
    import numpy as np
    from imitation_probe import Labeller, extra_inputs, fit

    from actionwords.cacla import MLP
    from actionwords.rollout import rollout
    from actionwords.world.env import EnvConfig, ICubTableEnv

    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (2000, 5))
    Y = np.tanh(X @ rng.uniform(-1, 1, (5, 2)))
    net = MLP(5, 16, 2, np.random.default_rng(1), bounded=True, init_scale=0.3)
    before = float(np.mean((net.forward(X) - Y) ** 2))
    after = fit(net, X, Y, np.random.default_rng(2), epochs=30)
    assert after < 0.1 * before and after < 0.01

    env = ICubTableEnv(EnvConfig(stages=False))  # the paper's 11 inputs, as the probe's figures were measured
    first, _ = env.reset(seed=3, options={"action": "push", "slot": 1, "arm": "box"})
    w = env.world
    expected = np.clip((w.hand_position() - w.object_positions()[env.goal.target]) / 0.25, -1.0, 1.0)
    labeller = Labeller(env, None, ("target", "phase"))
    rollout(env, labeller, 10)
    states, labels = np.array(labeller.states), np.array(labeller.labels)
    assert states.shape == (10, 11 + 3 + 6) and labels.shape == (10, 4)
    np.testing.assert_array_equal(states[0, :11], first)  # the states it acted in, the first the reset's
    assert extra_inputs(env, labeller.script, ()).size == 0
    phase = states[:, -6:].argmax(axis=1)  # waypoints left - 1: a push plans 5, passed one after another
    assert phase[0] >= 3 and np.all(np.diff(phase) <= 0) and phase[-1] == len(labeller.script.waypoints) - 1
    np.testing.assert_array_equal(states[0, 11:14], expected)  # the fingertip from the target, in 25 cm
    # ``moved``: the target's displacement since the command, in 10 cm, between the fingertip and the phase
    import mujoco

    t = env.goal.target
    before = extra_inputs(env, labeller.script, ("moved",))  # (the push has barely begun: at most a settling)
    assert np.all(np.abs(before) < 0.02)
    w.data.qpos[w._obj_qadr[w.shapes[t]]] += 0.03  # the target slid 3 cm along x
    mujoco.mj_forward(w.model, w.data)
    moved = extra_inputs(env, labeller.script, ("moved",))
    np.testing.assert_allclose(moved - before, [0.3, 0.0, 0.0], atol=1e-6)
    every = extra_inputs(env, labeller.script, ("target", "moved", "touched", "phase"))
    assert every.size == 3 + 3 + 1 + 6 and np.array_equal(every[3:6], moved)
    env.memory.ever_touched[:] = False
    assert extra_inputs(env, labeller.script, ("touched",)).tolist() == [0.0]
    env.memory.ever_touched[env.goal.target] = True  # a latch of the touch sense on the commanded object only
    assert extra_inputs(env, labeller.script, ("touched",)).tolist() == [1.0]


def test_the_memory_probe_reads_back_what_its_actor_wrote_and_forgets_it_at_a_command(benchmarks_on_path):
    import numpy as np
    from stream_probe import ExternalMemory, hook_new_command

    from actionwords.cacla import CaclaConfig
    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv()
    agent = ExternalMemory(env.observation_space.shape[0], 4, CaclaConfig(), np.random.default_rng(0), 2)
    hook_new_command(env, agent)
    obs, _ = env.reset(seed=1, options={"action": "point", "slot": 0, "arm": "box"})
    assert agent.memory.tolist() == [0.0, 0.0] and agent.act(obs).shape == (4,)
    written = agent.memory.copy()
    assert np.count_nonzero(written) == 2
    full = agent.agent.act(np.concatenate([obs, [0.0, 0.0]]))
    np.testing.assert_array_equal(written, full[4:])  # the register holds the actor's last two outputs
    inputs_seen = []
    agent.agent.actor.forward = lambda x: inputs_seen.append(x.copy()) or full
    agent.act(obs)
    np.testing.assert_array_equal(inputs_seen[-1][-2:], written)  # ... read back at the next step
    env.set_command("touch", 1)
    assert agent.memory.tolist() == [0.0, 0.0]
    rng = np.random.default_rng(2)
    a = agent.explore(obs, rng)
    nxt, r, *_ = env.step(a)
    delta, _ = agent.update(obs, a, r, nxt, False)
    assert np.isfinite(delta) and agent.memory.shape == (2,)


def test_cacla_with_the_scripts_inputs_reads_20_values_and_learns_from_them(benchmarks_on_path):
    import numpy as np
    from imitation_probe import ScriptInputs

    from actionwords.cacla import CaclaConfig
    from actionwords.rollout import rollout
    from actionwords.world.env import EnvConfig, ICubTableEnv

    env = ICubTableEnv(EnvConfig(stages=False))  # the paper's 11 inputs
    agent = ScriptInputs(env, CaclaConfig(), np.random.default_rng(0), ("target", "phase"))
    env.reset(seed=1, options={"action": "push", "slot": 2, "arm": "box"})
    before = agent.agent.actor.W1.copy()
    res = rollout(env, agent, 8, rng=np.random.default_rng(3), learn=True)
    assert agent.agent.actor.W1.shape == (40, 20) and res["steps"] == 8
    assert not np.array_equal(before, agent.agent.actor.W1)
    assert agent.script._memory is env.memory  # the script follows this command for the phase input
    x = agent._inputs(env.observe())  # asked again in the same state: the script is not stepped twice
    assert agent._inputs(env.observe()) is x


def test_the_recurrent_probe_learns_through_time_and_starts_each_command_afresh(benchmarks_on_path):
    import numpy as np
    from stream_probe import RecurrentActor

    from actionwords.cacla import CaclaConfig

    rng = np.random.default_rng(0)
    agent = RecurrentActor(6, 2, CaclaConfig(actor_hidden=5, critic_hidden=3), np.random.default_rng(1), 3)
    xs = [rng.uniform(-1, 1, 6) for _ in range(4)]
    for x in xs:
        y = agent.act(x)
    target = np.array([0.8, -0.8])
    U, W1 = agent.U.copy(), agent.W1.copy()
    before = np.linalg.norm(target - y)
    agent._towards(target, 0.05)
    h = agent.starts[-3]  # the window's first step met this state; the step recomputes the last 3
    for x in xs[-3:]:
        h, y = agent._step(x, h)
    assert np.linalg.norm(target - y) < before  # the output moved towards the target
    assert not np.array_equal(U, agent.U) and not np.array_equal(W1, agent.W1)
    one = RecurrentActor(6, 2, CaclaConfig(actor_hidden=5, critic_hidden=3), np.random.default_rng(1), 1)
    for x in xs:
        one.act(x)
    one._towards(target, 0.05)
    assert not np.allclose(one.W1, agent.W1)  # three steps back pass gradient to the inputs one step does not
    assert len(agent.inputs) == 4  # the window (3) and the step before it
    agent.new_command()
    assert agent.inputs == [] and not np.count_nonzero(agent.h)


def test_the_recurrent_fit_follows_the_gradient_through_time_and_fits_a_sequence_only_memory_can(benchmarks_on_path):
    import numpy as np
    import imitation_probe as ip

    # a target that depends on the first input of the sequence only: a feedforward map cannot hold it
    rng = np.random.default_rng(0)
    X = np.zeros((64, 5, 2))
    X[:, 0, 0] = rng.choice([-1.0, 1.0], 64)
    X[:, :, 1] = 1.0
    Y = np.repeat(0.6 * X[:, :1, :1], 5, axis=1)
    net = ip.Recurrent(2, 8, 1, np.random.default_rng(1), 0.3)

    def loss():
        h, total = np.zeros((64, 8)), 0.0
        for t in range(5):
            h = np.tanh(X[:, t] @ net.W1.T + h @ net.U.T + net.b1)
            total += 0.5 * np.sum((np.tanh(h @ net.W2.T + net.b2) - Y[:, t]) ** 2)
        return total / (64 * 5)

    captured = {}
    ip._adam, real = (lambda params, grads, state, lr: captured.update(grads)), ip._adam
    try:
        ip.fit_recurrent(net, X, Y, np.random.default_rng(2), epochs=1, batch=64)
    finally:
        ip._adam = real
    for k in ("U", "W1"):  # the analytic gradient against a finite difference, entry by entry
        p = net.params()[k]
        for idx in [(0, 0), (3, 1), (7, 0)]:
            old = p[idx]
            p[idx] = old + 1e-6
            up = loss()
            p[idx] = old - 1e-6
            down = loss()
            p[idx] = old
            assert abs((up - down) / 2e-6 - captured[k][idx]) < 1e-6
    mse = ip.fit_recurrent(net, X, Y, np.random.default_rng(3), epochs=300, batch=16)
    assert mse < 0.01  # the memory holds the first input to the end


def test_the_fitted_network_goes_on_as_cacla_actor_as_it_is(benchmarks_on_path):
    import numpy as np
    from imitation_probe import as_cacla_actor

    from actionwords.cacla import MLP
    from actionwords.config import Config, with_overrides
    from actionwords.world.env import ICubTableEnv

    cfg = with_overrides(Config(), {"env.stages": False})  # the paper's 11 inputs
    env = ICubTableEnv(cfg.env)
    net = MLP(17, 40, 4, np.random.default_rng(5), bounded=True, init_scale=0.3)
    agent = as_cacla_actor(env, cfg, net, ("phase",), 0)
    obs, _ = env.reset(seed=2, options={"action": "touch", "slot": 0, "arm": "box"})
    x = agent._inputs(obs)
    np.testing.assert_array_equal(agent.act(obs), net.forward(x))  # the same outputs: a copy of its weights
    agent.agent.actor.W1[0, 0] += 1.0
    assert net.W1[0, 0] != agent.agent.actor.W1[0, 0]  # ... not the fitted network itself
    with pytest.raises(ValueError, match="actor's size"):
        as_cacla_actor(env, cfg, MLP(17, 8, 4, np.random.default_rng(5), bounded=True, init_scale=0.3), ("phase",), 0)


def test_probe_forest_means_each_probe_over_its_seeds_and_counts_those_inside_the_baselines_range(tmp_path):
    lines = [{"probe": "base2", "seed": s, "overall": o, "point": 0.5, "touch": 0.1, "push": 0.2}
             for s, o in ((0, 0.30), (1, 0.34))]
    lines += [{"probe": "vA", "variant": "+ a change", "seed": s, "overall": o, "point": 0.6, "touch": t, "push": 0.1}
              for s, o, t in ((0, 0.50, 0.0), (1, 0.60, 0.1), (2, 0.70, 0.2))]
    lines += [{"probe": "vB", "variant": "+ a diagnostic, not a learner", "seed": 0, "overall": 0.32, "point": 0.5,
               "touch": 0.2, "push": 0.2}]
    f = tmp_path / "probes.jsonl"
    f.write_text("".join(json.dumps(d) + "\n" for d in lines))
    png = tmp_path / "forest.png"
    out = run("probe_forest.py", f, "--png", png)
    assert out.returncode == 0, out.stderr
    assert "| vA | 3 | 0.600 | 0.60 | 0.10 | 0.10 |" in out.stdout  # the seeds' means
    assert out.stdout.index("| vA ") < out.stdout.index("| vB (diagnostic) | 1 | 0.320 ")  # best first
    assert ("2 probes besides base2; means inside its range of seeds (0.300-0.340): 1, above it: 1, "
            "best mean 0.600 (vA)") in out.stdout
    assert png.stat().st_size > 10_000
    bad = run("probe_forest.py", f, "--baseline", "nobody")
    assert bad.returncode == 2 and "no probe named 'nobody'" in bad.stderr
    (tmp_path / "file").write_text("")
    bad = run("probe_forest.py", f, "--png", tmp_path / "file" / "forest.png")  # a file where a folder must be
    assert bad.returncode == 2 and "cannot write" in bad.stderr and "Traceback" not in bad.stderr
    for text, message in (("3\n", "line 1 is not an object"), ('{"probe": "v", "overall": 0.5}\n', "for point"),
                          ("", "no lines"), ("{oops\n", "line 1 is not JSON")):
        f.write_text(text)
        bad = run("probe_forest.py", f)
        assert bad.returncode == 2 and message in bad.stderr and "Traceback" not in bad.stderr


def test_checkpoint_curves_average_each_starts_seeds_at_each_checkpoint(tmp_path):
    def line(start, seed, values):
        return {"start": start, "seed": seed, "curve": [{"commands": n, "overall": v, "point": v, "touch": v / 2,
                                                          "push": 0.0} for n, v in zip((0, 300, 600), values)]}

    lines = [line("from scratch", 0, (0.0, 0.2, 0.3)), line("from scratch", 1, (0.0, 0.4, 0.3)),
             line("from the fitted actor", 0, (0.9, 0.5, 0.3))]
    f = tmp_path / "curves.jsonl"
    f.write_text("".join(json.dumps(d) + "\n" for d in lines))
    png = tmp_path / "curves.png"
    out = run("checkpoint_curves.py", f, "--png", png)
    assert out.returncode == 0, out.stderr
    assert "from scratch (2 seeds): 0: 0.00 (0.00/0.00/0.00), 300: 0.30 (0.30/0.15/0.00), 600: 0.30" in out.stdout
    assert "from the fitted actor (1 seeds): 0: 0.90 (0.90/0.45/0.00)" in out.stdout
    assert png.stat().st_size > 10_000
    lines.append({"start": "from scratch", "seed": 2, "curve": lines[0]["curve"][:2]})
    f.write_text("".join(json.dumps(d) + "\n" for d in lines))
    bad = run("checkpoint_curves.py", f)
    assert bad.returncode == 2 and "different checkpoints" in bad.stderr
    for text, message in (("3\n", "line 1 is not an object"), ('{"start": "s", "curve": 5}\n', "line 1 is not"),
                          ('{"start": "s", "curve": [{"commands": 0, "overall": null}]}\n', "each point"),
                          ("", "no lines")):
        f.write_text(text)
        bad = run("checkpoint_curves.py", f)
        assert bad.returncode == 2 and message in bad.stderr and "Traceback" not in bad.stderr


def test_read_json_lines_numbers_the_objects_and_refuses_what_is_not_one(tmp_path):
    from actionwords.jsonio import read_json_lines

    f = tmp_path / "lines.jsonl"
    f.write_text('{"a": 1}\n\n{"b": 2}\n')
    assert read_json_lines(f) == [(1, {"a": 1}), (3, {"b": 2})]
    for text, message in (("[1]\n", "line 1 is not an object"), ('{"a": 1}\n{oops\n', "line 2 is not JSON"),
                          ("\n\n", "no lines")):
        f.write_text(text)
        with pytest.raises(ValueError, match=message):
            read_json_lines(f)


def test_return_compare_sums_where_the_scripts_future_earns_more(benchmarks_on_path):
    from return_compare import summary

    rows = [{"verb": "point", "step": 0, "script_success": True, "actor_success": False, "discounted": 2.0, "total": 50.0},
            {"verb": "point", "step": 15, "script_success": True, "actor_success": True, "discounted": -1.0,
             "total": 10.0},
            {"verb": "touch", "step": 0, "script_success": False, "actor_success": False, "discounted": -3.0,
             "total": -20.0}]
    s = summary(rows)
    assert s["script_success"] == 0.667 and s["actor_success"] == 0.333
    assert s["all"] == {"states": 3, "script_more_discounted": 0.333, "mean_discounted_gain": -0.67,
                        "script_more_total": 0.667, "mean_total_gain": 13.3}
    assert s["by_verb"]["touch"]["script_more_total"] == 0.0
    assert s["script_wins_actor_fails"]["states"] == 1 and s["both_succeed"]["mean_total_gain"] == 10.0


def test_return_compare_runs_end_to_end_on_a_tiny_budget():
    out = run("return_compare.py", "--seed", 0, "--per-pair", 1, "cacla.episodes_per_slot=2")
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["states"] == 9 * 4 and set(d["by_verb"]) == {"point", "touch", "push"}
    assert 0.5 < d["script_success"] <= 1.0  # the script from the actor's states still meets most commands
    bad = run("return_compare.py", "--per-pair", 0)
    assert bad.returncode == 2 and "--per-pair must be >= 1" in bad.stderr


def test_compare_protocols_puts_labelled_sweeps_side_by_side(tmp_path):
    def sweep(name, overall, seeds=(0, 1)):
        folder = tmp_path / name
        folder.mkdir()
        metrics = {"action.success_rate": {"mean": overall, "ci95": [overall - 0.05, overall + 0.05]},
                   "naming.sentence_accuracy": {"mean": 0.99, "ci95": [None, None]}}
        (folder / "summary.json").write_text(json.dumps({"n_runs": len(seeds), "seeds": list(seeds),
                                                         "metrics": metrics}))
        return folder

    a, b, c = sweep("a", 0.5), sweep("b", 0.25), sweep("c", 0.75, seeds=(0, 1, 2))
    out = run("compare_protocols.py", f"staged={a}", f"paper={b}", c)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "| measure | staged, 2 seeds | paper, 2 seeds | c, 3 seeds | bar set for the stream |"
    assert "| overall success | 0.500 (0.450–0.550) | 0.250 (0.200–0.300) | 0.750 (0.700–0.800) | ≥ 0.90 |" in lines
    assert "| namer sentence accuracy | 0.990 | 0.990 | 0.990 | ≥ 0.90 |" in lines
    assert "different seeds" in out.stderr
    two = run("compare_protocols.py", a, b)
    assert two.stdout.splitlines()[0].startswith("| measure | command stream, 2 seeds | first success, 2 seeds |")
    assert run("compare_protocols.py", tmp_path / "missing").returncode == 2
