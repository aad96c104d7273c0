"""Stick/slip of the dual arm carrying the box: the wrist sensors obey Newton's law.

The two shoulder joints that lift the welded box (left_joint_2, right_joint_2) are driven
open loop, the hold voltages plus 1 V at 2 Hz, against 1 N*m Coulomb (1.25 N*m breakaway)
friction on every joint: the load creeps up and down by about 0.1 mm, its joints sticking
and reversing many times. One physics step a sample (substeps=1), so the force the wrist
sensors read at sample k (from the step k-1 -> k) is the one that accelerated the box over
that step: a_z = (z_k - 2*z_(k-1) + z_(k-2))/Ts² exactly, but for the curvature of z(q)
(measured: the sum then agrees with m*(g + a_z) to 3e-5 N). The tolerance, 1 % of the
weight W = 31.4 N, is 5 times below the 5 % the issue asks of exp3_box_realistic;
stopping a reversing joint by resetting its velocity after the step (before 2026-12-17)
put the sum 2.9 N (9.3 % of W) off and the weld 4.8 um apart.
"""

import math

import numpy as np
import pytest

from arm_sim import dual_arm_plant as dap
from arm_sim import rigid_body
from arm_sim.disturbances import DisturbanceSet
from arm_sim.friction import JointFriction
from arm_sim.friction_solve import friction_torques
from dual_arm_description import robot_model

N = 14
PERIOD_NS = 1_000_000
TS = PERIOD_NS * 1e-9
DRIVEN = [1, 8]                       # left_joint_2, right_joint_2
SAMPLES = 1500
SETTLE = 200                          # samples left out: the start's transient
BOX_MASS = 2.0


@pytest.fixture(scope='module')
def run():
    """The open-loop run: wrist F_z sums (N), box heights (m), weld drifts (m), velocities."""
    model = rigid_body.default_motor_model()
    resistance = model.r_over_l / model.g
    ready = robot_model.posture('ready')
    friction = JointFriction([1.0] * N, [1.25] * N, [0.01] * N)
    plant = dap.DualArmPlant(model, DisturbanceSet(dap.JOINT_NAMES, ()),
                             np.vstack((ready, np.zeros(N), np.zeros(N))), PERIOD_NS,
                             substeps=1, box_mass=BOX_MASS, friction=friction)
    try:
        hold = plant.hold_currents()
        plant.state = np.vstack((ready, np.zeros(N), hold))
        force, height, drift, velocity = [], [], [], []
        for k in range(SAMPLES):
            u = resistance * hold
            u[DRIVEN] += 1.0 * math.sin(2.0 * math.pi * k * TS / 0.5)
            plant.step(u)
            wrenches = plant.wrist_wrenches('world')
            force.append(wrenches['left'].force[2] + wrenches['right'].force[2])
            height.append(plant.box_pose().position[2])
            drift.append(plant.box_closure()[1])
            velocity.append(plant.state[1].copy())
        unresolved = plant.unresolved_friction_solves
    finally:
        plant.close()
    return (np.array(force), np.array(height), np.array(drift), np.array(velocity),
            unresolved)


def test_the_run_sticks_and_reverses_the_driven_joints(run):
    _, height, _, velocity, unresolved = run
    for joint in DRIVEN:
        rest = velocity[SETTLE:, joint] == 0.0
        sticks = np.count_nonzero(~rest[:-1] & rest[1:])
        moving = velocity[SETTLE:, joint][~rest]
        assert sticks >= 4                                   # about 2 reversals a period
        assert np.count_nonzero(np.diff(np.sign(moving))) >= 4
    assert 5e-5 < np.ptp(height[SETTLE:]) < 1e-3            # it moves, 0.1 mm
    assert unresolved == 0


def test_wrist_force_sum_obeys_newtons_law_at_every_sample(run):
    force, height, _, _, _ = run
    mass = BOX_MASS + 2.0 * robot_model.HAND_MASS
    weight = mass * rigid_body.GRAVITY
    acceleration = (height[2:] - 2.0 * height[1:-1] + height[:-2]) / TS ** 2
    residual = np.abs(force[2:] + mass * (rigid_body.GRAVITY + acceleration))[SETTLE:]
    assert residual.max() < 0.01 * weight
    # the load does accelerate: the law is not met by a sum that merely stays at -W
    assert np.max(np.abs(mass * acceleration[SETTLE:])) > 0.03


def test_the_weld_keeps_its_velocity_through_every_stop(run):
    # A velocity reset after the step broke the weld's velocity constraint: its drift,
    # which the Baumgarte term then pulls back, reached 4.8 um; within the step's rows it
    # stays at the integration error.
    _, _, drift, _, _ = run
    assert drift[SETTLE:].max() < 1e-7


@pytest.mark.parametrize('limit, expected, gradient', [
    # joint 1 alone: -c/p = -1 within 1.5 (held, end velocity 0); joint 2 coupled to 3
    # through a rank-1 block (as the weld couples joints): f2 - f3 = 2 held at 0 gradient
    (1.5, [-1.0, 1.0, -1.0], [0.0, 0.0, 0.0]),
    # bounds 0.8: joint 1 slides, f = -0.8, gradient 2*(-0.8) + 2 = 0.4 > 0 (moving +,
    # friction -); joints 2 and 3 at their bounds, f2 - f3 = 1.6 < 2, gradients -0.4, +0.4
    (0.8, [-0.8, 0.8, -0.8], [0.4, -0.4, 0.4]),
])
def test_friction_solve_by_hand(limit, expected, gradient):
    # min 1/2 f'Pf + f'c, |f| <= F: P = diag(2) (+) [[1, -1], [-1, 1]], c = (2, -2, 2)
    # (orthogonal to P's null direction (0, 1, 1), as the plant makes it)
    coupling = np.array([[2.0, 0.0, 0.0], [0.0, 1.0, -1.0], [0.0, -1.0, 1.0]])
    offset = np.array([2.0, -2.0, 2.0])
    limits = np.full(3, limit)
    torque, resolved = friction_torques(coupling, offset, limits, np.zeros(3),
                                        np.zeros(3, dtype=bool))
    np.testing.assert_allclose(torque, expected, atol=1e-12)
    np.testing.assert_allclose(coupling @ torque + offset, gradient, atol=1e-12)
    assert np.all(np.abs(torque) <= limits) and resolved


def _squeeze_rows(tilt):
    """Six weld rows, the first locked joints 0 and 1's sum plus ``tilt`` of free joint 2,
    with joints 0 and 1 locked: the {row 0, joint 0, joint 1} block of rows*rows^T (unit
    mobility) has eigenvalues near 3, 1 and tilt²/3 (its determinant is tilt²), so its
    singular-value ratio is tilt²/9. The weld asks 1 of row 0, the locked rows 0: targets
    that only joint 2 can reconcile, by 1/tilt."""
    jacobian = np.zeros((6, N))
    jacobian[0, [0, 1, 2]] = (1.0, 1.0, tilt)
    jacobian[np.arange(1, 6), np.arange(3, 8)] = 1.0
    weld_target = np.zeros(6)
    weld_target[0] = 1.0
    locked = np.zeros(N, dtype=bool)
    locked[[0, 1]] = True
    return (jacobian, weld_target, None, None), locked


def test_a_nearly_dependent_squeeze_gets_the_least_reaction():
    # tilt 4e-5: ratio 1.8e-10, as the solve that put 4.3 kN between the wrists of
    # exp3_box_realistic PID seed 9 (1.7e-10); the 1e-11 cut-off solved it exactly, joint 2
    # at 2.5e4 rad/s². Cut, it gets the dependent rows' least-norm least squares (tilt 0).
    weld_rows, locked = _squeeze_rows(4e-5)
    acceleration, weld, held = dap.DualArmPlant._constrain_rows(
        np.zeros(N), weld_rows, locked, np.zeros(2), np.eye(N))
    rows = np.vstack((_squeeze_rows(0.0)[0][0], np.eye(N)[locked]))
    target = np.concatenate((weld_rows[1], np.zeros(2)))
    expected = np.linalg.pinv(rows @ rows.T) @ target
    np.testing.assert_allclose(np.concatenate((weld.wrench, held)), expected, atol=1e-3)
    assert np.abs(acceleration).max() < 1.0


def test_a_determined_squeeze_is_solved_exactly():
    # tilt 7e-4: ratio 5.4e-8, as the least determined solve of that run kept (5.3e-8)
    weld_rows, locked = _squeeze_rows(7e-4)
    acceleration, _, _ = dap.DualArmPlant._constrain_rows(
        np.zeros(N), weld_rows, locked, np.zeros(2), np.eye(N))
    np.testing.assert_allclose(weld_rows[0] @ acceleration, weld_rows[1], atol=1e-9)
    np.testing.assert_allclose(acceleration[locked], 0.0, atol=1e-9)
    assert acceleration[2] == pytest.approx(1.0 / 7e-4)
