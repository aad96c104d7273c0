"""The ideal defaults leave every plant bit-identical; the documented realistic defaults."""

import math

import numpy as np
import pytest

from absmc_common.motor_model import MotorJointModel
from absmc_common.parameters import validate
from arm_sim.config import build_plant, drive_limits, initial_state, PARAMETERS
from arm_sim.disturbances import DisturbanceSet
from arm_sim.plant import AnalyticJointPlant
from arm_sim.realism_defaults import encoder_bits, rated_current, realistic_parameters
from dual_arm_description import robot_model

PERIOD_NS = 1_000_000
# Every new parameter at its off value, written out (what the ideal preset amounts to).
OFF = {'friction.coulomb': [0.0], 'friction.breakaway': [0.0],
       'friction.stribeck_velocity': [0.0], 'drive.supply_voltage': [0.0],
       'drive.peak_current': [0.0], 'drive.slew_rate': [0.0], 'drive.command_delay': 0,
       'drive.command_jitter': 0,
       'sensor.encoder_counts': [0.0], 'sensor.velocity_source': 'true',
       'sensor.velocity_filter_hz': 0.0, 'sensor.current_noise': [0.0],
       'sensor.current_full_scale': [0.0], 'sensor.current_adc_bits': 0, 'sensor.delay': 0,
       'seed': 12345}
SINGLE = {'initial_position': [0.5], 'disturbances': ['joint_1 d3 sine amplitude=4 omega=1']}


def single_link_without_new_parameters(values, plant_class):
    """The plant as built before the realistic plant existed: no friction, power, sensors."""
    model = MotorJointModel.from_parameters(values, 'motor', 1)
    plant = plant_class(model, DisturbanceSet(['joint_1'], values['disturbances']),
                        initial_state(values, 1), PERIOD_NS, substeps=values['substeps'],
                        inertia=np.asarray(values['motor.Mt'], float))
    plant.drive = drive_limits(values, model, 1)
    return plant


def commands(k, n):
    return 3.0 * np.sin(0.01 * k + np.arange(n)) + (0.5 if k % 7 == 0 else 0.0)


@pytest.mark.parametrize('plant_type', ['analytic', 'pybullet_single_link'])
def test_ideal_single_link_plants_are_bit_identical(plant_type):
    if plant_type == 'analytic':
        plant_class = AnalyticJointPlant
    else:
        from arm_sim.pybullet_plant import PyBulletSingleLinkPlant
        plant_class = PyBulletSingleLinkPlant
    values = validate(PARAMETERS, dict(SINGLE, plant_type=plant_type))
    reference = single_link_without_new_parameters(values, plant_class)
    plants = [build_plant(values, ['joint_1'], PERIOD_NS),
              build_plant(validate(PARAMETERS, dict(SINGLE, plant_type=plant_type, **OFF)),
                          ['joint_1'], PERIOD_NS)]
    try:
        for k in range(500):
            u = commands(k, 1)
            expected = reference.step(u)
            for plant in plants:
                assert np.array_equal(plant.step(u), expected)
                assert np.array_equal(plant.state, reference.state)
                assert np.array_equal(plant.measured_state, reference.state)
                assert plant.sensors_ideal
    finally:
        for plant in [reference] + plants:
            if hasattr(plant, 'close'):
                plant.close()


def test_ideal_dual_arm_is_bit_identical():
    from arm_sim.dual_arm_plant import build_dual_arm_plant
    from arm_sim.rigid_body import motor_parameter_values
    base = dict(plant_type='dual_arm', substeps=2,
                initial_position=robot_model.posture('ready').tolist(),
                **motor_parameter_values())
    values = validate(PARAMETERS, base)
    reference = build_dual_arm_plant(values, robot_model.JOINT_NAMES, PERIOD_NS)
    plant = build_plant(validate(PARAMETERS, dict(base, **OFF)), robot_model.JOINT_NAMES,
                        PERIOD_NS)
    try:
        for k in range(100):
            u = 0.2 * commands(k, 14)
            assert np.array_equal(plant.step(u), reference.step(u))
            assert np.array_equal(plant.state, reference.state)
            assert np.array_equal(plant.measured_state, reference.state)
    finally:
        plant.close()
        reference.close()


def test_realistic_defaults_of_paper_sim_are_in_the_documented_ranges():
    values = validate(PARAMETERS, {'initial_position': [0.5]})
    realistic = realistic_parameters(values, ['joint_1'])
    rated_torque = 1.0 * rated_current(values, ['joint_1'])[0]      # Kt = 1 N*m/A, gear 1
    assert 0.05 <= realistic['friction.coulomb'][0] / rated_torque <= 0.20
    assert realistic['friction.breakaway'][0] >= realistic['friction.coulomb'][0]
    assert realistic['drive.supply_voltage'] == [48.0]
    assert 2.0 <= realistic['drive.peak_current'][0] / rated_current(values,
                                                                     ['joint_1'])[0] <= 3.0
    assert 17 <= encoder_bits(realistic['sensor.encoder_counts'][0], 1.0) <= 20
    assert 100.0 <= realistic['sensor.velocity_filter_hz'] <= 500.0
    assert realistic['sensor.current_adc_bits'] == 12
    noise = realistic['sensor.current_noise'][0] / realistic['sensor.current_full_scale'][0]
    assert 0.001 <= noise <= 0.005
    assert 0 <= realistic['sensor.delay'] <= 2 and 0 <= realistic['drive.command_delay'] <= 2
    # Every key is an arm_sim parameter, and the values validate.
    validate(PARAMETERS, dict(values, **realistic))


def test_realistic_defaults_of_the_dual_arm():
    from arm_sim.rigid_body import motor_parameter_values
    values = validate(PARAMETERS, dict(plant_type='dual_arm', **motor_parameter_values()))
    names = robot_model.JOINT_NAMES
    realistic = realistic_parameters(values, names)
    table = robot_model.motor_table()
    torque_per_amp = table['gear_ratio'] * table['Kt']
    effort = np.array(robot_model.JOINT_EFFORT * 2)
    # The peak current makes the data sheet's maximum torque.
    assert np.allclose(np.array(realistic['drive.peak_current']) * torque_per_amp, effort)
    for k in range(14):
        bits = encoder_bits(realistic['sensor.encoder_counts'][k], table['gear_ratio'][k])
        assert 17 <= bits <= 20
        rated_torque = rated_current(values, names)[k] * torque_per_amp[k]
        assert 0.05 <= realistic['friction.coulomb'][k] / rated_torque <= 0.20
    assert math.isclose(realistic['drive.peak_current'][0], 20.0)
