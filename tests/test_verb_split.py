"""The learners split by verb: which verb's part acts and learns, their files, their checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from actionwords import verb_split
from actionwords.cacla import CaclaConfig
from actionwords.fileio import write_npz
from helpers import AS_FIRST, AS_SECOND

BLOCK = (1, 3)


def config(**split) -> CaclaConfig:
    return CaclaConfig(actor_hidden=5, critic_hidden=4, variance_scaled=False, **split)


def learner(kind: str, seed: int = 1, **more):
    return verb_split.make_learner(4, 2, config(**{kind: True}, **more), np.random.default_rng(seed), BLOCK)


@pytest.mark.parametrize("cls", [verb_split.ActorPerVerb, verb_split.CriticPerVerb, verb_split.VerbHeads])
def test_the_action_block_must_lie_inside_the_inputs(cls):
    for block in ((0, 2), (2, 4)):  # from the first input, to the last
        cls(4, 2, config(), np.random.default_rng(0), block)
    for block in ((2, 2), (3, 2), (-1, 2), (2, 5)):
        with pytest.raises(ValueError) as err:
            cls(4, 2, config(), np.random.default_rng(0), block)
        assert str(err.value) == f"{cls.__name__}: action block {block[0]}..{block[1]} outside the 4 inputs"


@pytest.mark.parametrize("kind", ["per_verb", "critic_per_verb", "verb_heads"])
def test_each_learner_loads_from_its_own_class(tmp_path, kind):
    a = learner(kind)
    a.save(tmp_path / "a.npz")
    cls = type(a)
    back = cls.load(tmp_path / "a.npz")
    assert type(back) is cls and back.block == slice(*BLOCK)
    for obs in (AS_FIRST, AS_SECOND):
        np.testing.assert_array_equal(back.act(obs), a.act(obs))
        assert back.value(obs) == a.value(obs)
    with np.load(tmp_path / "a.npz") as z:
        data = {k: z[k] for k in z.files if k != "action_block"}
    write_npz(tmp_path / "old.npz", **data)
    with pytest.raises(ValueError) as err:
        cls.load(tmp_path / "old.npz")
    assert str(err.value) == f"action learner weights {str(tmp_path / 'old.npz')!r}: action_block missing"


def test_a_critic_per_verb_saves_each_critic_under_its_name_and_learns_unbounded():
    a = learner("critic_per_verb")
    names = set(a.arrays())
    assert {"actor_W1", "critic0_W1", "critic1_W1"} <= names
    assert all(not c.bounded for c in a.critics)
    assert a.learn_critic(AS_SECOND, 0.5) == 0.0  # no centred rule: nothing is taken off the actor's TD error
    for c in a.critics:
        c.b2[:] = 5.0
    assert a.value(AS_FIRST) > 1.0 and a.value(AS_SECOND) > 1.0  # a linear output, not a tanh


def test_a_critic_per_verb_steps_at_the_scheduled_rate():
    a, b = learner("critic_per_verb"), learner("critic_per_verb")
    a.lr_scale = 0.5
    b.config = dataclasses.replace(b.config, critic_lr=b.config.critic_lr * 0.5)
    a.learn_critic(AS_SECOND, 0.7)
    b.learn_critic(AS_SECOND, 0.7)
    np.testing.assert_allclose(a.critics[1].W2, b.critics[1].W2, rtol=1e-15)
    np.testing.assert_array_equal(a.critics[0].W2, b.critics[0].W2)  # the other verb's critic is left alone


def test_verb_heads_start_uniform_within_the_init_scale():
    cfg = CaclaConfig(actor_hidden=60, critic_hidden=4, variance_scaled=False, verb_heads=True, init_scale=0.3)
    a = verb_split.make_learner(4, 20, cfg, np.random.default_rng(0), BLOCK)
    W2 = a.heads[1][0]
    assert np.all(np.abs(W2) <= 0.3) and W2.min() < -0.25 and W2.max() > 0.25


def test_verb_heads_round_trip_under_a_prefix_and_name_the_file_when_a_head_is_missing(tmp_path):
    a = learner("verb_heads")
    data = a.arrays("held_")
    assert {"held_head0_W2", "held_head1_W2"} <= set(data) and "held_actor_W2" not in data
    b = learner("verb_heads", seed=9)
    b.set_arrays(data, tmp_path / "f.npz", "held_")
    for obs in (AS_FIRST, AS_SECOND):
        np.testing.assert_array_equal(b.act(obs), a.act(obs))
    del data["held_head1_W2"]
    with pytest.raises(ValueError) as err:
        b.set_arrays(data, tmp_path / "f.npz", "held_")
    assert str(err.value) == (f"action learner weights {str(tmp_path / 'f.npz')!r}: held_head1_W2 missing or "
                              "of the wrong shape")
    data = a.arrays()
    del data["actor_W1"]
    with pytest.raises(ValueError) as err:
        b.set_arrays(data, tmp_path / "g.npz")
    assert str(tmp_path / "g.npz") in str(err.value) and "actor_W1" in str(err.value)


def test_an_actor_per_verb_passes_every_update_to_the_verbs_learner():
    end, go_on = learner("per_verb"), learner("per_verb")
    d_end, _ = end.update(AS_SECOND, np.array([0.3, -0.2]), 1.0, AS_FIRST, True)
    d_on, _ = go_on.update(AS_SECOND, np.array([0.3, -0.2]), 1.0, AS_FIRST, False)
    assert d_end != d_on  # terminated: no bootstrapped value of the next state
    a, b = learner("per_verb"), learner("per_verb")
    n = a.hindsight_update(AS_SECOND, np.array([0.3, -0.2]), 5.0, AS_FIRST)
    m = b.agents[1].hindsight_update(AS_SECOND, np.array([0.3, -0.2]), 5.0, AS_FIRST)
    assert n == m == 1
    for x, y in zip(a.agents, b.agents):
        np.testing.assert_array_equal(x.actor.W1, y.actor.W1)
    assert not np.array_equal(a.agents[1].actor.W1, learner("per_verb").agents[1].actor.W1)
