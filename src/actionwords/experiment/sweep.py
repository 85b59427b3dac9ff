"""Many seeds: train them in parallel (``jobs`` at a time) and summarise their metrics.

Each seed is a child ``actionwords train`` with one BLAS thread, logging to
``seed<N>.log``; a finished seed is reused only if it was trained with the
sweep's configuration, so a sweep that was stopped goes on where it was.
``summary.json`` and ``summary.md`` hold the mean, the standard deviation and
the 95% t interval of every headline metric.

Two backends run the children: ``local`` (a pool of processes on this machine)
and ``ray`` (one Ray task per seed, on a local Ray started for the sweep or on
a running cluster given by ``address``).  A Ray task runs the very command the
local pool runs, so a seed's ``metrics.json`` is the same on both (on the same
machine and packages).  Where the worker sees the sweep folder (this machine,
or a shared file system) the child writes its run folder there; elsewhere it
trains into a temporary folder and the task sends the folder back, packed.
"""

from __future__ import annotations

import io
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path
from typing import Any

from actionwords.analysis.stats import headline, summarize_runs, summary_markdown
from actionwords.config import load_config
from actionwords.experiment.folder import COMPLETE
from actionwords.fileio import write_text
from actionwords.jsonio import dumps, read_json
from actionwords.progress import Progress

BACKENDS = ("local", "ray")
#: the children's thread settings: one BLAS thread each (jobs run side by side)
CHILD_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: the driver's settings a Ray task passes on to its child (rendering must be the same everywhere)
FORWARDED_ENV = ("MUJOCO_GL", "PYOPENGL_PLATFORM")
#: the file by which a Ray task tells that it sees the sweep folder (holds a token of this sweep)
SWEEP_TOKEN = ".sweep-token"


class SweepFailed(Exception):
    """Some seeds of a sweep did not finish (the summary of the others is written)."""


def sweep(n_seeds: int, jobs: int | None = None, out_dir: str | os.PathLike | None = None, quick: bool = False,
          config_file: str | os.PathLike | None = None, first_seed: int = 0, progress: bool = True,
          backend: str = "local", address: str | None = None) -> Path:
    """Train seeds ``first_seed .. first_seed + n_seeds - 1``, ``jobs`` at a time; write ``summary.md`` and
    ``summary.json``.  Returns the sweep folder.

    ``backend="ray"`` runs each seed as a Ray task: on a running cluster at ``address`` (``jobs``, if given,
    caps the seeds in flight; by default the cluster's CPUs decide), else on a local Ray with ``jobs`` CPUs.
    """
    if n_seeds < 1:
        raise ValueError("--seeds must be >= 1")
    if jobs is not None and jobs < 1:
        raise ValueError("--jobs must be >= 1")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    if address is not None and backend != "ray":
        raise ValueError("--address needs --backend ray")
    if backend == "ray":
        ray = _import_ray()  # before anything is written
    vocab = load_config(config_file).vocabulary  # refuse a bad config before starting anything
    out = Path(out_dir) if out_dir is not None else Path("runs") / f"sweep-{time.strftime('%Y%m%d-%H%M%S')}"
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(first_seed, first_seed + n_seeds))
    for s in seeds:  # a finished seed is reused only if it was trained with this sweep's configuration
        run_dir = out / f"seed{s}"
        if (run_dir / COMPLETE).is_file():
            wanted = json.loads(json.dumps(load_config(config_file, seed=s, quick_budget=quick).to_dict()))
            if _trained_with(run_dir / "config.json") != wanted:
                raise ValueError(f"{run_dir} was trained with another configuration than this sweep's; "
                                 "use a new --out folder")
    prog = Progress(progress)
    shown_jobs = jobs if jobs is not None else "all" if address is not None else 1
    bar = prog.bar(len(seeds), f"sweep ({shown_jobs} at a time{', Ray' if backend == 'ray' else ''})")
    try:
        todo = []
        for s in seeds:
            if (out / f"seed{s}" / COMPLETE).is_file():  # done by an earlier sweep with this configuration
                bar.update(1)
            else:
                _clear_seed(out, s)
                todo.append(s)
        if backend == "ray":
            failed = _run_ray(ray, out, todo, jobs, quick, config_file, address, bar)
        else:
            failed = _run_local(out, todo, jobs or 1, quick, config_file, bar)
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
    summary = summarize_runs(metrics_list, done, keys=headline(vocab.actions, vocab.slots))
    summary["failed"] = sorted(failed)
    command = "actionwords sweep --seeds {}{}{}{}{}{}".format(
        n_seeds, f" --first-seed {first_seed}" if first_seed else "", f" --jobs {jobs}" if jobs not in (None, 1) else "",
        " --quick" if quick else "", f" --config {config_file}" if config_file else "",
        " --backend ray" if backend == "ray" else "")
    summary["command"] = command
    if done:  # what the seeds were trained with: the commit and the resolved config (the same for all, less the seed)
        run = read_json(out / f"seed{done[0]}" / "run.json", "run info")
        config = read_json(out / f"seed{done[0]}" / "config.json", "run config")
        summary["commit"] = run.get("git_commit") if isinstance(run, dict) else None
        summary["config"] = {k: v for k, v in config.items() if k != "seed"} if isinstance(config, dict) else None
    write_text(out / "summary.json", dumps(summary))
    write_text(out / "summary.md", summary_markdown(summary, command))
    if failed:
        raise SweepFailed(f"seeds {', '.join(map(str, sorted(failed)))} failed (see {out}/seed<N>.log); "
                           f"summary of the others in {out}/summary.md")
    return out


def train_command(seed: int, run_dir: str | os.PathLike, quick: bool, config_file: str | os.PathLike | None,
                  python: str | None = None) -> list[str]:
    """The child ``actionwords train`` of one seed (the same on both backends), in one process: the sweep
    runs its seeds side by side already."""
    cmd = [python or sys.executable, "-m", "actionwords", "train", "--seed", str(seed), "--out", str(run_dir),
           "--no-progress", "--jobs", "1"]
    if quick:
        cmd.append("--quick")
    if config_file is not None:
        cmd += ["--config", str(config_file)]
    return cmd


def _clear_seed(out: Path, seed: int) -> None:
    """Remove what an unfinished earlier try of ``seed`` left: its folder and partial folders."""
    run_dir = out / f"seed{seed}"
    if run_dir.exists():
        shutil.rmtree(run_dir)
    for stale in out.glob(f"seed{seed}.partial-*"):  # left by a killed child
        shutil.rmtree(stale, ignore_errors=True)


# --------------------------------------------------------------------------- local processes
def _run_local(out: Path, seeds: list[int], jobs: int, quick: bool, config_file, bar) -> list[int]:
    """Run the seeds' children ``jobs`` at a time on this machine; returns the seeds that failed."""
    env = dict(os.environ, **CHILD_THREADS)
    pending = list(seeds)
    running: dict[int, tuple[subprocess.Popen, Any]] = {}
    failed: list[int] = []
    try:
        while pending or running:
            while pending and len(running) < jobs:
                s = pending.pop(0)
                log = open(out / f"seed{s}.log", "w", encoding="utf-8")
                running[s] = (subprocess.Popen(train_command(s, out / f"seed{s}", quick, config_file), stdout=log,
                                               stderr=subprocess.STDOUT, env=env), log)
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
    return failed


# --------------------------------------------------------------------------- Ray
def _import_ray():
    try:
        import ray
    except ImportError:
        raise ValueError("--backend ray needs Ray: pip install 'actionwords[ray]' (or pip install ray)") from None
    return ray


def _run_ray(ray, out: Path, seeds: list[int], jobs: int | None, quick: bool, config_file, address: str | None,
             bar) -> list[int]:
    """One Ray task per seed, at most ``jobs`` in flight (all, on a cluster without ``jobs``); returns the
    seeds that failed.  Results are written as they come, so a stopped sweep keeps its finished seeds."""
    started = False
    if not ray.is_initialized():
        if address is not None:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=jobs or 1, include_dashboard=False, log_to_driver=False)
        started = True
    out = out.resolve()
    token = secrets.token_hex(8)
    write_text(out / SWEEP_TOKEN, token)
    config = None
    if config_file is not None:
        config = (Path(config_file).name, Path(config_file).read_bytes())
    env = {k: os.environ[k] for k in FORWARDED_ENV if k in os.environ}
    task = ray.remote(num_cpus=1, max_retries=0)(run_seed)
    pending = list(seeds)
    limit = jobs if jobs is not None else (len(seeds) if address is not None else 1)
    running: dict[Any, int] = {}
    failed: list[int] = []
    try:
        while pending or running:
            while pending and len(running) < limit:
                s = pending.pop(0)
                running[task.remote(s, str(out), token, quick, config, env)] = s
            # a short timeout: a blocked ray.wait would hold Ctrl-C back until a seed finished
            ready, _ = ray.wait(list(running), num_returns=1, timeout=0.5)
            for ref in ready:
                s = running.pop(ref)
                try:
                    result = ray.get(ref)
                except Exception as exc:  # the task itself failed (its worker died, a node was lost)
                    write_text(out / f"seed{s}.log", f"the Ray task of seed {s} failed: {exc!r}\n")
                    failed.append(s)
                else:
                    if not _store(out, s, result):
                        failed.append(s)
                bar.update(1)
    except BaseException:
        for ref in running:
            ray.cancel(ref)  # the task gets KeyboardInterrupt and stops its child, which cleans up
        if running:
            ray.wait(list(running), num_returns=len(running), timeout=15)
        raise
    finally:
        (out / SWEEP_TOKEN).unlink(missing_ok=True)
        if started:
            ray.shutdown()
    return failed


def _store(out: Path, seed: int, result: dict) -> bool:
    """Write what a seed's task sent back (its log, its packed folder if any); True if it finished."""
    if result.get("log") is not None:
        write_text(out / f"seed{seed}.log", result["log"])
    if result["returncode"] != 0:
        return False
    if result.get("archive") is not None:
        unpack_run(result["archive"], out / f"seed{seed}", trained_on=result.get("host"))
    return (out / f"seed{seed}" / COMPLETE).is_file()


def _trained_with(path: Path) -> Any:
    """A finished seed's config as this version writes it (keys added since filled in as ``load_run`` does)."""
    from actionwords.experiment.runs import load_config_file

    try:
        return json.loads(json.dumps(load_config_file(path).to_dict()))
    except ValueError:
        return read_json(path, "config file")


def run_seed(seed: int, out: str, token: str, quick: bool, config: tuple[str, bytes] | None,
             env: dict[str, str]) -> dict:
    """A Ray task: train one seed in a child ``actionwords train``, as the local pool does.

    Where this worker sees the sweep folder (its token file holds ``token``), the child writes
    ``<out>/seed<N>`` and ``<out>/seed<N>.log`` itself; elsewhere it trains in a temporary folder, and the
    folder comes back packed (``archive``) with the log.  ``config``: the config file's name and bytes.
    """
    shared = sees_sweep_folder(out, token)
    with tempfile.TemporaryDirectory(prefix=f"actionwords-seed{seed}-") as tmp:
        config_file = None
        if config is not None:
            config_file = Path(tmp) / config[0]
            config_file.write_bytes(config[1])
        run_dir = Path(out) / f"seed{seed}" if shared else Path(tmp) / f"seed{seed}"
        log_path = Path(out) / f"seed{seed}.log" if shared else Path(tmp) / f"seed{seed}.log"
        child_env = dict(os.environ, **env, **CHILD_THREADS)
        with open(log_path, "w", encoding="utf-8") as log:
            proc = subprocess.Popen(_dying_with_parent(train_command(seed, run_dir, quick, config_file)),
                                    stdout=log, stderr=subprocess.STDOUT, env=child_env)
            try:
                # poll rather than block in wait(): Ray's cancel raises KeyboardInterrupt here only
                # between Python instructions
                while proc.poll() is None:
                    time.sleep(0.2)
                returncode = proc.returncode
            except BaseException:  # cancelled: the child removes its partial folder on SIGINT
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                raise
        result: dict[str, Any] = {"returncode": returncode, "host": socket.gethostname(), "log": None,
                                  "archive": None}
        if not shared:
            result["log"] = log_path.read_text(encoding="utf-8", errors="replace")
            if returncode == 0:
                result["archive"] = pack_run(run_dir)
        return result


def sees_sweep_folder(out: str | os.PathLike, token: str) -> bool:
    """Whether the sweep folder ``out`` (with its token file holding ``token``) is visible here."""
    try:
        return (Path(out) / SWEEP_TOKEN).read_text(encoding="utf-8") == token
    except OSError:
        return False


def _dying_with_parent(cmd: list[str]) -> list[str]:
    """``cmd`` started so that Ctrl-C reaches it, and so that it gets SIGTERM (a train's Ctrl-C) if its
    parent dies first (Linux).

    A Ray worker blocks SIGINT, and a child would inherit that; and a worker can be killed without
    stopping its children.  The child's own Python unblocks SIGINT and SIGTERM and puts them back to
    their defaults, asks for SIGTERM on its parent's death, and then becomes ``cmd``.
    """
    boot = ("import os, signal, sys; parent = int(sys.argv[1]); "
            "signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM}); "
            "signal.signal(signal.SIGINT, signal.SIG_DFL); signal.signal(signal.SIGTERM, signal.SIG_DFL); "
            "sys.platform.startswith('linux') and __import__('ctypes').CDLL(None).prctl(1, int(signal.SIGTERM), 0, 0, 0); "
            "os.getppid() == parent or sys.exit(1); os.execv(sys.argv[2], sys.argv[2:])")
    return [cmd[0], "-c", boot, str(os.getpid())] + cmd


def pack_run(run_dir: str | os.PathLike) -> bytes:
    """A run folder as a gzipped tar, names relative to the folder."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        for path in sorted(Path(run_dir).rglob("*")):
            tar.add(path, arcname=str(path.relative_to(run_dir)), recursive=False)
    return buf.getvalue()


def unpack_run(archive: bytes, run_dir: str | os.PathLike, trained_on: str | None = None) -> Path:
    """Unpack ``pack_run``'s archive as ``run_dir``, atomically (a partial folder renamed at the end).

    ``run.json`` then names ``run_dir`` as the run's folder, and ``trained_on`` the machine that trained it.
    """
    run_dir = Path(run_dir)
    tmp = Path(tempfile.mkdtemp(prefix=f"{run_dir.name}.partial-", dir=run_dir.parent))
    try:
        with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
            for member in tar.getmembers():
                name = Path(member.name)
                if name.is_absolute() or ".." in name.parts or not (member.isfile() or member.isdir()):
                    raise ValueError(f"unexpected entry {member.name!r} in a packed run folder")
            tar.extractall(tmp, **({"filter": "data"} if hasattr(tarfile, "data_filter") else {}))
        info_path = tmp / "run.json"
        if info_path.is_file():
            info = json.loads(info_path.read_text(encoding="utf-8"))
            info["trained_in"] = info.get("run_dir")
            info["run_dir"] = str(run_dir)
            if trained_on is not None:
                info["trained_on"] = trained_on
            write_text(info_path, dumps(info))
        os.chmod(tmp, 0o777 & ~_umask())
        if run_dir.exists():
            shutil.rmtree(run_dir)
        os.rename(tmp, run_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return run_dir


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
