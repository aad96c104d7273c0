"""The plant contract (arm_sim.plant.Plant): every plant implements it; capabilities by flag."""

import numpy as np
import pytest

from absmc_common import graph
from absmc_common.parameters import validate
from arm_sim import rigid_body
from arm_sim.config import build_plant, PARAMETERS
from arm_sim.plant import AnalyticJointPlant, Plant
from dual_arm_description import robot_model

PERIOD_NS = 1_000_000
DUAL_ARM_NAMES = [f'{side}_joint_{k}' for side in ('left', 'right') for k in range(1, 8)]


def _plant(plant_type):
    if plant_type == 'dual_arm':
        values = dict(rigid_body.motor_parameter_values())
        values.update(plant_type='dual_arm',
                      initial_position=robot_model.posture('ready').tolist())
        names = DUAL_ARM_NAMES
    else:
        values, names = {'plant_type': plant_type}, ['joint_1']
    checked = validate(graph.COMMON_PARAMETERS + PARAMETERS, {'joint_names': names, **values})
    return build_plant(checked, names, PERIOD_NS)


@pytest.mark.parametrize('plant_type, cartesian', [
    ('analytic', False), ('pybullet_single_link', False), ('dual_arm', True)])
def test_every_plant_offers_the_contract(plant_type, cartesian):
    plant = _plant(plant_type)
    try:
        assert isinstance(plant, Plant)
        n = plant.joint_count
        assert plant.state.shape == plant.measured_state.shape == (3, n)
        assert plant.sensors_ideal is True
        assert plant.true_disturbance().shape == (2, n)
        applied = plant.step(np.zeros(n))
        assert applied.shape == (n,) and plant.step_index == 1
        assert plant.time_ns == PERIOD_NS
        assert plant.has_end_effectors is cartesian and plant.can_render is cartesian
        assert plant.box is None
        if cartesian:
            assert set(plant.end_effector_poses()) == {'left', 'right'}
    finally:
        plant.close()
        plant.close()   # safe twice


def test_a_plant_without_step_cannot_be_built():
    class Incomplete(Plant):
        joint_count = 1
        time_ns = 0

        def true_disturbance(self):
            return np.zeros((2, 1))

    with pytest.raises(TypeError, match='step'):
        Incomplete()
    assert issubclass(AnalyticJointPlant, Plant)
