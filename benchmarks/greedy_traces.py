"""What a trained actor does, episode by episode: the traces behind docs/action.md's diagnoses.

For one run folder, one action and one slot, runs greedy episodes (true target
slot, scenes and initial postures drawn from ``--seed``) and prints one line
per episode:

- whether it succeeded, and in how many steps;
- the first step at which the arm touched the target (at any physics step of it);
- how far the target moved (cm) and in which direction (x: away from the
  robot, y: to the robot's left), and how far the other objects moved at most;
- where the fingertip ended, relative to the target's centre (cm);
- ``pinned``: the joints that end at a limit with the actor still pressing
  them further (scaled angle beyond 0.98 and the action of the same sign,
  above 0.1): a posture no exploration at the final width can leave;
- the hand's starting position (cm, world frame);
- with ``--json`` also the last step's reward and its terms, and the last
  step at which the target (its centre, on the table's plane) had moved more
  than a millimetre from where it was at the previous such step.

::

    python benchmarks/greedy_traces.py runs/sweep10-s5/seed0 --action push --slot left [-n 12] [--json]
    python benchmarks/greedy_traces.py runs/sweep10-s5/seed{0..9} --slot left -n 30 --seed 5 --summary
    python benchmarks/greedy_traces.py runs/sweep10-s6cvara/seed{0..9} --slot left -n 30 --seed 5 --plot push_left.png

``--summary`` pools all the runs' episodes into the figures docs/action.md
quotes (success, the successes' mean direction and speed, the failures by
cause, where the fingertip ended in the successes and in the failures that
moved the target too little -- ``beyond``: more than 2 cm past the target's
centre, away from the robot; ``high``: otherwise, more than 1.5 cm above the
centre, at the height of the top (2.5-2.8 cm above it); ``elsewhere``: the rest
-- for the short failures also how far the target moved, when it last moved,
and the reward of their last step; the pinned shares, success by shape and by
thirds of the starting position).  ``--plot PNG`` draws the pooled episodes:
the target's displacement by outcome, and the fingertip's paths from above and
from the side, relative to the target's starting centre.

Nothing here trains; it only reads ``config.json`` and ``actor_critic.npz``.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys

import numpy as np

from actionwords.cacla import CaclaAgent
from actionwords.experiment.runs import load_run
from actionwords.lexicon import ACTIONS, SHAPES, SLOTS, all_scenes
from actionwords.world.env import ICubTableEnv

JOINTS = ("pitch", "roll", "yaw", "elbow")


def trace(env: ICubTableEnv, agent: CaclaAgent, action: int, slot: int, scene, seed: int) -> dict:
    obs, _ = env.reset(seed=seed, options={"action": action, "slot": slot, "scene": scene})
    hand_start = env.world.hand_position().copy()
    t = env.goal.target
    contact, steps, info, reward = None, 0, {}, 0.0
    path = [hand_start]
    ref, last_gain = env.goal.start.copy(), 0  # where the target was when it last moved on by a millimetre
    while True:
        obs, reward, terminated, truncated, info = env.step(agent.act(obs))
        steps += 1
        snap = env.snapshot()
        path.append(snap.hand.copy())
        if contact is None and (snap.arm_contacts[t] or snap.arm_contacts_step[t]):  # a brush within the step counts
            contact = steps
        if np.linalg.norm(snap.positions[t][:2] - ref[:2]) > 0.001:  # it moved on by more than a millimetre
            ref, last_gain = snap.positions[t].copy(), steps
        if terminated or truncated:
            break
    act = agent.act(obs)  # snap: the state the last step left
    q = obs[:4]
    pinned = [JOINTS[j] for j in range(4) if abs(q[j]) > 0.98 and np.sign(q[j]) == np.sign(act[j]) and abs(act[j]) > 0.1]
    moved = snap.positions[t] - env.goal.start
    return {
        "success": bool(info["is_success"]), "steps": steps, "target": SHAPES[t], "first_contact": contact,
        "target_moved_cm": round(100 * float(snap.displacement[t]), 1),
        "direction_cm": [round(100 * float(moved[0]), 1), round(100 * float(moved[1]), 1)],
        "others_moved_cm": round(100 * float(np.delete(snap.displacement, t).max()), 1),
        "fell": bool(snap.fallen.any()),
        "hand_minus_target_cm": np.round(100 * (snap.hand - snap.positions[t]), 1).tolist(),
        "pinned": pinned,
        "hand_start_cm": np.round(100 * hand_start, 1).tolist(),
        # the last step: its reward and the reward's terms, and the last step at which the target moved on
        "end_reward": round(float(reward), 3),
        "end_terms": {k[len("reward_"):]: round(float(v), 3) for k, v in info.items() if k.startswith("reward_")},
        "target_last_moved_step": last_gain,
        "target_start_cm": np.round(100 * env.goal.start, 1).tolist(),
        "hand_path_cm": np.round(100 * np.array(path), 1).tolist(),
    }


def why(r: dict) -> str:
    """Why a failed episode failed: the first of these that holds."""
    return ("something fell" if r["fell"] else "another object moved > 2 cm" if r["others_moved_cm"] > 2.0
            else "target moved < 5 cm" if r["target_moved_cm"] < 5.0 else "other")


def plot(rows: list[dict], path: str, title: str) -> None:
    """How the episodes ended: the target's displacement by outcome, and the fingertip's paths from above and
    from the side (relative to the target's starting centre), successes against each kind of failure."""
    from actionwords.plots import plt, save_figure  # the plots' Agg backend and atomic writer

    kinds = [("success", "tab:green"), ("target moved < 5 cm", "tab:red"),
             ("another object moved > 2 cm", "tab:orange"), ("something fell", "tab:purple"), ("other", "tab:gray")]
    groups = collections.defaultdict(list)
    for r in rows:
        groups["success" if r["success"] else why(r)].append(r)
    kinds = [(k, c) for k, c in kinds if groups[k]]  # only the outcomes that occurred
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    bins = np.arange(0.0, 15.5, 0.5)
    moved = [[min(r["target_moved_cm"], 15.0) for r in groups[k]] for k, _ in kinds]
    axes[0].hist(moved, bins=bins, stacked=True, color=[c for _, c in kinds],
                 label=[f"{k} ({len(m)})" for (k, _), m in zip(kinds, moved)])
    axes[0].axvline(5.0, color="k", ls="--", lw=1)
    axes[0].set_xlabel("target moved at the end (cm; 15 = 15 or more)")
    axes[0].set_ylabel("episodes")
    axes[0].legend(fontsize=8)
    for k, c in kinds:
        for r in groups[k]:
            rel = np.array(r["hand_path_cm"]) - np.array(r["target_start_cm"])
            lw, alpha = (0.6, 0.35) if k == "success" else (0.9, 0.7)
            axes[1].plot(rel[:, 1], rel[:, 0], color=c, lw=lw, alpha=alpha)
            axes[1].plot(rel[-1, 1], rel[-1, 0], "o", color=c, ms=3)
            axes[2].plot(rel[:, 0], rel[:, 2], color=c, lw=lw, alpha=alpha)
            axes[2].plot(rel[-1, 0], rel[-1, 2], "o", color=c, ms=3)
    for ax in axes[1:]:
        ax.plot(0, 0, "k+", ms=14, mew=2)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("y (cm, + = robot's left)")
    axes[1].set_ylabel("x (cm, + = away from the robot)")
    axes[1].invert_xaxis()
    axes[1].set_title("fingertip from above (+: target's start)")
    axes[2].set_xlabel("x (cm, + = away from the robot)")
    axes[2].set_ylabel("z (cm above the target's centre)")
    axes[2].set_title("fingertip from the side")
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)


def summarise(rows: list[dict]) -> dict:
    """The figures docs/action.md quotes: success, how the successes moved the target, why the failures failed."""
    ok = [r for r in rows if r["success"]]
    failed = [r for r in rows if not r["success"]]

    starts = np.array([r["hand_start_cm"] for r in rows])
    by_third = {}
    for j, axis in enumerate("xyz"):  # success by thirds of the starting fingertip's x, y and z
        edges = np.quantile(starts[:, j], [0, 1 / 3, 2 / 3, 1])
        third = np.clip(np.searchsorted(edges, starts[:, j], side="right") - 1, 0, 2)
        by_third[axis] = [round(float(np.mean([r["success"] for r, k in zip(rows, third) if k == b])), 2)
                          for b in range(3)]
    share = lambda xs: round(float(np.mean(xs)), 2) if xs else None  # noqa: E731

    def hand_end(group):  # where the fingertip ended, relative to the target's centre
        ends = np.array([r["hand_minus_target_cm"] for r in group]).reshape(-1, 3)
        if not len(ends):
            return None
        beyond = ends[:, 0] > 2.0
        high = ~beyond & (ends[:, 2] > 1.5)
        return {"median_cm": np.round(np.median(ends, axis=0), 1).tolist(), "beyond": share(list(beyond)),
                "high": share(list(high)), "elsewhere": share(list(~beyond & ~high))}

    short = [r for r in failed if why(r) == "target moved < 5 cm"]
    return {
        "episodes": len(rows), "successes": len(ok), "success_rate": round(len(ok) / len(rows), 3),
        "success_direction_cm": np.round(np.mean([r["direction_cm"] for r in ok], axis=0), 1).tolist() if ok else None,
        "successes_towards_robot": share([r["direction_cm"][0] < 0 for r in ok]),
        "successes_to_robots_left": share([r["direction_cm"][1] > 0 for r in ok]),
        "success_median_steps": float(np.median([r["steps"] for r in ok])) if ok else None,
        "successes_within_20_steps": share([r["steps"] <= 20 for r in ok]),
        "failures": dict(collections.Counter(why(r) for r in failed)),
        "hand_end_successes": hand_end(ok),
        "hand_end_short_failures": hand_end(short),
        "short_failures_moved_cm": {"median": float(np.median([r["target_moved_cm"] for r in short])) if short else None,
                                    "4_to_5": share([r["target_moved_cm"] >= 4.0 for r in short])},
        "short_failures_last_moved_step_median": float(np.median([r["target_last_moved_step"] for r in short]))
        if short else None,
        "short_failures_end_reward": {"median": float(np.median([r["end_reward"] for r in short])) if short else None,
                                      "positive": share([r["end_reward"] > 0 for r in short])},
        "failures_pinned": share([bool(r["pinned"]) for r in failed]),
        "successes_roll_pinned": share(["roll" in r["pinned"] for r in ok]),
        "success_by_shape": {sh: share([r["success"] for r in rows if r["target"] == sh]) for sh in SHAPES},
        "start_y_cm": [float(starts[:, 1].min()), float(starts[:, 1].max())],
        "success_by_third_of_start": by_third,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", metavar="RUN", help="finished run folders (each gets the same episodes)")
    p.add_argument("--action", default="push", choices=ACTIONS)
    p.add_argument("--slot", default="left", choices=SLOTS)
    p.add_argument("-n", type=int, default=12, help="greedy episodes per run")
    p.add_argument("--seed", type=int, default=11, help="draws the scenes and initial postures (the same for every run)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="one JSON object per episode instead of a table")
    out.add_argument("--summary", action="store_true", help="only the pooled figures of all the runs, as one JSON object")
    p.add_argument("--plot", metavar="PNG", default=None,
                   help="also draw the pooled episodes: displacement by outcome, fingertip paths from above and the side")
    args = p.parse_args(argv)
    if args.n < 1:
        print(f"error: -n must be at least 1, got {args.n}", file=sys.stderr)
        return 2
    try:
        runs = [load_run(r) for r in args.runs]
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    scenes = all_scenes()
    a, s = ACTIONS.index(args.action), SLOTS.index(args.slot)
    rows = []
    for run in runs:
        env = ICubTableEnv(run.config.env)
        rng = np.random.default_rng(args.seed)
        rows += [trace(env, run.model.agent, a, s, scenes[int(rng.integers(len(scenes)))], int(rng.integers(2**31)))
                 for _ in range(args.n)]
    if args.plot:
        plot(rows, args.plot, f"{args.action} {args.slot}: {len(rows)} greedy episodes of {len(runs)} run(s), "
                              f"success {np.mean([r['success'] for r in rows]):.2f}")
    if args.summary:
        print(json.dumps(summarise(rows)))
        return 0
    for r in rows:
        if args.json:
            print(json.dumps({k: v for k, v in r.items() if k != "hand_path_cm"}))
        else:
            print(f"{'ok  ' if r['success'] else 'FAIL'} {r['target']:8s} steps {r['steps']:2d}  contact@{r['first_contact']!s:4s}"
                  f" moved {r['target_moved_cm']:5.1f} cm towards ({r['direction_cm'][0]:+.1f}, {r['direction_cm'][1]:+.1f})"
                  f"  others {r['others_moved_cm']:4.1f}{'  fell' if r['fell'] else ''}"
                  f"  hand-target ({', '.join(f'{v:+.1f}' for v in r['hand_minus_target_cm'])})"
                  f"  start ({', '.join(f'{v:.0f}' for v in r['hand_start_cm'])})"
                  f"{'  pinned: ' + ','.join(r['pinned']) if r['pinned'] else ''}")
    if not args.json:
        print(f"success {np.mean([r['success'] for r in rows]):.2f} over {len(rows)} episodes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
