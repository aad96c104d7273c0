"""The paper's dual-arm experiments through the node graph, full length, targets on the bags.

Every (scenario, controller) runs once (module-scoped cache) through
scripts/run_experiment.sh: lockstep, the container layout (the same four loop nodes and
topics in one process, the recorder in its own), recorded; metrics.json is computed from the
bag alone. Asserted on those metrics and bag traces, as the issue states them:

- exp1_circle: ABSMC + NDO end-effector RMS error <= 1 mm per arm and >= 10 times lower
  than PID + RC;
- exp2_disturbance: left peak error in the disturbance windows <= 5 mm, back under 1 mm
  within 0.5 s of every change, the right arm within 10 % of an undisturbed run, the NDO's
  estimate of the injected torque within 10 % RMS from 0.2 s after the step;
- exp3_box: every waypoint held within 2 mm by both arms.

And every recorded trajectory equals the offline runner's at every sample (1e-9 rad), so
what test_dual_arm_experiments.py checks on the offline runner's richer trace (the box weld,
world-frame wrist wrenches) holds for the graph's runs too. About 2.5 min on 2 cores.
"""

import json
from pathlib import Path
import subprocess

import numpy as np
import pytest

from absmc_analysis.bag_reader import read_trace
from absmc_bringup import offline
from absmc_common import graph
from absmc_experiment.scenario import Scenario
import dual_arm_targets as targets
from graph_helpers import subprocess_environment

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
ENVIRONMENT = subprocess_environment()
# exp2's right arm is compared with a run without disturbances: no inertia change, and the
# torque step at zero (a parameter file cannot hold an empty list).
UNDISTURBED = {graph.NODE_ARM_SIM: {
    'disturbances': ['left_joint_2 torque step value=0.0 start=4.0 end=6.0']}}


@pytest.fixture(scope='module')
def graph_runs(tmp_path_factory):
    """(scenario, controller, variant) -> (scenario, bag trace, metrics.json document)."""
    cache = {}
    folder = tmp_path_factory.mktemp('dual_arm_graph')

    def get(name, controller, variant=None):
        key = (name, controller, variant)
        if key not in cache:
            scenario = Scenario.load(name)
            if variant == 'undisturbed':
                scenario = scenario.with_overrides(UNDISTURBED)
            label = '_'.join(part for part in key if part)
            params = scenario.write_parameter_file(folder / f'{label}.yaml')
            out = folder / label
            result = subprocess.run(
                ['bash', str(RUN), str(params), '--controller', controller, '--layout',
                 'container', '--out', str(out)],
                capture_output=True, text=True, timeout=900, env=ENVIRONMENT)
            assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
            document = json.loads((out / 'metrics.json').read_text())
            cache[key] = (scenario, read_trace(out / 'bag'), document)
        return cache[key]
    return get


@pytest.mark.parametrize('name, controller, variant', [
    ('exp1_circle', 'absmc', None), ('exp1_circle', 'pid_rc', None),
    ('exp2_disturbance', 'absmc', None), ('exp2_disturbance', 'absmc', 'undisturbed'),
    ('exp3_box', 'absmc', None)])
def test_graph_run_equals_the_offline_runner(graph_runs, name, controller, variant):
    scenario, trace, document = graph_runs(name, controller, variant)
    reference = offline.run(scenario, controller)
    assert trace.time.size == reference.time.size >= round(scenario.duration / 1e-3)
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.command, reference.command, rtol=0, atol=1e-6)
    np.testing.assert_allclose(trace.ee_position, reference.ee_position, rtol=0, atol=1e-9)
    expected = offline.metrics_document(reference, scenario, 'offline')
    for side in ('left', 'right'):
        assert targets.arm(document, side)['ee_rms_error_m'] == pytest.approx(
            targets.arm(expected, side)['ee_rms_error_m'], rel=1e-6)


@pytest.mark.parametrize('side', ['left', 'right'])
def test_exp1_graph_absmc_within_1_mm_and_10_times_better_than_pid_rc(graph_runs, side):
    _, _, absmc = graph_runs('exp1_circle', 'absmc')
    _, _, pid_rc = graph_runs('exp1_circle', 'pid_rc')
    targets.assert_exp1_within_1_mm(absmc, side)
    targets.assert_exp1_10_times_better_than_pid_rc(absmc, pid_rc, side)


def test_exp2_graph_left_arm_peak_and_recovery(graph_runs):
    scenario, _, document = graph_runs('exp2_disturbance', 'absmc')
    targets.assert_exp2_left_peak_within_5_mm(document)
    targets.assert_exp2_left_recovers_within_half_a_second(scenario, document)


def test_exp2_graph_right_arm_unaffected_and_torque_estimated(graph_runs):
    scenario, disturbed, document = graph_runs('exp2_disturbance', 'absmc')
    _, undisturbed, baseline = graph_runs('exp2_disturbance', 'absmc', 'undisturbed')
    targets.assert_exp2_right_arm_within_10_percent(document, baseline)
    targets.assert_exp2_torque_estimated_within_10_percent(scenario, disturbed, undisturbed)


def test_exp3_graph_every_waypoint_held_within_2_mm(graph_runs):
    _, _, document = graph_runs('exp3_box', 'absmc')
    targets.assert_exp3_waypoints_within_2_mm(document)
