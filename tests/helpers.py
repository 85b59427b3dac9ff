"""Test-only tools. The inverse kinematics here is for checking the physics; no learner ever uses it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np

from actionwords.world.physics import TableWorld

_STARTS_DEG = ([-40, 40, 20, 60], [-60, 20, 0, 90], [-20, 60, 40, 40], [-70, 50, 60, 30], [-50, 80, 70, 50])


#: one state under the first and under the second verb, for the learners split by verb (inputs [x, verb one-hot, y])
AS_FIRST, AS_SECOND = np.array([0.2, 1.0, 0.0, -0.3]), np.array([0.2, 0.0, 1.0, -0.3])


def saved_arrays(agent, path) -> dict[str, np.ndarray]:
    """``agent`` saved to ``path`` and read back as its arrays (to write altered copies of the file)."""
    agent.save(path)
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def solve_ik(world: TableWorld, goal: np.ndarray, iters: int = 200) -> tuple[np.ndarray, float]:
    """Joint angles within the limits that bring the fingertip nearest ``goal`` (damped least squares)."""
    m = world.model
    d = mujoco.MjData(m)
    d.qpos[:] = world.data.qpos
    site = m.site("r_fingertip").id
    best_q, best_err = None, np.inf
    for start in _STARTS_DEG:
        q = np.radians(start)
        for _ in range(iters):
            d.qpos[world._arm_qpos] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            err = goal - d.site_xpos[site]
            J = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, J, None, site)
            J = J[:, world._arm_dof]
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), err)
            q = np.clip(q + 0.5 * dq, world.joint_low, world.joint_high)
        e = float(np.linalg.norm(err))
        if e < best_err:
            best_q, best_err = q.copy(), e
    return best_q, best_err


def drive_through(env, waypoints, steps_per_waypoint: int = 15):
    """Drive the arm of an ``ICubTableEnv`` through Cartesian waypoints with IK + position targets."""
    w = env.world
    for p in waypoints:
        q, _ = solve_ik(w, np.asarray(p, dtype=float))
        start = w.joint_targets()
        for k in range(1, steps_per_waypoint + 1):
            w.step(start + (q - start) * k / steps_per_waypoint, env.config.frame_skip)
            env.memory.update(env.snapshot())
    return env.snapshot()


def first_success_config():
    """The first-success protocol's config (``configs/first_success.toml``): the set-up many tests check."""
    from pathlib import Path

    from actionwords.config import load_config

    return load_config(Path(__file__).resolve().parents[1] / "configs" / "first_success.toml")


def first_success_env(**changes):
    """The first-success protocol's ``EnvConfig``, with ``changes``."""
    import dataclasses

    return dataclasses.replace(first_success_config().env, **changes)


def console() -> list[str]:
    """The installed ``actionwords`` script beside this Python, else ``python -m actionwords``."""
    script = Path(sys.executable).with_name("actionwords")
    return [str(script)] if script.exists() else [sys.executable, "-m", "actionwords"]


def aw(*args, cwd=None, timeout=180) -> subprocess.CompletedProcess:
    """``actionwords ARGS`` through the console script, one BLAS thread."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    return subprocess.run(console() + [str(a) for a in args], capture_output=True, text=True, timeout=timeout,
                          cwd=cwd, env=env)
