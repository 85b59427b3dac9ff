import os
import sys

# tests import their helpers (tests/helpers.py) by name
sys.path.insert(0, os.path.dirname(__file__))
# single-threaded BLAS: small matrices are faster so, and timings do not fight each other
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")
