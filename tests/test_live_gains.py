"""Gains changed on a running controller or observer (ros2 param set; ROS-free parts).

Every gain a plugin declares dynamic is taken by its ``set_parameter`` from the next step on,
or refused with a one-line reason; the bag's parameter changes are read back with their
old values (absmc_analysis.parameter_changes).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from absmc_analysis.parameter_changes import format_changes, parameter_changes
from absmc_common import graph
from absmc_common.errors import AbsmcError
from absmc_common.parameters import validate
from absmc_controller.controllers import build_controller, PARAMETERS
from ndo_observer.observer import build_observer, PARAMETERS as OBSERVER_PARAMETERS

TS = 0.001
# yd, yd', yd'', yd''' and a state off the reference, so every gain acts on the command.
REFERENCE = np.array([[0.3], [0.5], [0.2], [0.1]])
STATE = (np.array([0.25]), np.array([0.45]), np.array([0.4]))
ESTIMATE = np.array([[1.0], [2.0]])

# (controller, gain, new value): every dynamic gain of the built-in controllers.
LIVE_GAINS = [
    ('absmc', 'k1', [40.0]), ('absmc', 'k2', [40.0]), ('absmc', 'k3', [100.0]),
    ('absmc', 'mu2', [1.0]), ('absmc', 'delta3', [9.0]), ('absmc', 'xi2', [0.2]),
    ('absmc', 'xi3', [0.02]), ('smc_sign', 'delta3', [3000.0]),
    ('super_twisting', 'k3', [100.0]), ('super_twisting', 'sta_k1', [100.0]),
    ('pid_rc', 'kp', [5.0]), ('pid_rc', 'ki', [10.0]), ('pid_rc', 'kd', [0.1]),
    ('adrc', 'controller_bandwidth', [30.0]), ('adrc', 'observer_bandwidth', [200.0]),
    ('adrc', 'current_bandwidth', [300.0]),
]


def controller(name, **overrides):
    overrides = {key.replace('__', '.'): value for key, value in overrides.items()}
    values = validate(PARAMETERS, {'controller_type': name, **overrides})
    return build_controller(values, 1, TS)


def steps(ctrl, count=3):
    return [ctrl.step(*STATE, REFERENCE, ESTIMATE).copy() for _ in range(count)]


def test_the_settable_parameters_are_the_gains():
    backstepping = {'k1', 'k2', 'k3', 'mu2', 'delta3'}
    expected = {
        'absmc': backstepping | {'xi2', 'xi3'}, 'absmc_no_ndo': backstepping | {'xi2', 'xi3'},
        'smc_sign': backstepping, 'super_twisting': {'k1', 'k2', 'k3', 'sta_k1', 'sta_k2'},
        'pid_rc': {'kp', 'ki', 'kd', 'learning_gain'},
        'adrc': {'controller_bandwidth', 'observer_bandwidth', 'current_bandwidth'}}
    dynamic = {}
    for param in PARAMETERS:
        if param.dynamic:
            section, _, key = param.name.partition('.')
            dynamic.setdefault(section, set()).add(key)
    assert dynamic == expected
    assert {p.name for p in OBSERVER_PARAMETERS if p.dynamic} == {
        'gain_d2', 'gain_d3', 'eso.bandwidth_d2', 'eso.bandwidth_d3'}
    # the plant, the trajectory and the shared parameters are fixed while the graph runs
    from arm_sim.config import PARAMETERS as PLANT_PARAMETERS
    from trajectory_gen.trajectories import PARAMETERS as TRAJECTORY_PARAMETERS
    assert not any(p.dynamic for p in list(graph.COMMON_PARAMETERS) + list(PLANT_PARAMETERS)
                   + list(TRAJECTORY_PARAMETERS))


@pytest.mark.parametrize('name, gain, value', LIVE_GAINS)
def test_a_live_gain_changes_the_commands_from_the_next_step_on(name, gain, value):
    # xi2 acts through mu2 (0 by default)
    overrides = {f'{name}__mu2': [1.0]} if gain == 'xi2' else {}
    before, after = controller(name, **overrides), controller(name, **overrides)
    first = steps(before, 1) + steps(after, 1)
    assert np.array_equal(first[0], first[1])
    after.set_parameter(gain, np.array(value))
    untouched, changed = steps(before, 2), steps(after, 2)
    # the ESO's bandwidth acts through its state: on the command after the next
    assert not np.array_equal(untouched[-1], changed[-1])
    if name in ('absmc', 'smc_sign'):
        # stateless: the same as a controller built with that gain
        fresh = controller(name, **overrides, **{f'{name}__{gain}': value})
        assert np.array_equal(steps(fresh, 1)[0], changed[0])


def test_setting_a_gain_to_its_value_changes_nothing():
    reference, same = controller('absmc'), controller('absmc')
    same.set_parameter('k1', np.array([50.0]))
    assert np.array_equal(np.array(steps(reference)), np.array(steps(same)))


@pytest.mark.parametrize('name, overrides, gain, value, reason', [
    ('absmc', {'absmc__adaptive': True}, 'delta3', [7.0],
     'Delta3 is adapted on line (adaptive: true): its initial value is fixed at start'),
    ('absmc', {}, 'k1', [-1.0],
     'k1 must be finite and >= 0, one value per joint, got array([-1.])'),
    ('super_twisting', {}, 'sta_k2', [np.inf],
     'sta_k2 must be finite and >= 0, one value per joint, got array([inf])'),
    ('absmc', {}, 'velocity_filter_hz', [10.0],
     'velocity_filter_hz cannot change on a running controller; gains that can: k1, k2, k3, '
     'mu2, xi2, delta3, xi3'),
    ('adrc', {}, 'observer_bandwidth', [2500.0],
     'ESO bandwidth must be in (0, 2/Ts) = (0, 2000.0) rad/s, got array([2500.])'),
    ('adrc', {}, 'current_bandwidth', [2000.0],
     'current_bandwidth must be in [0, 2/Ts) = [0, 2000.0) 1/s, got array([2000.])'),
    ('pid_rc', {'pid_rc__period': 0.0}, 'learning_gain', 0.5,
     'repetitive control is off (period or learning_gain 0 at start): its memory is sized '
     'at start'),
    ('pid_rc', {}, 'learning_gain', 2.0, 'learning gain kr must be in [0, 2), got 2.0'),
])
def test_a_gain_that_cannot_change_live_is_refused_with_the_reason(name, overrides, gain,
                                                                   value, reason):
    ctrl = controller(name, **overrides)
    expected = steps(controller(name, **overrides), 2)
    with pytest.raises(AbsmcError) as raised:
        ctrl.set_parameter(gain, value if np.isscalar(value) else np.array(value))
    assert str(raised.value) == reason
    assert np.array_equal(np.array(steps(ctrl, 2)), np.array(expected))


def test_a_new_learning_gain_is_taken_while_repetitive_control_runs():
    ctrl = controller('pid_rc')
    ctrl.set_parameter('learning_gain', 0.5)
    assert ctrl.learning_gain == 0.5


def test_a_new_ki_moves_the_anti_windup_bound_with_it():
    ctrl = controller('pid_rc', pid_rc__integral_limit=[2.0])
    ctrl.set_parameter('ki', np.array([4.0]))
    assert np.array_equal(ctrl._integral_bound, [0.5])


def observer(name='ndo', **overrides):
    values = validate(graph.COMMON_PARAMETERS + OBSERVER_PARAMETERS,
                      {'observer_type': name, 'sample_period': TS, **overrides})
    return build_observer(values, 1)


def run_observer(obs, count, start=0):
    estimates = []
    for k in range(start, start + count):
        q, dq, i = (x + 0.01 * k for x in STATE)
        if k == 0:
            obs.reset(q, dq, i)
            estimates.append(obs.estimate(dq, i))
        else:
            estimates.append(obs.update(q, dq, i, np.array([1.0])))
    return estimates


def test_an_ndo_gain_step_keeps_the_estimate_continuous_and_changes_its_rate():
    reference, changed = observer(), observer()
    run_observer(reference, 20)
    run_observer(changed, 20)
    before = changed.estimate(STATE[1] + 0.19, STATE[2] + 0.19)
    changed.set_parameter('gain_d3', np.array([100.0]))
    assert np.allclose(changed.estimate(STATE[1] + 0.19, STATE[2] + 0.19), before,
                       rtol=0, atol=1e-9)
    nxt = run_observer(changed, 1, 20)[0]
    assert nxt[0] == run_observer(reference, 1, 20)[0][0]   # channel 2 untouched
    assert nxt[1] != reference.estimate(STATE[1] + 0.2, STATE[2] + 0.2)[1]
    assert np.array_equal(changed.decay[1], np.exp(-100.0 * TS) * np.ones(1))


@pytest.mark.parametrize('name, gain, value, reason', [
    ('ndo', 'velocity_filter_hz', [5.0], 'velocity_filter_hz cannot change on a running '
     'observer; gains that can: gain_d2, gain_d3'),
    ('eso', 'bandwidth_d3', [2000.0], 'bandwidth_d3 must be in [0, 2/Ts) = [0, 2000.0) '
     'rad/s, one value per joint, got array([2000.])'),
    ('eso', 'bandwidth_d2', [100.0], 'bandwidth_d2: a channel cannot be switched on or off '
     'on a running observer (now array([0.]))'),
])
def test_an_observer_gain_that_cannot_change_live_is_refused(name, gain, value, reason):
    with pytest.raises(AbsmcError) as raised:
        observer(name).set_parameter(gain, np.array(value))
    assert str(raised.value) == reason


def test_an_eso_bandwidth_is_taken_live():
    obs = observer('eso')
    obs.set_parameter('bandwidth_d3', np.array([300.0]))
    assert obs.bandwidths[1, 0] == 300.0


# --- the record in the bag ----------------------------------------------------------------
def _value(kind, value):
    fields = {'double_array': (8, 'double_array_value'), 'double': (3, 'double_value')}
    code, name = fields[kind]
    return SimpleNamespace(type=code, **{name: np.array(value) if kind.endswith('array')
                                         else value})


def _event(stamp_ns, node, new=(), changed=()):
    return SimpleNamespace(
        stamp=SimpleNamespace(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), node=node,
        new_parameters=[SimpleNamespace(name=n, value=_value(k, v)) for n, k, v in new],
        changed_parameters=[SimpleNamespace(name=n, value=_value(k, v))
                            for n, k, v in changed])


def test_parameter_changes_are_read_in_time_order_with_their_old_values():
    messages = [
        _event(0, '/absmc_controller', new=[('absmc.k1', 'double_array', [50.0])]),
        _event(2_345_000_000, '/absmc_controller',
               changed=[('absmc.k1', 'double_array', [30.0])]),
        _event(0, '/ndo_observer', new=[('gain_d3', 'double_array', [500.0])]),
        _event(1_234_000_000, '/absmc_controller',
               changed=[('absmc.k1', 'double_array', [42.5])]),
        _event(1_500_000_000, '/ndo_observer', changed=[('gain_d3', 'double_array', [400.0])]),
        _event(1_600_000_000, '/absmc_controller',
               changed=[('pid_rc.learning_gain', 'double', 0.5)]),
    ]
    data = {graph.TOPIC_PARAMETER_CHANGES: SimpleNamespace(messages=messages)}
    changes = parameter_changes(data, TS)
    assert changes == [
        {'time': 1.234, 'sample': 1234, 'node': '/absmc_controller', 'name': 'absmc.k1',
         'old': [50.0], 'new': [42.5]},
        {'time': 1.5, 'sample': 1500, 'node': '/ndo_observer', 'name': 'gain_d3',
         'old': [500.0], 'new': [400.0]},
        {'time': 1.6, 'sample': 1600, 'node': '/absmc_controller',
         'name': 'pid_rc.learning_gain', 'old': None, 'new': 0.5},
        {'time': 2.345, 'sample': 2345, 'node': '/absmc_controller', 'name': 'absmc.k1',
         'old': [42.5], 'new': [30.0]},
    ]
    assert format_changes(changes)[0] == \
        't = 1.234 s (sample 1234) /absmc_controller absmc.k1: [50] -> [42.5]'
    assert format_changes(changes)[2].endswith('pid_rc.learning_gain: ? -> 0.5')


def test_a_bag_without_the_topic_or_with_start_up_values_only_has_no_changes():
    assert parameter_changes({}, TS) == []
    data = {graph.TOPIC_PARAMETER_CHANGES: SimpleNamespace(messages=[
        _event(0, '/absmc_controller', new=[('absmc.k1', 'double_array', [50.0])])])}
    assert parameter_changes(data, TS) == []


def test_compare_names_the_parameter_changes_of_a_run(tmp_path):
    from absmc_analysis.compare import ComparedRun, write_markdown
    document = {'controller': 'absmc', 'scenario': 'paper_sim', 'source': 'bag',
                'window': [5.0, 20.0], 'units': {}, 'per_joint': {}}
    run = SimpleNamespace(path='a', warnings=[], trace=SimpleNamespace(time=np.zeros(3)))
    changed = dict(document, parameter_changes=[
        {'time': 1.234, 'sample': 1234, 'node': '/absmc_controller', 'name': 'absmc.k1',
         'old': [50.0], 'new': [42.5]}])
    write_markdown(tmp_path / 'c.md', [ComparedRun(run, document, 'before', 5.0),
                                       ComparedRun(run, changed, 'after', 5.0)], [])
    lines = [line for line in (tmp_path / 'c.md').read_text().splitlines()
             if 'parameter change' in line]
    assert lines == ['- parameter change (after): t = 1.234 s (sample 1234) '
                     '/absmc_controller absmc.k1: [50] -> [42.5]']
