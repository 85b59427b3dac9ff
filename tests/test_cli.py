"""The ``actionwords`` command end to end, through the console script, and its handling of bad input."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from actionwords import cli
from actionwords.experiment import train
from actionwords.config import load_config
from helpers import aw, console

METRIC_KEYS = {
    "localizer": {"train_accuracy", "test_accuracy", "n_train", "n_test"},
    "action": {"success_rate", "by_action", "by_position", "episodes_trained", "eval_episodes"},
    "naming": {"sentence_accuracy", "verb_accuracy", "object_accuracy", "indecisive_rate", "verb_onset_step",
               "object_onset_step"},
}


@pytest.fixture(scope="module")
def quick_run(quick_run_output) -> Path:
    """The shared ``train --quick --seed 3`` (conftest), and what its console script printed."""
    out, proc = quick_run_output
    assert f"run folder: {out}" in proc.stdout
    assert proc.stdout.splitlines()[0] == cli.QUICK_NOTE  # a quick run says first that its numbers mean nothing
    assert "Traceback" not in proc.stderr
    return out


# ---------------------------------------------------------------------------- end to end


def test_train_writes_a_complete_run_folder(quick_run):
    names = {p.name for p in quick_run.iterdir()}
    assert {"COMPLETE", "config.json", "localizer.npz", "actor_critic.npz", "actor_critic_heldout.npz", "namer.npz",
            "namer_tanh.npz", "metrics.json", "learning_curve.json", "trajectories.npz", "namer_outputs.npz",
            "report.html", "plots", "run.json"} <= names
    assert not [n for n in names if n.endswith(".tmp")]
    metrics = json.loads((quick_run / "metrics.json").read_text())
    assert metrics["seed"] == 3
    for section, keys in METRIC_KEYS.items():
        assert keys <= set(metrics[section]), section
    assert set(metrics["action"]["by_action"]) == {"point", "touch", "push"}
    assert set(metrics["action"]["by_position"]) == {"left", "middle", "right"}
    # the command stream (the default): judged at the end of each window, chains, starts from rest
    assert metrics["protocol"] == {"name": "stream", "judged": "window_end", "window_steps": 60, "chain_length": 5,
                                   "start": "workspace"}
    assert metrics["chains"]["length"] == 5 and len(metrics["chains"]["by_position"]) == 5
    assert set(metrics["action"]["from_rest"]) >= {"success_rate", "by_action"}
    assert "push_toward_robot_rate" in metrics["action"] and "switch_latency_steps" in metrics["naming"]
    assert metrics["localizer"]["n_train"] == 144 and metrics["localizer"]["n_test"] == 72
    assert "NaN" not in (quick_run / "metrics.json").read_text()
    assert {"heldout", "switch"} <= set(metrics["generalisation"])
    assert set(metrics["naming_comparison"]) == {"linear", "tanh"}
    config = load_config(quick_run / "config.json")  # the resolved config loads back
    assert config.seed == 3 and config.experiment.quick


def test_same_seed_gives_byte_identical_metrics(quick_run, tmp_path):
    again = train.train_run(load_config(seed=3, quick_budget=True), tmp_path / "again", progress=False)
    assert (again / "metrics.json").read_bytes() == (quick_run / "metrics.json").read_bytes()


def test_act_json(quick_run):
    proc = aw("act", quick_run, "push red", "--scene", "red ball, green block, blue cylinder", "--json")
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    assert {"command", "scene", "success", "steps", "sentence", "trace"} <= set(res)
    assert res["command"] == "push red" and res["scene"] == "red ball, green block, blue cylinder"
    assert isinstance(res["success"], bool) and res["steps"] == len(res["trace"]) > 0
    step = res["trace"][-1]
    assert {"verb", "verb_value", "object", "object_value"} <= set(step)
    assert res["sentence"] == f"{step['verb']} {step['object']}"


def test_act_text_says_the_words_and_the_verdict(quick_run):
    proc = aw("act", quick_run, "touch ball", "--seed", 5, "--verbose")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[-1].startswith(("SUCCESS", "FAILED"))
    assert any(line.startswith("sentence: ") for line in lines)
    steps = [line for line in lines if line.strip()[:1].isdigit()]
    limit = load_config(quick_run / "config.json").env.episode_steps
    assert len(steps) == limit  # the stream: every command gets its whole window, judged at its end
    assert all(" cm " in line for line in steps)  # the hand's distance to the goal at every step
    if lines[-1].startswith("FAILED"):  # the reason, after the command
        assert lines[-1].startswith('FAILED: "touch ball": ') and len(lines[-1]) > len('FAILED: "touch ball": ')
    quiet = aw("act", quick_run, "touch ball", "--seed", 5)
    assert quiet.returncode == 0 and not [line for line in quiet.stdout.splitlines() if line.strip()[:1].isdigit()]
    assert quiet.stdout.splitlines()[-1] == lines[-1]


def test_act_chain_json_keeps_the_first_command_at_the_top(quick_run, main):
    proc = main("act", quick_run, "push red", "--then", "touch ball", "--then", "point green", "--scene",
                "red ball, green block, blue cylinder", "--json")
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    cmds = res["commands"]
    assert [c["command"] for c in cmds] == ["push red", "touch ball", "point green"]
    for c in cmds:
        assert {"command", "success", "reason", "steps", "sentence", "trace"} <= set(c)
        assert isinstance(c["success"], bool) and c["steps"] == len(c["trace"]) == 60
        assert (c["reason"] == "") == c["success"]
        assert c["sentence"] == f"{c['trace'][-1]['verb']} {c['trace'][-1]['object']}"
        assert {"hand_to_goal", "contacts", "touch"} <= set(c["trace"][0])
    # the namer runs through the whole chain: one time line over the three windows
    assert [s["t"] for c in cmds for s in c["trace"]] == list(range(180))
    assert [c["start_step"] for c in cmds] == [0, 60, 120]
    for key in ("command", "success", "reason", "steps", "sentence", "trace"):
        assert res[key] == cmds[0][key], key
    assert res["scene"] == "red ball, green block, blue cylinder"
    assert cmds[1]["target_slot"] == "left" and cmds[2]["target_slot"] == "middle"


def test_act_switch_at_changes_the_command_in_mid_window(quick_run, main):
    proc = main("act", quick_run, "push red", "--then", "touch ball", "--switch-at", 12, "--seed", 2, "--json")
    assert proc.returncode == 0, proc.stderr
    first, second = json.loads(proc.stdout)["commands"]
    assert first["success"] is None and first["steps"] == 12 and first["replaced_at"] == 12
    assert "changed to \"touch ball\" at step 12" in first["reason"]
    assert isinstance(second["success"], bool) and second["steps"] == 60 and second["start_step"] == 12
    assert [s["t"] for s in first["trace"] + second["trace"]] == list(range(72))
    text = main("act", quick_run, "push red", "--then", "touch ball", "--switch-at", 12, "--seed", 2)
    lines = text.stdout.splitlines()
    assert 'CHANGED: "push red" was replaced by "touch ball" at step 12 (not judged)' in lines
    assert lines[-1].startswith(("SUCCESS: \"touch ball\"", "FAILED: \"touch ball\": "))


def test_act_refuses_a_switch_it_cannot_make(quick_run, tmp_path, main):
    assert "needs a --then" in main("act", quick_run, "push red", "--switch-at", 5).stderr
    for bad in (0, 60, "x"):
        proc = main("act", quick_run, "push red", "--then", "touch ball", "--switch-at", bad)
        assert_one_line_error(proc)
        assert f"argument --switch-at: invalid value '{bad}': " in proc.stderr
    assert_one_line_error(main("act", quick_run, "push red", "--then", "jump ball"))
    first_success = tmp_path / "fs"
    shutil.copytree(quick_run, first_success)
    config = json.loads((first_success / "config.json").read_text())
    config["protocol"]["name"] = "first_success"
    (first_success / "config.json").write_text(json.dumps(config))
    proc = main("act", first_success, "push red", "--then", "touch ball")
    assert_one_line_error(proc)
    assert "first-success protocol" in proc.stderr


def test_evaluate_json_reproduces_metrics_with_any_number_of_jobs(quick_run):
    for jobs in ("1", "2"):
        proc = aw("evaluate", quick_run, "--json", "--jobs", jobs)
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout) == json.loads((quick_run / "metrics.json").read_text())
    proc = aw("evaluate", quick_run, "--seed", 9)
    assert proc.returncode == 0 and "localizer" in proc.stdout and "(seed 9)" in proc.stdout


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.src: list[str] = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.src.append(dict(attrs)["src"])


def test_report_rebuilds_from_files_alone(quick_run, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(quick_run, copy)
    shutil.rmtree(copy / "plots")
    (copy / "report.html").unlink()
    for weights in copy.glob("*.npz"):  # no network is needed to draw a report
        if weights.name not in ("trajectories.npz", "namer_outputs.npz"):
            weights.unlink()
    proc = aw("report", copy)
    assert proc.returncode == 0, proc.stderr
    parser = _Images()
    parser.feed((copy / "report.html").read_text())
    assert len(parser.src) >= 8
    for src in parser.src:
        assert not Path(src).is_absolute()
        assert (copy / src).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", src


# ---------------------------------------------------------------------------- bad input


def test_greedy_traces_reads_a_run_and_reports_each_episode(quick_run):
    """benchmarks/greedy_traces.py, the tool behind docs/action.md's traces, on a finished run."""
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "greedy_traces.py"
    proc = subprocess.run([sys.executable, str(script), str(quick_run), "--action", "push", "--slot", "left",
                           "-n", "2", "--json"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(rows) == 2
    for r in rows:
        assert 1 <= r["steps"] <= 60 and isinstance(r["success"], bool)
        if r["success"]:  # push's success (docs/action.md), to the 0.1 cm the trace rounds to
            assert r["target_moved_cm"] >= 4.95 and r["others_moved_cm"] <= 2.05 and not r["fell"]
        else:
            assert r["target_moved_cm"] < 5.05 or r["others_moved_cm"] > 1.95 or r["fell"]
        assert len(r["hand_minus_target_cm"]) == 3 and set(r["pinned"]) <= {"pitch", "roll", "yaw", "elbow"}
        # the last step's reward is the sum of its terms (the success bonus included), and the target's last
        # move comes no later than the last step
        assert abs(r["end_reward"] - sum(r["end_terms"].values())) <= 0.01 and "distance" in r["end_terms"]
        assert 0 <= r["target_last_moved_step"] <= r["steps"]
        if r["target_moved_cm"] > 0.15:  # it ended more than a millimetre from its start, so it moved at some step
            assert r["target_last_moved_step"] > 0
        elif r["target_last_moved_step"] == 0:
            assert r["target_moved_cm"] <= 0.1
        assert "hand_path_cm" not in r
    # --summary pools the runs (here the same run twice: the same episodes twice) into the quoted figures
    png = quick_run.parent / "push_left_traces.png"
    proc = subprocess.run([sys.executable, str(script), str(quick_run), str(quick_run), "--action", "push",
                           "--slot", "left", "-n", "2", "--summary", "--plot", str(png)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and not list(quick_run.parent.glob(".push_left_traces*"))
    summary = json.loads(proc.stdout)
    short = [r for r in rows if not r["success"] and not r["fell"] and r["others_moved_cm"] <= 2.0
             and r["target_moved_cm"] < 5.0]
    if short:  # the same episodes twice: the same medians
        assert summary["short_failures_moved_cm"]["median"] == float(np.median([r["target_moved_cm"] for r in short]))
        assert summary["short_failures_end_reward"]["median"] == float(np.median([r["end_reward"] for r in short]))
    else:
        assert summary["short_failures_moved_cm"]["median"] is None
    ok = sum(r["success"] for r in rows)
    assert summary["episodes"] == 4 and summary["successes"] == 2 * ok
    assert sum(summary["failures"].values()) == 4 - 2 * ok
    for key, group in (("hand_end_successes", [r for r in rows if r["success"]]),
                       ("hand_end_short_failures", [r for r in rows if not r["success"] and not r["fell"]
                                                    and r["others_moved_cm"] <= 2.0 and r["target_moved_cm"] < 5.0])):
        where = summary[key]
        if not group:
            assert where is None
            continue
        assert abs(where["beyond"] + where["high"] + where["elsewhere"] - 1.0) <= 0.015
        ends = np.array([r["hand_minus_target_cm"] for r in group])
        beyond, high = ends[:, 0] > 2.0, (ends[:, 0] <= 2.0) & (ends[:, 2] > 1.5)
        # the same episodes twice: the same shares and the same median
        assert abs(where["beyond"] - beyond.mean()) <= 0.005 and abs(where["high"] - high.mean()) <= 0.005
        assert np.allclose(where["median_cm"], np.round(np.median(ends, axis=0), 1), atol=0.051)
    for bad in ([str(quick_run / "nope")], [str(quick_run), "-n", "0"]):
        proc = subprocess.run([sys.executable, str(script), *bad], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and proc.stderr.startswith("error:"), bad


def assert_one_line_error(proc: subprocess.CompletedProcess) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("actionwords: error: "), proc.stderr
    assert "Traceback" not in proc.stderr


class InProcess:
    """``cli.main`` in this process (no interpreter start-up): returncode and stderr like a subprocess."""

    def __init__(self, capsys):
        self.capsys = capsys

    def __call__(self, *args) -> subprocess.CompletedProcess:
        self.capsys.readouterr()
        code = cli.main([str(a) for a in args])
        out, err = self.capsys.readouterr()
        return subprocess.CompletedProcess(args, code, out, err)


@pytest.fixture
def main(capsys) -> InProcess:
    return InProcess(capsys)


def files_under(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*")}


@pytest.mark.parametrize("command, scene", [
    ("jump red", None),
    ("push purple", None),
    ("push the red", None),
    ("push", None),
    ("push red", "red ball, red block, blue cylinder"),
    ("push red", "red ball, green block"),
    ("push red", "red ball, green cube, blue cylinder"),
])
def test_act_bad_words(quick_run, tmp_path, main, command, scene):
    before = files_under(quick_run)
    video = tmp_path / "v.gif"
    args = ["act", quick_run, command, "--video", video] + (["--scene", scene] if scene else [])
    assert_one_line_error(main(*args))
    assert files_under(quick_run) == before and list(tmp_path.iterdir()) == []


def test_bad_input_through_the_console_script(quick_run, tmp_path):
    assert_one_line_error(aw("act", quick_run, "jump red", "--video", tmp_path / "v.mp4", cwd=tmp_path))
    assert_one_line_error(aw("act", tmp_path / "nope", "push red", cwd=tmp_path))
    assert list(tmp_path.iterdir()) == []


def test_missing_and_corrupt_run_folders(quick_run, tmp_path, main):
    aw = main  # the same checks in-process: fast
    assert_one_line_error(aw("act", tmp_path / "nope", "push red"))
    assert_one_line_error(aw("evaluate", tmp_path / "nope"))
    assert_one_line_error(aw("report", tmp_path / "nope"))
    unfinished = tmp_path / "unfinished"
    shutil.copytree(quick_run, unfinished)
    (unfinished / "COMPLETE").unlink()
    for sub in (["act", unfinished, "push red"], ["evaluate", unfinished], ["report", unfinished]):
        assert_one_line_error(aw(*sub))
    corrupt = tmp_path / "corrupt"
    shutil.copytree(quick_run, corrupt)
    (corrupt / "actor_critic.npz").write_bytes(b"not a zip file")
    assert_one_line_error(aw("act", corrupt, "push red"))
    assert_one_line_error(aw("evaluate", corrupt, "--json"))
    bad_config = tmp_path / "badconfig"
    shutil.copytree(quick_run, bad_config)
    (bad_config / "config.json").write_text("{ truncated")
    assert_one_line_error(aw("act", bad_config, "push red"))
    (bad_config / "config.json").write_text(json.dumps({"cacla": {"gamma": 7}}))
    assert_one_line_error(aw("evaluate", bad_config))
    bad_metrics = tmp_path / "badmetrics"
    shutil.copytree(quick_run, bad_metrics)
    (bad_metrics / "metrics.json").write_text("[1, 2")
    assert_one_line_error(aw("report", bad_metrics))


@pytest.mark.parametrize("text, suffix", [
    ('[cacla]\ngama = 0.9\n', ".toml"),
    ('[cacla]\ngamma = 1.5\n', ".toml"),
    ('{"experiment": {"eval_episodes_per_combo": 0}}', ".json"),
    ('[cacla\n', ".toml"),
])
def test_train_bad_config_writes_nothing(tmp_path, main, text, suffix):
    cfg = tmp_path / f"c{suffix}"
    cfg.write_text(text)
    proc = main("train", "--quick", "--config", cfg, "--out", tmp_path / "runs" / "x")
    assert_one_line_error(proc)
    assert sorted(p.name for p in tmp_path.iterdir()) == [cfg.name]


def test_bad_command_lines_are_one_line_errors(tmp_path, main, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert_one_line_error(main("train", "--seed", "minus"))
    assert_one_line_error(main("fly"))
    assert_one_line_error(main("sweep", "--seeds", 0))
    assert_one_line_error(main("act"))
    assert list(tmp_path.iterdir()) == []


def test_main_interrupted_returns_130_and_leaves_no_folder(tmp_path, monkeypatch, capsys):
    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(train, "train_actor", interrupt)  # --jobs 1: the actor trains in this process
    assert cli.main(["train", "--quick", "--no-progress", "--jobs", "1", "--out", str(tmp_path / "run")]) == 130
    assert list(tmp_path.iterdir()) == []  # the claim on --out is given back too
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "actionwords: interrupted"
    # --no-progress: one line per stage that finished before the interruption, none for the one it cut
    assert [line.split(":")[0] for line in err[:-1]] == ["render scenes", "train localizer"]


def test_ctrl_c_inside_a_ctypes_call_is_an_interruption_too(tmp_path, monkeypatch, capsys):
    """Ctrl-C while rendering reaches Python inside PyOpenGL's EGL call, which ctypes reports as an ArgumentError
    naming the KeyboardInterrupt; any other ArgumentError is a bug and is raised."""
    import ctypes

    def interrupt_in_ctypes(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise ctypes.ArgumentError("argument 1: KeyboardInterrupt: ") from None

    monkeypatch.setattr(train, "train_actor", interrupt_in_ctypes)
    assert cli.main(["train", "--quick", "--no-progress", "--jobs", "1", "--out", str(tmp_path / "run")]) == 130
    assert list(tmp_path.iterdir()) == []
    assert capsys.readouterr().err.strip().splitlines()[-1] == "actionwords: interrupted"

    def wrong_argument(*args, **kwargs):
        raise ctypes.ArgumentError("argument 1: TypeError: wrong type")

    monkeypatch.setattr(train, "train_actor", wrong_argument)
    with pytest.raises(ctypes.ArgumentError):
        cli.main(["train", "--quick", "--no-progress", "--jobs", "1", "--out", str(tmp_path / "run2")])


def test_a_worker_that_dies_is_one_line_and_exit_1_and_leaves_no_folder(tmp_path, monkeypatch, capsys):
    from concurrent.futures.process import BrokenProcessPool

    def die(*args, **kwargs):  # what train_run sees when a worker of --jobs 2 is killed
        raise BrokenProcessPool("A process in the process pool was terminated abruptly")

    monkeypatch.setattr(train, "train_actor", die)
    assert cli.main(["train", "--quick", "--no-progress", "--jobs", "1", "--out", str(tmp_path / "run")]) == 1
    assert list(tmp_path.iterdir()) == []
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == ("actionwords: error: a worker process died (A process in the process pool was terminated "
                       "abruptly); rerun with --jobs 1 to see where")


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_during_train_leaves_nothing_that_looks_finished(tmp_path):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    # a shell that starts its jobs in the background makes them ignore SIGINT, and a child inherits
    # that; restore the default so the child's Python installs its KeyboardInterrupt handler
    proc = subprocess.Popen(console() + ["train", "--quick", "--out", str(tmp_path / "run")], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 60
    while time.time() < deadline and not [p for p in tmp_path.iterdir() if ".partial-" in p.name]:
        time.sleep(0.05)
    time.sleep(0.5)  # well inside training
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()[-1000:]
    assert b"Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux's /proc)."""
    kids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(entry))
    return kids


def _running(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("whom", ["parent", "group"])
def test_ctrl_c_while_workers_train_ends_them_and_leaves_nothing(tmp_path, whom):
    """--jobs 2, interrupted while its worker processes train the actors: Ctrl-C to the train alone, or (as a
    terminal sends it) to its whole process group."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen(console() + ["train", "--quick", "--no-progress", "--jobs", "2", "--out",
                                         str(tmp_path / "run")], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    err = ""
    while "train localizer" not in err and proc.poll() is None:
        err += proc.stderr.readline()
    time.sleep(0.3)  # the actors are training in the workers
    workers = _children(proc.pid)
    assert len(workers) >= 2, err
    if whom == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=60)
    err += rest
    assert proc.returncode == 130, err[-1000:]
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "actionwords: interrupted"
    deadline = time.time() + 10
    while time.time() < deadline and any(_running(p) for p in workers):
        time.sleep(0.1)
    assert not any(_running(p) for p in workers)
    assert list(tmp_path.iterdir()) == []


def test_sweep_reuses_a_finished_seed_only_with_the_same_configuration(tmp_path, quick_run):
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    shutil.copytree(quick_run, sweep / "seed3")
    same = aw("sweep", "--seeds", 1, "--first-seed", 3, "--quick", "--out", sweep)
    assert same.returncode == 0, same.stderr[-2000:]
    summary = json.loads((sweep / "summary.json").read_text())
    assert "--first-seed 3" in summary["command"]
    other = tmp_path / "g.toml"
    other.write_text("[cacla]\ngamma = 0.8\n")
    proc = aw("sweep", "--seeds", 1, "--first-seed", 3, "--quick", "--out", sweep, "--config", other)
    assert_one_line_error(proc)
    assert "another configuration" in proc.stderr


# ---------------------------------------------------------------------------- --out, wording, progress


def test_a_second_train_into_the_same_out_fails_at_once(tmp_path):
    """Two trains started together into one --out: one claims it before training, the other fails at once."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    out = tmp_path / "run"
    procs = [subprocess.Popen(console() + ["train", "--quick", "--no-progress", "--out", str(out)], cwd=tmp_path,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
             for _ in range(2)]
    try:
        deadline = time.time() + 60
        while time.time() < deadline and all(p.poll() is None for p in procs):
            time.sleep(0.05)
        done = [p for p in procs if p.poll() is not None]
        assert len(done) == 1, "neither train ended"
        loser, winner = done[0], next(p for p in procs if p is not done[0])
        _, err = loser.communicate()
        assert winner.poll() is None  # the other is still training: the loser did not wait for it
        assert loser.returncode == 2, err
        assert err.count("\n") == 1 and err.startswith("actionwords: error: ")
        assert "is being written by another train (process " in err and str(out) in err
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)  # a train cleans up its partial folder and its claim
            p.communicate(timeout=60)
    assert list(tmp_path.iterdir()) == []


def test_train_out_that_is_a_file_or_claimed_by_a_dead_process(tmp_path, main, monkeypatch):
    target = tmp_path / "notes.txt"
    target.write_text("mine")
    proc = main("train", "--quick", "--out", target)
    assert_one_line_error(proc)
    assert "is an existing file, not a folder" in proc.stderr and "folder that" not in proc.stderr
    assert target.read_text() == "mine"
    full = tmp_path / "full"
    full.mkdir()
    (full / "x").write_text("")
    assert "already exists and is not empty" in main("train", "--quick", "--out", full).stderr
    # a claim left by a process that no longer runs is taken over
    from actionwords.fileio import claim_path, release_claim

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / ".run.lock").write_text(dead.stdout)
    marker = claim_path(tmp_path / "run")
    assert marker == tmp_path / ".run.lock" and marker.read_text().strip() == str(os.getpid())
    with pytest.raises(FileExistsError, match=f"process {os.getpid()}"):
        claim_path(tmp_path / "run")
    release_claim(marker)
    assert not marker.exists()


def test_bad_option_values_read_alike(main, tmp_path, monkeypatch):
    """One wording for one kind of error: a bad value of any option."""
    monkeypatch.chdir(tmp_path)
    messages = {}
    for args in (["train", "--seed", "abc"], ["train", "--seed", "-1"], ["train", "--seed", str(2**32)],
                 ["evaluate", "x", "--seed", "1.5"], ["sweep", "--seeds", "0"], ["sweep", "--seeds", "1", "--jobs", "z"]):
        proc = main(*args)
        assert_one_line_error(proc)
        messages[tuple(args)] = proc.stderr.strip()
    for (*_, option, value), msg in messages.items():
        assert msg.startswith(f"actionwords: error: argument {option}: invalid value '{value}': "), msg
        assert " is needed (see 'actionwords " in msg, msg
    # --seed abc, --seed -1 and --seed 2**32: the same message but for the value
    assert len({messages[("train", "--seed", v)].replace(f"'{v}'", "'V'") for v in ("abc", "-1", str(2**32))}) == 1
    assert list(tmp_path.iterdir()) == []


def test_evaluate_no_progress_prints_one_line_per_stage(quick_run, main):
    proc = main("evaluate", quick_run, "--no-progress")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines and all(" of " in line and " s" in line for line in lines)
    assert lines[0].startswith("render scenes: 36 of 36 in ")
    assert "\r" not in proc.stderr  # no bar
    out = proc.stdout.splitlines()
    assert out[0].startswith("evaluation of ") and out[1] == cli.QUICK_NOTE
