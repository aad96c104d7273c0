# Copyright 2025 ABSMC maintainers
# Licensed under the Apache License, Version 2.0.
"""The introspection verbs of the fallback `ros2`: topic, node, param, bag.

Written for this project (ros2cli is not on PyPI); the names, arguments and output layout
follow ros2cli's (Jazzy), so that a script written against one works with the other. Built on
rclpy's graph API and the nodes' parameter services; `bag info` reads the bag with rosbags.
rclpy is imported only here, so `ros2 run` does not pay for it.

Deviations, each for want of something the real CLI has: no daemon (every call discovers the
graph itself, for at least --spin-time seconds: see QUIET_S); echo's
YAML is written by this module (rosidl_runtime_py is not on PyPI), in its layout; hz
subscribes raw with a deeper queue than ros2cli's sensor-data profile, so that a loaded
machine measures the rate rather than its own drops. Not a separate file per verb: the verbs
share the graph node and the printing helpers, and each is a few lines.
"""

import array
from collections import OrderedDict
import importlib
import math
import os
import sys
import threading
import time

import yaml

# Discovery of the whole graph goes on until it has not changed for QUIET_S: here a
# participant that missed the first announcements was seen up to 2 s after the others (the
# next ones come every few seconds). A verb about one topic or node waits for it, then for
# TARGET_QUIET_S without a change (its endpoints). Neither longer than MAX_DISCOVERY_S.
QUIET_S = 2.5
TARGET_QUIET_S = 0.5
MAX_DISCOVERY_S = 8.0
SERVICE_TIMEOUT_S = 5.0  # a parameter service that has not answered by then is an error
HZ_DEFAULT_WINDOW = 10000


class VerbError(Exception):
    """A one-line error of a verb (printed on stderr, exit status 1)."""


# --- the graph -----------------------------------------------------------------------
class GraphNode:
    """A hidden rclpy node in a context of its own; waits for discovery on entry."""

    def __init__(self, spin_time, until=None):
        self.spin_time = spin_time
        self.until = until
        self.context = None
        self.node = None
        self.executor = None

    def __enter__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context)
        # Hidden (leading underscore) like ros2cli's own node: `node list` does not show it.
        self.node = rclpy.create_node(f'_ros2cli_fallback_{os.getpid()}', context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._discover()
        return self

    def __exit__(self, *exc):
        import rclpy
        try:
            self.executor.shutdown()
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.context)

    def _snapshot(self):
        # Endpoints are discovered after their topic's name (a subscription first, say):
        # their counts are part of what must have settled.
        node = self.node
        return (tuple(sorted(node.get_node_names_and_namespaces())),
                tuple(sorted((n, tuple(t), node.count_publishers(n), node.count_subscribers(n))
                             for n, t in node.get_topic_names_and_types())))

    def _discover(self):
        start = time.monotonic()
        last, changed = self._snapshot(), start
        while True:
            self.executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            current = self._snapshot()
            if current != last:
                last, changed = current, now
            if self.until is None:
                # A graph with no other node yet is waited for longest.
                settled = len(current[0]) > 1 and now - changed >= QUIET_S
            else:
                settled = self.until(self) and now - changed >= TARGET_QUIET_S
            settled = settled or now - start >= MAX_DISCOVERY_S
            if now - start >= self.spin_time and settled:
                return

    def spin_until(self, future, timeout):
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)

    def node_names(self, include_hidden=False):
        """Fully qualified names of the nodes in the graph, sorted."""
        names = []
        for name, namespace in self.node.get_node_names_and_namespaces():
            if not include_hidden and name.startswith('_'):
                continue
            names.append(namespace.rstrip('/') + '/' + name)
        return sorted(names)

    def topics(self, include_hidden=False):
        result = []
        for name, types in sorted(self.node.get_topic_names_and_types()):
            if not include_hidden and any(p.startswith('_') for p in name.split('/')):
                continue
            result.append((name, types))
        return result

    def wait_for_node(self, node_name, timeout):
        """Whether ``node_name`` (absolute) is in the graph, waiting up to ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while node_name not in self.node_names(include_hidden=True):
            if time.monotonic() >= deadline:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True


def has_topic(name):
    """A discovery condition: ``name`` is in the graph."""
    return lambda graph: any(n == name for n, _ in graph.node.get_topic_names_and_types())


def has_node(name):
    """A discovery condition: node ``name`` (absolute or relative) is in the graph."""
    full = absolute_node_name(name)
    return lambda graph: full in graph.node_names(include_hidden=True)


def absolute_node_name(name):
    return name if name.startswith('/') else '/' + name


def split_node_name(full_name):
    namespace, _, name = full_name.rpartition('/')
    return (namespace or '/'), name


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


# --- node ------------------------------------------------------------------------------
def node_list(args):
    with GraphNode(args.spin_time) as graph:
        names = graph.node_names(args.all)
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0


def _print_names_and_types(items, include_hidden):
    lines = [f'    {name}: {", ".join(types)}' for name, types in sorted(items)
             if include_hidden or not any(p.startswith('_') for p in name.split('/'))]
    print(*lines, sep='\n')


def node_info(args):
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        full = absolute_node_name(args.node_name)
        if not graph.wait_for_node(full, 0.0):
            raise VerbError(f"Unable to find node '{args.node_name}'")
        namespace, name = split_node_name(full)
        node = graph.node
        print(full)
        hidden = args.include_hidden
        sections = (
            ('Subscribers', node.get_subscriber_names_and_types_by_node),
            ('Publishers', node.get_publisher_names_and_types_by_node),
            ('Service Servers', node.get_service_names_and_types_by_node),
            ('Service Clients', node.get_client_names_and_types_by_node),
        )
        for title, query in sections:
            print(f'  {title}:')
            _print_names_and_types(query(name, namespace), hidden)
        # Actions: rclpy offers no action graph query without rclpy.action's extension;
        # this graph has none, and the sections keep ros2cli's layout.
        for title in ('Action Servers', 'Action Clients'):
            print(f'  {title}:')
            print()
    return 0


# --- param -----------------------------------------------------------------------------
PARAMETER_TYPES = {0: 'not set', 1: 'boolean', 2: 'integer', 3: 'double', 4: 'string',
                   5: 'byte array', 6: 'boolean array', 7: 'integer array',
                   8: 'double array', 9: 'string array'}
GET_LABELS = {1: ('Boolean value is:', 'bool_value'),
              2: ('Integer value is:', 'integer_value'),
              3: ('Double value is:', 'double_value'),
              4: ('String value is:', 'string_value'),
              5: ('Byte values are:', 'byte_array_value'),
              6: ('Boolean values are:', 'bool_array_value'),
              7: ('Integer values are:', 'integer_array_value'),
              8: ('Double values are:', 'double_array_value'),
              9: ('String values are:', 'string_array_value')}


def _call(graph, srv_type, node_name, service, request):
    client = graph.node.create_client(srv_type, f'{node_name}/{service}')
    try:
        if not client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
            raise VerbError(f"Could not reach service '{node_name}/{service}'")
        future = client.call_async(request)
        graph.spin_until(future, SERVICE_TIMEOUT_S)
        if not future.done():
            raise VerbError(f"Service '{node_name}/{service}' did not answer within "
                            f'{SERVICE_TIMEOUT_S} s')
        return future.result()
    finally:
        graph.node.destroy_client(client)


def _list_names(graph, node_name, prefixes=()):
    from rcl_interfaces.srv import ListParameters
    request = ListParameters.Request(prefixes=list(prefixes))
    return sorted(_call(graph, ListParameters, node_name, 'list_parameters', request)
                  .result.names)


def _get_values(graph, node_name, names):
    from rcl_interfaces.srv import GetParameters
    return _call(graph, GetParameters, node_name, 'get_parameters',
                 GetParameters.Request(names=list(names))).values


def _describe(graph, node_name, names):
    from rcl_interfaces.srv import DescribeParameters
    return _call(graph, DescribeParameters, node_name, 'describe_parameters',
                 DescribeParameters.Request(names=list(names))).descriptors


def python_value(value):
    """The Python value of an rcl_interfaces/ParameterValue (None when not set)."""
    if value.type not in GET_LABELS:
        return None
    result = getattr(value, GET_LABELS[value.type][1])
    if isinstance(result, array.array) or type(result).__module__ == 'numpy':
        result = result.tolist()
    return list(result) if isinstance(result, (list, tuple)) else result


def _node_for_param(graph, args):
    full = absolute_node_name(args.node_name)
    if not graph.wait_for_node(full, getattr(args, 'timeout', 0.0)):
        raise VerbError('Node not found')
    return full


def param_list(args):
    with GraphNode(args.spin_time, has_node(args.node_name) if args.node_name else None) \
            as graph:
        if args.node_name:
            nodes = [_node_for_param(graph, args)]
        else:
            services = {n for n, _ in graph.node.get_service_names_and_types()}
            nodes = [n for n in graph.node_names(args.include_hidden_nodes)
                     if f'{n}/list_parameters' in services]
        for node_name in nodes:
            names = _list_names(graph, node_name, args.param_prefixes)
            if not args.node_name:
                print(f'{node_name}:')
            types = {}
            if args.param_type and names:
                types = {d.name: PARAMETER_TYPES.get(d.type, 'unknown')
                         for d in _describe(graph, node_name, names)}
            for name in names:
                print(f'  {name} (type: {types[name]})' if args.param_type else f'  {name}')
    return 0


def param_get(args):
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        node_name = _node_for_param(graph, args)
        values = _get_values(graph, node_name, [args.parameter_name])
    if not values:
        raise VerbError('Parameter not set')
    value = values[0]
    if value.type == 0:
        print('Parameter not set.')
        return 0
    label = GET_LABELS.get(value.type, (None,))[0]
    if label is None:
        raise VerbError(f"Unknown parameter type '{value.type}'")
    # Printed as rclpy holds it (array('d', [...]) for numbers), as ros2cli prints it.
    result = getattr(value, GET_LABELS[value.type][1])
    print(result if args.hide_type else f'{label} {result}')
    return 0


def param_set(args):
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import get_parameter_value
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        node_name = _node_for_param(graph, args)
        parameter = Parameter(name=args.parameter_name,
                              value=get_parameter_value(string_value=args.value))
        response = _call(graph, SetParameters, node_name, 'set_parameters',
                         SetParameters.Request(parameters=[parameter]))
    result = response.results[0]
    # As ros2cli: a refusal is reported on stderr, and the exit status stays 0.
    if result.successful:
        print('Set parameter successful' + (': ' + result.reason if result.reason else ''))
    else:
        print('Setting parameter failed' + (': ' + result.reason if result.reason else ''),
              file=sys.stderr)
    return 0


def param_describe(args):
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        node_name = _node_for_param(graph, args)
        descriptors = _describe(graph, node_name, args.parameter_names)
    for descriptor in descriptors:
        print('Parameter name:', descriptor.name)
        print('  Type:', PARAMETER_TYPES.get(descriptor.type, 'unknown'))
        if descriptor.description:
            print('  Description:', descriptor.description)
        print('  Constraints:')
        if descriptor.read_only:
            print('    Read only: true')
        ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
        if ranges:
            print('    Min value:', ranges[0].from_value)
            print('    Max value:', ranges[0].to_value)
            if ranges[0].step:
                print('    Step:', ranges[0].step)
        if descriptor.additional_constraints:
            print('    Additional constraints:', descriptor.additional_constraints)
    return 0


def param_dump(args):
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        node_name = _node_for_param(graph, args)
        names = _list_names(graph, node_name)
        values = _get_values(graph, node_name, names) if names else []
    parameters = {}
    for name, value in zip(names, values):
        # Dotted names nest, as ros2cli writes them (and as rcl reads them back).
        target = parameters
        *parents, leaf = name.split('.')
        for parent in parents:
            target = target.setdefault(parent, {})
        target[leaf] = python_value(value)
    print(yaml.dump({node_name: {'ros__parameters': parameters}}, default_flow_style=False))
    return 0


# --- bag -------------------------------------------------------------------------------
def _format_size(size):
    units = ('B', 'KiB', 'MiB', 'GiB', 'TiB')
    index = 0
    size = float(size)
    while size >= 1024 and index < 4:
        size /= 1024
        index += 1
    return f'{size:.{0 if index == 0 else 1}f} {units[index]}'


def _format_time(ns):
    seconds, fraction = divmod(int(ns), 1_000_000_000)
    local = time.localtime(seconds)
    date = time.strftime('%b ', local) + f'{local.tm_mday:2d}' + time.strftime(' %Y', local)
    return f'{date} {time.strftime("%H:%M:%S", local)}.{fraction:09d} ({seconds}.{fraction:09d})'


def bag_info(args):
    from pathlib import Path

    from rosbags.rosbag2 import Reader
    path = Path(args.bag_path)
    try:
        reader = Reader(path)
        reader.open()
    except Exception as error:  # rosbags raises several types for an unreadable bag
        raise VerbError(f"'{path}' is not a readable rosbag2 bag: "
                        f'{str(error).splitlines()[0] if str(error) else error!r}') from None
    try:
        # rosbags checked the bag; the file list and storage id are its metadata's own words.
        info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        files = info.get('relative_file_paths', [])
        size = sum((path / f).stat().st_size for f in files if (path / f).exists())
        # As recorded (rosbags' duration counts one more nanosecond).
        start = info['starting_time']['nanoseconds_since_epoch']
        duration = info['duration']['nanoseconds']
        indent = ' ' * 19
        lines = ['', 'Files:             ' + ('\n' + indent).join(files)]
        seconds, fraction = divmod(duration, 1_000_000_000)
        lines += [f'Bag size:          {_format_size(size)}',
                  f'Storage id:        {info.get("storage_identifier", "")}',
                  f'ROS Distro:        {reader.ros_distro or "unknown"}',
                  f'Duration:          {seconds}.{fraction:09d}s',
                  f'Start:             {_format_time(start)}',
                  f'End:               {_format_time(start + duration)}',
                  f'Messages:          {reader.message_count}']
        formats = {c.topic: getattr(c.ext, 'serialization_format', 'cdr')
                   for c in reader.connections}
        entries = [f'Topic: {name} | Type: {topic.msgtype} | Count: {topic.msgcount} | '
                   f'Serialization Format: {formats.get(name, "cdr")}'
                   for name, topic in sorted(reader.topics.items())]
        lines.append('Topic information: ' + ('\n' + indent).join(entries))
        lines += ['Service:           0', 'Service information: ']
        print('\n'.join(lines))
    finally:
        reader.close()
    return 0
