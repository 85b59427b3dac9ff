"""TableWorld.step against its definition: n calls of mj_step, the contact list scanned after each.

The world runs its physics steps in one ``mujoco.rollout`` call and reads contact
sensors; these tests hold it to the plain loop bit for bit, brushes between
control steps included.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from actionwords.lexicon import SHAPES, Scene
from actionwords.world.physics import ARM_GEOMS, HAND_GEOMS, TableWorld, scene_xml_path

SCENE = "red block, green cylinder, blue ball"
#: a fast sweep of the arm across the objects (radians per control step far beyond the env's 6 degrees)
SWEEP_DEG = ([-20, 30, 60, 80], [-5, 20, 60, 60], [-5, 20, 10, 60], [-5, 20, 60, 60], [-5, 20, 10, 60])


def scanned_contacts(world: TableWorld, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """Objects touched by an arm geom / a hand geom, from a scan of ``data.contact``."""
    m = world.model
    arm_ids = {m.geom(g).id for g in ARM_GEOMS}
    hand_ids = {m.geom(g).id for g in HAND_GEOMS}
    obj = {m.geom(s).id: i for i, s in enumerate(SHAPES)}
    arm = np.zeros(len(SHAPES), dtype=bool)
    hand = np.zeros(len(SHAPES), dtype=bool)
    for g1, g2 in data.contact.geom[: data.ncon]:
        for a, o in ((g1, g2), (g2, g1)):
            if a in arm_ids and o in obj:
                arm[obj[o]] = True
                hand[obj[o]] |= a in hand_ids
    return arm, hand


def plain_step(world: TableWorld, data: mujoco.MjData, targets: np.ndarray, n: int) -> np.ndarray:
    """The definition: ``n`` calls of mj_step, the contact list read after each; returns the step's contacts."""
    data.ctrl[:] = np.clip(targets, world.joint_low, world.joint_high)
    touched = np.zeros(len(SHAPES), dtype=bool)
    for _ in range(n):
        mujoco.mj_step(world.model, data)
        touched |= scanned_contacts(world, data)[0]
    return touched


def same_state(a: mujoco.MjData, b: mujoco.MjData) -> bool:
    return (a.time == b.time and np.array_equal(a.qpos, b.qpos) and np.array_equal(a.qvel, b.qvel)
            and np.array_equal(a.qacc_warmstart, b.qacc_warmstart) and np.array_equal(a.xpos, b.xpos)
            and np.array_equal(a.sensordata, b.sensordata) and np.array_equal(a.tree_asleep, b.tree_asleep))


@pytest.mark.parametrize("n_substeps", [1, 8])
def test_step_is_the_mj_step_loop_bit_for_bit_and_sees_brushes(n_substeps):
    world = TableWorld()
    world.reset(Scene.parse(SCENE), np.radians([-30, 30, 20, 50]))
    twin = mujoco.MjData(world.model)
    mujoco.mj_copyData(twin, world.model, world.data)
    brushes = 0
    rng = np.random.default_rng(0)
    targets = [np.radians(q) for q in SWEEP_DEG] + [world.arm_angles() + rng.uniform(-0.3, 0.3, 4) for _ in range(20)]
    for q in targets:
        world.step(q, n_substeps)
        touched = plain_step(world, twin, q, n_substeps)
        assert same_state(world.data, twin)
        arm, hand = world.contacts()
        arm_now, hand_now = scanned_contacts(world, twin)
        np.testing.assert_array_equal(arm, arm_now)
        np.testing.assert_array_equal(hand, hand_now)
        np.testing.assert_array_equal(world.step_contacts, touched)
        brushes += bool((touched & ~arm_now).any())
    if n_substeps == 8:
        assert brushes > 0  # the sweep touches an object only between two control steps at least once


def test_contacts_after_forward_are_the_contact_lists():
    world = TableWorld()
    world.reset(Scene.parse(SCENE), np.radians([-30, 30, 20, 50]))
    rng = np.random.default_rng(2)
    seen = 0
    for _ in range(300):
        world.pose_arm(rng.uniform(world.joint_low, world.joint_high))
        arm, hand = world.contacts()
        want_arm, want_hand = scanned_contacts(world, world.data)
        np.testing.assert_array_equal(arm, want_arm)
        np.testing.assert_array_equal(hand, want_hand)
        seen += int(arm.any())
    assert seen > 0


@pytest.mark.parametrize("sleep", [False, True], ids=["awake", "sleeping-islands"])
def test_a_warning_mid_step_steps_on_as_mj_step_does(tmp_path, monkeypatch, sleep):
    """rollout stops at a warning; the world then redoes the step with mj_step, which carries on (with sleeping
    islands the world steps with mj_step throughout)."""
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warnings to MUJOCO_LOG.TXT here
    world = TableWorld(sleep=sleep)
    world.reset(Scene.parse(SCENE), np.radians([-30, 30, 20, 50]))
    if sleep:
        for _ in range(5):  # the objects fall asleep
            world.step(world.arm_angles(), 8)
        assert world.data.ntree_awake == 1
    world.data.qvel[-1] = 1e11  # the ball's spin beyond mjMAXVAL: mj_step warns and resets the data
    twin = mujoco.MjData(world.model)
    mujoco.mj_copyData(twin, world.model, world.data)
    q = np.radians([-20, 30, 40, 60])
    world.step(q, 8)
    touched = plain_step(world, twin, q, 8)
    # awake, mj_step finds the bad velocity; with the ball asleep the check skips it, the ball wakes, and the
    # acceleration is found bad instead: a warning and a reset either way
    bad = mujoco.mjtWarning.mjWARN_BADQACC if sleep else mujoco.mjtWarning.mjWARN_BADQVEL
    assert world.data.warning[bad].number > 0
    assert same_state(world.data, twin)
    np.testing.assert_array_equal(world.step_contacts, touched)


def test_sleeping_objects_leave_the_physics_and_wake_at_the_arm_s_touch():
    """With MuJoCo's sleeping islands the objects at rest fall asleep (the arm, actuated, never does); the
    sweep of the arm wakes what it touches, the contact is seen, and the step is still the mj_step loop."""
    world = TableWorld(sleep=True)
    n_objects = len(SHAPES)
    world.reset(Scene.parse(SCENE), np.radians([-30, 30, 20, 50]))
    assert world.data.ntree_awake == world.model.ntree == n_objects + 1  # every tree awake after a reset
    hold = world.arm_angles()
    for _ in range(30):  # the arm held still, away from the objects
        world.step(hold, 8)
    assert world.data.ntree_awake == 1  # only the arm
    start = world.object_positions().copy()
    twin = mujoco.MjData(world.model)
    mujoco.mj_copyData(twin, world.model, world.data)  # the whole data: the sleep state is not in mj_getState
    woke = 0
    for q in [np.radians(q) for q in SWEEP_DEG]:
        world.step(q, 8)
        touched = plain_step(world, twin, q, 8)
        assert same_state(world.data, twin)
        np.testing.assert_array_equal(world.step_contacts, touched)
        woke = max(woke, world.data.ntree_awake - 1)
    assert woke > 0
    assert np.abs(world.object_positions() - start).max() > 1e-3  # what woke was moved by the arm


def test_the_default_env_steps_the_scene_file_s_physics():
    """The default env's timestep is the scene file's and sleeping is off: the model steps as the file's."""
    from actionwords.world.env import ICubTableEnv

    world = ICubTableEnv().world
    file_model = mujoco.MjModel.from_xml_path(scene_xml_path())
    assert world.model.opt.timestep == file_model.opt.timestep
    assert world.model.opt.enableflags == file_model.opt.enableflags
    assert not world.sleep
    fast = TableWorld(timestep=0.01, sleep=True)
    assert fast.model.opt.timestep == 0.01 and fast.model.opt.enableflags & int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    fast.reset(Scene.parse(SCENE), np.radians([-30, 30, 20, 50]))
    fast.step(fast.arm_angles(), 4)
    assert fast.data.time == pytest.approx(0.04)
