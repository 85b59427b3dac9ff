"""How a learned touch fails: the fingertip at the target's top, step by step, against the scripted arm's.

Trains the probe's CACLA actor (``stream_probe.py``'s ``train_agent``, default config unless KEY=VALUE
overrides), then gives it and the scripted arm of ``stream_ceiling.py`` the same touch commands from the same
random workspace postures, and records at every step the touch sensor, the fingertip's horizontal distance
from the target's top (where the target stood when the command came) and how far the target has moved.
Prints, for each, the share of windows judged a success and the mean number of times the touch sensor
switched between 0 and 1 in the second half of the window (a hand that holds its touch switches 0 times);
with ``--png`` draws the traces.

    python benchmarks/touch_trace.py --seed 0 --png docs/img/touch_trace.png
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from stream_ceiling import ScriptedArm  # this folder
from stream_probe import parse_overrides, train_agent  # this folder

from actionwords.lexicon import all_scenes


def traces(env, agent, commands: list[tuple[int, int, int]], scenes) -> list[dict]:
    out = []
    for seed, slot, si in commands:
        env.reset(seed=seed, options={"action": "touch", "slot": slot, "scene": scenes[si]})
        top = env.world.object_top(env.world.shapes[env.goal.target])
        rows = []
        for _ in range(env.config.episode_steps):
            _, _, _, _, info = env.step(agent.act(env.observe()))
            off = env.world.hand_position() - top
            rows.append((info["touch"], float(np.hypot(off[0], off[1])), info["target_displacement"]))
        touch, lateral, moved = map(np.array, zip(*rows))
        half = len(touch) // 2
        out.append({"success": bool(env.judge().success), "touch": touch, "lateral": lateral, "moved": moved,
                    "switches": int(np.count_nonzero(np.diff(touch[half:])))})
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--commands", type=int, default=30, help="touch commands (default 30)")
    p.add_argument("--png", help="draw the traces of the first 6 commands here")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = p.parse_args(argv)
    overrides = parse_overrides(p, args.overrides)
    _, env, agent, _ = train_agent(args.seed, overrides)
    scenes = all_scenes()
    rng = np.random.default_rng(args.seed + 1000)
    commands = [(int(rng.integers(2**31)), k % env.vocab.n_slots, int(rng.integers(len(scenes))))
                for k in range(args.commands)]
    runs = {"learner": traces(env, agent, commands, scenes), "scripted": traces(env, ScriptedArm(env), commands,
                                                                                 scenes)}
    summary = {name: {"success": float(np.mean([r["success"] for r in rs])),
                      "touch_switches_second_half": float(np.mean([r["switches"] for r in rs])),
                      "target_moved_cm_at_end": float(np.mean([100 * r["moved"][-1] for r in rs]))}
               for name, rs in runs.items()}
    print(json.dumps({"seed": args.seed, "commands": args.commands, "over": overrides, **summary}))
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
        for col, (name, rs) in enumerate(runs.items()):
            for r in rs[:6]:
                steps = np.arange(1, len(r["touch"]) + 1)
                line, = axes[0, col].plot(steps, 100 * r["lateral"], lw=1)
                on = r["touch"] > 0
                axes[0, col].plot(steps[on], 100 * r["lateral"][on], ".", color=line.get_color(), ms=4)
                axes[1, col].plot(steps, 100 * r["moved"], lw=1, color=line.get_color())
            s = summary[name]
            axes[0, col].set_title(f"{name}: success {s['success']:.2f}, touch switches {s['touch_switches_second_half']:.1f}"
                                   " in steps 31-60", fontsize=9)
            axes[0, col].set_ylim(0, 10)
            axes[1, col].set_xlabel("step of the window")
        axes[0, 0].set_ylabel("fingertip from the top, horizontally (cm)\n(dots: touch sensor on)")
        axes[1, 0].set_ylabel("target moved (cm)")
        for ax in axes[1]:
            ax.axhline(2.0, color="grey", ls=":", lw=1)
        fig.suptitle(f"touch commands from the same postures, seed {args.seed} (benchmarks/touch_trace.py)", fontsize=10)
        fig.tight_layout()
        fig.savefig(args.png, dpi=100)
    return 0


if __name__ == "__main__":
    sys.exit(main())
