import os
import sys

# tests import their helpers (tests/helpers.py) by name
sys.path.insert(0, os.path.dirname(__file__))
# single-threaded BLAS: small matrices are faster so, and timings do not fight each other
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")


import pytest  # noqa: E402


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
