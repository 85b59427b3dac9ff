"""Action namer: an echo-state network from [AL-HID, TL-HID] to the two-word SENTENCE.

At every step ``t`` of an episode the namer reads
``u(t) = [AL-HID (40 actor hidden units, tanh), TL-HID (50 localizer hidden units, sigmoid)]``
and updates a reservoir of ``N`` units (Lukosevicius & Jaeger 2009; notation of reservoirpy)::

    x(0) = 0
    x(t) = (1 - lr) x(t-1) + lr f(W x(t-1) + Win u(t) + b)        f = identity (default) or tanh
    y(t) = Wout [1; x(t)]            (or Wout [1; x(t); u(t)] with include_input)

``W`` is sparse and random, rescaled to spectral radius ``sr``; ``Win`` is random and
scaled by ``input_scaling``; ``b`` is an optional input bias (zero by default, so the
default linear reservoir is exactly linear in its input). Only ``Wout`` is trained:
the readout features of all steps of all training episodes are stacked into one
matrix ``X`` and the static sentence code ``d`` (``Vocabulary.sentence_units``: the
run's verbs, 3 in the paper, then the 6 object words) is the target at every step::

    Wout^T = pinv(X) D                                   (ridge = 0, the paper's choice)
    Wout^T = (X^T X + ridge R)^-1 X^T D                  (ridge > 0; R = I with no penalty on the bias)

Time in the equations counts inputs from 1 (x(0) is the state before the first);
arrays, traces and metrics count steps from 0 (step s = after input s+1).
The namer "says" at each step the verb unit and the object-word unit with the
largest output. See docs/namer.md for the choices and why.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import lexicon
from .checks import is_int, is_real, one_line
from .fileio import write_npz

ACTIVATIONS = ("linear", "tanh")
#: the output units of a namer of the paper's vocabulary (a namer's own: ``ActionNamer.vocab``)
N_OUTPUTS = lexicon.N_SENTENCE_UNITS
VERB_SLICE = lexicon.DEFAULT_VOCABULARY.verb_slice
OBJECT_SLICE = lexicon.DEFAULT_VOCABULARY.object_slice
ACTIVE_THRESHOLD = 0.5  # an output unit above this is "on" (indecisiveness)
FILE_FORMAT = 1
BATCH_EPISODES = 1024  # episodes stepped together by states_batch


@dataclass
class NamerConfig:
    """Hyper-parameters of the echo-state namer (defaults: docs/namer.md)."""

    units: int = 50  # paper: 50 reservoir units
    activation: str = "linear"  # paper: linear units worked better than tanh
    spectral_radius: float = 0.5  # sr of W: short memory, words settle a few steps in (docs/namer.md)
    input_scaling: float = 0.1  # Win entries uniform in [-input_scaling, input_scaling]; keeps tanh unsaturated
    connectivity: float = 0.2  # fraction of nonzero W entries (about 10 per unit at 50 units)
    input_connectivity: float = 1.0  # fraction of nonzero Win entries: every unit sees every input
    bias_scaling: float = 0.0  # b entries uniform in [-bias_scaling, bias_scaling]; 0 = no input bias
    leak_rate: float = 1.0  # lr: 1 = plain ESN, as in the paper
    ridge: float = 0.0  # 0 -> pseudo-inverse (paper); > 0 -> ridge regression
    washout: int = 0  # steps at the start of each training episode left out of the readout fit
    include_input: bool = False  # readout also sees u(t): y = Wout [1; x; u]

    def validate(self) -> "NamerConfig":
        """Raise ``ValueError`` naming the first bad key; return self."""

        def fail(key: str, expected: str) -> None:
            raise ValueError(f"namer config: {key} must be {expected}, got {getattr(self, key)!r}")

        if not is_int(self.units) or self.units < 1:
            fail("units", "an integer >= 1")
        if self.activation not in ACTIVATIONS:
            fail("activation", f"one of {', '.join(ACTIVATIONS)}")
        if not is_real(self.spectral_radius) or self.spectral_radius <= 0:
            fail("spectral_radius", "a finite number > 0")
        if not is_real(self.input_scaling) or self.input_scaling <= 0:
            fail("input_scaling", "a finite number > 0")
        if not is_real(self.connectivity) or not 0 < self.connectivity <= 1:
            fail("connectivity", "a number in (0, 1]")
        if not is_real(self.input_connectivity) or not 0 < self.input_connectivity <= 1:
            fail("input_connectivity", "a number in (0, 1]")
        if not is_real(self.bias_scaling) or self.bias_scaling < 0:
            fail("bias_scaling", "a finite number >= 0")
        if not is_real(self.leak_rate) or not 0 < self.leak_rate <= 1:
            fail("leak_rate", "a number in (0, 1]")
        if not is_real(self.ridge) or self.ridge < 0:
            fail("ridge", "a finite number >= 0")
        if not is_int(self.washout) or self.washout < 0:
            fail("washout", "an integer >= 0")
        if not isinstance(self.include_input, (bool, np.bool_)):
            fail("include_input", "true or false")
        return self

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> "NamerConfig":
        """A validated config from a mapping; ``ValueError`` on unknown keys."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"namer config: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        return cls(**dict(values)).validate()

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass
class NamingTrace:
    """What the namer says at each step of one episode."""

    verbs: list[str]
    verb_values: list[float]
    objects: list[str]
    object_values: list[float]
    outputs: np.ndarray  # (T, units): the readout over time, in the namer's Vocabulary.sentence_units order

    @property
    def sentence(self) -> str:
        """The final step's "verb object", e.g. ``"push red"``."""
        return f"{self.verbs[-1]} {self.objects[-1]}"

    def to_json(self) -> list[dict[str, Any]]:
        """Per step ``{"step", "verb", "verb_value", "object", "object_value"}`` (step 0 = first input)."""
        return [
            {"step": t, "verb": v, "verb_value": float(vv), "object": o, "object_value": float(ov)}
            for t, (v, vv, o, ov) in enumerate(zip(self.verbs, self.verb_values, self.objects, self.object_values))
        ]


class ActionNamer:
    """Echo-state network: fixed random reservoir (``W``, ``Win``, ``b``), trained readout ``Wout``.

    Its output units are the sentence units of ``vocab`` (default: the paper's 3 verbs and 6 object words).
    """

    def __init__(self, n_inputs: int, config: NamerConfig, rng: np.random.Generator,
                 vocab: lexicon.Vocabulary = lexicon.DEFAULT_VOCABULARY):
        if not isinstance(n_inputs, (int, np.integer)) or isinstance(n_inputs, bool) or n_inputs < 1:
            raise ValueError(f"n_inputs must be an integer >= 1, got {n_inputs!r}")
        self.config = config.validate()
        self.n_inputs = int(n_inputs)
        self.vocab = vocab
        # One stream per matrix, spawned from the namer's generator: changing one
        # matrix's size or sparsity never shifts the numbers of another.
        w_rng, win_rng, bias_rng = rng.spawn(3)
        self.W = _recurrent_weights(config.units, config.connectivity, config.spectral_radius, w_rng)
        self.Win = _sparse_uniform((config.units, self.n_inputs), config.input_connectivity, win_rng) * config.input_scaling
        self.bias = bias_rng.uniform(-1.0, 1.0, config.units) * config.bias_scaling
        self.Wout: np.ndarray | None = None  # (n_outputs, n_features), set by fit()

    # -- reservoir -------------------------------------------------------------

    @property
    def sr(self) -> float:
        """Spectral radius of ``W`` (reservoirpy's name)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.W))))

    @property
    def n_outputs(self) -> int:
        """The sentence units: the verbs, then the object words."""
        return self.vocab.n_sentence_units

    @property
    def n_features(self) -> int:
        """Columns of the readout matrix: bias, reservoir units, and u(t) if include_input."""
        return 1 + self.config.units + (self.n_inputs if self.config.include_input else 0)

    def states(self, inputs: np.ndarray) -> np.ndarray:
        """(T, n_inputs) -> (T, units): row s is x(s+1), the state after input s, from x(0) = 0."""
        return self.states_batch([inputs])[0]

    def states_batch(self, episodes: Sequence[np.ndarray]) -> list[np.ndarray]:
        """``states`` of many episodes of any lengths at once, each from x(0) = 0.

        Episodes are padded to the longest of their chunk and stepped together, one
        (B, N) matrix product per step; the update is causal, so padding never
        reaches a real step. Chunks bound the memory of the padded arrays.
        """
        episodes = [self._check_inputs(u) for u in episodes]
        out: list[np.ndarray] = []
        for start in range(0, len(episodes), BATCH_EPISODES):
            out.extend(self._run_reservoir(episodes[start : start + BATCH_EPISODES]))
        return out

    def _run_reservoir(self, episodes: list[np.ndarray]) -> list[np.ndarray]:
        """x(t) = (1 - lr) x(t-1) + lr f(W x(t-1) + Win u(t) + b) for a batch of checked episodes."""
        lengths = [len(u) for u in episodes]
        T, B, N = max(lengths), len(episodes), self.config.units
        U = np.zeros((B, T, self.n_inputs))
        for i, u in enumerate(episodes):
            U[i, : len(u)] = u
        drive = U @ self.Win.T + self.bias  # (B, T, N): Win u(t) + b for every step at once
        f = np.tanh if self.config.activation == "tanh" else None
        lr = self.config.leak_rate
        X = np.zeros((B, T, N))
        x = np.zeros((B, N))
        for t in range(T):
            pre = x @ self.W.T + drive[:, t]
            fx = f(pre) if f is not None else pre
            x = fx if lr == 1.0 else (1.0 - lr) * x + lr * fx
            X[:, t] = x
        return [X[i, :n] for i, n in enumerate(lengths)]

    def features(self, inputs: np.ndarray, states: np.ndarray) -> np.ndarray:
        """Readout features per step: [1, x(t)] or [1, x(t), u(t)] -> (T, n_features)."""
        cols = [np.ones((len(states), 1)), states]
        if self.config.include_input:
            cols.append(inputs)
        return np.concatenate(cols, axis=1)

    # -- readout ---------------------------------------------------------------

    def fit(self, episodes: Sequence[np.ndarray], targets: Sequence[np.ndarray]) -> None:
        """Fit ``Wout`` on all steps (after washout) of all episodes at once.

        Each target is the static sentence code (n_outputs,), used at every step, or a
        (T, n_outputs) sequence. ``Wout^T = pinv(X) D``, or ridge regression when ridge > 0.
        """
        if len(episodes) != len(targets):
            raise ValueError(f"fit: {len(episodes)} episodes but {len(targets)} targets")
        if not episodes:
            raise ValueError("fit: no training episodes")
        states = self.states_batch(episodes)
        w = self.config.washout
        rows, goals = [], []
        n_out = self.n_outputs
        for u, x, d in zip(episodes, states, targets):
            d = np.asarray(d, dtype=np.float64)
            if d.shape == (n_out,):
                d = np.broadcast_to(d, (len(x), n_out))
            elif d.shape != (len(x), n_out):
                raise ValueError(f"fit: target of shape {d.shape} for an episode of {len(x)} steps; "
                                 f"expected ({n_out},) or ({len(x)}, {n_out})")
            rows.append(self.features(np.asarray(u, dtype=np.float64)[w:], x[w:]))
            goals.append(d[w:])
        X, D = np.concatenate(rows), np.concatenate(goals)
        if len(X) == 0:
            raise ValueError(f"fit: washout={w} leaves no steps to fit")
        if self.config.ridge > 0:
            R = self.config.ridge * np.eye(X.shape[1])
            R[0, 0] = 0.0  # the bias column is not shrunk
            self.Wout = np.linalg.solve(X.T @ X + R, X.T @ D).T
        else:
            self.Wout = (np.linalg.pinv(X) @ D).T

    def outputs(self, inputs: np.ndarray) -> np.ndarray:
        """(T, n_inputs) -> (T, n_outputs): y(t) = Wout [1; x(t)] over one episode."""
        return self.outputs_batch([inputs])[0]

    def outputs_batch(self, episodes: Sequence[np.ndarray]) -> list[np.ndarray]:
        """``outputs`` of many episodes, reservoirs stepped together."""
        if self.Wout is None:
            raise RuntimeError("the namer has no readout yet: call fit() or load() first")
        states = self.states_batch(episodes)
        return [self.features(np.asarray(u, dtype=np.float64), x) @ self.Wout.T for u, x in zip(episodes, states)]

    def name(self, inputs: np.ndarray) -> NamingTrace:
        """The verb and the object word the namer says at each step (largest unit of each group)."""
        y = self.outputs(inputs)
        if len(y) == 0:
            raise ValueError("name: the episode has no steps")
        vocab = self.vocab
        verb_idx = np.argmax(y[:, vocab.verb_slice], axis=1)
        obj_idx = np.argmax(y[:, vocab.object_slice], axis=1)
        steps = np.arange(len(y))
        return NamingTrace(
            verbs=[vocab.actions[i] for i in verb_idx],
            verb_values=[float(v) for v in y[steps, verb_idx]],
            objects=[vocab.object_words[i] for i in obj_idx],
            object_values=[float(v) for v in y[steps, vocab.n_actions + obj_idx]],
            outputs=y,
        )

    # -- files -----------------------------------------------------------------

    def save(self, path: str | os.PathLike) -> None:
        """Write an ``.npz`` atomically (temporary file in the same folder, then ``os.replace``)."""
        path = Path(path)
        arrays = {
            "format": np.array(FILE_FORMAT),
            "config": np.array(json.dumps(self.config.to_dict())),
            "n_inputs": np.array(self.n_inputs),
            "actions": np.array(self.vocab.actions, dtype=str),
            "object_words": np.array(self.vocab.object_words, dtype=str),
            "W": self.W,
            "Win": self.Win,
            "bias": self.bias,
        }
        if self.Wout is not None:
            arrays["Wout"] = self.Wout
        write_npz(path, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike, vocab: lexicon.Vocabulary | None = None) -> "ActionNamer":
        """Read a file written by ``save``; ``ValueError`` (one line) if missing, corrupt or inconsistent.

        ``vocab``: the run's words, which the file's verbs and object words must be; without it the file's
        verbs on the paper's table (a namer of another table needs its run's ``vocab``).
        """
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
            if int(arrays["format"]) != FILE_FORMAT:
                raise ValueError(f"file format {int(arrays['format'])}, expected {FILE_FORMAT}")
            config = NamerConfig.from_dict(json.loads(str(arrays["config"])))
            n_inputs = int(arrays["n_inputs"])
            # files from before the verbs (the object words) were configurable hold the paper's
            actions = tuple(str(a) for a in arrays["actions"]) if "actions" in arrays else lexicon.ACTIONS
            words = tuple(str(w) for w in arrays["object_words"]) if "object_words" in arrays \
                else lexicon.OBJECT_WORDS
            given = vocab
            if vocab is None:
                if words != lexicon.OBJECT_WORDS:
                    raise ValueError(f"it names the object words {', '.join(words)}, not the paper's table's: "
                                     "load it with its run's vocabulary")
                vocab = lexicon.Vocabulary(actions)
        except FileNotFoundError:
            raise ValueError(f"namer file {str(path)!r} does not exist") from None
        except Exception as exc:  # zip, npz, json, key and config errors all mean "not a namer file"
            raise ValueError(f"namer file {str(path)!r} is corrupt or not a namer file: {one_line(exc, with_type=True)}") from None
        if given is not None and (actions, words) != (given.actions, given.object_words):
            raise ValueError(f"namer file {str(path)!r} names the verbs {', '.join(actions)} and the object words "
                             f"{', '.join(words)}; the run's are {', '.join(given.actions)} and "
                             f"{', '.join(given.object_words)}")
        namer = cls.__new__(cls)
        namer.config, namer.n_inputs, namer.vocab = config, n_inputs, vocab
        N = config.units
        expected = {"W": (N, N), "Win": (N, n_inputs), "bias": (N,)}
        if "Wout" in arrays:
            expected["Wout"] = (namer.n_outputs, namer.n_features)
        for key, shape in expected.items():
            a = arrays.get(key)
            if a is None or a.shape != shape or a.dtype != np.float64 or not np.all(np.isfinite(a)):
                got = "missing" if a is None else f"{a.dtype} {a.shape}"
                raise ValueError(f"namer file {str(path)!r}: {key} should be float64 {shape} and finite, got {got}")
        namer.W, namer.Win, namer.bias = arrays["W"], arrays["Win"], arrays["bias"]
        namer.Wout = arrays.get("Wout")
        return namer

    # -- helpers ---------------------------------------------------------------

    def _check_inputs(self, inputs: np.ndarray) -> np.ndarray:
        u = np.asarray(inputs, dtype=np.float64)
        if u.ndim != 2 or u.shape[1] != self.n_inputs:
            raise ValueError(f"namer input must have shape (steps, {self.n_inputs}), got {u.shape}")
        if not np.all(np.isfinite(u)):
            raise ValueError("namer input contains NaN or infinite values")
        return u


def _sparse_uniform(shape: tuple[int, int], density: float, rng: np.random.Generator) -> np.ndarray:
    """Entries uniform in [-1, 1], each kept with probability ``density``.

    Mask and values are drawn for every entry, so the same seed with a higher
    density keeps every entry of the lower one.
    """
    values = rng.uniform(-1.0, 1.0, shape)
    keep = rng.random(shape) < density
    return np.where(keep, values, 0.0)


def _recurrent_weights(units: int, density: float, sr: float, rng: np.random.Generator) -> np.ndarray:
    """A sparse random ``W`` rescaled to spectral radius ``sr`` (redrawn if its radius is ~0)."""
    for _ in range(100):
        W = _sparse_uniform((units, units), density, rng)
        rho = np.max(np.abs(np.linalg.eigvals(W)))
        if rho > 1e-8:  # a very sparse draw can be nilpotent: it cannot be rescaled
            return W * (sr / rho)
    raise ValueError(f"namer config: connectivity={density} is too sparse for {units} units (W keeps a zero spectral radius)")


# -- evaluation ----------------------------------------------------------------


def onset_step(correct: np.ndarray) -> int | None:
    """First step from which ``correct`` stays True to the end; ``None`` if the last step is wrong."""
    correct = np.asarray(correct, dtype=bool)
    if len(correct) == 0 or not correct[-1]:
        return None
    wrong = np.flatnonzero(~correct)
    return int(wrong[-1]) + 1 if len(wrong) else 0


def naming_metrics(namer: ActionNamer, episodes: Sequence[np.ndarray], commands: Sequence[lexicon.Command]) -> dict:
    """How well the namer names the commands executed in ``episodes``.

    Steps count from 0 (the first input). End of episode = the final step.

    - ``sentence_accuracy``, ``verb_accuracy``, ``object_accuracy``: share of
      episodes whose final step names the sentence / verb / object word right
      (the word = the largest unit of its group).
    - ``indecisive_rate``: share of episodes whose final step has two or more
      object-word units above 0.5; ``indecisive_rate_all_steps``: the same over
      all steps of all episodes; ``indecisive_pairs``: at final steps, how often
      each pair of object words is on together, e.g. ``{"red+ball": 3}``.
    - ``*_accuracy_by_step``: accuracy at step t over the episodes that have a
      step t (``episodes_by_step`` says how many).
    - ``verb_onset_step`` / ``object_onset_step``: mean over episodes of the first
      step from which the word stays correct to the end, over the episodes where
      it ends correct (NaN if none does); ``*_never_correct_rate``: share of
      episodes where it ends wrong (so has no onset).
    """
    if len(episodes) != len(commands):
        raise ValueError(f"naming_metrics: {len(episodes)} episodes but {len(commands)} commands")
    if not episodes:
        raise ValueError("naming_metrics: no episodes")
    outputs = namer.outputs_batch(episodes)
    if any(len(y) == 0 for y in outputs):
        raise ValueError("naming_metrics: an episode has no steps")

    verb_ok, object_ok, active = [], [], []
    verbs, objects = namer.vocab.verb_slice, namer.vocab.object_slice
    for y, cmd in zip(outputs, commands):
        verb_ok.append(np.argmax(y[:, verbs], axis=1) == cmd.action_index)
        object_ok.append(np.argmax(y[:, objects], axis=1) == cmd.word_index)
        active.append(y[:, objects] > ACTIVE_THRESHOLD)
    sentence_ok = [v & o for v, o in zip(verb_ok, object_ok)]

    def final_rate(flags: list[np.ndarray]) -> float:
        return float(np.mean([f[-1] for f in flags]))

    def by_step(flags: list[np.ndarray]) -> list[float]:
        T = max(len(f) for f in flags)
        return [float(np.mean([f[t] for f in flags if len(f) > t])) for t in range(T)]

    def mean_onset(flags: list[np.ndarray]) -> tuple[float, float]:
        onsets = [onset_step(f) for f in flags]
        found = [s for s in onsets if s is not None]
        mean = float(np.mean(found)) if found else float("nan")
        return mean, 1.0 - len(found) / len(onsets)

    indecisive_final = [a[-1].sum() >= 2 for a in active]
    pairs: dict[str, int] = {}
    for a in active:
        for i, j in itertools.combinations(np.flatnonzero(a[-1]), 2):
            key = f"{namer.vocab.object_words[i]}+{namer.vocab.object_words[j]}"
            pairs[key] = pairs.get(key, 0) + 1
    all_steps = np.concatenate([a.sum(axis=1) >= 2 for a in active])
    verb_onset, verb_never = mean_onset(verb_ok)
    object_onset, object_never = mean_onset(object_ok)
    T = max(len(y) for y in outputs)
    return {
        "sentence_accuracy": final_rate(sentence_ok),
        "verb_accuracy": final_rate(verb_ok),
        "object_accuracy": final_rate(object_ok),
        "indecisive_rate": float(np.mean(indecisive_final)),
        "verb_onset_step": verb_onset,
        "object_onset_step": object_onset,
        "verb_never_correct_rate": verb_never,
        "object_never_correct_rate": object_never,
        "indecisive_rate_all_steps": float(np.mean(all_steps)),
        "indecisive_pairs": dict(sorted(pairs.items())),
        "sentence_accuracy_by_step": by_step(sentence_ok),
        "verb_accuracy_by_step": by_step(verb_ok),
        "object_accuracy_by_step": by_step(object_ok),
        "episodes_by_step": [int(sum(len(y) > t for y in outputs)) for t in range(T)],
        "n_episodes": len(outputs),
    }
