"""Malformed scenarios (issue 13, defects 6, 7 and 8), found as a user would write them.

Each case is a copy of paper_sim with one fault, given to the command lines the README
documents: ``ros2 run absmc_bringup prepare`` (run_experiment's validation), ``ros2 run
absmc_bringup offline`` and, once, scripts/run_experiment.sh. Every one must be refused
before anything runs, exit 2, with one line that names the file, the section and the
node's own reason: no traceback, no "see log".
"""

import math
from pathlib import Path
import subprocess

import pytest
import yaml

from graph_helpers import subprocess_environment

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
PAPER_SIM = ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios' / 'paper_sim.yaml'
RUN = ROOT / 'scripts' / 'run_experiment.sh'
ENVIRONMENT = subprocess_environment()


def arm_sim(document):
    return document['arm_sim']['ros__parameters']


def write_scenario(tmp_path, edit, name='case'):
    """paper_sim with ``edit(document)`` applied, as tmp_path/<name>.yaml."""
    document = yaml.safe_load(PAPER_SIM.read_text(encoding='utf-8'))
    edit(document)
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


def ros2_run(executable, *arguments, timeout=120):
    return subprocess.run(['ros2', 'run', 'absmc_bringup', executable, *arguments],
                          capture_output=True, text=True, timeout=timeout, env=ENVIRONMENT)


def error_line(result, program):
    """The one error line of a refused run (ros2 run's own exit note aside)."""
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    assert 'Traceback' not in result.stderr, result.stderr
    lines = [line for line in result.stderr.splitlines()
             if line and not line.startswith('[ros2run]')]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f'{program}: error: '), lines[0]
    return lines[0]


def set_disturbance(text):
    return lambda document: arm_sim(document).update(disturbances=[text])


# The five malformed scenarios of defect 8: they passed prepare, started the whole graph and
# then failed as "arm_sim exited with code 2 (see log)". (case, edit, words of the reason)
MALFORMED = [
    ('bad_term', set_disturbance('joint_1 d3 sinus amplitude=4.0 omega=1.0'),
     ("unknown term 'sinus'",)),
    ('bad_joint', set_disturbance('joint_2 d3 sine amplitude=4.0 omega=1.0'),
     ("unknown joint 'joint_2'",)),
    ('bad_value', set_disturbance('joint_1 d3 sine amplitude=four omega=1.0'),
     ("amplitude='four' is not a number",)),
    ('initial_position_length', lambda document: arm_sim(document).update(
        initial_position=[0.5, 0.0]), ('initial_position: expected 1 value', 'got 2')),
    ('motor_length', lambda document: arm_sim(document)['motor'].update(Kt=[1.0, 1.0]),
     ('motor.Kt: expected 1 value', 'got 2')),
]
IDS = [case[0] for case in MALFORMED]


@pytest.mark.parametrize('name, edit, words', MALFORMED, ids=IDS)
def test_prepare_refuses_what_arm_sim_would_refuse(tmp_path, name, edit, words):
    path = write_scenario(tmp_path, edit, name)
    out = tmp_path / 'run'
    line = error_line(ros2_run('prepare', '--scenario', str(path), '--out', str(out)),
                      'prepare')
    for word in (str(path), 'arm_sim: ') + words:
        assert word in line
    assert not (out / 'params.yaml').exists(), 'a refused scenario must leave no params.yaml'


@pytest.mark.parametrize('name, edit, words', MALFORMED, ids=IDS)
def test_offline_refuses_with_the_same_reason(tmp_path, name, edit, words):
    path = write_scenario(tmp_path, edit, name)
    out = tmp_path / 'out'
    line = error_line(ros2_run('offline', '--scenario', str(path), '--out', str(out)),
                      'offline')
    for word in (str(path), 'arm_sim: ') + words:
        assert word in line
    assert not (out / 'metrics.json').exists()


@pytest.mark.parametrize('section, values, words', [
    ('ndo_observer', {'gain_d3': [500.0, 500.0]}, 'ndo_observer: gain_d3: expected 1 value'),
    ('trajectory_gen', {'sine': {'omega': [1.0, 1.0, 1.0]}},
     'trajectory_gen: sine.omega: expected 1 value'),
    ('absmc_controller', {'absmc': {'k1': [50.0, 50.0]}},
     'absmc_controller: absmc.k1: expected 1 value'),
])
def test_prepare_refuses_what_the_other_nodes_would_refuse(tmp_path, section, values, words):
    def edit(document):
        body = document[section]['ros__parameters']
        for key, value in values.items():
            if isinstance(value, dict):
                body[key].update(value)
            else:
                body[key] = value
    path = write_scenario(tmp_path, edit)
    line = error_line(ros2_run('prepare', '--scenario', str(path), '--out',
                               str(tmp_path / 'run')), 'prepare')
    assert words in line


def test_run_experiment_refuses_before_any_node_starts(tmp_path):
    # Once, for one case: the script is slow to start when it does start a graph.
    path = write_scenario(tmp_path, MALFORMED[0][1], 'bad_term')
    out = tmp_path / 'run'
    result = subprocess.run(['bash', str(RUN), str(path), '--out', str(out)],
                            capture_output=True, text=True, timeout=300, env=ENVIRONMENT)
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert "unknown term 'sinus'" in result.stderr
    assert 'Traceback' not in result.stderr and 'see log' not in result.stderr
    assert not (out / 'logs' / 'arm_sim.log').exists(), 'arm_sim was started'
    assert list((out / 'logs').glob('*.log')) == [], 'a node was started'


# Defect 6: a duration whose trace cannot be allocated.

def test_offline_refuses_a_trace_that_cannot_fit_in_memory(tmp_path):
    path = write_scenario(tmp_path, lambda document: arm_sim(document).update(
        duration=1.0e9))
    line = error_line(ros2_run('offline', '--scenario', str(path), '--out',
                               str(tmp_path / 'out')), 'offline')
    # The duration, the sample count, the bytes needed and the bytes available.
    assert 'duration = 1000000000.0 s is 1000000000000 samples' in line
    needed = int(line.split('needs ')[1].split(' B')[0])
    available = int(line.split('), ')[1].split(' B')[0])
    assert needed >= 8 * 10**12 * 13          # time, state, reference, command, ... per sample
    assert 0 < available < needed
    assert 'are available' in line


def test_prepare_refuses_a_run_the_analysis_cannot_read_back(tmp_path):
    # The graph streams, but bag_metrics reads the whole run back: refused before any node
    # starts, rather than failing at the end of a run of years.
    path = write_scenario(tmp_path, lambda document: arm_sim(document).update(
        duration=1.0e9))
    line = error_line(ros2_run('prepare', '--scenario', str(path), '--out',
                               str(tmp_path / 'run')), 'prepare')
    assert 'duration = 1000000000.0 s is 1000000000000 samples' in line
    assert 'reading the run back from its bag' in line and 'GiB) are available' in line


@pytest.mark.parametrize('duration', [0.0, 0.001, -1.0, math.inf, 1.0e300])
def test_runners_refuse_an_unbounded_or_too_short_duration(tmp_path, duration):
    # duration 0 made the graph run until killed; inf and 1e300 overflow the sample count.
    def edit(document):
        arm_sim(document)['duration'] = duration
    path = write_scenario(tmp_path, edit)
    for program in ('prepare', 'offline'):
        line = error_line(ros2_run(program, '--scenario', str(path), '--out',
                                   str(tmp_path / program)), program)
        assert 'arm_sim: duration' in line


# Defect 7: no joints, a missing node section.

def test_empty_joint_names_is_refused(tmp_path):
    def edit(document):
        document['/**']['ros__parameters']['joint_names'] = []
        arm_sim(document)['disturbances'] = []     # found so: offline exited 0, per_joint {}
    path = write_scenario(tmp_path, edit)
    for program in ('prepare', 'offline'):
        line = error_line(ros2_run(program, '--scenario', str(path), '--out',
                                   str(tmp_path / program)), program)
        assert 'joint_names is empty' in line
    assert not (tmp_path / 'offline' / 'metrics.json').exists()


@pytest.mark.parametrize('section', ['absmc_controller', 'ndo_observer', 'experiment'])
def test_missing_section_is_refused(tmp_path, section):
    path = write_scenario(tmp_path, lambda document: document.pop(section))
    for program in ('prepare', 'offline'):
        line = error_line(ros2_run(program, '--scenario', str(path), '--out',
                                   str(tmp_path / program)), program)
        assert f"missing section '{section}'" in line


def test_node_sections_must_agree_on_the_shared_parameters(tmp_path):
    def edit(document):
        document['absmc_controller']['ros__parameters']['joint_names'] = ['joint_1', 'joint_2']
    path = write_scenario(tmp_path, edit)
    line = error_line(ros2_run('prepare', '--scenario', str(path), '--out',
                               str(tmp_path / 'run')), 'prepare')
    assert "absmc_controller: joint_names = ['joint_1', 'joint_2'] differs from" in line
