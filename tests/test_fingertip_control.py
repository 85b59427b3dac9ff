"""The fingertip as the actor's action space: the joint changes that move it, within the joint ranges."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from actionwords.world.env import ICubTableEnv
from actionwords.world.env_config import EnvConfig
from actionwords.world.fingertip_control import joint_change, null_direction, solve3

RNG = np.random.default_rng(7)
#: the arm's fingertip Jacobian at a posture over the table (m/rad; singular values 0.35, 0.25, 0.09)
_ENV = ICubTableEnv()
_ENV.reset(seed=3)
JAC = _ENV.world.fingertip_jacobian()
LOW, HIGH = np.full(4, -1.0), np.full(4, 1.0)


def test_the_null_direction_leaves_the_fingertip_in_place_and_turns_smoothly():
    z = null_direction(JAC)
    np.testing.assert_allclose(JAC @ z, 0.0, atol=1e-12)
    assert np.linalg.norm(z) == pytest.approx(1.0)
    nudged = null_direction(JAC + 1e-4 * RNG.normal(size=JAC.shape))
    assert z @ nudged > 0.99  # no sign flip between nearby postures
    assert not null_direction(np.zeros((3, 4))).any()


def test_the_three_by_three_solve_is_numpys():
    for _ in range(5):
        a = RNG.normal(size=(3, 3))
        a = a @ a.T + 0.1 * np.eye(3)
        b = RNG.normal(size=3)
        np.testing.assert_allclose(solve3(a, b), np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)


def test_the_change_moves_the_fingertip_as_asked_and_swings_the_elbow():
    move = np.array([0.01, -0.02, 0.005])
    z = null_direction(JAC)
    dq = joint_change(JAC, np.zeros(4), LOW, HIGH, move, 0.05, z)
    np.testing.assert_allclose(JAC @ dq, move, atol=3e-4)  # damped: close, not exact
    assert dq @ z == pytest.approx(0.05, abs=1e-3)


def test_a_joint_at_its_limit_is_held_there_and_the_others_move_the_fingertip():
    move = np.array([0.01, -0.02, 0.005])
    free = joint_change(JAC, np.zeros(4), LOW, HIGH, move, 0.0, null_direction(JAC))
    j = int(np.argmax(np.abs(free[:3])))  # a shoulder joint (without the elbow the fingertip keeps its distance
    # from the shoulder: the other three could not reach every change)
    q = np.zeros(4)
    q[j] = HIGH[j] if free[j] > 0 else LOW[j]  # that joint already at the limit it would pass
    dq = joint_change(JAC, q, LOW, HIGH, move, 0.0, null_direction(JAC))
    assert dq[j] == 0.0 and np.all(q + dq <= HIGH) and np.all(q + dq >= LOW)
    np.testing.assert_allclose(JAC @ dq, move, atol=5e-4)  # three joints still reach it (damped)


def test_the_env_moves_the_fingertip_along_the_axis_asked_and_reports_it_in_those_units():
    env = ICubTableEnv(dataclasses.replace(EnvConfig(), action_space="fingertip", max_hand_step=0.0))
    for axis in range(3):
        for sign in (1.0, -1.0):
            env.reset(seed=3, options={"action": "point", "slot": "left", "arm": "rest"})
            before = env.world.hand_position()
            a = np.zeros(4)
            a[axis] = sign
            _, _, _, _, info = env.step(a)
            moved = env.world.hand_position() - before
            assert sign * moved[axis] > 0.01 and sign * moved[axis] > 2 * np.abs(np.delete(moved, axis)).max()
            assert sign * info["applied_action"][axis] > 0.5 and np.abs(np.delete(info["applied_action"], axis)).max() < 0.05
    with pytest.raises(ValueError, match="env.action_space"):
        dataclasses.replace(EnvConfig(), action_space="cartesian").validate()


# -- the rules exactly ----------------------------------------------------------------------------------------


def _damped(jac, move):
    """The damped least-squares joint change for ``move``, by the textbook formula."""
    return jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(3), move)


def test_the_null_direction_of_any_full_rank_jacobian():
    rng = np.random.default_rng(11)
    for _ in range(20):
        jac = rng.normal(size=(3, 4))
        z = null_direction(jac)
        np.testing.assert_allclose(jac @ z, 0.0, atol=1e-12)
        assert np.linalg.norm(z) == pytest.approx(1.0)


def test_an_unheld_change_is_the_damped_least_squares_one():
    move = np.array([0.01, -0.02, 0.005])
    z = null_direction(JAC)
    np.testing.assert_allclose(joint_change(JAC, np.zeros(4), LOW, HIGH, move, 0.05, z),
                               _damped(JAC, move) + 0.05 * z, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_joint_held_part_way_asks_the_rest_of_the_move_of_the_others(sign):
    move = sign * np.array([0.01, -0.02, 0.005])
    free = joint_change(JAC, np.zeros(4), LOW, HIGH, move, 0.0, null_direction(JAC))
    j = int(np.argmax(np.abs(free[:3])))
    q = np.zeros(4)
    q[j] = (HIGH[j] if free[j] > 0 else LOW[j]) - 0.4 * free[j]  # 40 % of its change left before the limit
    dq = joint_change(JAC, q, LOW, HIGH, move, 0.0, null_direction(JAC))
    assert q[j] + dq[j] == (HIGH[j] if free[j] > 0 else LOW[j])  # held exactly at the limit
    others = np.arange(4) != j
    want = _damped(JAC[:, others], move - JAC[:, j] * dq[j])
    np.testing.assert_allclose(dq[others], want, rtol=1e-12, atol=1e-15)


def test_a_joint_that_lands_exactly_on_its_limit_is_not_held():
    move = np.array([0.01, -0.02, 0.005])
    free = joint_change(JAC, np.zeros(4), LOW, HIGH, move, 0.0, null_direction(JAC))
    q = np.zeros(4)
    for j in range(4):
        high, low = HIGH.copy(), LOW.copy()
        if free[j] > 0:
            high[j] = q[j] + free[j]  # exactly where the change takes it
        else:
            low[j] = q[j] + free[j]
        np.testing.assert_array_equal(joint_change(JAC, q, low, high, move, 0.0, null_direction(JAC)), free)


def _reference_change(jac, q, low, high, move):
    """The holding rule written plainly: each pass holds every free joint the change would carry out of its range,
    at its limit, and solves the move for the joints still free; a held joint stays held."""
    held = np.zeros(4, dtype=bool)
    change = _damped(jac, move)
    passes = 1
    while True:
        over = ~held & ((q + change > high) | (q + change < low))
        if not over.any():
            return change, passes
        change = change.copy()
        change[over] = np.clip(q[over] + change[over], low[over], high[over]) - q[over]
        held |= over
        if held.all():
            return change, passes
        change[~held] = _damped(jac[:, ~held], move - jac[:, held] @ change[held])
        passes += 1


def test_joints_held_in_later_passes_stay_held():
    rng = np.random.default_rng(5)
    most = 0
    for _ in range(300):
        jac = rng.normal(size=(3, 4)) * 0.3
        q = rng.uniform(-0.1, 0.1, 4)
        low, high = q - rng.uniform(0.0, 0.05, 4), q + rng.uniform(0.0, 0.05, 4)
        move = rng.normal(size=3) * 0.02
        want, passes = _reference_change(jac, q, low, high, move)
        got = joint_change(jac, q, low, high, move, 0.0, null_direction(jac))
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-10)  # Cramer's rule against NumPy's solve
        assert np.all(q + got <= high + 1e-15) and np.all(q + got >= low - 1e-15)
        most = max(most, passes)
    assert most >= 3  # some changes needed a second and a third pass
