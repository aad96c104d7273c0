"""Fault suite, analysis side (issue 13, defects 1, 5, 9 and 11), reproduced as found.

A stray publisher puts commands the plant rejects on the command topic of a real graph run;
the plant of a real realtime run is killed with SIGKILL; bags are cut at every topic of
their last sample, cut in half and overwritten with random bytes; bag_metrics and report
get a real SIGINT while they read a bag.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
import yaml

from absmc_analysis.bag_reader import read_trace
from absmc_analysis.errors import AnalysisError
from absmc_bringup import offline
from absmc_common import graph
from absmc_experiment.scenario import Scenario
from absmc_ros.ros_messages import GRAPH_QOS
from graph_helpers import subprocess_environment

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
SCENARIO = ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios' / 'paper_sim.yaml'
sys.path.insert(0, str(ROOT / 'ros2_ws' / 'src' / 'absmc_analysis' / 'test'))
from synthetic_bags import sample_messages, synthetic_run, TOPICS, write_bag  # noqa: E402

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

ENVIRONMENT = subprocess_environment()
PER_SAMPLE = list(sample_messages(synthetic_run(2), 0))
PER_SAMPLE = [topic for topic in PER_SAMPLE if topic in TOPICS]


def _short_scenario(directory, duration):
    document = yaml.safe_load(SCENARIO.read_text())
    document['arm_sim']['ros__parameters']['duration'] = duration
    document['experiment']['ros__parameters']['evaluation_start'] = duration / 2
    path = Path(directory) / f'paper_sim_{duration:g}s.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


_RUNS = [0]


def _start_run(out, scenario, *arguments):
    # A DDS domain per run: a probe of an earlier run, or its transient-local history,
    # must not reach this one's recorder.
    _RUNS[0] += 1
    ENVIRONMENT['ROS_DOMAIN_ID'] = str(100 + (os.getpid() + 50 + 7 * _RUNS[0]) % 100)
    return subprocess.Popen(['bash', str(RUN), str(scenario), *arguments, '--out', str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=ENVIRONMENT)


class Probe:
    """A node in the last run's DDS domain: follows /clock, publishes on the command topic."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(ENVIRONMENT['ROS_DOMAIN_ID']))
        self.node = rclpy.create_node('stray_probe', context=self.context)
        self.clock_ns = 0
        self.node.create_subscription(Clock, graph.TOPIC_CLOCK, self._on_clock, GRAPH_QOS)
        self.publisher = self.node.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS,
                                                    GRAPH_QOS)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_clock(self, message):
        self.clock_ns = message.clock.sec * 1_000_000_000 + message.clock.nanosec

    def wait_for_clock(self, t_s, process, timeout=120.0):
        deadline = time.monotonic() + timeout
        while self.clock_ns < t_s * 1e9:
            assert process.poll() is None, 'the run ended before the probe saw the clock'
            assert time.monotonic() < deadline, f'no /clock past {t_s} s'
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture(scope='module')
def stray_run(tmp_path_factory):
    """A 5 s lockstep run into which a stray publisher sends three commands it rejects."""
    directory = tmp_path_factory.mktemp('stray')
    scenario = _short_scenario(directory, 5.0)
    out = directory / 'run'
    process = _start_run(out, scenario)
    probe = Probe()
    try:
        probe.wait_for_clock(1.0, process)
        # As found: a 0-element command; then one of the wrong length and a non-finite one.
        for data in ([], [1.0, 2.0, 3.0], [float('nan')]):
            probe.publisher.publish(Float64MultiArray(data=data))
        output, _ = process.communicate(timeout=600)
    finally:
        if process.poll() is None:
            process.kill()
        probe.close()
    return scenario, out, process.returncode, output


def test_stray_rejected_commands_do_not_poison_the_metrics(stray_run):
    scenario, out, code, output = stray_run
    # Before the fix bag_metrics failed: '... commands message N: 0 values, the earlier
    # messages have 1', and the run had no metrics.json.
    assert code == 0, output
    document = json.loads((out / 'metrics.json').read_text())
    assert document['commands_left_out'] == 3, document['bag_warnings']
    assert any('3 commands the plant rejected (wrong length / non-finite) were left out' in
               text for text in document['bag_warnings']), document['bag_warnings']
    freshness = document['command_freshness']
    assert freshness is not None and freshness['fresh'] == freshness['samples'], freshness
    # The evaluation is the ideal run's: sample for sample what the offline runner computes.
    trace = read_trace(out / 'bag')
    reference = offline.run(Scenario.load(str(scenario)))
    assert trace.time.size == reference.time.size
    np.testing.assert_allclose(trace.command, reference.command, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)


@pytest.mark.parametrize('at', [0, 25])
def test_a_rejected_command_in_a_bag_is_left_out_with_a_warning(tmp_path, at):
    # As found: a 0-element command among the controller's (first, or message 25), and a
    # non-finite one; the evaluation is the bag's without them.
    from rosbags.rosbag2 import StoragePlugin, Writer
    from synthetic_bags import labelled, STORE
    run = synthetic_run(50)
    clean = write_bag(tmp_path / 'clean', run)
    with Writer(tmp_path / 'bag', version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {topic: writer.add_connection(topic, msgtype, typestore=STORE)
                       for topic, msgtype in TOPICS.items()}
        for i in range(50):
            for topic, message in sample_messages(run, i).items():
                if topic not in connections:
                    continue
                if topic == graph.TOPIC_COMMANDS and i == at:
                    for stray in (labelled((), []), labelled((('joint', 2),), [np.nan, 1.0])):
                        writer.write(connections[topic], int(run['stamp_ns'][i]),
                                     STORE.serialize_cdr(stray, TOPICS[topic]))
                writer.write(connections[topic], int(run['stamp_ns'][i]),
                             STORE.serialize_cdr(message, TOPICS[topic]))
    # Before the fix: '... commands message 25: 0 values, the earlier messages have 2'.
    with pytest.warns(UserWarning, match='2 commands the plant rejected'):
        trace = read_trace(tmp_path / 'bag')
    expected = read_trace(clean)
    np.testing.assert_array_equal(trace.command, expected.command)
    np.testing.assert_array_equal(trace.command, run['command'])


def _interrupt_while_reading(command, bag_file, timeout=60.0):
    """Start command, SIGINT it once it holds the bag file open; (code, stderr)."""
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=dict(os.environ))
    deadline = time.monotonic() + timeout
    target = str(Path(bag_file).resolve())
    try:
        while process.poll() is None and time.monotonic() < deadline:
            try:
                links = [os.readlink(f'/proc/{process.pid}/fd/{fd}')
                         for fd in os.listdir(f'/proc/{process.pid}/fd')]
            except OSError:
                links = []
            if target in links:
                process.send_signal(signal.SIGINT)
                break
            time.sleep(0.002)
        _, err = process.communicate(timeout=timeout)
    finally:
        if process.poll() is None:
            process.kill()
    return process.returncode, err


@pytest.mark.parametrize('tool', ['bag_metrics', 'report'])
def test_ctrl_c_while_reading_is_one_line_and_exit_130(stray_run, tool, tmp_path):
    _, out, code, output = stray_run
    assert code == 0, output
    bag_file = next((out / 'bag').glob('*.mcap'))
    command = [sys.executable, '-m', f'absmc_analysis.{tool}', str(out / 'bag')]
    if tool == 'report':
        command += ['--out', str(tmp_path / 'report')]
    code, err = _interrupt_while_reading(command, bag_file)
    assert 'Traceback' not in err and 'KeyboardInterrupt' not in err, err
    assert code == 130, err
    assert err.strip() == f'{tool}: interrupted', err


def _cut_bag(source, target, fraction):
    """A copy of a bag directory whose storage file keeps the first fraction of its bytes."""
    target.mkdir()
    for path in source.iterdir():
        data = path.read_bytes()
        if path.suffix == '.mcap':
            data = data[:int(len(data) * fraction)]
        (target / path.name).write_bytes(data)
    return target


def test_cut_bag_error_carries_the_truncation_warning(stray_run, tmp_path):
    _, out, code, output = stray_run
    assert code == 0, output
    cut = _cut_bag(out / 'bag', tmp_path / 'cut', 0.5)
    result = subprocess.run([sys.executable, '-m', 'absmc_analysis.bag_metrics', str(cut),
                             '--evaluation-start', '4.5'], capture_output=True, text=True)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and 'evaluation window' in lines[0], result.stderr
    # Before the fix only the window error was printed; the cause is the cut.
    assert 'is truncated or corrupt' in lines[0], lines[0]


# --- defect 5: a run cut at its end ------------------------------------------------------
@pytest.mark.parametrize('alignment', ['order', 'time'])
@pytest.mark.parametrize('cut_at', PER_SAMPLE)
def test_a_bag_cut_at_any_topic_of_its_last_sample_is_trimmed(tmp_path, cut_at, alignment):
    run = synthetic_run(60)
    # The recording stops inside the last sample: cut_at and the topics after it lack it.
    later = PER_SAMPLE[PER_SAMPLE.index(cut_at):]
    path = write_bag(tmp_path / 'bag', run, counts={topic: 59 for topic in later})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        trace = read_trace(path, alignment=alignment)
    texts = [str(warning.message) for warning in caught]
    joints = 59 if cut_at in ('/clock', '/joint_states') else 60
    # By order every topic is cut to the shortest; by time only /joint_states and
    # /motor_states (both the plant's, with every sample) must agree.
    expected = 59 if alignment == 'order' or joints == 59 or cut_at == '/motor_states' else 60
    assert trace.time.size == expected
    if expected < joints:
        assert any(f'cut to {expected} samples' in text for text in texts), texts
    np.testing.assert_array_equal(trace.position, run['position'][:expected])
    np.testing.assert_array_equal(trace.current, run['motor'][:expected, 0])
    np.testing.assert_array_equal(trace.command[:-1], run['command'][:expected - 1])


def test_motor_states_lost_mid_run_stay_an_error(tmp_path):
    run = synthetic_run(60)
    path = write_bag(tmp_path / 'bag', run, skip=('/motor_states', 20))
    with pytest.raises(AnalysisError, match='lost messages mid-run'):
        read_trace(path, alignment='time')


def test_report_of_a_realtime_bag_cut_between_joint_and_motor_states(tmp_path):
    # As found after kill -9 of the plant: /motor_states one short of /joint_states in a
    # realtime bag ('... so the bag lost messages' before the fix).
    run = synthetic_run(400)
    path = write_bag(tmp_path / 'bag', run, counts={'/motor_states': 399, '/reference': 350})
    result = subprocess.run([sys.executable, '-m', 'absmc_analysis.report', str(path), '--out',
                             str(tmp_path / 'r'), '--evaluation-start', '0.1'],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert 'run cut to 399 samples, the last complete one' in result.stderr, result.stderr


def test_kill_9_of_the_plant_leaves_a_bag_that_report_reads(tmp_path):
    # Lockstep: a realtime run on a loaded machine may lose messages mid-run (refused,
    # rightly); the realtime alignment of a cut is tested on synthetic bags above.
    scenario = _short_scenario(tmp_path, 8.0)
    out = tmp_path / 'run'
    process = _start_run(out, scenario)
    probe = Probe()
    try:
        probe.wait_for_clock(2.0, process)
        plant = subprocess.run(['pgrep', '-f', f'lib/arm_sim/arm_sim_node .*{out}/params.yaml'],
                               capture_output=True, text=True).stdout.split()
        assert len(plant) == 1, plant
        os.kill(int(plant[0]), signal.SIGKILL)
        output, _ = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
        probe.close()
    assert process.returncode != 0, output        # the plant's death fails the run
    result = subprocess.run([sys.executable, '-m', 'absmc_analysis.report', str(out / 'bag'),
                             '--out', str(tmp_path / 'r'), '--evaluation-start', '0.5'],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert 'lost messages' not in result.stderr, result.stderr
    document = json.loads((tmp_path / 'r' / 'metrics.json').read_text())
    assert document['window'][1] > 1.5
    # Killed mid-sample, the bag's topics may end one sample apart: trimmed, with a warning.
    counts = {topic: entry for topic, entry in _counts(out / 'bag').items()
              if topic in PER_SAMPLE[1:]}
    if len(set(counts.values())) > 1:
        assert 'cut to' in result.stderr, (counts, result.stderr)


def _counts(bag):
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {entry['topic_metadata']['name']: entry['message_count']
            for entry in info['topics_with_message_count']}


# --- defect 9: the player on damaged bags --------------------------------------------------
def _play(bag):
    return subprocess.run([sys.executable, '-m', 'absmc_bringup.player_node', str(bag),
                           '--as-fast-as-possible'], capture_output=True, text=True,
                          timeout=300, env=dict(os.environ))


def _published(stdout):
    words = stdout.split('published ')[1].split()
    return int(words[0])


def test_player_on_a_cut_bag_warns_with_counts(stray_run, tmp_path):
    _, out, code, output = stray_run
    assert code == 0, output
    cut = _cut_bag(out / 'bag', tmp_path / 'cut', 0.4)
    total = sum(entry['message_count'] for entry in yaml.safe_load(
        (cut / 'metadata.yaml').read_text())['rosbag2_bagfile_information'][
            'topics_with_message_count'])
    result = _play(cut)
    assert result.returncode == 0, result.stderr
    played = _published(result.stdout)
    assert 0 < played < total
    assert ('truncated or corrupt' in result.stderr and f'played the {played} messages of '
            f'the {total} that metadata.yaml lists' in result.stderr), result.stderr


def test_player_on_random_bytes(stray_run, tmp_path):
    _, out, code, output = stray_run
    assert code == 0, output
    rng = np.random.default_rng(9)
    # Random bytes over the second half of the storage file: play the first half, warn.
    damaged = _cut_bag(out / 'bag', tmp_path / 'damaged', 1.0)
    mcap = next(damaged.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    half = len(data) // 2
    data[half:] = rng.integers(0, 256, len(data) - half, dtype=np.uint8).tobytes()
    mcap.write_bytes(bytes(data))
    result = _play(damaged)
    assert result.returncode == 0, result.stderr
    assert 'warning:' in result.stderr and 'truncated or corrupt' in result.stderr, \
        result.stderr
    # Random bytes from the first record on: nothing can be read, an error.
    data[8:] = rng.integers(0, 256, len(data) - 8, dtype=np.uint8).tobytes()
    mcap.write_bytes(bytes(data))
    result = _play(damaged)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count('\n') == 1 and 'player: error:' in result.stderr, result.stderr
