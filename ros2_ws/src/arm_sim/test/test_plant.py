"""The analytic plant: RK4 order, command validation, true disturbances, factory."""

import functools
import math

import numpy as np
import pytest

from absmc_common.motor_model import MotorJointModel, TABLE_I
from absmc_common.parameters import validate
import arm_sim.config
from arm_sim.disturbances import DisturbanceSet
from arm_sim.errors import ArmSimError
from arm_sim.plant import AnalyticJointPlant

PERIOD_NS = 1_000_000
MT = TABLE_I['Mt']


def single_link(specs=(), substeps=4, state=((0.5,), (0.0,), (0.0,))):
    model = MotorJointModel.from_physical(**TABLE_I, joint_count=1)
    return AnalyticJointPlant(model, DisturbanceSet(['joint_1'], specs), state, PERIOD_NS,
                              substeps=substeps, inertia=[MT])


# A time-varying d3 (and torque) faster than the sample, with a nonzero, varying command.
CONVERGENCE_CASE = ('joint_1 d3 sine amplitude=4 omega=30',
                    'joint_1 torque sine amplitude=0.2 omega=10')


@functools.lru_cache(maxsize=None)
def final_state(substeps, steps=20):
    """State after `steps` samples of CONVERGENCE_CASE (cached: treat as read-only)."""
    plant = single_link(CONVERGENCE_CASE, substeps)
    for k in range(steps):
        plant.step([2.0 + math.sin(0.1 * k)])
    return plant.state


def test_rk4_converges_at_order_four():
    reference = final_state(256)
    scale = np.max(np.abs(reference), axis=1, keepdims=True)
    errors = [np.max(np.abs(final_state(n) - reference) / scale) for n in (1, 2, 4)]
    assert errors[0] > 1e-8            # the case is not trivially exact
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    for ratio in ratios:               # 2**4 = 16 per halving of the step
        assert 10.0 < ratio < 22.0, (errors, ratios)


def documented_final_state(steps=20, substeps=64):
    """CONVERGENCE_CASE integrated from eq. (1) written out here, independently of the plant.

    x1' = x2, x2' = a*x3 - b*x2 + c*sin(x1) + torque/Mt, x3' = -(R/L)*x3 - (Kb/L)*x2
    + (u - d3)/L, with d3 and torque evaluated continuously (not held over the sample).
    """
    p = TABLE_I
    a, b, c = p['Kt'] / MT, p['B'] / MT, p['N'] / MT

    def derivative(x, u, t):
        d3 = 4.0 * math.sin(30.0 * t)
        torque = 0.2 * math.sin(10.0 * t)
        return np.array([
            x[1],
            a * x[2] - b * x[1] + c * math.sin(x[0]) + torque / MT,
            -(p['R'] / p['L']) * x[2] - (p['Kb'] / p['L']) * x[1] + (u - d3) / p['L'],
        ])

    x = np.array([0.5, 0.0, 0.0])
    ts = PERIOD_NS * 1e-9
    h = ts / substeps
    for k in range(steps):
        u = 2.0 + math.sin(0.1 * k)
        for j in range(substeps):
            t = k * ts + j * h
            k1 = derivative(x, u, t)
            k2 = derivative(x + 0.5 * h * k1, u, t + 0.5 * h)
            k3 = derivative(x + 0.5 * h * k2, u, t + 0.5 * h)
            k4 = derivative(x + h * k3, u, t + h)
            x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def test_reference_solves_the_documented_equations():
    """The 256-substep reference is the solution of eq. (1) with continuous disturbances.

    Without this, a plant that held the disturbance over the sample would still converge at
    order 4, to the solution of the wrong equation.
    """
    plant = final_state(256)[:, 0]
    documented = documented_final_state()
    np.testing.assert_allclose(plant, documented, rtol=1e-9,
                               atol=1e-9 * np.max(np.abs(documented)))


def test_substeps_must_be_positive():
    with pytest.raises(ArmSimError, match='substeps'):
        single_link(substeps=0)


def test_initial_state_shape_is_checked():
    with pytest.raises(ArmSimError, match=r'\(3, 1\)'):
        single_link(state=[[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])


@pytest.mark.parametrize('command', [[], [1.0, 2.0], [[1.0]], [math.nan], [math.inf],
                                     [-math.inf]])
def test_bad_command_is_refused_and_state_unchanged(command):
    plant = single_link(('joint_1 d3 sine amplitude=4 omega=1',))
    plant.step([1.0])
    state = plant.state.copy()
    time_ns = plant.time_ns
    with pytest.raises(ArmSimError, match='expected 1 finite voltages'):
        plant.step(command)
    np.testing.assert_array_equal(plant.state, state)
    assert plant.time_ns == time_ns
    plant.step([1.0])                  # still usable
    assert plant.time_ns == time_ns + PERIOD_NS


def test_time_advances_by_whole_periods():
    plant = single_link()
    assert plant.time_ns == 0
    for _ in range(3):
        plant.step([0.0])
    assert plant.time_ns == 3 * PERIOD_NS


def test_true_disturbance_is_d2_plus_torque_over_mt_and_minus_d3_over_l():
    specs = ('joint_1 d2 constant value=1.5', 'joint_1 torque sine amplitude=0.2 omega=3',
             'joint_1 d3 sine amplitude=4 omega=1 offset=0.5')
    plant = single_link(specs)
    for k in range(6):
        t = k * PERIOD_NS * 1e-9
        d2 = 1.5 + 0.2 * math.sin(3.0 * t) / MT
        d3 = -(0.5 + 4.0 * math.sin(t)) / TABLE_I['L']
        truth = plant.true_disturbance()
        assert truth.shape == (2, 1)
        np.testing.assert_allclose(truth[:, 0], [d2, d3], rtol=1e-12)
        plant.step([0.3])


def test_torque_disturbance_needs_the_inertia():
    model = MotorJointModel.from_physical(**TABLE_I, joint_count=1)
    disturbances = DisturbanceSet(['joint_1'], ['joint_1 torque constant value=1'])
    with pytest.raises(ArmSimError, match='inertia'):
        AnalyticJointPlant(model, disturbances, np.zeros((3, 1)), PERIOD_NS)


def test_build_plant_from_validated_parameters():
    values = validate(arm_sim.config.PARAMETERS, {
        'initial_position': [0.1, 0.2], 'motor.Mt': [0.05, 0.1],
        'disturbances': ['joint_2 torque constant value=0.5']})
    plant = arm_sim.config.build_plant(values, ['joint_1', 'joint_2'], PERIOD_NS)
    np.testing.assert_array_equal(plant.state, [[0.1, 0.2], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(plant.true_disturbance()[0], [0.0, 0.5 / 0.1])


def test_build_plant_reports_a_bad_disturbance():
    values = validate(arm_sim.config.PARAMETERS,
                      {'disturbances': ['joint_3 d3 constant value=1']})
    with pytest.raises(ArmSimError, match="unknown joint 'joint_3'"):
        arm_sim.config.build_plant(values, ['joint_1'], PERIOD_NS)
