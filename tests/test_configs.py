"""Every named config in configs/ loads and trains end to end with the --quick budget."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from actionwords.config import QUICK_OVERRIDES, Config, load_config, read_file
from actionwords.experiment.train import train_run

CONFIGS = sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.toml"))


def test_there_are_named_configs():
    assert {p.stem for p in CONFIGS} >= {"first_success"}


def _quick_groups() -> list[list[Path]]:
    """The configs grouped by their --quick run: configs that differ only in what --quick overrides (a budget)
    have one quick config, so one train stands for the group."""
    groups: dict[str, list[Path]] = {}
    for path in CONFIGS:
        groups.setdefault(load_config(path, seed=1, quick_budget=True).to_json(), []).append(path)
    return list(groups.values())


QUICK_GROUPS = _quick_groups()


@pytest.mark.parametrize("group", QUICK_GROUPS, ids=["+".join(p.stem for p in g) for g in QUICK_GROUPS])
def test_each_config_trains_with_the_quick_budget(group, tmp_path):
    for path in group:
        assert load_config(path, seed=1) != load_config(None, seed=1), "a named config must change something"
    config = load_config(group[0], seed=1, quick_budget=True)
    if config == load_config(None, seed=1, quick_budget=True):
        # budget configs (configs/budget400.toml): --quick overrides the budget they set and the rest pins the
        # default's own values, so their quick run is the default's, which other tests train; check that this is why
        defaults = _flat(Config().to_dict())
        for path in group:
            pinned = {k: v for k, v in _flat(read_file(path)).items() if k not in QUICK_OVERRIDES}
            assert set(_flat(read_file(path))) - set(pinned) and all(defaults[k] == v for k, v in pinned.items())
        return
    out = train_run(config, tmp_path / "run", progress=False)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["quick"] is True and metrics["seed"] == 1
    expected = "window_end" if config.protocol.name == "stream" else None
    assert metrics.get("protocol", {}).get("judged") == expected
    assert list(metrics["action"]["by_action"]) == list(config.world.actions)


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        out.update(_flat(v, key + ".") if isinstance(v, dict) else {key: v})
    return out


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_each_config_changes_only_what_it_sets(path):
    config = load_config(path)
    changed = {k for k, v in _flat(config.to_dict()).items() if v != _flat(Config().to_dict())[k]}
    written = set(_flat(read_file(path)))
    if "cacla.action_shares" not in written:  # derived: one equal share per verb
        assert list(config.cacla.action_shares) == [1.0] * len(config.world.actions)
        changed.discard("cacla.action_shares")
    assert changed and changed <= written


def test_the_first_success_config_is_the_earlier_protocol():
    c = load_config(CONFIGS[0].parent / "first_success.toml")
    assert c.protocol.name == "first_success" and c.env.terminate_on_success and c.env.init_region == "box"
    assert not c.env.reward.push_outward and not c.experiment.heldout_rotation
    d = Config()
    assert d.protocol.name == "stream" and not d.env.terminate_on_success and d.env.init_region == "workspace"
