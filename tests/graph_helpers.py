"""Helpers for the tests that run the node graph: domain isolation, in-process graphs."""

import os

import numpy as np


def isolate_ros_domain():
    """Give this test process a DDS domain of its own, so concurrent runs never cross-talk.

    Fast DDS allows domain ids 0..232 on Linux; 100..199 stays clear of the default 0 and of
    the 42 that scripts/env.sh sets for interactive use.
    """
    os.environ['ROS_DOMAIN_ID'] = str(100 + os.getpid() % 100)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return int(os.environ['ROS_DOMAIN_ID'])


def subprocess_environment():
    """Environment for graphs started as subprocesses: a domain apart from this process's.

    Nodes this test process created (in-process graphs) may outlive their test inside the
    DDS layer, with transient-local history; a graph in another domain never sees them.
    """
    environment = dict(os.environ)
    environment['ROS_DOMAIN_ID'] = str(100 + (os.getpid() + 50) % 100)
    environment.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return environment


_IN_PROCESS_GRAPHS = [0]


def in_process_domain():
    """A DDS domain for one in-process graph (rclpy.init(domain_id=...)), new on each call.

    A graph whose test failed can outlive it in the DDS layer (the traceback keeps its
    objects), with transient-local history that a later graph in the same domain would
    receive; 1..99, apart from the subprocess domains (100..199) and the default 0.
    """
    _IN_PROCESS_GRAPHS[0] += 1
    return 1 + (os.getpid() * 7 + _IN_PROCESS_GRAPHS[0]) % 99


def drain(executor, seconds=0.2):
    """Spin a little more: what the last sample sent is still queued for the others."""
    import time
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)


class Collector:
    """Subscribes to the graph's per-sample topics and keeps every message's data."""

    def __init__(self, node):
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from absmc_common import graph
        from absmc_ros.ros_messages import GRAPH_QOS, stamp_to_ns

        self.stamps = []
        self.positions = []
        self.commands = []
        self.references = []
        self._stamp_to_ns = stamp_to_ns

        def on_joints(message):
            self.stamps.append(stamp_to_ns(message.header.stamp))
            self.positions.append(np.array(message.position))

        node.create_subscription(JointState, graph.TOPIC_JOINT_STATES, on_joints, GRAPH_QOS)
        node.create_subscription(Float64MultiArray, graph.TOPIC_COMMANDS,
                                 lambda m: self.commands.append(np.array(m.data)), GRAPH_QOS)
        node.create_subscription(Float64MultiArray, graph.TOPIC_REFERENCE,
                                 lambda m: self.references.append(np.array(m.data)), GRAPH_QOS)


def run_in_process(params_file, timeout_s=120.0):
    """Spin the four nodes and a collector in one EventsExecutor until arm_sim finishes.

    Returns
    -------
    tuple
        (collector, arm_sim node, controller node, arm_sim's exit code).
    """
    import rclpy
    from rclpy.experimental import EventsExecutor

    from absmc_controller.controller_node import ControllerNode
    from arm_sim.arm_sim_node import ArmSimNode
    from ndo_observer.ndo_node import NdoNode
    from trajectory_gen.trajectory_node import TrajectoryNode

    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params_file)], context=context,
               domain_id=in_process_domain())
    try:
        nodes = []
        for node_class in (NdoNode, TrajectoryNode, ControllerNode):
            nodes.append(node_class(context=context))
        probe = rclpy.create_node('test_collector', context=context)
        collector = Collector(probe)
        arm = ArmSimNode(context=context)
        executor = EventsExecutor(context=context)
        for node in nodes + [probe, arm]:
            executor.add_node(node)
        executor.spin_until_future_complete(arm.finished, timeout_sec=timeout_s)
        code = arm.finished.result() if arm.finished.done() else None
        drain(executor)
        controller = nodes[2]
        for node in nodes + [probe, arm]:
            node.destroy_node()
        return collector, arm, controller, code
    finally:
        rclpy.try_shutdown(context=context)
