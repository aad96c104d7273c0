"""The fallback `ros2` introspection verbs against a running lockstep graph.

The graph (paper_sim, lengthened so that it outlives the tests, stopped by Ctrl-C at the end)
is started by scripts/run_experiment.sh in a DDS domain of its own; every verb runs as a user
types it, as a subprocess of the fallback script.
"""

from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from rosgraph_msgs.msg import Clock
import yaml

from absmc_common.cdr import ClockDecoder
from absmc_ros.ros_messages import GRAPH_QOS
from graph_helpers import subprocess_environment

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
FALLBACK = ROOT / 'scripts' / 'ros2cli_fallback' / 'ros2'
ENVIRONMENT = subprocess_environment()
GRAPH_TOPICS = {
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/motor_states': 'std_msgs/msg/Float64MultiArray',
    '/disturbances/true': 'std_msgs/msg/Float64MultiArray',
    '/disturbances/estimate': 'std_msgs/msg/Float64MultiArray',
    '/reference': 'std_msgs/msg/Float64MultiArray',
    '/motor_voltage_controller/commands': 'std_msgs/msg/Float64MultiArray',
    '/motor_voltage_controller/diagnostics': 'std_msgs/msg/Float64MultiArray',
}
NODES = ['/absmc_controller', '/arm_sim', '/ndo_observer', '/trajectory_gen']
PERIOD_NS = 1_000_000


def ros2(*args, timeout=60):
    return subprocess.run([sys.executable, str(FALLBACK), *args], env=ENVIRONMENT,
                          capture_output=True, text=True, timeout=timeout)


class ClockLog:
    """The plant's sample counter as this process sees it: (receive ns, sample) pairs."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(ENVIRONMENT['ROS_DOMAIN_ID']))
        self.node = rclpy.create_node('_test_introspection_clock', context=self.context)
        decoder = ClockDecoder()
        self.receipts = []

        def on_clock(raw):
            self.receipts.append((time.monotonic_ns(), decoder.decode(raw) // PERIOD_NS))
        self.node.create_subscription(Clock, '/clock', on_clock, GRAPH_QOS, raw=True)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.05)

    def latest(self):
        return self.receipts[-1][1] if self.receipts else -1

    def sample_at(self, t_ns):
        """The newest sample received at or before ``t_ns`` (monotonic ns)."""
        times = np.array([r[0] for r in self.receipts])
        index = np.searchsorted(times, t_ns, side='right') - 1
        assert index >= 0, 'no sample received that early'
        return self.receipts[index][1]

    def close(self):
        self._stop = True
        self.thread.join(timeout=10)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    """A running lockstep paper_sim graph and this process's log of its samples."""
    tmp = tmp_path_factory.mktemp('introspection')
    document = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios'
                               / 'paper_sim.yaml').read_text())
    document['arm_sim']['ros__parameters']['duration'] = 3600.0
    scenario = tmp / 'paper_sim_long.yaml'
    scenario.write_text(yaml.safe_dump(document))
    process = subprocess.Popen(['bash', str(RUN), str(scenario), '--no-record', '--out',
                                str(tmp / 'run')], env=ENVIRONMENT,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    clock = ClockLog()
    try:
        deadline = time.monotonic() + 120
        while clock.latest() < 500:
            assert process.poll() is None, process.communicate()
            assert time.monotonic() < deadline, 'the graph did not reach sample 500'
            time.sleep(0.05)
        clock.out = tmp / 'run'
        yield clock
    finally:
        clock.close()
        process.send_signal(signal.SIGINT)
        try:
            process.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            process.kill()
            process.communicate()


def test_topic_list_with_types(graph):
    result = ros2('topic', 'list', '-t')
    assert result.returncode == 0, result.stderr
    listed = {}
    for line in result.stdout.splitlines():
        name, types = line.split(' ', 1)
        listed[name] = types
    for topic, msgtype in GRAPH_TOPICS.items():
        assert listed.get(topic) == f'[{msgtype}]', (topic, result.stdout)
    names = ros2('topic', 'list').stdout.splitlines()
    assert names == sorted(listed) and '/rosout' in names


def test_topic_info(graph):
    result = ros2('topic', 'info', '/joint_states')
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[:2] == ['Type: sensor_msgs/msg/JointState', 'Publisher count: 1']
    assert lines[2].startswith('Subscription count: ') and int(lines[2].split(': ')[1]) >= 1
    verbose = ros2('topic', 'info', '/clock', '-v')
    assert 'Node name: arm_sim\nNode namespace: /\nTopic type: rosgraph_msgs/msg/Clock' \
        in verbose.stdout
    assert '  Durability: TRANSIENT_LOCAL' in verbose.stdout
    missing = ros2('topic', 'info', '/no_such_topic')
    assert missing.returncode == 1 and missing.stderr == "Unknown topic '/no_such_topic'\n"


def test_echo_once_decodes_a_joint_state(graph):
    result = ros2('topic', 'echo', '/joint_states', '--once')
    assert result.returncode == 0, result.stderr
    assert result.stdout.endswith('---\n') and result.stdout.count('---\n') == 1
    message = yaml.safe_load(result.stdout[:-len('---\n')])
    assert message['name'] == ['joint_1']
    assert len(message['position']) == len(message['velocity']) == 1
    assert isinstance(message['position'][0], float)
    stamp_ns = message['header']['stamp']['sec'] * 10**9 + message['header']['stamp']['nanosec']
    assert stamp_ns % PERIOD_NS == 0 and stamp_ns >= 0
    field = ros2('topic', 'echo', '/joint_states', '--once', '--field', 'header.stamp')
    stamp = yaml.safe_load(field.stdout[:-len('---\n')])
    assert set(stamp) == {'sec', 'nanosec'}
    bad = ros2('topic', 'echo', '/joint_states', '--once', '--field', 'header.nope')
    assert bad.returncode == 1 and bad.stderr.startswith("Invalid field 'header.nope'")


def test_hz_matches_the_plant_rate_within_2_percent(graph):
    # Both rates come from receipt times taken in Python callbacks, each end of a span late
    # by a scheduling delay (tens of ms on a loaded 2-core machine): over 5000 samples (15 s
    # at 340 Hz) that is well under the 2 %; over 1000 it was not (2026-12-17: 359.9 Hz
    # against 343.0 once, while the plant's rate moved between 312 and 360 Hz).
    window = 5000
    process = subprocess.Popen(
        [sys.executable, str(FALLBACK), 'topic', 'hz', '/joint_states', '--window',
         str(window)], env=ENVIRONMENT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, bufsize=1)
    reports = []
    try:
        deadline = time.monotonic() + 240
        while len(reports) < 3:
            assert time.monotonic() < deadline, reports
            rate_line = process.stdout.readline()
            assert rate_line, process.stderr.read()
            stats = process.stdout.readline()
            read_ns = time.monotonic_ns()
            assert rate_line.startswith('average rate: '), rate_line
            assert stats.startswith('\tmin: ') and ' std dev: ' in stats, stats
            count = int(stats.rsplit('window: ', 1)[1])
            if count == window:
                reports.append((float(rate_line.split(': ')[1]), read_ns))
    finally:
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=30)
    for rate, read_ns in reports:
        # The plant's own rate over the span the report covers: samples stepped per second.
        span_ns = int(window / rate * 1e9)
        stepped = graph.sample_at(read_ns) - graph.sample_at(read_ns - span_ns)
        plant_rate = stepped / (span_ns * 1e-9)
        assert abs(rate - plant_rate) <= 0.02 * plant_rate, (rate, plant_rate, reports)


def test_node_list_and_info(graph):
    result = ros2('node', 'list')
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == NODES
    assert ros2('node', 'list', '-c').stdout == '4\n'
    # hidden nodes (a leading underscore: this test's own) only with --all
    assert '/_test_introspection_clock' in ros2('node', 'list', '--all').stdout.splitlines()
    info = ros2('node', 'info', '/arm_sim')
    assert info.returncode == 0, info.stderr
    lines = info.stdout.splitlines()
    assert lines[0] == '/arm_sim' and lines[1] == '  Subscribers:'
    assert '    /motor_voltage_controller/commands: std_msgs/msg/Float64MultiArray' in lines
    publishers = lines.index('  Publishers:')
    assert '    /joint_states: sensor_msgs/msg/JointState' in lines[publishers:]
    assert '    /arm_sim/get_parameters: rcl_interfaces/srv/GetParameters' in lines
    assert lines[-4:] == ['  Action Servers:', '', '  Action Clients:', '']
    missing = ros2('node', 'info', '/nobody')
    assert missing.returncode == 1 and missing.stderr == "Unable to find node '/nobody'\n"


def test_param_verbs_on_the_running_graph(graph):
    listed = ros2('param', 'list', '/arm_sim')
    assert listed.returncode == 0, listed.stderr
    assert '  sample_period' in listed.stdout.splitlines()
    got = ros2('param', 'get', '/arm_sim', 'sample_period')
    assert got.stdout == 'Double value is: 0.001\n', got.stderr
    assert ros2('param', 'get', '/arm_sim', 'joint_names').stdout == \
        "String values are: ['joint_1']\n"
    described = ros2('param', 'describe', '/arm_sim', 'sample_period')
    assert described.stdout.splitlines() == [
        'Parameter name: sample_period', '  Type: double',
        '  Description: control and simulation sample period Ts [s], range [1e-06, 1.0]',
        '  Constraints:', '    Read only: true', '    Min value: 1e-06', '    Max value: 1.0']
    refused = ros2('param', 'set', '/arm_sim', 'sample_period', '0.002')
    assert refused.stderr == 'Setting parameter failed: Trying to set a read-only parameter:' \
        ' sample_period.\n'
    assert ros2('param', 'get', '/arm_sim', 'sample_period').stdout == \
        'Double value is: 0.001\n'
    dumped = yaml.safe_load(ros2('param', 'dump', '/arm_sim').stdout)
    assert dumped['/arm_sim']['ros__parameters']['sample_period'] == 0.001
    assert ros2('param', 'get', '/nobody', 'x').stderr == 'Node not found\n'


def test_param_set_of_a_gain_on_the_running_controller(graph):
    # Last of the graph's tests: the gain changes the run from here on.
    node = '/absmc_controller'
    before = ros2('param', 'get', node, 'absmc.k1').stdout
    assert before.startswith("Double values are: array('d', [")
    described = ros2('param', 'describe', node, 'absmc.k1').stdout.splitlines()
    assert '    Read only: true' not in described and '  Type: double array' in described
    # refused with the parameter file's own messages, and the value kept
    for value, reason in (('[-1.0]', 'absmc_controller: absmc.k1 = [-1.0] is out of range '
                                     '[0.0, inf] 1/s'),
                          ('[1.0, 2.0]', 'absmc.k1: expected 1 value (one per joint), got 2')):
        refused = ros2('param', 'set', node, 'absmc.k1', value)
        assert refused.stderr == f'Setting parameter failed: {reason}\n', refused.stderr
        assert ros2('param', 'get', node, 'absmc.k1').stdout == before
    refused = ros2('param', 'set', node, 'smc_sign.k1', '[5.0]')
    assert 'not a gain of the running controller absmc' in refused.stderr
    # structural: fixed at start (absmc.mu2 and the other gains are settable)
    read_only = ros2('param', 'set', node, 'absmc.filter_order', '2')
    assert read_only.stderr == ('Setting parameter failed: Trying to set a read-only '
                                'parameter: absmc.filter_order.\n')
    accepted = ros2('param', 'set', node, 'absmc.k1', '[42.5]')
    assert accepted.stdout == 'Set parameter successful\n', accepted.stderr
    assert ros2('param', 'get', node, 'absmc.k1').stdout == \
        "Double values are: array('d', [42.5])\n"
    log = graph.out / 'logs' / 'absmc_controller.log'
    deadline = time.monotonic() + 30
    while 'absmc.k1 = [42.5] from sample ' not in log.read_text():
        assert time.monotonic() < deadline, log.read_text()[-2000:]
        time.sleep(0.1)
    line = [li for li in log.read_text().splitlines() if 'absmc.k1 = [42.5]' in li][0]
    assert int(line.split('from sample ')[1].split()[0]) > 500


@pytest.fixture
def settable_node():
    """A node of this test with one settable, range-checked parameter, spun in a thread."""
    from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(ENVIRONMENT['ROS_DOMAIN_ID']))
    node = rclpy.create_node('test_settable', context=context)
    node.declare_parameter('gain', 1.0, ParameterDescriptor(
        description='a gain', floating_point_range=[
            FloatingPointRange(from_value=0.0, to_value=10.0)]))
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    yield node
    stop.set()
    thread.join(timeout=10)
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def test_param_set_get_describe_round_trip(settable_node):
    result = ros2('param', 'set', '/test_settable', 'gain', '2.5')
    assert result.stdout == 'Set parameter successful\n', result.stderr
    assert ros2('param', 'get', '/test_settable', 'gain').stdout == 'Double value is: 2.5\n'
    assert settable_node.get_parameter('gain').value == 2.5
    refused = ros2('param', 'set', '/test_settable', 'gain', '20.0')
    assert refused.stderr.startswith('Setting parameter failed: ')
    assert 'range' in refused.stderr and len(refused.stderr.splitlines()) == 1
    assert ros2('param', 'get', '/test_settable', 'gain', '--hide-type').stdout == '2.5\n'
    described = ros2('param', 'describe', '/test_settable', 'gain').stdout.splitlines()
    assert described == ['Parameter name: gain', '  Type: double', '  Description: a gain',
                         '  Constraints:', '    Min value: 0.0', '    Max value: 10.0']


def test_bag_info(tmp_path):
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from absmc_bringup.bag_writer import BagRecording
    bag = tmp_path / 'bag'
    recording = BagRecording(bag).open()
    handle = recording.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    for k in range(5):
        message = JointState(name=['joint_1'], position=[0.1 * k])
        message.header.stamp.sec, message.header.stamp.nanosec = 100, k * 1_000_000
        recording.write(handle, serialize_message(message), lambda: 0)
    recording.close()
    result = ros2('bag', 'info', str(bag))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == '' and lines[1].startswith('Files:             ')
    assert lines[3] == 'Storage id:        mcap'
    assert 'Duration:          0.004000000s' in lines
    assert 'Messages:          5' in lines
    assert 'Topic information: Topic: /joint_states | Type: sensor_msgs/msg/JointState | ' \
        'Count: 5 | Serialization Format: cdr' in lines
    assert any(line.startswith('Start:             ') and line.endswith('(100.000000000)')
               for line in lines)
    missing = ros2('bag', 'info', str(tmp_path / 'nothing'))
    assert missing.returncode == 1 and len(missing.stderr.splitlines()) == 1
