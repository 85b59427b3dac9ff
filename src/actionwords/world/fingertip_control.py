"""The fingertip as the actor's action space (``env.action_space = "fingertip"``): a change of the fingertip's
position and of the elbow's swivel, turned into the four arm joints' changes through the fingertip's Jacobian.

The arm has four joints and the fingertip three coordinates, so one direction of joint change leaves the
fingertip where it is: the elbow swinging about the line from the shoulder to the fingertip (the null space of
the 3 x 4 Jacobian ``J``).  The actor's four outputs are then the fingertip's change along x, y and z and the
speed of that swing.  The mapping is the first-order one of resolved-rate control (Whitney 1969):

    dq = J+ v + s z        J+ = J^T (J J^T + lambda^2 I)^-1 (damped least squares, Wampler 1986)

with ``z`` the unit null direction, oriented by the signs of ``J``'s 3 x 3 minors so that it turns smoothly with
the posture (a singular-value decomposition would flip its sign at random).  A joint that the change would drive
past its limit is held at the limit and the fingertip's change asked of the others, as a scripted arm does
(``benchmarks/stream_ceiling.py``): the arm's clipping would otherwise bend the fingertip's path into more limits.

The learner is still told nothing of where to go: the reward alone says that; this module is the low-level
motor map (a cerebellar forward model, in the developmental literature's terms) that the paper's actor, which
sends joint changes, has to learn along with the task.
"""

from __future__ import annotations

import numpy as np

#: damping of the least-squares inverse (m): keeps the joint change bounded near a singular posture
DAMPING = 0.01


def null_direction(jac: np.ndarray) -> np.ndarray:
    """The unit joint change (4,) that leaves the fingertip in place, to first order, for a (3, 4) Jacobian.

    Its components are the signed 3 x 3 minors of ``jac`` (the four-dimensional cross product of its rows), so
    its orientation follows the posture continuously.  Zero where ``jac`` has rank below 3.
    """
    minors = np.array([(-1.0) ** i * np.linalg.det(np.delete(jac, i, axis=1)) for i in range(jac.shape[1])])
    norm = float(np.sqrt(minors @ minors))
    return minors / norm if norm > 0.0 else minors


def joint_change(jac: np.ndarray, q: np.ndarray, low: np.ndarray, high: np.ndarray, move: np.ndarray,
                 swivel: float, null: np.ndarray) -> np.ndarray:
    """The joint change (radians, (4,)) that moves the fingertip by ``move`` (m, (3,)) and swings the elbow by
    ``swivel`` (radians along ``null``), from angles ``q``, within the joint ranges ``low`` .. ``high``.

    A joint the change would carry past its range is held at its limit and the move is asked of the others
    (then without the swing: three joints or fewer have no spare degree of freedom), at most once per joint.
    """
    n = len(q)
    free = np.ones(n, dtype=bool)
    held = np.zeros(n)
    change = held
    for _ in range(n):
        jf = jac[:, free]
        rest = move - jac[:, ~free] @ held[~free]
        change = held.copy()
        change[free] = jf.T @ np.linalg.solve(jf @ jf.T + DAMPING ** 2 * np.eye(len(move)), rest)
        if free.all():
            change = change + swivel * null
        new = q + change
        over = free & ((new > high) | (new < low))
        if not over.any():
            break
        held[over] = np.clip(new[over], low[over], high[over]) - q[over]
        free &= ~over
        if not free.any():
            change = held.copy()
            break
    return change
