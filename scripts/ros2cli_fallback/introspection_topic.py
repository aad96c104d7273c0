# Copyright 2025 ABSMC maintainers
# Licensed under the Apache License, Version 2.0.
"""The topic verbs of the fallback `ros2`: topic list, info, echo and hz.

Beside ros2_introspection.py (the graph node these verbs share); echo's YAML is written
here, in rosidl_runtime_py's layout.
"""

import array
from collections import OrderedDict
import importlib
import math
import sys
import threading

from ros2_introspection import GraphNode, has_topic, VerbError
import yaml


def message_class(type_name):
    """The Python class of 'pkg/msg/Name' (or 'pkg/Name'), or VerbError."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise VerbError('The passed message type is invalid')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError):
        raise VerbError(f"The message type '{type_name}' is invalid") from None


def adapted_qos(graph, topic, depth=10):
    """A QoS that matches every publisher of ``topic``, as ros2cli's echo chooses it."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    infos = graph.node.get_publishers_info_by_topic(topic)
    reliable = bool(infos) and all(
        i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    transient = bool(infos) and all(
        i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE))


def topic_type(graph, topic):
    for name, types in graph.topics(include_hidden=True):
        if name == topic:
            if len(types) > 1:
                raise VerbError(f"Cannot echo topic '{topic}', as it contains more than one "
                                f"type: [{', '.join(types)}]")
            return types[0]
    return None


# --- YAML of a message, in rosidl_runtime_py's layout -----------------------------------
class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(OrderedDict, lambda dumper, data: dumper.represent_mapping(
    'tag:yaml.org,2002:map', data.items()))


def _to_plain(value):
    if hasattr(value, 'get_fields_and_field_types'):
        return message_to_ordereddict(value)
    if isinstance(value, array.array) or type(value).__module__ == 'numpy':
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_to_plain(v) for v in value]
    if isinstance(value, bytes):
        return list(value)
    return value


def message_to_ordereddict(message):
    return OrderedDict((name, _to_plain(getattr(message, name)))
                       for name in message.get_fields_and_field_types())


def message_to_yaml(message):
    return yaml.dump(message_to_ordereddict(message), Dumper=_Dumper, allow_unicode=True,
                     width=sys.maxsize, default_flow_style=False)


# --- topic -----------------------------------------------------------------------------
def topic_list(args):
    with GraphNode(args.spin_time) as graph:
        topics = graph.topics(args.include_hidden_topics)
        if args.count_topics:
            print(len(topics))
            return 0
        for name, types in topics:
            print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def topic_info(args):
    # The counts need the whole graph (a topic is known from its first endpoint).
    with GraphNode(args.spin_time) as graph:
        for name, types in graph.topics(include_hidden=True):
            if name == args.topic_name:
                break
        else:
            raise VerbError(f"Unknown topic '{args.topic_name}'")
        end = '\n\n' if args.verbose else '\n'
        print(f'Type: {types[0] if len(types) == 1 else types}', end=end)
        node = graph.node
        print(f'Publisher count: {node.count_publishers(name)}', end=end)
        if args.verbose:
            for info in node.get_publishers_info_by_topic(name):
                print(info, end=end)
        print(f'Subscription count: {node.count_subscribers(name)}', end=end)
        if args.verbose:
            for info in node.get_subscriptions_info_by_topic(name):
                print(info, end=end)
    return 0


def _field_path(field):
    return [part for part in field.split('.') if part] if field else []


def topic_echo(args):
    with GraphNode(args.spin_time, has_topic(args.topic_name)) as graph:
        type_name = args.message_type or topic_type(graph, args.topic_name)
        if type_name is None:
            raise VerbError('Could not determine the type for the passed topic')
        cls = message_class(type_name)
        fields = _field_path(args.field)
        done = []
        from rclpy.task import Future
        finished = Future()

        def on_message(message):
            value = message
            for part in fields:
                try:
                    value = getattr(value, part)
                except AttributeError as error:
                    done.append(f"Invalid field '{args.field}': {error}")
                    finished.set_result(None)
                    return
            if hasattr(value, 'get_fields_and_field_types'):
                sys.stdout.write(message_to_yaml(value) + '---\n')
            else:
                sys.stdout.write(f'{value}\n---\n')
            sys.stdout.flush()
            if args.once and not finished.done():
                finished.set_result(None)
        graph.node.create_subscription(cls, args.topic_name, on_message,
                                       adapted_qos(graph, args.topic_name))
        while not finished.done():
            graph.spin_until(finished, 1.0)
        if done:
            raise VerbError(done[0])
    return 0


class RateMeter:
    """ros2cli's hz statistics: intervals between receipts over the last ``window``."""

    def __init__(self, window):
        self.window = window
        self.times = []
        self.last_ns = None
        self.last_printed_ns = 0

    def add(self, now_ns):
        if self.last_ns is not None and now_ns >= self.last_ns:
            self.times.append(now_ns - self.last_ns)
            if len(self.times) > self.window:
                del self.times[:len(self.times) - self.window]
        elif self.last_ns is not None:
            self.times = []  # the clock went back (sim time reset)
        self.last_ns = now_ns

    def report(self):
        """The report line, once a second of receipts after the last one; else None."""
        if not self.times:
            return None
        if self.last_printed_ns == 0:
            self.last_printed_ns = self.last_ns
            return None
        if self.last_ns < self.last_printed_ns + 1_000_000_000:
            return None
        self.last_printed_ns = self.last_ns
        n = len(self.times)
        mean = sum(self.times) / n
        rate = 1e9 / mean if mean > 0 else 0.0
        std_dev = math.sqrt(sum((x - mean) ** 2 for x in self.times) / n)
        return (f'average rate: {rate:.3f}\n\tmin: {min(self.times) * 1e-9:.3f}s '
                f'max: {max(self.times) * 1e-9:.3f}s std dev: {std_dev * 1e-9:.5f}s '
                f'window: {n}')


def topic_hz(args):
    from rclpy.clock import Clock, ClockType
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    with GraphNode(args.spin_time, has_topic(args.topic_name)) as graph:
        type_name = None
        while type_name is None:  # ros2cli's hz waits for the topic to be published
            type_name = topic_type(graph, args.topic_name)
            if type_name is None:
                graph.executor.spin_once(timeout_sec=0.1)
        cls = message_class(type_name)
        meter = RateMeter(args.window_size)
        clock = (Clock(clock_type=ClockType.SYSTEM_TIME) if args.use_wtime
                 else graph.node.get_clock())
        lock = threading.Lock()

        def on_message(_):
            with lock:
                meter.add(clock.now().nanoseconds)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                         reliability=ReliabilityPolicy.BEST_EFFORT)
        graph.node.create_subscription(cls, args.topic_name, on_message, qos, raw=True)
        while True:
            graph.executor.spin_once(timeout_sec=0.1)
            with lock:
                line = meter.report()
            if line is not None:
                print(line, flush=True)
