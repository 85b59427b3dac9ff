"""How the trained actors' stages end: reached, waited out, or still running when the window ends.

    python benchmarks/stage_endings.py runs/sweep10-staged --out docs/img/stage_endings.png \
        --json benchmarks/results/stage-endings.json

For each seed's trained actor (``actor_critic.npz`` of each ``seed*`` folder of a sweep of staged runs), the
greedy chains of the probe's evaluation (``benchmarks/stream_probe.py``: 36 chains of five commands with the
true target, streams drawn from the seed) are run again with every step watched. Each stage a command
passes through is counted by how it ended:

- **reached**: the fingertip came within ``stage_radius`` of the stage's point;
- **waited out**: ``stage_patience`` steps passed first;
- **open at the end**: the window ended in it.

For the stages that were waited out, the panel on the right shows where the fingertip was when the stage ended
(its distance to the stage's point) and whether the arm had stopped there: the largest joint change sent in
the stage's last three steps below 2% of the largest allowed (``--still``). A stage waited out with the arm
stopped is an actor whose greedy movement has a fixed point short of the sub-goal.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

import stream_probe  # noqa: E402

from actionwords import stream as S  # noqa: E402
from actionwords.experiment.runs import load_run  # noqa: E402
from actionwords.lexicon import all_scenes  # noqa: E402
from actionwords.plots import save_figure  # noqa: E402
from actionwords.seeding import component_rng  # noqa: E402
from actionwords.tasks.base import STAGE_KINDS  # noqa: E402
from actionwords.world.env import ICubTableEnv  # noqa: E402


class Watch:
    """Per command of a greedy stream: each stage's kind, how it ended, its steps, the fingertip's distance to its
    point at its end and whether the arm had stopped. Hooks ``env.set_command`` to see each command's stages as
    they are laid out, and is ``run_chains``'s per-step hook."""

    def __init__(self, env: ICubTableEnv, still: float):
        self.env, self.still = env, still
        self.stages: list[dict] = []
        given = env.set_command

        def set_command(*args, **kwargs):
            given(*args, **kwargs)
            self._begin()

        env.set_command = set_command

    def _begin(self) -> None:
        self._k = self.env.goal.stages.k  # the stage the command begins in (those already reached are skipped)
        self._steps, self._sent = 0, []
        self._verb = self.env.vocab.actions[self.env.action_index]

    def __call__(self, i: int, t: int, obs, action, info) -> None:
        stages = self.env.goal.stages
        self._steps += 1
        self._sent.append(float(np.max(np.abs(info["applied_action"]))))
        hand = self.env.world.hand_position()
        if stages.k != self._k:  # this step ended the stage (and any it reached at once after it)
            for j in range(self._k, stages.k):
                point = stages.points[j]
                reached = math.dist(hand, point) < stages.radius
                self._end(STAGE_KINDS[stages.kinds[j]], "reached" if reached else "waited", hand, point,
                          self._steps if j == self._k else 0)
            self._k, self._steps, self._sent = stages.k, 0, []
        if t == self.env.config.episode_steps - 1 and self._k < len(stages.points):  # the window's end
            self._end(STAGE_KINDS[stages.kinds[self._k]], "open", hand, stages.points[self._k], self._steps)

    def _end(self, kind: str, how: str, hand, point, steps: int) -> None:
        stopped = len(self._sent) >= 3 and max(self._sent[-3:]) < self.still
        self.stages.append({"verb": self._verb, "stage": kind, "end": how, "steps": steps,
                            "distance": float(math.dist(hand, point)), "stopped": bool(stopped)})


def watch_seed(run_dir: Path, still: float) -> tuple[list[dict], list[bool]]:
    """The stages of one run's greedy chains (``Watch``'s records, with the seed) and each command's success."""
    run = load_run(run_dir)
    cfg = run.config
    if not cfg.env.stages:
        raise ValueError(f"{str(run_dir)!r} was trained without staged goals (env.stages = false)")
    r = cfg.env.reward
    if r.stage_still or r.stage_rise_height:
        raise ValueError(f"{str(run_dir)!r} ends its stages otherwise than by the radius or the patience "
                         "(env.reward.stage_still, stage_rise_height): this count would call those waited out")
    env = ICubTableEnv(cfg.env, vocab=run.model.vocab)
    seed, pr, scenes = cfg.seed, cfg.protocol, all_scenes()
    plan = S.stream_plan(stream_probe.ALL_COMBOS, 20, component_rng(seed, "e1"), len(scenes), pr.chain_length)
    w = Watch(env, still)
    results = S.run_chains(env, run.model.agent, plan, pr.chain_length, scenes, component_rng(seed, "e2"), pr,
                           on_step=w)
    for rec in w.stages:
        rec["seed"] = seed
    return w.stages, [bool(r["success"]) for r in results]


def summarize(stages: list[dict]) -> dict:
    out = {}
    for verb in sorted({s["verb"] for s in stages}):
        for kind in STAGE_KINDS[:-1]:
            rows = [s for s in stages if s["verb"] == verb and s["stage"] == kind]
            if not rows:
                continue
            waited = [s for s in rows if s["end"] == "waited"]
            out[f"{verb} {kind}"] = {
                "n": len(rows), **{e: sum(s["end"] == e for s in rows) / len(rows) for e in ("reached", "waited", "open")},
                "waited_stopped": (sum(s["stopped"] for s in waited) / len(waited)) if waited else None,
                "waited_distance_median": float(np.median([s["distance"] for s in waited])) if waited else None,
                "reached_steps_median": float(np.median([s["steps"] for s in rows if s["end"] == "reached"]))
                if any(s["end"] == "reached" for s in rows) else None,
            }
    return out


def plot(summary: dict, stages: list[dict], out: Path, title: str) -> None:
    keys = list(summary)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.2))
    y = np.arange(len(keys))
    left = np.zeros(len(keys))
    for end, colour in (("reached", "#4c9a2a"), ("waited", "#d98c1f"), ("open", "#9a9a9a")):
        v = np.array([summary[k][end] for k in keys])
        ax.barh(y, v, left=left, color=colour, label={"reached": "reached", "waited": "waited out",
                                                       "open": "open at the window's end"}[end])
        left += v
    ax.set_yticks(y, [f"{k} (n={summary[k]['n']})" for k in keys])
    ax.invert_yaxis()
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of the stages")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("how each stage ended")
    for j, k in enumerate(keys):
        verb, kind = k.split()
        d = [100 * s["distance"] for s in stages if s["verb"] == verb and s["stage"] == kind and s["end"] == "waited"]
        stopped = [s["stopped"] for s in stages if s["verb"] == verb and s["stage"] == kind and s["end"] == "waited"]
        if d:
            jitter = np.random.default_rng(j).uniform(-0.25, 0.25, len(d))
            colours = ["#b03030" if st else "#3060b0" for st in stopped]
            bx.scatter(d, j + jitter, s=6, c=colours, alpha=0.5)
    far = sum(s["end"] == "waited" and s["distance"] > 0.4 for s in stages)
    bx.set_xlim(0, 40)
    bx.set_yticks(y, keys)
    bx.invert_yaxis()
    bx.set_xlabel("fingertip to the stage's point when it was waited out (cm)"
                  + (f"; {far} beyond 40 cm: a target left on the floor, the arm in its slot when the table was tidied"
                     if far else ""), fontsize=8 if far else None)
    bx.set_title("waited out: red, the arm had stopped; blue, still moving", fontsize=10)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, out)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("sweep", type=Path, help="a sweep folder of staged runs (seed*/)")
    p.add_argument("--out", type=Path, help="PNG of the stage endings")
    p.add_argument("--json", type=Path, help="write the summary and per-seed successes here")
    p.add_argument("--still", type=float, default=0.02,
                   help="the arm had stopped: every joint change sent in the stage's last 3 steps below this "
                        "share of the largest (default 0.02)")
    args = p.parse_args(argv)
    seeds = sorted(d for d in args.sweep.glob("seed*") if (d / "COMPLETE").exists())
    if not seeds:
        print(f"stage_endings: error: no finished seed*/ run under {str(args.sweep)!r}", file=sys.stderr)
        return 2
    stages, success = [], {}
    try:
        for d in seeds:
            rows, ok = watch_seed(d, args.still)
            stages += rows
            success[d.name] = sum(ok) / len(ok)
            print(f"{d.name}: {len(rows)} stages, chain success {success[d.name]:.3f}", file=sys.stderr)
    except ValueError as exc:
        print(f"stage_endings: error: {exc}", file=sys.stderr)
        return 2
    summary = summarize(stages)
    for k, v in summary.items():
        print(f"{k:14s} n={v['n']:4d} reached {v['reached']:.2f} waited {v['waited']:.2f} open {v['open']:.2f}"
              f"  waited: stopped {v['waited_stopped'] if v['waited_stopped'] is None else round(v['waited_stopped'], 2)}"
              f", median {v['waited_distance_median'] and round(100 * v['waited_distance_median'], 1)} cm off")
    if args.out:
        plot(summary, stages, args.out, f"stage endings of the greedy chains, {len(seeds)} seeds of {args.sweep}")
    if args.json:
        args.json.write_text(json.dumps({"sweep": str(args.sweep), "still": args.still, "seeds": success,
                                         "summary": summary}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
