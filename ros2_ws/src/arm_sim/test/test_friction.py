"""Stick/slip friction: the law on its own, and held / breaking away in every plant."""

import math

import numpy as np
import pytest

from absmc_common.motor_model import MotorJointModel, TABLE_I
from arm_sim.disturbances import DisturbanceSet
from arm_sim.errors import ArmSimError
from arm_sim.friction import JointFriction, level, stick_slip_substep
from arm_sim.plant import AnalyticJointPlant

PERIOD_NS = 1_000_000
MT = TABLE_I['Mt']
R = TABLE_I['R']
COULOMB, BREAKAWAY, STRIBECK = 0.5, 0.8, 0.1     # N*m, N*m, rad/s


def law():
    return JointFriction([COULOMB], [BREAKAWAY], [STRIBECK])


def test_level_is_breakaway_at_rest_and_coulomb_when_fast():
    friction = law()
    assert friction.level([0.0])[0] == BREAKAWAY
    # Hand-computed: Fc + (Fs - Fc)*exp(-(v/vs)^2) at v = vs: 0.5 + 0.3/e.
    assert friction.level([-STRIBECK])[0] == pytest.approx(0.5 + 0.3 / math.e, rel=1e-15)
    assert friction.level([10.0])[0] == pytest.approx(COULOMB, abs=1e-12)
    assert level(COULOMB, BREAKAWAY, STRIBECK, STRIBECK) == friction.level([STRIBECK])[0]
    # Without a Stribeck velocity the level drops to Coulomb as soon as the joint moves.
    flat = JointFriction([COULOMB], [BREAKAWAY], [0.0])
    assert flat.level([1e-9])[0] == COULOMB
    assert flat.sliding_torque([2.0])[0] == -COULOMB
    assert flat.sliding_torque([-2.0])[0] == COULOMB


def test_stuck_needs_rest_and_a_torque_within_breakaway():
    friction = law()
    stuck = friction.stuck([0.0, 0.0, 1e-12], [0.79, 0.81, 0.1])
    assert stuck.tolist() == [True, False, False]
    assert friction.stuck([0.0], [-BREAKAWAY]).tolist() == [True]


def test_torque_at_a_sample_by_hand():
    friction = JointFriction([COULOMB] * 4, [BREAKAWAY] * 4, [STRIBECK] * 4)
    torque = friction.torque([0.0, 0.0, 0.0, 0.2], [0.3, -0.9, 0.8, 5.0])
    sliding = -(COULOMB + (BREAKAWAY - COULOMB) * math.exp(-4.0))
    assert torque.tolist() == [-0.3, BREAKAWAY, -0.8, sliding]


def test_breakaway_zero_means_coulomb_and_below_coulomb_is_refused():
    assert JointFriction([0.5], [0.0], [0.0]).breakaway.tolist() == [0.5]
    with pytest.raises(ArmSimError, match='friction.breakaway'):
        JointFriction([0.5], [0.4], [0.0])
    with pytest.raises(ArmSimError, match='friction.coulomb'):
        JointFriction([-0.1], [0.0], [0.0])
    assert not JointFriction([0.0], [0.0], [0.3]).enabled


def motor(gravity=0.0):
    return MotorJointModel.from_physical(**{**TABLE_I, 'N': gravity}, joint_count=1)


def coefficients(model):
    return tuple(float(getattr(model, key)[0]) for key in
                 ('a', 'b', 'c', 'g', 'r_over_l', 'kb_over_l'))


def test_substep_of_a_stuck_joint_integrates_the_current_only():
    model = motor()
    levels = law().scaled([MT])[0]
    u = 0.05                                   # steady current 0.667 A: 0.667 N*m < 0.8
    x = (0.3, 0.0, 0.0)
    for _ in range(100):
        x, stuck = stick_slip_substep(x, 2.5e-4, u, (0.0,) * 3, (0.0,) * 3,
                                      coefficients(model), levels)
        assert stuck
    assert x[0] == 0.3 and x[1] == 0.0
    # The current of a locked rotor: i = (u/R)*(1 - exp(-R*t/L)), t = 25 ms.
    assert x[2] == pytest.approx(u / R * (1.0 - math.exp(-R / TABLE_I['L'] * 0.025)),
                                 rel=1e-9)


def test_a_moving_joint_sticks_when_its_velocity_reaches_zero():
    model = motor()
    levels = law().scaled([MT])[0]
    # No drive: the joint coasts to rest against Coulomb friction and then stays there.
    x = (0.0, 0.05, 0.0)
    steps = 0
    while True:
        x, stuck = stick_slip_substep(x, 2.5e-4, 0.0, (0.0,) * 3, (0.0,) * 3,
                                      coefficients(model), levels)
        steps += 1
        if stuck:
            break
        assert x[1] > 0.0 and steps < 1000
    assert x[1] == 0.0
    rest = x
    for _ in range(100):
        x, stuck = stick_slip_substep(x, 2.5e-4, 0.0, (0.0,) * 3, (0.0,) * 3,
                                      coefficients(model), levels)
        assert stuck and x[0] == rest[0] and x[1] == 0.0


def analytic(friction, gravity=0.0, q0=0.3):
    return AnalyticJointPlant(motor(gravity), DisturbanceSet(['joint_1'], []),
                              [[q0], [0.0], [0.0]], PERIOD_NS, inertia=[MT], friction=friction)


def pybullet_single_link(friction, gravity=0.0, q0=0.3):
    from arm_sim.pybullet_plant import PyBulletSingleLinkPlant
    return PyBulletSingleLinkPlant(motor(gravity), DisturbanceSet(['joint_1'], []),
                                   [[q0], [0.0], [0.0]], PERIOD_NS, inertia=[MT],
                                   friction=friction)


PLANTS = {'analytic': analytic, 'pybullet_single_link': pybullet_single_link}


@pytest.mark.parametrize('plant_type', sorted(PLANTS))
def test_joint_held_below_breakaway_for_one_second(plant_type):
    # 0.05 V drives 0.667 A (0.667 N*m) in steady state, below the 0.8 N*m breakaway but
    # above the 0.5 N*m Coulomb torque: a tanh model would creep, the stiction holds.
    plant = PLANTS[plant_type](law())
    q0 = plant.state[0, 0]
    try:
        for _ in range(1000):
            plant.step([0.05])
            assert plant.state[0, 0] == q0 and plant.state[1, 0] == 0.0
        assert plant.state[2, 0] == pytest.approx(0.05 / R, rel=1e-9)
        # The lumped D2 includes the friction that holds the joint: q'' = phi2 + D2 = 0.
        q, dq, i = plant.state
        assert plant.true_disturbance()[0, 0] == pytest.approx(
            -plant.model.phi2(q, dq, i)[0], rel=1e-12)
    finally:
        if hasattr(plant, 'close'):
            plant.close()


@pytest.mark.parametrize('plant_type', sorted(PLANTS))
def test_joint_breaks_away_above_breakaway(plant_type):
    # 0.07 V: 0.933 N*m > 0.8 N*m. It breaks away when the rising current passes 0.8 A:
    # i(t) = (u/R)*(1 - exp(-t*R/L)) = 0.8 at t = -(L/R)*ln(1 - 0.8*R/u) = 25.1 ms.
    plant = PLANTS[plant_type](law())
    q0 = plant.state[0, 0]
    t_break = -(TABLE_I['L'] / R) * math.log(1.0 - BREAKAWAY * R / 0.07)
    try:
        moved_at = None
        for k in range(1, 201):
            plant.step([0.07])
            if moved_at is None and plant.state[0, 0] != q0:
                moved_at = k * 1e-3
        assert moved_at == pytest.approx(t_break, abs=1.5e-3)
        assert plant.state[1, 0] > 0.0
    finally:
        if hasattr(plant, 'close'):
            plant.close()


@pytest.mark.parametrize('plant_type', sorted(PLANTS))
def test_steady_sliding_balances_coulomb_and_viscous(plant_type):
    # 0.2 V, no gravity: in steady state n*Kt*i = Fc + B*v and u = R*i + Kb*v, so
    # v = (u - R*Fc/Kt)/(Kb + R*B/Kt) (no Stribeck left at this speed).
    plant = PLANTS[plant_type](law())
    try:
        for _ in range(3000):
            plant.step([0.2])
        kt, kb, b = TABLE_I['Kt'], TABLE_I['Kb'], TABLE_I['B']
        expected = (0.2 - R * COULOMB / kt) / (kb + R * b / kt)
        assert plant.state[1, 0] == pytest.approx(expected, rel=1e-6)
        # D2 of a sliding joint: -Fc/Mt (the Stribeck term has vanished at this speed).
        assert plant.true_disturbance()[0, 0] == pytest.approx(-COULOMB / MT, rel=1e-9)
    finally:
        if hasattr(plant, 'close'):
            plant.close()


def test_gravity_holds_a_link_within_breakaway_and_not_beyond():
    # N*sin(q) = 0.3528*sin(q): held at q = 0.3 (0.104 N*m < 0.8 N*m), not at q = 2.0
    # (0.321 N*m) once the breakaway is 0.3 N*m.
    held = analytic(law(), gravity=TABLE_I['N'], q0=0.3)
    falls = analytic(JointFriction([0.25], [0.3], [0.1]), gravity=TABLE_I['N'], q0=2.0)
    for _ in range(500):
        held.step([0.0])
        falls.step([0.0])
    assert held.state[0, 0] == 0.3
    assert falls.state[0, 0] > 2.0


def test_dual_arm_joints_stick_and_others_move_under_coupled_dynamics():
    from arm_sim.config import build_plant, PARAMETERS
    from absmc_common.parameters import validate
    from arm_sim.rigid_body import motor_parameter_values
    from dual_arm_description import robot_model
    values = validate(PARAMETERS, {
        'plant_type': 'dual_arm', 'substeps': 2,
        'initial_position': robot_model.posture('ready').tolist(),
        **motor_parameter_values(),
        'friction.coulomb': [8.0], 'friction.breakaway': [10.0],
        'friction.stribeck_velocity': [0.05]})
    plant = build_plant(values, robot_model.JOINT_NAMES, PERIOD_NS)
    try:
        q0 = plant.state[0].copy()
        for _ in range(300):
            plant.step(np.zeros(14))
        moved = np.flatnonzero(plant.state[0] != q0)
        # docs/robot.md: gravity at 'ready' is 20.3 and 16.7 N*m at joints 1 and 4 (above
        # 10 N*m), at most 2.2 N*m elsewhere: joints 1 and 4 of each arm fall, the others
        # are held exactly (their own gravity and the coupling stay within breakaway).
        assert moved.tolist() == [0, 3, 7, 10]
        held = np.setdiff1d(np.arange(14), moved)
        assert np.all(plant.state[1, held] == 0.0)
    finally:
        plant.close()


@pytest.mark.parametrize('breakaway', [200.0, 10.0])
def test_dual_arm_with_the_box_sticks_within_the_weld(breakaway):
    # The weld and the stuck joints together lock more than the chain's 8 degrees of
    # freedom when every joint sticks: the plant must hold them all exactly (200 N*m, above
    # every gravity load with the 2 kg box) and keep the weld when some move (10 N*m).
    from arm_sim.config import build_plant, PARAMETERS
    from absmc_common.parameters import validate
    from arm_sim.rigid_body import motor_parameter_values
    from dual_arm_description import robot_model
    values = validate(PARAMETERS, {
        'plant_type': 'dual_arm', 'substeps': 2, 'box.mass': 2.0,
        'initial_position': robot_model.posture('ready').tolist(), **motor_parameter_values(),
        'friction.coulomb': [0.8 * breakaway], 'friction.breakaway': [breakaway]})
    plant = build_plant(values, robot_model.JOINT_NAMES, PERIOD_NS)
    try:
        q0 = plant.state[0].copy()
        for _ in range(200):
            plant.step(np.zeros(14))
        moved = np.flatnonzero(plant.state[0] != q0)
        _, drift, angle = plant.box_closure()
        assert drift < 1e-8 and angle < 1e-8
        if breakaway > 100.0:
            assert moved.size == 0 and np.all(plant.state[1] == 0.0)
        else:
            assert moved.size > 0
    finally:
        plant.close()


def test_every_velocity_reversal_passes_through_one_stick():
    # Open loop, u = 0.3*sin(pi*t) V, no gravity: the joint reverses at t = 1, 2, 3 s. Each
    # reversal sticks once (no chattering through zero) and the position is exactly
    # constant while stuck; it breaks away once the torque n*Kt*i passes the 0.8 N*m
    # breakaway (about 77 ms later: i ~ u/R = 0.8 A at sin(pi*t) = 0.2, plus the L/R lag).
    plant = analytic(law(), q0=0.0)
    velocity, position, current = [], [], []
    for k in range(4000):
        plant.step([0.3 * math.sin(math.pi * k * 1e-3)])
        velocity.append(plant.state[1, 0])
        position.append(plant.state[0, 0])
        current.append(plant.state[2, 0])
    velocity, position, current = map(np.array, (velocity, position, current))
    rest = velocity == 0.0
    starts = np.flatnonzero(~rest[:-1] & rest[1:]) + 1
    ends = [start + int(np.argmax(~rest[start:])) for start in starts]
    assert starts.tolist() == [1002, 2002, 3002]
    moving = velocity[~rest]
    assert np.count_nonzero(np.diff(np.sign(moving))) == 3   # every reversal via a stick
    for start, end in zip(starts, ends):
        assert 70 <= end - start <= 85
        assert np.all(position[start:end] == position[start])
        assert abs(current[end - 2]) <= BREAKAWAY < abs(current[end])
