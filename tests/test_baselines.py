"""benchmarks/baselines.py: the fixed evaluation set and one tiny SB3 run (skipped without stable-baselines3)."""

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]


def load_baselines():
    spec = importlib.util.spec_from_file_location("baselines", ROOT / "benchmarks" / "baselines.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_eval_set_is_fixed_and_a_tiny_ppo_run_is_evaluated_on_it():
    bl = load_baselines()
    eps = bl.eval_episodes(1, eval_seed=0)
    assert sorted((e["action"], e["slot"]) for e in eps) == bl.PAIRS  # all 9 action-slot pairs
    assert eps == bl.eval_episodes(1, eval_seed=0)  # the same episodes for every learner and seed
    assert eps != bl.eval_episodes(1, eval_seed=1)

    ck, steps, hyper, policy = bl.train_sb3("ppo", 0, 80, 40, eps, threads=1,
                                            overrides={"n_steps": 40, "batch_size": 40, "n_epochs": 1})
    assert steps == 80
    assert [c["env_steps"] for c in ck.curve] == [0, 40, 80]
    assert all(0.0 <= c["success_rate"] <= 1.0 for c in ck.curve)
    summary = bl.summarize(bl.run_greedy(ck.env, policy, eps))
    assert summary["episodes"] == 9 and set(summary["by_action"]) == {"point", "touch", "push"}
    # greedy evaluation is deterministic: the same policy on the same episodes gives the same returns
    again = bl.summarize(bl.run_greedy(ck.env, policy, eps))
    assert again["mean_return"] == summary["mean_return"]
