"""The controller factory: names, parameters, refusals."""

import numpy as np
import pytest

from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.parameters import ParameterError, validate
from absmc_controller.backstepping import BacksteppingSlidingMode
from absmc_controller.controllers import build_controller, CONTROLLER_TYPES, PARAMETERS
from absmc_controller.errors import ControllerError
from absmc_controller.pid_repetitive import PidRepetitive

TS = 1e-3


def values(**overrides):
    return validate(COMMON_PARAMETERS + PARAMETERS, overrides)


def test_unknown_controller_is_refused_listing_the_valid_names():
    with pytest.raises(ControllerError) as caught:
        build_controller(values(), 1, TS, 'absmc_turbo')
    message = str(caught.value)
    assert "'absmc_turbo'" in message
    for name in CONTROLLER_TYPES:
        assert name in message


def test_unknown_controller_type_parameter_is_refused():
    with pytest.raises(ParameterError, match="controller_type: unknown value 'lqr'"):
        values(controller_type='lqr')


@pytest.mark.parametrize('name, cls, uses_observer', [
    ('absmc', BacksteppingSlidingMode, True),
    ('absmc_no_ndo', BacksteppingSlidingMode, False),
    ('smc_sign', BacksteppingSlidingMode, False),
    ('pid_rc', PidRepetitive, False),
])
def test_every_name_builds_a_working_controller(name, cls, uses_observer):
    controller = build_controller(values(), 2, TS, name)
    assert isinstance(controller, cls)
    assert controller.uses_observer is uses_observer
    reference = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0], [-1.0, -1.0]])
    u = controller.step(np.array([0.1, -0.1]), np.zeros(2), np.zeros(2), reference,
                        np.zeros((2, 2)))
    assert u.shape == (2,) and np.all(np.isfinite(u))
    assert controller.diagnostics.shape == (len(controller.DIAGNOSTIC_LABELS), 2)


def test_name_argument_overrides_the_parameter():
    controller = build_controller(values(controller_type='absmc'), 1, TS, 'smc_sign')
    assert controller.switching == 'sign'
    assert build_controller(values(controller_type='pid_rc'), 1, TS).__class__ is PidRepetitive


def test_observer_estimate_is_ignored_without_ndo():
    args = (np.array([0.1]), np.zeros(1), np.zeros(1), np.array([[0.0], [1.0], [0.0], [-1.0]]))
    for name, changes in (('absmc', True), ('absmc_no_ndo', False)):
        controller = build_controller(values(), 1, TS, name)
        u_zero = controller.step(*args, np.zeros((2, 1)))
        u_estimate = controller.step(*args, np.array([[5.0], [-300.0]]))
        assert (not np.allclose(u_zero, u_estimate)) is changes


def test_adaptive_absmc_gets_an_adaptive_gain():
    controller = build_controller(values(**{'absmc.adaptive': True}), 1, TS, 'absmc')
    assert controller.adaptive_delta3 is not None
    assert build_controller(values(), 1, TS, 'absmc').adaptive_delta3 is None


@pytest.mark.parametrize('key', ['absmc.k1', 'absmc.k3', 'absmc.delta3', 'smc_sign.k2',
                                 'absmc_no_ndo.mu2', 'pid_rc.kp', 'pid_rc.kd'])
def test_negative_gain_is_refused_by_the_parameters(key):
    with pytest.raises(ParameterError) as caught:
        values(**{key: [-1.0]})
    assert key in str(caught.value) and 'out of range' in str(caught.value)


@pytest.mark.parametrize('name, key', [('absmc', 'k2'), ('smc_sign', 'delta3'),
                                       ('absmc_no_ndo', 'k1'), ('pid_rc', 'ki')])
def test_negative_gain_is_refused_by_the_controller(name, key):
    """Values that skipped validation (a caller's bug) are still refused by the core."""
    unchecked = values()
    unchecked[f'{name}.{key}'] = [-2.0]
    with pytest.raises(ControllerError, match=f'{key}.* must be finite and >= 0'):
        build_controller(unchecked, 1, TS, name)


def test_per_joint_gain_of_wrong_length_is_refused():
    with pytest.raises(ParameterError, match=r'absmc.k1: expected 1 or 3 values .*got 2'):
        build_controller(values(**{'absmc.k1': [1.0, 2.0]}), 3, TS, 'absmc')
