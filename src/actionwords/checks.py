"""Small checks shared by the config sections and the error messages."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def is_int(v: Any) -> bool:
    """An integer (NumPy's too), not a bool."""
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def is_real(v: Any) -> bool:
    """A finite real number (NumPy's too), not a bool."""
    if not isinstance(v, (int, float, np.integer, np.floating)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:  # an int too large for a float
        return False


def one_line(exc: BaseException, with_type: bool = False) -> str:
    """The exception's message on one line (its type's name when it has none, or when ``with_type``)."""
    text = " ".join(str(exc).split())
    if with_type:
        return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    return text or type(exc).__name__
