"""benchmarks/baselines.py without stable-baselines3: CACLA on today's task counts the steps it takes."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_cacla_on_the_default_task_counts_steps_and_episodes_as_taken(tmp_path):
    out = tmp_path / "cacla.json"
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "baselines.py"), "--algo", "cacla",
                           "--task", "default", "--eval-every", "5000", "--eval-per-pair", "1",
                           "--final-per-pair", "1", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    r = json.loads(out.read_text())
    assert r["task"] == "default" and r["episodes"] == 600  # the plan of the stored baselines: 200 episodes per slot
    # at most 600 x 60 steps (fewer where an episode ends at success); checkpoints fall where a
    # multiple of --eval-every was crossed, and the last one at the end
    assert 600 <= r["env_steps"] <= 600 * 60
    steps = [c["env_steps"] for c in r["curve"]]
    assert steps[0] == 0 and steps[-1] == r["env_steps"] and steps == sorted(set(steps))
    assert all(b // 5000 > a // 5000 for a, b in zip(steps[:-2], steps[1:-1]))
    assert r["final"]["episodes"] == 9


def test_the_fixed_task_is_still_the_default_and_rejects_uneven_checkpoints(tmp_path):
    spec = importlib.util.spec_from_file_location("baselines", ROOT / "benchmarks" / "baselines.py")
    bl = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bl)
    assert bl.TASK["name"] == "fixed40" and bl.TASKS["fixed40"]["episode_steps"] == 40
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "baselines.py"), "--algo", "cacla",
                           "--eval-every", "50", "--out", str(tmp_path / "x.json")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "multiple of the episode length" in proc.stderr
    assert not (tmp_path / "x.json").exists()


def test_run_greedy_is_the_shared_rollout_and_gives_what_a_plain_episode_loop_gives():
    import numpy as np

    from actionwords.lexicon import all_scenes

    spec = importlib.util.spec_from_file_location("baselines", ROOT / "benchmarks" / "baselines.py")
    bl = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bl)
    env, episodes = bl.make_env(), bl.eval_episodes(1, 3)[::4]
    w = np.random.default_rng(0).normal(0.0, 0.5, (env.observation_space.shape[0], env.action_space.shape[0]))

    def policy(obs):
        return np.tanh(obs @ w)

    got = bl.run_greedy(env, policy, episodes)
    assert env.steps == len(episodes) * bl.EPISODE_STEPS  # every step went through the wrappers
    scenes = all_scenes()
    for ep, r in zip(episodes, got):  # the episode loop run_greedy had before it used rollout
        obs, info = env.reset(seed=ep["seed"], options={"action": ep["action"], "slot": ep["slot"],
                                                        "scene": scenes[ep["scene"]]})
        total = 0.0
        while True:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            total += float(reward)
            if terminated or truncated:
                break
        assert r == {"action": ep["action"], "slot": ep["slot"], "success": bool(info["is_success"]),
                     "return": total, "final_distance": float(info["hand_to_goal"])}
