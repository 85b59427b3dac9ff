"""Config loading, the run folder's atomicity, re-evaluation and the sweep's statistics (fast)."""

from __future__ import annotations

import json
import math
import multiprocessing
import operator
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from actionwords import config as C
from actionwords.analysis import stats
from actionwords.experiment import commands, train
from actionwords.experiment.act import act
from actionwords.experiment import jobs as jobs_mod
from actionwords.experiment.folder import COMPLETE
from actionwords.experiment.jobs import Jobs, resolve
from actionwords.experiment.runs import load_run
from actionwords.jsonio import dumps
from actionwords.lexicon import Scene, all_commands, all_scenes
from actionwords.progress import Progress
from actionwords.verb_split import ActorPerVerb, CriticPerVerb, VerbHeads


# ---------------------------------------------------------------------------- config


def test_defaults_are_valid_and_round_trip_through_json():
    cfg = C.Config().validate()
    assert cfg.experiment.target_source == "localizer"
    again = C.from_dict(json.loads(cfg.to_json()))
    assert again == cfg


def test_toml_sets_nested_sections(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('seed = 7\n[cacla]\ngamma = 0.95\n[env.reward]\nw_distance = 2\n'
                 '[experiment]\ntarget_source = "truth"\nheldout_pairs = ["push left"]\n')
    cfg = C.load_config(f)
    assert cfg.seed == 7 and cfg.cacla.gamma == 0.95 and cfg.env.reward.w_distance == 2.0
    assert cfg.experiment.target_source == "truth" and cfg.experiment.heldout_pair_indices() == [(2, 0)]
    # what the file leaves out keeps the default
    assert cfg.localizer.epochs == C.LocalizerConfig().epochs


def _unpin_governor_and_budget(cfg, budget: bool = True):
    """Undo the pins of a config measured before the speed governor (and, with ``budget``, before 400 commands per
    slot) became the default, checking that they hold the values it was measured with."""
    assert cfg.env.max_hand_step == 0.0  # the arm at full speed, as measured
    cfg.env.max_hand_step = C.Config().env.max_hand_step
    if budget:
        assert cfg.cacla.episodes_per_slot == 200  # the paper's budget, as measured
        cfg.cacla.episodes_per_slot = C.Config().cacla.episodes_per_slot


@pytest.mark.parametrize("episodes", [400, 800])
def test_the_shipped_budget_configs_load_and_change_only_the_budget_and_the_pinned_touch_goal(episodes):
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "configs" / f"budget{episodes}.toml"
    cfg = C.load_config(path)
    assert cfg.cacla.episodes_per_slot == episodes
    assert cfg.env.reward.touch_clearance == -0.01  # the touch goal the curve was measured with, pinned
    assert cfg.env.reward.push_lift == 0.0  # and the push goal that stays low
    _unpin_governor_and_budget(cfg, budget=False)
    cfg.cacla.episodes_per_slot = C.Config().cacla.episodes_per_slot
    cfg.env.reward.touch_clearance = C.Config().env.reward.touch_clearance
    cfg.env.reward.push_lift = C.Config().env.reward.push_lift
    assert cfg.to_json() == C.Config().to_json()  # nothing else differs from the defaults


@pytest.mark.parametrize("episodes", [100, 200, 800])
def test_the_governor_budget_configs_change_only_the_budget_of_todays_default(episodes):
    from pathlib import Path

    cfg = C.load_config(Path(__file__).resolve().parents[1] / "configs" / f"governor_budget{episodes}.toml")
    assert cfg.cacla.episodes_per_slot == episodes != C.Config().cacla.episodes_per_slot
    cfg.cacla.episodes_per_slot = C.Config().cacla.episodes_per_slot
    assert cfg.to_json() == C.Config().to_json()  # its pinned settings are today's defaults


@pytest.mark.parametrize("episodes", [100, 400, 800])
def test_the_stream_budget_configs_change_only_the_budget_of_the_lifting_push(episodes):
    from pathlib import Path

    cfg = C.load_config(Path(__file__).resolve().parents[1] / "configs" / f"stream_budget{episodes}.toml")
    assert cfg.cacla.episodes_per_slot == episodes
    _unpin_governor_and_budget(cfg, budget=False)
    cfg.cacla.episodes_per_slot = C.Config().cacla.episodes_per_slot
    assert cfg.to_json() == C.Config().to_json()  # its other pinned settings are today's defaults


def test_the_shipped_localizer_config_changes_only_the_image_and_the_rate():
    import dataclasses
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "configs" / "localizer_unstretched.toml"
    cfg = C.load_config(path)
    assert cfg.vision.normalize == "none" and cfg.localizer.learning_rate == 2.0
    default = C.Config()
    assert (default.vision.normalize, default.localizer.learning_rate) == ("max", 0.5)
    cfg.vision = dataclasses.replace(cfg.vision, normalize=default.vision.normalize)
    cfg.localizer.learning_rate = default.localizer.learning_rate
    _unpin_governor_and_budget(cfg)
    assert cfg.to_json() == default.to_json()  # nothing else differs from the defaults


def test_the_shipped_action_base_config_changes_only_the_action_base():
    import dataclasses
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "configs" / "action_base_target.toml"
    cfg = C.load_config(path)
    default = C.Config()
    assert cfg.env.action_base == "target" and default.env.action_base == "position"
    cfg.env = dataclasses.replace(cfg.env, action_base=default.env.action_base)
    _unpin_governor_and_budget(cfg)
    assert cfg.to_json() == default.to_json()  # nothing else differs from the defaults


def test_json_file_and_seed_override(tmp_path):
    f = tmp_path / "c.json"
    f.write_text(json.dumps({"localizer": {"epochs": 12}, "namer": {"activation": "tanh"}}))
    cfg = C.load_config(f, seed=5)
    assert cfg.localizer.epochs == 12 and cfg.namer.activation == "tanh" and cfg.seed == 5


def test_quick_budget_overrides():
    q = C.load_config(None, quick_budget=True)
    assert q.experiment.quick and q.localizer.epochs == C.QUICK_OVERRIDES["localizer.epochs"]
    assert q.cacla.episodes_per_slot == C.QUICK_OVERRIDES["cacla.episodes_per_slot"]


@pytest.mark.parametrize("values, key", [
    ({"cacla": {"gamma": 1.5}}, "cacla.gamma"),
    ({"cacla": {"gama": 0.9}}, "cacla.gama"),
    ({"env": {"reward": {"w_distance": -1}}}, "env.reward.w_distance"),
    ({"env": {"reward": {"bogus": 1}}}, "env.reward.bogus"),
    ({"env": {"episode_steps": 0}}, "env.episode_steps"),
    ({"env": {"episode_steps": 101}}, "env.episode_steps"),  # the stream's window is at most 100 steps
    ({"env": {"observe_stage_time": True, "stages": False}}, "env.observe_stage_time"),
    ({"localizer": {"epochs": 0}}, "localizer.epochs"),
    ({"namer": {"units": 0}}, "namer.units"),
    ({"vision": {"blur": 2}}, "vision.blur"),
    ({"experiment": {"target_source": "oracle"}}, "experiment.target_source"),
    ({"experiment": {"train_goal": "nearest"}}, "experiment.train_goal"),
    ({"experiment": {"heldout_pairs": ["jump left"]}}, "experiment.heldout_pairs"),
    ({"cacla": {"gamma": "high"}}, "cacla.gamma"),
    ({"cacla": {"episodes_per_slot": 2.5}}, "cacla.episodes_per_slot"),
    ({"experiment": {"heldout": "yes"}}, "experiment.heldout"),
    ({"env": {"init_low_deg": [1, 2]}}, "env.init_low_deg"),
    ({"seed": -1}, "seed"),
    ({"colour": 1}, "colour"),
    ({"cacla": 3}, "cacla"),
    ({"nosuch": {"a": 1}}, "nosuch"),
    ({"nosuch.key": 1}, "nosuch.key"),
])
def test_bad_values_name_the_dotted_key(values, key):
    with pytest.raises(ValueError) as err:
        C.from_dict(values)
    assert key in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("overrides, key", [
    ({"nosuch.key": 1}, "nosuch.key"),
    ({"nosuch": {"a": 1}}, "nosuch"),
    ({"env.nosuch.x": 1}, "env.nosuch.x"),
    ({"env.reward.bogus": 1}, "env.reward.bogus"),
    ({"seed.x": 1}, "seed.x"),
])
def test_unknown_override_keys_are_one_line_errors_naming_the_key(overrides, key):
    with pytest.raises(ValueError) as err:
        C.with_overrides(C.Config(), overrides)
    assert str(err.value).startswith(f"unknown config key {key} (")
    assert "\n" not in str(err.value)


def test_bad_files(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        C.load_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[cacla\ngamma = ")
    with pytest.raises(ValueError, match="not valid TOML"):
        C.load_config(bad)
    yaml = tmp_path / "c.yaml"
    yaml.write_text("seed: 1\n")
    with pytest.raises(ValueError, match=".toml or .json"):
        C.load_config(yaml)


# ---------------------------------------------------------------------------- pieces


def test_report_and_statistics_import_neither_the_world_nor_the_learners():
    """The report reads run folders only; a fresh interpreter, so that other tests' imports do not hide one."""
    code = ("import sys, actionwords.report, actionwords.analysis.stats; "
            "loaded = [m for m in ('mujoco', 'actionwords.world.env', 'actionwords.cacla', 'actionwords.config') "
            "if m in sys.modules]; "
            "assert not loaded, loaded")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


def test_jsonable_removes_nan():
    out = dumps({"a": float("nan"), "b": [np.float64(1.5), np.inf], "c": np.int64(3), "d": np.bool_(True)})
    assert json.loads(out) == {"a": None, "b": [1.5, None], "c": 3, "d": True}


def test_mean_ci_uses_the_t_distribution():
    s = stats.mean_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    sd = math.sqrt(2.5)
    assert s["mean"] == 3.0 and s["std"] == pytest.approx(sd)
    assert s["ci95"][1] - 3.0 == pytest.approx(2.776 * sd / math.sqrt(5))
    assert stats.mean_ci([0.5])["ci95"] == [None, None]
    assert stats.mean_ci([None, None])["mean"] is None
    assert stats.t_quantile(30) == 2.042 and 1.96 < stats.t_quantile(100) < 1.99


def test_summary_table_has_every_headline_metric():
    runs = [{"localizer": {"test_accuracy": v}, "action": {"success_rate": v / 2}} for v in (0.9, 1.0)]
    summary = stats.summarize_runs(runs, [0, 1])
    assert set(summary["metrics"]) == set(stats.HEADLINE)
    assert summary["metrics"]["localizer.test_accuracy"]["mean"] == pytest.approx(0.95)
    assert summary["metrics"]["localizer.test_accuracy"]["paper"] == 0.95
    md = stats.summary_markdown(summary, "actionwords sweep --seeds 2")
    assert "| localizer.test_accuracy | 0.950 |" in md


def test_namer_plan_covers_every_command_and_words_match_slots():
    scenes = all_scenes()
    episodes, words = commands.namer_plan(36, np.random.default_rng(0), scenes)
    assert len(episodes) == 36
    assert sorted({(a, w) for (a, _, _), w in zip(episodes, words)}) == sorted(
        {(c.action_index, c.word) for c in all_commands()})
    for (a, s, si), w in zip(episodes, words):
        assert scenes[si].slot_of(w) == s


def test_command_words_gives_localizer_code_or_truth():
    scenes = all_scenes()[:2]
    codes = np.zeros((2, 6, 3))
    codes[:, :, 2] = 1.0  # a localizer that always answers "right"
    table = commands.LocalizerTable(scenes, codes, codes, np.zeros((2, 6, 50)))
    cw = commands.CommandWords(table, "localizer", np.random.default_rng(0))
    assert list(cw(scenes[0], 0, 0)) == [0, 0, 1]
    assert cw.words[0] in (scenes[0].colors[0], scenes[0].shapes[0]) and cw.correct == [False]
    truth = commands.CommandWords(table, "truth", planned=[scenes[1].shapes[1]])
    assert list(truth(scenes[1], 2, 1)) == [0, 1, 0]


# ---------------------------------------------------------------------------- runs


def tiny_config(seed: int = 1) -> C.Config:
    """Smaller than --quick: these tests check files, not learning."""
    return C.with_overrides(C.quick(C.Config()), {
        "seed": seed, "localizer.epochs": 3, "cacla.episodes_per_slot": 3, "experiment.eval_episodes_per_combo": 1,
        "experiment.namer_train_episodes": 18, "experiment.namer_test_episodes": 6})


@pytest.mark.parametrize("stage", ["train_actor", "measure"])
def test_interrupted_train_leaves_no_run_folder(tmp_path, monkeypatch, stage):
    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(train, stage, interrupt)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train.train_run(tiny_config(), out, progress=False)
    assert list(tmp_path.iterdir()) == []  # neither the run nor its .partial folder


def test_unfinished_folder_is_refused(tmp_path):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "config.json").write_text(C.Config().to_json())
    with pytest.raises(ValueError, match="not a finished run"):
        load_run(tmp_path / "run")
    with pytest.raises(ValueError, match="does not exist"):
        load_run(tmp_path / "nothing")


def test_existing_output_is_not_overwritten(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(ValueError, match="already exists"):
        train.train_run(tiny_config(), out, progress=False)
    assert (out / "keep.txt").read_text() == "mine" and len(list(tmp_path.iterdir())) == 1


def test_tiny_run_and_act(tmp_path):
    out = train.train_run(tiny_config(seed=2), tmp_path / "run", progress=False)
    assert (out / COMPLETE).is_file()
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]
    run = load_run(out)
    scene = "blue cylinder, red ball, green block"
    res = act(run, "push red", scene=scene, seed=4)
    assert res["scene"] == str(Scene.parse(scene)) and res["target_slot"] == "middle"
    assert len(res["trace"]) == res["steps"] <= run.config.env.episode_steps
    assert res["steps"] == run.config.env.episode_steps or res["success"]  # only a success ends it early
    assert res == act(run, "push red", scene=scene, seed=4)  # same seed, same episode
    video = act(run, "touch ball", seed=1, video=tmp_path / "ep.gif", video_size=(160, 120))["video"]
    assert video.endswith("ep.gif") and (tmp_path / "ep.gif").stat().st_size > 1000
    with pytest.raises(ValueError, match="ending in .mp4 or .gif"):
        act(run, "touch ball", video=tmp_path / "ep.avi")


@pytest.mark.parametrize("key, kind", [("per_verb", ActorPerVerb), ("critic_per_verb", CriticPerVerb),
                                       ("verb_heads", VerbHeads)])
def test_tiny_run_with_a_learner_split_by_verb(tmp_path, key, kind):
    """The run folder holds the learner the config asks for, which load_run gives back and act drives."""
    out = train.train_run(C.with_overrides(tiny_config(seed=3), {f"cacla.{key}": True}), tmp_path / "run",
                          progress=False)
    run = load_run(out)
    assert type(run.model.agent) is kind and type(run.model.agent_heldout) is kind
    res = act(run, "touch ball", scene="blue cylinder, red ball, green block", seed=4)
    assert len(res["trace"]) == res["steps"]


def test_curve_and_summary_record_the_attended_goal():
    curve = [{"episode": 0, "action": 0, "slot": 0, "scene": 1, "return": 1.0, "success": True, "final_distance": 0.01,
              "goal_slot": 2},
             {"episode": 1, "action": 1, "slot": 1, "scene": 2, "return": 0.0, "success": False, "final_distance": 0.1}]
    cols = train.curve_columns(curve, ["red", "ball"])
    assert cols["slot"] == [0, 1] and cols["goal_slot"] == [2, 1]
    assert stats.training_summary(curve)["episodes_goal_moved_to_attended_slot"] == 1


def test_train_goal_reaches_the_trainer(monkeypatch):
    seen = {}

    def fake_train(env, agent, plan, scenes, rng, target_code=None, progress=None, attend=False):
        seen["attend"] = attend
        return []

    monkeypatch.setattr(train, "train", fake_train)
    monkeypatch.setattr(train, "train_stream", lambda env, agent, plan, scenes, rng, protocol, **kw: fake_train(
        env, agent, plan, scenes, rng, **kw))
    for goal, attend in (("attended", True), ("word", False)):
        cfg = C.from_dict({"experiment": {"train_goal": goal}, "cacla": {"episodes_per_slot": 3}})
        train.train_actor(None, cfg, None, [None] * 36, Progress(False), "cacla")
        assert seen["attend"] is attend


def test_trajectory_legend_is_one_solid_entry_per_action_and_one_for_failures(monkeypatch, tmp_path):
    """The legend does not take its style from whichever episode of an action came first."""
    from actionwords import plots

    saved = {}
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: saved.setdefault("fig", fig))
    hand = np.zeros((3, 4, 3))
    hand[:, :, 0] = np.linspace(0.35, 0.25, 4)
    traj = {"hand": hand, "action": np.array([2, 2, 0]), "success": np.array([False, True, True]),
            "slot_xy": np.zeros((0, 2)), "table_height": np.array(0.55)}
    plots.plot_trajectories(traj, tmp_path / "t.png")
    legend = saved["fig"].axes[0].get_legend()
    entries = {t.get_text(): h.get_linestyle() for t, h in zip(legend.get_texts(), legend.legend_handles)}
    assert entries == {"point": "-", "push": "-", "failed": "--"}
    plots.plt.close(saved.pop("fig"))
    # a failed episode with no hand positions draws nothing, so it adds no "failed" entry
    hand[0] = np.nan
    plots.plot_trajectories(traj, tmp_path / "t.png")
    legend = saved["fig"].axes[0].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["point", "push"]
    plots.plt.close(saved["fig"])


# ---------------------------------------------------------------------------- --jobs: worker processes

RUN_FILES = ("metrics.json", "learning_curve.json", "localizer.npz", "actor_critic.npz", "actor_critic_heldout.npz",
             "namer.npz", "namer_tanh.npz", "trajectories.npz", "namer_outputs.npz")
FIRST_SUCCESS = Path(__file__).resolve().parents[1] / "configs" / "first_success.toml"


@pytest.mark.parametrize("protocol", ["stream", "first_success"])
def test_two_jobs_write_the_files_of_one(tmp_path, protocol):
    """The stages run side by side in worker processes compute the very bits they compute one after another."""
    config = tiny_config(seed=1)
    if protocol == "first_success":
        config = C.with_overrides(C.load_config(FIRST_SUCCESS, seed=1, quick_budget=True),
                                  {"localizer.epochs": 3, "cacla.episodes_per_slot": 3,
                                   "experiment.eval_episodes_per_combo": 1, "experiment.namer_train_episodes": 18,
                                   "experiment.namer_test_episodes": 6})
    assert config.experiment.heldout and config.experiment.switch
    one = train.train_run(config, tmp_path / "one", progress=False, jobs=1)
    two = train.train_run(config, tmp_path / "two", progress=False, jobs=2)
    for name in RUN_FILES:
        assert (one / name).read_bytes() == (two / name).read_bytes(), name
    assert json.loads((two / "timings.json").read_text())["jobs"] == 2
    assert not multiprocessing.active_children()  # the workers are gone


def test_interrupted_parallel_train_leaves_no_folder_and_no_workers(tmp_path, monkeypatch):
    seen = {}

    def interrupt(*args, **kwargs):  # here, while the workers train the actors
        seen["workers"] = multiprocessing.active_children()
        raise KeyboardInterrupt

    monkeypatch.setattr(train, "measure", interrupt)
    with pytest.raises(KeyboardInterrupt):
        train.train_run(tiny_config(), tmp_path / "run", progress=False, jobs=2)
    assert len(seen["workers"]) == 2
    assert not any(p.is_alive() for p in seen["workers"]) and not multiprocessing.active_children()
    assert list(tmp_path.iterdir()) == []


def test_jobs_graph_here_and_in_workers():
    for n in (1, 2):
        with Jobs(n) as pool:
            a = pool.submit(operator.add, 2, 3)
            b = pool.submit(operator.mul, a, 4)  # starts once a is done
            c = b.then(lambda v: v + 1)
            assert (resolve(c), b.result(), resolve(7)) == (21, 20, 7)
            if n == 1:
                with pytest.raises(ValueError, match="math domain error"):
                    pool.submit(math.sqrt, -1.0)  # here: the error comes at once, as without jobs
            else:
                bad = pool.submit(math.sqrt, -1.0)  # in a worker
                after = pool.submit(operator.neg, bad)
                with pytest.raises(ValueError, match="math domain error"):
                    after.result()  # a job whose input failed fails with its error
            assert pool.submit(operator.add, a, a).result() == 10
    assert not multiprocessing.active_children()


@pytest.mark.parametrize("cpus,expected", [({0}, 1), ({0, 1}, 2), (set(range(16)), 2)])
def test_default_jobs_is_two_or_one_on_a_single_cpu(monkeypatch, cpus, expected):
    monkeypatch.setattr(jobs_mod.os, "sched_getaffinity", lambda pid: cpus, raising=False)
    assert jobs_mod.default_jobs() == expected


def test_usable_cpus_falls_back_to_the_cpu_count_without_affinity(monkeypatch):
    def no_affinity(pid):
        raise OSError("not supported")

    monkeypatch.setattr(jobs_mod.os, "sched_getaffinity", no_affinity, raising=False)
    monkeypatch.setattr(jobs_mod.os, "cpu_count", lambda: None)
    assert jobs_mod.usable_cpus() == 1
    monkeypatch.setattr(jobs_mod.os, "cpu_count", lambda: 6)
    assert jobs_mod.usable_cpus() == 6


def test_a_run_from_before_the_speed_governor_loads_with_the_arm_at_full_speed(tmp_path):
    """A run folder's config.json written before ``env.max_hand_step`` (or ``governed_actions``) existed loads with
    the values it was trained with: no governor (and, once there was one, a governor on every verb)."""
    from actionwords.experiment.runs import load_config_file

    values = C.Config().to_dict()
    del values["env"]["max_hand_step"], values["env"]["governed_actions"]
    (tmp_path / "config.json").write_text(json.dumps(values))
    old = load_config_file(tmp_path / "config.json")
    assert old.env.max_hand_step == 0.0 and old.env.governed_actions == ()
    values["env"]["max_hand_step"] = 0.02
    (tmp_path / "config.json").write_text(json.dumps(values))
    assert load_config_file(tmp_path / "config.json").env.governed_actions == ()  # every verb, as then
    assert C.Config().env.max_hand_step == 0.03 and C.Config().env.governed_actions == ("point", "touch")
