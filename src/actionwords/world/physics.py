"""The MuJoCo table world and its measurements.

``TableWorld`` owns one ``MjModel``/``MjData`` pair of ``assets/scene.xml``.
It sets a scene (which object in which slot, in which colour), moves the arm
by joint targets, and reads the world by name: hand position, touch sensor,
which objects the arm touches, how far each object has moved, whether
anything fell off the table.  It knows nothing of rewards or learning
(dm_control's Physics/Task split).
"""

from __future__ import annotations

from importlib import resources

import mujoco
import numpy as np

from actionwords.lexicon import SHAPES, SLOTS, RGBA, Scene, slot_index
from actionwords.world.kinematics import ARM_JOINTS

#: geoms of the arm that can touch things; the hand is palm + index finger
HAND_GEOMS: tuple[str, ...] = ("r_palm", "r_index")
ARM_GEOMS: tuple[str, ...] = ("r_upper_arm", "r_forearm") + HAND_GEOMS

#: posture the arm takes while the eye camera photographs the table: hanging
#: at the side, out of the camera's view (radians)
REST_POSTURE = np.radians([0.0, 10.0, 0.0, 20.0])


def scene_xml_path() -> str:
    """Path of the packaged scene file (robot included)."""
    return str(resources.files("actionwords") / "assets" / "scene.xml")


class TableWorld:
    """The simulated iCub at its table, read and driven by name."""

    def __init__(self, touch_threshold: float = 0.05, table_margin: float = 0.05):
        self.model = mujoco.MjModel.from_xml_path(scene_xml_path())
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.touch_threshold = float(touch_threshold)
        self._arm_qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in ARM_JOINTS])
        self._arm_dof = np.array([m.jnt_dofadr[m.joint(j).id] for j in ARM_JOINTS])
        self.joint_low = m.jnt_range[[m.joint(j).id for j in ARM_JOINTS], 0].copy()
        self.joint_high = m.jnt_range[[m.joint(j).id for j in ARM_JOINTS], 1].copy()
        self._fingertip = m.site("r_fingertip").id
        self._touch_adr = m.sensor_adr[m.sensor("r_touch").id]
        self._obj_body = {s: m.body(s).id for s in SHAPES}
        self._obj_body_ids = np.array([self._obj_body[s] for s in SHAPES])
        self._obj_geom = {s: m.geom(s).id for s in SHAPES}
        self._obj_qadr = {s: m.jnt_qposadr[m.joint(s).id] for s in SHAPES}
        self._obj_dadr = {s: m.jnt_dofadr[m.joint(s).id] for s in SHAPES}
        self.slot_xy = np.array([m.site(f"slot_{s}").pos[:2] for s in SLOTS])
        self.table_height = float(m.site("slot_left").pos[2])
        self.table_margin = float(table_margin)
        # geom id -> object index (0..2 in SHAPES order) or -1; arm geom mask
        self._geom_object = np.full(m.ngeom, -1, dtype=int)
        for i, s in enumerate(SHAPES):
            self._geom_object[self._obj_geom[s]] = i
        self._geom_is_arm = np.zeros(m.ngeom, dtype=bool)
        self._geom_is_arm[[m.geom(g).id for g in ARM_GEOMS]] = True
        self._geom_is_hand = np.zeros(m.ngeom, dtype=bool)
        self._geom_is_hand[[m.geom(g).id for g in HAND_GEOMS]] = True
        # (geom, geom) -> the object index when one is an arm geom and the other an object, else -1
        arm_obj = np.full((m.ngeom, m.ngeom), -1, dtype=np.intp)
        for a in np.flatnonzero(self._geom_is_arm):
            for g in np.flatnonzero(self._geom_object >= 0):
                arm_obj[a, g] = arm_obj[g, a] = self._geom_object[g]
        hand_obj = np.where(self._geom_is_hand[:, None] | self._geom_is_hand[None, :], arm_obj, -1)
        self._arm_object_pair = arm_obj.ravel()  # indexed by geom1 * ngeom + geom2
        self._hand_object_pair = hand_obj.ravel()
        self._pair_index = np.array([m.ngeom, 1])
        self._contacts_now: tuple[np.ndarray, np.ndarray] | None = None  # set by step(), cleared by anything else
        # resting height of each shape's centre above the table
        self._rest_z = {s: self._half_height(s) for s in SHAPES}
        self.scene: Scene | None = None
        self.start_positions = np.zeros((len(SHAPES), 3))
        self.step_contacts = np.zeros(len(SHAPES), dtype=bool)  # objects the arm touched during the last step
        mujoco.mj_forward(m, self.data)
        #: the shoulder's centre (where the roll and yaw axes meet); no arm joint moves it (the torso is fixed)
        self.shoulder = self.data.xpos[m.body("r_shoulder_roll_link").id].copy()

    def _half_height(self, shape: str) -> float:
        g = self._obj_geom[shape]
        size = self.model.geom_size[g]
        return float(size[2] if shape == "block" else size[1] if shape == "cylinder" else size[0])

    # ------------------------------------------------------------------ set-up
    def reset(self, scene: Scene, arm_qpos: np.ndarray) -> None:
        """Place the scene's objects in their slots, the arm at ``arm_qpos``, zero velocities."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self.scene = scene
        for slot, (shape, color) in enumerate(zip(scene.shapes, scene.colors)):
            x, y = self.slot_xy[slot]
            adr = self._obj_qadr[shape]
            d.qpos[adr : adr + 3] = (x, y, self.table_height + self._rest_z[shape])
            d.qpos[adr + 3 : adr + 7] = (1.0, 0.0, 0.0, 0.0)
            m.geom_rgba[self._obj_geom[shape]] = RGBA[color]
        d.qpos[self._arm_qpos] = arm_qpos
        d.ctrl[:] = arm_qpos
        mujoco.mj_forward(m, d)
        self.step_contacts = np.zeros(len(SHAPES), dtype=bool)
        self._contacts_now = None
        self.mark_start()

    def tidy(self, max_offset: float = 0.01) -> list[str]:
        """Put the objects back in their slots around the arm, as a person tidying the table would.

        An object more than ``max_offset`` from its slot (or fallen) goes back there, upright and at rest,
        unless the arm is in the way, in which case it stays where it is.  Every object is then at rest,
        and its position is the start of the next command's displacements.  The arm does not move.
        Returns the objects left out of their slots.
        """
        m, d = self.model, self.data
        assert self.scene is not None, "reset the world with a scene first"
        left = []
        for slot, shape in enumerate(self.scene.shapes):
            adr, dadr = self._obj_qadr[shape], self._obj_dadr[shape]
            home = np.array([*self.slot_xy[slot], self.table_height + self._rest_z[shape]])
            d.qvel[dadr:dadr + 6] = 0.0
            if np.hypot(*(d.qpos[adr:adr + 2] - home[:2])) <= max_offset and abs(d.qpos[adr + 2] - home[2]) < 0.01:
                continue
            before = d.qpos[adr:adr + 7].copy()
            d.qpos[adr:adr + 3] = home
            d.qpos[adr + 3:adr + 7] = (1.0, 0.0, 0.0, 0.0)
            mujoco.mj_forward(m, d)
            arm, _ = self._contacts_list()
            if arm[SHAPES.index(shape)]:
                d.qpos[adr:adr + 7] = before
                left.append(shape)
        d.qvel[self._arm_dof] = 0.0
        d.ctrl[:] = self.arm_angles()
        mujoco.mj_forward(m, d)
        self.step_contacts = np.zeros(len(SHAPES), dtype=bool)
        self._contacts_now = None
        self.mark_start()
        return left

    def _contacts_list(self) -> tuple[np.ndarray, np.ndarray]:
        arm = np.zeros(len(SHAPES) + 1, dtype=bool)
        hand = np.zeros(len(SHAPES) + 1, dtype=bool)
        self._mark_contacts(arm, hand)
        return arm[:-1], hand[:-1]

    def pose_arm(self, arm_qpos: np.ndarray) -> None:
        """Put the arm at ``arm_qpos`` (targets too) without stepping; recompute positions and contacts."""
        self.data.qpos[self._arm_qpos] = arm_qpos
        self.data.qvel[self._arm_dof] = 0.0
        self.data.ctrl[:] = arm_qpos
        mujoco.mj_forward(self.model, self.data)
        self._contacts_now = None

    def mark_start(self) -> None:
        """Take the objects' current positions as the origin of their displacements."""
        self.start_positions = self.object_positions().copy()

    def step(self, joint_targets: np.ndarray, n_substeps: int) -> np.ndarray:
        """Set the position actuators' targets and advance ``n_substeps`` physics steps.

        Returns the targets the actuators were given: ``joint_targets`` clipped to the joint ranges.

        The contact list is read after every physics step, so ``step_contacts``
        holds each object any arm geom touched at any moment of the step, not
        only at its end (a brush between two control steps counts).
        """
        if n_substeps < 1:
            raise ValueError(f"n_substeps must be >= 1, got {n_substeps!r}")
        m, d = self.model, self.data
        sent = np.minimum(np.maximum(joint_targets, self.joint_low), self.joint_high)
        d.ctrl[:] = sent
        touched = np.zeros(len(SHAPES) + 1, dtype=bool)
        for _ in range(n_substeps - 1):
            mujoco.mj_step(m, d)
            self._mark_contacts(touched)
        mujoco.mj_step(m, d)
        self._contacts_now = None
        arm, hand = self.contacts()  # at the end of the step, kept for contacts() until the next change
        self._contacts_now = (arm, hand)
        self.step_contacts = touched[:-1] | arm
        return sent

    def _mark_contacts(self, arm: np.ndarray, hand: np.ndarray | None = None) -> None:
        """Set ``arm[i]`` (and ``hand[i]``) for each object i an arm (hand) geom touches now.

        Both arrays have one entry more than there are objects: pairs that are not
        arm-object contacts look up -1 and land there.
        """
        d = self.data
        if d.ncon:
            pairs = d.contact.geom @ self._pair_index
            arm[self._arm_object_pair[pairs]] = True
            if hand is not None:
                hand[self._hand_object_pair[pairs]] = True

    # ------------------------------------------------------------ measurements
    def arm_angles(self) -> np.ndarray:
        """The four arm joint angles (radians)."""
        return self.data.qpos[self._arm_qpos].copy()

    def joint_targets(self) -> np.ndarray:
        return self.data.ctrl.copy()

    def scaled_arm_angles(self) -> np.ndarray:
        """Arm angles mapped linearly from the joint ranges onto [-1, 1]."""
        q = self.data.qpos[self._arm_qpos]
        return 2.0 * (q - self.joint_low) / (self.joint_high - self.joint_low) - 1.0

    def hand_position(self) -> np.ndarray:
        """World position of the index fingertip (the effector)."""
        return self.data.site_xpos[self._fingertip].copy()

    def touch_force(self) -> float:
        return float(self.data.sensordata[self._touch_adr])

    def touch(self) -> float:
        """The touch sensor read as 0/1: normal force in the fingertip zone above the threshold."""
        return 1.0 if self.touch_force() > self.touch_threshold else 0.0

    def contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Boolean (3,) arrays by SHAPES: objects touched now by any arm geom, and by the hand.

        One pass over MuJoCo's contact list serves both (the env reads both every step);
        right after ``step`` they are the ones ``step`` read after its last physics step.
        """
        if self._contacts_now is not None:
            arm, hand = self._contacts_now
            return arm.copy(), hand.copy()
        return self._contacts_list()

    def object_positions(self) -> np.ndarray:
        """(3, 3) centre positions of block, cylinder, ball (SHAPES order)."""
        return self.data.xpos[self._obj_body_ids]

    def planar_displacements(self, positions: np.ndarray | None = None) -> np.ndarray:
        """(3,) distance each object moved along the table (x, y) since ``mark_start``."""
        p = self.object_positions() if positions is None else positions
        d = p[:, :2] - self.start_positions[:, :2]
        return np.sqrt((d * d).sum(axis=1))

    def fallen(self, positions: np.ndarray | None = None) -> np.ndarray:
        """Boolean (3,): objects whose centre is below the table top by more than the margin."""
        p = self.object_positions() if positions is None else positions
        return p[:, 2] < self.table_height - self.table_margin

    # -------------------------------------------------------- scene geometry
    def shape_in_slot(self, slot: int | str) -> str:
        assert self.scene is not None, "reset the world with a scene first"
        return self.scene.shapes[slot_index(slot)]

    def object_top(self, shape: str, start: bool = True) -> np.ndarray:
        """Centre of the top of ``shape`` (at its start position, or where it is now)."""
        i = SHAPES.index(shape)
        p = self.start_positions[i] if start else self.object_positions()[i]
        return p + np.array([0.0, 0.0, self._rest_z[shape]])

    def arm_in_collision(self) -> bool:
        """Whether any arm geom touches the table or an object (used to reject initial postures)."""
        n = self.data.ncon
        if n == 0:
            return False
        g1 = self.data.contact.geom1[:n]
        g2 = self.data.contact.geom2[:n]
        return bool(np.any(self._geom_is_arm[g1] | self._geom_is_arm[g2]))
