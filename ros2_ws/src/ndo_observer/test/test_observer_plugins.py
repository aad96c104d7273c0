"""The observer plugin contract: the NDO through the registry, refusals (ROS-free)."""

import numpy as np
import pytest

from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.parameters import Param, ParameterError, validate
from ndo_observer.errors import NdoError
from ndo_observer.observer import build_observer, NonlinearDisturbanceObserver, PARAMETERS
from ndo_observer.registry import observer_registry, REGISTRY


class ZeroObserver:
    """D_hat = 0: the smallest observer that keeps the contract."""

    PARAMETERS = (Param('scale', 1.0, 'unused scale', '', low=0.0),)
    initialized = False

    def __init__(self, joint_count):
        self.joint_count = joint_count
        self.initialized = False

    @classmethod
    def from_parameters(cls, settings):
        return cls(settings.joint_count)

    def reset(self, q, dq, i):
        self.initialized = True

    def estimate(self, dq, i):
        return np.zeros((2, self.joint_count))

    def update(self, q, dq, i, applied_command):
        return self.estimate(dq, i)


def test_the_ndo_is_the_builtin_plugin_with_its_historical_parameter_names():
    assert REGISTRY.names()[0] == 'ndo' and REGISTRY.refused == {}
    names = [param.name for param in PARAMETERS]
    assert names[:2] == ['gain_d2', 'gain_d3'] and 'observer_type' in names
    values = validate(COMMON_PARAMETERS + PARAMETERS, {'gain_d3': [400.0]})
    observer = build_observer(values, 2)
    assert isinstance(observer, NonlinearDisturbanceObserver)
    np.testing.assert_array_equal(observer.gains[1], [400.0, 400.0])
    # Settings recorded before the plugins (no observer_type) still build the NDO.
    del values['observer_type']
    assert isinstance(build_observer(values, 2), NonlinearDisturbanceObserver)


def test_an_unknown_observer_type_is_refused_by_the_parameters():
    with pytest.raises(ParameterError, match="observer_type: unknown value 'eso2'"):
        validate(COMMON_PARAMETERS + PARAMETERS, {'observer_type': 'eso2'})


def test_an_injected_observer_is_built_with_its_prefixed_parameters():
    registry = observer_registry()
    registry.register('zero', ZeroObserver)
    assert registry.names() == ('ndo', 'eso', 'zero')    # built-ins first, in their order
    specs = registry.parameters(lambda name, plugin: getattr(plugin, 'PARAMETER_PREFIX', name))
    assert 'zero.scale' in [spec.name for spec in specs]


@pytest.mark.parametrize('attributes, reason', [
    ({'update': None}, 'missing method update()'),
    ({'estimate': None}, 'missing method estimate()'),
    ({'PARAMETERS': (Param('scale', -1.0, 'scale', low=0.0),)}, 'bad parameter spec'),
    ({'PARAMETER_PREFIX': 3}, 'PARAMETER_PREFIX must be a string'),
])
def test_a_contract_breach_is_refused_naming_the_plugin(attributes, reason):
    plugin = type('Broken', (ZeroObserver,), attributes)
    with pytest.raises(NdoError) as caught:
        observer_registry().register('broken', plugin)
    assert str(caught.value).startswith("observer plugin 'broken' (")
    assert reason in str(caught.value)
