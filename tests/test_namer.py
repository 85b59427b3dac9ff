"""The echo-state namer: reservoir equation, readout, determinism, files, metrics."""

from __future__ import annotations

import json
import math
import os
import warnings

import numpy as np
import pytest

from actionwords import lexicon
from actionwords.namer import ActionNamer, NamerConfig, NamingTrace, naming_metrics, onset_step

N_IN = 90


def make_namer(seed: int = 0, n_inputs: int = N_IN, **config) -> ActionNamer:
    return ActionNamer(n_inputs, NamerConfig(**config), np.random.default_rng(seed))


# -- toy sequence classes --------------------------------------------------------

TOY_COMMANDS = [lexicon.Command("point", "red"), lexicon.Command("touch", "ball"), lexicon.Command("push", "green")]


def toy_episodes(rng: np.random.Generator, n_per_class: int, patterns: np.ndarray):
    """Three classes of noisy 90-D sequences, 8..30 steps, with a shared sinusoidal distractor.

    class 0: a constant pattern; class 1: a pattern pulsing (75 +- 25 %) at 0.5 rad/step;
    class 2: a pattern ramping up from half to full. Noise (sd 0.3) on every input.
    """
    distractor = patterns[3]
    episodes, commands = [], []
    for _ in range(n_per_class):
        for k, cmd in enumerate(TOY_COMMANDS):
            T = int(rng.integers(8, 31))
            t = np.arange(T)[:, None]
            envelope = [np.ones_like(t, dtype=float), 0.75 + 0.25 * np.sin(0.5 * t), 0.5 + 0.5 * (t + 1) / T][k]
            phase = rng.uniform(0, 2 * np.pi)
            u = envelope * patterns[k] + 0.5 * np.sin(0.3 * t + phase) * distractor
            episodes.append(u + rng.normal(0.0, 0.3, (T, N_IN)))
            commands.append(cmd)
    return episodes, commands


@pytest.fixture(scope="module")
def toy_data():
    rng = np.random.default_rng(2024)
    patterns = rng.uniform(-0.5, 0.5, (4, N_IN))
    train = toy_episodes(rng, 20, patterns)
    test = toy_episodes(rng, 20, patterns)
    return train, test


@pytest.mark.parametrize("activation", ["linear", "tanh"])
def test_reservoir_and_pinv_readout_separate_toy_classes(toy_data, activation):
    (train_u, train_c), (test_u, test_c) = toy_data
    namer = make_namer(1, activation=activation)
    namer.fit(train_u, [c.sentence_code() for c in train_c])
    m = naming_metrics(namer, test_u, test_c)
    assert m["sentence_accuracy"] == 1.0
    assert m["verb_accuracy"] == 1.0 and m["object_accuracy"] == 1.0


def test_shuffled_labels_do_not_separate_toy_classes(toy_data):
    """Negative control: the accuracy above comes from the inputs, not from the harness."""
    (train_u, train_c), (test_u, test_c) = toy_data
    shuffled = [train_c[i] for i in np.random.default_rng(5).permutation(len(train_c))]
    namer = make_namer(1)
    namer.fit(train_u, [c.sentence_code() for c in shuffled])
    assert naming_metrics(namer, test_u, test_c)["sentence_accuracy"] < 0.8


# -- the reservoir -------------------------------------------------------------


def reference_states(namer: ActionNamer, u: np.ndarray) -> np.ndarray:
    """The docstring's equation, one step at a time."""
    cfg, x, out = namer.config, np.zeros(namer.config.units), []
    f = np.tanh if cfg.activation == "tanh" else (lambda a: a)
    for u_t in u:
        x = (1 - cfg.leak_rate) * x + cfg.leak_rate * f(namer.W @ x + namer.Win @ u_t + namer.bias)
        out.append(x)
    return np.array(out)


@pytest.mark.parametrize(
    "config",
    [{}, {"activation": "tanh"}, {"leak_rate": 0.3, "bias_scaling": 0.5}, {"activation": "tanh", "leak_rate": 0.7}],
)
def test_states_follow_the_update_equation(config):
    namer = make_namer(3, **config)
    u = np.random.default_rng(0).uniform(-1, 1, (25, N_IN))
    x = namer.states(u)
    assert x.shape == (25, namer.config.units)
    np.testing.assert_allclose(x, reference_states(namer, u), rtol=1e-10, atol=1e-12)


def test_batched_states_match_single_episodes():
    namer = make_namer(4, activation="tanh")
    rng = np.random.default_rng(1)
    episodes = [rng.uniform(-1, 1, (T, N_IN)) for T in (1, 7, 30, 12)]
    for x, u in zip(namer.states_batch(episodes), episodes):
        np.testing.assert_allclose(x, namer.states(u), rtol=1e-12, atol=1e-14)


def test_linear_reservoir_is_linear_in_its_input():
    namer = make_namer(5)
    rng = np.random.default_rng(2)
    u, v = rng.uniform(-1, 1, (20, N_IN)), rng.uniform(0, 1, (20, N_IN))
    np.testing.assert_allclose(namer.states(2.5 * u), 2.5 * namer.states(u), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(namer.states(u + v), namer.states(u) + namer.states(v), rtol=1e-12, atol=1e-13)
    # ... and the checks can fail: tanh units, or an input bias, break linearity
    for config in ({"activation": "tanh", "input_scaling": 0.5}, {"bias_scaling": 0.5}):
        other = make_namer(5, **config)
        assert not np.allclose(other.states(2.5 * u), 2.5 * other.states(u))


@pytest.mark.parametrize("sr,connectivity", [(0.5, 0.2), (0.9, 0.05), (1.2, 1.0)])
def test_spectral_radius_of_w_equals_the_config(sr, connectivity):
    namer = make_namer(6, spectral_radius=sr, connectivity=connectivity)
    assert np.max(np.abs(np.linalg.eigvals(namer.W))) == pytest.approx(sr, rel=1e-10)
    assert namer.sr == pytest.approx(sr, rel=1e-10)
    assert np.mean(namer.W != 0) == pytest.approx(connectivity, abs=0.06)


def test_input_scaling_bounds_win():
    namer = make_namer(0, input_scaling=0.25)
    assert namer.Win.shape == (50, N_IN) and namer.Win.dtype == np.float64
    assert np.abs(namer.Win).max() <= 0.25 and np.abs(namer.Win).max() > 0.2


# -- determinism ---------------------------------------------------------------


def test_same_seed_same_numbers_different_seed_different(toy_data):
    (train_u, train_c), _ = toy_data
    targets = [c.sentence_code() for c in train_c]
    a, b, c = make_namer(11), make_namer(11), make_namer(12)
    for namer in (a, b, c):
        namer.fit(train_u, targets)
    for key in ("W", "Win", "bias", "Wout"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    for key in ("W", "Win", "Wout"):
        assert not np.allclose(getattr(a, key), getattr(c, key)), key


def test_matrices_come_from_separate_streams():
    """Changing Win's density leaves W as it was (one spawned stream per matrix)."""
    assert np.array_equal(make_namer(3).W, make_namer(3, input_connectivity=0.5).W)


# -- readout -------------------------------------------------------------------


def test_static_and_sequence_targets_give_the_same_readout(toy_data):
    (train_u, train_c), _ = toy_data
    static, sequence = make_namer(7), make_namer(7)
    static.fit(train_u, [c.sentence_code() for c in train_c])
    sequence.fit(train_u, [np.tile(c.sentence_code(), (len(u), 1)) for u, c in zip(train_u, train_c)])
    np.testing.assert_allclose(static.Wout, sequence.Wout, rtol=1e-9, atol=1e-9)
    assert static.Wout.shape == (9, 51)


def test_readout_is_the_least_squares_solution(toy_data):
    (train_u, train_c), _ = toy_data
    namer = make_namer(8, washout=3)
    namer.fit(train_u, [c.sentence_code() for c in train_c])
    X = np.concatenate([np.c_[np.ones(len(u) - 3), namer.states(u)[3:]] for u in train_u])
    D = np.concatenate([np.tile(c.sentence_code(), (len(u) - 3, 1)) for u, c in zip(train_u, train_c)])
    expected, *_ = np.linalg.lstsq(X, D, rcond=None)
    np.testing.assert_allclose(namer.Wout, expected.T, rtol=1e-6, atol=1e-8)


def test_ridge_shrinks_weights_but_not_the_bias(toy_data):
    (train_u, train_c), _ = toy_data
    targets = [c.sentence_code() for c in train_c]
    plain, tiny, huge = make_namer(9), make_namer(9, ridge=1e-10), make_namer(9, ridge=1e8)
    for namer in (plain, tiny, huge):
        namer.fit(train_u, targets)
    np.testing.assert_allclose(tiny.Wout, plain.Wout, rtol=1e-4, atol=1e-6)
    assert np.abs(huge.Wout[:, 1:]).max() < 1e-3
    # with the weights shrunk to ~0 the bias column alone fits the mean target
    np.testing.assert_allclose(huge.Wout[:, 0], np.mean(np.concatenate(
        [np.tile(d, (len(u), 1)) for u, d in zip(train_u, targets)]), axis=0), atol=1e-3)


def test_include_input_adds_input_columns(toy_data):
    (train_u, train_c), _ = toy_data
    namer = make_namer(10, include_input=True)
    namer.fit(train_u, [c.sentence_code() for c in train_c])
    assert namer.Wout.shape == (9, 1 + 50 + N_IN)
    assert namer.outputs(train_u[0]).shape == (len(train_u[0]), 9)


def test_fit_rejects_bad_shapes_and_empty_fits():
    namer = make_namer(0, washout=50)
    u = np.zeros((10, N_IN))
    with pytest.raises(ValueError, match="washout"):
        namer.fit([u], [np.zeros(9)])
    with pytest.raises(ValueError, match="target of shape"):
        make_namer().fit([u], [np.zeros(8)])
    with pytest.raises(ValueError, match="2 targets"):
        make_namer().fit([u], [np.zeros(9), np.zeros(9)])
    with pytest.raises(ValueError, match=r"shape \(steps, 90\)"):
        make_namer().states(np.zeros((10, 89)))
    with pytest.raises(RuntimeError, match="fit"):
        make_namer().outputs(u)


# -- naming --------------------------------------------------------------------


def identity_namer(n_units: int = 5) -> ActionNamer:
    """A namer whose outputs are its (9-D) inputs: y(t) = u(t)."""
    namer = make_namer(0, n_inputs=9, units=n_units, include_input=True)
    namer.Wout = np.concatenate([np.zeros((9, 1 + n_units)), np.eye(9)], axis=1)
    return namer


def sentence_outputs(verbs: list[int], objects: list[dict[str, float]]) -> np.ndarray:
    """Hand-built outputs: verb index per step (value 1), object-word values per step."""
    y = np.zeros((len(verbs), 9))
    for t, (v, objs) in enumerate(zip(verbs, objects)):
        y[t, v] = 1.0
        for word, value in objs.items():
            y[t, 3 + lexicon.OBJECT_WORDS.index(word)] = value
    return y


def test_name_says_the_largest_unit_of_each_group():
    y = sentence_outputs([0, 2, 2], [{"ball": 0.7}, {"ball": 0.6, "red": 0.4}, {"red": 0.9, "ball": 0.6}])
    trace = identity_namer().name(y)
    assert isinstance(trace, NamingTrace)
    assert trace.verbs == ["point", "push", "push"] and trace.objects == ["ball", "ball", "red"]
    assert trace.object_values == pytest.approx([0.7, 0.6, 0.9]) and trace.verb_values == pytest.approx([1, 1, 1])
    assert trace.sentence == "push red"
    np.testing.assert_array_equal(trace.outputs, y)
    steps = json.loads(json.dumps(trace.to_json()))
    assert steps[2] == {"step": 2, "verb": "push", "verb_value": 1.0, "object": "red", "object_value": 0.9}


def test_naming_metrics_on_a_hand_built_case():
    episodes = [
        # push red: verb right from step 1, object right from step 3; red and ball both on at the end
        sentence_outputs([0, 2, 2, 2, 2], [{"ball": 0.8}] * 3 + [{"red": 0.7, "ball": 0.6}, {"red": 0.9, "ball": 0.6}]),
        # touch ball: right from step 0; ball and green both on at step 1 only
        sentence_outputs([1, 1, 1], [{"ball": 0.8}, {"ball": 0.9, "green": 0.7}, {"ball": 0.8}]),
        # point green: verb wrong at the end (never settles), object right from step 2
        sentence_outputs([0, 0, 0, 1], [{"green": 0.6}, {"blue": 0.6}, {"green": 0.6}, {"green": 0.6}]),
    ]
    commands = [lexicon.Command.parse(c) for c in ("push red", "touch ball", "point green")]
    m = naming_metrics(identity_namer(), episodes, commands)
    assert m["sentence_accuracy"] == pytest.approx(2 / 3)
    assert m["verb_accuracy"] == pytest.approx(2 / 3)
    assert m["object_accuracy"] == 1.0
    assert m["indecisive_rate"] == pytest.approx(1 / 3)
    assert m["indecisive_rate_all_steps"] == pytest.approx(3 / 12)
    assert m["indecisive_pairs"] == {"red+ball": 1}
    assert m["verb_onset_step"] == pytest.approx(0.5)  # (1 + 0) / 2; point green has none
    assert m["object_onset_step"] == pytest.approx((3 + 0 + 2) / 3)
    assert m["verb_never_correct_rate"] == pytest.approx(1 / 3) and m["object_never_correct_rate"] == 0.0
    assert m["episodes_by_step"] == [3, 3, 3, 2, 1]
    assert m["verb_accuracy_by_step"] == pytest.approx([2 / 3, 1.0, 1.0, 1 / 2, 1.0])
    assert m["object_accuracy_by_step"] == pytest.approx([2 / 3, 1 / 3, 2 / 3, 1.0, 1.0])
    for key in ("sentence_accuracy", "verb_accuracy", "object_accuracy", "indecisive_rate",
                "verb_onset_step", "object_onset_step"):
        assert isinstance(m[key], float), key


def test_onsets_when_never_correct():
    y = sentence_outputs([1, 1], [{"blue": 0.9}, {"blue": 0.9}])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "mean of empty slice": NaN is the answer, not a warning
        m = naming_metrics(identity_namer(), [y], [lexicon.Command("push", "red")])
    assert math.isnan(m["verb_onset_step"]) and math.isnan(m["object_onset_step"])
    assert m["verb_never_correct_rate"] == 1.0 and m["sentence_accuracy"] == 0.0
    assert onset_step(np.array([True, False, True, True])) == 2
    assert onset_step(np.array([True, True, False])) is None
    assert onset_step(np.array([True, True])) == 0


# -- files ---------------------------------------------------------------------


def test_save_load_round_trip(tmp_path, toy_data):
    (train_u, train_c), (test_u, _) = toy_data
    namer = make_namer(13, activation="tanh", leak_rate=0.8, bias_scaling=0.1, include_input=True)
    namer.fit(train_u, [c.sentence_code() for c in train_c])
    path = tmp_path / "namer.npz"
    namer.save(path)
    assert os.listdir(tmp_path) == ["namer.npz"]  # the temporary file is gone
    loaded = ActionNamer.load(path)
    assert loaded.config == namer.config and loaded.n_inputs == N_IN
    for key in ("W", "Win", "bias", "Wout"):
        assert np.array_equal(getattr(loaded, key), getattr(namer, key)), key
    np.testing.assert_array_equal(loaded.outputs(test_u[0]), namer.outputs(test_u[0]))
    namer.save(path)  # overwrite in place
    assert ActionNamer.load(path).config == namer.config


def test_unfitted_namer_round_trips_without_a_readout(tmp_path):
    make_namer(1).save(tmp_path / "n.npz")
    assert ActionNamer.load(tmp_path / "n.npz").Wout is None


def test_bad_files_raise_one_line_value_errors(tmp_path, toy_data):
    (train_u, train_c), _ = toy_data
    namer = make_namer(2)
    namer.fit(train_u, [c.sentence_code() for c in train_c])
    good = tmp_path / "good.npz"
    namer.save(good)

    (tmp_path / "garbage.npz").write_bytes(b"not a zip file at all")
    (tmp_path / "truncated.npz").write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    arrays = dict(np.load(good))
    np.savez(tmp_path / "wrong_shape.npz", **{**arrays, "Wout": arrays["Wout"][:, :-1]})
    np.savez(tmp_path / "missing_key.npz", **{k: v for k, v in arrays.items() if k != "Win"})
    np.savez(tmp_path / "bad_config.npz", **{**arrays, "config": np.array('{"units": 50, "colour": 1}')})
    for name in ("garbage", "truncated", "wrong_shape", "missing_key", "bad_config", "absent"):
        with pytest.raises(ValueError) as err:
            ActionNamer.load(tmp_path / f"{name}.npz")
        assert "\n" not in str(err.value), name
        assert f"{name}.npz" in str(err.value), name


# -- config --------------------------------------------------------------------


@pytest.mark.parametrize(
    "key,value",
    [
        ("units", 0), ("units", 2.5), ("units", True), ("activation", "relu"),
        ("spectral_radius", 0.0), ("spectral_radius", float("nan")), ("input_scaling", -1.0),
        ("connectivity", 0.0), ("connectivity", 1.5), ("input_connectivity", 0.0),
        ("bias_scaling", -0.1), ("leak_rate", 0.0), ("leak_rate", 1.1), ("ridge", -1e-3),
        ("ridge", float("inf")), ("washout", -1), ("washout", 1.5), ("include_input", "yes"),
    ],
)
def test_config_validation_names_the_key(key, value):
    with pytest.raises(ValueError, match=key):
        NamerConfig(**{key: value}).validate()
    with pytest.raises(ValueError, match=key):
        ActionNamer(N_IN, NamerConfig(**{key: value}), np.random.default_rng(0))


def test_config_defaults_and_from_dict():
    cfg = NamerConfig()
    assert (cfg.units, cfg.activation, cfg.ridge, cfg.washout, cfg.leak_rate) == (50, "linear", 0.0, 0, 1.0)
    assert NamerConfig.from_dict(cfg.to_dict()) == cfg
    assert NamerConfig.from_dict({"activation": "tanh"}).activation == "tanh"
    with pytest.raises(ValueError, match="unknown key.*spectral"):
        NamerConfig.from_dict({"spectral": 0.9})


@pytest.mark.parametrize(
    "key,value,expected",
    [
        ("units", 0, "an integer >= 1"), ("activation", "relu", "one of linear, tanh"),
        ("spectral_radius", -0.5, "a finite number > 0"), ("input_scaling", 0.0, "a finite number > 0"),
        ("connectivity", 1.01, "a number in (0, 1]"), ("input_connectivity", -0.1, "a number in (0, 1]"),
        ("input_connectivity", 1.5, "a number in (0, 1]"),
        ("bias_scaling", -1.0, "a finite number >= 0"), ("leak_rate", -0.5, "a number in (0, 1]"),
        ("ridge", -1.0, "a finite number >= 0"), ("washout", -2, "an integer >= 0"),
        ("include_input", 1, "true or false"),
    ],
)
def test_config_errors_word_for_word(key, value, expected):
    with pytest.raises(ValueError) as err:
        NamerConfig(**{key: value}).validate()
    assert str(err.value) == f"namer config: {key} must be {expected}, got {value!r}"


@pytest.mark.parametrize(
    "values",
    [
        {"units": 1}, {"connectivity": 1.0}, {"input_connectivity": 1.0}, {"leak_rate": 1.0},
        {"bias_scaling": 0.0}, {"ridge": 0.0}, {"washout": 0}, {"include_input": np.bool_(True)},
        {"units": np.int64(3)}, {"spectral_radius": 1e-9, "input_scaling": 1e-9, "connectivity": 1e-9,
                                 "input_connectivity": 1e-9, "leak_rate": 1e-9},
    ],
)
def test_config_accepts_the_edges_of_its_ranges(values):
    config = NamerConfig(**values)
    assert config.validate() is config
    assert NamerConfig.from_dict(values) == config


def test_from_dict_names_every_unknown_key_and_the_known_ones():
    with pytest.raises(ValueError) as err:
        NamerConfig.from_dict({"zeta": 1, "alpha": 2, "units": 5})
    known = ", ".join(sorted(NamerConfig().to_dict()))
    assert str(err.value) == f"namer config: unknown key(s) alpha, zeta; known: {known}"


# -- the rules at their edges, and the messages word for word --------------------


@pytest.mark.parametrize("n_inputs", [0, 2.5, True, "3"])
def test_a_namer_needs_a_whole_number_of_inputs(n_inputs):
    with pytest.raises(ValueError) as err:
        ActionNamer(n_inputs, NamerConfig(), np.random.default_rng(0))
    assert str(err.value) == f"n_inputs must be an integer >= 1, got {n_inputs!r}"


def test_a_namer_of_one_input_and_one_unit():
    namer = make_namer(0, n_inputs=1, units=1)
    assert namer.Win.shape == (1, 1) and namer.W.shape == (1, 1)
    assert namer.states(np.ones((3, 1))).shape == (3, 1)


def test_the_bias_is_uniform_within_its_scaling():
    bias = make_namer(0, units=400, bias_scaling=0.1).bias
    assert np.all(np.abs(bias) <= 0.1)
    assert bias.min() < -0.09 and bias.max() > 0.09  # both signs, the whole range
    assert abs(bias.mean()) < 0.01


def test_states_batch_gives_one_state_sequence_per_episode_across_chunks(monkeypatch):
    import actionwords.namer as namer_module

    namer = make_namer(3)
    episodes = [np.random.default_rng(i).normal(size=(4 + i, N_IN)) for i in range(5)]
    whole = namer.states_batch(episodes)
    monkeypatch.setattr(namer_module, "BATCH_EPISODES", 2)  # three chunks: 2, 2, 1
    chunked = namer.states_batch(episodes)
    assert len(whole) == len(chunked) == 5
    for a, b, u in zip(whole, chunked, episodes):
        assert a.shape == b.shape == (len(u), namer.config.units)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def _features_and_targets(namer, episodes, codes):
    X = np.concatenate([namer.features(u, x) for u, x in zip(episodes, namer.states_batch(episodes))])
    D = np.concatenate([np.broadcast_to(c, (len(u), len(c))) for u, c in zip(episodes, codes)])
    return X, D


@pytest.mark.parametrize("ridge", [0.5, 3.0])
def test_ridge_readout_is_the_regularised_normal_equations(toy_data, ridge):
    (train_u, train_c), _ = toy_data
    codes = [c.sentence_code() for c in train_c]
    namer = make_namer(4, ridge=ridge)
    namer.fit(train_u, codes)
    X, D = _features_and_targets(namer, train_u, codes)
    R = ridge * np.eye(X.shape[1])
    R[0, 0] = 0.0
    np.testing.assert_allclose(namer.Wout, np.linalg.solve(X.T @ X + R, X.T @ D).T, rtol=1e-10, atol=1e-12)
    assert not np.allclose(namer.Wout, (np.linalg.pinv(X) @ D).T, rtol=1e-3, atol=1e-6)


def test_no_ridge_gives_the_minimum_norm_readout_when_features_repeat():
    # the inputs repeat one column, so the readout's normal equations are singular: the pseudo-inverse's
    # minimum-norm answer splits the weight evenly between the twin columns
    rng = np.random.default_rng(5)
    u = rng.normal(size=(40, 2))
    u[:, 1] = u[:, 0]
    namer = make_namer(0, n_inputs=2, units=3, include_input=True)
    d = np.zeros((40, 9))
    d[:, 0] = u[:, 0]
    namer.fit([u], [d])
    X = namer.features(u, namer.states(u))
    np.testing.assert_array_equal(namer.Wout, (np.linalg.pinv(X) @ d).T)
    assert namer.Wout[0, -1] == pytest.approx(namer.Wout[0, -2])


def test_fit_and_name_messages_word_for_word():
    with pytest.raises(ValueError) as err:
        make_namer().fit([], [])
    assert str(err.value) == "fit: no training episodes"
    with pytest.raises(RuntimeError) as err:
        make_namer().outputs(np.zeros((2, N_IN)))
    assert str(err.value) == "the namer has no readout yet: call fit() or load() first"
    with pytest.raises(ValueError) as err:
        identity_namer().name(np.zeros((0, 9)))
    assert str(err.value) == "name: the episode has no steps"
    with pytest.raises(ValueError) as err:
        make_namer().states(np.full((3, N_IN), np.nan))
    assert str(err.value) == "namer input contains NaN or infinite values"


def test_a_one_step_episode_is_named():
    trace = identity_namer().name(sentence_outputs([2], [{"red": 0.9}]))
    assert trace.sentence == "push red" and len(trace.verbs) == 1
    m = naming_metrics(identity_namer(), [sentence_outputs([2], [{"red": 0.9}])], [lexicon.Command("push", "red")])
    assert m["sentence_accuracy"] == 1.0 and m["verb_onset_step"] == 0.0 and m["episodes_by_step"] == [1]


def test_onset_step_reads_zeros_and_ones_as_flags():
    assert onset_step([1, 0, 1, 1]) == 2
    assert onset_step([0, 1]) == 1
    assert onset_step([1]) == 0 and onset_step([True]) == 0
    assert onset_step([0]) is None and onset_step([]) is None


def test_recurrent_weights_rescale_the_first_draw_that_has_a_radius():
    from actionwords.namer import _recurrent_weights, _sparse_uniform

    radii = []
    for units, density in ((30, 0.2), (4, 0.5), (1, 1.0)):  # first draws' radii above and below 1
        for seed in range(3):
            first = _sparse_uniform((units, units), density, np.random.default_rng(seed))
            rho = np.max(np.abs(np.linalg.eigvals(first)))
            radii.append(rho)
            W = _recurrent_weights(units, density, 0.5, np.random.default_rng(seed))
            np.testing.assert_array_equal(W, first * (0.5 / rho))
    assert min(radii) < 1.0 < max(radii)


def test_too_sparse_a_reservoir_is_refused_by_name():
    with pytest.raises(ValueError) as err:
        make_namer(0, units=2, connectivity=1e-12)
    assert str(err.value) == ("namer config: connectivity=1e-12 is too sparse for 2 units "
                              "(W keeps a zero spectral radius)")


def test_naming_metrics_messages_and_keys():
    namer = identity_namer()
    y = sentence_outputs([0], [{"red": 0.9}])
    with pytest.raises(ValueError) as err:
        naming_metrics(namer, [y], [])
    assert str(err.value) == "naming_metrics: 1 episodes but 0 commands"
    with pytest.raises(ValueError) as err:
        naming_metrics(namer, [], [])
    assert str(err.value) == "naming_metrics: no episodes"
    with pytest.raises(ValueError) as err:
        naming_metrics(namer, [np.zeros((0, 9))], [lexicon.Command("point", "red")])
    assert str(err.value) == "naming_metrics: an episode has no steps"
    m = naming_metrics(namer, [y], [lexicon.Command("point", "red")])
    assert set(m) == {
        "sentence_accuracy", "verb_accuracy", "object_accuracy", "indecisive_rate", "verb_onset_step",
        "object_onset_step", "verb_never_correct_rate", "object_never_correct_rate", "indecisive_rate_all_steps",
        "indecisive_pairs", "sentence_accuracy_by_step", "verb_accuracy_by_step", "object_accuracy_by_step",
        "episodes_by_step", "n_episodes",
    }
    assert m["n_episodes"] == 1 and m["sentence_accuracy_by_step"] == [1.0]


def test_an_object_unit_at_exactly_the_threshold_is_off():
    y = sentence_outputs([0, 0, 0], [{"red": 0.9, "ball": 0.6}, {"red": 0.9, "ball": 0.5}, {"red": 0.9, "ball": 0.5}])
    m = naming_metrics(identity_namer(), [y], [lexicon.Command("point", "red")])
    assert m["indecisive_rate"] == 0.0 and m["indecisive_pairs"] == {}  # the final step: ball at 0.5 is off
    assert m["indecisive_rate_all_steps"] == pytest.approx(1 / 3)  # step 0 only


def test_indecisive_pairs_count_over_episodes():
    both = {"red": 0.9, "ball": 0.6}
    episodes = [sentence_outputs([0, 0], [{"red": 0.9}, both]), sentence_outputs([0], [both])]
    m = naming_metrics(identity_namer(), episodes, [lexicon.Command("point", "red")] * 2)
    assert m["indecisive_pairs"] == {"red+ball": 2} and m["indecisive_rate"] == 1.0


# -- files: what they hold and what is refused ------------------------------------


FOUR_VERBS = lexicon.Vocabulary(("point", "touch", "push", "pull"))


def test_a_namer_of_other_verbs_round_trips_with_its_words(tmp_path):
    namer = ActionNamer(N_IN, NamerConfig(units=7), np.random.default_rng(0), vocab=FOUR_VERBS)
    namer.save(tmp_path / "n.npz")
    with np.load(tmp_path / "n.npz") as data:
        assert tuple(data["actions"]) == FOUR_VERBS.actions
        assert tuple(data["object_words"]) == FOUR_VERBS.object_words
    loaded = ActionNamer.load(tmp_path / "n.npz")
    assert loaded.vocab.actions == FOUR_VERBS.actions and loaded.n_outputs == 10
    assert ActionNamer.load(tmp_path / "n.npz", vocab=FOUR_VERBS).vocab is FOUR_VERBS


def test_a_file_from_before_the_words_were_stored_names_the_papers(tmp_path):
    namer = ActionNamer(N_IN, NamerConfig(units=7), np.random.default_rng(0), vocab=FOUR_VERBS)
    namer.save(tmp_path / "n.npz")
    with np.load(tmp_path / "n.npz") as data:
        arrays = {k: data[k] for k in data.files if k not in ("actions", "object_words")}
    np.savez(tmp_path / "old.npz", **arrays)
    loaded = ActionNamer.load(tmp_path / "old.npz")
    assert loaded.vocab.actions == lexicon.ACTIONS and loaded.vocab.object_words == lexicon.OBJECT_WORDS


def test_a_file_of_other_words_is_refused_by_the_runs_vocabulary(tmp_path):
    ActionNamer(N_IN, NamerConfig(units=7), np.random.default_rng(0), vocab=FOUR_VERBS).save(tmp_path / "n.npz")
    path = str(tmp_path / "n.npz")
    with pytest.raises(ValueError) as err:
        ActionNamer.load(path, vocab=lexicon.DEFAULT_VOCABULARY)
    words = ", ".join(lexicon.OBJECT_WORDS)
    assert str(err.value) == (f"namer file {path!r} names the verbs point, touch, push, pull and the object words "
                              f"{words}; the run's are point, touch, push and {words}")


def test_a_file_of_another_tables_words_needs_its_vocabulary(tmp_path):
    make_namer(0, units=7).save(tmp_path / "n.npz")
    with np.load(tmp_path / "n.npz") as data:
        arrays = dict(data)
    words = np.array(["red", "green", "blue", "ball", "block", "mug"])
    np.savez(tmp_path / "mug.npz", **{**arrays, "object_words": words})
    path = str(tmp_path / "mug.npz")
    with pytest.raises(ValueError) as err:
        ActionNamer.load(path)
    assert str(err.value) == (
        f"namer file {path!r} is corrupt or not a namer file: ValueError: it names the object words "
        "red, green, blue, ball, block, mug, not the paper's table's: load it with its run's vocabulary")


def _saved_arrays(tmp_path) -> dict:
    namer = make_namer(0, units=4)
    namer.Wout = np.zeros((namer.n_outputs, namer.n_features))
    namer.save(tmp_path / "good.npz")
    with np.load(tmp_path / "good.npz") as data:
        return dict(data)


def _load_error(tmp_path, name: str, **arrays) -> str:
    np.savez(tmp_path / f"{name}.npz", **arrays)
    with pytest.raises(ValueError) as err:
        ActionNamer.load(tmp_path / f"{name}.npz")
    return str(err.value)


def test_bad_file_messages_word_for_word(tmp_path):
    arrays = _saved_arrays(tmp_path)
    where = lambda name: f"namer file {str(tmp_path / (name + '.npz'))!r}"  # noqa: E731
    assert _load_error(tmp_path, "future", **{**arrays, "format": np.array(2)}) == (
        f"{where('future')} is corrupt or not a namer file: ValueError: file format 2, expected 1")
    without_w = {k: v for k, v in arrays.items() if k != "W"}
    assert _load_error(tmp_path, "no_w", **without_w) == (
        f"{where('no_w')}: W should be float64 (4, 4) and finite, got missing")
    assert _load_error(tmp_path, "small", **{**arrays, "Win": np.zeros((2, 3))}) == (
        f"{where('small')}: Win should be float64 (4, {N_IN}) and finite, got float64 (2, 3)")
    assert _load_error(tmp_path, "single", **{**arrays, "W": arrays["W"].astype(np.float32)}) == (
        f"{where('single')}: W should be float64 (4, 4) and finite, got float32 (4, 4)")
    bad_bias = arrays["bias"].copy()
    bad_bias[1] = np.nan
    assert _load_error(tmp_path, "nan", **{**arrays, "bias": bad_bias}) == (
        f"{where('nan')}: bias should be float64 (4,) and finite, got float64 (4,)")
    message = _load_error(tmp_path, "garbage_config", **{**arrays, "config": np.array("{not json")})
    assert message.startswith(f"{where('garbage_config')} is corrupt or not a namer file: JSONDecodeError: ")


def test_a_file_that_needs_pickle_is_refused(tmp_path):
    arrays = _saved_arrays(tmp_path)
    pickled = np.array(list(lexicon.ACTIONS), dtype=object)  # an object array is stored pickled
    message = _load_error(tmp_path, "pickled", **{**arrays, "actions": pickled})
    assert "is corrupt or not a namer file: ValueError: " in message and "allow_pickle" in message
