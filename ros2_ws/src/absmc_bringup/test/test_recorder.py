"""The recorder: a real rclpy graph (test publisher in this process, recorder in a subprocess).

Every test process gets its own DDS domain (Fast DDS on Linux: ids 0..101 and 215..232 map
to ports below the ephemeral range), so concurrent runs on one machine never cross-talk.
The publishers use KEEP_ALL history here, so a missing message can only be the recorder's
loss. Throughput at the graph's rate is measured by scripts/bench_loop.sh (recorder drops).
"""

import json
import os
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
import yaml

from absmc_analysis.bag_reader import read_bag
from absmc_bringup import bag_writer
from absmc_bringup.bag_writer import BagRecording, BagWriteError, qos_from_fields
from absmc_bringup.bag_writer import read_stamp_ns

_DOMAINS = [d for d in range(1, 100) if d != 42] + list(range(215, 233))
DOMAIN = _DOMAINS[os.getpid() % len(_DOMAINS)]
STORE = get_typestore(Stores.ROS2_JAZZY)
ARRAY_TOPIC = '/test/array'
TOPICS = ['/clock', '/joint_states', ARRAY_TOPIC]
TYPES = {'/clock': 'rosgraph_msgs/msg/Clock', '/joint_states': 'sensor_msgs/msg/JointState',
         ARRAY_TOPIC: 'std_msgs/msg/Float64MultiArray'}


# --- the ROS-free writer -------------------------------------------------------------------
def serialize(msgtype, **fields):
    return STORE.serialize_cdr(STORE.types[msgtype](**fields), msgtype)


def clock_bytes(t_ns):
    sec, nanosec = divmod(t_ns, 1_000_000_000)
    Time = STORE.types['builtin_interfaces/msg/Time']
    return serialize('rosgraph_msgs/msg/Clock', clock=Time(sec=sec, nanosec=nanosec))


def array_bytes(values):
    Layout = STORE.types['std_msgs/msg/MultiArrayLayout']
    return serialize('std_msgs/msg/Float64MultiArray', layout=Layout(dim=[], data_offset=0),
                     data=np.asarray(values, float))


def test_qos_from_fields_maps_names_and_infinite_durations():
    qos = qos_from_fields('KEEP_LAST', 100, 'RELIABLE', 'TRANSIENT_LOCAL',
                          deadline_ns=1_500_000_000)
    assert (qos.history.name, qos.depth, qos.reliability.name, qos.durability.name) == (
        'KEEP_LAST', 100, 'RELIABLE', 'TRANSIENT_LOCAL')
    assert (qos.deadline.sec, qos.deadline.nsec) == (1, 500_000_000)
    assert (qos.lifespan.sec, qos.lifespan.nsec) == (9223372036, 854775807)
    assert qos_from_fields('whatever').history.name == 'UNKNOWN'


def test_sample_timestamps_and_stamp_parsing(tmp_path):
    recording = BagRecording(tmp_path / 'bag').open()
    clock = recording.add_topic('/clock', TYPES['/clock'])
    array = recording.add_topic('/a', TYPES[ARRAY_TOPIC])
    assert clock.stamped and not array.stamped
    assert read_stamp_ns(clock_bytes(3_000_000_007)) == 3_000_000_007
    # Before any stamp: the receive time; afterwards the newest stamp received.
    assert recording.write(array, array_bytes([1.0]), lambda: 55) == 55
    assert recording.write(clock, clock_bytes(2_000_000), lambda: 99) == 2_000_000
    assert recording.write(array, array_bytes([2.0]), lambda: 99) == 2_000_000
    assert recording.counts() == {'/clock': 1, '/a': 2}
    assert recording.close({'note': 'x'}) == {'/clock': 1, '/a': 2}
    assert recording.close() == {'/clock': 1, '/a': 2}          # twice is harmless
    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert json.loads(info['custom_data'][bag_writer.RECORDER_INFO_KEY]) == {'note': 'x'}
    assert read_bag(tmp_path / 'bag')['/a'].log_time_ns.tolist() == [55, 2_000_000]


def test_receive_timestamps(tmp_path):
    with BagRecording(tmp_path / 'bag', timestamp='receive') as recording:
        clock = recording.add_topic('/clock', TYPES['/clock'])
        assert recording.write(clock, clock_bytes(5), lambda: 1234) == 1234


_KILLED_WRITER = """
import os, signal, sys, time
sys.path.insert(0, sys.argv[3])
from test_recorder import BagRecording, clock_bytes, TYPES
chunk = None if sys.argv[2] == 'none' else float(sys.argv[2])
recording = BagRecording(sys.argv[1], chunk_seconds=chunk).open()
clock = recording.add_topic('/clock', TYPES['/clock'])
start = time.monotonic()
k = 0
while time.monotonic() - start < 0.4:
    recording.write(clock, clock_bytes(k * 1_000_000), lambda: 0)
    k += 1
    time.sleep(0.0005)
os.kill(os.getpid(), signal.SIGKILL)
"""


@pytest.mark.parametrize('chunk_seconds', ['none', '0.1'])
def test_a_recorder_killed_by_sigkill_loses_only_its_open_chunk(tmp_path, chunk_seconds):
    # The fault suite: a recorder killed 0.35 s into a run had written nothing (its first
    # 1 MiB chunk still in memory); chunks closed every chunk_seconds reach the file
    bag = tmp_path / 'bag'
    result = subprocess.run([sys.executable, '-c', _KILLED_WRITER, str(bag), chunk_seconds,
                             os.path.dirname(__file__)], capture_output=True, text=True)
    assert result.returncode == -signal.SIGKILL, result.stderr
    if chunk_seconds == 'none':
        with pytest.raises(Exception, match='empty'):
            read_bag(bag)
        return
    with pytest.warns(UserWarning, match='truncated or corrupt'):
        clock = read_bag(bag)['/clock']
    # written 0.4 s at ~1 per 0.5 ms: the chunks older than 0.1 s are in the file
    assert len(clock) > 100, len(clock)
    assert clock.fields['clock_ns'].tolist() == [k * 1_000_000 for k in range(len(clock))]


def test_writer_refusals(tmp_path):
    with pytest.raises(BagWriteError, match='timestamp'):
        BagRecording(tmp_path / 'x', timestamp='wall')
    (tmp_path / 'taken').mkdir()
    with pytest.raises(BagWriteError, match='exists already'):
        BagRecording(tmp_path / 'taken').open()
    with BagRecording(tmp_path / 'bag') as recording:
        with pytest.raises(BagWriteError, match='not in the rosbags typestore'):
            recording.add_topic('/x', 'nobody/msg/Nothing')
        recording.add_topic('/a', TYPES[ARRAY_TOPIC])
        with pytest.raises(BagWriteError, match='recorded already'):
            recording.add_topic('/a', TYPES[ARRAY_TOPIC])


def test_packed_mcap_storage_writes_rosbags_bytes(tmp_path):
    # The recorder's MCAP storage packs each record at once; the bag must be the very bytes
    # rosbags' own storage writes: several chunks (1 MiB each), topics whose messages
    # interleave, log times out of order, messages of several sizes.
    from rosbags.rosbag2 import StoragePlugin, Writer
    qos = [qos_from_fields('keep_last', 100, 'reliable', 'transient_local')]
    rng = np.random.default_rng(3)
    messages = []
    for k in range(30_000):
        t_ns = k * 1_000_000 + int(rng.integers(-3, 4)) * 1_000_000
        topic = TOPICS[k % 3]
        if topic == '/clock':
            data = clock_bytes(max(t_ns, 0))
        else:
            data = array_bytes(rng.normal(size=int(rng.integers(1, 40))))
        messages.append((topic, max(t_ns, 0), data))
    bags = {}
    for label, writer_class in (('rosbags', Writer), ('packed', bag_writer._PackedWriter)):
        path = tmp_path / label / 'bag'
        path.parent.mkdir()
        writer = writer_class(path, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        connections = {topic: writer.add_connection(topic, TYPES[topic], typestore=STORE,
                                                    offered_qos_profiles=qos)
                       for topic in TOPICS}
        for topic, t_ns, data in messages:
            writer.write(connections[topic], t_ns, data)
        writer.close()
        bags[label] = path
    mcap = {label: (path / 'bag.mcap').read_bytes() for label, path in bags.items()}
    assert len(mcap['rosbags']) > 3 * 2**20
    assert mcap['packed'] == mcap['rosbags']
    assert ((bags['packed'] / 'metadata.yaml').read_text()
            == (bags['rosbags'] / 'metadata.yaml').read_text())
    # and BagRecording writes with it
    recording = BagRecording(tmp_path / 'recording').open()
    assert isinstance(recording._writer, bag_writer._PackedWriter)
    recording.close()


# --- the node, over DDS --------------------------------------------------------------------
import rclpy  # noqa: E402,I100  (after the domain is chosen)


@pytest.fixture(scope='module')
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def recorder_env():
    return dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), PYTHONUNBUFFERED='1')


def start_recorder(output, topics=TOPICS, *extra):
    command = [sys.executable, '-m', 'absmc_bringup.recorder_node', '--ros-args',
               '-p', f'output:={output}', '-p', f'topics:=[{",".join(topics)}]', *extra]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=recorder_env())


class SamplePublisher:
    """Publishes /clock, /joint_states (stamped) and Float64MultiArray topics per sample."""

    def __init__(self, context, arrays=(ARRAY_TOPIC,), depth=None):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, MultiArrayDimension

        self.node = rclpy.create_node(f'test_publisher_{os.getpid()}', context=context)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_ALL if depth is None else HistoryPolicy.KEEP_LAST,
            depth=depth or 1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.clock = self.node.create_publisher(Clock, '/clock', qos)
        self.joints = self.node.create_publisher(JointState, '/joint_states', qos)
        self.arrays = [self.node.create_publisher(Float64MultiArray, t, qos) for t in arrays]
        self.publishers = [self.clock, self.joints] + self.arrays
        self._clock_msg = Clock()
        self._joint_msg = JointState(name=['joint_1', 'joint_2'])
        self._array_msg = Float64MultiArray()
        self._array_msg.layout.dim = [
            MultiArrayDimension(label='channel', size=2, stride=4),
            MultiArrayDimension(label='joint', size=2, stride=2)]

    def wait_for_subscribers(self, timeout=60.0):
        deadline = time.monotonic() + timeout
        while any(p.get_subscription_count() == 0 for p in self.publishers):
            assert time.monotonic() < deadline, 'the recorder did not subscribe in time'
            time.sleep(0.02)

    def publish(self, samples, rate=None):
        """Publish samples 0..samples-1 (as fast as possible, or paced at rate Hz)."""
        start = time.perf_counter()
        for k in range(samples):
            sec, nanosec = divmod(k * 1_000_000, 1_000_000_000)
            self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = sec, nanosec
            self.clock.publish(self._clock_msg)
            self._joint_msg.header.stamp = self._clock_msg.clock
            self._joint_msg.position = [float(k), -float(k)]
            self._joint_msg.velocity = [0.5, 0.25]
            self._joint_msg.effort = [0.0, 1.0]
            self.joints.publish(self._joint_msg)
            self._array_msg.data = [float(k), 1.0, 2.0, 3.0]
            for publisher in self.arrays:
                publisher.publish(self._array_msg)
            if rate:
                target = start + (k + 1) / rate
                while time.perf_counter() < target:
                    pass
        return time.perf_counter() - start

    def wait_acked(self, timeout=20.0):
        from rclpy.duration import Duration
        return all(p.wait_for_all_acked(Duration(seconds=timeout)) for p in self.publishers)

    def destroy(self):
        self.node.destroy_node()


def stop(process, signum, timeout=60.0):
    process.send_signal(signum)
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
        pytest.fail(f'recorder did not stop on signal {signum}:\n{out}\n{err}')
    return process.returncode, out, err


def record(context, tmp_path, samples, signum, **publisher_options):
    output = tmp_path / 'bag'
    process = start_recorder(output)
    publisher = SamplePublisher(context, **publisher_options)
    try:
        publisher.wait_for_subscribers()
        publisher.publish(samples)
        assert publisher.wait_acked()
        code, out, err = stop(process, signum)
        hashes = {t: str(publisher.node.get_publishers_info_by_topic(t)[0].topic_type_hash)
                  for t in TOPICS}
    finally:
        if process.poll() is None:
            process.kill()
        publisher.destroy()
    assert code == 0, err
    return output, out, hashes


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
@pytest.mark.filterwarnings('ignore:module .sre_:DeprecationWarning')  # lark, in mcap_ros2
def test_records_every_message_and_closes_on_sigint(context, tmp_path):
    samples = 3000
    started = time.monotonic()
    path, out, hashes = record(context, tmp_path, samples, signal.SIGINT)
    for topic in TOPICS:
        assert f'recorder: {topic}: {samples} messages' in out
    assert f'({3 * samples} messages)' in out

    # metadata.yaml: version 9, mcap, counts, offered QoS, type hashes, the recorder's counts.
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['message_count'] == 3 * samples
    counts = {}
    for entry in info['topics_with_message_count']:
        meta = entry['topic_metadata']
        counts[meta['name']] = entry['message_count']
        assert meta['type'] == TYPES[meta['name']] and meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'] == hashes[meta['name']]
        (qos,) = meta['offered_qos_profiles']
        assert qos['reliability'] == 'reliable' and qos['durability'] == 'transient_local'
    assert counts == {topic: samples for topic in TOPICS}
    recorder = json.loads(info['custom_data'][bag_writer.RECORDER_INFO_KEY])
    assert recorder['received_counts'] == counts and recorder['missing_topics'] == []

    # mcap's reader and the mcap_ros2 decoder: ros2 profile, ros2msg schemas from rosbags.
    (mcap_file,) = info['relative_file_paths']
    with open(path / mcap_file, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        by_channel = summary.statistics.channel_message_counts
        assert {summary.channels[c].topic: n for c, n in by_channel.items()} == counts
        for schema in summary.schemas.values():
            assert schema.encoding == 'ros2msg'
            assert schema.data.decode() == STORE.generate_msgdef(schema.name, ros_version=2)[0]
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert b'reliability: reliable' in channel.metadata['offered_qos_profiles'].encode()
        positions = [m.position[0] for _, c, _, m in reader.iter_decoded_messages(
            topics=['/joint_states'], log_time_order=False)]
    assert positions == [float(k) for k in range(samples)]

    # rosbags' AnyReader.
    with AnyReader([path], default_typestore=STORE) as reader:
        seen = {}
        for connection, timestamp, raw in reader.messages():
            seen[connection.topic] = seen.get(connection.topic, 0) + 1
            if connection.topic == '/joint_states' and seen[connection.topic] == 10:
                message = reader.deserialize(raw, connection.msgtype)
                assert message.position[0] == 9.0 and timestamp == 9_000_000
    assert seen == counts

    # The project's reader: arrays in publishing order, log times = sample times.
    data = read_bag(path)
    np.testing.assert_array_equal(data[ARRAY_TOPIC].fields['data'][:, 0, 0], np.arange(samples))
    np.testing.assert_array_equal(data['/joint_states'].log_time_ns,
                                  np.arange(samples) * 1_000_000)
    assert time.monotonic() - started < 60


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
def test_sigterm_also_leaves_a_valid_bag(context, tmp_path):
    path, out, _ = record(context, tmp_path, 500, signal.SIGTERM)
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == 3 * 500
    data = read_bag(path)
    assert data.complete and {t: len(s) for t, s in data.series.items()} == {
        t: 500 for t in TOPICS}


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
def test_a_failed_write_ends_the_run_with_exit_code_1(context, tmp_path):
    # The bag's file may grow 64 KiB more once the recorder is subscribed (RLIMIT_FSIZE set
    # from here: Python ignores SIGXFSZ, so the write fails with EFBIG, as on a full disk).
    import resource
    output = tmp_path / 'bag'
    process = start_recorder(output)
    publisher = SamplePublisher(context)
    try:
        publisher.wait_for_subscribers()
        (mcap,) = output.glob('*.mcap')
        limit = mcap.stat().st_size + 65536
        resource.prlimit(process.pid, resource.RLIMIT_FSIZE, (limit, limit))
        deadline = time.monotonic() + 60
        while process.poll() is None:  # no signal: the failed write must end the run
            assert time.monotonic() < deadline, 'the recorder went on after a failed write'
            publisher.publish(100, rate=2000)
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
        publisher.destroy()
    assert process.returncode == 1, err
    assert 'writing /' in err and 'failed' in err and 'Traceback' not in err, err
    # The summary does not fit either: said on one line, no count lines.
    assert 'recorder: error: closing' in err and 'messages)' not in out, (out, err)
    assert mcap.stat().st_size <= limit
    process = start_recorder(tmp_path / 'bag', TOPICS, '-p', 'storage:=sqlite3')
    out, err = process.communicate(timeout=60)
    assert process.returncode == 2
    assert 'storage' in err and 'mcap' in err and len(err.strip().splitlines()) == 1
    (tmp_path / 'taken').mkdir()
    process = start_recorder(tmp_path / 'taken')
    out, err = process.communicate(timeout=60)
    assert process.returncode == 2 and 'exists already' in err
