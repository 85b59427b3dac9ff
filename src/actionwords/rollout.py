"""One rollout: run the actor on the env's current command for a window of control steps.

Used wherever the actor acts in the command-stream protocol: training
(exploring and learning), every evaluation, the namer's data and ``act``.
The env is prepared by the caller (``reset``, with ``options["arm"] =
"keep"`` for a command that continues a stream); the rollout only steps it.

A :class:`Switch` changes the command at a given step of the window, as a
person would while the arm moves; the new command then gets a full window of
its own, so a switched rollout lasts ``switch.step + steps`` steps.  The
command in force at the end is judged there (``env.judge``): no oracle ends
a rollout early unless the env itself terminates (the first-success
protocol).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from actionwords.tasks.push import outward


@dataclass
class Switch:
    """Change the command to (``action``, ``slot``) before step ``step`` of the window."""

    step: int
    action: int
    slot: int
    target_code: np.ndarray | None = None


def rollout(env, agent, steps: int, *, rng: np.random.Generator | None = None, learn: bool = False,
            switch: Switch | None = None, switch_extends: bool = True, record: bool = False,
            on_step: Callable[[int, np.ndarray, np.ndarray, dict], None] | None = None,
            others: list[tuple[int, int]] = (), after_switch: list[tuple[int, int]] = ()) -> dict:
    """Run ``steps`` control steps (more with a ``switch``) of the current command; judge it at the end.

    Explores (``rng`` drives the noise) when ``rng`` is given, acts greedily otherwise; learns by the
    agent's rule when ``learn``.  ``on_step(t, obs, action, info)`` is called after every step.
    With ``learn`` and ``others`` (action, slot) commands not given, the actor also learns from what each step
    would have paid under them (``CaclaAgent.hindsight_update``), from the window's start, or from a switch on
    with ``after_switch``.
    With ``switch_extends`` off, a switched rollout keeps its ``steps`` (the first-success protocol's
    changed command, at half the episode); with a switch the env may not terminate before it.
    Returns ``success`` and ``reason`` (the judgement at the window's end), ``met_now`` (the success
    test of the last step, which the first-success protocol reports), ``return``, ``steps``, ``final_distance``, the
    target's planar displacement and its gain in distance from the shoulder (``target_outward``), and
    with ``record`` the per-step observations ``obs``, actor hidden activations ``al_hid``, fingertip
    positions ``hand`` (one more than steps) and the index of the command in force ``command`` (0, or
    1 after the switch).
    """
    if learn and rng is None:
        raise ValueError("rollout: learning needs an rng for exploration")
    total_steps = steps + (switch.step if switch is not None and switch_extends else 0)
    if switch is not None:
        env.allow_termination = False  # the first command may not end the episode
    obs = env.observe()
    followed = [env.other_command(a, s, obs) for a, s in others] if learn else []
    total, t = 0.0, 0
    terminated = False
    trace: dict[str, list] = {"obs": [], "al_hid": [], "hand": [env.world.hand_position()], "command": []}
    command = 0
    info: dict = {}
    for t in range(total_steps):
        if switch is not None and t == switch.step:
            env.set_command(switch.action, switch.slot, switch.target_code)
            env.allow_termination = True
            obs = env.observe()
            command = 1
            if learn:
                followed = [env.other_command(a, s, obs) for a, s in after_switch]
        if record:
            trace["obs"].append(obs)
            trace["al_hid"].append(agent.hidden(obs))
            trace["command"].append(command)
        a = agent.explore(obs, rng) if rng is not None else agent.act(obs)
        next_obs, r, terminated, _truncated, info = env.step(a)
        if learn:
            learned = info["applied_action"] if agent.config.learn_applied_action else a
            agent.update(obs, learned, r, next_obs, terminated)
            for other in followed:
                before, after, r_other = env.other_step(other, next_obs)
                agent.hindsight_update(before, learned, r_other, after)
        if on_step is not None:
            on_step(t, obs, a, info)
        if record:
            trace["hand"].append(env.world.hand_position())
        total += r
        obs = next_obs
        if terminated:
            break
    snap = env.snapshot()
    verdict = env.judge(snap)
    goal = env.goal
    result = {
        "success": bool(verdict.success),
        "reason": verdict.reason,
        "return": total,
        "steps": t + 1,
        "final_distance": float(info.get("hand_to_goal", np.nan)),
        "target_moved": float(snap.displacement[goal.target]),
        "target_outward": outward(snap, goal),
        "terminated": bool(terminated),
        "met_now": bool(info.get("is_success", False)),  # the command met at the last step (first success)
    }
    if record:
        result["obs"] = np.array(trace["obs"])
        result["al_hid"] = np.array(trace["al_hid"])
        result["hand"] = np.array(trace["hand"])
        result["command"] = np.array(trace["command"], dtype=int)
    return result
