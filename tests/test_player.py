"""The player node: a bag written here (rosbags Writer, rosbag2 version 9, MCAP) is played
into subscribers spun in this process; every message must arrive, in order, as recorded.

And the whole chain on a bag recorded from the node graph (lockstep, in one process, with
the recorder): the report's metrics equal the offline runner's, the observer replay with
the recorded gains reproduces the graph observer's estimates, and the player plays it back
byte for byte with the recorded /clock."""

import os
import signal
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from absmc_bringup import player_node
from absmc_bringup.player_node import playback_qos, PlayerNode, RecordedBag
from graph_helpers import in_process_domain, isolate_ros_domain

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

# Read by rclpy.init (each test's context) and inherited by the player processes.
isolate_ros_domain()

INFINITE = QosTime(sec=9223372036, nsec=854775807)
GRAPH_OFFER = Qos(history=QosHistory.KEEP_LAST, depth=100,
                  reliability=QosReliability.RELIABLE,
                  durability=QosDurability.TRANSIENT_LOCAL, deadline=INFINITE,
                  lifespan=INFINITE, liveliness=QosLiveliness.AUTOMATIC,
                  liveliness_lease_duration=INFINITE, avoid_ros_namespace_conventions=False)
TOPICS = {'/clock': Clock, '/joint_states': JointState,
          '/motor_voltage_controller/commands': Float64MultiArray}


def write_bag(path, samples=40, period_ns=1_000_000, start_ns=2_000_000_000,
              first_command_log_ns=None):
    """A small run: /clock, /joint_states and commands per sample, logged at t_k.

    first_command_log_ns: log time of the first command instead (the recorder logs a
    message that arrives before any stamp at its receive time).

    Returns
    -------
    dict
        Topic -> list of the CDR bytes written, in order.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    Time = types['builtin_interfaces/msg/Time']
    written = {topic: [] for topic in TOPICS}
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections = {
        '/clock': writer.add_connection('/clock', 'rosgraph_msgs/msg/Clock', typestore=store,
                                        offered_qos_profiles=[GRAPH_OFFER]),
        '/joint_states': writer.add_connection('/joint_states', 'sensor_msgs/msg/JointState',
                                               typestore=store,
                                               offered_qos_profiles=[GRAPH_OFFER]),
        '/motor_voltage_controller/commands': writer.add_connection(
            '/motor_voltage_controller/commands', 'std_msgs/msg/Float64MultiArray',
            typestore=store, offered_qos_profiles=[GRAPH_OFFER]),
    }
    for k in range(samples):
        t_ns = start_ns + k * period_ns
        stamp = Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
        messages = {
            '/clock': (types['rosgraph_msgs/msg/Clock'](clock=stamp), 'rosgraph_msgs/msg/Clock'),
            '/joint_states': (types['sensor_msgs/msg/JointState'](
                header=types['std_msgs/msg/Header'](stamp=stamp, frame_id=''),
                name=['joint_1'], position=np.array([0.001 * k]), velocity=np.array([0.1]),
                effort=np.array([0.0])),
                'sensor_msgs/msg/JointState'),
            '/motor_voltage_controller/commands': (types['std_msgs/msg/Float64MultiArray'](
                layout=types['std_msgs/msg/MultiArrayLayout'](
                    dim=[types['std_msgs/msg/MultiArrayDimension'](label='joint', size=1,
                                                                   stride=1)],
                    data_offset=0), data=np.array([float(k)])), 'std_msgs/msg/Float64MultiArray'),
        }
        for topic, (message, msgtype) in messages.items():
            data = bytes(store.serialize_cdr(message, msgtype))
            log_ns = t_ns
            if k == 0 and topic.endswith('commands') and first_command_log_ns is not None:
                log_ns = first_command_log_ns
            writer.write(connections[topic], log_ns, data)
            written[topic].append(data)
    writer.close()
    return written


def clock_ns(data):
    sec, nanosec = struct.unpack_from('<iI', data, 4)
    return sec * 1_000_000_000 + nanosec


class Listener:
    """Raw subscriptions to the test topics, keeping bytes and receive times."""

    def __init__(self, node):
        self.received = {topic: [] for topic in TOPICS}
        self.times = {topic: [] for topic in TOPICS}
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for topic, message_type in TOPICS.items():
            node.create_subscription(message_type, topic, self._callback(topic), qos, raw=True)

    def _callback(self, topic):
        def on_message(data):
            self.received[topic].append(bytes(data))
            self.times[topic].append(time.monotonic())
        return on_message

    def count(self):
        return sum(len(v) for v in self.received.values())


@pytest.fixture
def ros_context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


def play(context, bag, until=None, timeout=20.0, **options):
    """Spin a listener and a PlayerNode until the player finishes (and ``until()`` holds)."""
    listener_node = rclpy.create_node('test_player_listener', context=context)
    listener = Listener(listener_node)
    player = PlayerNode(bag, context=context, **options)
    executor = EventsExecutor(context=context)
    executor.add_node(listener_node)
    executor.add_node(player)
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            done = until() if until else player.finished.done()
            if done and (until or listener.count() >= sum(player.published.values())):
                break
        return listener, player
    finally:
        player.destroy_node()
        listener_node.destroy_node()


@pytest.fixture
def bag(tmp_path):
    path = tmp_path / 'bag'
    return path, write_bag(path)


def test_every_message_arrives_in_order_with_the_recorded_clock(ros_context, bag):
    path, written = bag
    listener, player = play(ros_context, path, delay=0.5)
    assert player.finished.done() and player.finished.result() == 0
    assert player.published == {topic: len(v) for topic, v in written.items()}
    for topic in TOPICS:
        assert listener.received[topic] == written[topic], topic
    clock = [clock_ns(data) for data in listener.received['/clock']]
    assert clock == [2_000_000_000 + k * 1_000_000 for k in range(40)]


def test_publishers_offer_the_recorded_qos(ros_context, bag):
    path, _ = bag
    recorded = RecordedBag(path)
    assert set(recorded.topics) == set(TOPICS)
    profile = playback_qos(recorded.topics['/joint_states'].offered)
    assert profile.reliability == ReliabilityPolicy.RELIABLE
    assert profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert profile.history == HistoryPolicy.KEEP_LAST and profile.depth == 100
    player = PlayerNode(path, context=ros_context, delay=60.0)
    try:
        info = player.get_publishers_info_by_topic('/joint_states')
        assert len(info) == 1
        assert info[0].qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert info[0].qos_profile.reliability == ReliabilityPolicy.RELIABLE
        assert info[0].topic_type == 'sensor_msgs/msg/JointState'
    finally:
        player.destroy_node()


def test_rate_scales_the_recorded_timing(ros_context, tmp_path):
    # 21 samples 20 ms apart: 0.4 s recorded, 0.2 s at rate 2.
    path = tmp_path / 'slow'
    written = write_bag(path, samples=21, period_ns=20_000_000)
    listener, _ = play(ros_context, path, rate=2.0, delay=0.5)
    assert listener.received['/clock'] == written['/clock']
    times = listener.times['/clock']
    span = times[-1] - times[0]
    assert span >= 0.2 - 0.01, span
    assert span < 1.0, span


def test_a_log_time_jump_restarts_the_timeline(ros_context, tmp_path):
    # The first command logged at wall-clock receive time, decades after the sample stamps:
    # neither waited for nor a reason to play the rest without timing.
    path = tmp_path / 'jump'
    written = write_bag(path, samples=21, period_ns=20_000_000,
                        first_command_log_ns=1_797_000_000_000_000_000)
    listener, player = play(ros_context, path, rate=1.0, delay=0.5)
    assert player.rebased == 1          # the outlier; the next message returns to t_0's
    for topic in TOPICS:
        assert listener.received[topic] == written[topic], topic
    times = listener.times['/clock']
    assert times[-1] - times[0] >= 0.4 - 0.01


def test_as_fast_as_possible_ignores_the_timing(ros_context, tmp_path):
    path = tmp_path / 'long'
    written = write_bag(path, samples=50, period_ns=100_000_000)   # 4.9 s recorded
    start = time.monotonic()
    listener, player = play(ros_context, path, rate=None, delay=0.5)
    assert time.monotonic() - start < 4.0
    assert listener.received['/joint_states'] == written['/joint_states']


def test_loop_starts_again(ros_context, bag):
    path, written = bag
    topics = ['/clock']
    holder = {}

    def twice():
        return len(holder['listener'].received['/clock']) >= 2 * len(written['/clock'])

    listener_node = rclpy.create_node('test_player_loop', context=ros_context)
    holder['listener'] = Listener(listener_node)
    player = PlayerNode(path, topics=topics, rate=None, loop=True, delay=0.5,
                        context=ros_context)
    executor = EventsExecutor(context=ros_context)
    executor.add_node(listener_node)
    executor.add_node(player)
    deadline = time.monotonic() + 20.0
    try:
        while time.monotonic() < deadline and not twice():
            executor.spin_once(timeout_sec=0.05)
        assert twice()
        assert not player.finished.done()
        assert set(player.published) == {'/clock'}
        received = holder['listener'].received['/clock']
        assert received[:2 * len(written['/clock'])] == 2 * written['/clock']
    finally:
        player.destroy_node()
        listener_node.destroy_node()


def run_main(capsys, *argv):
    code = player_node.main(['player', *map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_one_line_error(code, err, *words):
    assert code == 2
    assert 'Traceback' not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith('player: error: ')
    for word in words:
        assert word in lines[0], lines[0]


def test_missing_bag_is_one_line_error(capsys, tmp_path):
    code, _, err = run_main(capsys, tmp_path / 'nothing')
    assert_one_line_error(code, err, 'does not exist')


def test_not_a_bag_is_one_line_error(capsys, tmp_path):
    path = tmp_path / 'notes.mcap'
    path.write_bytes(b'this is not an mcap file')
    code, _, err = run_main(capsys, path)
    assert_one_line_error(code, err, 'not an MCAP file')


def test_unknown_topic_is_one_line_error(capsys, bag):
    path, _ = bag
    code, _, err = run_main(capsys, path, '--topics', '/nope')
    assert_one_line_error(code, err, '/nope', '/clock')


def _player_process(*argv):
    return subprocess.Popen([sys.executable, '-m', 'absmc_bringup.player_node',
                             *map(str, argv)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ))


def test_main_plays_a_bag_to_its_end(bag):
    path, written = bag
    process = _player_process(path, '--as-fast-as-possible')
    out, err = process.communicate(timeout=60)
    assert process.returncode == 0, err
    total = sum(len(v) for v in written.values())
    assert f'published {total} messages on 3 topics' in out


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_sigint_stops_a_looping_player(bag, signum):
    # Through run_nodes' StopRequest: a stop between callbacks, exit code 0, no account.
    path, _ = bag
    process = _player_process(path, '--loop', '--rate', '0.5')
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(process.stderr), daemon=True)
    reader.start()
    try:
        # once it plays (a condition: starting Python and rclpy can take seconds here)
        deadline = time.monotonic() + 60
        while not any('playing' in line for line in lines):
            assert process.poll() is None, ''.join(lines)
            assert time.monotonic() < deadline, 'the player did not start playing'
            time.sleep(0.05)
        time.sleep(0.5)
        assert process.poll() is None
        process.send_signal(signum)
        out, _ = process.communicate(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
    reader.join(timeout=10)
    err = ''.join(lines)
    assert process.returncode == 0, err
    assert 'Traceback' not in err and 'error' not in err, err
    assert 'published' not in out, out


# A subreaper between this test and a shell that starts the player: once the shell is
# killed, the orphaned player becomes this helper's child, which reports its exit code.
SUBREAPER = """
import ctypes, os, subprocess, sys
ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER
shell = subprocess.Popen(['sh', '-c', '"$@" 2> "$0" & echo $!; wait', *sys.argv[1:]],
                         stdout=subprocess.PIPE, text=True)
print(shell.pid, shell.stdout.readline().strip(), flush=True)
while True:
    pid, status = os.waitpid(-1, 0)
    if pid != shell.pid:
        print(os.waitstatus_to_exitcode(status), flush=True)
        break
"""


def test_the_player_stops_when_its_parent_dies(bag, tmp_path):
    # run_nodes' stop_with_parent: the kernel sends SIGTERM, a stop request (exit code 0).
    path, _ = bag
    err_file = tmp_path / 'player.err'
    helper = subprocess.Popen(
        [sys.executable, '-c', SUBREAPER, str(err_file), sys.executable, '-m',
         'absmc_bringup.player_node', str(path), '--loop', '--rate', '0.5'],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    shell = player = out = None
    try:
        shell, player = map(int, helper.stdout.readline().split())
        deadline = time.monotonic() + 60
        while 'playing' not in (err_file.read_text() if err_file.exists() else ''):
            assert helper.poll() is None, helper.stderr.read()
            assert time.monotonic() < deadline, 'the player did not start playing'
            time.sleep(0.05)
        os.kill(shell, signal.SIGKILL)
        try:
            out, _ = helper.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            pytest.fail('the player went on playing after its parent died')
    finally:
        if out is None:  # not reaped by the helper: the pids are still theirs
            for pid in (player, shell, helper.pid):
                try:
                    os.kill(pid, signal.SIGKILL)
                except (ProcessLookupError, TypeError):
                    pass
            helper.communicate()
    err = err_file.read_text()
    assert out.strip() == '0', err
    assert 'Traceback' not in err and 'error' not in err, err


# --- a bag recorded from the graph ---------------------------------------------------------
def record_graph_run(tmp_path, duration=1.5):
    """paper_sim (absmc) for duration s through the lockstep graph and the recorder.

    Returns
    -------
    tuple
        (scenario, bag path).
    """
    from rclpy.parameter import Parameter

    from absmc_bringup.prepare import prepare
    from absmc_bringup.recorder_node import RecorderNode
    from absmc_controller.controller_node import ControllerNode
    from arm_sim.arm_sim_node import ArmSimNode
    from ndo_observer.ndo_node import NdoNode
    from trajectory_gen.trajectory_node import TrajectoryNode

    scenario = prepare('paper_sim', tmp_path, controller='absmc', wait_for_subscribers=3)
    scenario = scenario.with_overrides({'arm_sim': {'duration': duration},
                                        'experiment': {'evaluation_start': 0.5}})
    params = scenario.write_parameter_file(tmp_path / 'params.yaml')
    bag = tmp_path / 'bag'
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params)], context=context,
               domain_id=in_process_domain())
    try:
        nodes = [node_class(context=context)
                 for node_class in (NdoNode, TrajectoryNode, ControllerNode)]
        recorder = RecorderNode(context=context, parameter_overrides=[
            Parameter('output', value=str(bag)), Parameter('use_sim_time', value=True)])
        arm = ArmSimNode(context=context)
        executor = EventsExecutor(context=context)
        for node in nodes + [recorder, arm]:
            executor.add_node(node)
        executor.spin_until_future_complete(arm.finished, timeout_sec=120.0)
        assert arm.finished.done() and arm.finished.result() == 0
        samples = int(round(duration / scenario.sample_period))
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and min(
                recorder.recording.counts().values()) < samples:
            executor.spin_once(timeout_sec=0.05)
        for node in nodes + [recorder, arm]:
            node.destroy_node()                      # the recorder closes the bag
    finally:
        rclpy.try_shutdown(context=context)
    return scenario, bag


def test_graph_recorded_bag_report_replay_and_playback(ros_context, tmp_path):
    from absmc_analysis import reevaluate, report
    from absmc_bringup import offline

    scenario, bag = record_graph_run(tmp_path)
    # Report: the metrics of the recorded run are the offline runner's.
    document, run, _, _ = report.report(bag, tmp_path / 'report', controller='absmc',
                                        evaluation_start=0.5, jobs=1)
    expected = offline.metrics_document(offline.run(scenario), scenario, 'offline')
    assert document['window'] == expected['window']
    for key, value in expected['per_joint']['joint_1'].items():
        got = document['per_joint']['joint_1'][key]
        assert got == (None if value is None else pytest.approx(value, rel=1e-9,
                                                                abs=1e-12)), key
    # Observer replay with the recorded gains: the graph observer's estimates.
    result = reevaluate.reevaluate(run, scenario.nodes['ndo_observer'])
    assert max(result.max_abs_difference) <= 1e-12
    # Playback: every recorded message, in order.
    recorded = RecordedBag(bag)
    expected_bytes = {}
    for topic, _, data in recorded.messages():
        expected_bytes.setdefault(topic, []).append(data)
    listener, player = play(ros_context, bag, rate=None, delay=0.5,
                            topics=list(TOPICS))
    for topic in TOPICS:
        assert listener.received[topic] == expected_bytes[topic], topic
    clock = [clock_ns(data) for data in listener.received['/clock']]
    assert clock == sorted(clock) and clock[0] == 0
