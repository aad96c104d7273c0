"""The node graph as separate processes, started by scripts/run_experiment.sh with ros2 run.

What the bag holds is checked against the graph's contract (counts, stamps, schemas) and
against the offline runner, sample by sample; Ctrl-C and a crashing node stop the whole
graph, leave no process behind and keep the bag readable.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import time

import numpy as np
import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from rosgraph_msgs.msg import Clock
import yaml

from absmc_analysis.bag_reader import read_trace
from absmc_bringup import offline
from absmc_common.cdr import ClockDecoder
from absmc_controller.controllers import CONTROLLER_TYPES
from absmc_experiment.scenario import Scenario
from absmc_ros.ros_messages import GRAPH_QOS
from graph_helpers import subprocess_environment

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out), except for
# the smoke test: one short paper_sim run through the graph.
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
PER_SAMPLE_TOPICS = ('/clock', '/joint_states', '/motor_states', '/disturbances/true',
                     '/disturbances/estimate', '/reference',
                     '/motor_voltage_controller/commands',
                     '/motor_voltage_controller/diagnostics')

ENVIRONMENT = subprocess_environment()


def _run(out, *arguments, timeout=600):
    return subprocess.run(['bash', str(RUN), *arguments, '--out', str(out)],
                          capture_output=True, text=True, timeout=timeout,
                          env=ENVIRONMENT)


def _graph_processes(out):
    """Processes still running with this run's parameter file: 'PID command line' each."""
    result = subprocess.run(['pgrep', '-af', str(out / 'params.yaml')], capture_output=True,
                            text=True)
    return result.stdout.splitlines()


def _logs(out):
    """The nodes' logs, for a failure message."""
    return '\n'.join(f'--- {path.name}\n{path.read_text()[-3000:]}'
                     for path in sorted((out / 'logs').glob('*.log')))


def _short_scenario(tmp_path, duration):
    document = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios'
                               / 'paper_sim.yaml').read_text())
    document['arm_sim']['ros__parameters']['duration'] = duration
    document['experiment']['ros__parameters']['evaluation_start'] = duration / 2
    path = tmp_path / 'paper_sim_short.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


@pytest.mark.smoke
def test_a_short_run_through_the_graph_records_every_sample_and_equals_offline(tmp_path):
    # the quick tier's one graph run: 2 s of paper_sim, every node a process, recorded
    scenario = _short_scenario(tmp_path, 2.0)
    out = tmp_path / 'short'
    result = _run(out, str(scenario))
    assert result.returncode == 0, result.stdout + result.stderr + _logs(out)
    info = yaml.safe_load((out / 'bag' / 'metadata.yaml').read_text())
    counts = {entry['topic_metadata']['name']: entry['message_count']
              for entry in info['rosbag2_bagfile_information']['topics_with_message_count']}
    assert all(counts.get(topic) == 2000 for topic in PER_SAMPLE_TOPICS), counts
    trace = read_trace(out / 'bag')
    reference = offline.run(Scenario.load(str(scenario)))
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.command, reference.command, rtol=0, atol=1e-9)
    assert json.loads((out / 'metrics.json').read_text())['source'] == 'bag'
    # The plant waited for the readers' acknowledgements every 25 samples from sample 100
    # on, and none of the waits timed out (they did at sample 24, 2026-12-17, in every run
    # of this layout: no heartbeat before a writer's history is full).
    plant_log = (out / 'logs' / 'arm_sim.log').read_text()
    assert 'did not acknowledge' not in plant_log, plant_log
    assert '; 76 waits for the readers to acknowledge' in plant_log, plant_log


@pytest.fixture(scope='module')
def paper_sim_run(tmp_path_factory):
    out = tmp_path_factory.mktemp('graph') / 'paper_sim'
    result = _run(out, 'paper_sim')
    assert result.returncode == 0, result.stdout + result.stderr
    return out


def test_bag_holds_every_sample_once_with_1_ms_stamps(paper_sim_run):
    info = yaml.safe_load((paper_sim_run / 'bag' / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    counts = {entry['topic_metadata']['name']: entry['message_count']
              for entry in info['topics_with_message_count']}
    for topic in PER_SAMPLE_TOPICS:
        assert counts.get(topic) == 20000, (topic, counts.get(topic))
    trace = read_trace(paper_sim_run / 'bag')
    steps = np.diff(np.round(trace.time * 1e9).astype(np.int64))
    assert np.all(steps == 1_000_000)


def test_metrics_from_the_bag_meet_the_paper_sim_targets(paper_sim_run):
    metrics = json.loads((paper_sim_run / 'metrics.json').read_text())
    assert metrics['source'] == 'bag'
    joint = metrics['per_joint']['joint_1']
    assert joint['max_error'] <= 5e-4
    assert joint['ndo_rel_rms_d3'] <= 0.05
    # lockstep: every applied command was computed from the sample before (exact check)
    freshness = metrics['command_freshness']
    assert freshness['samples'] == 19999 and freshness['fresh'] == 19999, freshness


def test_recorded_run_equals_the_offline_runner(paper_sim_run):
    trace = read_trace(paper_sim_run / 'bag')
    reference = offline.run(Scenario.load('paper_sim'))
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.command, reference.command, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.estimated_disturbance, reference.estimated_disturbance,
                               rtol=0, atol=1e-9)


def _close(value, expected, rtol):
    """Equal, numbers to a relative rtol (nested dicts and lists)."""
    if isinstance(expected, dict):
        return (isinstance(value, dict) and set(value) == set(expected)
                and all(_close(value[k], v, rtol) for k, v in expected.items()))
    if isinstance(expected, list):
        return (isinstance(value, list) and len(value) == len(expected)
                and all(_close(a, b, rtol) for a, b in zip(value, expected)))
    if isinstance(expected, float) and isinstance(value, (int, float)):
        return value == pytest.approx(expected, rel=rtol, abs=1e-12, nan_ok=True)
    return value == expected


def _documents_agree(document, reference, rtol):
    """Every entry of the reference document but its source, in document, equal to rtol."""
    for key, value in reference.items():
        if key != 'source':
            assert key in document, key
            assert _close(document[key], value, rtol), (key, document[key], value)


def test_one_metrics_document_from_offline_the_bag_and_the_report(paper_sim_run, tmp_path):
    # issue 10: the offline runner, bag_metrics and report share one document builder
    scenario = Scenario.load('paper_sim')
    offline_out = tmp_path / 'offline'
    offline.write_results(offline.run(scenario), scenario, offline_out)
    offline_document = json.loads((offline_out / 'metrics.json').read_text())
    bag_document = json.loads((paper_sim_run / 'metrics.json').read_text())
    _documents_agree(bag_document, offline_document, rtol=1e-6)   # lockstep = offline
    for run, expected, source in ((paper_sim_run, bag_document, 'bag'),
                                  (offline_out, offline_document, 'trace')):
        result = subprocess.run(['ros2', 'run', 'absmc_analysis', 'report', str(run),
                                 '--out', str(tmp_path / f'report_{source}'), '--jobs', '1'],
                                capture_output=True, text=True, timeout=600, env=ENVIRONMENT)
        assert result.returncode == 0, result.stderr
        document = json.loads((tmp_path / f'report_{source}' / 'metrics.json').read_text())
        assert document['source'] == source and set(document) == set(expected)
        _documents_agree(document, expected, rtol=0)


@pytest.mark.parametrize('controller', [c for c in CONTROLLER_TYPES if c != 'absmc'])
def test_every_controller_in_the_container_layout_equals_offline(tmp_path, controller):
    scenario = _short_scenario(tmp_path, 5.0)
    out = tmp_path / controller
    result = _run(out, str(scenario), '--controller', controller, '--layout', 'container')
    assert result.returncode == 0, result.stdout + result.stderr
    trace = read_trace(out / 'bag')
    loaded = Scenario.load(str(scenario))
    reference = offline.run(loaded, controller)
    assert trace.time.size == 5000
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.command, reference.command, rtol=0, atol=1e-9)
    freshness = json.loads((out / 'metrics.json').read_text())['command_freshness']
    assert freshness['fresh'] == freshness['samples'] == 4999, freshness


def _wait_for_samples(samples=200, timeout=120.0):
    """Wait until the graph has published sample ``samples`` (its /clock, in its domain).

    A condition, not a delay: on a slow machine five processes can take seconds to match
    each other after the plant starts.
    """
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(ENVIRONMENT['ROS_DOMAIN_ID']))
    node = rclpy.create_node('test_graph_progress', context=context)
    decoder, latest = ClockDecoder(), [-1]

    def on_clock(raw):
        latest[0] = max(latest[0], decoder.decode(raw))
    try:
        node.create_subscription(Clock, '/clock', on_clock, GRAPH_QOS, raw=True)
        executor = EventsExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + timeout
        while latest[0] < samples * 1_000_000 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        return latest[0] >= samples * 1_000_000
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _disturbed_run(out, disturb, layout='processes', wait=None, **environment):
    """Start paper_sim, wait until ``wait()`` (default: sample 200), call ``disturb(process)``.

    Returns the script's exit code and stderr.
    """
    process = subprocess.Popen(['bash', str(RUN), 'paper_sim', '--layout', layout, '--out',
                                str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**ENVIRONMENT, **environment})
    try:
        assert (wait or _wait_for_samples)(), 'the run did not reach sample 200'
        disturb(process)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    return process.returncode, err


def _node_process(out, executable):
    """The PID of one node of the run in ``out``, e.g. 'lib/ndo_observer/ndo_node'."""
    found = subprocess.run(['pgrep', '-f', f'{executable} .*{out / "params.yaml"}'],
                           capture_output=True, text=True).stdout.split()
    assert len(found) == 1, (executable, found)
    return int(found[0])


def _interrupt(process):
    process.send_signal(signal.SIGINT)


@pytest.mark.parametrize('layout', ['processes', 'container'])
def test_ctrl_c_stops_the_graph_and_keeps_the_bag(tmp_path, layout):
    out = tmp_path / 'interrupted'
    code, err = _disturbed_run(out, _interrupt, layout)
    assert code == 130, err
    assert 'interrupted' in err
    assert _graph_processes(out) == [], err + _logs(out)
    assert 'did not stop' not in err, err + _logs(out)
    trace = read_trace(out / 'bag')
    assert 100 < trace.time.size < 20000


@pytest.mark.parametrize('layout', ['processes', 'container'])
def test_ctrl_c_during_start_up_stops_every_node(tmp_path, layout):
    out = tmp_path / 'starting'

    def starting(deadline=time.monotonic() + 120):
        # arm_sim's log is opened as it is started, the last of the nodes: the processes
        # are starting and none has set its signal handlers yet
        while not (out / 'logs' / 'arm_sim.log').exists():
            if time.monotonic() > deadline:
                return False
            time.sleep(0.005)
        return True
    code, err = _disturbed_run(out, _interrupt, layout, wait=starting)
    assert code == 130, err
    assert 'did not stop' not in err, err + _logs(out)
    assert _graph_processes(out) == [], err + _logs(out)


def test_realtime_container_run_accounts_for_every_command(tmp_path):
    scenario = _short_scenario(tmp_path, 3.0)
    out = tmp_path / 'realtime'
    result = _run(out, str(scenario), '--mode', 'realtime', '--layout', 'container')
    assert result.returncode == 0, result.stdout + result.stderr
    log = (out / 'logs' / 'arm_sim.log').read_text()
    assert 'loop statistics: samples 3000' in log and 'command_in_time_ratio' in log
    freshness = json.loads((out / 'metrics.json').read_text())['command_freshness']
    # every applied voltage is a recorded command (or the watchdog's 0 V before the first),
    # and the exact check finds the commands computed from the sample before
    assert freshness['samples'] == 2999 and freshness['unmatched'] <= 50, freshness
    assert freshness['fresh'] > 0, freshness


def test_a_crashing_node_stops_the_graph_with_the_reason(tmp_path):
    out = tmp_path / 'crashed'
    code, err = _disturbed_run(out, lambda process: os.kill(
        _node_process(out, 'lib/ndo_observer/ndo_node'), signal.SIGKILL))
    assert code == 1, err
    assert 'ndo_observer exited early' in err
    assert _graph_processes(out) == [], err + _logs(out)
    assert read_trace(out / 'bag').time.size > 100


def test_a_plant_stopped_from_outside_is_not_taken_for_a_finished_run(tmp_path):
    out = tmp_path / 'terminated'
    # a clean stop (exit code 0), as a system shutdown would send it
    code, err = _disturbed_run(out, lambda process: os.kill(
        _node_process(out, 'lib/arm_sim/arm_sim_node'), signal.SIGTERM))
    assert code == 1, err
    assert 'arm_sim stopped before the end of the run' in err, err
    assert not (out / 'metrics.json').exists()
    assert _graph_processes(out) == [], err + _logs(out)
    assert 100 < read_trace(out / 'bag').time.size < 20000


def test_a_node_that_ignores_ctrl_c_is_killed_with_ros2_run_above_it(tmp_path):
    out = tmp_path / 'frozen'

    def freeze_observer_then_interrupt(process):
        # a stopped process handles no signal until SIGCONT (or SIGKILL)
        os.kill(_node_process(out, 'lib/ndo_observer/ndo_node'), signal.SIGSTOP)
        process.send_signal(signal.SIGINT)
    code, err = _disturbed_run(out, freeze_observer_then_interrupt,
                               RUN_EXPERIMENT_STOP_TIMEOUT='2')
    assert code == 130, err
    assert 'ndo_observer did not stop within 2 s of SIGINT; killing it' in err, err
    # ros2 run and the node under it: none is left behind
    assert _graph_processes(out) == [], err + _logs(out)
    # the others stopped on SIGINT: the recorder closed a readable bag
    assert 'did not stop' not in err.replace('ndo_observer did not stop', ''), err
    assert read_trace(out / 'bag').time.size > 100


def test_dual_arm_circle_through_the_graph_equals_offline(tmp_path):
    document = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios'
                               / 'exp1_circle.yaml').read_text())
    document['arm_sim']['ros__parameters']['duration'] = 3.0
    scenario = tmp_path / 'exp1_circle_short.yaml'
    scenario.write_text(yaml.safe_dump(document))
    out = tmp_path / 'circle'
    result = _run(out, str(scenario), '--layout', 'container')
    assert result.returncode == 0, result.stdout + result.stderr
    trace = read_trace(out / 'bag')
    reference = offline.run(Scenario.load(str(scenario)))
    assert trace.ee_position is not None and trace.ee_reference is not None
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.ee_position, reference.ee_position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.ee_reference, reference.ee_reference, rtol=0, atol=1e-12)
    metrics = json.loads((out / 'metrics.json').read_text())
    offline_metrics = offline.metrics_document(reference, Scenario.load(str(scenario)), 'x')
    for side in ('left', 'right'):
        assert metrics['per_arm'][side]['ee_rms_error_m'] == pytest.approx(
            offline_metrics['per_arm'][side]['ee_rms_error_m'], rel=1e-6)
