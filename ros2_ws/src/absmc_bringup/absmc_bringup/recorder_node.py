"""The recorder node: the graph's topics into a rosbag2 bag (version 9, MCAP storage).

Usage::

    ros2 run absmc_bringup recorder --ros-args -p output:=runs/paper_sim/bag \\
        [-p topics:="[/joint_states, /motor_voltage_controller/commands]"] \\
        [-p timestamp:=receive] [-p use_sim_time:=true]

Recorded topics: ``topics`` (default: the graph's per-sample topics and /clock) and
``optional_topics`` (default: the other topics absmc_common.graph names, such as the dual
arm's poses and wrenches, the ground truth a realistic plant publishes, and the changes
``ros2 param set`` made on /parameter_changes; ``prepare`` moves the truth into ``topics``
for such a plant, so the start gate waits for it). Each is
subscribed when its first publisher appears (the graph is polled every
``discovery_period`` until every topic is subscribed), with a raw subscription (the CDR
bytes are written as received, never deserialized) and a QoS matched to the publishers:
KEEP_ALL history, RELIABLE unless a publisher is best-effort, TRANSIENT_LOCAL when every
publisher is (the graph's topics are), so a late subscription still gets the samples the
publishers keep. The publishers' QoS profiles, as the middleware
reports them, are stored as the topic's offered QoS. Log times follow
:mod:`absmc_bringup.bag_writer` (``sample`` by default: the message's stamp, else the
newest stamp received).

The sample topic (``start_gate_topic``, /joint_states) is subscribed last, once every other
topic of ``topics`` is (or after ``start_gate_timeout``; optional topics are not waited
for): arm_sim's ``wait_for_subscribers`` counts /joint_states subscribers, so a lockstep
run starts only when the recorder is subscribed to every topic, and no topic misses the
start of the run.

The node runs through absmc_ros.ros_node.run_nodes (alone, or composed in a
graph_container), on rclpy's EventsExecutor; every message is written in its callback (a
few microseconds: no queue or thread), or, with ``batch_topic``, kept and written when that
topic's message arrives (at most MAX_BATCH kept), which scripts/run_experiment.sh uses when
the recorder shares the loop's thread in a graph_container, so that it writes after each
step's command rather than before it. Measured on a loaded 2-CPU machine: 8 topics at 1, 2
and 4 kHz (8k to 32k messages/s) from KEEP_LAST 100 publishers, recorded without a loss.

SIGINT or SIGTERM stops discovery, then the messages already queued are still written
until the topics have been quiet for 0.1 s (at most ``drain_timeout``); a second signal
stops at once. A failed write ends the run. Either way the bag is closed (summary and
metadata.yaml written), one line per topic with its message count is printed, and the exit
code is 0 (1 when a write failed, 2 for a configuration error). These are the node's
``finished``, ``draining`` and ``finish`` of the run_nodes lifecycle (absmc_ros.ros_node).
"""

import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

from absmc_bringup.bag_writer import BagRecording, BagWriteError, qos_from_fields
from absmc_bringup.bag_writer import TIMESTAMP_MODES
from absmc_common import graph
from absmc_common.parameters import Param, ParameterError
from absmc_ros import ros_messages
from absmc_ros.ros_node import run_nodes
from absmc_ros.ros_parameters import declare_parameters

DEFAULT_TOPICS = [
    graph.TOPIC_CLOCK,
    graph.TOPIC_JOINT_STATES,
    graph.TOPIC_MOTOR_STATES,
    graph.TOPIC_TRUE_DISTURBANCES,
    graph.TOPIC_ESTIMATED_DISTURBANCES,
    graph.TOPIC_REFERENCE,
    graph.TOPIC_COMMANDS,
    graph.TOPIC_CONTROLLER_DIAGNOSTICS,
]


def graph_topic_names():
    """Every topic absmc_common.graph names (its TOPIC_* strings), /rosout excluded."""
    names = []
    for key, value in vars(graph).items():
        if key.startswith('TOPIC_') and isinstance(value, str) and value != '/rosout' \
                and value not in names:
            names.append(value)
    return names


# The graph's other topics (the dual arm's, for example): recorded when published, never
# waited for.
DEFAULT_OPTIONAL_TOPICS = [t for t in graph_topic_names() if t not in DEFAULT_TOPICS]

PARAMETERS = [
    Param('topics', DEFAULT_TOPICS,
          'topics to record, each subscribed when its first publisher appears'),
    Param('optional_topics', DEFAULT_OPTIONAL_TOPICS,
          'more topics to record when they are published; the start gate does not wait for '
          'them', kind='string_array'),
    Param('output', '', 'bag directory to create (must not exist); empty: '
          'recording_<YYYYmmdd-HHMMSS> in the working directory'),
    Param('storage', 'mcap', 'storage plugin of the bag', choices=('mcap',)),
    Param('timestamp', 'sample', 'log time of a message: sample = its header stamp, else the '
          'newest stamp received; receive = receive time on the node clock',
          choices=TIMESTAMP_MODES),
    Param('start_gate_topic', graph.TOPIC_JOINT_STATES,
          'subscribed only after every other requested topic (or after start_gate_timeout): '
          "arm_sim's wait_for_subscribers counts its subscribers, so a lockstep run starts "
          'only when the recorder is subscribed to everything; empty: no gate'),
    Param('start_gate_timeout', 10.0, 'longest wait for the other topics before the gate '
          'topic is subscribed anyway (steady clock)', 's', low=0.0, high=3600.0),
    Param('discovery_period', 0.1, 'period of the poll for publishers of topics not yet '
          'subscribed (steady clock)', 's', low=0.01, high=10.0),
    Param('batch_topic', '', 'empty: every message is written in its callback; a topic: '
          'messages are kept in memory and written when a message of this topic arrives '
          '(the last topic of a control step, so that writing follows the loop instead of '
          'delaying it when the recorder shares its thread)'),
    Param('drain_timeout', 1.0, 'after SIGINT/SIGTERM, longest time spent writing the '
          'messages still queued (ends earlier once the topics are quiet for 0.1 s)', 's',
          low=0.0, high=60.0),
]

QUIET_PERIOD = 0.1  # s without a message that ends the drain after a stop request
MAX_BATCH = 1000    # messages kept at most with batch_topic (its publisher may be gone)
# An MCAP chunk goes to the file at least this often (s): a recorder killed by SIGKILL
# leaves a bag that reads up to a quarter second before the kill (the fault suite: one
# killed at 0.35 s into a run had written nothing, its whole first 1 MiB chunk in memory).
CHUNK_SECONDS = 0.25


def _policy_name(policy):
    return getattr(policy, 'name', str(policy))


def offered_qos(endpoint_qos):
    """The rosbags form of a publisher's rclpy QoSProfile (see bag_writer.qos_from_fields)."""
    return qos_from_fields(
        history=_policy_name(endpoint_qos.history), depth=endpoint_qos.depth,
        reliability=_policy_name(endpoint_qos.reliability),
        durability=_policy_name(endpoint_qos.durability),
        deadline_ns=endpoint_qos.deadline.nanoseconds,
        lifespan_ns=endpoint_qos.lifespan.nanoseconds,
        liveliness=_policy_name(endpoint_qos.liveliness),
        liveliness_lease_duration_ns=endpoint_qos.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=endpoint_qos.avoid_ros_namespace_conventions)


def subscription_qos(publisher_qos):
    """A QoS compatible with every publisher: KEEP_ALL, the strongest common policies.

    Parameters
    ----------
    publisher_qos : sequence of rclpy.qos.QoSProfile
        The publishers' profiles.
    """
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in publisher_qos)
    transient = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in publisher_qos)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL, depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE))


class RecorderNode(Node):
    """Record the requested topics into a rosbag2 bag; see the module docstring.

    Attributes
    ----------
    recording : BagRecording
        The bag being written.
    failed : str or None
        Why writing stopped, after a failed write.
    finished : rclpy.task.Future
        Done with 1 when a write failed (the run then ends: run_nodes lifecycle).
    """

    def __init__(self, **kwargs):
        super().__init__(graph.NODE_RECORDER, **kwargs)
        values = declare_parameters(self, graph.COMMON_PARAMETERS + PARAMETERS)
        if not values['topics'] + values['optional_topics']:
            raise ParameterError('recorder: topics: expected at least one topic')
        self.requested = self._resolve_topics(values['topics'] + values['optional_topics'])
        required = self._resolve_topics(values['topics'])
        self.optional = [t for t in self.requested if t not in required]
        self.drain_timeout = values['drain_timeout']
        self._batch_topic = (self._resolve_topics([values['batch_topic']])[0]
                             if values['batch_topic'] else None)
        self._batch = []
        self.failed = None
        self.finished = Future()
        self.last_receive = None
        self._values = values
        self._recorded = {}
        self._subscribed_at = {}
        self._sinks = {}
        self._warned_types = set()
        self._announced = False
        output = values['output'] or time.strftime('recording_%Y%m%d-%H%M%S')
        self.recording = BagRecording(output, values['timestamp'],
                                      chunk_seconds=CHUNK_SECONDS).open()
        self._pending = list(self.requested)
        gate = values['start_gate_topic']
        self._gate_topic = self._resolve_topics([gate])[0] if gate else None
        self._gate_deadline = time.monotonic() + values['start_gate_timeout']
        self._discovery = self.create_timer(
            values['discovery_period'], self._discover,
            clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'recording {len(self.requested)} topics into {output} '
            f'(timestamp {values["timestamp"]})')
        try:
            self._discover()
        except Exception:
            self.recording.close(self.info())
            raise

    def _resolve_topics(self, names):
        topics = []
        for name in names:
            try:
                topic = self.resolve_topic_name(name)
            except Exception as error:  # rclpy raises several types for invalid names
                raise ParameterError(f'recorder: topics: invalid topic name {name!r}: '
                                     f'{error}') from None
            if topic not in topics:
                topics.append(topic)
        return topics

    # --- discovery -------------------------------------------------------------------
    def _discover(self):
        if not self._pending or not self.recording.is_open:
            return
        known = {name for name, _ in self.get_topic_names_and_types()}
        gate = self._gate_topic if self._gate_topic in self._pending else None
        for topic in [t for t in self._pending if t in known and t != gate]:
            publishers = self.get_publishers_info_by_topic(topic)
            if publishers:
                self._subscribe(topic, publishers)
        if gate is not None and gate in known:
            others = [t for t in self._pending if t != gate and t not in self.optional]
            expired = time.monotonic() >= self._gate_deadline
            if not others or expired:
                if others:
                    self.get_logger().warning(
                        f'no publisher after {self._values["start_gate_timeout"]} s on '
                        f'{", ".join(others)}; subscribing to {gate} anyway: the run may '
                        'start before they are recorded')
                publishers = self.get_publishers_info_by_topic(gate)
                if publishers:
                    self._subscribe(gate, publishers)
        if not self._pending:
            self._discovery.cancel()
            self.get_logger().info(f'subscribed to all {len(self.requested)} topics')
        elif not [t for t in self._pending if t not in self.optional] and not self._announced:
            self._announced = True
            self.get_logger().info(
                f'subscribed to all {len(self.requested) - len(self.optional)} topics; '
                f'optional topics without a publisher yet: {", ".join(self._pending)}')

    def _subscribe(self, topic, publishers):
        msgtype = publishers[0].topic_type
        same = [p for p in publishers if p.topic_type == msgtype]
        if len(same) != len(publishers) and topic not in self._warned_types:
            self._warned_types.add(topic)
            self.get_logger().warning(
                f'{topic} is published with several types; recording {msgtype} only')
        try:
            message_class = ros_messages.message_class(msgtype, BagWriteError)
            handle = self.recording.add_topic(
                topic, msgtype, [offered_qos(p.qos_profile) for p in same])
        except BagWriteError as error:
            self._pending.remove(topic)
            self.get_logger().error(f'not recording {topic}: {error}')
            return
        self._recorded[topic] = self.create_subscription(
            message_class, topic, self._callback(handle),
            subscription_qos([p.qos_profile for p in same]), raw=True)
        self._subscribed_at[topic] = time.time()
        self._pending.remove(topic)
        self.get_logger().info(f'recording {topic} ({msgtype}, {len(same)} publishers)')

    def stop_discovery(self):
        """Subscribe to nothing more."""
        self._discovery.cancel()

    def tap(self, topic, sink):
        """Hand each message of ``topic`` to ``sink`` too, or stop (``sink`` None).

        What a node composed with the recorder (the Foxglove bridge) uses instead of DDS
        readers of its own: ``sink(data)`` is called in the recorder's callback with the
        message's CDR bytes (the object that is written), after it is written or kept for
        the batch, so it must be quick and must not raise. Messages arrive only once the
        recorder subscribes to the topic.

        Parameters
        ----------
        topic : str
            A fully qualified topic name.
        sink : callable or None
            ``sink(data: bytes)``; None removes the topic's sink.

        Returns
        -------
        bool
            Whether the recorder records (or will record) ``topic``; when False, nothing is
            tapped.
        """
        if topic not in self._recorded and topic not in self._pending:
            return False
        if sink is None:
            self._sinks.pop(topic, None)
        else:
            self._sinks[topic] = sink
        return True

    # --- messages --------------------------------------------------------------------
    def _now_ns(self):
        return self.get_clock().now().nanoseconds

    def _callback(self, handle):
        write = self.recording.write
        now_ns = self._now_ns
        monotonic = time.monotonic
        sinks, topic = self._sinks, handle.topic
        if self._batch_topic is not None:
            log_time = self.recording.log_time
            batch = self._batch
            flush = handle.topic == self._batch_topic

            def on_batched_message(data):
                if self.failed is not None:
                    return
                batch.append((handle, data, log_time(handle, data, now_ns)))
                if flush or len(batch) >= MAX_BATCH:
                    self.flush()
                self.last_receive = monotonic()
                sink = sinks.get(topic)
                if sink is not None:
                    sink(data)
            return on_batched_message

        def on_message(data):
            if self.failed is not None:
                return
            try:
                write(handle, data, now_ns)
            except Exception as error:  # disk full, closed bag: stop, keep what is written
                self._fail(f'writing {handle.topic} failed: {error}')
            self.last_receive = monotonic()
            sink = sinks.get(topic)
            if sink is not None:
                sink(data)
        return on_message

    def flush(self):
        """Write the messages kept for the batch (see ``batch_topic``)."""
        write_at = self.recording.write_at
        try:
            for handle, data, log_ns in self._batch:
                write_at(handle, data, log_ns)
        except Exception as error:  # disk full, closed bag: stop, keep what is written
            self._fail(f'writing {handle.topic} failed: {error}')
        self._batch.clear()

    def _fail(self, why):
        self.failed = why
        self.get_logger().error(why)
        if not self.finished.done():
            self.finished.set_result(1)

    # --- the end (the run_nodes lifecycle: draining, then finish) ---------------------
    def draining(self, stop):
        """Whether messages may still be queued, ``stop.time`` (monotonic, s) the request.

        Discovery stops; the drain ends after a failed write, once the topics have been
        quiet for QUIET_PERIOD, or ``drain_timeout`` after the request.
        """
        self.stop_discovery()
        if self.failed is not None:
            return False
        now = time.monotonic()
        quiet_since = max(self.last_receive or stop.time, stop.time)
        return now < stop.time + self.drain_timeout and now - quiet_since < QUIET_PERIOD

    def finish(self, code):
        """Close the bag; the exit code: 1 when writing failed, else ``code``."""
        self.close()
        return 1 if self.failed is not None and code == 0 else code

    def info(self):
        """The recorder's account stored in the bag's custom data (JSON-serializable)."""
        counts = self.recording.counts()
        return {
            'requested_topics': list(self.requested),
            'subscribed_topics': {
                topic: {'type': self.recording.topics[topic].msgtype,
                        'subscribed_at_unix_s': self._subscribed_at[topic]}
                for topic in self._recorded},
            'missing_topics': [t for t in self.requested
                               if t not in self._recorded and t not in self.optional],
            'optional_topics_not_published': [t for t in self.optional
                                              if t not in self._recorded],
            'received_counts': counts,
            'timestamp': self.recording.timestamp,
            'use_sim_time': bool(self.get_parameter('use_sim_time').value),
            'error': self.failed,
        }

    def close(self):
        """Close the bag (safe to call twice); print one count line per topic."""
        if not self.recording.is_open:
            return self.recording.counts()
        self.stop_discovery()
        if self.failed is None:
            self.flush()
        try:
            counts = self.recording.close(self.info())
        except Exception as error:  # disk full: say so on one line, the bag is incomplete
            self.failed = f'closing {self.recording.path} failed: {error}'
            print(f'recorder: error: {self.failed}', file=sys.stderr, flush=True)
            return self.recording.counts()
        for topic in self.requested:
            if topic in counts:
                print(f'recorder: {topic}: {counts[topic]} messages', flush=True)
            elif topic not in self.optional:
                print(f'recorder: {topic}: never published, not recorded', flush=True)
        print(f'recorder: wrote {self.recording.path} ({sum(counts.values())} messages)',
              flush=True)
        return counts

    def destroy_node(self):
        """Close the bag, then destroy the node."""
        self.close()
        return super().destroy_node()


def main(args=None):
    """Run the recorder until SIGINT/SIGTERM or a failed write; return the exit code."""
    return run_nodes([RecorderNode], args, label='recorder')


if __name__ == '__main__':
    sys.exit(main())
