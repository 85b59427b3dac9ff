"""One root seed drives everything.

Each component (the data split, the localizer's weights, the actor, the
environment, the namer's reservoir, ...) gets its own ``np.random.Generator``
spawned from the root seed and the component's name, so adding a component or
drawing more numbers in one never shifts the stream of another.
"""

from __future__ import annotations

import zlib

import numpy as np


def stream_key(name: str) -> int:
    """A stable 32-bit integer for a component name (crc32: same on every machine)."""
    return zlib.crc32(name.encode("utf-8"))


def component_rng(root_seed: int, name: str) -> np.random.Generator:
    """The generator of component ``name`` under ``root_seed``."""
    return np.random.default_rng(np.random.SeedSequence([int(root_seed), stream_key(name)]))


def component_seed(root_seed: int, name: str) -> int:
    """An integer seed for APIs that take one (``env.reset(seed=)``)."""
    return int(np.random.SeedSequence([int(root_seed), stream_key(name)]).generate_state(1)[0])
