"""How a command in a stream fares by what came before it: knocks in its first steps, success.

For each trained run folder, greedy chains of 5 commands (as ``actionwords train``'s evaluation gives
them: random commands on one scene, the arm kept, the objects tidied) are run again, and each command
is filed under the action before it ("start" for a chain's first).  A command has an *early knock*
when some object has moved more than 1 cm (planar) within the first 10 steps of its window.  Each
command's success is also split by where the hand starts (*low*: the fingertip less than 8 cm above
the table) and by whether its target starts out of its slot (more than 1 cm from it: the tidying
leaves an object where it lies when the arm is in the way of its slot).

    python benchmarks/stream_starts.py runs/sweep10-stream-today/seed{0,1,2,3,4} \
        --json docs/results/stream-starts.json --png docs/img/stream_starts.png

Prints one table (markdown).  Evaluation episodes are seeded by ``--seed`` only.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter

import numpy as np

from actionwords.experiment.runs import load_run
from actionwords.stream import run_chains
from actionwords.world.env import ICubTableEnv

EARLY_STEPS = 10
MOVED = 0.01
LOW_START = 0.08  # m above the table


CHAIN_LENGTH = 5


def chain_plan(rng: np.random.Generator, chains: int, n_scenes: int, n_actions: int = 3, n_slots: int = 3):
    """The commands (action, slot, scene index), drawn from ``rng`` as ``stream.run_chains`` reads them: a
    chain's scene, then each command's action and slot, ``run_chains`` drawing its reset seed in between."""
    for _ in range(chains):
        si = int(rng.integers(n_scenes))
        for _ in range(CHAIN_LENGTH):
            yield int(rng.integers(n_actions)), int(rng.integers(n_slots)), si


def measure(run_dirs: list[str], chains: int, seed: int) -> dict:
    counts: Counter = Counter()
    actions: tuple[str, ...] | None = None
    end_height: dict[str, list[float]] = {}
    for run_dir in run_dirs:
        run = load_run(run_dir)
        config = run.model.config
        vocab = config.vocabulary
        if actions is None:
            actions = vocab.actions
            end_height = {a: [] for a in actions}
        elif vocab.actions != actions:
            raise ValueError(f"{run_dir!r} has the verbs {', '.join(vocab.actions)}, the runs before it "
                             f"{', '.join(actions)}: pool runs of one world only")
        env = ICubTableEnv(config.env, vocab=vocab)
        scenes = config.scenes()
        rng = np.random.default_rng(seed)
        knocks: set[int] = set()  # the commands (index in the plan) with an early knock
        height: dict[int, float] = {}  # each command's fingertip height above the table after its last step
        off_slot: set[int] = set()  # the commands whose target started more than MOVED from its slot

        def on_step(i, t, obs, action, info):
            w = env.world
            if t == 0 and np.hypot(*(w.start_positions[env.goal.target][:2] - w.slot_xy[env.slot])) > MOVED:
                off_slot.add(i)
            if t < EARLY_STEPS and i not in knocks and env.snapshot().displacement.max() > MOVED:
                knocks.add(i)
            height[i] = float(w.hand_position()[2] - w.table_height)

        plan = chain_plan(rng, chains, len(scenes), vocab.n_actions, vocab.n_slots)
        results = run_chains(env, run.model.agent, plan, CHAIN_LENGTH, scenes, rng, config.protocol, on_step=on_step)
        env.close()
        for i, res in enumerate(results):
            before = "start" if res["position"] == 0 else actions[results[i - 1]["action"]]
            knocked = i in knocks
            end_height[actions[res["action"]]].append(height[i])
            counts[(before, "n")] += 1
            counts[(before, "early")] += knocked
            counts[(before, "start_contact")] += res["start_contact"]
            counts[(before, "success")] += res["success"]
            counts[(before, "success_early")] += res["success"] and knocked
            verb = actions[res["action"]]
            start = "low" if res["start_hand"][2] - env.world.table_height < LOW_START else "high"
            counts[(verb, start, "n")] += 1
            counts[(verb, start, "success")] += res["success"]
            where = "off" if i in off_slot else "in"
            counts[("target", where, "n")] += 1
            counts[("target", where, "success")] += res["success"]
    rows = {}
    for before in ("start", *actions):
        n = counts[(before, "n")]
        if not n:
            continue
        early = counts[(before, "early")]
        rows[before] = {"commands": n, "early_knock": early / n, "start_contact": counts[(before, "start_contact")] / n,
                        "success": counts[(before, "success")] / n,
                        "success_given_early_knock": counts[(before, "success_early")] / early if early else None}
    by_start = {verb: {start: {"commands": counts[(verb, start, "n")],
                               "success": counts[(verb, start, "success")] / counts[(verb, start, "n")]}
                       for start in ("low", "high") if counts[(verb, start, "n")]} for verb in actions}
    target = {where: {"commands": counts[("target", where, "n")],
                      "success": counts[("target", where, "success")] / counts[("target", where, "n")]}
              for where in ("in", "off") if counts[("target", where, "n")]}
    return {"runs": run_dirs, "chains_per_run": chains, "seed": seed, "by_previous": rows,
            "by_start_height": by_start, "low_start_cm": 100 * LOW_START, "by_target_start": target,
            "end_height_cm_median": {a: 100 * float(np.median(h)) for a, h in end_height.items() if h}}


def table(result: dict) -> str:
    lines = ["| before the command | commands | early knock | arm in contact at the start | success | success after an early knock |",
             "|---|---|---|---|---|---|"]
    for before, r in result["by_previous"].items():
        after = "–" if r["success_given_early_knock"] is None else f"{r['success_given_early_knock']:.2f}"
        lines.append(f"| {'a chain start' if before == 'start' else before} | {r['commands']} | {r['early_knock']:.2f} | "
                     f"{r['start_contact']:.2f} | {r['success']:.2f} | {after} |")
    heights = ", ".join(f"{a} {h:.1f} cm" for a, h in result["end_height_cm_median"].items())
    lines += ["", f"Median fingertip height above the table at a window's end: {heights}.", "",
              f"| command | success, hand starting low (< {result['low_start_cm']:.0f} cm) | success, starting higher |",
              "|---|---|---|"]
    for verb, r in result["by_start_height"].items():
        cells = [f"{r[k]['success']:.2f} ({r[k]['commands']})" if k in r else "–" for k in ("low", "high")]
        lines.append(f"| {verb} | {cells[0]} | {cells[1]} |")
    t = result["by_target_start"]
    n = sum(v["commands"] for v in t.values())
    if "off" in t:
        lines += ["", f"Target out of its slot at the command's start: {t['off']['commands']} of {n} commands "
                      f"({t['off']['commands'] / n:.2f}); success {t['off']['success']:.2f} there, "
                      f"{t['in']['success']:.2f} with the target in its slot."]
    return "\n".join(lines)


def plot(result: dict, png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(result["by_previous"])
    rows = [result["by_previous"][k] for k in names]
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    ax.bar(x - 0.2, [r["early_knock"] for r in rows], 0.4, label=f"an object moved > 1 cm in the first {EARLY_STEPS} steps",
           color="#c0504d")
    ax.bar(x + 0.2, [r["success"] for r in rows], 0.4, label="success at the window's end", color="#4f81bd")
    ax.set_xticks(x, ["chain start" if k == "start" else f"after {k}" for k in names])
    ax.set_ylim(0, 1)
    ax.set_ylabel("share of commands")
    ax.set_title("Commands in a stream, by the command before", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", help="trained run folders")
    p.add_argument("--chains", type=int, default=36, help="chains of 5 commands per run")
    p.add_argument("--seed", type=int, default=5)
    p.add_argument("--json", help="write the result here")
    p.add_argument("--png", help="write the bar plot here")
    args = p.parse_args(argv)
    try:
        result = measure(args.runs, args.chains, args.seed)
    except ValueError as exc:
        print(f"stream_starts: error: {exc}", file=sys.stderr)
        return 2
    print(table(result))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    if args.png:
        plot(result, args.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
