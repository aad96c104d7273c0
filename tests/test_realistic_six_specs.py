"""The six-controller eval specs of the realistic exp2/exp3 twins: one gain set per plant.

Every controller's cells of docs/tuning/eval_exp2_disturbance_realistic_six.yaml and
eval_exp3_box_realistic_six.yaml resolve to the controller and observer parameters that
exp1_circle_realistic is evaluated with (its scenario with eval_exp1_circle_realistic_six.yaml's
set): the realistic dual arm's frozen gains (docs/experiments.md, "exp2_disturbance_realistic:
the six on the frozen realistic gains"). Validation only, no run.
"""

from pathlib import Path

import numpy as np
import pytest

from absmc_bringup.sweep_spec import nested_overrides, read_spec
from absmc_common import graph
from absmc_common.parameters import read_parameter_file
from absmc_experiment.scenario import find_scenario, Scenario

ROOT = Path(__file__).resolve().parents[1]
TUNING = ROOT / 'docs' / 'tuning'
SIX = ('absmc', 'absmc_no_ndo', 'smc_sign', 'pid_rc', 'super_twisting', 'adrc')
SPECS = {'exp2_disturbance_realistic': 'eval_exp2_disturbance_realistic_six.yaml',
         'exp3_box_realistic': 'eval_exp3_box_realistic_six.yaml'}
# exp3_box ships pid_rc with its repetitive part off (the task is not periodic)
RC_KEYS = ('period', 'learning_gain', 'phase_lead', 'filter_half_width', 'learning_start',
           'learning_ramp')


def _resolved(name, spec, seed=None):
    """Node -> validated parameters of scenario ``name`` with the spec's ``set`` (and the
    realism ``seed``, else the scenario's)."""
    path = find_scenario(name)
    sections = read_parameter_file(path)
    for section, values in nested_overrides(spec.get('set', {}), '').items():
        sections.setdefault(section, {}).update(values)
    return Scenario(path, sections, seed=seed).nodes


def _same(a, b):
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        # [v] stands for v at every joint
        a, b = np.atleast_1d(np.asarray(a)), np.atleast_1d(np.asarray(b))
        shape = np.broadcast_shapes(a.shape, b.shape)
        return bool(np.array_equal(np.broadcast_to(a, shape), np.broadcast_to(b, shape)))
    return a == b


def _differences(values, reference, prefix, skip=()):
    """Keys under ``prefix`` whose values differ; an order of filters all off is no gain."""
    keys = [k for k in reference if k.startswith(prefix) and k[len(prefix):] not in skip]
    assert keys, prefix
    corners = [v[k] for v in (values, reference) for k in v
               if k.startswith(prefix) and k.endswith('filter_hz')]
    off = not any(np.any(np.asarray(c, float)) for c in corners)
    return [k for k in keys if not _same(values[k], reference[k])
            and not (off and k.endswith('filter_order'))]


@pytest.fixture(scope='module')
def reference():
    spec = read_spec(TUNING / 'eval_exp1_circle_realistic_six.yaml')
    assert spec['scenario'] == 'exp1_circle_realistic'
    return _resolved('exp1_circle_realistic', spec)


@pytest.mark.parametrize('name', sorted(SPECS))
def test_the_six_run_on_exp1_circle_realistics_gains(name, reference):
    spec = read_spec(TUNING / SPECS[name])
    assert spec['scenario'] == name
    assert tuple(spec['controllers']) == SIX
    nodes = _resolved(name, spec)
    controller = nodes[graph.NODE_CONTROLLER]
    expected = reference[graph.NODE_CONTROLLER]
    for kind in SIX:
        skip = RC_KEYS if kind == 'pid_rc' and name.startswith('exp3') else ()
        assert _differences(controller, expected, f'{kind}.', skip) == [], kind
    assert _differences(controller, expected, 'model.') == []
    observer = nodes[graph.NODE_OBSERVER]
    assert _differences(observer, reference[graph.NODE_OBSERVER], '') == []
    if name.startswith('exp3'):
        assert controller['pid_rc.learning_gain'] == 0.0


def test_the_twins_alone_lack_the_four_frozen_gains(reference):
    # without the spec's set the four would run on their defaults: the set is what makes
    # the comparison fair
    nodes = _resolved('exp2_disturbance_realistic', {})
    controller = nodes[graph.NODE_CONTROLLER]
    expected = reference[graph.NODE_CONTROLLER]
    for kind in ('absmc_no_ndo', 'smc_sign', 'super_twisting', 'adrc'):
        assert _differences(controller, expected, f'{kind}.') != [], kind
    assert _differences(controller, expected, 'absmc.') == []


def test_the_delay0_spec_changes_only_the_sensor_delay():
    # docs/tuning/eval_exp1_circle_realistic_delay0.yaml: the six spec's plant and gains for
    # ABSMC + NDO and PID + RC, with the sensors' one-sample delay removed, nothing else
    spec = read_spec(TUNING / 'eval_exp1_circle_realistic_delay0.yaml')
    six = read_spec(TUNING / 'eval_exp1_circle_realistic_six.yaml')
    assert spec['scenario'] == six['scenario'] and spec['seeds'] == six['seeds']
    assert spec['controllers'] == ['absmc', 'pid_rc']
    assert spec['set'] == {'realism.arm_sim.sensor.delay': 0}
    delayed = _resolved(spec['scenario'], {}, seed=3)
    undelayed = _resolved(spec['scenario'], spec, seed=3)
    assert delayed[graph.NODE_ARM_SIM]['sensor.delay'] == 1
    assert undelayed[graph.NODE_ARM_SIM]['sensor.delay'] == 0
    for node, values in delayed.items():
        changed = [k for k in values if not _same(values[k], undelayed[node][k])]
        assert changed == (['sensor.delay'] if node == graph.NODE_ARM_SIM else []), node
