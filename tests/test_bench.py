"""actionwords.bench: the environment's figures replay its very substeps, on the config's physics."""

from __future__ import annotations

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from actionwords import bench
from actionwords.world.env_config import EnvConfig


@pytest.mark.parametrize("env_config", [None, EnvConfig(sleep=True, timestep=0.01, frame_skip=4)],
                         ids=["default", "sleep-10ms"])
def test_the_bare_replay_steps_the_env_s_physics(env_config):
    # bench_env raises if the bare replay leaves the env's trajectory (test_a_replay_on_other_physics_is_caught)
    figures = bench.bench_env(n_steps=150, block=25, env_config=env_config)
    assert figures["frame_skip"] == (8 if env_config is None else 4)
    assert figures["env_overhead_ratio"] == pytest.approx(figures["env_step_us"] / figures["mujoco_us_per_env_step"])


@pytest.mark.parametrize("env_config", [EnvConfig(sleep=True), EnvConfig(timestep=0.01, frame_skip=4)],
                         ids=["sleep", "10ms"])
def test_a_replay_on_other_physics_is_caught(env_config, monkeypatch):
    plain = bench.bare_model
    monkeypatch.setattr(bench, "bare_model", lambda config=None, layout=None: plain())  # the settings ignored
    with pytest.raises(RuntimeError, match="left the environment's trajectory"):
        bench.bench_env(n_steps=150, block=25, env_config=env_config)


def test_the_bare_replay_steps_a_config_s_own_world():
    """configs/scaled.toml: four slots, four shapes, the fingertip as the action; the replay is on its table."""
    from pathlib import Path

    from actionwords.config import load_config

    config = load_config(Path(__file__).resolve().parents[1] / "configs" / "scaled.toml")
    figures = bench.bench_env(n_steps=100, block=25, env_config=config.env, vocab=config.vocabulary)
    assert figures["env_step_us"] > 0


def test_the_bare_model_takes_the_config_s_timestep_and_sleeping():
    model = bench.bare_model(EnvConfig(sleep=True, timestep=0.01))
    assert model.opt.timestep == 0.01 and model.opt.enableflags & int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    plain = bench.bare_model()
    assert plain.opt.timestep == 0.005 and not plain.opt.enableflags & int(mujoco.mjtEnableBit.mjENBL_SLEEP)


def test_a_bad_config_is_refused_before_any_timing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[env]\nsleep = 3\n")
    for path, named in ((bad, "env.sleep"), (tmp_path / "missing.toml", "missing.toml")):
        proc = subprocess.run([sys.executable, "-m", "actionwords", "bench", "--quick", "--config", str(path)],
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode != 0
        assert named in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
        assert proc.stdout == ""


def test_the_stage_plot_reads_bench_runs_and_refuses_a_bench_without_a_train(tmp_path):
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_stages.py"
    run = {"train_seconds": 30.0, "env_step_us": 150.0, "mujoco_us_per_env_step": 100.0, "env_overhead_ratio": 1.5,
           "stage_localizer_s": 3.0, "stage_action_s": 18.0, "stage_namer_s": 4.0, "stage_evaluation_s": 3.0,
           "stage_report_s": 1.0}
    runs = tmp_path / "runs.json"
    runs.write_text(json.dumps({"runs": [run, dict(run, config="configs/sleep.toml", train_seconds=22.0)]}))
    out = tmp_path / "stages.png"
    proc = subprocess.run([sys.executable, str(script), str(runs), "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    env_only = tmp_path / "env.json"
    env_only.write_text(json.dumps({"env_step_us": 150.0}))
    proc = subprocess.run([sys.executable, str(script), str(env_only), "--out", str(tmp_path / "no.png")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "without --train" in proc.stderr and not (tmp_path / "no.png").exists()
    a_list = tmp_path / "list.json"
    a_list.write_text("[1, 2]")
    proc = subprocess.run([sys.executable, str(script), str(a_list), "--out", str(tmp_path / "no.png")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "not a bench's JSON" in proc.stderr


def test_the_stage_plot_marks_the_least_time_a_train_of_its_cpu_could_take():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_stages.py"
    spec = importlib.util.spec_from_file_location("bench_stages", path)
    stages = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(stages)
    assert stages.cpu_floor({"train_cpu_s": 62.5, "train_jobs": 2, "machine": {"cpus": 2}}) == 31.25
    assert stages.cpu_floor({"train_cpu_s": 62.5, "train_jobs": 4, "machine": {"cpus": 4}}) == 15.625
    assert stages.cpu_floor({"train_cpu_s": 62.5, "train_jobs": 2, "machine": {"cpus": 8}}) == 62.5 / 3
    assert stages.cpu_floor({"train_cpu_s": 62.5, "train_jobs": 1, "machine": {"cpus": 2}}) == 62.5
    assert stages.cpu_floor({"train_cpu_s": 62.5, "machine": {"cpus": 2}}) == 62.5  # no jobs figure: one process
    for run in ({"train_cpu_s": 62.5, "train_jobs": 2}, {"machine": {"cpus": 2}, "train_jobs": 2},
                {"train_cpu_s": 62.5, "train_jobs": 2, "machine": {"cpus": 0}},
                {"train_cpu_s": "62.5", "train_jobs": 2, "machine": {"cpus": 2}}):
        assert stages.cpu_floor(run) is None


def test_the_bench_script_refuses_a_bad_config_in_one_line(tmp_path):
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_env.py"
    bad = tmp_path / "bad.toml"
    bad.write_text("[env]\ntimestep = 0.5\n")
    proc = subprocess.run([sys.executable, str(script), "--quick", "--config", str(bad)], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "env.timestep" in proc.stderr, proc.stderr


def test_the_step_loop_timing_times_both_ways_with_and_without_sleep():
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "step_loop_timing.py"
    proc = subprocess.run([sys.executable, str(script), "--steps", "5", "--repeats", "1"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert [ln.split(":")[0] for ln in lines] == ["sleep off", "sleep on "]
    assert all("rollout" in ln and "mj_step loop" in ln for ln in lines)
    proc = subprocess.run([sys.executable, str(script), "--steps", "0"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "--steps" in proc.stderr


def test_the_physics_share_times_every_rollout_call_and_puts_rollout_back(monkeypatch, tmp_path):
    import importlib.util
    import os
    from pathlib import Path

    import mujoco.rollout

    import actionwords.experiment.train as train_module
    from actionwords.lexicon import all_scenes
    from actionwords.world.physics import TableWorld

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "physics_share.py"
    spec = importlib.util.spec_from_file_location("physics_share", path)
    share = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(share)

    def three_steps(config, out, progress=False, jobs=1):  # a "train" of three control steps
        world = TableWorld()
        world.reset(all_scenes()[0], np.zeros(4))
        for _ in range(3):
            world.step(world.arm_angles() + 0.01, 8)
        os.makedirs(out)
        with open(os.path.join(out, "timings.json"), "w") as f:
            json.dump({"action": 1.0, "total": 2.0, "jobs": 1}, f)
        return out

    monkeypatch.setattr(train_module, "train_run", three_steps)
    original = mujoco.rollout.Rollout.rollout
    figures = share.measure()
    assert figures["control_steps"] == 3
    assert 0.0 < figures["rollout_s"] <= figures["train_wall_s"]
    assert figures["stages_s"] == {"action": 1.0, "total": 2.0}
    assert mujoco.rollout.Rollout.rollout is original
    sleepy = tmp_path / "sleep.toml"
    sleepy.write_text("[env]\nsleep = true\n")
    with pytest.raises(ValueError, match="env.sleep"):
        share.measure(str(sleepy))
