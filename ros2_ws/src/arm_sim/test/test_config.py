"""What a node started without prepare refuses itself (issue 13, defects 6 and 7)."""

import pytest

from absmc_common import graph
from absmc_common.parameters import ParameterError, validate
from arm_sim.config import build_plant, PARAMETERS
from arm_sim.errors import ArmSimError


def test_no_joints_is_refused_by_the_plant_builder():
    values = validate(graph.COMMON_PARAMETERS + PARAMETERS, {'joint_names': []})
    with pytest.raises(ArmSimError, match='joint_names is empty'):
        build_plant(values, [], 1_000_000)


@pytest.mark.parametrize('duration', [float('inf'), 1e300])
def test_a_duration_beyond_the_largest_ros_stamp_is_refused(duration):
    with pytest.raises(ParameterError, match='duration = .* is out of range'):
        validate(graph.COMMON_PARAMETERS + PARAMETERS, {'duration': duration})
