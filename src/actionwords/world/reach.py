"""Can the arm reach every slot of a layout?  Checked when a config is loaded, before any training.

A slot is reachable when some posture of the arm, clear of the table, puts the
fingertip within ``TOLERANCE`` of the point ``ABOVE`` over the top of the
slot's tallest object (where point aims), and, for every shape, some posture
puts it within ``TOLERANCE`` of the middle of the shape's near side (the side
facing the robot, at half the shape's height: where push starts).

The search is deterministic: ``N_SAMPLES`` postures drawn from a fixed seed
over the joints' ranges, the few whose fingertips lie nearest a goal refined
by damped least squares (at most ``IK_ITERS`` steps each), the result kept
if no arm geom then touches the table top.  It takes a few tenths of a
second and is cached per layout.  The learners never see it.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from actionwords.world.build import build_spec
from actionwords.world.kinematics import ARM_JOINTS
from actionwords.world.layout import Layout

TOLERANCE = 0.015  # m
ABOVE = 0.05  # m above the tallest object's top
N_SAMPLES = 3000
N_STARTS = 4
IK_ITERS = 60
SEED = 0
ARM_GEOMS = ("r_upper_arm", "r_forearm", "r_palm", "r_index")


class _Arm:
    """The layout's model, its arm's joints, fingertip and table contacts."""

    def __init__(self, layout: Layout):
        self.model = m = build_spec(layout).compile()
        self.data = mujoco.MjData(m)
        joints = [m.joint(j).id for j in ARM_JOINTS]
        self.qadr = np.array([m.jnt_qposadr[j] for j in joints])
        self.dadr = np.array([m.jnt_dofadr[j] for j in joints])
        self.low, self.high = m.jnt_range[joints, 0].copy(), m.jnt_range[joints, 1].copy()
        self.tip = m.site("r_fingertip").id
        self.arm = {m.geom(g).id for g in ARM_GEOMS}
        self.table = m.geom("table_top").id
        self.table_z = float(m.site(f"slot_{layout.slots[0].name}").pos[2])
        self._jac = np.zeros((3, m.nv))

    def fingertip(self, q: np.ndarray) -> np.ndarray:
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.tip].copy()

    def clear_of_table(self, q: np.ndarray) -> bool:
        d = self.data
        d.qpos[self.qadr] = q
        mujoco.mj_fwdPosition(self.model, d)
        for k in range(d.ncon):
            g1, g2 = int(d.contact.geom1[k]), int(d.contact.geom2[k])
            if (g1 == self.table and g2 in self.arm) or (g2 == self.table and g1 in self.arm):
                return False
        return True

    def solve(self, goal: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, float]:
        """Damped least squares from ``q`` towards ``goal``, within the joint ranges."""
        m, d = self.model, self.data
        err = np.inf
        for _ in range(IK_ITERS):
            d.qpos[self.qadr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            e = goal - d.site_xpos[self.tip]
            err = float(np.sqrt(e @ e))
            if err < 0.2 * TOLERANCE:
                break
            mujoco.mj_jacSite(m, d, self._jac, None, self.tip)
            J = self._jac[:, self.dadr]
            q = np.clip(q + 0.7 * (J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), e)), self.low, self.high)
        return q, err


def goals(layout: Layout, table_z: float) -> list[tuple[str, str, np.ndarray]]:
    """(slot, what, point) of every goal the check reaches for."""
    top = max(2.0 * s.half_height for s in layout.shapes)
    out = []
    for slot in layout.slots:
        out.append((slot.name, f"the point {100 * ABOVE:.0f} cm above its tallest object",
                    np.array([slot.x, slot.y, table_z + top + ABOVE])))
        for shape in layout.shapes:
            out.append((slot.name, f"the near side of the {shape.name} (at half its height)",
                        np.array([slot.x - shape.half_extent[0], slot.y, table_z + shape.half_height])))
    return out


class Reacher:
    """How near the fingertip of a layout's arm comes to a point (the search of ``unreachable``)."""

    def __init__(self, layout: Layout):
        self.arm = arm = _Arm(layout)
        rng = np.random.default_rng(SEED)
        postures = rng.uniform(arm.low, arm.high, (N_SAMPLES, len(ARM_JOINTS)))
        tips = np.array([arm.fingertip(q) for q in postures])
        above = tips[:, 2] > arm.table_z + 0.02
        self.postures, self.tips = postures[above], tips[above]

    def nearest(self, goal: np.ndarray, starts: int = N_STARTS) -> tuple[float, float]:
        """How near the fingertip came to ``goal`` (m): with the arm clear of the table, and at all.  The search
        stops at the first posture within ``TOLERANCE`` and clear of the table."""
        clear_err = any_err = np.inf
        for i in np.argsort(np.sum((self.tips - goal) ** 2, axis=1))[:starts]:
            q, err = self.arm.solve(goal, self.postures[i].copy())
            any_err = min(any_err, err)
            if err < clear_err and self.arm.clear_of_table(q):  # (a larger miss cannot lower clear_err)
                clear_err = err
                if err <= TOLERANCE:
                    break
        return clear_err, any_err


@functools.lru_cache(maxsize=32)
def unreachable(layout: Layout) -> tuple[str, ...]:
    """One line per slot the arm cannot reach (empty: every slot is reachable)."""
    reacher = Reacher(layout)
    where = {s.name: s for s in layout.slots}
    problems, failed = [], set()
    for slot, what, goal in goals(layout, reacher.arm.table_z):
        if slot in failed:
            continue
        clear_err, any_err = reacher.nearest(goal)
        if clear_err > TOLERANCE:
            why = "only with the arm on the table" if any_err <= TOLERANCE else \
                f"the fingertip comes no nearer than {100 * any_err:.1f} cm"
            s = where[slot]
            problems.append(f"world.slots: the arm cannot reach slot {slot!r} at x = {s.x:.3f}, y = {s.y:.3f}: "
                            f"{what}: {why}")
            failed.add(slot)
    return tuple(problems)


def check_reach(layout: Layout) -> None:
    """``ValueError`` (one line) naming the first slot the arm cannot reach."""
    problems = unreachable(layout)
    if problems:
        raise ValueError(problems[0])
