"""benchmarks/baselines.py --task stream: CACLA's and an SB3 learner's code paths at a tiny budget, and the report."""

import argparse
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

#: what the report reads from a stream result file
FINAL_KEYS = {"overall", "point", "touch", "push", "rest", "switch", "chains"}
CURVE_KEYS = {"env_steps", "commands", "overall", "point", "touch", "push", "rest", "switch", "cpu_s", "wall_s",
              "train_cpu_s", "train_wall_s"}


def load_baselines():
    spec = importlib.util.spec_from_file_location("baselines", ROOT / "benchmarks" / "baselines.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def check_result(r: dict, algo: str) -> None:
    assert r["task"] == "stream" and r["algo"] == algo
    assert FINAL_KEYS <= set(r["final"]) and all(0.0 <= r["final"][k] <= 1.0 for k in FINAL_KEYS - {"chains"})
    assert set(r["reached"]) == {"0.8", "0.9"}
    assert {"env_steps", "seed", "train_cpu_s", "train_wall_s", "wall_s", "cpu_s", "eval_seed"} <= set(r)
    steps = [c["env_steps"] for c in r["curve"]]
    assert steps[0] == 0 and steps[-1] == r["env_steps"] and steps == sorted(set(steps))
    assert all(CURVE_KEYS <= set(c) for c in r["curve"])
    assert r["curve"][-1]["eval_commands"] == {"chains": 9, "rest": 9, "switches": 9}  # --eval-per-pair 1


def test_cacla_on_the_stream_trains_its_resized_plan_and_is_judged_by_the_stream_evaluation(tmp_path):
    out = tmp_path / "cacla_s0.json"
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "baselines.py"), "--algo", "cacla",
                           "--task", "stream", "--steps", "360", "--eval-every", "1000", "--eval-per-pair", "1",
                           "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    r = json.loads(out.read_text())
    check_result(r, "cacla")
    assert r["commands"] == 6  # ceil(360 / 180) = 2 commands per slot
    assert 360 <= r["env_steps"] <= 360 + 6 * 30  # each changed command adds its switch step
    assert (r["env_steps"] > 360) == (r["switches"] > 0)
    assert not (tmp_path / "cacla_s0.json.partial").exists()


def test_the_stream_wrapper_continues_the_stream_and_judges_each_window_at_its_end():
    bl = load_baselines()
    env = bl.StreamCommands(bl.stream_env(), seed=3)
    rng = np.random.default_rng(0)
    lengths, last_arm, restarts = [], None, 0
    for _ in range(12):
        env.reset()
        if env.restarts == restarts:  # a continued stream: the arm where the last window left it
            assert np.allclose(env.unwrapped.world.arm_angles(), last_arm)
        restarts = env.restarts
        t, switched = 0, env.switch
        while True:
            obs, r, terminated, truncated, info = env.step(rng.uniform(-1, 1, 4))
            t += 1
            assert not terminated and np.isfinite(r)
            if switched is not None and t == switched.step:  # the new command shows at once
                assert obs[5 + switched.action] == 1.0 and obs[8 + switched.slot] == 1.0
            if truncated:
                break
        assert "is_success" in info and "reason" in info
        lengths.append(t)
        assert t == 60 + (switched.step if switched is not None else 0)
        last_arm = env.unwrapped.world.arm_angles()
    assert env.commands == 12 and env.steps == sum(lengths)
    assert 1 <= env.restarts < 12 and env.switches >= 1


def test_ppo_on_the_stream_at_a_tiny_budget_and_the_report_reads_both_files(tmp_path):
    pytest.importorskip("stable_baselines3")
    bl = load_baselines()
    args = argparse.Namespace(algo="ppo", seed=0, steps=240, eval_every=240, eval_per_pair=1, eval_seed=0,
                              threads=1, out=str(tmp_path / "ppo_s0.json"))
    r = bl.run_stream(args, sb3_overrides={"n_steps": 120, "batch_size": 60, "n_epochs": 1})
    check_result(r, "ppo")
    assert r["env_steps"] == 240 and [c["env_steps"] for c in r["curve"]] == [0, 240]
    assert r["commands"] >= 240 // 90 and r["versions"]["stable-baselines3"]
    Path(args.out).write_text(json.dumps(r))  # as main() writes it

    cacla = dict(r, algo="cacla", planned_steps=None, seed=1)
    (tmp_path / "cacla_s1.json").write_text(json.dumps(cacla))
    png = tmp_path / "plot.png"
    text = bl.report([str(tmp_path / "cacla_s1.json"), args.out], str(png))
    assert "CACLA (default plan)" in text and "PPO (0k steps" in text and "not reached" in text
    assert png.stat().st_size > 10_000


def test_the_sb3_actor_acts_as_predict_does():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO, SAC

    bl = load_baselines()
    obs = np.random.default_rng(1).uniform(-1, 1, (20, 11))
    for cls in (PPO, SAC):
        model = cls("MlpPolicy", bl.StreamCommands(bl.stream_env(), seed=0), seed=0, device="cpu")
        actor = bl.SB3Actor(model)
        for o in obs:
            np.testing.assert_allclose(actor.act(o), model.predict(o, deterministic=True)[0], atol=1e-6)
        assert actor.hidden(obs[0]).ndim == 1


def test_defaults_gives_the_default_env_unchanged_and_the_old_flags_their_pinned_env():
    from actionwords.config import Config

    bl = load_baselines()
    default = Config().env
    try:
        bl.STREAM.update(stages=False, stage_offset=False, defaults=True)
        assert bl.stream_env().config == default  # staged goals, stage offset and the speed governor, as trained
        bl.STREAM["defaults"] = False
        pinned = bl.stream_env().config
        assert (pinned.stages, pinned.max_hand_step) == (False, 0.0) and default.max_hand_step > 0.0
    finally:
        bl.STREAM.update(stages=False, stage_offset=False, defaults=False)
    with pytest.raises(SystemExit):
        bl.main(["--task", "stream", "--defaults", "--stages", "--algo", "cacla", "--out", "/dev/null"])


def test_defaults_trains_cacla_on_the_default_plan(monkeypatch):
    from actionwords import stream as S
    from actionwords.config import Config

    bl = load_baselines()
    planned = []

    class Planned(Exception):
        pass

    def stop(env, agent, plan, *args, **kwargs):
        planned.append(len(plan))
        raise Planned

    class NoCheckpoints:
        def __init__(self, *args, **kwargs):
            pass

        def __call__(self, *args):
            pass

    monkeypatch.setattr(S, "train_stream", stop)
    monkeypatch.setattr(bl, "StreamCheckpoints", NoCheckpoints)
    for defaults in (True, False):
        monkeypatch.setitem(bl.STREAM, "defaults", defaults)
        with pytest.raises(Planned):
            bl.train_stream_cacla(0, None, 1000, 0, 1)
    assert planned == [3 * Config().cacla.episodes_per_slot, 3 * bl.CACLA_EPISODES_PER_SLOT]
    assert planned[0] != planned[1]
