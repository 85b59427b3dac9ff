"""The point, touch, push and pull rules at their thresholds, to the number, on hand-made snapshots.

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
    touch_push_penalty=1.25, touch_bonus=3.0, touch_goal_follows=False, touch_follow_max=0.03, touch_roll_penalty=0.0,
    touch_roll_step=0.001)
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


@pytest.mark.parametrize("before, now, rolling", [
    (0.004, 0.004, 0.0),  # still: nothing
    (0.004, 0.002, 0.0),  # rolled back towards its start: nothing
    (0.004, 0.0055, -3.0),  # 1.5 steps of 1 mm, at 2 a step
    (0.004, 0.012, -10.0),  # 8 mm in one step: the penalty stops at 5 steps' worth
])
def test_touch_roll_penalty_charges_each_step_the_target_moves_on(before, now, rolling):
    task, g = get_task("touch"), goal("touch")
    cfg = SimpleNamespace(**{**vars(CFG), "touch_roll_penalty": 2.0})
    terms = {}
    task.terms(terms, snap(g.point, disp=(0.0, now, 0.0)), g, cfg, np.array([0.0, before, 0.0]))
    assert terms["rolling"] == pytest.approx(rolling)
    terms = {}
    gentle = SimpleNamespace(**{**vars(CFG), "touch_roll_penalty": 0.5})  # any penalty above 0
    task.terms(terms, snap(g.point, disp=(0.0, now, 0.0)), g, gentle, np.array([0.0, before, 0.0]))
    assert terms["rolling"] == pytest.approx(rolling / 4)
    terms = {}  # off (the default): no such term
    task.terms(terms, snap(g.point, disp=(0.0, now, 0.0)), g, CFG, np.array([0.0, before, 0.0]))
    assert "rolling" not in terms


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


# ------------------------------------------------------------------ push and pull (the slide)
SLIDE = SimpleNamespace(**{**vars(CFG), **dict(
    push_reach=-0.03125, push_height=0.015625, push_goal_follows=True, push_follow_max=0.0625, push_outward=True,
    push_other_max_displacement=0.015625, push_progress_weight=32.0, push_min_displacement=0.0625,
    push_reach_radius=0.03125, push_bonus=2.5, push_stuck_penalty=0.75, push_stuck_step=0.001953125,
    push_lift=0.0, push_lift_margin=0.0, pull_straight=False, pull_stage_behind=None, pull_stage_low_lift=None)})
# the shoulder 0.625 straight behind the target along -x: a slide of dx along x changes the target's distance from
# the shoulder by exactly dx, and (0.375, 0.5) from the shoulder is as far from it as the target's start
SHOULDER = CENTRE[:2] - [0.625, 0.0]
SLIDES = pytest.mark.parametrize("action, sign", [("push", 1.0), ("pull", -1.0)])


def slide_goal(action, cfg=SLIDE, shoulder=SHOULDER):
    return Goal.make(action, T, TOP, CENTRE, cfg, shoulder)


def slid(dx, *, hand=None, disp=None, others=(0.0, 0.0), arm=F3, fallen=F3, dy=0.0):
    """The target slid ``dx`` along x (``dy`` along y), its displacement ``disp`` (|dx| if not given)."""
    positions = np.tile(CENTRE, (3, 1))
    positions[T, :2] += [dx, dy]
    d = (others[0], abs(dx) if disp is None else disp, others[1])
    return Snapshot(hand=np.zeros(3) if hand is None else np.asarray(hand, float), touch=0.0,
                    arm_contacts=np.array(arm), hand_contacts=np.array(F3), displacement=np.asarray(d, float),
                    positions=positions, fallen=np.array(fallen))


def cfg_with(**changes):
    return SimpleNamespace(**{**vars(SLIDE), **changes})


def test_a_straight_pull_aims_along_x_whatever_the_shoulder():
    shoulder = CENTRE[:2] - [0.5, 0.375]  # off the x axis: the line to it is not along x
    g = slide_goal("pull", cfg_with(pull_straight=True), shoulder)
    np.testing.assert_allclose(g.point, CENTRE + [0.03125, 0.0, 0.015625])  # -push_reach along +x: the far side
    bent = slide_goal("pull", SLIDE, shoulder)
    assert abs(bent.point[1] - CENTRE[1]) > 0.01  # on the line to the shoulder
    push = slide_goal("push", cfg_with(pull_straight=True), shoulder)
    assert abs(push.point[1] - CENTRE[1]) > 0.01  # push keeps the shoulder's line


@SLIDES
def test_slide_goal_is_push_reach_along_x_at_push_height_without_a_shoulder(action, sign):
    g = slide_goal(action, shoulder=None)
    assert g.action == action and g.target == T and g.follows is True and g.shoulder is None
    np.testing.assert_array_equal(g.point, CENTRE + [sign * -0.03125, 0.0, 0.015625])
    np.testing.assert_array_equal(g.start, CENTRE)
    assert g.cone == 0.0 and g.cone_radius == 0.03125 and g.follow_max == 0.0625
    assert slide_goal(action, cfg_with(push_goal_follows=False), None).follows is False
    # without push_outward the shoulder does not turn the goal
    g = slide_goal(action, cfg_with(push_outward=False), shoulder=[0.25 - 0.375, -0.125 - 0.5])
    np.testing.assert_array_equal(g.point, CENTRE + [sign * -0.03125, 0.0, 0.015625])


@SLIDES
def test_slide_goal_lies_on_the_line_from_the_shoulder(action, sign):
    g = slide_goal(action)  # straight ahead: the same as along x
    np.testing.assert_array_equal(g.point, CENTRE + [sign * -0.03125, 0.0, 0.015625])
    # the shoulder 0.375 and 0.5 behind the target: the slide runs along (0.6, 0.8) (push) or against it (pull)
    g = slide_goal(action, shoulder=[0.25 - 0.375, -0.125 - 0.5, 0.7])
    np.testing.assert_allclose(g.point, CENTRE + [sign * -0.03125 * 0.6, sign * -0.03125 * 0.8, 0.015625])
    g = slide_goal(action, cfg_with(push_reach=0.0625, push_height=-0.03125), shoulder=[0.25 - 0.375, -0.125 - 0.5])
    np.testing.assert_allclose(g.point, CENTRE + [sign * 0.0625 * 0.6, sign * 0.0625 * 0.8, -0.03125])


@SLIDES
def test_slide_goal_follows_the_target_up_to_push_follow_max(action, sign):
    g = slide_goal(action)
    np.testing.assert_array_equal(g.position(slid(sign * 0.046875)), g.point + [sign * 0.046875, 0.0, 0.0])
    np.testing.assert_array_equal(g.position(slid(sign * 0.25)), g.point + [sign * 0.0625, 0.0, 0.0])
    g = slide_goal(action, cfg_with(push_goal_follows=False))
    np.testing.assert_array_equal(g.position(slid(sign * 0.046875)), g.point)


@SLIDES
def test_slide_gain_and_progress(action, sign):
    task, g = get_task(action), slide_goal(action)
    assert task.gain(slid(sign * 0.046875), g) == 0.046875
    assert task.gain(slid(-sign * 0.046875), g) == -0.046875
    assert task.gain(slid(-0.25, dy=0.5, disp=0.5), g) == 0.0  # around the shoulder: no nearer, no farther
    assert task.progress(slid(-sign * 0.046875), g, SLIDE) == -0.046875
    assert task.progress(slid(-sign * 0.046875), g, cfg_with(push_outward=False)) == 0.046875  # any direction


@SLIDES
@pytest.mark.parametrize("gain, progress", [
    (0.046875, 32.0 * 0.046875),
    (0.125, 4.0),  # twice push_min_displacement: the cap
    (0.25, 4.0),  # beyond it, paid as the cap
    (-0.046875, -32.0 * 0.046875),  # the wrong way costs as much
    (-0.25, -32.0 * 0.25),  # ... without a cap
])
def test_slide_progress_is_a_level_capped_at_twice_the_minimum(action, sign, gain, progress):
    terms = {}
    get_task(action).terms(terms, slid(sign * gain), slide_goal(action), SLIDE, None)
    assert terms["progress"] == progress
    terms = {}
    get_task(action).terms(terms, slid(sign * gain), slide_goal(action), cfg_with(push_progress_weight=0.5), None)
    assert terms["progress"] == progress / 64.0  # a weight under 1 pays too
    terms = {}
    get_task(action).terms(terms, slid(sign * gain), slide_goal(action), cfg_with(push_progress_weight=0.0), None)
    assert "progress" not in terms


@SLIDES
def test_slide_terms_penalise_the_wrong_object_by_push_other_max_displacement(action, sign):
    task, g = get_task(action), slide_goal(action)
    for s, want in ((slid(0.0, others=(0.015625, 0.015625)), 0.0), (slid(0.0, others=(0.0, 0.0157)), -6.0),
                    (slid(0.0, arm=(True, False, False)), -6.0), (slid(sign * 0.25, arm=(False, True, False)), 0.0)):
        terms = {}
        task.terms(terms, s, g, SLIDE, None)
        assert terms["wrong_object"] == want


@SLIDES
def test_slide_bonus_once_pushed_past_the_threshold_with_the_hand_within_push_reach_radius(action, sign):
    task, g = get_task(action), slide_goal(action)

    def bonus(dx, off, cfg=SLIDE, disp=None, dy=0.0):
        s = slid(dx, disp=disp, dy=dy)
        s.hand = g.position(s) + off
        terms = {}
        task.terms(terms, s, g, cfg, None)
        return terms["pushed"]

    inside, edge = [0.0, 0.0, 0.0312], [0.0, 0.0, 0.03125]
    assert bonus(sign * 0.0625, inside) == 2.5  # exactly the threshold
    assert bonus(sign * 0.0625, [0.0, -0.0312, 0.0]) == 2.5
    assert bonus(sign * 0.0625, edge) == 0.0  # exactly the radius: not reached
    assert bonus(sign * 0.0624, inside) == 0.0  # short of the threshold
    assert bonus(sign * 0.25, [0.0, 0.0, 0.0]) == 2.5  # far beyond: the goal stopped at push_follow_max
    assert bonus(-sign * 0.0625, inside) == 0.0  # the wrong way
    assert bonus(-sign * 0.0625, inside, cfg_with(push_outward=False)) == 2.5  # any way, without push_outward
    assert bonus(-0.25, inside, disp=0.0625, dy=0.5) == 0.0  # no gain (around the shoulder): not pushed
    assert bonus(0.0, inside, disp=0.0625) == 0.0  # moved and back again: no gain


@SLIDES
def test_slide_stuck_penalty_only_in_steps_of_contact_that_move_the_target_less_than_push_stuck_step(action, sign):
    task, g = get_task(action), slide_goal(action)
    touching = (False, True, False)

    def stuck(dx, last, arm=touching, cfg=SLIDE):
        terms = {}
        task.terms(terms, slid(dx, arm=arm), g, cfg, None if last is None else np.array([0.0, last, 0.0]))
        return terms["stuck"]

    assert stuck(sign * 0.03125, 0.03125 - 0.001953125) == 0.0  # grew by exactly push_stuck_step
    assert stuck(sign * 0.03125, 0.03125 - 0.0019) == -0.75  # grew by less
    assert stuck(sign * 0.03125, 0.03125) == -0.75
    assert stuck(sign * 0.03125, None) == -0.75  # the first step: no step before to compare with
    assert stuck(sign * 0.03125, 0.03125, arm=(True, False, True)) == 0.0  # not touching the target
    assert stuck(sign * 0.0625, 0.0625) == 0.0  # pushed past the threshold: no longer stuck
    assert stuck(sign * 0.0624, 0.0624) == -0.75
    assert stuck(-sign * 0.0625, 0.0625) == -0.75  # past it the wrong way: still stuck
    assert stuck(sign * 0.03125, 0.0, cfg=cfg_with(push_stuck_step=0.0)) == -0.75  # 0: every step of contact
    assert stuck(sign * 0.03125, 0.03125, cfg=cfg_with(push_stuck_step=0.0)) == -0.75


@SLIDES
def test_slide_distance_is_euclidean_to_the_following_goal(action, sign):
    task, g = get_task(action), slide_goal(action)
    s = slid(sign * 0.25)
    s.hand = g.position(s) + [0.0, 0.375, -0.5]
    assert task.distance(s, g) == 0.625


@SLIDES
def test_slide_terms_are_these_four(action, sign):
    terms = {}
    get_task(action).terms(terms, slid(sign * 0.0625, hand=None), slide_goal(action), SLIDE, None)
    assert set(terms) == {"wrong_object", "progress", "pushed", "stuck"}


@SLIDES
def test_slide_success_at_its_limits(action, sign):
    task, g = get_task(action), slide_goal(action)

    def ok(s, cfg=SLIDE):
        return task.success(s, memory(), g, cfg)

    assert ok(slid(sign * 0.0625))  # exactly the threshold
    assert not ok(slid(sign * 0.0624))
    assert ok(slid(sign * 0.0625, others=(0.015625, 0.015625)))  # the others exactly at their limit
    assert not ok(slid(sign * 0.0625, others=(0.0157, 0.0)))
    assert not ok(slid(sign * 0.0625, others=(0.0, 0.0157)))
    assert not ok(slid(-sign * 0.0625))  # the wrong way
    assert not ok(slid(-0.25, dy=0.5, disp=0.0625))  # no gain: around the shoulder
    assert ok(slid(sign * 2 ** -20, disp=0.0625))  # the least gain will do
    assert ok(slid(-sign * 0.0625), cfg_with(push_outward=False))  # any direction without push_outward
    assert not ok(slid(-sign * 0.0624), cfg_with(push_outward=False))
    for i in range(3):  # anything fallen
        assert not ok(slid(sign * 0.0625, fallen=tuple(j == i for j in range(3))))
    assert ok(slid(sign * 0.0625, arm=(True, True, True)))  # contacts alone do not matter here


@SLIDES
def test_slide_judged_at_the_end_of_the_window(action, sign):
    task, g = get_task(action), slide_goal(action)
    wrong = "pulled" if action == "push" else "pushed"

    def judge(s, m=None, cfg=SLIDE):
        return task.judge(s, m or memory(), g, cfg, NAMES)

    v = judge(slid(sign * 0.0625))  # exactly the threshold
    assert v.success and v.reason == ""
    v = judge(slid(sign * 0.0624))
    assert v.success is False and v.reason == "the green cylinder moved 6.24 of 6.2 cm"
    v = judge(slid(sign * 0.03125))
    assert v.success is False and v.reason == "the green cylinder moved 3.1 of 6.2 cm"
    v = judge(slid(-sign * 0.0625))
    towards = "towards the robot, not pushed away" if action == "push" else "away from the robot, not pulled towards it"
    assert v.success is False and v.reason == f"the green cylinder was {wrong} 6.2 cm {towards}"
    v = judge(slid(-0.25, dy=0.5, disp=0.5))  # no gain at all is the wrong way too
    assert v.success is False and v.reason.startswith(f"the green cylinder was {wrong} ") and v.reason.endswith(towards)
    assert judge(slid(sign * 2 ** -20, disp=0.0625)).success
    # the direction is judged even without push_outward
    assert not judge(slid(-sign * 0.0625), cfg=cfg_with(push_outward=False)).success
    # the others: window_other_max_displacement (not push_other_max_displacement), now or during the window
    assert judge(slid(sign * 0.0625, others=(0.0078125, 0.0)), memory(max_disp=(0.0, 0.0, 0.0078125))).success
    v = judge(slid(sign * 0.0625, others=(0.0, 0.0079)))
    assert v.success is False and v.reason == "the blue ball moved 0.79 cm (at most 0.8 allowed)"
    v = judge(slid(sign * 0.0625), memory(max_disp=(0.0125, 0.5, 0.0)))
    assert v.success is False and v.reason == "the red block moved 1.2 cm (at most 0.8 allowed)"
    # a fall comes first; one already fallen when the command was given does not count
    v = judge(slid(-sign * 0.01, others=(0.5, 0.5), fallen=(False, False, True)))
    assert v.success is False and v.reason == "the blue ball fell off the table"
    v = judge(slid(sign * 0.0625, fallen=(True, True, False)))
    assert v.success is False and v.reason == "the red block fell off the table"
    m = memory()
    m.fallen_at_start[:] = (True, False, False)
    assert judge(slid(sign * 0.0625, fallen=(True, False, False)), m).success
    v = judge(slid(sign * 0.0625, fallen=(True, True, False)), m)
    assert v.reason == "the green cylinder fell off the table"


def test_a_slide_names_its_wrong_way():
    from actionwords.tasks.push import Slide

    with pytest.raises(NotImplementedError):
        Slide.wrong_way("green cylinder", 0.01)
    assert get_task("push").wrong_way("red block", 0.0125) == \
        "the red block was pulled 1.2 cm towards the robot, not pushed away"
    assert get_task("pull").wrong_way("red block", 0.0126) == \
        "the red block was pushed 1.3 cm away from the robot, not pulled towards it"
    assert get_task("push").sign == 1.0 and get_task("pull").sign == -1.0
    assert not get_task("push").manhattan and get_task("push").moves_target and get_task("pull").moves_target


# ------------------------------------------------------------------ the terms every verb shares
SHARED = SimpleNamespace(**vars(CFG), w_distance=2.0, distance_scale=0.5, w_near=0.75, near_scale=0.5,
                         w_approach=0.75, approach_gamma=0.5, fall_penalty=8.0, disturb_penalty=0.75, hold_bonus=0.75)


def test_the_shared_reward_terms_by_hand():
    from actionwords.rewards import reward_terms

    g = goal("point")
    s = snap(g.point + np.array([0.0, 0.0, 0.25]), disp=(0.0, 0.5, 0.002))
    s.fallen = np.array([False, True, False])
    m = memory(max_disp=(0.004, 0.0, 0.0))
    terms = reward_terms(s, g, SHARED, last_distance=0.375, distance=0.25, memory=m)
    assert terms["distance"] == -2.0 * 0.25 / 0.5
    assert terms["near"] == pytest.approx(0.75 * np.exp(-0.25))  # (0.25 / 0.5) ** 2
    assert terms["approach"] == pytest.approx(0.75 * (0.375 - 0.5 * 0.25) / 0.5)
    assert terms["fallen"] == -8.0  # any object on the floor
    assert terms["disturbed"] == -0.75 * 2.0  # point may not move even its target: 0.5 / 0.0078125, capped at 2
    assert terms["hold"] == 0.0  # not met: 25 cm above the spot
    s.fallen[:] = False
    terms = reward_terms(s, goal("touch"), SHARED, distance=0.25, memory=m)
    assert terms["fallen"] == 0.0 and "approach" not in terms  # no distance before: no approach
    assert terms["disturbed"] == pytest.approx(-0.75 * 0.004 / 0.0078125)  # touch may move its target
    off = SimpleNamespace(**{**vars(SHARED), "w_near": 0.0, "w_approach": 0.0, "disturb_penalty": 0.0,
                             "hold_bonus": 0.0})
    terms = reward_terms(s, g, off, last_distance=0.375, distance=0.25, memory=m)
    assert not {"near", "approach", "disturbed", "hold"} & set(terms)
    assert {"near", "approach"} <= set(reward_terms(s, g, SHARED, last_distance=0.375, distance=0.25))
    assert not {"disturbed", "hold"} & set(reward_terms(s, g, SHARED, distance=0.25))  # without the memory
