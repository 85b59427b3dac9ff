"""The verbs are configuration: ``world.actions`` (and ``world.task_modules``) decide every size that counts them."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from actionwords.cli import main
from actionwords.config import Config, from_dict, load_config, with_overrides
from actionwords.lexicon import ACTIONS, Command, Vocabulary

import toy_actions  # noqa: F401  (registers "wave" once, before any test hides it from the registry)

FOUR = ["point", "touch", "push", "wave"]
TESTS = os.path.dirname(os.path.abspath(__file__))


def toy_config(tmp_path, **extra) -> str:
    """A TOML config adding the toy verb "wave" (``tests/toy_actions.py``)."""
    lines = ["[world]", f"actions = {json.dumps(FOUR)}", 'task_modules = ["toy_actions"]']
    for section, text in extra.items():
        lines += [f"[{section}]", text]
    path = tmp_path / "wave.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("actionwords: error: "), err
    return err


# -- the vocabulary --------------------------------------------------------------------------------------------


def test_the_default_vocabulary_is_the_papers():
    v = Vocabulary()
    assert v.actions == ACTIONS and v.n_sentence_units == 9 and len(v.pairs) == 9
    assert v.parse("push red") == Command("push", "red")
    assert len(v.commands()) == 18


def test_a_vocabulary_with_a_fourth_verb_sizes_the_codes():
    v = Vocabulary(tuple(FOUR))
    cmd = v.parse("wave ball")
    assert cmd.action_index == 3 and cmd.sentence_code().shape == (10,)
    assert v.sentence_units[:4] == tuple(FOUR) and v.object_slice == slice(4, 10)
    assert len(v.commands()) == 24 and len(v.pairs) == 12
    with pytest.raises(ValueError, match="unknown action word 'wave'"):
        Command.parse("wave ball")  # the paper's vocabulary has no wave


@pytest.mark.parametrize("actions", [(), ("point", "point"), ("red",), ("Wave",), ("two words",), ("left",)])
def test_a_bad_vocabulary_is_refused(actions):
    with pytest.raises(ValueError):
        Vocabulary(actions)


def test_heldout_rotation_puts_each_verb_at_its_own_rotated_slot():
    from actionwords.stream import heldout_rotation

    v = Vocabulary(tuple(FOUR))
    for seed in range(6):
        r = seed % 3
        assert heldout_rotation(seed, v) == [(a, (r + a) % 3) for a in range(4)]
    assert heldout_rotation(1) == [(0, 1), (1, 2), (2, 0)]


def test_training_plan_with_four_verbs_keeps_each_slots_budget():
    from actionwords.cacla import training_plan

    plan = training_plan(40, np.random.default_rng(0), n_actions=4)
    assert len(plan) == 40 * 3
    assert {(a, s) for a, s, _ in plan} == {(a, s) for a in range(4) for s in range(3)}
    shares = training_plan(40, np.random.default_rng(0), shares=(1.0, 1.0, 1.0, 5.0))
    per_action = np.bincount([a for a, _, _ in shares], minlength=4)
    assert per_action.sum() == 120 and per_action[3] == 3 * 25


# -- the config ------------------------------------------------------------------------------------------------


def test_the_default_config_writes_the_papers_verbs_and_equal_shares():
    values = json.loads(Config().to_json())
    world = values["world"]
    assert world["actions"] == list(ACTIONS) and world["task_modules"] == [] and world["max_scenes"] == 0
    assert [s["name"] for s in world["slots"]] == ["left", "middle", "right"]
    assert values["cacla"]["action_shares"] == [1.0, 1.0, 1.0]


def test_a_config_without_the_world_section_loads_with_the_papers_verbs(tmp_path):
    from actionwords.experiment.runs import load_config_file

    values = json.loads(Config().to_json())
    del values["world"]
    (tmp_path / "config.json").write_text(json.dumps(values))
    assert load_config_file(tmp_path / "config.json") == Config()


def test_a_fourth_verb_gets_its_share_and_its_observation_unit(tmp_path):
    from actionwords.world.env import ICubTableEnv, obs_size

    config = load_config(toy_config(tmp_path))
    assert config.vocabulary.actions == tuple(FOUR)
    assert config.cacla.action_shares == (1.0,) * 4
    assert obs_size(config.env, config.vocabulary) == 12 + 5 + 3  # the paper's blocks with a fourth verb, the stage
    # and the stage offset
    env = ICubTableEnv(config.env, vocab=config.vocabulary)
    obs, info = env.reset(seed=0, options={"action": "wave", "slot": "middle"})
    assert obs.shape == (20,) and info["action"] == "wave"
    assert list(obs[env._slices["action"]]) == [0.0, 0.0, 0.0, 1.0]
    *_, info = env.step(np.zeros(env.action_space.shape))
    assert "reward_contact" in info
    env.close()
    # equal shares follow a change of verbs made in code
    three = with_overrides(config, {"world.actions": ["point", "wave"]})
    assert three.cacla.action_shares == (1.0, 1.0)


@pytest.mark.parametrize("world, key, words", [
    ({"actions": ["point", "juggle"]}, "world.actions", "juggle"),
    ({"actions": ["point", "red"]}, "world.actions", "red"),
    ({"actions": []}, "world.actions", "one or more"),
    ({"actions": FOUR}, "world.actions", "task_modules"),  # wave without its module: no task registered...
    ({"actions": FOUR, "task_modules": ["no_such_module_here"]}, "world.task_modules", "no_such_module_here"),
])
def test_a_verb_without_a_task_is_a_config_error_naming_the_key(world, key, words, monkeypatch):
    from actionwords.tasks import base

    monkeypatch.setattr(base, "_REGISTRY", {k: v for k, v in base._REGISTRY.items() if k != "wave"})
    with pytest.raises(ValueError, match=key) as err:
        from_dict({"world": world})
    assert words in str(err.value) and "\n" not in str(err.value)


def test_action_shares_must_have_one_weight_per_verb(tmp_path):
    with pytest.raises(ValueError, match=r"cacla\.action_shares must have one weight per verb"):
        load_config(toy_config(tmp_path, cacla="action_shares = [1.0, 1.0, 1.0]"))


def test_heldout_pairs_may_name_the_new_verb(tmp_path):
    config = load_config(toy_config(tmp_path, experiment='heldout_rotation = false\nheldout_pairs = ["wave left"]'))
    assert config.experiment.heldout_pair_indices(config.vocabulary) == [(3, 0)]
    without_push = from_dict({"world": {"actions": ["point", "touch"]}})  # the unused default pairs name push
    assert without_push.cacla.action_shares == (1.0, 1.0)
    with pytest.raises(ValueError, match="experiment.heldout_pairs"):
        from_dict({"world": {"actions": ["point", "touch"]}, "experiment": {"heldout_rotation": False}})


def test_the_cli_reports_an_unknown_verb_in_one_line(tmp_path, capsys, monkeypatch):
    from actionwords.tasks import base

    monkeypatch.setattr(base, "_REGISTRY", {k: v for k, v in base._REGISTRY.items() if k != "wave"})
    bad = tmp_path / "bad.toml"
    bad.write_text('[world]\nactions = ["point", "juggle"]\n')
    err = one_line_error(capsys, ["train", "--quick", "--config", str(bad), "--out", str(tmp_path / "r")])
    assert "world.actions" in err and "juggle" in err
    bad.write_text('[world]\nactions = ["point", "wave"]\ntask_modules = ["not_a_module_xyz"]\n')
    err = one_line_error(capsys, ["train", "--quick", "--config", str(bad), "--out", str(tmp_path / "r")])
    assert "world.task_modules" in err and "not_a_module_xyz" in err
    assert not (tmp_path / "r").exists()


def test_a_verb_the_colours_of_the_report_do_not_know_gets_its_own():
    from actionwords.plots import ACTION_COLORS, action_colors, unit_colors

    colors = action_colors(tuple(FOUR))
    assert {k: colors[k] for k in ACTIONS} == ACTION_COLORS
    assert colors["wave"] not in ACTION_COLORS.values()
    assert len(set(action_colors(("wave", "nod", "clap")).values())) == 3
    assert "wave" in unit_colors(tuple(FOUR))


# -- a whole run with the toy fourth verb -----------------------------------------------------------------------


def test_a_run_learns_and_names_a_verb_added_at_run_time(tmp_path, capsys, monkeypatch):
    from actionwords.namer import ActionNamer

    out = tmp_path / "wave-run"
    assert main(["train", "--quick", "--seed", "0", "--config", toy_config(tmp_path), "--out", str(out),
                 "--no-progress"]) == 0
    capsys.readouterr()
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics["action"]["by_action"]) == FOUR
    assert "wave left" in metrics["generalisation"]["heldout"]["pairs"]  # seed 0: the a-th verb at slot a mod 3
    assert any(k.startswith("wave ") for k in metrics["action"]["by_pair"])
    with np.load(out / "actor_critic.npz") as z:
        assert list(z["shape"]) == [20, 4] and z["actor_W1"].shape[1] == 20  # 12 with a fourth verb, + the stage (5)
        # and the stage offset (3)
    namer = ActionNamer.load(out / "namer.npz")
    assert namer.vocab.actions == tuple(FOUR) and namer.n_outputs == 10 and namer.Wout.shape[0] == 10
    assert json.loads((out / "config.json").read_text())["world"]["actions"] == FOUR
    assert (out / "report.html").is_file() and "action success: wave" in (out / "report.html").read_text()

    assert main(["act", str(out), "wave red", "--seed", "1", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["command"] == "wave red" and result["trace"][-1]["verb"] in FOUR
    assert len(result["trace"]) == 60

    # a fresh process imports the task module named in the run's config (found on the Python path)
    from helpers import aw

    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (TESTS, os.environ.get("PYTHONPATH")) if p))
    proc = aw("act", out, "wave red", "--then", "push blue")
    assert proc.returncode == 0, proc.stderr
    assert "command 1 of 2: wave red" in proc.stdout and "command 2 of 2: push blue" in proc.stdout
    err = one_line_error(capsys, ["act", str(out), "juggle red"])
    assert "point, touch, push, wave" in err
    assert main(["report", str(out)]) == 0
