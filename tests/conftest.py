import os
import sys
from pathlib import Path

# tests import their helpers (tests/helpers.py) by name
sys.path.insert(0, os.path.dirname(__file__))
# single-threaded BLAS: small matrices are faster so, and timings do not fight each other
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")


import importlib.util  # noqa: E402

import pytest  # noqa: E402

# The baselines extra's torch wheel (PyPI) brings triton, whose own LLVM crashes the process (SIGSEGV) when
# triton is first imported after Mesa's EGL, MuJoCo's offscreen renderer, has loaded its LLVM; imported
# first, both work. torch imports triton lazily, in the first SB3 test, after the rendering tests.
if importlib.util.find_spec("triton") is not None:
    import triton  # noqa: E402, F401


@pytest.fixture(scope="session")
def quick_run_output(tmp_path_factory):
    """One ``train --quick --seed 3`` through the console script, shared by every test module: (folder, process)."""
    from helpers import aw

    out = tmp_path_factory.mktemp("cli") / "run"
    proc = aw("train", "--quick", "--seed", 3, "--out", out)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out, proc


@pytest.fixture(scope="session")
def quick_run(quick_run_output):
    """The folder of the shared ``train --quick --seed 3`` run."""
    return quick_run_output[0]


@pytest.fixture
def benchmarks_on_path():
    """The benchmarks folder on sys.path for the test, as its scripts import each other by name."""
    folder = str(Path(__file__).resolve().parents[1] / "benchmarks")
    sys.path.insert(0, folder)
    yield
    sys.path.remove(folder)
