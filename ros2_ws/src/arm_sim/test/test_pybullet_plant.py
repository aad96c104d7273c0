"""The PyBullet single-link plant: agreement with the analytic plant, interface, gravity sign."""

import functools
import math

import numpy as np
import pybullet
import pytest

from absmc_common.motor_model import MotorJointModel, TABLE_I
from absmc_common.parameters import validate
import arm_sim.config
from arm_sim.disturbances import DisturbanceSet
from arm_sim.errors import ArmSimError
from arm_sim.plant import AnalyticJointPlant
from arm_sim.pybullet_plant import (GRAVITY, link_geometry, LINK_MASS,
                                    PyBulletSingleLinkPlant, single_link_urdf)

PERIOD_NS = 1_000_000
TS = PERIOD_NS * 1e-9
MT = TABLE_I['Mt']
SAMPLES_10_S = 10_000
TOLERANCE = 1e-3                       # rad, at every sample over 10 s


def plants(state, specs=(), joint_names=('joint_1',), substeps=4, **physical):
    """An (analytic, pybullet) pair with the same model, disturbances and initial state."""
    values = dict(TABLE_I, **physical)
    n = len(joint_names)
    model = MotorJointModel.from_physical(**values, joint_count=n)
    inertia = np.broadcast_to(np.asarray(values['Mt'], dtype=float), (n,))
    pair = []
    for plant_class in (AnalyticJointPlant, PyBulletSingleLinkPlant):
        disturbances = DisturbanceSet(joint_names, specs)
        pair.append(plant_class(model, disturbances, state, PERIOD_NS, substeps=substeps,
                                inertia=inertia))
    return pair


def pybullet_plant(state=((0.5,), (0.0,), (0.0,)), specs=(), substeps=4):
    return plants(state, specs, substeps=substeps)[1]


@functools.lru_cache(maxsize=None)
def upright_profile():
    """Voltages that hold the link near upright: a PD law run once on the analytic plant.

    Replayed open loop, they take both plants from q = 0.3 rad to about 0 and keep them
    there; with the shorted motor's back-EMF damping the upright equilibrium diverges only
    at about 0.3 1/s, so the two plants can stay within 1e-3 rad for 10 s.
    """
    plant = plants(((0.3,), (0.0,), (0.0,)))[0]
    voltages = []
    for _ in range(SAMPLES_10_S):
        q, dq, _ = plant.state[:, 0]
        u = -20.0 * q - 2.0 * dq
        voltages.append(u)
        plant.step([u])
    return tuple(voltages)


# name -> (initial state, joint names, voltage(k, t) -> (n,), disturbances, physical values)
CASES = {
    # Small oscillation about the stable bottom, unpowered (shorted) motor.
    'rest_near_bottom': ((math.pi - 0.1, 0.0, 0.0), ('joint_1',),
                         lambda k, t: [0.0], (), {}),
    # A 1 V, 3 rad/s voltage swings the link over the top: q from 2.7 to 10.8 rad.
    'large_swings': ((math.pi, 0.0, 0.0), ('joint_1',),
                     lambda k, t: [math.sin(3.0 * t)], (), {}),
    # 2 V spins the link up to 23 rad/s (q reaches 234 rad).
    'spinning': ((math.pi, 0.0, 0.0), ('joint_1',), lambda k, t: [2.0], (), {}),
    # Near upright, held there by an open-loop voltage profile.
    'held_upright': ((0.3, 0.0, 0.0), ('joint_1',),
                     lambda k, t: [upright_profile()[k]], (), {}),
    # Three different joints (Table I; lighter with less gravity; no gravity) with every
    # disturbance channel, a step in d2 between samples among them.
    'disturbed_joints': (
        ((math.pi, 0.5, -0.5), (0.0, 1.0, 0.0), (0.0, 0.0, 0.5)),
        ('joint_1', 'joint_2', 'joint_3'),
        lambda k, t: [2.0 * math.sin(3.0 * t), 1.0 + 0.5 * math.sin(t), -0.5],
        ('joint_1 d3 sine amplitude=4 omega=30', 'joint_1 torque sine amplitude=0.2 omega=10',
         'joint_1 d2 step value=3 start=2.0005', 'joint_2 d2 sine amplitude=2 omega=5',
         'joint_3 torque constant value=-0.05', 'joint_3 d3 ramp slope=0.1 end=5'),
        {'Mt': [MT, 0.03, 0.02], 'N': [0.3528, 0.2, 0.0], 'B': [0.015, 0.03, 0.0]}),
}


@functools.lru_cache(maxsize=None)
def open_loop_runs(name, substeps=4, samples=SAMPLES_10_S):
    """Trajectories (samples + 1, 3, n) of both plants in case `name` (treat as read-only)."""
    x0, names, voltage, specs, physical = CASES[name]
    state = np.array(x0, dtype=float).reshape(3, -1) if len(names) == 1 else x0
    analytic, bullet = plants(state, specs, names, substeps=substeps, **physical)
    runs = []
    for plant in (analytic, bullet):
        trajectory = [plant.state.copy()]
        for k in range(samples):
            plant.step(voltage(k, k * TS))
            trajectory.append(plant.state.copy())
        runs.append(np.array(trajectory))
    bullet.close()
    return tuple(runs)


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
@pytest.mark.parametrize('name', sorted(CASES))
def test_open_loop_agrees_with_the_analytic_plant(name):
    analytic, bullet = open_loop_runs(name)
    error = np.abs(bullet - analytic)
    assert np.max(error[:, 0]) <= TOLERANCE, np.max(error[:, 0])
    # The velocity and current agree too (they are what the observer and controller see).
    scale = np.maximum(np.max(np.abs(analytic), axis=0), 1.0)
    assert np.max(error[:, 1:] / scale[1:]) <= 1e-3


def test_large_angle_cases_are_large():
    for name, minimum_range in (('large_swings', 6.0), ('spinning', 200.0)):
        q = open_loop_runs(name)[0][:, 0, 0]
        assert np.ptp(q) > minimum_range, (name, np.ptp(q))


def test_agreement_is_second_order_in_the_physics_step():
    """Halving h divides the error by about 4 (PyBullet's step read as leapfrog)."""
    errors = []
    for substeps in (1, 2, 4):
        analytic, bullet = open_loop_runs('spinning', substeps, samples=2000)
        errors.append(np.max(np.abs(bullet[:, 0] - analytic[:, 0])))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    for ratio in ratios:
        assert 3.0 < ratio < 5.0, (errors, ratios)


# --- the link ----------------------------------------------------------------------------
def test_link_geometry_reproduces_mt_and_n():
    l, inertia = link_geometry([MT], [TABLE_I['N']])
    assert LINK_MASS * GRAVITY * l[0] == pytest.approx(TABLE_I['N'], rel=1e-15)
    assert inertia[0] + LINK_MASS * l[0] ** 2 == pytest.approx(MT, rel=1e-15)


def test_link_geometry_refuses_an_impossible_link():
    with pytest.raises(ArmSimError, match='no such link'):
        link_geometry([1e-4], [TABLE_I['N']])


def test_pybullet_inertia_and_gravity_torque_are_table_i():
    plant = pybullet_plant()
    body, client = plant._body, plant._client
    assert pybullet.calculateMassMatrix(body, [0.7], physicsClientId=client)[0][0] \
        == pytest.approx(MT, rel=1e-12)
    for q in np.linspace(-math.pi, math.pi, 13):
        # Inverse dynamics at rest is the torque that holds the link: -N*sin(q).
        hold = pybullet.calculateInverseDynamics(body, [q], [0.0], [0.0],
                                                 physicsClientId=client)[0]
        assert hold == pytest.approx(-TABLE_I['N'] * math.sin(q), abs=1e-12)
    plant.close()


def test_urdf_names_the_joints_and_zeroes_their_damping():
    urdf = single_link_urdf(['a', 'b'], [MT, MT], [0.1, 0.0])
    assert '<joint name="a" type="continuous">' in urdf
    assert '<joint name="b" type="continuous">' in urdf
    assert urdf.count('damping="0" friction="0"') == 2


# --- gravity sign ------------------------------------------------------------------------
@pytest.mark.parametrize('q0', [0.01, -0.01])
def test_released_near_upright_it_falls_away(q0):
    """q = 0 is upright and unstable: +N*sin(q) pushes the link away from it."""
    plant = pybullet_plant(state=((q0,), (0.0,), (0.0,)))
    q = [q0]
    for _ in range(5000):
        plant.step([0.0])
        q.append(plant.state[0, 0])
    away = np.array(q) * math.copysign(1.0, q0)
    assert np.all(np.diff(away) > 0.0)          # moves away from 0 at every sample
    # Slowly: the shorted motor's back-EMF damps it (unstable pole about 0.3 1/s).
    assert away[-1] > 3.0 * abs(q0)
    plant.close()


@pytest.mark.parametrize('offset', [0.01, -0.01])
def test_released_near_the_bottom_it_returns(offset):
    plant = pybullet_plant(state=((math.pi + offset,), (0.0,), (0.0,)))
    distance = [abs(offset)]
    for _ in range(3000):
        plant.step([0.0])
        distance.append(abs(plant.state[0, 0] - math.pi))
    assert np.all(np.diff(distance) < 0.0)
    assert distance[-1] < 0.5 * abs(offset)
    plant.close()


# --- interface ---------------------------------------------------------------------------
@pytest.mark.parametrize('command', [[], [1.0, 2.0], [[1.0]], [math.nan], [math.inf],
                                     [-math.inf], 'a'])
def test_bad_command_is_refused_and_state_unchanged(command):
    plant = pybullet_plant(specs=('joint_1 d3 sine amplitude=4 omega=1',))
    plant.step([1.0])
    state = plant.state.copy()
    time_ns = plant.time_ns
    with pytest.raises((ArmSimError, ValueError)):
        plant.step(command)
    np.testing.assert_array_equal(plant.state, state)
    assert plant.time_ns == time_ns
    plant.step([1.0])                          # still usable, and from the same state
    reference = pybullet_plant(specs=('joint_1 d3 sine amplitude=4 omega=1',))
    reference.step([1.0])
    reference.step([1.0])
    np.testing.assert_array_equal(plant.state, reference.state)
    assert plant.time_ns == time_ns + PERIOD_NS
    plant.close()
    reference.close()


@pytest.mark.parametrize('command', [[], [1.0, 2.0], [[1.0]], [math.nan], [math.inf]])
def test_bad_command_message_is_the_analytic_plants(command):
    analytic, bullet = plants(np.zeros((3, 1)))
    with pytest.raises(ArmSimError) as expected:
        analytic.step(command)
    with pytest.raises(ArmSimError) as got:
        bullet.step(command)
    assert str(got.value) == str(expected.value)
    bullet.close()


def test_substeps_must_be_positive():
    with pytest.raises(ArmSimError, match='substeps'):
        pybullet_plant(substeps=0)


def test_initial_state_shape_is_checked():
    with pytest.raises(ArmSimError, match=r'\(3, 1\)'):
        pybullet_plant(state=[[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])


def test_attributes_match_the_analytic_plant():
    x0 = np.array([[0.5], [0.1], [0.2]])
    analytic, bullet = plants(x0)
    for plant in (analytic, bullet):
        assert plant.joint_count == 1
        assert plant.period_ns == PERIOD_NS
        assert plant.step_index == 0 and plant.time_ns == 0
        assert plant.state.shape == (3, 1)
        np.testing.assert_array_equal(plant.state, x0)
    for _ in range(3):
        bullet.step([0.0])
    assert bullet.step_index == 3 and bullet.time_ns == 3 * PERIOD_NS
    assert bullet.model is analytic.model
    bullet.close()


def test_state_is_read_only_and_assignment_resets_it():
    plant = pybullet_plant()
    with pytest.raises(ValueError):
        plant.state[0, 0] = 1.0
    plant.step([1.0])
    plant.state = [[math.pi], [0.0], [0.0]]      # at rest at the bottom: stays there
    np.testing.assert_array_equal(plant.state, [[math.pi], [0.0], [0.0]])
    assert plant.step_index == 1
    plant.step([0.0])
    np.testing.assert_allclose(plant.state[:, 0], [math.pi, 0.0, 0.0], atol=1e-12)
    plant.close()


def test_true_disturbance_and_d2_total_match_the_analytic_plant():
    specs = ('joint_1 d2 constant value=1.5', 'joint_1 torque sine amplitude=0.2 omega=3',
             'joint_1 d3 sine amplitude=4 omega=1 offset=0.5')
    analytic, bullet = plants(np.zeros((3, 1)), specs)
    for _ in range(5):
        assert bullet.true_disturbance().shape == (2, 1)
        np.testing.assert_allclose(bullet.true_disturbance(), analytic.true_disturbance(),
                                   rtol=1e-15)
        t = bullet.time_ns * 1e-9 + 0.3e-3
        np.testing.assert_allclose(bullet.d2_total(t), analytic.d2_total(t), rtol=1e-15)
        analytic.step([0.3])
        bullet.step([0.3])
    bullet.close()


def test_closed_plant_refuses_to_step():
    plant = pybullet_plant()
    plant.close()
    with pytest.raises(ArmSimError, match='closed'):
        plant.step([0.0])


def test_build_plant_builds_the_pybullet_plant():
    values = validate(arm_sim.config.PARAMETERS, {
        'plant_type': 'pybullet_single_link', 'initial_position': [0.1, 0.2],
        'motor.Mt': [0.05, 0.1], 'substeps': 2,
        'disturbances': ['joint_2 torque constant value=0.5']})
    plant = arm_sim.config.build_plant(values, ['joint_1', 'joint_2'], PERIOD_NS)
    assert isinstance(plant, PyBulletSingleLinkPlant)
    assert plant.substeps == 2
    np.testing.assert_array_equal(plant.state, [[0.1, 0.2], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(plant.true_disturbance()[0], [0.0, 0.5 / 0.1])
    plant.close()


def test_build_plant_keeps_the_analytic_default():
    values = validate(arm_sim.config.PARAMETERS, {})
    assert values['plant_type'] == 'analytic'
    assert isinstance(arm_sim.config.build_plant(values, ['joint_1'], PERIOD_NS),
                      AnalyticJointPlant)
