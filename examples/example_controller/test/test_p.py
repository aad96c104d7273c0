"""The example controller's core, built as the controller node builds it (ROS-free)."""

import numpy as np
import pytest

from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.parameters import ParameterError, validate
from absmc_controller.controllers import build_controller, PARAMETERS


def test_the_installed_plugin_builds_and_steps():
    values = validate(COMMON_PARAMETERS + PARAMETERS, {'example_p.kp': [5.0]})
    controller = build_controller(values, 1, 1e-3, 'example_p')
    reference = np.array([[1.0], [2.0], [0.0], [0.0]])
    u = controller.step(np.zeros(1), np.zeros(1), np.zeros(1), reference, None)
    np.testing.assert_allclose(u, [5.0 * 1.0 + 0.5 * 2.0])
    assert controller.diagnostics.tolist() == [[1.0]]


def test_a_negative_gain_is_refused_like_a_builtins():
    with pytest.raises(ParameterError, match=r'example_p.kd = \[-1.0\] is out of range'):
        validate(COMMON_PARAMETERS + PARAMETERS, {'example_p.kd': [-1.0]})
