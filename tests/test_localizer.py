"""Target localizer: gradients, exactness of the fast online loop, learning, determinism, files."""

from __future__ import annotations

import numpy as np
import pytest

from actionwords import localizer as tl
from actionwords.lexicon import COLORS, N_SLOTS, OBJECT_WORDS, SHAPES, all_scenes, one_hot
from actionwords.localizer import LocalizerConfig, TargetLocalizer, error_breakdown, sigmoid

N_IN = 1200 + 9 + 6


# ----------------------------------------------------------------------------- synthetic stand-in data
#
# A stand-in for the real data set (rendered scenes -> Canny edges -> 60x20),
# built the same way at a coarser level: each object is a binary edge outline
# drawn at 3x resolution (60 x 180) and every 3x3 block is averaged, so a one-pixel
# edge becomes a grey value of about 1/3, as an area-averaging resize makes it.
# Each (shape, colour, slot) has one fixed look: edge pixels survive with a
# colour-dependent probability (contrast against the table), and objects further
# right are drawn a little bigger (perspective). A scene therefore always renders
# the same, as a simulator does. Label: the slot of the target word's object.

UP = 3


def _edge_outline(shape: str, size: int) -> np.ndarray:
    yy, xx = np.mgrid[0:size, 0:size]
    c, r = (size - 1) / 2, size * 0.42
    if shape == "block":
        solid = (np.abs(yy - c) <= r) & (np.abs(xx - c) <= r)
    elif shape == "ball":
        solid = (yy - c) ** 2 + (xx - c) ** 2 <= r**2
    else:  # cylinder: a narrower upright body with elliptic top and bottom
        w, cap = 0.65 * r, 0.25 * r
        body = (np.abs(xx - c) <= w) & (np.abs(yy - c) <= 0.8 * r)
        top = ((xx - c) / w) ** 2 + ((yy - c + 0.8 * r) / cap) ** 2 <= 1
        bottom = ((xx - c) / w) ** 2 + ((yy - c - 0.8 * r) / cap) ** 2 <= 1
        solid = body | top | bottom
    inner = solid.copy()
    inner[1:, :] &= solid[:-1, :]
    inner[:-1, :] &= solid[1:, :]
    inner[:, 1:] &= solid[:, :-1]
    inner[:, :-1] &= solid[:, 1:]
    return solid & ~inner


def synthetic_localizer_data(rng: np.random.Generator, n_train: int = 144):
    """All 36 scenes x 6 target words -> (X_train, Y_train, X_test, Y_test, words_train, words_test)."""
    keep = {"red": 0.9, "green": 0.75, "blue": 0.6}
    table = np.zeros((20 * UP, 60 * UP), bool)
    table[15 * UP, :] = True                      # far table edge
    table[18 * UP, 10 * UP:50 * UP] = True        # near edge
    looks = {}
    for k in range(N_SLOTS):
        size = (12 + k) * UP
        for shape in SHAPES:
            outline = _edge_outline(shape, size)
            for colour in COLORS:
                looks[shape, colour, k] = outline & (rng.random(outline.shape) < keep[colour])
    X, Y, words = [], [], []
    for scene in all_scenes():
        fine = table.copy()
        for k, (shape, colour) in enumerate(zip(scene.shapes, scene.colors)):
            look = looks[shape, colour, k]
            top = 14 * UP - look.shape[0]
            left = k * 20 * UP + (20 * UP - look.shape[1]) // 2
            fine[top:top + look.shape[0], left:left + look.shape[1]] |= look
        image = fine.reshape(20, UP, 60, UP).mean(axis=(1, 3))
        for w, word in enumerate(OBJECT_WORDS):
            X.append(np.concatenate([image.ravel(), scene.color_code(), one_hot(w, len(OBJECT_WORDS))]))
            Y.append(one_hot(scene.slot_of(word), N_SLOTS))
            words.append(w)
    X, Y, words = np.array(X), np.array(Y), np.array(words)
    perm = rng.permutation(len(X))
    tr, te = perm[:n_train], perm[n_train:]
    return X[tr], Y[tr], X[te], Y[te], words[tr], words[te]


@pytest.fixture(scope="module")
def synthetic():
    return synthetic_localizer_data(np.random.default_rng(0))


def test_synthetic_data_has_the_real_shape(synthetic):
    X, Y, Xt, Yt, _, _ = synthetic
    assert X.shape == (144, N_IN) and Xt.shape == (72, N_IN)
    assert Y.shape == (144, 3) and np.all(Y.sum(1) == 1)
    assert 0.0 <= X[:, :1200].min() and X[:, :1200].max() <= 1.0
    assert np.all(X[:, 1200:1209].sum(1) == 3) and np.all(X[:, 1209:].sum(1) == 1)


# ----------------------------------------------------------------------------- a textbook reference


def textbook_fit(model: TargetLocalizer, X, Y, rng, epochs: int):
    """Back-propagation as in a textbook: every step uses the current weights.

    ``TargetLocalizer.fit`` must produce the same weights (it only reorders the
    arithmetic), for online and mini-batch steps, with and without momentum."""
    cfg = model.config
    B, eta, mu = cfg.batch_size, cfg.learning_rate, cfg.momentum
    params = [model.W1.copy(), model.b1.copy(), model.W2.copy(), model.b2.copy()]
    velocity = [np.zeros_like(p) for p in params]
    for _ in range(epochs):
        order = rng.permutation(len(X))
        for start in range(0, len(X), B):
            rows = order[start:start + B]
            x, y = X[rows], Y[rows]
            W1, b1, W2, b2 = params
            h = sigmoid(x @ W1 + b1)
            o = sigmoid(h @ W2 + b2)
            delta_o = (o - y) * o * (1 - o)
            delta_h = (delta_o @ W2.T) * h * (1 - h)
            grads = [x.T @ delta_h, delta_h.sum(0), h.T @ delta_o, delta_o.sum(0)]
            for p, v, g in zip(params, velocity, grads):
                v *= mu
                v -= eta / len(rows) * g
                p += v
    return params


@pytest.mark.parametrize(
    "batch_size, momentum, block",
    [(1, 0.0, 256), (1, 0.9, 256), (2, 0.0, 256), (5, 0.0, 256), (7, 0.5, 256), (1, 0.5, 16), (6, 0.3, 20)],
)
def test_fit_is_exactly_textbook_backprop(synthetic, monkeypatch, batch_size, momentum, block):
    monkeypatch.setattr(tl, "BLOCK_PATTERNS", block)  # small blocks exercise the fold between blocks
    X, Y = synthetic[0][:60], synthetic[1][:60]
    cfg = LocalizerConfig(epochs=3, batch_size=batch_size, momentum=momentum, learning_rate=0.3)
    fast = TargetLocalizer(N_IN, 3, cfg, np.random.default_rng(3))
    slow = TargetLocalizer(N_IN, 3, cfg, np.random.default_rng(3))
    W0 = fast.W1.copy()
    fast.fit(X, Y, np.random.default_rng(4))
    reference = textbook_fit(slow, X, Y, np.random.default_rng(4), epochs=3)
    for name, got, want in zip(("W1", "b1", "W2", "b2"), (fast.W1, fast.b1, fast.W2, fast.b2), reference):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=name)
    assert np.abs(fast.W1 - W0).max() > 1e-4  # it did learn something


# ----------------------------------------------------------------------------- gradients


def test_gradients_match_finite_differences():
    rng = np.random.default_rng(7)
    model = TargetLocalizer(5, 3, LocalizerConfig(hidden=4, init_scale=1.0), rng)
    X = rng.normal(size=(7, 5))
    Y = np.eye(3)[rng.integers(0, 3, size=7)]

    def error() -> float:
        return 0.5 * float(np.sum((model.forward(X) - Y) ** 2))

    analytic = model.gradients(X, Y)
    eps = 1e-6
    for name in ("W1", "b1", "W2", "b2"):
        param = getattr(model, name)
        numeric = np.zeros_like(param)
        for idx in np.ndindex(param.shape):
            keep = param[idx]
            param[idx] = keep + eps
            up = error()
            param[idx] = keep - eps
            down = error()
            param[idx] = keep
            numeric[idx] = (up - down) / (2 * eps)
        rel = np.abs(analytic[name] - numeric) / np.maximum(np.abs(analytic[name]) + np.abs(numeric), 1e-8)
        assert rel.max() < 1e-6, (name, rel.max())


# ----------------------------------------------------------------------------- learning


def test_learns_xor():
    X = np.array([[0, 0], [0, 1], [1, 0], [1, 1]], float)
    Y = np.eye(2)[[0, 1, 1, 0]]
    cfg = LocalizerConfig(hidden=4, epochs=500, learning_rate=2.0, init_scale=1.0)
    model = TargetLocalizer(2, 2, cfg, np.random.default_rng(0))
    history = model.fit(X, Y, np.random.default_rng(1))
    assert model.accuracy(X, Y) == 1.0
    assert history["train_loss"][-1] < 0.02 < history["train_loss"][0]


def test_learns_a_linearly_separable_map():
    rng = np.random.default_rng(5)
    X = rng.uniform(0, 1, size=(90, 8))
    scores = X @ rng.normal(size=(8, 3))
    Y = np.eye(3)[np.argmax(scores, axis=1)]
    cfg = LocalizerConfig(hidden=10, epochs=60, learning_rate=0.5, init_scale=0.5)
    model = TargetLocalizer(8, 3, cfg, np.random.default_rng(6))
    model.fit(X, Y, np.random.default_rng(7))
    assert model.accuracy(X, Y) >= 0.95


def test_learns_the_synthetic_localizer_task(synthetic):
    # Default config; 200 of the 600 epochs to keep the test fast. With these seeds
    # it reaches 1.0 on the training inputs and 68/72 = 0.944 on the test inputs
    # (the same at 600 epochs); the bar leaves room for 4 more misses.
    X, Y, Xt, Yt, _, words_test = synthetic
    model = TargetLocalizer(N_IN, 3, LocalizerConfig(epochs=200), np.random.default_rng(1))
    history = model.fit(X, Y, np.random.default_rng(2), Xt, Yt)
    assert history["train_accuracy"][-1] == 1.0
    assert history["test_accuracy"][-1] >= 0.88
    # the history, tracked without forming W1, agrees with the final weights
    assert model.loss(X, Y) == pytest.approx(history["train_loss"][-1], rel=1e-9)
    assert model.accuracy(Xt, Yt) == history["test_accuracy"][-1]
    breakdown = error_breakdown(model, Xt, Yt, words_test)
    assert breakdown["accuracy"] == history["test_accuracy"][-1]
    assert breakdown["by_kind"]["color"]["n"] + breakdown["by_kind"]["shape"]["n"] == 72


# ----------------------------------------------------------------------------- determinism


def test_same_seed_same_bits_different_seed_different_weights(synthetic):
    X, Y, Xt, Yt = synthetic[:4]
    cfg = LocalizerConfig(epochs=5)

    def train(seed: int):
        model = TargetLocalizer(N_IN, 3, cfg, np.random.default_rng(seed))
        history = model.fit(X, Y, np.random.default_rng(seed + 1), Xt, Yt)
        return model, history

    a, ha = train(10)
    b, hb = train(10)
    c, _ = train(11)
    for name in ("W1", "b1", "W2", "b2"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert ha == hb
    assert not np.array_equal(a.W1, c.W1)


def test_fit_leaves_global_numpy_random_alone(synthetic):
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    model = TargetLocalizer(N_IN, 3, LocalizerConfig(epochs=1), np.random.default_rng(0))
    model.fit(synthetic[0], synthetic[1], np.random.default_rng(1))
    assert np.array_equal(np.random.get_state()[1], before)


def test_interrupted_fit_leaves_the_weights_alone(synthetic):
    model = TargetLocalizer(N_IN, 3, LocalizerConfig(epochs=5), np.random.default_rng(0))
    before = [p.copy() for p in (model.W1, model.b1, model.W2, model.b2)]

    def stop(epoch: int) -> None:
        if epoch == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        model.fit(synthetic[0], synthetic[1], np.random.default_rng(1), progress=stop)
    for old, new in zip(before, (model.W1, model.b1, model.W2, model.b2)):
        assert np.array_equal(old, new)


# ----------------------------------------------------------------------------- interface


def test_shapes_single_pattern_and_history(synthetic):
    X, Y, Xt, Yt = synthetic[:4]
    model = TargetLocalizer(N_IN, 3, LocalizerConfig(epochs=4), np.random.default_rng(0))
    assert model.hidden(X).shape == (144, 50)
    assert model.hidden(X[0]).shape == (50,)
    assert model.forward(X).shape == (144, 3) and model.forward(X[0]).shape == (3,)
    assert isinstance(model.predict(X[0]), int)
    assert model.predict(X).dtype.kind == "i"
    np.testing.assert_allclose(model.hidden(X[3]), model.hidden(X)[3])
    seen = []
    history = model.fit(X, Y, np.random.default_rng(1), Xt, Yt, progress=seen.append)
    assert seen == [1, 2, 3, 4]
    assert {k: len(v) for k, v in history.items()} == {"train_loss": 4, "train_accuracy": 4, "test_accuracy": 4}
    assert "test_accuracy" not in model.fit(X, Y, np.random.default_rng(1))
    with pytest.raises(ValueError, match="both X_test and Y_test"):
        model.fit(X, Y, np.random.default_rng(1), X_test=Xt)
    with pytest.raises(ValueError, match="1215 values"):
        model.forward(np.zeros((2, 1200)))
    with pytest.raises(ValueError, match="targets"):
        model.fit(X, Y[:, :2], np.random.default_rng(1))


def test_config_validate_rejects_out_of_range_values():
    LocalizerConfig().validate()
    bad = {
        "learning_rate": -0.1,
        "hidden": 0,
        "epochs": 0,
        "batch_size": 0,
        "init_scale": 0.0,
        "momentum": 1.0,
    }
    for key, value in bad.items():
        with pytest.raises(ValueError, match=key):
            LocalizerConfig(**{key: value}).validate()
    with pytest.raises(ValueError, match="hidden"):
        LocalizerConfig(hidden=True).validate()
    with pytest.raises(ValueError, match="learning_rate"):
        LocalizerConfig(learning_rate=float("nan")).validate()
    with pytest.raises(ValueError, match="hidden"):
        TargetLocalizer(3, 2, LocalizerConfig(hidden=2.5), np.random.default_rng(0))
    with pytest.raises(ValueError, match="unknown localizer config key"):
        LocalizerConfig.from_dict({"hiden": 50})
    assert LocalizerConfig.from_dict({"hidden": 7}).hidden == 7


# ----------------------------------------------------------------------------- files


def test_save_load_round_trip(tmp_path, synthetic):
    X = synthetic[0]
    cfg = LocalizerConfig(epochs=2, learning_rate=0.2)
    model = TargetLocalizer(N_IN, 3, cfg, np.random.default_rng(0))
    model.fit(X, synthetic[1], np.random.default_rng(1))
    path = tmp_path / "localizer.npz"
    model.save(path)
    assert [p.name for p in tmp_path.iterdir()] == ["localizer.npz"]  # no temporary file left behind
    loaded = TargetLocalizer.load(path, n_in=N_IN)
    assert np.array_equal(loaded.forward(X), model.forward(X))
    assert np.array_equal(loaded.hidden(X), model.hidden(X))
    assert loaded.config == cfg
    model.save(path)  # overwriting is fine


def test_load_rejects_bad_files(tmp_path):
    model = TargetLocalizer(6, 3, LocalizerConfig(hidden=4), np.random.default_rng(0))
    good = tmp_path / "good.npz"
    model.save(good)

    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"this is not a zip file")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[:200])

    with np.load(good) as z:
        arrays = dict(z)
    missing = tmp_path / "missing.npz"
    np.savez(missing, **{k: v for k, v in arrays.items() if k != "W2"})
    wrong_shape = tmp_path / "wrong_shape.npz"
    np.savez(wrong_shape, **{**arrays, "b1": np.zeros(5)})

    cases = [
        (tmp_path / "absent.npz", "not found"),
        (corrupt, "not a readable"),
        (truncated, "not a readable"),
        (missing, "lacks W2"),
        (wrong_shape, "inconsistent shapes"),
    ]
    for path, message in cases:
        with pytest.raises(ValueError, match=message) as info:
            TargetLocalizer.load(path)
        assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="takes 6 inputs, expected 1215"):
        TargetLocalizer.load(good, n_in=1215)


# ----------------------------------------------------------------------------- error breakdown


def test_error_breakdown_counts_by_kind_word_slot():
    # A localizer that always says "left": right on left targets, wrong on the rest.
    model = TargetLocalizer(4, 3, LocalizerConfig(hidden=2), np.random.default_rng(0))
    model.W1[:] = 0.0
    model.W2[:] = 0.0
    model.b2[:] = [1.0, 0.0, 0.0]
    words = np.array([OBJECT_WORDS.index(w) for w in ("red", "red", "ball", "block", "green")])
    slots = np.array([0, 1, 0, 2, 1])
    X, Y = np.zeros((5, 4)), np.eye(3)[slots]
    eb = error_breakdown(model, X, Y, words, slots)
    assert eb["n"] == 5 and eb["accuracy"] == pytest.approx(0.4)
    assert eb["by_kind"]["color"] == {"n": 3, "accuracy": pytest.approx(1 / 3)}
    assert eb["by_kind"]["shape"] == {"n": 2, "accuracy": 0.5}
    assert eb["by_word"]["red"] == {"n": 2, "accuracy": 0.5}
    assert eb["by_word"]["blue"] == {"n": 0, "accuracy": None}
    assert eb["by_slot"] == {
        "left": {"n": 2, "accuracy": 1.0},
        "middle": {"n": 2, "accuracy": 0.0},
        "right": {"n": 1, "accuracy": 0.0},
    }
    assert eb["confusion_matrix"] == [[2, 0, 0], [2, 0, 0], [1, 0, 0]]
    assert eb["confusions"] == [
        {"true": "middle", "predicted": "left", "count": 2},
        {"true": "right", "predicted": "left", "count": 1},
    ]
    assert eb["failed"] == [1, 3, 4]
    with pytest.raises(ValueError, match="disagrees"):
        error_breakdown(model, X, Y, words, np.zeros(5, int))



# ----------------------------------------------------------------------------- the rules at their edges


def test_from_dict_names_every_unknown_key_and_the_known_ones():
    with pytest.raises(ValueError) as err:
        LocalizerConfig.from_dict({"zeta": 1, "alpha": 2, "hidden": 3})
    assert str(err.value) == ("unknown localizer config key(s): alpha, zeta; expected batch_size, epochs, hidden, "
                              "init_scale, learning_rate, momentum")


def test_a_localizer_of_one_input_and_one_output():
    model = TargetLocalizer(1, 1, LocalizerConfig(hidden=2), np.random.default_rng(0))
    assert model.forward(np.ones((3, 1))).shape == (3, 1)
    for n_in, n_out in ((0, 3), (3, 0), (0, 0)):
        with pytest.raises(ValueError) as err:
            TargetLocalizer(n_in, n_out, LocalizerConfig(), np.random.default_rng(0))
        assert str(err.value) == f"a localizer needs n_in >= 1 and n_out >= 1, got {n_in} and {n_out}"


def test_initial_weights_are_uniform_within_the_scale():
    model = TargetLocalizer(300, 200, LocalizerConfig(hidden=400, init_scale=0.5), np.random.default_rng(0))
    for name in ("W1", "b1", "W2", "b2"):
        w = getattr(model, name)
        assert np.all(np.abs(w) <= 0.5), name
        assert w.min() < -0.45 and w.max() > 0.45, name  # both signs, the whole range


def test_predict_of_one_pattern_is_its_largest_output():
    model = TargetLocalizer(4, 3, LocalizerConfig(hidden=2), np.random.default_rng(0))
    model.W2[:] = 0.0
    model.b2[:] = [0.0, 0.0, 1.0]
    assert model.predict(np.zeros(4)) == 2 and isinstance(model.predict(np.zeros(4)), int)
    assert model.predict(np.zeros((2, 4))).tolist() == [2, 2]


def test_fit_needs_both_test_arrays_word_for_word(synthetic):
    model = TargetLocalizer(N_IN, 3, LocalizerConfig(epochs=1), np.random.default_rng(0))
    with pytest.raises(ValueError) as err:
        model.fit(synthetic[0][:4], synthetic[1][:4], np.random.default_rng(1), X_test=synthetic[0][:2])
    assert str(err.value) == "give both X_test and Y_test, or neither"


def _saved(tmp_path, hidden: int = 4, n_in: int = 6, n_out: int = 3) -> dict:
    TargetLocalizer(n_in, n_out, LocalizerConfig(hidden=hidden), np.random.default_rng(0)).save(tmp_path / "good.npz")
    with np.load(tmp_path / "good.npz") as z:
        return dict(z)


def _load_error(tmp_path, name: str, arrays: dict, **load) -> str:
    path = tmp_path / f"{name}.npz"
    np.savez(path, **arrays)
    with pytest.raises(ValueError) as err:
        TargetLocalizer.load(path, **load)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    return message[len(f"{path}: "):]


def test_load_messages_word_for_word(tmp_path):
    arrays = _saved(tmp_path)
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"this is not a zip file")
    with pytest.raises(ValueError) as err:
        TargetLocalizer.load(corrupt)
    assert str(err.value) == f"{corrupt}: not a readable localizer file (ValueError)"  # nor .npy: numpy refuses to unpickle it
    with pytest.raises(ValueError) as err:
        TargetLocalizer.load(tmp_path / "absent.npz")
    assert str(err.value) == f"localizer weights not found: {tmp_path / 'absent.npz'}"
    lacking = {k: v for k, v in arrays.items() if k not in ("W2", "b2")}
    assert _load_error(tmp_path, "lacking", lacking) == "localizer file lacks W2, b2"
    assert _load_error(tmp_path, "future", {**arrays, "format": np.array("actionwords.localizer/2")}) == (
        "format 'actionwords.localizer/2' is not 'actionwords.localizer/1'")
    message = _load_error(tmp_path, "bad_config", {**arrays, "config": np.array('{"hidden": 0}')})
    assert message == "bad localizer config (localizer.hidden must be an integer >= 1, got 0)"
    for name in ("W1", "b1", "W2", "b2"):
        as_ints = {**arrays, name: np.zeros(arrays[name].shape, dtype=int)}
        assert _load_error(tmp_path, f"int_{name}", as_ints) == f"{name} is not an array of finite floats"
        with_nan = arrays[name].copy()
        with_nan.flat[0] = np.nan
        assert _load_error(tmp_path, f"nan_{name}", {**arrays, name: with_nan}) == (
            f"{name} is not an array of finite floats")
    assert _load_error(tmp_path, "flat_W1", {**arrays, "W1": arrays["W1"].ravel()}) == (
        "W1 and W2 must be matrices, got shapes (24,) and (4, 3)")
    assert _load_error(tmp_path, "flat_W2", {**arrays, "W2": arrays["W2"].ravel()}) == (
        "W1 and W2 must be matrices, got shapes (6, 4) and (12,)")
    assert _load_error(tmp_path, "n_out", arrays, n_out=5) == "localizer has 3 outputs, expected 5"
    assert TargetLocalizer.load(tmp_path / "n_out.npz", n_in=6, n_out=3).n_out == 3


def test_load_checks_each_shape_against_the_others_and_the_config(tmp_path):
    arrays = _saved(tmp_path)
    wider = _saved(tmp_path, hidden=5)  # consistent arrays of 5 hidden units, under a config of 4
    cases = {
        "hidden": {**wider, "config": arrays["config"]},
        "W2_rows": {**arrays, "W2": np.zeros((5, 3))},
        "b1": {**arrays, "b1": np.zeros(5)},
        "b2": {**arrays, "b2": np.zeros(2)},
    }
    for name, case in cases.items():
        message = _load_error(tmp_path, name, case)
        assert message.startswith("inconsistent shapes W1 ") and message.endswith("(config hidden=4)"), name


def test_a_file_of_single_precision_loads_as_double(tmp_path):
    arrays = _saved(tmp_path)
    np.savez(tmp_path / "single.npz", **{k: (v.astype(np.float32) if v.dtype == np.float64 else v)
                                         for k, v in arrays.items()})
    model = TargetLocalizer.load(tmp_path / "single.npz")
    for name in ("W1", "b1", "W2", "b2"):
        assert getattr(model, name).dtype == np.float64, name
        np.testing.assert_array_equal(getattr(model, name), arrays[name].astype(np.float32).astype(np.float64))


def test_a_file_that_needs_pickle_is_refused(tmp_path):
    arrays = _saved(tmp_path)
    message = _load_error(tmp_path, "pickled", {**arrays, "W1": arrays["W1"].astype(object)})
    assert message == "not a readable localizer file (ValueError)"


def test_error_breakdown_names_other_outputs_and_unknown_words():
    # two outputs (not the table's three slots) and a word index past the paper's six words
    model = TargetLocalizer(4, 2, LocalizerConfig(hidden=2), np.random.default_rng(0))
    model.W1[:] = 0.0
    model.W2[:] = 0.0
    model.b2[:] = [0.0, 1.0]
    eb = error_breakdown(model, np.zeros((3, 4)), np.eye(2)[[0, 1, 0]], [[0], [6], [3]], [[0], [1], [0]])
    assert eb["by_slot"] == {"0": {"n": 2, "accuracy": 0.0}, "1": {"n": 1, "accuracy": 1.0}}
    assert eb["confusions"] == [{"true": "0", "predicted": "1", "count": 2}]
    assert eb["by_word"][OBJECT_WORDS[0]] == {"n": 1, "accuracy": 0.0}
    assert eb["by_kind"] == {"color": {"n": 1, "accuracy": 0.0}, "shape": {"n": 1, "accuracy": 0.0}}  # "6": neither
    assert all(type(v) is int for row in eb["confusion_matrix"] for v in row)
    assert eb["confusion_matrix"] == [[0, 2], [0, 1]]


def test_error_breakdown_of_no_rows_and_its_messages():
    model = TargetLocalizer(4, 3, LocalizerConfig(hidden=2), np.random.default_rng(0))
    eb = error_breakdown(model, np.zeros((0, 4)), np.zeros((0, 3)), [])
    assert eb["n"] == 0 and eb["accuracy"] is None and eb["failed"] == []
    X, Y = np.zeros((2, 4)), np.eye(3)[[0, 1]]
    with pytest.raises(ValueError) as err:
        error_breakdown(model, X, Y, [0, 1], [0, 2])
    assert str(err.value) == "slot_index disagrees with the one-hot targets Y"
    with pytest.raises(ValueError) as err:
        error_breakdown(model, X, Y, [0, 1, 2])
    assert str(err.value) == "word_index has 3 entries for 2 rows"
