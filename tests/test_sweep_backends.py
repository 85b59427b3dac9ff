"""``actionwords sweep`` on its two backends: a local Ray gives each seed the local pool's metrics.json, and a
stopped sweep goes on where it was; the pieces that move a run folder between machines."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from actionwords.experiment import sweep as sweep_mod

ROOT = Path(__file__).resolve().parents[1]


def aw(*args, timeout=900) -> subprocess.CompletedProcess:
    script = Path(sys.executable).with_name("actionwords")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "actionwords"]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True, timeout=timeout, env=env)


def need_ray():
    """Ray is in the test extra: CI has it and must run these tests; elsewhere they skip without it."""
    try:
        import ray  # noqa: F401
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("ray is not installed, but it is part of the test extra (pip install -e '.[test]')")
        pytest.skip("ray is not installed (pip install 'actionwords[ray]')")


@pytest.fixture(scope="module")
def pool_sweep(tmp_path_factory) -> Path:
    """A two-seed quick sweep on the local process pool, one seed at a time."""
    out = tmp_path_factory.mktemp("pool") / "sweep"
    proc = aw("sweep", "--seeds", 2, "--quick", "--jobs", 1, "--out", out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


def metrics(folder: Path, seed: int) -> bytes:
    return (folder / f"seed{seed}" / "metrics.json").read_bytes()


def test_ray_sweep_gives_each_seed_the_pools_metrics_and_resumes(tmp_path, pool_sweep):
    need_ray()
    out = tmp_path / "ray"
    proc = aw("sweep", "--seeds", 2, "--quick", "--jobs", 2, "--backend", "ray", "--out", out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for s in (0, 1):
        assert metrics(out, s) == metrics(pool_sweep, s), f"seed {s}"
        assert json.loads((out / f"seed{s}" / "run.json").read_text())["run_dir"] == str((out / f"seed{s}").resolve())
    summary = json.loads((out / "summary.json").read_text())
    assert summary["command"] == "actionwords sweep --seeds 2 --jobs 2 --quick --backend ray"
    pool_summary = json.loads((pool_sweep / "summary.json").read_text())
    assert {k: v for k, v in summary.items() if k != "command"} == {k: v for k, v in pool_summary.items()
                                                                    if k != "command"}
    assert not (out / sweep_mod.SWEEP_TOKEN).exists()

    # stopped half-way: seed 1 lost, a partial folder of its killed child left behind
    import shutil

    shutil.rmtree(out / "seed1")
    (out / "seed1.partial-abc123").mkdir()
    seed0 = [(p, p.stat().st_mtime_ns) for p in (out / "seed0" / "COMPLETE", out / "seed0.log")]
    proc = aw("sweep", "--seeds", 2, "--quick", "--jobs", 2, "--backend", "ray", "--out", out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert [(p, p.stat().st_mtime_ns) for p, _ in seed0] == seed0  # seed 0 reused, not trained again
    assert metrics(out, 1) == metrics(pool_sweep, 1)
    assert not list(out.glob("*.partial-*"))


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_stops_a_ray_sweep_and_its_trains_leaving_nothing_half_written(tmp_path):
    need_ray()
    out = tmp_path / "ray"
    script = Path(sys.executable).with_name("actionwords")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "actionwords"]
    proc = subprocess.Popen(cmd + ["sweep", "--seeds", "2", "--quick", "--jobs", "2", "--backend", "ray", "--out",
                                   str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=dict(os.environ, OPENBLAS_NUM_THREADS="1"),
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while time.time() < deadline and len(list(out.glob("seed*.partial-*"))) < 2:
        time.sleep(0.1)
    time.sleep(1.0)  # well inside training
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode()[-2000:]
    assert sorted(p.name for p in out.iterdir()) == ["seed0.log", "seed1.log"]
    for s in (0, 1):
        assert "actionwords: interrupted" in (out / f"seed{s}.log").read_text()


def test_sweep_refuses_an_address_without_ray_and_an_unknown_backend(tmp_path):
    proc = aw("sweep", "--seeds", 1, "--quick", "--address", "auto", "--out", tmp_path / "s")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "--backend ray" in proc.stderr
    proc = aw("sweep", "--seeds", 1, "--backend", "dask", "--out", tmp_path / "s")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert not (tmp_path / "s").exists()


def test_a_packed_run_folder_unpacks_as_the_same_folder(tmp_path, pool_sweep):
    src = pool_sweep / "seed0"
    archive = sweep_mod.pack_run(src)
    dst = sweep_mod.unpack_run(archive, tmp_path / "seed0", trained_on="node-7")
    files = sorted(p.relative_to(src) for p in src.rglob("*"))
    assert sorted(p.relative_to(dst) for p in dst.rglob("*")) == files
    for rel in files:
        if (src / rel).is_file() and rel.name != "run.json":
            assert (src / rel).read_bytes() == (dst / rel).read_bytes(), rel
    info, before = (json.loads((d / "run.json").read_text()) for d in (dst, src))
    assert info["run_dir"] == str(dst) and info["trained_in"] == before["run_dir"] and info["trained_on"] == "node-7"
    assert {k: v for k, v in info.items() if k not in ("run_dir", "trained_in", "trained_on")} == \
        {k: v for k, v in before.items() if k != "run_dir"}
    assert not list(tmp_path.glob("*.partial-*"))


def test_an_archive_reaching_outside_its_folder_is_refused(tmp_path):
    import io
    import tarfile

    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        data = b"x"
        member = tarfile.TarInfo("../escape.txt")
        member.size = len(data)
        tar.addfile(member, io.BytesIO(data))
    with pytest.raises(ValueError, match="unexpected entry"):
        sweep_mod.unpack_run(buf.getvalue(), tmp_path / "seed0")
    assert list(tmp_path.iterdir()) == []


def test_a_task_sees_the_sweep_folder_only_by_its_token(tmp_path):
    (tmp_path / sweep_mod.SWEEP_TOKEN).write_text("abc")
    assert sweep_mod.sees_sweep_folder(tmp_path, "abc")
    assert not sweep_mod.sees_sweep_folder(tmp_path, "abd")
    assert not sweep_mod.sees_sweep_folder(tmp_path / "elsewhere", "abc")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_tasks_child_stops_when_the_task_dies(tmp_path):
    """A Ray worker killed outright must not leave its train running: the child gets SIGTERM."""
    pid_file = tmp_path / "child.pid"
    child = [sys.executable, "-c", f"import os, time; open({str(pid_file)!r}, 'w').write(str(os.getpid())); "
                                   "time.sleep(60)"]
    parent = subprocess.Popen([sys.executable, "-c", "import subprocess, sys, time; "
                               "from actionwords.experiment.sweep import _dying_with_parent; "
                               f"subprocess.Popen(_dying_with_parent({child!r})); time.sleep(60)"])
    try:
        deadline = time.time() + 30
        while not (pid_file.exists() and pid_file.read_text()) and time.time() < deadline:
            time.sleep(0.05)
        pid = int(pid_file.read_text())
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        deadline = time.time() + 10
        while time.time() < deadline:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            if Path(f"/proc/{pid}/stat").exists() and Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z":
                break  # gone, waiting for its reaper
            time.sleep(0.05)
        else:
            os.kill(pid, signal.SIGKILL)
            pytest.fail("the child outlived its parent")
    finally:
        if parent.poll() is None:
            parent.kill()


def test_the_dying_with_parent_start_runs_the_command_as_given():
    proc = subprocess.run(sweep_mod._dying_with_parent([sys.executable, "-c", "import sys; print(sys.argv[1:])",
                                                        "a", "b c"]), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == "['a', 'b c']"


def test_a_sweep_summary_names_its_commit_and_resolved_config(pool_sweep):
    summary = json.loads((pool_sweep / "summary.json").read_text())
    config = json.loads((pool_sweep / "seed0" / "config.json").read_text())
    assert summary["config"] == {k: v for k, v in config.items() if k != "seed"}
    assert summary["config"]["experiment"]["quick"] is True and "seed" not in summary["config"]
    assert summary["commit"] == json.loads((pool_sweep / "seed0" / "run.json").read_text())["git_commit"]
    assert "(the resolved config is in summary.json)" in (pool_sweep / "summary.md").read_text()
