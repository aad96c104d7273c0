# Copyright 2025 ABSMC maintainers
# Licensed under the Apache License, Version 2.0.
"""The introspection verbs of the fallback `ros2`: topic, node, param, bag.

Written for this project (ros2cli is not on PyPI); the names, arguments and output layout
follow ros2cli's (Jazzy), so that a script written against one works with the other. Built on
rclpy's graph API and the nodes' parameter services; `bag info` reads the bag with rosbags.
rclpy is imported only here, so `ros2 run` does not pay for it.

Deviations, each for want of something the real CLI has: no daemon (every call discovers the
graph itself, for at least --spin-time seconds: see QUIET_S); echo's
YAML is written by this project (rosidl_runtime_py is not on PyPI), in its layout; hz
subscribes raw with a deeper queue than ros2cli's sensor-data profile, so that a loaded
machine measures the rate rather than its own drops.

This module holds what the verbs share (the graph node, discovery conditions, VerbError)
and finds a verb's function (:func:`verb`); the verbs are in the modules beside it:
introspection_topic.py (topic), introspection_node_param.py (node, param) and
introspection_bag.py (bag).
"""

import importlib
import os
import time

# Discovery of the whole graph goes on until it has not changed for QUIET_S: here a
# participant that missed the first announcements was seen up to 2 s after the others (the
# next ones come every few seconds). A verb about one topic or node waits for it, then for
# TARGET_QUIET_S without a change (its endpoints). Neither longer than MAX_DISCOVERY_S.
QUIET_S = 2.5
TARGET_QUIET_S = 0.5
MAX_DISCOVERY_S = 8.0
SERVICE_TIMEOUT_S = 5.0  # a parameter service that has not answered by then is an error
HZ_DEFAULT_WINDOW = 10000


# the module of each verb group, beside this one (imported when one of its verbs runs)
VERB_MODULES = {'topic': 'introspection_topic', 'node': 'introspection_node_param',
                'param': 'introspection_node_param', 'bag': 'introspection_bag'}


class VerbError(Exception):
    """A one-line error of a verb (printed on stderr, exit status 1)."""


def verb(name):
    """The function of a verb, ``<group>_<verb>`` ('topic_echo', 'param_get', ...)."""
    return getattr(importlib.import_module(VERB_MODULES[name.split('_')[0]]), name)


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
