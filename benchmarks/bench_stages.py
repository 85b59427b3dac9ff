"""Where a train's seconds and an env step's microseconds go, from ``actionwords bench --json --train`` runs, against
the speed targets (a train of 20 s, an env step at most 1.2 times its bare physics).

    python benchmarks/bench_stages.py benchmarks/results/bench-sleep-amd-epyc.json --out docs/img/bench_sleep_stages.png

Each FILE is one bench's JSON, or an object whose ``runs`` lists several (in the order they ran). Left: each run's
``train_seconds`` split into its stages (``stage_*_s``; what is left is the process's start and the writing of the
run folder), with the least a train of that much CPU could take on the cores it could use (``train_cpu_s`` over
them: every one busy from start to end, ``cpu_floor``) marked. Right: each run's env step split into the bare physics
of the same substeps and the rest (the env's Python, the rollout around the physics, the contact sensors), with the
step the overhead target allows (1.2 times the bare physics) marked.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from actionwords.plots import save_figure  # noqa: E402

STAGES = ("localizer", "action", "namer", "evaluation", "report")
COLORS = {"localizer": "#8da0cb", "action": "#fc8d62", "namer": "#66c2a5", "evaluation": "#e78ac3",
          "report": "#a6d854", "rest": "#cccccc"}
TRAIN_TARGET_S, RATIO_TARGET = 20.0, 1.2


NEEDED = ("train_seconds", "env_step_us", "mujoco_us_per_env_step", "env_overhead_ratio")


def read_runs(paths: list[Path]) -> list[dict]:
    runs = []
    for path in paths:
        doc = json.loads(path.read_text(encoding="utf-8"))
        found = doc.get("runs", [doc]) if isinstance(doc, dict) else None
        if not isinstance(found, list) or not all(isinstance(r, dict) for r in found):
            raise ValueError(f"{str(path)!r} is not a bench's JSON (an object, or one whose \"runs\" lists them)")
        for run in found:
            missing = [k for k in NEEDED if not isinstance(run.get(k), (int, float))]
            if missing:
                raise ValueError(f"{str(path)!r} holds a bench without --train figures (no {', '.join(missing)})")
            runs.append(run)
    if not runs:
        raise ValueError("no bench run given")
    return runs


def cpu_floor(run: dict) -> float | None:
    """The least wall time of a train of ``train_cpu_s`` on the cores it could use: ``machine.cpus``, but one with
    ``train_jobs`` 1 (one process) and at most ``train_jobs`` + 1 otherwise (the workers and the main process,
    which runs parts of the evaluation beside them); None without the figures."""
    cpu, cpus = run.get("train_cpu_s"), (run.get("machine") or {}).get("cpus")
    jobs = run.get("train_jobs", 1)
    if not isinstance(cpu, (int, float)) or not isinstance(cpus, int) or cpus < 1:
        return None
    usable = 1 if not isinstance(jobs, int) or jobs <= 1 else min(cpus, jobs + 1)
    return float(cpu) / usable


def label(i: int, run: dict) -> str:
    config = run.get("config") or "default"
    return f"{i + 1}: {Path(config).stem if config != 'default' else config}"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+", type=Path, metavar="FILE")
    p.add_argument("--out", type=Path, default=Path("bench_stages.png"))
    args = p.parse_args(argv)
    try:
        runs = read_runs(args.files)
    except (OSError, ValueError) as exc:
        print(f"bench_stages: error: {exc}", file=sys.stderr)
        return 2
    labels = [label(i, r) for i, r in enumerate(runs)]
    ys = range(len(runs))[::-1]
    height = 0.45 * len(runs) + 2.4
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, height), sharey=True)
    axes_height = height * (fig.subplotpars.top - fig.subplotpars.bottom)
    below = -0.6 / axes_height  # the legends' top, in axes units: 0.6 inch below each axes
    for y, run in zip(ys, runs):
        left = 0.0
        for stage in STAGES:
            s = run.get(f"stage_{stage}_s", 0.0)
            ax1.barh(y, s, left=left, color=COLORS[stage], edgecolor="white", label=stage if y == ys[0] else None)
            left += s
        rest = max(run["train_seconds"] - left, 0.0)
        ax1.barh(y, rest, left=left, color=COLORS["rest"], edgecolor="white",
                 label="start, folder" if y == ys[0] else None)
        ax1.text(run["train_seconds"] + 0.4, y, f"{run['train_seconds']:.1f} s", va="center", fontsize=8)
        floor = cpu_floor(run)
        if floor is not None:
            ax1.plot([floor] * 2, [y - 0.4, y + 0.4], color="k", lw=1.5,
                     label="CPU s / usable cores (the least)" if y == ys[0] else None)
        bare, step = run["mujoco_us_per_env_step"], run["env_step_us"]
        ax2.barh(y, bare, color="#555555", label="bare physics" if y == ys[0] else None)
        ax2.barh(y, step - bare, left=bare, color="#fdb462", label="the rest of the env step" if y == ys[0] else None)
        ax2.plot([RATIO_TARGET * bare] * 2, [y - 0.4, y + 0.4], color="k", lw=1.5,
                 label=f"{RATIO_TARGET} x bare (the target)" if y == ys[0] else None)
        ax2.text(step + 3, y, f"ratio {run['env_overhead_ratio']:.2f}", va="center", fontsize=8)
    ax1.axvline(TRAIN_TARGET_S, color="k", ls="--", lw=1, label=f"{TRAIN_TARGET_S:.0f} s (the target)")
    ax1.set_yticks(list(ys), labels)
    jobs = sorted({str(r.get("train_jobs", "?")) for r in runs})
    ax1.set_xlabel(f"seconds of a train (wall, --jobs {'/'.join(jobs)})")
    ax1.set_xlim(0, max(r["train_seconds"] for r in runs) * 1.18)
    ax1.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, below), ncol=3)
    ax2.set_xlabel("microseconds of an environment step")
    ax2.set_xlim(0, max(r["env_step_us"] for r in runs) * 1.3)
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, below), ncol=3)
    fig.suptitle("actionwords bench --json --train, runs in the order they ran", fontsize=10)
    save_figure(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
