"""actionwords.bench: the environment's figures replay its very substeps, on the config's physics."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import pytest

from actionwords import bench
from actionwords.world.env_config import EnvConfig


@pytest.mark.parametrize("env_config", [None, EnvConfig(sleep=True, timestep=0.01, frame_skip=4)],
                         ids=["default", "sleep-10ms"])
def test_the_bare_replay_steps_the_env_s_physics(env_config):
    # bench_env raises if the bare replay leaves the env's trajectory: with the scene file's plain physics under a
    # sleeping, 10-ms env it would
    figures = bench.bench_env(n_steps=150, block=25, env_config=env_config)
    assert figures["frame_skip"] == (8 if env_config is None else 4)
    assert figures["env_overhead_ratio"] == pytest.approx(figures["env_step_us"] / figures["mujoco_us_per_env_step"])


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
