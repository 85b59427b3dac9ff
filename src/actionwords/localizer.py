"""Target localizer (TL): an MLP ``n_in-H-n_out`` with sigmoid units everywhere.

Maps ``[IMAGE (1200), COLOR (9), TARGET (6)]`` onto ``POSITION`` (one-hot over
left/middle/right), trained by plain error back-propagation of the squared
error (Farkas 2011: 1215-50-3, 600 epochs, about 95% on the test third). Its
hidden layer (TL-HID) is an input of the action namer.

Notation (row vectors, one pattern per row of ``X``)::

    h = f(x W1 + b1)            hidden layer, TL-HID          (H,)
    o = f(h W2 + b2)            output layer, POSITION        (n_out,)
    f(z) = 1 / (1 + exp(-z))    logistic sigmoid, f' = f (1 - f)
    E = 1/2 sum_n sum_k (o_nk - y_nk)^2

Delta rule (back-propagation)::

    delta_o = (o - y) * o * (1 - o)             (n_out,)
    delta_h = (delta_o W2^T) * h * (1 - h)      (H,)
    dE/dW2 = h^T delta_o     dE/db2 = delta_o
    dE/dW1 = x^T delta_h     dE/db1 = delta_h

Update, with learning rate ``eta`` and momentum ``mu`` (``mu = 0``: plain
gradient descent), for each parameter ``W`` and its gradient ``g`` averaged
over the patterns of one step (``batch_size`` patterns; 1 = online)::

    V <- mu V - eta g
    W <- W + V

See ``docs/localizer.md`` for the choice of defaults and for why ``fit`` is
fast although it is exactly online back-propagation.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, fields
from typing import Callable

import numpy as np

from .checks import is_int, is_real
from .fileio import write_npz
from .lexicon import DEFAULT_VOCABULARY, Vocabulary

FORMAT = "actionwords.localizer/1"


@dataclass
class LocalizerConfig:
    hidden: int = 50
    """H, hidden units (paper: 50)."""
    epochs: int = 600
    """passes over the training set (paper: 600)."""
    learning_rate: float = 0.5
    """eta. One online step moves the pattern's own hidden net input by about
    eta |x|^2 delta_h; with |x|^2 of about 20 (area-averaged edges + 4 code ones)
    0.5 fits the training set and generalises; once eta |x|^2 passes about 50
    hidden units saturate and the training set is no longer fitted (docs/localizer.md)."""
    init_scale: float = 0.5
    """initial weights and biases ~ uniform(-s, s). Large enough that hidden net
    inputs start spread over the sigmoid's curved range (std about s |x| / sqrt(3)
    = 1) and the COLOR/TARGET weights start far from symmetric; much smaller
    scales memorise the scenes instead of generalising (docs/localizer.md)."""
    batch_size: int = 1
    """1 = online back-prop (the paper's "standard error back-propagation");
    > 1 = mini-batch, one step per batch with the batch-mean gradient."""
    momentum: float = 0.0
    """mu in [0, 1); 0 = plain back-propagation."""

    def validate(self) -> None:
        """Raise ``ValueError`` naming the key of the first out-of-range value."""

        for key in ("hidden", "epochs", "batch_size"):
            v = getattr(self, key)
            if not is_int(v) or v < 1:
                raise ValueError(f"localizer.{key} must be an integer >= 1, got {v!r}")
        for key in ("learning_rate", "init_scale"):
            v = getattr(self, key)
            if not is_real(v) or v <= 0:
                raise ValueError(f"localizer.{key} must be a finite number > 0, got {v!r}")
        if not is_real(self.momentum) or not 0.0 <= self.momentum < 1.0:
            raise ValueError(f"localizer.momentum must be a number in [0, 1), got {self.momentum!r}")

    @classmethod
    def from_dict(cls, d: dict) -> "LocalizerConfig":
        """Build and validate from a plain dict; unknown keys are a ``ValueError``."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown localizer config key(s): {', '.join(unknown)}; expected {', '.join(sorted(known))}")
        config = cls(**d)
        config.validate()
        return config


def sigmoid(z: np.ndarray) -> np.ndarray:
    """f(z) = 1 / (1 + exp(-z)), written as (1 + tanh(z/2)) / 2: no overflow for large |z|."""
    return 0.5 + 0.5 * np.tanh(0.5 * z)


BLOCK_PATTERNS = 128
"""Patterns per block of ``fit``. A step costs O(block * H); the block's coupling
matrix is block x block. 128 covers the paper's 144 training inputs in two blocks."""

SERIAL_PRODUCT = 1 << 18
"""Largest matrix product (multiply-adds) ``serial_matmul`` hands to BLAS in one call."""


def serial_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b``, in row chunks of at most SERIAL_PRODUCT multiply-adds.

    OpenBLAS computes products that small on the calling thread. Inside the
    training loop that matters: on a small, busy machine, handing each epoch's
    few products to worker threads made training 2-3x slower (the workers spin
    and compete with the loop for the cores), and there is no NumPy-only way to
    switch the threads off."""
    chunk = max(1, SERIAL_PRODUCT // max(1, a.shape[1] * b.shape[1]))
    if a.shape[0] <= chunk:
        return a @ b
    out = np.empty((a.shape[0], b.shape[1]))
    for i in range(0, a.shape[0], chunk):
        np.matmul(a[i:i + chunk], b, out=out[i:i + chunk])
    return out


class _Schedule:
    """Step weights of a block of n patterns, B per step (see ``TargetLocalizer._block``).

    step[q]       the step of row q;  rate[q] = eta / |R_step(q)|
    a_u, c_k      a_u = mu + ... + mu^u,  c_k = 1 + mu + ... + mu^(k-1)
    coupling      [p, q] = c_{u(p)-u(q)} rate[q] where u(q) < u(p), else 0
    w_W, w_V      weight of row q's delta in the block's change of W and of V:
                  c_{S-u(q)} rate[q] and mu^(S-1-u(q)) rate[q]
    a_S, mu_S     a_S and mu^S, S = number of steps
    """

    def __init__(self, n: int, B: int, eta: float, mu: float):
        self.B, self.eta, self.mu = B, eta, mu
        step = np.arange(n) // B
        self.n_steps = S = int(step[-1]) + 1
        rate = eta / np.bincount(step)[step]
        powers = mu ** np.arange(S + 1)                       # mu^0 .. mu^S
        a = np.concatenate([[0.0], np.cumsum(powers[1:])])    # a_0 .. a_S
        c = np.concatenate([[0.0], np.cumsum(powers[:-1])])   # c_0 .. c_S
        lag = step[:, None] - step[None, :]
        self.coupling = np.where(lag > 0, c[np.clip(lag, 0, S)], 0.0) * rate[None, :]
        self.a_row = a[step]
        self.w_W = c[S - step] * rate
        self.w_V = powers[S - 1 - step] * rate
        self.a_S, self.mu_S = float(a[S]), float(powers[S])


class TargetLocalizer:
    """MLP n_in-H-n_out, sigmoid units everywhere, squared-error back-propagation."""

    def __init__(self, n_in: int, n_out: int, config: LocalizerConfig, rng: np.random.Generator):
        config.validate()
        if int(n_in) < 1 or int(n_out) < 1:
            raise ValueError(f"a localizer needs n_in >= 1 and n_out >= 1, got {n_in} and {n_out}")
        self.n_in, self.n_out, self.config = int(n_in), int(n_out), config
        s, H = config.init_scale, config.hidden
        self.W1 = rng.uniform(-s, s, (self.n_in, H))
        self.b1 = rng.uniform(-s, s, H)
        self.W2 = rng.uniform(-s, s, (H, self.n_out))
        self.b2 = rng.uniform(-s, s, self.n_out)

    # ------------------------------------------------------------------ forward

    def _inputs(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim not in (1, 2) or X.shape[-1] != self.n_in:
            raise ValueError(f"localizer input must have {self.n_in} values per pattern, got shape {X.shape}")
        return X

    def hidden(self, X) -> np.ndarray:
        """TL-HID: h = f(x W1 + b1); (N, H) for (N, n_in), (H,) for one pattern (n_in,)."""
        return sigmoid(self._inputs(X) @ self.W1 + self.b1)

    def forward(self, X) -> np.ndarray:
        """o = f(f(x W1 + b1) W2 + b2); (N, n_out), or (n_out,) for one pattern."""
        return sigmoid(self.hidden(X) @ self.W2 + self.b2)

    def predict(self, X) -> np.ndarray:
        """The winning output unit (the slot): int array (N,), or an int for one pattern."""
        o = self.forward(X)
        return int(np.argmax(o)) if o.ndim == 1 else np.argmax(o, axis=1)

    def accuracy(self, X, Y) -> float:
        """Share of patterns whose winning output is the one-hot target's unit."""
        X = np.atleast_2d(self._inputs(X))
        return self._scores(X, self._targets(Y, len(X)))[1]

    def loss(self, X, Y) -> float:
        """Mean over patterns of 1/2 sum_k (o_k - y_k)^2."""
        X = np.atleast_2d(self._inputs(X))
        return self._scores(X, self._targets(Y, len(X)))[0]

    def _scores(self, X: np.ndarray, Y: np.ndarray) -> tuple[float, float]:
        """(loss, accuracy) from one forward pass."""
        o = self.forward(X)
        return float(0.5 * np.sum((o - Y) ** 2) / len(X)), float(np.mean(np.argmax(o, 1) == np.argmax(Y, 1)))

    def _targets(self, Y, n: int) -> np.ndarray:
        Y = np.atleast_2d(np.asarray(Y, dtype=np.float64))
        if Y.shape != (n, self.n_out):
            raise ValueError(f"localizer targets must have shape ({n}, {self.n_out}), got {Y.shape}")
        return Y

    # ----------------------------------------------------------------- gradients

    def gradients(self, X, Y) -> dict[str, np.ndarray]:
        """dE/dW1, dE/db1, dE/dW2, dE/db2 of E = 1/2 sum_n sum_k (o_nk - y_nk)^2 (a sum, not a mean)."""
        X = np.atleast_2d(self._inputs(X))
        Y = self._targets(Y, len(X))
        h = self.hidden(X)
        o = sigmoid(h @ self.W2 + self.b2)
        delta_o = (o - Y) * o * (1.0 - o)
        delta_h = (delta_o @ self.W2.T) * h * (1.0 - h)
        return {
            "W1": X.T @ delta_h,
            "b1": delta_h.sum(axis=0),
            "W2": h.T @ delta_o,
            "b2": delta_o.sum(axis=0),
        }

    # ------------------------------------------------------------------ training

    def fit(
        self,
        X,
        Y,
        rng: np.random.Generator,
        X_test=None,
        Y_test=None,
        progress: Callable[[int], object] | None = None,
    ) -> dict[str, list[float]]:
        """Back-propagation for ``config.epochs`` epochs, patterns shuffled by ``rng`` every epoch.

        One step per ``batch_size`` patterns (1: online), with the update of the
        module docstring. Returns the history, one value per epoch, measured
        after the epoch: ``train_loss`` (see ``loss``), ``train_accuracy`` and,
        when a test set is given, ``test_accuracy``. ``progress(epoch)`` is
        called after each epoch with the number of epochs done (1, 2, ...).

        Exactly online back-prop (a test compares it with a textbook loop), but
        arranged so that a step does not touch the 1215 x 50 matrix W1. Fold b1
        into W1 as the weight of a constant input, xa = [x 1], W1a = [W1; b1].
        Every update of W1a is a sum of xa_q^T delta_q over training inputs, so

            W1a = W1a(0) + Xa^T A          (A: N x H, a row per training pattern)
            NET = Za W1a = Za W1a(0) + (Za Xa^T) A

        where NET holds the hidden net inputs of the tracked patterns Za (the
        training inputs, then the test inputs). With the Gram matrix Za Xa^T
        fixed, NET is kept current without ever forming W1a; W1 is formed once,
        at the end. Steps come in blocks of about BLOCK_PATTERNS patterns: inside
        a block a pattern's net input is its NET row at the block start plus the
        effect of the block's earlier steps (``_block``); after the block NET and
        A take in all of its deltas with one product. The model's weights change
        only when ``fit`` returns.
        """
        cfg = self.config
        cfg.validate()
        X = np.atleast_2d(self._inputs(X))
        Y = self._targets(Y, len(X))
        if (X_test is None) != (Y_test is None):
            raise ValueError("give both X_test and Y_test, or neither")
        has_test = X_test is not None
        N, H, B, eta, mu = len(X), cfg.hidden, cfg.batch_size, cfg.learning_rate, cfg.momentum

        Xa = np.hstack([X, np.ones((N, 1))])
        Za = Xa
        if has_test:
            X_test = np.atleast_2d(self._inputs(X_test))
            Y_test = self._targets(Y_test, len(X_test))
            Za = np.vstack([Xa, np.hstack([X_test, np.ones((len(X_test), 1))])])
        W1a0 = np.vstack([self.W1, self.b1])
        gram = serial_matmul(Za, Xa.T)                # (M, N): xa_p . xa_q
        NET = serial_matmul(Za, W1a0)                 # (M, H): hidden net inputs, kept current
        A = np.zeros((N, H))
        # Momentum V of W1a stays in the same span: V = Xa^T Av, Za V = NETV.
        Av, NETV = np.zeros((N, H)), np.zeros_like(NET)
        W2, b2 = self.W2.copy(), self.b2.copy()
        V2, Vb2 = np.zeros_like(W2), np.zeros_like(b2)

        block = max(1, BLOCK_PATTERNS // B) * B       # whole batches
        schedules: dict[int, _Schedule] = {}
        history: dict[str, list[float]] = {"train_loss": [], "train_accuracy": []}
        if has_test:
            history["test_accuracy"] = []
        for epoch in range(1, cfg.epochs + 1):
            order = rng.permutation(N)
            for start in range(0, N, block):
                rows = order[start:start + block]
                if len(rows) not in schedules:
                    schedules[len(rows)] = _Schedule(len(rows), B, eta, mu)
                s = schedules[len(rows)]
                net0 = (NET[rows] + s.a_row[:, None] * NETV[rows]) if mu else NET[rows]
                K = -gram[np.ix_(rows, rows)] * s.coupling
                D, W2, b2, V2, Vb2 = self._block(net0, K, Y[rows], s, W2, b2, V2, Vb2)
                # Fold the block in. Over the block,
                #   W1a gains  a_S V - sum_q w_W[q] xa_q^T delta_q,   V becomes  mu^S V - sum_q w_V[q] xa_q^T delta_q;
                # NET and A follow (Za W1a = NET, W1a = W1a(0) + Xa^T A), as do NETV and Av.
                if mu:
                    NET += s.a_S * NETV
                    A += s.a_S * Av
                    NETV = s.mu_S * NETV - serial_matmul(gram[:, rows], s.w_V[:, None] * D)
                    Av *= s.mu_S
                    Av[rows] -= s.w_V[:, None] * D
                NET -= serial_matmul(gram[:, rows], s.w_W[:, None] * D)
                A[rows] -= s.w_W[:, None] * D
            o = sigmoid(sigmoid(NET) @ W2 + b2)
            history["train_loss"].append(float(0.5 * np.sum((o[:N] - Y) ** 2) / N))
            history["train_accuracy"].append(float(np.mean(np.argmax(o[:N], 1) == np.argmax(Y, 1))))
            if has_test:
                history["test_accuracy"].append(float(np.mean(np.argmax(o[N:], 1) == np.argmax(Y_test, 1))))
            if progress is not None:
                progress(epoch)
        W1a = W1a0 + serial_matmul(Xa.T, A)
        self.W1, self.b1 = np.ascontiguousarray(W1a[:-1]), W1a[-1].copy()
        self.W2, self.b2 = W2, b2
        return history

    @staticmethod
    def _block(net0, K, Y, s: "_Schedule", W2, b2, V2, Vb2):
        """The steps of one block: patterns in processing order, ``s.B`` per step.

        Step u covers rows R_u and applies V <- mu V + U_u, W <- W + V with
        U_u = -(eta / |R_u|) sum_{q in R_u} xa_q^T delta_q. Unrolled, the weights
        seen by step u are

            W_u = W_0 + a_u V_0 + sum_{s<u} c_{u-s} U_s,
            a_u = mu + ... + mu^u,   c_k = 1 + mu + ... + mu^(k-1),

        so pattern p in R_u has the hidden net input

            xa_p W_u = net0_p - sum_{s<u} c_{u-s} (eta/|R_s|) sum_{q in R_s} (xa_p . xa_q) delta_q
                     = net0_p + (K D)_p,

        net0_p = xa_p (W_0 + a_u V_0) and K = -Gram * coupling (zero unless q's
        step is before p's). The output layer (H x n_out, small) is updated
        directly. Returns the hidden deltas D (a row per pattern) and the
        output layer's new weights and momentum.
        """
        B, eta, mu, n = s.B, s.eta, s.mu, len(net0)
        D = np.zeros_like(net0)                           # delta_h of each row, filled in as we go
        W2, b2 = W2.copy(), b2.copy()
        for u in range(s.n_steps):
            if B == 1:  # online: pattern u alone, as 1-D vectors (cheaper than 1-row slices)
                h = sigmoid(net0[u] + K[u, :u] @ D[:u])
                o = sigmoid(h @ W2 + b2)
                delta_o = (o - Y[u]) * o * (1.0 - o)
                D[u] = (W2 @ delta_o) * h * (1.0 - h)
                grad_W2, grad_b2, lr = np.outer(h, delta_o), delta_o, eta
            else:       # mini-batch: rows lo..hi-1, batch-mean gradient
                lo, hi = u * B, min((u + 1) * B, n)
                h = sigmoid(net0[lo:hi] + K[lo:hi, :lo] @ D[:lo])
                o = sigmoid(h @ W2 + b2)
                delta_o = (o - Y[lo:hi]) * o * (1.0 - o)
                D[lo:hi] = (delta_o @ W2.T) * h * (1.0 - h)
                grad_W2, grad_b2, lr = h.T @ delta_o, delta_o.sum(axis=0), eta / (hi - lo)
            if mu:
                V2 = mu * V2 - lr * grad_W2
                Vb2 = mu * Vb2 - lr * grad_b2
                W2 += V2
                b2 += Vb2
            else:       # plain back-prop: no momentum terms
                W2 -= lr * grad_W2
                b2 -= lr * grad_b2
        return D, W2, b2, V2, Vb2

    # --------------------------------------------------------------- persistence

    def save(self, path) -> None:
        """Write W1, b1, W2, b2 and the config (JSON) to an .npz, atomically (tmp file + os.replace)."""
        write_npz(path, format=np.array(FORMAT), config=np.array(json.dumps(asdict(self.config))),
                  W1=self.W1, b1=self.b1, W2=self.W2, b2=self.b2)

    @classmethod
    def load(cls, path, n_in: int | None = None, n_out: int | None = None) -> "TargetLocalizer":
        """Read a file written by ``save``. Any problem (missing, corrupt, missing
        arrays, wrong shapes, an input size other than ``n_in``) is a ``ValueError``
        with a one-line message."""
        path = os.fspath(path)
        try:
            with open(path, "rb") as f, np.load(f, allow_pickle=False) as z:
                contents = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise ValueError(f"localizer weights not found: {path}") from None
        except Exception as e:
            raise ValueError(f"{path}: not a readable localizer file ({type(e).__name__})") from None
        missing = [k for k in ("format", "config", "W1", "b1", "W2", "b2") if k not in contents]
        if missing:
            raise ValueError(f"{path}: localizer file lacks {', '.join(missing)}")
        if str(contents["format"]) != FORMAT:
            raise ValueError(f"{path}: format {str(contents['format'])!r} is not {FORMAT!r}")
        try:
            config = LocalizerConfig.from_dict(json.loads(str(contents["config"])))
        except (ValueError, TypeError) as e:
            raise ValueError(f"{path}: bad localizer config ({e})") from None
        W1, b1, W2, b2 = (contents[k] for k in ("W1", "b1", "W2", "b2"))
        for name, arr in (("W1", W1), ("b1", b1), ("W2", W2), ("b2", b2)):
            if arr.dtype.kind != "f" or not np.all(np.isfinite(arr)):
                raise ValueError(f"{path}: {name} is not an array of finite floats")
        if W1.ndim != 2 or W2.ndim != 2:
            raise ValueError(f"{path}: W1 and W2 must be matrices, got shapes {W1.shape} and {W2.shape}")
        n_file_in, H = W1.shape
        n_file_out = W2.shape[1]
        if b1.shape != (H,) or W2.shape != (H, n_file_out) or b2.shape != (n_file_out,) or H != config.hidden:
            raise ValueError(
                f"{path}: inconsistent shapes W1 {W1.shape}, b1 {b1.shape}, W2 {W2.shape}, b2 {b2.shape} "
                f"(config hidden={config.hidden})"
            )
        if n_in is not None and n_file_in != n_in:
            raise ValueError(f"{path}: localizer takes {n_file_in} inputs, expected {n_in}")
        if n_out is not None and n_file_out != n_out:
            raise ValueError(f"{path}: localizer has {n_file_out} outputs, expected {n_out}")
        model = cls.__new__(cls)
        model.n_in, model.n_out, model.config = n_file_in, n_file_out, config
        model.W1, model.b1, model.W2, model.b2 = (np.array(a, dtype=np.float64) for a in (W1, b1, W2, b2))
        return model


def error_breakdown(model: TargetLocalizer, X, Y, word_index, slot_index=None,
                    vocab: Vocabulary = DEFAULT_VOCABULARY) -> dict:
    """Which inputs the localizer gets wrong.

    ``word_index``: the TARGET word of each row (index into ``vocab.object_words``);
    ``slot_index``: the true slot of each row (default: ``argmax Y``; must agree with Y).
    Returns plain JSON-ready values::

        {"n", "accuracy",
         "by_kind": {"color": {"n", "accuracy"}, "shape": {...}},
         "by_word": {"red": {"n", "accuracy"}, ...},
         "by_slot": {"left": {"n", "accuracy"}, ...},          # by true slot
         "confusion_matrix": [[count true i -> predicted j]],
         "confusions": [{"true", "predicted", "count"}, ...],   # off-diagonal, most frequent first
         "failed": [row indices]}

    ``accuracy`` is None for a group with no rows.
    """
    X = np.atleast_2d(np.asarray(X, dtype=np.float64))
    Y = np.atleast_2d(np.asarray(Y, dtype=np.float64))
    word_index = np.asarray(word_index, dtype=int).reshape(-1)
    true = np.argmax(Y, axis=1)
    if slot_index is not None:
        slot_index = np.asarray(slot_index, dtype=int).reshape(-1)
        if slot_index.shape != true.shape or np.any(slot_index != true):
            raise ValueError("slot_index disagrees with the one-hot targets Y")
    if word_index.shape != true.shape:
        raise ValueError(f"word_index has {word_index.size} entries for {len(true)} rows")
    pred = model.predict(X)
    correct = pred == true
    slots, words = vocab.slots, vocab.object_words
    slot_names = list(slots) if model.n_out == len(slots) else [str(i) for i in range(model.n_out)]

    def word_name(i: int) -> str:
        return words[i] if 0 <= i < len(words) else str(i)

    def group(mask: np.ndarray) -> dict:
        n = int(mask.sum())
        return {"n": n, "accuracy": float(correct[mask].mean()) if n else None}

    names = np.array([word_name(int(i)) for i in word_index])
    matrix = np.zeros((model.n_out, model.n_out), dtype=int)
    np.add.at(matrix, (true, pred), 1)
    confusions = [
        {"true": slot_names[i], "predicted": slot_names[j], "count": int(matrix[i, j])}
        for i in range(model.n_out) for j in range(model.n_out) if i != j and matrix[i, j]
    ]
    confusions.sort(key=lambda d: -d["count"])
    return {
        "n": int(len(true)),
        "accuracy": float(correct.mean()) if len(true) else None,
        "by_kind": {"color": group(np.isin(names, vocab.colors)), "shape": group(np.isin(names, vocab.shapes))},
        "by_word": {w: group(names == w) for w in words},
        "by_slot": {s: group(true == k) for k, s in enumerate(slot_names)},
        "confusion_matrix": matrix.tolist(),
        "confusions": confusions,
        "failed": [int(i) for i in np.flatnonzero(~correct)],
    }
