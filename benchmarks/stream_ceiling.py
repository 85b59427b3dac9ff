"""How well a scripted arm does on the command stream: a ceiling for the learner, set by the world and the judge.

No learner sees this controller; it is a measuring stick.  It reads the world (where the fingertip is, where
the commanded object is) and moves the fingertip through Cartesian waypoints by resolved rate control: each
step, the joint change ``J⁺ v`` for a fingertip velocity ``v`` towards the next waypoint, scaled into the
env's action range, so it moves no faster than the learner's arm may (``env.max_joint_delta_deg`` a step).

- point: rise to a safe height (6 cm above the target's top), go over the target, come down to the
  pointing spot, hold;
- touch: rise, go over the target, come down onto its top, hold;
- push: rise, go over the target, come down to a point 3 cm behind the target's centre on the line from the
  shoulder, 3 cm above the target's top, then to 2.5 cm above the centre (at most 0.5 cm below its top: the
  scaled world's capsule is 2 cm high at its centre), slide through to 7 cm beyond the target's start, hold.

A waypoint the script cannot reach (the hand moved less than 2 mm in each of 3 steps) is passed over for the
next; the last is held.  A joint the step would drive past its limit is held there and the step is asked of the
others: the env would clip it, bending the hand's path off the line and into more limits (with ``J⁺ v``
alone, on the scaled world, many failed pushes and pulls ran away upwards into the shoulder roll's and the
elbow's limits, and most failed pulls dragged with the shoulder pitch held at its limit, the finger level and
the palm on the target).  For the pull, the arm's one spare
degree of freedom is drawn, in the null space of the Jacobian, towards ``PULL_POSTURE`` (the upper arm turned
out, the finger pointing down and forward), and the drag goes no faster than ``PULL_SPEED``.  Coming over
the objects, the push comes down behind the target from over it.

It is a lower bound on what the world and the judge allow, not an optimum: the waypoints were chosen from a
handful of heights and distances tried on first commands, with no search beyond them.

It then runs the very evaluation of ``benchmarks/stream_probe.py`` (36 chains of 5 commands, 45 first commands
from the rest region, 90 changed commands, true targets, the same judge at the end of each 60-step window),
so its line compares with the probes' lines of docs/action.md, and adds the mean return of a window by verb
(``returns``: does the reward pay the scripted arm's successes more than the learner's failures?).  With
``--against-learner`` a second line measures the probe's CACLA actor, trained as ``stream_probe.py`` trains it,
on the same commands:

    python benchmarks/stream_ceiling.py --seed 0 [--against-learner] [KEY=VALUE ...]
    python benchmarks/stream_ceiling.py --seed 0 --config configs/scaled.toml    # a configured world

- pull (a configured world's verb): come down over and then beyond the target on its far side, 4 cm from its
  centre and 1 cm below it, and drag it 7 cm straight towards the body, at most 1 cm a step.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from stream_probe import evaluate, parse_overrides, train_agent  # this folder

from actionwords.config import Config, load_config, with_overrides
from actionwords.lexicon import ACTIONS
from actionwords.world.env import ICubTableEnv

SAFE = 0.06  # m above the target's top while travelling
BEHIND = 0.03  # push: come down this far behind the target's centre, on the line from the shoulder
PUSH_TRAVEL = 0.03  # push: first come down behind the target to this far above its top
PUSH_LIFT = 0.025  # push: slide with the fingertip this far above the target's centre ...
PUSH_UNDER_TOP = 0.005  # ... and at least this far below its top (a low shape: the scaled world's capsule)
THROUGH = 0.07  # push and pull: end this far beyond the target's start
PULL_BEYOND = 0.04  # pull: come down this far beyond the target's centre, on its far side
PULL_LIFT = -0.01  # pull: drag with the fingertip this far above the target's centre (below it)
REACHED = 0.012  # a waypoint counts as reached within this distance (m)
STALLED = 0.002  # ... and is passed over when the hand moves less than this (m) ...
STALL_STEPS = 3  # ... in each of this many steps in a row
GAIN = 0.5  # fraction of the remaining distance asked for in one step
#: pull: the posture the arm's one spare degree of freedom (the elbow's swivel about the shoulder-fingertip line)
#: is drawn towards, in degrees (shoulder pitch, roll, yaw, elbow): the upper arm turned out (yaw high), so the
#: finger points down and forward and reaches over the far side of the target without the palm landing on it
PULL_POSTURE = (-30.0, 50.0, 65.0, 65.0)
POSTURE_GAIN = 0.3  # ... this fraction of the arm's top speed a step per 30 degrees away from it, in the null space
PULL_SPEED = 0.01  # pull: drag no faster than this (m a step); at the arm's top speed the target flew off the table


class ScriptedArm:
    """A waypoint follower with the interface ``rollout`` asks of an agent (``act``, ``hidden``)."""

    config = None  # rollout reads agent.config only when learning

    def __init__(self, env: ICubTableEnv):
        self.env = env
        self.waypoints: list[np.ndarray] = []
        self._memory = None  # the env's memory of the command planned for (a new one at every command)
        self._step = np.radians(env.config.max_joint_delta_deg)  # the joint change of an action value 1 (rad)
        self._last_hand: np.ndarray | None = None
        self._still = 0  # steps in a row the hand moved less than STALLED

    def hidden(self, obs):
        return np.zeros(1)

    def _plan(self) -> list[np.ndarray]:
        env, w = self.env, self.env.world
        g = env.goal
        hand = w.hand_position()
        centre = w.object_positions()[g.target].copy()
        top = float(w.object_top(w.shapes[g.target])[2])
        safe = top + SAFE
        up = [np.array([hand[0], hand[1], max(hand[2], safe)])]
        if g.action in ("push", "pull"):
            if g.action == "push":  # away from the shoulder, on the line from it
                d = centre[:2] - g.shoulder
                d /= np.linalg.norm(d)
                behind, low = centre[:2] - BEHIND * d, centre[2] + min(PUSH_LIFT, top - centre[2] - PUSH_UNDER_TOP)
            else:  # pull: from the far side straight towards the body (on a few first commands of the scaled
                # world this did better than the line to the shoulder)
                d = np.array([-1.0, 0.0])
                behind, low = centre[:2] - PULL_BEYOND * d, centre[2] + PULL_LIFT
            end = centre[:2] + THROUGH * d
            return up + [np.array([*centre[:2], safe]), np.array([*behind, top + PUSH_TRAVEL]),
                         np.array([*behind, low]), np.array([*end, low])]
        over = np.array([g.point[0], g.point[1], max(safe, g.point[2])])
        return up + [over, g.point.copy()]

    def act(self, obs):
        env, w = self.env, self.env.world
        hand = w.hand_position()
        if env.memory is not self._memory:  # a new command (or a changed one): plan from here
            self._memory, self.waypoints = env.memory, self._plan()
            self._last_hand, self._still = None, 0
        moved = np.inf if self._last_hand is None else np.linalg.norm(hand - self._last_hand)
        self._still = self._still + 1 if moved < STALLED else 0
        self._last_hand = hand
        while len(self.waypoints) > 1 and np.linalg.norm(self.waypoints[0] - hand) < REACHED:
            self.waypoints.pop(0)
        if self._still >= STALL_STEPS and len(self.waypoints) > 1:  # out of the arm's reach: on to the next
            self.waypoints.pop(0)
            self._still = 0
        v = GAIN * (self.waypoints[0] - hand)
        if len(self.waypoints) == 1 and env.goal.action == "pull":  # the drag
            speed = np.linalg.norm(v)
            if speed > PULL_SPEED:
                v *= PULL_SPEED / speed
        J = w.fingertip_jacobian()
        q = w.arm_angles()
        posture = np.radians(PULL_POSTURE) if env.goal.action == "pull" else None
        free = np.ones(len(q), dtype=bool)  # the joints the step may move
        while True:
            a = self._joint_step(J, v, free, q, posture)
            # a joint the step would drive past its limit is clipped there by the env, which bends the hand's
            # path away from v (into more limits): hold it and ask the others for v
            nxt = q + self._step * a
            hit = free & (((nxt > w.joint_high) & (a > 0)) | ((nxt < w.joint_low) & (a < 0)))
            if not hit.any() or np.count_nonzero(free & ~hit) < 2:
                return a
            free &= ~hit

    def _joint_step(self, J, v, free, q, posture) -> np.ndarray:
        """The action asking for the fingertip velocity ``v`` of the joints ``free`` (damped least squares), plus,
        with a ``posture``, a move towards it in the null space of their Jacobian; at most the arm's top speed."""
        Jf = J[:, free]
        JJ = Jf @ Jf.T
        dq = np.zeros(len(q))
        dq[free] = Jf.T @ np.linalg.solve(JJ + 1e-4 * np.eye(3), v)
        if posture is not None:
            z = POSTURE_GAIN * self._step * (posture - q)[free] / np.radians(30.0)
            dq[free] += z - Jf.T @ np.linalg.solve(JJ + 1e-6 * np.eye(3), Jf @ z)
        a = dq / self._step
        peak = np.max(np.abs(a))
        return a / peak if peak > 1.0 else a  # the direction kept at the arm's top speed


def returns_by_verb(results: list[dict], verbs=ACTIONS) -> dict:
    """The mean return of a window (the sum of its rewards) by verb, over its successes and its failures."""
    out = {}
    for a, verb in enumerate(verbs):
        rows = [r for r in results if r["action"] == a]
        out[verb] = {kind: (round(float(np.mean([r["return"] for r in sel])), 1) if sel else None)
                     for kind, sel in (("all", rows), ("succeeded", [r for r in rows if r["success"]]),
                                       ("failed", [r for r in rows if not r["success"]]))}
    return out


def measure(env, agent, seed: int, protocol, name: str, overrides: dict, scenes=None) -> dict:
    """``stream_probe.evaluate`` of ``agent`` (``scenes``: see there) as a results line, with the windows'
    returns by verb."""
    metrics = evaluate(env, agent, seed, protocol, scenes)
    chains = metrics.pop("chain_results")
    return {"probe": name, "seed": seed, **metrics, "returns": returns_by_verb(chains, env.vocab.actions),
            "over": overrides}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--config", metavar="FILE", help="a world config (e.g. configs/scaled.toml): every (verb, slot) "
                                                   "pair of its table on its scenes, the scripted arm only")
    p.add_argument("--against-learner", action="store_true",
                   help="also train the probe's CACLA actor (stream_probe.py) and measure it on the same commands")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = p.parse_args(argv)
    overrides = parse_overrides(p, args.overrides)
    if args.config and args.against_learner:
        p.error("--against-learner measures the paper's world only; leave out --config")
    base = load_config(args.config) if args.config else Config()
    # the script sends joint changes (a world config may move the fingertip)
    cfg = with_overrides(base, {"seed": args.seed, **overrides, "env.action_space": "joints"})
    env = ICubTableEnv(cfg.env, vocab=cfg.vocabulary)
    over = {**({"config": args.config} if args.config else {}), **overrides}
    print(json.dumps(measure(env, ScriptedArm(env), args.seed, cfg.protocol, "scripted", over,
                             cfg.scenes() if args.config else None)))
    env.close()
    if args.against_learner:
        cfg, env, agent, _ = train_agent(args.seed, overrides)
        print(json.dumps(measure(env, agent, args.seed, cfg.protocol, "learner", overrides)))
        env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
