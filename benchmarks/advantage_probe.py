"""Does CACLA's TD error tell a better joint change from a worse one?  A diagnostic, not a learner.

CACLA moves the actor towards an explored action wherever the one-step TD error
delta = r + gamma V(s') - V(s) is positive.  That is a step towards a better action only as far as the sign of
delta follows the sign of the action's true advantage.  This probe measures both on the scripted arm's own
behaviour (``stream_ceiling.ScriptedArm``, the policy that meets the stream's bars, so the states are those a
good actor would pass through):

1. a critic of the paper's shape (``CaclaConfig.critic_hidden`` tanh units) learns the value of the script
   exploring as CACLA explores (Gaussian noise on its action, the width decaying as in training) by CACLA's own
   TD(0) rule, on the probe's default plan and stream (``stream.train_stream``);
2. at sampled states of fresh commands (a random posture from the workspace, a random pair and scene, a random
   step of the window), ``K`` perturbed actions a = script + N(0, sigma^2) are each taken in a twin of the env that
   has taken the script's actions so far (the physics is deterministic, so the twins are in the same state), and
   every twin, with one that takes the script's own action, then follows the script for ``horizon`` steps.  The
   true advantage of a perturbation is the difference of the twins' discounted returns (gamma^horizon cuts the
   rest); the critic's view of it is delta;
3. figures: how often a perturbation is truly better than the script (is the script locally improvable on this
   reward, and by which reward terms?), how often delta > 0, how often the two signs agree, how often a
   perturbation with delta > 0 (or above k times delta's root mean square, as CACLA+Var's sqrt(var)) is truly
   better, the same weighted by the steps CACLA+Var would make for each (ceil(delta / rms)), and the correlation
   of delta, and of delta less the script's own action's delta at the same state, with the advantage; the same
   for delta less the TD error a second network of the critic's shape, trained beside it, expects at the state
   (the centred delta, which needs no twin), and, as a control, of the first step's reward difference alone;
   by verb.  The script's own change is the yardstick of "better"; CACLA's delta compares a change with the
   critic's value of the state, the value of the script exploring, so even an exact critic would not make
   every step with delta > 0 one towards a change better than the script's.

Nothing here trains the model; no learner of the package sees the script.

    python benchmarks/advantage_probe.py --seed 0 [--samples 600] [--perturbations 3] [--sigma 0.3] [--horizon 15]
                                                  [--critic-explore-share P] [--critic-sees-state]
                                                  [--q-critic]

Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from stream_ceiling import ScriptedArm  # this folder
from stream_probe import N_CRITIC_STATE, critic_state, parse_overrides

from actionwords import stream as S
from actionwords.analysis.stats import ALL_COMBOS
from actionwords.cacla import MLP, CaclaAgent, training_plan
from actionwords.config import Config, with_overrides
from actionwords.lexicon import all_scenes
from actionwords.seeding import component_rng
from actionwords.world.env import ICubTableEnv


class NoisyScript:
    """The scripted arm exploring as CACLA does (its action plus Gaussian noise of the schedule's width, clipped),
    with a critic of CACLA's shape that learns its values by CACLA's TD(0) rule; the script's actions are not
    learned.  With ``explore_share`` p < 1 it explores at a share p of its steps only, acting as the script at the
    others, and its critic learns from those greedy steps alone (as ``stream_probe.GreedyCriticCacla``): at p = 0
    the critic learns the value of the script itself, the yardstick of the twins' advantages.  With ``sees_state``
    the critic (and the residual network) also read ``stream_probe.critic_state``, what the reward depends on and
    the actor's inputs do not show (as ``stream_probe.AsymmetricCacla``'s critic)."""

    def __init__(self, env, config, rng, explore_share: float = 1.0, sees_state: bool = False,
                 q_critic: bool = False):
        self.env, self.config, self.script = env, config, ScriptedArm(env)
        self.explore_share, self.explored = float(explore_share), True
        self.sees_state, self._x = bool(sees_state), None
        n_obs = env.observation_space.shape[0] + N_CRITIC_STATE * self.sees_state
        self.q = None  # with ``q_critic``: Q(s, a), learned after the critic is built (so its draws come last)
        self.critic = MLP(n_obs, config.critic_hidden, 1, rng, bounded=False, init_scale=config.init_scale)
        # a second network of the critic's shape learns the TD error to expect at a state (the critic's Bellman
        # residual there): delta less it is the part of delta the action made
        self.residual = MLP(n_obs, config.critic_hidden, 1, rng, bounded=False, init_scale=config.init_scale)
        self.sigma, self.lr_scale = config.sigma_start, 1.0
        if q_critic:  # an action-value network of the critic's shape reading the state and the change sent
            self.q = MLP(n_obs + 4, config.critic_hidden, 1, rng, bounded=False, init_scale=config.init_scale)

    # the exploration and learning rates decayed, the TD target and the critic's (and R's) steps, as the package's
    # agent has them
    schedule, td_target, learn_critic = CaclaAgent.schedule, CaclaAgent.td_target, CaclaAgent.learn_critic

    def value(self, obs) -> float:
        return float(self.critic.forward(obs)[0])

    def act(self, obs):
        return self.script.act(obs)

    def view(self, obs) -> np.ndarray:
        """The critic's input at the env's state now, whose observation is ``obs``."""
        return np.concatenate([obs, critic_state(self.env)]) if self.sees_state else obs

    def explore(self, obs, rng):
        self._x = self.view(obs)
        if self.explore_share < 1.0:  # (at 1 no draw: the stream of draws is the plain probe's)
            self.explored = bool(rng.random() < self.explore_share)
            if not self.explored:
                return self.script.act(obs)
        return np.clip(self.script.act(obs) + self.sigma * rng.standard_normal(4), -1.0, 1.0)

    def hidden(self, obs):
        return np.zeros(1)

    def update(self, obs, action, reward, next_obs, terminated):
        c = self.config
        if self.sees_state:
            obs, next_obs = self._x, self.view(next_obs)
        target = self.td_target(reward, next_obs, terminated)
        delta = target - self.value(obs)
        if self.explore_share < 1.0 and self.explored:  # the critic learns from the greedy steps alone
            return delta, 0
        if self.q is not None:  # QV-learning (Wiering 2005): Q(s, a) towards r + gamma V(s'), with the critic's V
            x = np.concatenate([obs, action])
            self.q.step(x, np.array([target - float(self.q.forward(x)[0])]), c.critic_lr * self.lr_scale)
        self.learn_critic(obs, delta)
        return delta, 0

    def expected_delta(self, obs) -> float:
        return float(self.residual.forward(obs)[0])

    def q_value(self, x, action) -> float:
        return float(self.q.forward(np.concatenate([x, action]))[0])


def twin_returns(cfg, seed: int, options: dict, t: int, perturbations: np.ndarray, horizon: int, gamma: float,
                 sees_state: bool = False, first_actions: list | None = None):
    """Twins of one command: all take the script's actions for ``t`` steps; then twin 0 takes the script's action
    and twin k the script's plus ``perturbations[k-1]``; then all follow the script for ``horizon`` steps.
    Returns the state at step t, each twin's first reward, next observation and discounted return, and each
    twin's discounted sums of the reward's terms.  With ``sees_state`` the state and the next observations carry
    ``critic_state`` after them, as a critic that sees it reads them; ``first_actions``, a list, gets each twin's
    first change (the env's applied one)."""
    n = len(perturbations) + 1
    envs = [ICubTableEnv(cfg.env) for _ in range(n)]
    scripts = [ScriptedArm(e) for e in envs]
    obs = [e.reset(seed=seed, options=dict(options))[0] for e in envs]
    for _ in range(t):
        obs = [e.step(s.act(o))[0] for e, s, o in zip(envs, scripts, obs)]
    d0 = envs[0].world.data
    if any(not (np.array_equal(e.world.data.qpos, d0.qpos) and np.array_equal(e.world.data.qvel, d0.qvel))
           for e in envs[1:]):
        raise RuntimeError("the twins parted before the perturbation")  # pragma: no cover
    state = np.concatenate([obs[0], critic_state(envs[0])]) if sees_state else obs[0].copy()
    first_r, first_next, ret = np.zeros(n), [], np.zeros(n)
    terms: list[dict[str, float]] = [{} for _ in range(n)]
    for k, (e, s) in enumerate(zip(envs, scripts)):
        o = obs[k]
        a = s.act(o)
        if k:
            a = np.clip(a + perturbations[k - 1], -1.0, 1.0)
        for j in range(horizon + 1):
            o, r, terminated, _, info = e.step(a)
            ret[k] += gamma ** j * r
            for key, v in info.items():
                if key.startswith("reward_"):
                    terms[k][key[7:]] = terms[k].get(key[7:], 0.0) + gamma ** j * v
            if j == 0:
                if first_actions is not None:
                    first_actions.append(np.array(info["applied_action"], dtype=float))
                first_r[k] = r
                first_next.append(np.concatenate([o, critic_state(e)]) if sees_state else o.copy())
            if terminated:
                break
            a = s.act(o)
        e.close()
    return state, first_r, first_next, ret, terms


def summary(rows: list[dict]) -> dict:
    adv = np.array([r["advantage"] for r in rows])
    delta = np.array([r["delta"] for r in rows])
    d_gap = np.array([r["delta"] - r["delta_script"] for r in rows])
    r_gap = np.array([r["reward_gap"] for r in rows])
    rms = float(np.sqrt(np.mean(delta ** 2)))  # as CACLA+Var's running sqrt(var)
    steps = np.where(delta > 0, np.ceil(np.maximum(delta, 0.0) / rms), 0.0)  # CACLA+Var's steps for each
    centred = np.array([r["delta"] - r["expected_delta"] for r in rows])
    q_gap = np.array([r["q_gap"] for r in rows if "q_gap" in r])
    better = adv > 0
    pos = delta > 0
    out = {"n": len(rows), "truly_better": float(better.mean()), "delta_positive": float(pos.mean()),
           "sign_agreement": float((better == pos).mean()),
           "better_given_delta_positive": float(better[pos].mean()) if pos.any() else None,
           "corr_delta_advantage": float(np.corrcoef(delta, adv)[0, 1]) if len(rows) > 2 else None,
           "corr_delta_gap_advantage": float(np.corrcoef(d_gap, adv)[0, 1]) if len(rows) > 2 else None,
           "corr_centred_delta_advantage": float(np.corrcoef(centred, adv)[0, 1]) if len(rows) > 2 else None,
           "better_given_centred_delta_positive": float(better[centred > 0].mean()) if (centred > 0).any() else None,
           "centred_sign_agreement": float((better == (centred > 0)).mean()),
           "better_by_steps": float((steps * better).sum() / steps.sum()) if steps.sum() else None,
           "corr_reward_gap_advantage": float(np.corrcoef(r_gap, adv)[0, 1]) if len(rows) > 2 else None,
           "better_given_delta_above": {str(k): (float(better[delta > k * rms].mean())
                                                 if (delta > k * rms).any() else None) for k in (0.5, 1, 2)},
           "n_delta_above": {str(k): int((delta > k * rms).sum()) for k in (0.5, 1, 2)},
           "mean_advantage": float(adv.mean()), "mean_abs_advantage": float(np.abs(adv).mean()),
           "mean_abs_delta": float(np.abs(delta).mean())}
    if q_gap.size == len(rows) and len(rows) > 2:  # Q(s, a) - Q(s, the script's change), from one network at s
        out.update(better_given_q_gap_positive=float(better[q_gap > 0].mean()) if (q_gap > 0).any() else None,
                   q_gap_positive=float((q_gap > 0).mean()), q_sign_agreement=float((better == (q_gap > 0)).mean()),
                   corr_q_gap_advantage=float(np.corrcoef(q_gap, adv)[0, 1]))
    keys = sorted({k for r in rows for k in r["term_advantage"]})
    out["term_advantage"] = {k: round(float(np.mean([r["term_advantage"].get(k, 0.0) for r in rows])), 4)
                             for k in keys}
    out["term_truly_better"] = {k: round(float(np.mean([r["term_advantage"].get(k, 0.0) > 0 for r in rows])), 3)
                                for k in keys}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--samples", type=int, default=600, help="states sampled (default 600)")
    p.add_argument("--perturbations", type=int, default=3, help="perturbed actions a state (default 3)")
    p.add_argument("--sigma", type=float, default=0.3,
                   help="width of the perturbations (default 0.3, the schedule's at half of training)")
    p.add_argument("--horizon", type=int, default=15, help="steps the twins follow the script after (default 15)")
    p.add_argument("--critic-explore-share", type=float, default=1.0, metavar="P",
                   help="the script explores at a share P of the steps while its critic learns, which learns from "
                        "the others, the greedy ones, alone (default 1: every step explores and is learned from)")
    p.add_argument("--critic-sees-state", action="store_true",
                   help="the critic also reads what the reward depends on and the actor cannot see "
                        "(stream_probe.critic_state)")
    p.add_argument("--q-critic", action="store_true",
                   help="also learn Q(s, a) towards r + gamma V(s') (QV-learning) and measure Q(s, a) - Q(s, script)")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides, as for stream_probe.py")
    args = p.parse_args(argv)
    if args.samples < 3 or args.perturbations < 1 or args.sigma <= 0 or args.horizon < 1:
        p.error("--samples must be >= 3, --perturbations and --horizon >= 1, --sigma > 0")
    if not 0.0 <= args.critic_explore_share <= 1.0:
        p.error("--critic-explore-share must be in [0, 1]")
    if args.q_critic and args.critic_explore_share < 1.0:
        p.error("--q-critic learns from the explored steps, which --critic-explore-share below 1 keeps from it")
    cfg = with_overrides(Config(), {"seed": args.seed, **parse_overrides(p, args.overrides)})
    if args.horizon + 1 >= cfg.env.episode_steps:
        p.error(f"--horizon must be below the window ({cfg.env.episode_steps} steps) minus 1")
    scenes, c, t0 = all_scenes(), cfg.cacla, time.time()
    env = ICubTableEnv(cfg.env)
    agent = NoisyScript(env, c, component_rng(args.seed, "cacla.init"), args.critic_explore_share,
                        args.critic_sees_state, args.q_critic)
    plan = training_plan(c.episodes_per_slot, component_rng(args.seed, "cacla.plan"), n_scenes=len(scenes))
    S.train_stream(env, agent, plan, scenes, component_rng(args.seed, "cacla.train"), cfg.protocol)
    env.close()
    critic_s = time.time() - t0
    rng = component_rng(args.seed, "advantage.samples")
    rows = []
    for _ in range(args.samples):
        a, s = ALL_COMBOS[int(rng.integers(len(ALL_COMBOS)))]
        options = {"action": a, "slot": s, "scene": scenes[int(rng.integers(len(scenes)))], "arm": None}
        t = int(rng.integers(cfg.env.episode_steps - args.horizon - 1))
        eps = args.sigma * rng.standard_normal((args.perturbations, 4))
        first = []
        state, r1, nxt, ret, terms = twin_returns(cfg, int(rng.integers(2**31)), options, t, eps, args.horizon,
                                                  c.gamma, args.critic_sees_state, first)
        v = agent.value(state)
        d_script = r1[0] + c.gamma * agent.value(nxt[0]) - v
        for k in range(1, len(ret)):
            rows.append({"action": a, "t": t, "advantage": ret[k] - ret[0],
                         "delta": r1[k] + c.gamma * agent.value(nxt[k]) - v, "delta_script": d_script,
                         "expected_delta": agent.expected_delta(state), "reward_gap": r1[k] - r1[0],
                         "term_advantage": {key: terms[k].get(key, 0.0) - terms[0].get(key, 0.0)
                                            for key in set(terms[k]) | set(terms[0])},
                         **({"q_gap": agent.q_value(state, first[k]) - agent.q_value(state, first[0])}
                            if agent.q is not None else {})})
    verbs = env.vocab.actions
    out = {"probe": "advantage", "seed": args.seed, "critic_s": round(critic_s, 1),
           "s": round(time.time() - t0, 1), **summary(rows),
           "by_action": {verb: summary([r for r in rows if r["action"] == i])
                         for i, verb in enumerate(verbs) if any(r["action"] == i for r in rows)},
           "over": {"samples": args.samples, "perturbations": args.perturbations, "sigma": args.sigma,
                    "horizon": args.horizon,
                    **({"critic_explore_share": args.critic_explore_share} if args.critic_explore_share < 1 else {}),
                    **({"critic_sees_state": True} if args.critic_sees_state else {}),
                    **({"q_critic": True} if args.q_critic else {}),
                    **parse_overrides(p, args.overrides)}}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
