"""The MuJoCo table world and its measurements.

``TableWorld`` owns one ``MjModel``/``MjData`` pair of a table layout
(``world.layout``; the model is ``assets/scene.xml`` with the layout's slots
and objects, ``world.build``; the paper's table by default).  It sets a scene (which object in which slot, in which colour), moves the arm
by joint targets, and reads the world by name: hand position, touch sensor,
which objects the arm touches, how far each object has moved, whether
anything fell off the table.  It knows nothing of rewards or learning
(dm_control's Physics/Task split).

Which objects the arm touches is measured by MuJoCo: the model gets two contact
sensors (``data="found"``) per object, one for the arm's geoms and one for the
hand's (the geoms of the subtrees of ``ARM_ROOT`` and ``HAND_ROOT``), added to the
layout's model when it is compiled (``build_model``).  A control step runs
its physics steps in one call to ``mujoco.rollout``, which records every
sensor after every physics step, so a contact at any physics step of a control
step is seen without a Python loop over the steps (with MuJoCo's sleeping
islands on, ``mj_step`` one by one: see ``TableWorld.step``).
"""

from __future__ import annotations

import math

import mujoco
import mujoco.rollout
import numpy as np

from actionwords.lexicon import Scene, slot_index
from actionwords.world.build import build_spec, scene_xml_path  # noqa: F401  (scene_xml_path: the file's path)
from actionwords.world.kinematics import ARM_JOINTS
from actionwords.world.layout import DEFAULT_LAYOUT, Layout

#: geoms of the arm that can touch things; the hand is palm + index finger
HAND_GEOMS: tuple[str, ...] = ("r_palm", "r_index")
ARM_GEOMS: tuple[str, ...] = ("r_upper_arm", "r_forearm") + HAND_GEOMS
#: the bodies whose subtrees hold the arm's and the hand's geoms: of the geoms that collide, exactly ``ARM_GEOMS``
#: and ``HAND_GEOMS`` (``build_model`` checks it)
ARM_ROOT, HAND_ROOT = "r_upper_arm", "r_hand"

#: posture the arm takes while the eye camera photographs the table: hanging
#: at the side, out of the camera's view (radians)
REST_POSTURE = np.radians([0.0, 10.0, 0.0, 20.0])


#: prefix of the contact sensors ``build_model`` adds, one per (``ARM_ROOT`` or ``HAND_ROOT``, object)
CONTACT_SENSOR_PREFIX = "aw_contact"

_FULLPHYSICS = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
_CTRL = int(mujoco.mjtState.mjSTATE_CTRL)


def clip(x: float, low: float, high: float) -> float:
    """``x`` clipped to ``low..high`` (NaN stays NaN), as NumPy's ``minimum(maximum(x, low), high)`` clips it.

    On a few Python floats a conditional costs a fraction of NumPy's calls, or of Python's ``min`` and ``max``.
    """
    return low if x < low else high if x > high else x


def contact_sensor_name(root: str, shape: str) -> str:
    return f"{CONTACT_SENSOR_PREFIX}_{root}_{shape}"


def set_physics(model: mujoco.MjModel, timestep: float | None = None, sleep: bool = False) -> mujoco.MjModel:
    """``model`` with the env's physics settings: its physics step (``timestep`` seconds; None: the model's own)
    and MuJoCo's sleeping islands (``sleep``). Call it before making the model's ``MjData``: MuJoCo computes the
    static bodies' quantities for sleeping when the data is made."""
    if timestep is not None:
        model.opt.timestep = timestep
    if sleep:
        model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    return model


def build_model(layout: Layout = DEFAULT_LAYOUT) -> mujoco.MjModel:
    """The layout's model plus one contact sensor per (``ARM_ROOT`` then ``HAND_ROOT``, object), the shapes in order.

    Each sensor reports ``found``: how many contacts in ``mjData.contact`` involve the object and a geom of the
    root's subtree (either order, excluded gap-zone contacts included), i.e. what a scan of the contact list for
    ``ARM_GEOMS`` (``HAND_GEOMS``) finds: two sensors per object instead of one per arm geom, each physics step
    scanning the list half as often.  Sensors do not act on the physics: the model steps bit for bit as the
    layout's model alone does (for the paper's layout, the scene file's).
    """
    spec = build_spec(layout)
    for root in (ARM_ROOT, HAND_ROOT):
        for shape in layout.shape_names:
            sensor = spec.add_sensor(name=contact_sensor_name(root, shape), type=mujoco.mjtSensor.mjSENS_CONTACT,
                                     objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=root,  # the body's subtree
                                     reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=shape)
            sensor.intprm[0] = 1  # data="found" (bit 0 of the data fields)
            sensor.intprm[1] = 0  # reduce="none"
            sensor.intprm[2] = 1  # num="1"
    model = spec.compile()
    for root, geoms in ((ARM_ROOT, ARM_GEOMS), (HAND_ROOT, HAND_GEOMS)):
        if colliding_geoms(model, root) != set(geoms):  # pragma: no cover - a change of the arm's model
            raise RuntimeError(f"the colliding geoms under body {root!r} must be {', '.join(geoms)}")
    return model


def colliding_geoms(model: mujoco.MjModel, root: str) -> set[str]:
    """The names of the geoms that can collide (contype or conaffinity set) in the subtree of body ``root``."""
    top = model.body(root).id
    found = set()
    for g in range(model.ngeom):
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        b = int(model.geom_bodyid[g])
        while b not in (top, 0):
            b = int(model.body_parentid[b])
        if b == top:
            found.add(model.geom(g).name)
    return found


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice if its entries run on one by one, else itself."""
    start = int(index[0])
    if np.array_equal(index, np.arange(start, start + len(index))):
        return slice(start, start + len(index))
    return index


class TableWorld:
    """The simulated iCub at its table (``layout``: the paper's by default), read and driven by name.

    Objects are indexed in the layout's shape order (``shapes``) in every array it returns.
    """

    def __init__(self, touch_threshold: float = 0.05, table_margin: float = 0.05, layout: Layout = DEFAULT_LAYOUT,
                 timestep: float | None = None, sleep: bool = False):
        self.layout = layout
        self.shapes = shapes = layout.shape_names
        self._rgba = {c.name: c.rgba for c in layout.colors}
        self.model = set_physics(build_model(layout), timestep, sleep)
        #: sleeping islands on: ``step`` then calls ``mj_step`` one by one (see there)
        self.sleep = bool(sleep)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.touch_threshold = float(touch_threshold)
        self._arm_qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in ARM_JOINTS])
        self._arm_dof = np.array([m.jnt_dofadr[m.joint(j).id] for j in ARM_JOINTS])
        self.joint_low = m.jnt_range[[m.joint(j).id for j in ARM_JOINTS], 0].copy()
        self.joint_high = m.jnt_range[[m.joint(j).id for j in ARM_JOINTS], 1].copy()
        # the ranges as Python floats, for step's clip and scaled_arm_angles
        self._low_list, self._high_list = self.joint_low.tolist(), self.joint_high.tolist()
        self._span_list = (self.joint_high - self.joint_low).tolist()
        self._arm_q = _as_slice(self._arm_qpos)  # a slice where the addresses run on (cheaper than an index array)
        self._fingertip = m.site("r_fingertip").id
        self._jacp = np.zeros((3, m.nv))  # fingertip_jacobian's buffer (mj_jacSite fills every entry)
        self._touch_adr = m.sensor_adr[m.sensor("r_touch").id]
        self._obj_body = {s: m.body(s).id for s in shapes}
        self._obj_body_ids = np.array([self._obj_body[s] for s in shapes])
        self._obj_bodies = _as_slice(self._obj_body_ids)
        self._obj_geom = {s: m.geom(s).id for s in shapes}
        self._obj_qadr = {s: m.jnt_qposadr[m.joint(s).id] for s in shapes}
        self._obj_dadr = {s: m.jnt_dofadr[m.joint(s).id] for s in shapes}
        self.slot_xy = np.array([m.site(f"slot_{s}").pos[:2] for s in layout.slot_names])
        self.table_height = float(m.site(f"slot_{layout.slot_names[0]}").pos[2])
        self.table_margin = float(table_margin)
        self._geom_is_arm = np.zeros(m.ngeom, dtype=bool)
        self._geom_is_arm[[m.geom(g).id for g in ARM_GEOMS]] = True
        # the contact sensors: one block of 2 x len(shapes) sensordata values, the arm's then the hand's
        adr = [m.sensor_adr[m.sensor(contact_sensor_name(r, s)).id] for r in (ARM_ROOT, HAND_ROOT) for s in shapes]
        if adr != list(range(adr[0], adr[0] + len(adr))):
            raise RuntimeError("the contact sensors must be one block")  # pragma: no cover
        self._contact = slice(adr[0], adr[0] + len(adr))
        self._arm_contact = slice(adr[0], adr[0] + len(shapes))  # the arm's (the hand's geoms are among them)
        # mujoco.rollout's buffers (one rollout of n physics steps), made by _rollout_buffers
        self._rollout = mujoco.rollout.Rollout(nthread=0)
        self._roll_models, self._roll_datas = [m], [self.data]
        self._state0 = np.empty((1, mujoco.mj_stateSize(m, _FULLPHYSICS)))
        self._warmstart0 = np.empty((1, m.nv))
        self._state0_row, self._warmstart0_row = self._state0[0], self._warmstart0[0]
        self._warnings = self.data.warning.number  # a view of the warning counters (rollout clears them first)
        # views of the data's arrays, taken once: MjData keeps its buffers for its lifetime, and reading through
        # a view skips the bindings' attribute lookup, which costs more than the read on these few values
        d = self.data
        self._qpos, self._ctrl, self._xpos, self._site_xpos = d.qpos, d.ctrl, d.xpos, d.site_xpos
        self._sensors, self._qacc_warmstart = d.sensordata, d.qacc_warmstart
        self._found_now = self._sensors[self._contact]  # the contact sensors' block (a view)
        self._control: np.ndarray | None = None
        self._sensordata: np.ndarray | None = None
        self._found_steps: np.ndarray | None = None
        # resting height of each shape's centre above the table
        self._rest_z = {s.name: s.half_height for s in layout.shapes}
        self._index = {s: i for i, s in enumerate(shapes)}
        self._n = len(shapes)
        # "no object touched", the answer of most steps: one read-only array, given out instead of new zeros
        self._untouched = np.zeros(self._n, dtype=bool)
        self._untouched.flags.writeable = False
        self.scene: Scene | None = None
        self.start_positions = np.zeros((len(shapes), 3))
        self.step_contacts = self._untouched  # objects the arm touched during the last step
        mujoco.mj_forward(m, self.data)
        #: the shoulder's centre (where the roll and yaw axes meet); no arm joint moves it (the torso is fixed)
        self.shoulder = self.data.xpos[m.body("r_shoulder_roll_link").id].copy()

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
            m.geom_rgba[self._obj_geom[shape]] = self._rgba[color]
        d.qpos[self._arm_qpos] = arm_qpos
        d.ctrl[:] = arm_qpos
        mujoco.mj_forward(m, d)
        self.step_contacts = self._untouched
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
            arm, _ = self.contacts()
            if arm[self._index[shape]]:
                d.qpos[adr:adr + 7] = before
                left.append(shape)
        d.qvel[self._arm_dof] = 0.0
        d.ctrl[:] = self.arm_angles()
        mujoco.mj_forward(m, d)
        self.step_contacts = self._untouched
        self.mark_start()
        return left

    def pose_arm(self, arm_qpos: np.ndarray) -> None:
        """Put the arm at ``arm_qpos`` (targets too) without stepping; recompute positions and contacts."""
        self.data.qpos[self._arm_qpos] = arm_qpos
        self.data.qvel[self._arm_dof] = 0.0
        self.data.ctrl[:] = arm_qpos
        mujoco.mj_forward(self.model, self.data)

    def mark_start(self) -> None:
        """Take the objects' current positions as the origin of their displacements."""
        self.start_positions = self.object_positions().copy()

    @property
    def start_positions(self) -> np.ndarray:
        """(n, 3) the objects' positions at ``mark_start``, the origin of their displacements (replaced by
        ``mark_start``, not changed in place: ``planar_displacements`` reads a copy of their x and y)."""
        return self._start_positions

    @start_positions.setter
    def start_positions(self, positions: np.ndarray) -> None:
        self._start_positions = positions
        self._start_xy = [(float(x), float(y)) for x, y, _ in positions]  # for planar_displacements

    def step(self, joint_targets: np.ndarray, n_substeps: int) -> list[float]:
        """Set the position actuators' targets and advance ``n_substeps`` physics steps.

        Returns the targets the actuators were given: ``joint_targets`` clipped to the joint ranges, a list of
        floats (one per joint).

        ``step_contacts`` holds each object any arm geom touched at any moment of
        the step, not only at its end (a brush between two control steps counts):
        the physics steps run in one ``mujoco.rollout`` call, which records the
        contact sensors after each of them.  The rollout starts from the data's
        own state and warm start, so the trajectory is the one ``n_substeps`` calls
        of ``mj_step`` give, bit for bit (``tests/test_physics_step.py``).  The
        rollout also zeroes ``qfrc_applied`` and ``xfrc_applied`` and puts mocap
        bodies and equality constraints back to the model's values; this world
        uses none of them.

        With sleeping islands on (``sleep``) the physics steps are ``mj_step`` calls one by one, the sensors
        recorded after each: which bodies sleep is not part of the state a rollout starts from (only a copy of
        the whole ``MjData`` holds it), so the redo at a warning could not restore it. The loop costs 1-3 µs
        more a control step (``benchmarks/step_loop_timing.py``).
        """
        if n_substeps < 1:
            raise ValueError(f"n_substeps must be >= 1, got {n_substeps!r}")
        if isinstance(joint_targets, np.ndarray):
            joint_targets = joint_targets.tolist()
        sent = [clip(t, lo, hi) for t, lo, hi in zip(joint_targets, self._low_list, self._high_list)]
        control, sensordata = self._control, self._sensordata
        if control is None or control.shape[1] != n_substeps:
            control, sensordata = self._rollout_buffers(n_substeps)
        if self.sleep:
            self._step_one_by_one(sent, n_substeps, sensordata, restore=False)
        else:
            control[0] = sent  # the same targets at every physics step
            mujoco.mj_getState(self.model, self.data, self._state0_row, _FULLPHYSICS)
            self._warmstart0_row[:] = self._qacc_warmstart
            self._rollout.rollout(self._roll_models, self._roll_datas, self._state0, control, control_spec=_CTRL,
                                  skip_checks=True, nstep=n_substeps, initial_warmstart=self._warmstart0,
                                  sensordata=sensordata)
            if np.count_nonzero(self._warnings):
                # rollout stops stepping at a warning (a diverging simulation); mj_step steps on: redo it so
                self._step_one_by_one(sent, n_substeps, sensordata)
        found = self._found_steps  # (n_substeps, objects): contacts of the arm found, a view of sensordata
        if np.count_nonzero(found):
            self.step_contacts = np.logical_or.reduce(found > 0.0, axis=0)
        else:  # most steps touch nothing
            self.step_contacts = self._untouched
        return sent

    def _rollout_buffers(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        if self._control is None or self._control.shape[1] != n:
            self._control = np.empty((1, n, self.model.nu))
            self._sensordata = np.empty((1, n, self.model.nsensordata))
            self._found_steps = self._sensordata[0, :, self._arm_contact]
        return self._control, self._sensordata

    def _step_one_by_one(self, sent: list[float], n: int, sensordata: np.ndarray, restore: bool = True) -> None:
        """``n`` calls of ``mj_step``, recording the sensors; ``restore``: first back to the state before
        ``step``'s rollout."""
        m, d = self.model, self.data
        if restore:
            mujoco.mj_setState(m, d, self._state0_row, _FULLPHYSICS)
            d.qacc_warmstart[:] = self._warmstart0_row
        d.ctrl[:] = sent
        for i in range(n):
            mujoco.mj_step(m, d)
            sensordata[0, i] = d.sensordata

    # ------------------------------------------------------------ measurements
    def arm_angles(self) -> np.ndarray:
        """The four arm joint angles (radians)."""
        return self._qpos[self._arm_q].copy()

    def joint_targets(self) -> np.ndarray:
        return self._ctrl.copy()

    def scaled_arm_angles(self) -> list[float]:
        """Arm angles mapped linearly from the joint ranges onto [-1, 1], as Python floats (the observation's
        arm block is written from them, and four values cost less in Python than in NumPy calls)."""
        return [2.0 * (q - lo) / span - 1.0
                for q, lo, span in zip(self._qpos[self._arm_q].tolist(), self._low_list, self._span_list)]

    def hand_position(self) -> np.ndarray:
        """World position of the index fingertip (the effector)."""
        return self._site_xpos[self._fingertip].copy()

    def fingertip_jacobian(self) -> np.ndarray:
        """(3, 4): how the fingertip's position changes with each arm joint angle.

        At the posture MuJoCo last computed positions for: after a step, the start of its last physics
        step (``mj_step`` computes positions, then integrates), which is close enough for a first-order bound."""
        mujoco.mj_jacSite(self.model, self.data, self._jacp, None, self._fingertip)
        return self._jacp[:, self._arm_dof]  # a copy (index array): the buffer is overwritten next call

    def touch_force(self) -> float:
        return float(self._sensors[self._touch_adr])

    def touch(self) -> float:
        """The touch sensor read as 0/1: normal force in the fingertip zone above the threshold."""
        return 1.0 if self.touch_force() > self.touch_threshold else 0.0

    def contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Boolean arrays, one value per object (``shapes`` order): objects touched now by any arm geom, and by
        the hand.

        Read from the contact sensors, i.e. from the contact list of the last
        ``mj_forward`` or (after ``step``) of its last physics step.  When nothing is touched, both are one
        read-only array (as is ``step_contacts`` after such a step).
        """
        found = self._found_now
        if not np.count_nonzero(found):
            return self._untouched, self._untouched
        touched = found > 0.0
        return touched[:self._n], touched[self._n:]

    def object_positions(self) -> np.ndarray:
        """(n, 3) centre positions of the objects (``shapes`` order: block, cylinder, ball on the paper's table)."""
        return self._xpos[self._obj_bodies].copy()

    def planar_displacements(self, positions: np.ndarray | None = None) -> np.ndarray:
        """(n,) distance each object moved along the table (x, y) since ``mark_start``."""
        return self.displacements_and_fallen(positions)[0]

    def fallen(self, positions: np.ndarray | None = None) -> np.ndarray:
        """Boolean (n,): objects whose centre is below the table top by more than the margin."""
        p = self.object_positions() if positions is None else positions
        return p[:, 2] < self.table_height - self.table_margin

    def displacements_and_fallen(self, positions: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``planar_displacements`` and ``fallen`` in one pass over the objects (what a snapshot reads).

        On Python floats: the same operations, each correctly rounded as NumPy's are, so the same values, in a
        fraction of the time NumPy's calls take on three objects.
        """
        p = self.object_positions() if positions is None else positions
        low = self.table_height - self.table_margin
        moved, fallen = [], []
        for (x, y, z), (x0, y0) in zip(p.tolist(), self._start_xy):
            dx, dy = x - x0, y - y0
            moved.append(math.sqrt(dx * dx + dy * dy))
            fallen.append(z < low)
        return np.array(moved), np.array(fallen)

    # -------------------------------------------------------- scene geometry
    def shape_in_slot(self, slot: int | str) -> str:
        assert self.scene is not None, "reset the world with a scene first"
        return self.scene.shapes[slot_index(slot, self.layout.slot_names)]

    def object_top(self, shape: str, start: bool = True) -> np.ndarray:
        """Centre of the top of ``shape`` (at its start position, or where it is now)."""
        i = self._index[shape]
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
