"""Live view: the graph's topics on the Foxglove WebSocket protocol (foxglove-sdk).

The protocol's v1 message set, under the subprotocol name foxglove-sdk 0.30 accepts,
``foxglove.sdk.v1`` (that of every foxglove-sdk server, which the Foxglove app connects to);
a client that offers only the older name ``foxglove.websocket.v1`` is refused (HTTP 400).

Usage::

    ros2 run absmc_bringup foxglove_bridge [--ros-args -p host:=127.0.0.1 -p port:=8765 \\
        -p max_rate:=50.0 -p topic_rates:="[/clock=10.0]"]

then open ws://127.0.0.1:8765 in the Foxglove app (layout: docs/foxglove_layout.json), or
`scripts/run_experiment.sh SCENARIO --live`, which starts it with the graph.

Every topic with a publisher is advertised as a channel (found by a poll every
``discovery_period``), with its ros2msg schema and message encoding cdr; the bytes are
forwarded as received, never deserialised. A topic is read only while a client subscribes
to its channel: the first subscription creates a best-effort reader of depth 1 on a node that
no executor spins, the last unsubscription (or disconnection) destroys it, so a channel
nobody watches costs the publishers and this process nothing. Decimation without a Python
call per message: a steady timer takes the newest message of each read topic that is due (at
most ``max_rate`` Hz, or the topic's entry in ``topic_rates``); the messages in between are
overwritten in the reader's one-deep history, never copied to Python. So the 1 kHz loop pays
one more best-effort delivery per message of a watched topic, and this process a few hundred
takes per second, whatever the loop's rate. Composed with the recorder (graph_container
``--nodes recorder,foxglove_bridge``, as ``--live`` runs it), the bridge reads the topics the
recorder records from the recorder's own callbacks instead (RecorderNode.tap: the newest
message's bytes kept, one assignment per message), so those cost no reader at all. The log
time of a forwarded message is the wall time it was taken; docs/foxglove_layout.json plots
over it (receive time). The run does not wait for the bridge; a client's /joint_states
subscription is served once the lockstep start can no longer count our reader among those
it waits for (:meth:`_start_is_safe`; a tapped /joint_states has no reader to count).

Seen with foxglove-sdk 0.30.3 on a loaded machine: a subscription that a client sends within
moments of a channel's advertisement can reach the server before the channel does ("attempted
to subscribe to unknown channel" in the log, no data); subscribing again, or connecting once
the graph runs, works.

Parameters (protocol capability ``parameters``): the graph nodes' parameters, read through
their parameter services every ``parameter_period`` and served as ``/node.name``; they are
read-only here (a set request is answered with the current values).
"""

import threading
import time

import foxglove
from foxglove.websocket import Capability
from rcl_interfaces.srv import GetParameters, ListParameters
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from absmc_bringup.errors import BringupError
from absmc_bringup.live_view import MESSAGE_ENCODING, ros2msg_schema, SCHEMA_ENCODING
from absmc_bringup.live_view import Throttle, topic_rates
from absmc_common import graph
from absmc_common.parameters import Param
from absmc_ros import ros_messages
from absmc_ros.ros_node import run_node
from absmc_ros.ros_parameters import declare_parameters

NODE_NAME = 'foxglove_bridge'

PARAMETERS = [
    Param('host', '127.0.0.1', 'address the WebSocket server listens on (0.0.0.0: every '
          'interface; the protocol has no authentication)'),
    Param('port', 8765, 'TCP port of the WebSocket server (0: any free port, logged)',
          low=0, high=65535),
    # 50 Hz: a point every 20 ms of a plot, enough for the loop's transients and tracking,
    # at half the forwarding cost of 100 Hz (docs/live_view.md); the bag keeps every sample.
    Param('max_rate', 50.0, 'highest rate at which a topic is forwarded to the clients '
          '(wall clock)', 'Hz', low=0.1, high=100000.0),
    Param('topic_rates', ['/clock=10.0'], 'per-topic rates instead of max_rate, as '
          '/TOPIC=HZ entries (a list given replaces this default)', kind='string_array'),
    Param('discovery_period', 0.5, 'period of the poll for new topics (steady clock)', 's',
          low=0.01, high=60.0),
    Param('parameter_period', 5.0, "period at which the nodes' parameters are read for the "
          'clients (0: never)', 's', low=0.0, high=3600.0),
]

# Best effort and volatile: matches any publisher, and never makes one wait or resend.
READER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)


class _Forwarded:
    __slots__ = ('channel', 'message_class', 'subscription', 'tapped', 'latest', 'throttle')

    def __init__(self, channel, message_class, throttle):
        self.channel = channel
        self.message_class = message_class
        self.subscription = None  # while no client subscribes to the channel
        self.tapped = False  # read through the recorder's tap instead of a reader
        self.latest = None  # the newest tapped message not yet forwarded
        self.throttle = throttle

    @property
    def read(self):
        return self.subscription is not None or self.tapped

    def keep(self, data):
        # the recorder's sink: once per message, so nothing but an assignment
        self.latest = data


class _Listener(foxglove.websocket.ServerListener):
    """The server's callbacks (its own thread): subscriptions, parameters from a cache.

    Which clients subscribe to which topic is kept here, under a lock; the bridge's poll
    (the executor's thread) creates and destroys the readers to match (rclpy entities are
    made in the thread that uses them).
    """

    def __init__(self, bridge):
        self.bridge = bridge
        self.lock = threading.Lock()
        self.watchers = {}  # topic -> ids of the clients subscribed to its channel
        self.changed = False

    def on_subscribe(self, client, channel):
        with self.lock:
            self.watchers.setdefault(channel.topic, set()).add(client.id)
            self.changed = True

    def on_unsubscribe(self, client, channel):
        with self.lock:
            clients = self.watchers.get(channel.topic, set())
            clients.discard(client.id)
            if not clients:
                self.watchers.pop(channel.topic, None)
            self.changed = True

    def watched(self):
        """The topics with a subscribed client, or None when nothing changed since the last
        call."""
        with self.lock:
            if not self.changed:
                return None
            self.changed = False
            return set(self.watchers)

    def on_get_parameters(self, client, param_names, request_id=None):
        cache = dict(self.bridge.parameters)
        names = param_names or sorted(cache)
        return [foxglove.Parameter(name, value=cache[name]) for name in names
                if name in cache]

    def on_set_parameters(self, client, parameters, request_id=None):
        return self.on_get_parameters(client, [p.name for p in parameters], request_id)


class FoxgloveBridgeNode(Node):
    """Serve the graph's topics to Foxglove clients; see the module docstring.

    Parameters
    ----------
    recorder : absmc_bringup.recorder_node.RecorderNode, optional
        A recorder in the same process and executor: the topics it records are read from
        its callbacks (its ``tap``), the others by readers of the bridge's own.
    **kwargs
        Passed to rclpy.node.Node.

    Attributes
    ----------
    forwarded : dict
        Topic -> what forwards it (channel, message class, subscription or None while no
        client subscribes to the channel or while it is tapped from the recorder, throttle).
    parameters : dict
        '/node.parameter' -> value, as last read.
    port : int
        The port the server listens on.
    """

    def __init__(self, recorder=None, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._recorder = recorder
        values = declare_parameters(self, PARAMETERS)
        self.rates = topic_rates(values['topic_rates'], values['max_rate'])
        self.default_rate = values['max_rate']
        self.forwarded = {}
        self.parameters = {}
        self._skipped = set()
        self._parameter_clients = {}
        self._parameters_asked = set()
        self._parameter_period = values['parameter_period']
        # Never spun: its subscriptions are only taken from, by the poll timer.
        self._readers = rclpy.create_node(f'_{NODE_NAME}_readers', context=self.context,
                                          start_parameter_services=False)
        self._sdk_context = foxglove.Context()
        self._listener = _Listener(self)
        capabilities = [Capability.Parameters] if values['parameter_period'] > 0 else []
        try:
            self.server = foxglove.start_server(
                name='absmc', host=values['host'], port=values['port'],
                capabilities=capabilities, server_listener=self._listener,
                supported_encodings=[MESSAGE_ENCODING], context=self._sdk_context)
        except Exception as error:  # the SDK raises its own types (address in use, ...)
            self._readers.destroy_node()
            raise BringupError(f'cannot serve on {values["host"]}:{values["port"]}: '
                               f'{error}') from None
        self.port = self.server.port
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(values['discovery_period'], self._discover, clock=steady)
        fastest = max([self.default_rate] + list(self.rates.values()))
        # Runs only while a topic is read (a client subscribed); the discovery timer
        # notices the first subscription (within discovery_period).
        self._poll_timer = self.create_timer(1.0 / fastest, self._poll, clock=steady)
        self._poll_timer.cancel()
        ros2msg_schema('std_msgs/msg/Header')  # the type store's load (0.3 s), not mid-run
        if values['parameter_period'] > 0:
            self.create_timer(values['parameter_period'], self._read_parameters, clock=steady)
        self.get_logger().info(
            f'serving ws://{values["host"]}:{self.port} (subprotocol foxglove.sdk.v1), topics at '
            f'most {self.default_rate} Hz' + ''.join(f', {t} {r} Hz'
                                                     for t, r in self.rates.items()))
        self._discover()

    # --- topics --------------------------------------------------------------------------
    def _discover(self):
        if self._parameter_period > 0:
            self._read_parameters(new_only=True)  # a new node's, without waiting a period
        for topic, types in self.get_topic_names_and_types():
            if topic in self.forwarded or topic in self._skipped or len(types) != 1:
                continue
            if not self.count_publishers(topic) or not self._foreign_publisher(topic):
                continue
            try:
                name, schema = ros2msg_schema(types[0])
                message_class = ros_messages.message_class(types[0], BringupError)
            except BringupError as error:
                self._skipped.add(topic)
                self.get_logger().warning(f'not forwarding {topic}: {error}')
                continue
            channel = foxglove.Channel(
                topic, schema=foxglove.Schema(name=name, encoding=SCHEMA_ENCODING,
                                              data=schema),
                message_encoding=MESSAGE_ENCODING, context=self._sdk_context)
            self.forwarded[topic] = _Forwarded(
                channel, message_class, Throttle(self.rates.get(topic, self.default_rate)))
            self.get_logger().info(f'advertising {topic} ({types[0]})')
        self._follow_clients()

    def _foreign_publisher(self, topic):
        # This node's own /rosout and /parameter_events are the graph's too; what it
        # publishes itself is not worth a channel, the others' are.
        return any(info.node_name != NODE_NAME
                   for info in self.get_publishers_info_by_topic(topic))

    def _follow_clients(self):
        """A reader for each topic with a subscribed client, none for the others."""
        watched = self._listener.watched()
        if watched is None:
            return
        again = not watched <= set(self.forwarded)
        for topic, forwarded in self.forwarded.items():
            if topic in watched and not forwarded.read:
                if self._recorder is not None and self._recorder.tap(topic, forwarded.keep):
                    forwarded.tapped = True
                    self.get_logger().info(f"reading {topic} from the recorder's callback "
                                           '(a client subscribed)')
                    continue
                if topic == graph.TOPIC_JOINT_STATES and not self._start_is_safe():
                    again = True
                    continue
                forwarded.subscription = self._readers.create_subscription(
                    forwarded.message_class, topic, lambda _: None, READER_QOS, raw=True)
                self.get_logger().info(f'reading {topic} (a client subscribed)')
            elif topic not in watched and forwarded.read:
                if forwarded.tapped:
                    self._recorder.tap(topic, None)
                    forwarded.tapped, forwarded.latest = False, None
                else:
                    self._readers.destroy_subscription(forwarded.subscription)
                    forwarded.subscription = None
                self.get_logger().info(f'no longer reading {topic} (no client subscribed)')
        if any(forwarded.read for forwarded in self.forwarded.values()):
            if self._poll_timer.is_canceled():
                self._poll_timer.reset()
        elif not self._poll_timer.is_canceled():
            self._poll_timer.cancel()
        if again:
            # subscribed between a channel's creation and its entry here, or held back
            with self._listener.lock:
                self._listener.changed = True

    def _start_is_safe(self):
        """Whether a /joint_states reader of ours can no longer start a lockstep run early.

        arm_sim starts once ``wait_for_subscribers`` readers of /joint_states matched: ours
        must not stand in for one of the loop's or the recorder's that is still to come
        (they would miss the first samples). So ours waits until the graph has that many
        others; with arm_sim's parameter not read yet, it waits for it.
        """
        if not any(info.node_name == graph.NODE_ARM_SIM
                   for info in self.get_publishers_info_by_topic(graph.TOPIC_JOINT_STATES)):
            return True  # another publisher (a bag's player): nothing waits for readers
        if self._parameter_period <= 0:
            return True  # parameters not read: no way to tell (documented)
        needed = self.parameters.get(f'/{graph.NODE_ARM_SIM}.wait_for_subscribers')
        if needed is None:
            return False
        others = [info for info in self.get_subscriptions_info_by_topic(
            graph.TOPIC_JOINT_STATES) if info.node_name != self._readers.get_name()]
        return len(others) >= needed

    def _poll(self):
        self._follow_clients()
        now = time.monotonic_ns()
        for forwarded in self.forwarded.values():
            if not forwarded.read or not forwarded.throttle.due(now):
                continue
            subscription = forwarded.subscription
            if subscription is None:
                data, forwarded.latest = forwarded.latest, None
            else:
                with subscription.handle:
                    taken = subscription.handle.take_message(subscription.msg_type, True)
                data = taken[0] if taken is not None else None
            if data is not None:
                forwarded.channel.log(data, log_time=time.time_ns())

    # --- parameters ----------------------------------------------------------------------
    def _read_parameters(self, new_only=False):
        own = {f'/{NODE_NAME}'}
        for name, namespace in self.get_node_names_and_namespaces():
            full = namespace.rstrip('/') + '/' + name
            if name.startswith('_') or full in own:
                continue
            if new_only and full in self._parameters_asked:
                continue
            if full not in self._parameter_clients:
                # made once: each client is four DDS endpoints announced to every process
                self._parameter_clients[full] = (
                    self.create_client(ListParameters, f'{full}/list_parameters'),
                    self.create_client(GetParameters, f'{full}/get_parameters'))
            lister, getter = self._parameter_clients[full]
            if not lister.service_is_ready() or not getter.service_is_ready():
                continue  # not matched yet: tried again at the next discovery
            self._parameters_asked.add(full)
            lister.call_async(ListParameters.Request()).add_done_callback(
                lambda future, node=full, getter=getter: self._got_names(node, getter, future))

    def _got_names(self, node, getter, future):
        names = list(future.result().result.names) if future.result() else []
        if names:
            getter.call_async(GetParameters.Request(names=names)).add_done_callback(
                lambda f: self._got_values(node, names, f))

    def _got_values(self, node, names, future):
        if future.result() is None:
            return
        for name, value in zip(names, future.result().values):
            plain = _parameter_value(value)
            if plain is not None and plain != []:  # an empty list has no type to send
                self.parameters[f'{node}.{name}'] = plain

    def destroy_node(self):
        """Stop the server, then destroy the readers and the node."""
        self.server.stop()
        self._readers.destroy_node()
        return super().destroy_node()


_VALUE_FIELDS = {1: 'bool_value', 2: 'integer_value', 3: 'double_value', 4: 'string_value',
                 6: 'bool_array_value', 7: 'integer_array_value', 8: 'double_array_value',
                 9: 'string_array_value'}


def _parameter_value(value):
    """A native Python value of an rcl_interfaces/ParameterValue (None: not served)."""
    field = _VALUE_FIELDS.get(value.type)
    if field is None:
        return None
    result = getattr(value, field)
    if hasattr(result, 'tolist'):
        result = result.tolist()
    return list(result) if isinstance(result, (list, tuple)) else result


def main(args=None):
    return run_node(FoxgloveBridgeNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
