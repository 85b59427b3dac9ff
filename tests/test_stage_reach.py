"""benchmarks/stage_reach.py and ``world.reach.Reacher``: how near the arm comes to the points of a command's stages."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from actionwords.config import load_config, with_overrides
from actionwords.world.layout import DEFAULT_LAYOUT
from actionwords.world.reach import TOLERANCE, Reacher

pytestmark = pytest.mark.usefixtures("benchmarks_on_path")  # tests/conftest.py
CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SCALED = CONFIGS / "scaled.toml"


def test_the_reacher_comes_to_a_point_over_a_slot_and_misses_one_out_of_reach():
    reacher = Reacher(DEFAULT_LAYOUT)
    slot = DEFAULT_LAYOUT.slots[0]
    z = reacher.arm.table_z
    near, _ = reacher.nearest(np.array([slot.x, slot.y, z + 0.1]))
    far, far_any = reacher.nearest(np.array([slot.x + 0.6, slot.y, z + 0.1]))
    assert near <= TOLERANCE
    assert far > 0.3 and far_any > 0.3
    under, _ = reacher.nearest(np.array([slot.x, slot.y, z - 0.05]))  # under the table top
    assert under > TOLERANCE


def test_pulls_low_stage_a_centimetre_under_the_centre_is_out_of_reach_at_the_left_slot_but_not_at_the_centre():
    from stage_reach import reach_table

    base = load_config(SCALED)
    rows = {low: reach_table(with_overrides(base, {"env.reward.pull_stage_low_lift": low}), ["pull"])
            for low in (-0.01, 0.0)}
    low_left = {low: max(m for verb, stage, slot, shape, m in r if stage == "low" and slot == "left")
                for low, r in rows.items()}
    assert low_left[-0.01] > TOLERANCE >= low_left[0.0]
    stages = [stage for verb, stage, slot, shape, m in rows[0.0] if slot == "right" and shape == "block"]
    assert stages[-4:] == ["behind", "low", "goal", "slid"]
    # every other slot's low stage is within reach either way
    assert all(m <= TOLERANCE for r in rows.values() for v, stage, slot, s, m in r if stage == "low" and slot != "left")


def test_a_slide_that_would_carry_the_fingertip_out_of_reach_is_found_at_the_five_slot_worlds_right_slot():
    from stage_reach import reach_table

    def slid(config_name):
        rows = reach_table(load_config(CONFIGS / config_name), ["push"])
        return {slot: m for verb, stage, slot, shape, m in rows if stage == "slid" and shape == "block"}

    four, five = slid("scaled.toml"), slid("scaled5_per_verb.toml")
    assert set(four) == {"left", "midleft", "midright", "right"} and max(four.values()) <= TOLERANCE
    assert five["right"] > 3 * TOLERANCE and max(m for s, m in five.items() if s != "right") <= TOLERANCE
