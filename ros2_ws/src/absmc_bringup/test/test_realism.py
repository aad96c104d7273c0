"""The scenario's realism section: ideal as written, model error, seeds, one-line refusals."""

import zlib

import numpy as np
import pytest
import yaml

from absmc_bringup import offline, prepare
from absmc_common.parameters import read_parameter_file
from absmc_experiment import realism
from absmc_experiment.errors import ExperimentError
from absmc_experiment.scenario import find_scenario, Scenario
import arm_sim.config

ARM = 'arm_sim'
NOMINAL_R = 0.075      # paper_sim's motor.R, ohm
NOMINAL_MT = 0.0513    # paper_sim's motor.Mt, kg*m^2


def write_scenario(tmp_path, section=None, base='paper_sim', name=None, duration=None):
    """``base`` with the realism section ``section`` (None: none), written to tmp_path."""
    with open(find_scenario(base), encoding='utf-8') as stream:
        document = yaml.safe_load(stream)
    document.pop('realism', None)
    if section is not None:
        document['realism'] = {'ros__parameters': section}
    if duration is not None:
        document[ARM]['ros__parameters']['duration'] = duration
        document['experiment']['ros__parameters']['evaluation_start'] = duration / 2
    path = tmp_path / f'{name or base}.yaml'
    with open(path, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream)
    return path


def load(tmp_path, section, **options):
    return Scenario.load(str(write_scenario(tmp_path, section)), **options)


def short_run_metrics(tmp_path, section, **options):
    """metrics.json's document of a 10-sample offline run of paper_sim with the section."""
    scenario = Scenario.load(str(write_scenario(tmp_path, section, duration=0.01)), **options)
    return offline.metrics_document(offline.run(scenario), scenario, 'offline')


def refused(tmp_path, section, **options):
    path = write_scenario(tmp_path, section)
    with pytest.raises(ExperimentError) as caught:
        Scenario.load(str(path), **options)
    message = str(caught.value)
    assert str(path) in message and 'realism' in message
    assert '\n' not in message
    return message


# --- ideal: the arm_sim section as written ---------------------------------------------
@pytest.mark.parametrize('section, options', [
    (None, {}),
    ({'profile': 'ideal'}, {}),
    ({'profile': 'ideal', 'seed': 7}, {}),
    (None, {'realism': 'ideal'}),
    ({'profile': 'realistic'}, {'realism': 'ideal'}),
])
def test_the_ideal_profile_leaves_every_section_as_written(tmp_path, section, options):
    written = Scenario.load('paper_sim')
    scenario = load(tmp_path, section, **options)
    assert scenario.realism.ideal and scenario.realism.profile == 'ideal'
    # a seed given reaches arm_sim (its noise streams, none on the ideal plant); nothing else
    given_seed = (section or {}).get('seed')
    assert scenario.nodes[ARM].pop('seed') == (given_seed or 0)
    written.nodes[ARM].pop('seed')
    assert scenario.nodes == written.nodes
    assert 'realism' not in short_run_metrics(tmp_path, section, **options)


def test_an_ideal_run_writes_the_same_parameter_file(tmp_path):
    prepare.prepare('paper_sim', tmp_path / 'without')
    prepare.prepare(str(write_scenario(tmp_path, {'profile': 'ideal'})), tmp_path / 'ideal',
                    realism='ideal')
    assert (tmp_path / 'without' / 'params.yaml').read_bytes() == \
        (tmp_path / 'ideal' / 'params.yaml').read_bytes()


# --- model error ------------------------------------------------------------------------
def test_a_given_model_error_changes_the_plant_only(tmp_path):
    scenario = load(tmp_path, {'model_error': {'motor.R': [0.1], 'motor.Mt': [-0.2]}})
    assert not scenario.realism.ideal
    arm = scenario.nodes[ARM]
    assert arm['motor.R'] == [NOMINAL_R * 1.1]
    assert arm['motor.Mt'] == [NOMINAL_MT * 0.8]
    for node in ('ndo_observer', 'absmc_controller'):
        assert scenario.nodes[node]['model.R'] == [NOMINAL_R]
        assert scenario.nodes[node]['model.Mt'] == [NOMINAL_MT]
    cores = scenario.build_cores()
    assert cores.plant.model.r_over_l[0] == pytest.approx(NOMINAL_R * 1.1 / 0.001, rel=1e-15)
    nominal = Scenario.load('paper_sim').build_cores()
    # the plant's inertia changed, and nothing else than R and Mt did
    assert cores.plant.model.a[0] == pytest.approx(nominal.plant.model.a[0] / 0.8, rel=1e-15)
    assert cores.plant.model.kb_over_l[0] == nominal.plant.model.kb_over_l[0]
    document = scenario.realism.document()
    assert document['model_error'] == {'motor.Mt': [-0.2], 'motor.R': [0.1]}
    assert document['model_error_ranges'] == {}


def test_model_error_is_drawn_from_the_seed_in_a_stream_per_parameter(tmp_path):
    ranges = {'motor.R': [0.1], 'motor.B': [0.3]}
    first = load(tmp_path, {'seed': 11, 'model_error_range': ranges}).realism.model_error
    again = load(tmp_path, {'seed': 11, 'model_error_range': ranges}).realism.model_error
    other = load(tmp_path, {'seed': 12, 'model_error_range': ranges}).realism.model_error
    assert first == again
    assert first['motor.R'] != other['motor.R'] and first['motor.B'] != other['motor.B']
    # the documented stream: SeedSequence(seed, spawn_key=(MODEL_ERROR_KEY, crc32(name)))
    sequence = np.random.SeedSequence(11, spawn_key=(0x4D4F44454C, zlib.crc32(b'motor.R')))
    assert first['motor.R'] == [np.random.default_rng(sequence).uniform(-1, 1) * 0.1]
    # adding a parameter (or the plant's own noise streams) leaves the others' draws
    more = load(tmp_path, {'seed': 11, 'model_error_range': dict(ranges, **{
        'motor.L': [0.1]})}).realism.model_error
    assert more['motor.R'] == first['motor.R'] and more['motor.B'] == first['motor.B']
    assert abs(first['motor.R'][0]) <= 0.1 and abs(first['motor.B'][0]) <= 0.3
    # the command line's seed replaces the section's
    assert load(tmp_path, {'seed': 12, 'model_error_range': ranges},
                seed=11).realism.model_error == first


def test_drawn_errors_are_per_joint(tmp_path):
    scenario = Scenario.load(str(write_scenario(tmp_path, {
        'model_error_range': {'motor.R': [0.2], 'dual_arm.rotor_inertia': [0.2]}},
        base='exp1_circle')))
    errors = scenario.realism.model_error
    assert len(errors['motor.R']) == 14 and len(set(errors['motor.R'])) == 14
    nominal = Scenario.load('exp1_circle').nodes[ARM]
    assert scenario.nodes[ARM]['motor.R'] == [
        r * (1 + e) for r, e in zip(nominal['motor.R'], errors['motor.R'])]
    assert scenario.nodes['absmc_controller']['model.R'] == nominal['motor.R']


def test_the_breakaway_takes_the_coulomb_error(tmp_path):
    scenario = load(tmp_path, {'arm_sim': {'friction.coulomb': [0.2],
                                           'friction.breakaway': [0.3]},
                               'model_error': {'friction.coulomb': [0.1]}})
    assert scenario.nodes[ARM]['friction.coulomb'] == [0.2 * 1.1]
    assert scenario.nodes[ARM]['friction.breakaway'] == [0.3 * 1.1]
    assert scenario.realism.overrides == {'friction.coulomb': [0.2],
                                          'friction.breakaway': [0.3]}


def test_overrides_reach_arm_sim_and_the_seed_too(tmp_path):
    scenario = load(tmp_path, {'seed': 5, 'arm_sim': {'sensor.delay': 1}})
    assert scenario.nodes[ARM]['sensor.delay'] == 1
    assert scenario.nodes[ARM]['seed'] == 5
    assert not scenario.realism.ideal
    assert short_run_metrics(tmp_path, {'seed': 5, 'arm_sim': {'sensor.delay': 1}})[
        'realism'] == {
            'profile': 'ideal', 'seed': 5, 'arm_sim': {'sensor.delay': 1}, 'model_error': {},
            'model_error_ranges': {}}


# --- refusals ---------------------------------------------------------------------------
@pytest.mark.parametrize('section, expected', [
    ({'profil': 'ideal'}, "unknown key 'profil'"),
    ({'profile': 'real'}, "profile: unknown value 'real'"),
    ({'profile': 3}, 'profile: expected a string'),
    ({'seed': -1}, 'seed = -1 is out of range'),
    ({'seed': 'x'}, 'seed: expected an integer'),
    ({'seed': 1.5}, 'seed: expected an integer'),
    ({'arm_sim': {'motor.R': [0.1]}}, "unknown key 'arm_sim.motor.R'; expected arm_sim.<name>"),
    ({'arm_sim': {'friction.coulomb': 'x'}}, 'arm_sim.friction.coulomb: expected a double'),
    ({'arm_sim': {'friction.coulomb': [-1.0]}}, 'arm_sim.friction.coulomb = [-1.0] is out of'),
    ({'model_error': {'motor.X': [0.1]}}, "unknown key 'model_error.motor.X'"),
    ({'model_error': {'motor.R': 'a'}}, 'model_error.motor.R: expected a double array'),
    ({'model_error': {'motor.R': [0.1, 0.2]}}, 'model_error.motor.R: expected 1 value'),
    ({'model_error': {'motor.R': [-1.0]}}, 'model_error.motor.R = [-1.0] is out of range'),
    ({'model_error_range': {'motor.R': [1.5]}}, 'model_error_range.motor.R = [1.5] is out'),
    ({'model_error': {'motor.R': [0.1]}, 'model_error_range': {'motor.R': [0.1]}},
     'has both model_error.motor.R and model_error_range.motor.R'),
    ({'model_error': {'dual_arm.rotor_inertia': [0.1]}},
     "dual_arm.rotor_inertia: no effect on plant_type 'analytic'"),
])
def test_a_bad_realism_key_is_refused_on_one_line(tmp_path, section, expected):
    assert expected in refused(tmp_path, section)


def test_a_bad_seed_on_the_command_line_is_refused(tmp_path, capsys):
    for argv in (['paper_sim', '--seed', '-1'], ['paper_sim', '--realism', 'real']):
        with pytest.raises(SystemExit) as caught:
            offline.main(argv + ['--out', str(tmp_path)])
        assert caught.value.code == 2
        assert 'Traceback' not in capsys.readouterr().err


def test_model_error_on_the_dual_arm_inertia_is_refused(tmp_path):
    path = write_scenario(tmp_path, {'model_error': {'motor.Mt': [0.1]}}, base='exp1_circle')
    with pytest.raises(ExperimentError, match="motor.Mt: no effect on plant_type 'dual_arm'"):
        Scenario.load(str(path))


def test_realism_parameters_cover_the_contract():
    names = realism.override_names(arm_sim.config.PARAMETERS)
    for name in ('friction.coulomb', 'friction.breakaway', 'friction.stribeck_velocity',
                 'drive.supply_voltage', 'drive.peak_current', 'drive.slew_rate',
                 'drive.command_delay', 'sensor.encoder_counts', 'sensor.velocity_source',
                 'sensor.velocity_filter_hz', 'sensor.current_noise',
                 'sensor.current_full_scale', 'sensor.current_adc_bits', 'sensor.delay'):
        assert name in names


# --- the command lines ------------------------------------------------------------------
def test_prepare_writes_the_realistic_parameters_and_the_recorder_truth(tmp_path, capsys):
    path = write_scenario(tmp_path, None, duration=0.05)
    assert prepare.main(['--scenario', str(path), '--realism', 'realistic', '--seed', '2',
                         '--out', str(tmp_path / 'run')]) == 0
    out = capsys.readouterr().out
    assert 'realism=realistic\n' in out and 'seed=2\n' in out
    params = read_parameter_file(tmp_path / 'run' / 'params.yaml')
    arm = params[ARM]
    assert arm['seed'] == 2 and arm['sensor.velocity_source'] == 'difference'
    assert arm['motor.R'] == Scenario.load(str(path), 'realistic', 2).nodes[ARM]['motor.R']
    assert arm['motor.R'] != [NOMINAL_R]
    assert params['ndo_observer']['model.R'] == [NOMINAL_R]
    assert params['recorder']['topics'][-2:] == [
        '/arm_sim/ground_truth/joint_states', '/arm_sim/ground_truth/motor_states']


def test_offline_takes_the_scenario_and_the_profile_on_its_command_line(tmp_path, capsys):
    path = write_scenario(tmp_path, None, duration=0.05)
    assert offline.main([str(path), '--realism', 'realistic', '--seed', '2', '--out',
                         str(tmp_path / 'run')]) == 0
    document = yaml.safe_load((tmp_path / 'run' / 'metrics.json').read_text())
    assert document['realism']['profile'] == 'realistic' and document['realism']['seed'] == 2
    assert document['realism']['model_error']['motor.R'] == Scenario.load(
        str(path), 'realistic', 2).realism.model_error['motor.R']
    with pytest.raises(SystemExit):
        offline.main([str(path), '--scenario', str(path), '--out', str(tmp_path / 'x')])
    assert 'expected one scenario' in capsys.readouterr().err
