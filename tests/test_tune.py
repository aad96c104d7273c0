"""The tuning tool (absmc_bringup.tune) on a tiny budget, and the gains it froze.

The tiny study: 3 trials of paper_sim_realistic cut to 1 s (window from 0.5 s), one seed.
"""

import functools
import json
from pathlib import Path

import pytest

from absmc_bringup import tune
from absmc_bringup.sweep_spec import nested_overrides, read_spec
from absmc_common.parameters import read_parameter_file
from absmc_experiment.scenario import find_scenario

ROOT = Path(__file__).resolve().parents[1]
TUNING_SPEC = ROOT / 'docs' / 'tuning' / 'paper_sim_realistic.yaml'
TUNING_RESULT = ROOT / 'docs' / 'tuning' / 'paper_sim_realistic'
TWIN = ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios' / 'paper_sim_realistic.yaml'
CONTROLLER_SECTIONS = ('absmc_controller.', 'ndo_observer.')

TINY_SPEC = """
scenario: paper_sim_realistic
seeds: [1000]
trials: 3
sampler_seed: 5
startup_trials: 2
tv_weight: 1.0e-5
failure_cost: 1.0
set: {arm_sim.duration: 1.0, experiment.evaluation_start: 0.5}
controllers:
  absmc:
    set: {absmc_controller.absmc.current_limit: 2.2}
    start: {absmc_controller.absmc.k3: 150.0, ndo_observer.gain_d3: 500.0}
    space:
      absmc_controller.absmc.k3: [100.0, 200.0, log]
      ndo_observer.gain_d3: [300.0, 800.0]
"""


def _tiny(tmp_path, name):
    spec = tmp_path / 'spec.yaml'
    spec.write_text(TINY_SPEC)
    out = tmp_path / name
    assert tune.main([str(spec), '--out', str(out)]) == 0
    return json.loads((out / 'absmc.json').read_text())


def test_a_tiny_study_runs_writes_its_result_and_repeats_bit_for_bit(tmp_path):
    first = _tiny(tmp_path, 'a')
    assert len(first['trials']) == 3
    assert first['budget'] == {'trials': 3, 'seeds': [1000], 'duration_s': 1.0}
    # the enqueued start is the first trial; the others stay in the box
    assert first['trials'][0]['values'] == {'absmc_controller.absmc.k3': 150.0,
                                            'ndo_observer.gain_d3': 500.0}
    for trial in first['trials']:
        assert 100.0 <= trial['values']['absmc_controller.absmc.k3'] <= 200.0
        assert 300.0 <= trial['values']['ndo_observer.gain_d3'] <= 800.0
        run, = trial['runs']
        assert run['error'] is None and run['seed'] == 1000
        expected = run['metrics']['rms_error'] + 1e-5 * run['metrics']['tv_u_per_s']
        assert trial['cost'] == pytest.approx(expected, rel=1e-12)
        assert 0.0 < trial['cost'] < 1.0
    best = min(first['trials'], key=lambda t: t['cost'])
    assert first['best']['values'] == best['values']
    assert first['best']['cost'] == best['cost']
    second = _tiny(tmp_path, 'b')
    strip = [{k: v for k, v in t.items() if k != 'cpu_s'} for t in first['trials']]
    assert strip == [{k: v for k, v in t.items() if k != 'cpu_s'} for t in second['trials']]


def test_a_diverging_run_costs_the_failure_cost(tmp_path):
    spec = tune.TuningSpec({'scenario': 'paper_sim_realistic', 'seeds': [1000], 'trials': 1,
                            'failure_cost': 2.5,
                            'set': {'arm_sim.duration': 0.3,
                                    'experiment.evaluation_start': 0.1},
                            'controllers': {'pid_rc': {'space': {
                                'absmc_controller.pid_rc.kp': [1.0, 2.0]}}}}, tmp_path)
    # a huge gain makes the loop oscillate at the drive's limits: capped, not an error
    scenario = spec.scenario_for('pid_rc', {'absmc_controller.pid_rc.kp': 1e9}, 1000)
    cost, metrics, reason = tune.run_cost(scenario, 1e-5, 2.5)
    assert reason is None
    assert metrics['rms_error'] + 1e-5 * metrics['tv_u_per_s'] > 2.5
    assert cost == 2.5


@pytest.mark.slow  # builds the dual arm: the full tier only
def test_the_ee_cost_is_the_worse_arms_ee_rms_error_and_needs_arms(tmp_path):
    # cost_error: ee on the dual arm (0.3 s of exp1_circle), then on a single joint
    spec = tune.TuningSpec({'scenario': 'exp1_circle', 'seeds': [0], 'trials': 1,
                            'cost_error': 'ee',
                            'set': {'arm_sim.duration': 0.3,
                                    'experiment.evaluation_start': 0.1},
                            'controllers': {'absmc_no_ndo': {'space': {
                                'absmc_controller.absmc_no_ndo.k1': [10.0, 20.0]}}}}, tmp_path)
    values = {'absmc_controller.absmc_no_ndo.k1': 15.0}
    cost, metrics, reason = tune.run_cost(spec.scenario_for('absmc_no_ndo', values, 0), 1e-7,
                                          1.0, spec.cost_error)
    assert reason is None and 0.0 < metrics['ee_rms_error_m'] < 0.1
    assert metrics['ee_rms_error_m'] != metrics['rms_error']
    assert cost == metrics['ee_rms_error_m'] + 1e-7 * metrics['tv_u_per_s']
    single = tune.TuningSpec({'scenario': 'paper_sim', 'seeds': [0], 'trials': 1,
                              'set': {'arm_sim.duration': 0.2,
                                      'experiment.evaluation_start': 0.1},
                              'controllers': {'absmc': {'space': {
                                  'absmc_controller.absmc.k1': [10.0, 20.0]}}}}, tmp_path)
    scenario = single.scenario_for('absmc', {'absmc_controller.absmc.k1': 15.0}, 0)
    cost, metrics, reason = tune.run_cost(scenario, 1e-7, 1.0, 'ee')
    assert cost == 1.0 and 'no per-arm metrics' in reason
    assert tune.run_cost(scenario, 1e-7, 1.0)[0] < 1.0


@pytest.mark.parametrize('document, message', [
    ({'scenario': 'paper_sim_realistic', 'seeds': [1], 'trials': 1, 'cost_error': 'arm',
      'controllers': {'absmc': {'space': {'absmc_controller.absmc.k1': [5.0, 10.0]}}}},
     "cost_error: 'arm'; expected one of: joint, ee"),
    ({'scenario': 'paper_sim_realistic', 'seeds': [1], 'trials': 1, 'bogus': 1},
     "unknown key 'bogus'"),
    ({'scenario': 'paper_sim_realistic', 'seeds': [], 'trials': 1, 'controllers': {}},
     'seeds'),
    ({'scenario': 'paper_sim_realistic', 'seeds': [1], 'trials': 1,
      'controllers': {'absmc': {'space': {'absmc_controller.absmc.k1': [5.0, 1.0]}}}},
     'expected low < high'),
    ({'scenario': 'paper_sim_realistic', 'seeds': [1], 'trials': 1,
      'controllers': {'absmc': {'space': {'absmc_controller.absmc.k1': [-5.0, 1.0]}}}},
     "the box's low corner"),
])
def test_a_bad_spec_is_one_line(tmp_path, document, message):
    with pytest.raises(tune.BringupError) as error:
        tune.TuningSpec(document, tmp_path / 'spec.yaml')
    assert message in str(error.value) and '\n' not in str(error.value)


def _group_spec(tmp_path, groups, space):
    return tune.TuningSpec({'scenario': 'paper_sim_realistic', 'seeds': [1000], 'trials': 1,
                            'groups': groups,
                            'controllers': {'pid_rc': {'space': space}}}, tmp_path / 's.yaml')


def test_a_multiplier_key_scales_the_groups_entries_and_keeps_the_others(tmp_path):
    spec = _group_spec(tmp_path, {'one': [0]},
                       {'absmc_controller.pid_rc.kp*one': [0.5, 2.0, 'log'],
                        'absmc_controller.pid_rc.learning_gain': [0.1, 1.0]})
    values = {'absmc_controller.pid_rc.kp*one': 1.5,
              'absmc_controller.pid_rc.learning_gain': 0.25}
    kp = read_parameter_file(TWIN)['absmc_controller']['pid_rc.kp']
    frozen = spec.frozen('pid_rc', values)
    assert frozen == {'absmc_controller.pid_rc.kp': [kp[0] * 1.5],
                      'absmc_controller.pid_rc.learning_gain': 0.25}
    # a 3-joint array set by the spec: two groups scale their own joints, one stays
    spec.common['absmc_controller.pid_rc.kd'] = [1.0, 2.0, 4.0]
    spec.groups.update({'a': [0], 'b': [2]})
    resolved = spec.resolved('pid_rc', {'absmc_controller.pid_rc.kd*a': 3.0,
                                        'absmc_controller.pid_rc.kd*b': 0.5})
    assert resolved['absmc_controller.pid_rc.kd'] == [3.0, 2.0, 2.0]
    assert spec.common['absmc_controller.pid_rc.kd'] == [1.0, 2.0, 4.0]
    with pytest.raises(tune.BringupError, match='unknown group') as error:
        spec.resolved('pid_rc', {'absmc_controller.pid_rc.kd*c': 2.0})
    assert '\n' not in str(error.value)


@pytest.mark.parametrize('groups, space, message', [
    ({'one': [-1]}, {'absmc_controller.pid_rc.kp*one': [0.5, 2.0]}, 'groups: one'),
    ({'far': [3]}, {'absmc_controller.pid_rc.kp*far': [0.5, 2.0]},
     'an entry at every index of group far'),
    ({'one': [0]}, {'absmc_controller.pid_rc.period*one': [0.5, 2.0]}, 'expected an array'),
])
def test_a_bad_multiplier_is_one_line(tmp_path, groups, space, message):
    with pytest.raises(tune.BringupError) as error:
        _group_spec(tmp_path, groups, space)
    assert message in str(error.value) and '\n' not in str(error.value)


def _frozen_keys(spec, controller, result):
    """What the twin must hold for a controller: the best values, the controller's set and
    the spec's controller and observer keys of set (the filter order); not the task."""
    flat = {k: v for k, v in spec['set'].items()
            if k.startswith(('absmc_controller.', 'ndo_observer.'))
            and not k.endswith('.period')}
    flat.update(spec['controllers'][controller].get('set') or {})
    flat.update(result['best']['values'])
    return nested_overrides(flat, '')


@pytest.mark.parametrize('controller', ('absmc', 'absmc_no_ndo', 'smc_sign', 'pid_rc'))
def test_the_twin_holds_the_recorded_tuning_result(controller):
    result = json.loads((TUNING_RESULT / f'{controller}.json').read_text())
    spec = tune.TuningSpec.read(TUNING_SPEC).document
    assert result['spec'] == spec
    assert len(result['trials']) == spec['trials']
    twin = read_parameter_file(TWIN)
    assert find_scenario('paper_sim_realistic').resolve() == TWIN.resolve() or \
        read_parameter_file(find_scenario('paper_sim_realistic')) == twin
    for section, values in _frozen_keys(spec, controller, result).items():
        for name, value in values.items():
            assert twin[section][name] == value, f'{section}.{name}'


@pytest.mark.slow  # builds the dual arm: the full tier only
@pytest.mark.parametrize('controller', ('super_twisting', 'adrc'))
def test_the_twin_holds_the_issue14_tuning_result(controller):
    # issue 14's two controllers, tuned by the same procedure from a spec of their own
    spec_path = TUNING_SPEC.with_name('paper_sim_realistic_issue14.yaml')
    result = json.loads((TUNING_RESULT / f'{controller}.json').read_text())
    spec = tune.TuningSpec.read(spec_path).document
    assert result['spec'] == spec
    assert len(result['trials']) == spec['trials']
    twin = read_parameter_file(TWIN)
    for section, values in _frozen_keys(spec, controller, result).items():
        for name, value in values.items():
            assert twin[section][name] == value, f'{section}.{name}'


DUAL_ARM_SPEC = ROOT / 'docs' / 'tuning' / 'dual_arm_ideal_issue14.yaml'
SCENARIOS = ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios'


@functools.lru_cache(maxsize=1)
def _dual_arm_spec():
    # validated once: its box corners build the 14-joint cores (about 5 s)
    return tune.TuningSpec.read(DUAL_ARM_SPEC).document


@pytest.mark.slow  # builds the dual arm: the full tier only
@pytest.mark.parametrize('scenario', ('exp1_circle', 'exp2_disturbance', 'exp3_box'))
@pytest.mark.parametrize('controller', ('absmc_no_ndo', 'smc_sign', 'super_twisting'))
def test_the_dual_arm_holds_the_issue14_tuning_result(controller, scenario):
    # the three nonlinear laws tuned on the ideal dual arm (one task, frozen in the three
    # experiments, as their ABSMC + NDO and PID gains are shared); absmc was tuned there as
    # a fairness check only: its shipped gains stay
    result = json.loads((DUAL_ARM_SPEC.with_suffix('') / f'{controller}.json').read_text())
    spec = _dual_arm_spec()
    assert result['spec'] == spec
    assert len(result['trials']) == spec['trials']
    assert result['best']['cost'] == min(t['cost'] for t in result['trials'])
    sections = read_parameter_file(SCENARIOS / f'{scenario}.yaml')
    frozen = _frozen_keys(spec, controller, result)
    assert list(frozen) == ['absmc_controller']
    for name, value in frozen['absmc_controller'].items():
        # a scalar of the search is [v] there: one value for every joint
        assert sections['absmc_controller'][name] == value, f'{scenario}: {name}'


def _twin_holds_the_tuning_result(spec_name, controller):
    """The twin exp1_circle_realistic holds ``controller``'s best trial of the tuning spec
    docs/tuning/<spec_name>.yaml (best.frozen, resolved against exp1_circle's gains)."""
    root = ROOT / 'docs' / 'tuning'
    spec = tune.TuningSpec.read(root / f'{spec_name}.yaml')
    result = json.loads((root / spec_name / f'{controller}.json').read_text())
    assert result['spec'] == spec.document
    assert len(result['trials']) == spec.trials
    best = min(result['trials'], key=lambda t: (t['cost'], t['number']))
    assert result['best']['values'] == best['values']
    assert result['best']['frozen'] == spec.frozen(controller, best['values'])
    flat = {k: v for k, v in spec.common.items() if k.startswith(CONTROLLER_SECTIONS)}
    flat.update(spec.controllers[controller]['set'])
    flat.update(result['best']['frozen'])
    twin = read_parameter_file(find_scenario('exp1_circle_realistic'))
    for section, values in nested_overrides(flat, '').items():
        for name, value in values.items():
            assert twin[section][name] == value, f'{section}.{name}'


@pytest.mark.slow  # builds the dual arm: the full tier only
@pytest.mark.parametrize('controller', ('absmc', 'pid_rc'))
def test_the_dual_arm_twin_holds_the_realistic_tuning_result(controller):
    # the realistic dual arm (docs/tuning/dual_arm_realistic.yaml)
    _twin_holds_the_tuning_result('dual_arm_realistic', controller)


@pytest.mark.slow  # builds the dual arm: the full tier only
def test_the_adrc_realistic_dual_arm_eval_holds_its_tuning_result():
    # ADRC's gains stay out of the scenario (as on the ideal dual arm): its eval spec's set
    root = ROOT / 'docs' / 'tuning'
    spec = tune.TuningSpec.read(root / 'dual_arm_realistic.yaml')
    result = json.loads((root / 'dual_arm_realistic' / 'adrc.json').read_text())
    assert result['spec'] == spec.document and len(result['trials']) == spec.trials
    best = min(result['trials'], key=lambda t: (t['cost'], t['number']))
    assert result['best']['frozen'] == spec.frozen('adrc', best['values'])
    # its own eval spec and the six controllers' one (after the plant's stick/slip fix)
    for name in ('dual_arm_realistic_eval_adrc.yaml', 'eval_exp1_circle_realistic_six.yaml'):
        evaluation = read_spec(root / name)
        assert evaluation['scenario'] == 'exp1_circle_realistic'
        for key, value in result['best']['frozen'].items():
            assert evaluation['set'][key] == value, f'{name}: {key}'


@pytest.mark.slow  # builds the dual arm: the full tier only
@pytest.mark.parametrize('controller', ('absmc_no_ndo', 'smc_sign', 'super_twisting'))
def test_the_dual_arm_twin_holds_the_issue14_realistic_tuning_result(controller):
    # issue 14's three nonlinear laws by the realistic dual arm's procedure (their own spec,
    # docs/tuning/dual_arm_realistic_issue14.yaml), frozen into exp1_circle_realistic too
    _twin_holds_the_tuning_result('dual_arm_realistic_issue14', controller)


def test_the_budget_options_replace_the_specs_and_are_recorded(tmp_path):
    spec = tmp_path / 'spec.yaml'
    spec.write_text(TINY_SPEC)
    out = tmp_path / 'two'
    assert tune.main([str(spec), '--out', str(out), '--trials', '2',
                      '--startup-trials', '1']) == 0
    result = json.loads((out / 'absmc.json').read_text())
    assert len(result['trials']) == 2 and result['budget']['trials'] == 2
    assert (result['spec']['trials'], result['spec']['startup_trials']) == (2, 1)
    # the same sampler and start: the first trial is the tiny study's
    assert result['trials'][0]['values'] == _tiny(tmp_path, 'three')['trials'][0]['values']


@pytest.mark.parametrize('option, value', [('--trials', '0'), ('--startup-trials', '-1')])
def test_a_bad_budget_option_is_one_line(tmp_path, capsys, option, value):
    spec = tmp_path / 'spec.yaml'
    spec.write_text(TINY_SPEC)
    with pytest.raises(SystemExit) as raised:
        tune.main([str(spec), '--out', str(tmp_path / 'x'), option, value])
    assert raised.value.code == 2
    assert f'{option} {value}: expected' in capsys.readouterr().err
    assert not (tmp_path / 'x').exists()


@pytest.mark.slow  # builds the dual arm: the full tier only
@pytest.mark.parametrize('spec_name, controller', [
    ('dual_arm_realistic', 'absmc'), ('dual_arm_realistic', 'pid_rc'),
    ('dual_arm_realistic', 'adrc'), ('dual_arm_realistic_issue14', 'absmc_no_ndo'),
    ('dual_arm_realistic_issue14', 'smc_sign'), ('dual_arm_realistic_issue14', 'super_twisting')])
def test_the_20_trial_eval_spec_holds_the_20_trial_tuning_results(spec_name, controller):
    # the fixed plant's tuning rerun with --trials 20 --startup-trials 8, the same for the
    # six (docs/tuning/<spec>_20/), evaluated by eval_exp1_circle_realistic_six_20.yaml
    root = ROOT / 'docs' / 'tuning'
    spec = tune.TuningSpec.read(root / f'{spec_name}.yaml')
    result = json.loads((root / f'{spec_name}_20' / f'{controller}.json').read_text())
    assert result['spec'] == dict(spec.document, trials=20, startup_trials=8)
    assert len(result['trials']) == 20
    best = min(result['trials'], key=lambda t: (t['cost'], t['number']))
    assert result['best']['number'] == best['number']
    assert result['best']['frozen'] == spec.frozen(controller, best['values'])
    evaluation = read_spec(root / 'eval_exp1_circle_realistic_six_20.yaml')
    assert evaluation['scenario'] == 'exp1_circle_realistic' and evaluation['seeds'] == 10
    # the spec's set, else the twin (a best trial 0 is the frozen set the twin holds)
    twin = read_parameter_file(find_scenario('exp1_circle_realistic'))
    for key, value in result['best']['frozen'].items():
        section, name = key.split('.', 1)
        assert evaluation['set'].get(key, twin[section].get(name)) == value, key


def test_the_20_trial_exp3_spec_runs_the_exp1_specs_gains():
    # exp3_box_realistic's PID has its repetitive part off (period 0), which the set leaves
    root = ROOT / 'docs' / 'tuning'
    exp1 = read_spec(root / 'eval_exp1_circle_realistic_six_20.yaml')
    exp3 = read_spec(root / 'eval_exp3_box_realistic_six_20.yaml')
    assert exp3['scenario'] == 'exp3_box_realistic'
    assert {k: v for k, v in exp3.items() if k != 'scenario'} == \
        {k: v for k, v in exp1.items() if k != 'scenario'}
    assert not any(key.endswith('pid_rc.period') for key in exp3['set'])
    twin = read_parameter_file(find_scenario('exp3_box_realistic'))
    assert twin['absmc_controller']['pid_rc.period'] == 0.0
