"""JSON as the project writes and reads it: plain values, deterministic text, one-line errors.

``metrics.json``, ``learning_curve.json``, a sweep's ``summary.json`` and an
``act --json`` result are all written by ``dumps``; run folders are read back
with ``read_json`` (a missing or corrupt file is a one-line ``ValueError``) and
looked into with ``dig``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np


def jsonable(value: Any) -> Any:
    """Plain JSON values: numpy scalars and arrays converted, NaN and infinities -> None."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def dumps(value: Any) -> str:
    """Deterministic JSON text (no NaN: ``allow_nan=False`` checks it)."""
    return json.dumps(jsonable(value), indent=2, allow_nan=False) + "\n"


def read_json(path: Path, what: str) -> Any:
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise ValueError(f"{what} {str(path)!r} is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{what} {str(path)!r} is corrupt ({type(exc).__name__})") from None


def read_json_lines(path: Path) -> list[tuple[int, dict]]:
    """The objects of a JSON-lines file with their line numbers, blank lines skipped; a line that is not a JSON
    object, or a file without lines, is a one-line ``ValueError`` (an unreadable file: ``OSError``)."""
    out = []
    with open(path, encoding="utf-8") as fh:
        for n, line in enumerate(fh, 1):
            if not line.strip():
                continue
            try:
                d = json.loads(line)
            except json.JSONDecodeError as exc:
                raise ValueError(f"line {n} is not JSON ({exc.msg})") from None
            if not isinstance(d, dict):
                raise ValueError(f"line {n} is not an object")
            out.append((n, d))
    if not out:
        raise ValueError("no lines")
    return out


def dig(metrics: dict, dotted: str) -> Any:
    """``metrics["a"]["b"]`` for ``"a.b"``; None where a key is missing."""
    node: Any = metrics
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node
