"""The realism profiles through the offline runner: ideal bit for bit, seeded determinism.

Short runs (2 s of paper_sim, 3 s of exp1_circle) except the full ideal paper_sim, whose
metrics.json must not change by a bit when a realism section says ``ideal``.
"""

import filecmp

import numpy as np
import pytest
import yaml

from absmc_bringup import offline
from absmc_experiment.metrics import Trace
from absmc_experiment.scenario import find_scenario, Scenario

# Whole offline runs (minutes): the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow


def write_scenario(directory, base, section=None, duration=None):
    """``base`` (with a realism section, shortened) as directory/<base>.yaml."""
    with open(find_scenario(base), encoding='utf-8') as stream:
        document = yaml.safe_load(stream)
    document.pop('realism', None)
    if section is not None:
        document['realism'] = {'ros__parameters': section}
    if duration is not None:
        document['arm_sim']['ros__parameters']['duration'] = duration
        document['experiment']['ros__parameters']['evaluation_start'] = duration / 2
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f'{base}.yaml'
    with open(path, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream)
    return path


def run_into(out, scenario_path, **options):
    scenario = Scenario.load(str(scenario_path), **options)
    offline.write_results(offline.run(scenario), scenario, out)
    return out


def assert_same_results(first, second):
    assert filecmp.cmp(first / 'metrics.json', second / 'metrics.json', shallow=False)
    a, b = np.load(first / 'trace.npz'), np.load(second / 'trace.npz')
    assert sorted(a.files) == sorted(b.files)
    for key in a.files:
        assert np.array_equal(a[key], b[key]), key


@pytest.mark.parametrize('base, duration', [('paper_sim', None), ('exp1_circle', 3.0)])
def test_the_ideal_profile_is_bit_identical_to_no_realism_section(tmp_path, base, duration):
    without = run_into(tmp_path / 'without', write_scenario(tmp_path / 'a', base,
                                                            duration=duration))
    ideal = run_into(tmp_path / 'ideal', write_scenario(
        tmp_path / 'b', base, {'profile': 'ideal', 'seed': 3}, duration))
    flag = run_into(tmp_path / 'flag', write_scenario(
        tmp_path / 'c', base, {'profile': 'realistic'}, duration), realism='ideal')
    assert_same_results(without, ideal)
    assert_same_results(without, flag)
    assert Trace.load(without / 'trace.npz').measured_position is None


@pytest.fixture(scope='module')
def realistic_runs(tmp_path_factory):
    """Seed -> (trace, metrics document) of 2 s of paper_sim on the realistic plant."""
    path = write_scenario(tmp_path_factory.mktemp('realistic'), 'paper_sim', duration=2.0)
    runs = {}

    def get(seed, key=None):
        key = key if key is not None else seed
        if key not in runs:
            scenario = Scenario.load(str(path), realism='realistic', seed=seed)
            trace = offline.run(scenario)
            runs[key] = (trace, offline.metrics_document(trace, scenario, 'offline'))
        return runs[key]
    return get


def test_the_same_seed_gives_the_same_run(realistic_runs):
    first, metrics = realistic_runs(4)
    again, _ = realistic_runs(4, key='again')
    for name in ('position', 'velocity', 'current', 'command', 'measured_position',
                 'measured_velocity', 'measured_current', 'estimated_disturbance'):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name
    assert metrics['realism']['profile'] == 'realistic' and metrics['realism']['seed'] == 4
    assert metrics['realism']['model_error']['motor.R'] != [0.0]


def test_another_seed_gives_another_run(realistic_runs):
    first, metrics = realistic_runs(4)
    other, other_metrics = realistic_runs(5)
    assert not np.array_equal(first.measured_current, other.measured_current)
    assert not np.array_equal(first.position, other.position)
    assert metrics['realism']['model_error'] != other_metrics['realism']['model_error']


def test_the_controllers_see_the_measurement_the_metrics_the_truth(realistic_runs):
    trace, metrics = realistic_runs(4)
    # a quantised encoder, a differenced velocity, a noisy current: none is the truth
    for name in ('position', 'velocity', 'current'):
        measured = getattr(trace, f'measured_{name}')
        assert measured.shape == getattr(trace, name).shape
        assert not np.array_equal(measured, getattr(trace, name)), name
    # a joint-side encoder of 2^19 counts per revolution, one sample late
    resolution = 2 * np.pi / 2 ** 19
    steps = trace.measured_position[1:, 0] / resolution
    assert np.allclose(steps, np.round(steps), rtol=0, atol=1e-6)
    assert np.max(np.abs(trace.measured_position[1:, 0] - trace.position[:-1, 0])) \
        <= resolution
    # the metrics are the truth's
    window = trace.time >= metrics['window'][0] - 1e-12
    error = trace.reference[window, 0, 0] - trace.position[window, 0]
    assert metrics['per_joint']['joint_1']['max_error'] == np.max(np.abs(error))
