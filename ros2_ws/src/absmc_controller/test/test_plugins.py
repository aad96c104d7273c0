"""The controller plugin contract: entry points, refusals, injection (ROS-free)."""

import textwrap

import numpy as np
import pytest

from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.parameters import Param, ParameterError, validate
from absmc_controller import controllers
from absmc_controller.errors import ControllerError
from absmc_controller.registry import controller_registry, REGISTRY

PLUGIN_MODULE = '''
import numpy as np

from absmc_common.parameters import Param


class Proportional:
    """u = kp*(yd - q): the smallest controller that keeps the contract."""

    PARAMETERS = (Param('kp', [2.0], 'proportional gain, per joint', 'V/rad', low=0.0),)
    DIAGNOSTIC_LABELS = ('error',)
    uses_observer = False

    def __init__(self, kp):
        self.kp = kp
        self.diagnostics = np.zeros((1, kp.size))

    @classmethod
    def from_parameters(cls, settings):
        return cls(settings.per_joint('kp'))

    def reset(self):
        self.diagnostics[:] = 0.0

    def step(self, q, dq, i, reference, estimate):
        self.diagnostics[0] = reference[0] - q
        return self.kp * self.diagnostics[0]


class NoStep(Proportional):
    step = None


class BadDefault(Proportional):
    PARAMETERS = (Param('kp', [-1.0], 'gain', 'V/rad', low=0.0),)
'''


@pytest.fixture
def installed_plugins(tmp_path, monkeypatch):
    """A distribution 'demo-plugins' on sys.path with three entry points of the group."""
    (tmp_path / 'demo_plugins.py').write_text(PLUGIN_MODULE)
    info = tmp_path / 'demo_plugins-0.1.dist-info'
    info.mkdir()
    (info / 'METADATA').write_text('Metadata-Version: 2.1\nName: demo-plugins\nVersion: 0.1\n')
    (info / 'entry_points.txt').write_text(textwrap.dedent("""\
        [absmc_controller.controllers]
        demo_p = demo_plugins:Proportional
        demo_no_step = demo_plugins:NoStep
        demo_bad_default = demo_plugins:BadDefault
        demo_missing = demo_plugins:DoesNotExist
        """))
    monkeypatch.syspath_prepend(str(tmp_path))
    yield
    import sys
    sys.modules.pop('demo_plugins', None)


def test_builtins_are_registered_through_entry_points_in_their_order():
    assert controllers.CONTROLLER_TYPES[:6] == (
        'absmc', 'absmc_no_ndo', 'smc_sign', 'pid_rc', 'super_twisting', 'adrc')
    assert REGISTRY.refused == {}
    choices = controllers.PARAMETERS[0].choices
    assert controllers.PARAMETERS[0].name == 'controller_type'
    assert tuple(choices) == controllers.CONTROLLER_TYPES


def test_an_installed_plugin_is_loaded_and_a_broken_one_refused_naming_it(installed_plugins,
                                                                          capsys):
    registry = controller_registry()
    names = registry.names()
    assert names[:6] == controllers.CONTROLLER_TYPES[:6]
    assert names[6:] == ('demo_p',)     # others after the built-ins, by name
    assert set(registry.refused) == {'demo_no_step', 'demo_bad_default', 'demo_missing'}
    assert registry.refused['demo_no_step'] == (
        "controller plugin 'demo_no_step' (demo_plugins:NoStep): missing method step()")
    bad = registry.refused['demo_bad_default']
    assert bad.startswith("controller plugin 'demo_bad_default' (demo_plugins:BadDefault): "
                          'bad parameter spec: default kp = [-1.0] is out of range')
    assert 'cannot be loaded: AttributeError' in registry.refused['demo_missing']
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all('is not available' in line for line in err)
    with pytest.raises(ControllerError, match="'demo_no_step'.*missing method step"):
        registry.get('demo_no_step')


def _plugin(**attributes):
    import demo_plugins
    return type('Variant', (demo_plugins.Proportional,), attributes)


@pytest.mark.parametrize('attributes, reason', [
    ({'reset': None}, 'missing method reset()'),
    ({'from_parameters': 3}, 'missing method from_parameters()'),
    ({'PARAMETERS': [('kp', 1.0)]}, "bad parameter spec ('kp', 1.0)"),
    ({'PARAMETERS': (Param('kp', [1.0], 'x'), Param('kp', [2.0], 'y'))}, 'declared twice'),
    ({'PARAMETERS': (Param('k p', [1.0], 'x'),)}, 'expected a dotted name'),
    ({'PARAMETERS': (Param('kp', [1.0], ''),)}, 'no description'),
    ({'DIAGNOSTIC_LABELS': ('a,b',)}, 'DIAGNOSTIC_LABELS must be a tuple'),
    ({'DIAGNOSTIC_LABELS': ('e', 'e')}, 'DIAGNOSTIC_LABELS must be a tuple'),
    ({'uses_observer': 1}, 'uses_observer must be a bool'),
])
def test_register_refuses_a_contract_breach_in_one_line(installed_plugins, attributes, reason):
    with pytest.raises(ControllerError) as caught:
        controller_registry().register('demo_variant', _plugin(**attributes))
    message = str(caught.value)
    assert message.startswith("controller plugin 'demo_variant' (")
    assert reason in message and '\n' not in message


def test_an_injected_plugin_is_built_and_validated_like_a_builtin(installed_plugins):
    import demo_plugins
    REGISTRY.register('demo_injected', demo_plugins.Proportional)
    try:
        with pytest.raises(ControllerError, match="'absmc'.*already registered"):
            REGISTRY.register('absmc', demo_plugins.Proportional)
        specs = COMMON_PARAMETERS + controllers.controller_parameters()
        values = validate(specs, {'controller_type': 'demo_injected',
                                  'demo_injected.kp': [3.0, 4.0]})
        controller = controllers.build_controller(values, 2, 1e-3)
        reference = np.array([[1.0, 1.0], [0.0] * 2, [0.0] * 2, [0.0] * 2])
        np.testing.assert_array_equal(
            controller.step(np.zeros(2), np.zeros(2), np.zeros(2), reference, None), [3.0, 4.0])
        with pytest.raises(ParameterError, match=r'demo_injected.kp = \[-1.0\] is out of range'):
            validate(specs, {'demo_injected.kp': [-1.0]})
        with pytest.raises(ParameterError, match="unknown parameter 'demo_injected.kd'"):
            validate(specs, {'demo_injected.kd': [1.0]})
    finally:
        REGISTRY.unregister('demo_injected')
    assert 'demo_injected' not in REGISTRY.names()


def test_a_controller_with_diagnostics_of_the_wrong_shape_is_refused_at_build(
        installed_plugins):
    import demo_plugins

    class Wrong(demo_plugins.Proportional):
        @classmethod
        def from_parameters(cls, settings):
            controller = super().from_parameters(settings)
            controller.diagnostics = np.zeros((2, 1))
            return controller

    REGISTRY.register('demo_wrong', Wrong)
    try:
        values = validate(COMMON_PARAMETERS + controllers.controller_parameters(), {})
        with pytest.raises(ControllerError, match=r"'demo_wrong': diagnostics of shape "
                                                  r'\(2, 1\), expected \(1, 1\)'):
            controllers.build_controller(values, 1, 1e-3, 'demo_wrong')
    finally:
        REGISTRY.unregister('demo_wrong')
