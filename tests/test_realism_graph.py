"""A realistic run through the lockstep graph equals the offline runner with the same seed.

2 s of paper_sim on the realistic plant (scripts/run_experiment.sh --realism realistic
--seed 3): sensor noise, quantisation, filtered differenced velocity, measurement delay,
friction with stiction, drive limits and model error all on. The bag's truth, measurement,
commands and applied voltages equal the offline trace's, and metrics.json is the truth's.
"""

import json
from pathlib import Path
import subprocess

import numpy as np
import pytest
import yaml

from absmc_analysis.bag_reader import read_trace
from absmc_bringup import offline
from absmc_experiment.scenario import find_scenario, Scenario
from graph_helpers import subprocess_environment

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
SEED = 3
TRACE_FIELDS = ('position', 'velocity', 'current', 'measured_position', 'measured_velocity',
                'measured_current', 'command', 'applied_voltage', 'reference',
                'true_disturbance', 'estimated_disturbance', 'diagnostics')


@pytest.fixture(scope='module')
def realistic_run(tmp_path_factory):
    """(run directory, scenario file) of the graph run."""
    directory = tmp_path_factory.mktemp('realistic')
    with open(find_scenario('paper_sim'), encoding='utf-8') as stream:
        document = yaml.safe_load(stream)
    document['arm_sim']['ros__parameters']['duration'] = 2.0
    document['experiment']['ros__parameters']['evaluation_start'] = 1.0
    # The peak current above the shipped gains' start transient (25 A), so that the run
    # tracks; the drive's foldback still acts in it (applied voltage != command).
    document['realism'] = {'ros__parameters': {'arm_sim': {'drive.peak_current': [22.0]}}}
    scenario = directory / 'paper_sim_short.yaml'
    scenario.write_text(yaml.safe_dump(document))
    out = directory / 'run'
    result = subprocess.run(['bash', str(RUN), str(scenario), '--realism', 'realistic',
                             '--seed', str(SEED), '--out', str(out)], capture_output=True,
                            text=True, timeout=900, env=subprocess_environment())
    assert result.returncode == 0, result.stdout + result.stderr
    return out, scenario


def test_the_graph_equals_the_offline_runner_with_the_same_seed(realistic_run):
    out, scenario_path = realistic_run
    trace = read_trace(out / 'bag')
    scenario = Scenario.load(str(scenario_path), realism='realistic', seed=SEED)
    reference = offline.run(scenario)
    assert trace.time.size == reference.time.size == 2000
    for name in TRACE_FIELDS:
        assert np.array_equal(getattr(trace, name), getattr(reference, name),
                              equal_nan=True), name
    # the sensors and the drive did act
    assert not np.array_equal(trace.measured_position, trace.position)
    limited = ~np.isclose(trace.applied_voltage[:-1], trace.command[:-1], rtol=0, atol=1e-9)
    assert limited.any()
    metrics = json.loads((out / 'metrics.json').read_text())
    expected = offline.metrics_document(reference, scenario, 'offline')
    assert metrics['per_joint'] == expected['per_joint']
    assert metrics['realism'] == expected['realism']
    assert metrics['realism']['profile'] == 'realistic' and metrics['realism']['seed'] == SEED


def test_the_bag_holds_the_truth_of_every_sample(realistic_run):
    out, _ = realistic_run
    params = yaml.safe_load((out / 'params.yaml').read_text())
    topics = params['recorder']['ros__parameters']['topics']
    assert '/arm_sim/ground_truth/joint_states' in topics
    assert '/arm_sim/ground_truth/motor_states' in topics
    assert params['arm_sim']['ros__parameters']['seed'] == SEED
    info = yaml.safe_load((out / 'bag' / 'metadata.yaml').read_text())
    counts = {entry['topic_metadata']['name']: entry['message_count']
              for entry in info['rosbag2_bagfile_information']['topics_with_message_count']}
    assert counts['/arm_sim/ground_truth/joint_states'] == 2000
    assert counts['/arm_sim/ground_truth/motor_states'] == 2000
