"""The iCub right-arm kinematic chain (iKin ``iCubArm("right_v2")``), in NumPy.

This is the reference the MJCF model in ``assets/icub_arm.xml`` was built
from, kept so a test can check MuJoCo's forward kinematics against it.  It is
never given to the learner.

Standard Denavit-Hartenberg convention, as in iKin's ``iKinLink``::

    A_i(q_i) = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)
    T(q)     = H0 A_0 A_1 ... A_9          (root frame -> iKin end effector)

Links 0-2 (torso) and 7-9 (wrist) are blocked at 0, so the four free angles
are shoulder pitch, shoulder roll, shoulder yaw and elbow (links 3-6).
"""

from __future__ import annotations

import numpy as np

_DEG = np.pi / 180.0

#: (a, d, alpha, offset) of each link, right arm, version 2 (iKinFwd.cpp).
DH_RIGHT_ARM_V2: tuple[tuple[float, float, float, float], ...] = (
    (0.032, 0.0, np.pi / 2, 0.0),  # torso pitch (blocked)
    (0.0, -0.0055, np.pi / 2, -np.pi / 2),  # torso roll (blocked)
    (-0.0233647, -0.1433, np.pi / 2, -105.0 * _DEG),  # torso yaw (blocked)
    (0.0, -0.10774, np.pi / 2, -np.pi / 2),  # shoulder pitch
    (0.0, 0.0, -np.pi / 2, -np.pi / 2),  # shoulder roll
    (-0.015, -0.15228, -np.pi / 2, -105.0 * _DEG),  # shoulder yaw (upper arm 0.152 m)
    (0.015, 0.0, np.pi / 2, 0.0),  # elbow
    (0.0, -0.1413, np.pi / 2, -np.pi / 2),  # wrist pronosupination (blocked; forearm 0.141 m)
    (0.0, 0.0, np.pi / 2, np.pi / 2),  # wrist pitch (blocked)
    (0.0625, 0.02598, 0.0, np.pi),  # wrist yaw (blocked; hand 0.0625 m)
)

#: iKin's H0 for versions < 3: the base of the chain in the root frame.
H0 = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])

#: The iCub root frame in the world of ``scene.xml``: 0.6 m up, turned by pi about z.
WORLD_T_ROOT = np.array([[-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.6], [0.0, 0.0, 0.0, 1.0]])

ARM_JOINTS: tuple[str, ...] = ("r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow")


def dh_transform(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) as a 4x4 matrix."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [[ct, -st * ca, st * sa, ct * a], [st, ct * ca, -ct * sa, st * a], [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]]
    )


def end_effector_pose(q_arm: np.ndarray) -> np.ndarray:
    """World pose (4x4) of iKin's end effector for the four arm angles (radians)."""
    q = np.concatenate([np.zeros(3), np.asarray(q_arm, dtype=float), np.zeros(3)])
    T = WORLD_T_ROOT @ H0
    for (a, d, alpha, offset), qi in zip(DH_RIGHT_ARM_V2, q):
        T = T @ dh_transform(a, d, alpha, qi + offset)
    return T
