"""actionwords: grounded action learning and naming in a simulated iCub (Farkas 2011).

Importing the package registers the Gymnasium environment
``actionwords/ICubTable-v0``.
"""

import os

# Offscreen OpenGL without a display: Mesa's EGL works on machines with no GPU.
# It must be chosen before mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

from gymnasium.envs.registration import register, registry  # noqa: E402

__version__ = "0.1.0"

ENV_ID = "actionwords/ICubTable-v0"

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="actionwords.world.env:ICubTableEnv")
