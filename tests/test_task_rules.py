"""The point and touch rules at their thresholds, to the number, on hand-made snapshots.

The config is a plain namespace with values chosen for these tests (binary fractions, so a distance
computed "exactly at the limit" is exactly the limit), so the tests read the tasks' own rules and not
the defaults of the reward module.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from actionwords.tasks import EpisodeMemory, Goal, Snapshot, Task, get_task, register, registered
from actionwords.tasks.base import cm, contacts_in_step, others_mask, planar_distance, wrong_object

CFG = SimpleNamespace(
    point_clearance=0.0625, point_cone=0.5, cone_radius=0.03125, contact_penalty=4.0, point_tolerance=0.03125,
    window_other_max_displacement=0.0078125, touch_clearance=-0.0078125, touch_cone=1.5,
    touch_other_max_displacement=0.015625, wrong_object_penalty=6.0, touch_max_displacement=0.015625,
    touch_push_penalty=1.25, touch_bonus=3.0)
TOP = np.array([0.25, -0.125, 0.625])
CENTRE = np.array([0.25, -0.125, 0.5])
T = 1
NAMES = ("red block", "green cylinder", "blue ball")
F3 = (False, False, False)


def snap(hand, *, disp=(0.0, 0.0, 0.0), arm=F3, arm_step=None, hand_touch=F3, positions=None):
    return Snapshot(hand=np.asarray(hand, float), touch=float(any(hand_touch)), arm_contacts=np.array(arm),
                    hand_contacts=np.array(hand_touch), displacement=np.asarray(disp, float),
                    positions=np.tile(CENTRE, (3, 1)) if positions is None else np.asarray(positions, float),
                    fallen=np.zeros(3, bool), arm_contacts_step=None if arm_step is None else np.array(arm_step))


def memory(touched=F3, max_disp=(0.0, 0.0, 0.0)):
    m = EpisodeMemory()
    m.ever_touched[:] = touched
    m.max_displacement[:] = max_disp
    return m


def goal(action, cfg=CFG, shoulder=None):
    return Goal.make(action, T, TOP, CENTRE, cfg, shoulder)


# ------------------------------------------------------------------ shared geometry
def test_the_small_helpers():
    np.testing.assert_array_equal(others_mask(3, 1), [True, False, True])
    assert planar_distance([0.1, 0.2, 5.0], [0.4, 0.6, -2.0]) == pytest.approx(0.5)
    s = snap(TOP, arm=(True, False, False))
    np.testing.assert_array_equal(contacts_in_step(s), [True, False, False])
    s = snap(TOP, arm=(True, False, False), arm_step=(False, False, True))
    np.testing.assert_array_equal(contacts_in_step(s), [True, False, True])
    assert cm(0.0125) == "1.2" and cm(0.0126) == "1.3"
    assert cm(0.0102, 0.01) == "1.02" and cm(0.01, 0.01) == "1.0" and cm(0.0112, 0.01) == "1.1"


def test_wrong_object_is_another_objects_contact_or_motion_beyond_the_limit():
    g = goal("touch")
    assert not wrong_object(snap(TOP, arm=(False, True, False), disp=(0.0, 0.5, 0.0)), g, 0.01)  # the target may
    assert wrong_object(snap(TOP, arm=(False, False, True)), g, 0.01)
    assert wrong_object(snap(TOP, arm_step=(True, False, False)), g, 0.01)
    assert not wrong_object(snap(TOP, disp=(0.01, 0.0, 0.01)), g, 0.01)  # at the limit: still allowed
    assert wrong_object(snap(TOP, disp=(0.0, 0.0, 0.0101)), g, 0.01)


def test_memory_keeps_every_contact_and_the_largest_displacement():
    m = EpisodeMemory(n_objects=3)
    assert m.ever_touched.tolist() == [False] * 3 and m.max_displacement.tolist() == [0.0] * 3
    assert m.fallen_at_start.tolist() == [False] * 3 and m.last_distance is None
    m.update(snap(TOP, disp=(0.02, 0.0, 0.01), arm=(True, False, False)))
    d = np.array([0.01, 0.03, 0.0])
    m.update(snap(TOP, disp=d, arm_step=(False, False, True)))
    assert m.ever_touched.tolist() == [True, False, True]
    np.testing.assert_array_equal(m.max_displacement, [0.02, 0.03, 0.01])
    np.testing.assert_array_equal(m.last_displacement, d)
    d[0] = 9.0
    assert m.last_displacement[0] == 0.01  # a copy, not the snapshot's array
    assert EpisodeMemory(n_objects=2).max_displacement.shape == (2,)


def test_a_following_goal_follows_the_target_up_to_follow_max():
    g = Goal("touch", T, np.array([1.0, 2.0, 3.0]), True, np.array([0.0, 0.0, 0.0]), follow_max=0.5)
    at = lambda p: snap(TOP, positions=[[9, 9, 9], p, [9, 9, 9]])  # noqa: E731
    np.testing.assert_allclose(g.position(at([0.3, 0.4, 0.0])), [1.3, 2.4, 3.0])  # 0.5: exactly the limit
    np.testing.assert_allclose(g.position(at([1.2, 1.6, 0.0])), [1.3, 2.4, 3.0])  # 2.0: cut to 0.5
    g.follow_max = 0.0  # without limit
    np.testing.assert_allclose(g.position(at([1.2, 1.6, 0.0])), [2.2, 3.6, 3.0])
    g.follows = False
    np.testing.assert_array_equal(g.position(at([0.6, 0.8, 0.0])), [1.0, 2.0, 3.0])


def test_goal_make_keeps_the_shoulder_on_the_table_plane():
    assert goal("point").shoulder is None
    np.testing.assert_array_equal(goal("point", shoulder=[0.1, -0.2, 0.7]).shoulder, [0.1, -0.2])
    g = Goal.make("touch", 2, [0, 0, 1], [0, 0, 0], CFG, [1, 2, 3])  # integers in, floats kept
    assert g.target == 2 and g.start.dtype == float and g.shoulder.dtype == float and g.point.dtype == float


def test_the_registry():
    assert {"point", "touch", "push"} <= set(registered()) and isinstance(registered(), tuple)
    assert get_task("point").name == "point" and get_task("touch").name == "touch"
    with pytest.raises(ValueError, match="unknown action 'nosuchverb'; expected one of ") as err:
        get_task("nosuchverb")
    assert str(err.value).endswith(", ".join(registered()))

    class Wave(Task):
        name = "wavetest"

    w = Wave()
    assert register(w) is w and get_task("wavetest") is w
    from actionwords.tasks import base
    del base._REGISTRY["wavetest"]
    for call in (lambda: w.goal(0, TOP, CENTRE, CFG), lambda: w.terms({}, None, None, CFG, None),
                 lambda: w.success(None, None, None, CFG), lambda: w.judge(None, None, None, CFG, NAMES)):
        with pytest.raises(NotImplementedError):
            call()
    assert w.aim(goal("point"), CFG) is None
    for bad in ("Wavetest", "wave test", 3):
        with pytest.raises(ValueError, match=f"a task's name must be one lower-case word, got {bad!r}"):
            register(type("Bad", (Task,), {"name": bad})())
    with pytest.raises(ValueError, match="got None"):  # a task without a name
        register(Task())
    assert "Wavetest" not in registered() and "wave test" not in registered()


# ------------------------------------------------------------------ point
def test_point_goal_is_the_spot_above_the_top_seen_through_its_funnel():
    g = goal("point")
    assert g.action == "point" and g.target == T and g.follows is False
    np.testing.assert_array_equal(g.point, TOP + [0, 0, 0.0625])
    np.testing.assert_array_equal(g.start, CENTRE)
    assert g.cone == 0.5 and g.cone_radius == 0.03125


def test_point_distance_is_manhattan_through_the_funnel():
    task, g = get_task("point"), goal("point")
    assert task.manhattan and not get_task("touch").manhattan
    assert task.distance(snap(g.point + [0.03, 0.0, -0.02]), g) == pytest.approx(0.05)  # inside the flat centre
    # 0.3 and 0.4 sideways (0.5 horizontally): the spot rises 0.5 x (0.5 - 0.03125)
    d = task.distance(snap(g.point + [0.3, -0.4, 0.0]), g)
    assert d == pytest.approx(0.3 + 0.4 + 0.5 * (0.5 - 0.03125))


def test_point_penalises_any_contact_in_the_step():
    task, g = get_task("point"), goal("point")
    for s, want in ((snap(g.point), 0.0), (snap(g.point, arm=(False, False, True)), -4.0),
                    (snap(g.point, arm_step=(True, False, False)), -4.0)):
        terms = {}
        task.terms(terms, s, g, CFG, None)
        assert terms == {"contact": want}


def test_point_success_is_at_most_the_tolerance_from_the_spot_and_nothing_ever_touched():
    task, g = get_task("point"), goal("point")
    assert task.miss(snap(g.point + [0.0, 0.0, 0.4]), g) == pytest.approx(0.4)  # the spot itself, no funnel
    assert task.success(snap(g.point + [0.03125, 0, 0]), memory(), g, CFG)  # exactly at the tolerance
    assert not task.success(snap(g.point + [0.0313, 0, 0]), memory(), g, CFG)
    assert not task.success(snap(g.point), memory(touched=(False, False, True)), g, CFG)


def test_point_judged_at_the_end_of_the_window():
    task, g = get_task("point"), goal("point")

    def judge(s, m=None):
        return task.judge(s, m or memory(), g, CFG, NAMES)

    v = judge(snap(g.point + [0.03125, 0, 0]))
    assert v.success and v.reason == ""
    v = judge(snap(g.point + [0.04, 0, 0], arm=(True, False, False)))  # off the spot comes first
    assert v.success is False
    assert v.reason == "fingertip 4.0 cm from the spot above the green cylinder (at most 3.1 allowed)"
    v = judge(snap(g.point + [0.0313, 0, 0]))
    assert v.reason == "fingertip 3.13 cm from the spot above the green cylinder (at most 3.1 allowed)"
    v = judge(snap(g.point, arm=(False, False, True)))
    assert v.success is False and v.reason == "the arm touches the blue ball at the end"
    assert judge(snap(g.point, arm_step=(True, False, False))).success  # a brush within the step is no end contact
    assert judge(snap(g.point), memory(touched=(True, True, True))).success  # nor is one during the window
    # nothing, the target included, may move more than the limit: the most moved is named
    v = judge(snap(g.point, disp=(0.0, 0.009, 0.0)), memory(max_disp=(0.008, 0.0, 0.012)))
    assert v.success is False and v.reason == "the blue ball moved 1.2 cm (at most 0.8 allowed)"
    v = judge(snap(g.point, disp=(0.0, 0.009, 0.0)))
    assert not v.success and v.reason == "the green cylinder moved 0.9 cm (at most 0.8 allowed)"
    v = judge(snap(g.point, disp=(0.0081, 0.0, 0.0)))  # reads 0.8 like the limit: two decimals
    assert v.reason == "the red block moved 0.81 cm (at most 0.8 allowed)"
    assert judge(snap(g.point, disp=(0.0078125, 0.0, 0.0)), memory(max_disp=(0.0, 0.0078125, 0.0))).success


# ------------------------------------------------------------------ touch
def test_touch_goal_is_the_top_seen_through_its_funnel():
    g = goal("touch")
    assert g.action == "touch" and g.target == T and g.follows is False
    np.testing.assert_array_equal(g.point, TOP + [0, 0, -0.0078125])
    np.testing.assert_array_equal(g.start, CENTRE)
    assert g.cone == 1.5 and g.cone_radius == 0.03125


def test_touch_distance_is_euclidean_through_the_funnel():
    task, g = get_task("touch"), goal("touch")
    assert task.distance(snap(g.point + [0.0, 0.03, 0.04]), g) == pytest.approx(0.05)
    # 0.3, 0.4 sideways: the goal rises 1.5 x (0.5 - 0.03125); the hand 0.1 above the goal's own height
    rise = 1.5 * (0.5 - 0.03125)
    d = task.distance(snap(g.point + [0.3, 0.4, 0.1]), g)
    assert d == pytest.approx(np.sqrt(0.5 ** 2 + (0.1 - rise) ** 2))


@pytest.mark.parametrize("disp_t, touching, pushed, bonus", [
    (0.0, True, 0.0, 3.0),
    (0.0078125, True, -0.625, 3.0),  # half the limit
    (0.015625, True, -1.25, 0.0),  # at the limit: no bonus
    (0.05, True, -2.5, 0.0),  # beyond twice the limit: the penalty stops growing
    (0.0, False, 0.0, 0.0),
])
def test_touch_terms_grade_the_pushed_target_and_pay_for_resting_on_it(disp_t, touching, pushed, bonus):
    task, g = get_task("touch"), goal("touch")
    terms = {}
    task.terms(terms, snap(g.point, disp=(0.0, disp_t, 0.0), hand_touch=(False, touching, False)), g, CFG, None)
    assert terms == pytest.approx({"wrong_object": 0.0, "pushed_target": pushed, "touching": bonus})


def test_touch_terms_penalise_the_wrong_object_by_touch_other_max_displacement():
    task, g = get_task("touch"), goal("touch")
    for disp0, wrong in ((0.015625, 0.0), (0.016, -6.0)):
        terms = {}
        task.terms(terms, snap(g.point, disp=(disp0, 0.0, 0.0)), g, CFG, None)
        assert terms["wrong_object"] == wrong


def test_touch_success_at_its_limits():
    task, g = get_task("touch"), goal("touch")
    on = dict(hand_touch=(False, True, False))
    ok = memory(touched=(False, True, False))
    assert task.success(snap(g.point, **on), ok, g, CFG)
    assert not task.success(snap(g.point), ok, g, CFG)
    assert not task.success(snap(g.point, hand_touch=(True, False, True)), ok, g, CFG)  # only the others touched
    assert task.success(snap(g.point, disp=(0.0, 0.0156, 0.0), **on), ok, g, CFG)
    assert not task.success(snap(g.point, disp=(0.0, 0.015625, 0.0), **on), ok, g, CFG)  # exactly at: moved
    assert not task.success(snap(g.point, **on), memory(touched=(False, True, True)), g, CFG)
    assert task.success(snap(g.point, disp=(0.015625, 0.0, 0.015625), **on), ok, g, CFG)  # others at the limit
    assert not task.success(snap(g.point, disp=(0.0, 0.0, 0.0157), **on), ok, g, CFG)
    assert task.success(snap(g.point, **on), memory(touched=(False, False, False)), g, CFG)


def test_touch_judged_at_the_end_of_the_window():
    task, g = get_task("touch"), goal("touch")
    on = dict(hand_touch=(False, True, False))

    def judge(s, m=None):
        return task.judge(s, m or memory(), g, CFG, NAMES)

    v = judge(snap(g.point, **on))
    assert v.success and v.reason == ""
    v = judge(snap(g.point, hand_touch=(True, False, False), disp=(0.0, 0.5, 0.0)))  # no contact comes first
    assert v.success is False and v.reason == "the hand does not touch the green cylinder at the end"
    assert judge(snap(g.point, disp=(0.0, 0.0156, 0.0), **on)).success  # just under the limit
    v = judge(snap(g.point, disp=(0.0, 0.015625, 0.0), **on))  # exactly at the limit: moved
    assert v.success is False and v.reason == "the green cylinder moved 1.6 cm (a touch must move it less than 1.6)"
    v = judge(snap(g.point, disp=(0.0, 0.0158, 0.0), **on), memory(max_disp=(0.5, 0.0, 0.0)))  # the target first
    assert v.reason == "the green cylinder moved 1.58 cm (a touch must move it less than 1.6)"
    # the others: the most either moved during the window or now, beyond window_other_max_displacement
    v = judge(snap(g.point, disp=(0.0, 0.0, 0.0079), **on))
    assert v.success is False and v.reason == "the blue ball moved 0.79 cm (at most 0.8 allowed)"
    v = judge(snap(g.point, **on), memory(max_disp=(0.02, 0.0, 0.0)))
    assert not v.success and v.reason == "the red block moved 2.0 cm (at most 0.8 allowed)"
    assert judge(snap(g.point, disp=(0.0078125, 0.0, 0.0), **on), memory(max_disp=(0.0, 0.0, 0.0078125))).success
    assert judge(snap(g.point, **on), memory(touched=(True, True, True))).success  # brushes leave nothing moved


def test_moved_others_names_the_first_other_object_beyond_the_limit():
    g = goal("touch")
    s = snap(TOP, disp=(0.0, 0.5, 0.03))
    assert Task.moved_others(s, memory(max_disp=(0.02, 0.0, 0.0)), g, 0.01, NAMES) == \
        "the red block moved 2.0 cm (at most 1.0 allowed)"
    assert Task.moved_others(s, memory(), g, 0.01, NAMES) == "the blue ball moved 3.0 cm (at most 1.0 allowed)"
    assert Task.moved_others(snap(TOP, disp=(0.01, 0.5, 0.0)), memory(), g, 0.01, NAMES) == ""
