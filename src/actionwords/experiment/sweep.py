"""Many seeds: train them in parallel processes (``jobs`` at a time) and summarise their metrics.

Each seed is a child ``actionwords train`` with one BLAS thread, logging to
``seed<N>.log``; a finished seed is reused only if it was trained with the
sweep's configuration.  ``summary.json`` and ``summary.md`` hold the mean, the
standard deviation and the 95% t interval of every headline metric.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from actionwords.analysis.stats import summarize_runs, summary_markdown
from actionwords.config import load_config
from actionwords.experiment.folder import COMPLETE
from actionwords.fileio import write_text
from actionwords.jsonio import dumps, read_json
from actionwords.progress import Progress


class SweepFailed(Exception):
    """Some seeds of a sweep did not finish (the summary of the others is written)."""


def sweep(n_seeds: int, jobs: int = 1, out_dir: str | os.PathLike | None = None, quick: bool = False,
          config_file: str | os.PathLike | None = None, first_seed: int = 0, progress: bool = True) -> Path:
    """Train seeds ``first_seed .. first_seed + n_seeds - 1`` in parallel processes, ``jobs`` at a time;
    write ``summary.md`` and ``summary.json``.  Returns the sweep folder."""
    if n_seeds < 1:
        raise ValueError("--seeds must be >= 1")
    if jobs < 1:
        raise ValueError("--jobs must be >= 1")
    if config_file is not None:
        load_config(config_file)  # refuse a bad config before starting anything
    out = Path(out_dir) if out_dir is not None else Path("runs") / f"sweep-{time.strftime('%Y%m%d-%H%M%S')}"
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(first_seed, first_seed + n_seeds))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    for s in seeds:  # a finished seed is reused only if it was trained with this sweep's configuration
        run_dir = out / f"seed{s}"
        if (run_dir / COMPLETE).is_file():
            wanted = json.loads(json.dumps(load_config(config_file, seed=s, quick_budget=quick).to_dict()))
            if read_json(run_dir / "config.json", "config file") != wanted:
                raise ValueError(f"{run_dir} was trained with another configuration than this sweep's; "
                                 "use a new --out folder")
    pending = list(seeds)
    running: dict[int, tuple[subprocess.Popen, Any]] = {}
    failed: list[int] = []
    prog = Progress(progress)
    bar = prog.bar(len(seeds), f"sweep ({jobs} at a time)")
    try:
        while pending or running:
            while pending and len(running) < jobs:
                s = pending.pop(0)
                run_dir = out / f"seed{s}"
                if (run_dir / COMPLETE).is_file():  # done by an earlier sweep with this configuration
                    bar.update(1)
                    continue
                if run_dir.exists():
                    shutil.rmtree(run_dir)
                for stale in out.glob(f"seed{s}.partial-*"):  # left by a killed child
                    shutil.rmtree(stale, ignore_errors=True)
                cmd = [sys.executable, "-m", "actionwords", "train", "--seed", str(s), "--out", str(run_dir),
                       "--no-progress"]
                if quick:
                    cmd.append("--quick")
                if config_file is not None:
                    cmd += ["--config", str(config_file)]
                log = open(out / f"seed{s}.log", "w", encoding="utf-8")
                running[s] = (subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env), log)
            time.sleep(0.2)
            for s, (proc, log) in list(running.items()):
                if proc.poll() is not None:
                    log.close()
                    if proc.returncode != 0:
                        failed.append(s)
                    del running[s]
                    bar.update(1)
    except BaseException:
        for proc, log in running.values():
            proc.send_signal(signal.SIGINT)  # a child cleans up its partial folder on Ctrl-C
        for proc, log in running.values():
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
            log.close()
        raise
    finally:
        bar.close()
    done, metrics_list = [], []
    for s in seeds:
        if s in failed:
            continue
        try:
            metrics_list.append(read_json(out / f"seed{s}" / "metrics.json", "metrics file"))
            done.append(s)
        except ValueError:
            failed.append(s)
    summary = summarize_runs(metrics_list, done)
    summary["failed"] = sorted(failed)
    command = "actionwords sweep --seeds {}{}{}{}{}".format(
        n_seeds, f" --first-seed {first_seed}" if first_seed else "", f" --jobs {jobs}" if jobs != 1 else "",
        " --quick" if quick else "", f" --config {config_file}" if config_file else "")
    summary["command"] = command
    write_text(out / "summary.json", dumps(summary))
    write_text(out / "summary.md", summary_markdown(summary, command))
    if failed:
        raise SweepFailed(f"seeds {', '.join(map(str, sorted(failed)))} failed (see {out}/seed<N>.log); "
                           f"summary of the others in {out}/summary.md")
    return out
