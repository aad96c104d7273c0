"""The Foxglove bridge with a lockstep graph: a WebSocket client in the test speaks the protocol.

scripts/run_experiment.sh --live starts the bridge with a short paper_sim; the client
subscribes to /joint_states, decodes the CDR messages it receives (stamps advance, at most
the bridge's rate) and reads a parameter; the recorded run still equals the offline runner.
In one process, with a publisher of its own: the bridge reads a topic only while a client
subscribes to its channel (its readers counted through the graph API).
"""

import asyncio
import contextlib
import json
from pathlib import Path
import socket
import struct
import subprocess
import threading
import time

from builtin_interfaces.msg import Time
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
import websockets
import yaml

from absmc_analysis.bag_reader import read_trace
from absmc_bringup import offline
from absmc_bringup.live_view import Throttle, topic_rates
from absmc_experiment.scenario import Scenario
from graph_helpers import subprocess_environment

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
# The protocol's v1 message set under both its names, as the Foxglove app offers them:
# foxglove-sdk 0.30 accepts only foxglove.sdk.v1 (foxglove.websocket.v1 alone: HTTP 400).
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
MESSAGE_DATA = 0x01  # binary opcode: subscription id u32, log time u64, payload
GET_PARAMETERS = {'op': 'getParameters', 'id': 'p', 'parameterNames': ['/arm_sim.sample_period']}
READERS = '_foxglove_bridge_readers'  # the bridge's reader node (never spun)
TOPIC = '/bridge_test/joints'
EXPECTED = {'/clock', '/joint_states', '/motor_voltage_controller/commands',
            '/disturbances/estimate', '/reference'}


def _free_port():
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


async def _watch(port, deadline, count=20):
    """Connect (retrying until the server is up), subscribe to /joint_states, collect."""
    while True:
        try:
            connection = await websockets.connect(f'ws://127.0.0.1:{port}',
                                                  subprotocols=SUBPROTOCOLS)
            break
        except OSError:
            assert time.monotonic() < deadline, 'the bridge never listened'
            await asyncio.sleep(0.1)
    async with connection:
        channels, info = {}, None
        while not EXPECTED <= set(channels):
            message = json.loads(await asyncio.wait_for(connection.recv(), 60))
            if message['op'] == 'serverInfo':
                info = message
            elif message['op'] == 'advertise':
                channels.update({c['topic']: c for c in message['channels']})
        # A subscription sent within moments of a channel's advertisement can reach the
        # SDK's server before the channel does ('unknown channel', seen under load): the
        # client subscribes once the graph's channels are there, as an app connecting to a
        # running graph does.
        await asyncio.sleep(0.5)
        await connection.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': 7, 'channelId': channels['/joint_states']['id']}]}))
        await connection.send(json.dumps(GET_PARAMETERS))
        received, parameters = [], None
        while len(received) < count or parameters is None:
            message = await asyncio.wait_for(connection.recv(), 60)
            if isinstance(message, bytes):
                received.append(message)
                continue
            message = json.loads(message)
            if message['op'] == 'parameterValues':
                # empty until the bridge has read the node's parameters: ask again
                parameters = message['parameters'] or None
                if parameters is None:
                    await asyncio.sleep(0.2)
                    await connection.send(json.dumps(GET_PARAMETERS))
            elif message['op'] == 'advertise':
                channels.update({c['topic']: c for c in message['channels']})
        return connection.subprotocol, info, channels, received, parameters


# The bridge joins the recorder's process (processes) or the container (container).
@pytest.mark.parametrize('layout, log', [('processes', 'recorder'), ('container', 'arm_sim')])
def test_a_foxglove_client_sees_the_lockstep_run_which_is_unchanged(tmp_path, layout, log):
    document = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios'
                               / 'paper_sim.yaml').read_text())
    document['arm_sim']['ros__parameters']['duration'] = 8.0
    document['experiment']['ros__parameters']['evaluation_start'] = 4.0
    scenario = tmp_path / 'paper_sim_short.yaml'
    scenario.write_text(yaml.safe_dump(document))
    port = _free_port()
    out = tmp_path / 'live'
    environment = {**subprocess_environment(), 'RUN_EXPERIMENT_LIVE_PORT': str(port)}
    process = subprocess.Popen(['bash', str(RUN), str(scenario), '--live', '--layout', layout,
                                '--out', str(out)], env=environment, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        subprotocol, info, channels, received, parameters = asyncio.run(
            _watch(port, time.monotonic() + 120))
        stdout, stderr = process.communicate(timeout=300)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 0, stdout + stderr
    assert subprotocol == 'foxglove.sdk.v1'
    assert 'parameters' in info['capabilities'] and info['supportedEncodings'] == ['cdr']
    joint_states = channels['/joint_states']
    assert joint_states['encoding'] == 'cdr' and joint_states['schemaEncoding'] == 'ros2msg'
    assert joint_states['schemaName'] == 'sensor_msgs/msg/JointState'
    assert joint_states['schema'].startswith('std_msgs/Header header\nstring[] name\n')
    assert '\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n' in \
        joint_states['schema']
    assert channels['/clock']['schemaName'] == 'rosgraph_msgs/msg/Clock'
    assert parameters == [{'name': '/arm_sim.sample_period', 'type': 'float64',
                           'value': 0.001}]

    stamps, log_times = [], []
    for data in received:
        opcode, subscription, log_time = struct.unpack_from('<BIQ', data)
        assert (opcode, subscription) == (MESSAGE_DATA, 7)
        message = deserialize_message(data[13:], JointState)
        assert list(message.name) == ['joint_1'] and len(message.position) == 1
        stamps.append(message.header.stamp.sec * 10**9 + message.header.stamp.nanosec)
        log_times.append(log_time)
    assert np.all(np.diff(stamps) > 0), stamps
    # decimated: at most max_rate (50 Hz by default) on the wall clock, some jitter allowed
    span_s = (log_times[-1] - log_times[0]) * 1e-9
    assert (len(log_times) - 1) / span_s <= 55.0, (len(log_times), span_s)

    # the run itself: as without the bridge, sample for sample and every command fresh
    trace = read_trace(out / 'bag')
    reference = offline.run(Scenario.load(str(scenario)))
    assert trace.time.size == 8000
    np.testing.assert_allclose(trace.position, reference.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(trace.command, reference.command, rtol=0, atol=1e-9)
    freshness = json.loads((out / 'metrics.json').read_text())['command_freshness']
    assert freshness['fresh'] == freshness['samples'] == 7999, freshness
    log_text = (out / 'logs' / f'{log}.log').read_text()
    assert 'advertising /joint_states' in log_text
    # composed with the recorder in both layouts: the recorded topic comes from its callback
    assert "reading /joint_states from the recorder's callback" in log_text
    assert not (out / 'logs' / 'foxglove_bridge.log').exists()


def _bridge_readers(node, topic):
    return [info for info in node.get_subscriptions_info_by_topic(topic)
            if info.node_name == READERS]


def _until(condition, what, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, what
        time.sleep(0.02)


async def _next_channel(connection, topic):
    while True:
        message = await asyncio.wait_for(connection.recv(), 30)
        if isinstance(message, str) and json.loads(message)['op'] == 'advertise':
            for channel in json.loads(message)['channels']:
                if channel['topic'] == topic:
                    return channel


async def _data(connection, count, subscription):
    """The next ``count`` messages of ``subscription`` (an earlier one's still queued are
    skipped)."""
    received = []
    while len(received) < count:
        message = await asyncio.wait_for(connection.recv(), 30)
        if isinstance(message, bytes) and struct.unpack_from('<I', message, 1)[0] == \
                subscription:
            received.append(message)
    return received


@contextlib.contextmanager
def _bridge_in_process(parameter_period, recorder_topics=None, bag=None):
    """A bridge in a context of its own: yields (context, bridge, spin); ``spin(*nodes,
    unspun=())`` spins the bridge and ``nodes`` in a thread until the block ends. The
    bridge and every node given are destroyed at the end. With ``recorder_topics``, a
    recorder of those topics into ``bag`` is made first, spun with the bridge and given to
    it, as graph_container composes them."""
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.experimental import EventsExecutor

    from absmc_bringup.foxglove_bridge import FoxgloveBridgeNode
    from graph_helpers import in_process_domain

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=in_process_domain())
    stop, spinners, nodes = threading.Event(), [], []

    def spin(*spun, unspun=()):
        nodes.extend(spun + tuple(unspun))
        executor = EventsExecutor(context=context)
        for node in (bridge,) + spun + ((recorder,) if recorder is not None else ()):
            executor.add_node(node)

        def loop():
            while not stop.is_set():
                executor.spin_once(timeout_sec=0.05)
        spinners.append(threading.Thread(target=loop))
        spinners[-1].start()
    recorder = None
    try:
        if recorder_topics is not None:
            from absmc_bringup.recorder_node import RecorderNode
            recorder = RecorderNode(context=context, parameter_overrides=[
                Parameter('topics', value=recorder_topics),
                Parameter('output', value=str(bag))])
            nodes.append(recorder)
        bridge = FoxgloveBridgeNode(context=context, recorder=recorder, parameter_overrides=[
            Parameter('port', value=0), Parameter('discovery_period', value=0.1),
            Parameter('parameter_period', value=float(parameter_period))])
        nodes.append(bridge)
        yield context, bridge, spin
    finally:
        stop.set()
        for spinner in spinners:
            spinner.join()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def _talker(context, topics):
    """A node publishing, every 2 ms, a JointState on each of ``topics`` stamped with its
    count (nanoseconds)."""
    import rclpy

    talker = rclpy.create_node('talker', context=context)
    publishers = [talker.create_publisher(JointState, topic, 10) for topic in topics]
    sent = [0]

    def publish():
        sent[0] += 1
        for publisher in publishers:
            publisher.publish(JointState(header=Header(stamp=Time(nanosec=sent[0])),
                                         name=['joint_1'], position=[0.1 * sent[0]]))

    talker.create_timer(0.002, publish)
    return talker


def test_a_topic_is_read_only_while_a_client_subscribes():
    """Readers follow the clients' subscriptions (the graph API counts them); data flows."""
    with _bridge_in_process(0.0) as (context, bridge, spin):
        talker = _talker(context, [TOPIC])
        spin(talker)

        async def client():
            url = f'ws://127.0.0.1:{bridge.port}'
            async with websockets.connect(url, subprotocols=SUBPROTOCOLS) as connection:
                channel = await _next_channel(connection, TOPIC)
                # advertised, yet nobody watches: no reader (the channel was made first)
                await asyncio.sleep(0.3)
                assert _bridge_readers(talker, TOPIC) == []
                assert TOPIC in bridge.forwarded
                await connection.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                    {'id': 3, 'channelId': channel['id']}]}))
                received = await _data(connection, 10, 3)
                assert len(_bridge_readers(talker, TOPIC)) == 1
                stamps = [deserialize_message(data[13:], JointState).header.stamp.nanosec
                          for data in received]
                assert np.all(np.diff(stamps) > 0), stamps
                await connection.send(json.dumps({'op': 'unsubscribe',
                                                  'subscriptionIds': [3]}))
                await asyncio.to_thread(_until, lambda: not _bridge_readers(talker, TOPIC),
                                        'the reader outlived the unsubscription')
                # again, then a disconnection without unsubscribing
                await connection.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                    {'id': 4, 'channelId': channel['id']}]}))
                await _data(connection, 1, 4)
                assert len(_bridge_readers(talker, TOPIC)) == 1
            _until(lambda: not _bridge_readers(talker, TOPIC),
                   'the reader outlived the client')

        asyncio.run(client())


def test_with_the_recorder_a_recorded_topic_is_tapped_not_read(tmp_path):
    """Composed with the recorder, the bridge forwards what the recorder receives and makes
    no reader of its own for it; a topic the recorder does not record gets a reader."""
    other = '/bridge_test/other'
    with _bridge_in_process(0.0, [TOPIC], tmp_path / 'bag') as (context, bridge, spin):
        talker = _talker(context, [TOPIC, other])
        spin(talker)

        async def client():
            url = f'ws://127.0.0.1:{bridge.port}'
            async with websockets.connect(url, subprotocols=SUBPROTOCOLS) as connection:
                channels = {}
                while not {TOPIC, other} <= set(channels):
                    message = json.loads(await asyncio.wait_for(connection.recv(), 30))
                    if message['op'] == 'advertise':
                        channels.update({c['topic']: c['id'] for c in message['channels']})
                await connection.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                    {'id': 3, 'channelId': channels[TOPIC]}]}))
                received = await _data(connection, 10, 3)
                stamps = [deserialize_message(data[13:], JointState).header.stamp.nanosec
                          for data in received]
                assert np.all(np.diff(stamps) > 0), stamps
                # the recorder's subscription is the only one: no reader of the bridge's
                assert _bridge_readers(talker, TOPIC) == []
                assert [info.node_name for info in
                        talker.get_subscriptions_info_by_topic(TOPIC)] == ['recorder']
                assert bridge.forwarded[TOPIC].tapped
                await connection.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                    {'id': 4, 'channelId': channels[other]}]}))
                await _data(connection, 3, 4)
                assert len(_bridge_readers(talker, other)) == 1
                await connection.send(json.dumps({'op': 'unsubscribe',
                                                  'subscriptionIds': [3]}))
                await asyncio.to_thread(_until, lambda: not bridge.forwarded[TOPIC].read,
                                        'the tap outlived the unsubscription')

        asyncio.run(client())


def test_a_client_on_joint_states_waits_for_the_lockstep_start():
    """Our /joint_states reader never counts among the readers arm_sim waits for."""
    import rclpy

    with _bridge_in_process(0.5) as (context, bridge, spin):
        plant = rclpy.create_node('arm_sim', context=context)  # as arm_sim: waits for one
        plant.declare_parameter('wait_for_subscribers', 1)
        publisher = plant.create_publisher(JointState, '/joint_states', 10)
        plant.create_timer(0.002, lambda: publisher.publish(JointState(name=['joint_1'])))
        # never spun: its subscription, made from the client's thread, is only seen in the graph
        observer = rclpy.create_node('observer', context=context)
        spin(plant, unspun=(observer,))

        async def client():
            url = f'ws://127.0.0.1:{bridge.port}'
            async with websockets.connect(url, subprotocols=SUBPROTOCOLS) as connection:
                channel = await _next_channel(connection, '/joint_states')
                await connection.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                    {'id': 5, 'channelId': channel['id']}]}))
                await asyncio.to_thread(
                    _until, lambda: '/arm_sim.wait_for_subscribers' in bridge.parameters,
                    "the bridge never read arm_sim's parameters")
                await asyncio.sleep(0.5)  # five discovery polls: still held back
                assert _bridge_readers(plant, '/joint_states') == []
                observer.create_subscription(JointState, '/joint_states', lambda _: None, 10)
                await _data(connection, 3, 5)
                assert len(_bridge_readers(plant, '/joint_states')) == 1

        asyncio.run(client())


def test_topic_rates_and_throttle():
    assert topic_rates(['/clock=10', '/a/b=2.5'], 100.0) == {'/clock': 10.0, '/a/b': 2.5}
    for bad in (['clock=10'], ['/clock=0'], ['/clock=x'], ['/clock=nan'], ['/clock']):
        try:
            topic_rates(bad, 100.0)
        except Exception as error:
            assert 'topic_rates' in str(error) and repr(bad[0]) in str(error)
        else:
            raise AssertionError(f'{bad} accepted')
    throttle = Throttle(100.0)
    due = [t for t in range(0, 50_000_000, 1_000_000) if throttle.due(t)]
    assert due == [0, 10_000_000, 20_000_000, 30_000_000, 40_000_000]
    # a poll that came late is served once, not in a burst
    assert throttle.due(90_000_000) and not throttle.due(91_000_000)
