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

The learner is still told nothing of where to go or how: the reward alone says that.  This module is only the
low-level motor map (an inverse model of the arm, to first order) that the paper's actor, which sends joint
changes, has to learn along with the task.
"""

from __future__ import annotations

import numpy as np

#: damping of the least-squares inverse (m): keeps the joint change bounded near a singular posture
DAMPING = 0.01
_DAMP = DAMPING ** 2 * np.eye(3)


def null_direction(jac: np.ndarray) -> np.ndarray:
    """The unit joint change (4,) that leaves the fingertip in place, to first order, for a (3, 4) Jacobian.

    Its components are the signed 3 x 3 minors of ``jac`` (the four-dimensional cross product of its rows), so
    its orientation follows the posture continuously.  Zero where ``jac`` has rank below 3.
    """
    (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3) = jac.tolist()  # Python floats: four 3 x 3 minors

    def det(a, b, c, d, e, f, g, h, i):
        return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)

    minors = np.array([det(a1, a2, a3, b1, b2, b3, c1, c2, c3), -det(a0, a2, a3, b0, b2, b3, c0, c2, c3),
                       det(a0, a1, a3, b0, b1, b3, c0, c1, c3), -det(a0, a1, a2, b0, b1, b2, c0, c1, c2)])
    norm = float(np.sqrt(minors @ minors))
    return minors / norm if norm > 0.0 else minors


def solve3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``x`` with ``a x = b`` for a (3, 3) matrix ``a`` (Cramer's rule on Python floats: a NumPy solve's fixed cost
    is several times the arithmetic)."""
    (p, q, r), (s, t, u), (v, w, x) = a.tolist()
    b0, b1, b2 = b.tolist()
    c0, c1, c2 = t * x - u * w, u * v - s * x, s * w - t * v  # cofactors of the first row
    det = p * c0 + q * c1 + r * c2
    return np.array([b0 * c0 + b1 * (r * w - q * x) + b2 * (q * u - r * t),
                     b0 * c1 + b1 * (p * x - r * v) + b2 * (r * s - p * u),
                     b0 * c2 + b1 * (q * v - p * w) + b2 * (p * t - q * s)]) / det


def joint_change(jac: np.ndarray, q: np.ndarray, low: np.ndarray, high: np.ndarray, move: np.ndarray,
                 swivel: float, null: np.ndarray) -> np.ndarray:
    """The joint change (radians, (4,)) that moves the fingertip by ``move`` (m, (3,)) and swings the elbow by
    ``swivel`` (radians along ``null``), from angles ``q``, within the joint ranges ``low`` .. ``high``.

    A joint the change would carry past its range is held at its limit and the move is asked of the others
    (then without the swing: three joints or fewer have no spare degree of freedom), at most once per joint.
    """
    change = jac.T @ solve3(jac @ jac.T + _DAMP, move) + swivel * null  # no joint held: most steps
    free = np.ones(len(q), dtype=bool)
    held = np.zeros(len(q))
    while True:  # each pass holds at least one more joint
        new = q + change
        over = free & ((new > high) | (new < low))
        if not over.any():
            return change
        held[over] = np.clip(new[over], low[over], high[over]) - q[over]
        free &= ~over
        if not free.any():
            return held.copy()
        jf = jac[:, free]
        change = held.copy()
        change[free] = jf.T @ solve3(jf @ jf.T + _DAMP, move - jac[:, ~free] @ held[~free])
