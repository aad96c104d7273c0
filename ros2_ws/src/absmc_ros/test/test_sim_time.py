"""absmc_ros.sim_time: one raw /clock subscription drives every node on sim time."""

import os
import time

import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMessage

from absmc_ros.sim_time import share_sim_time

# Ports below the ephemeral range, apart from test_recorder's choice and env.sh's 42.
_DOMAINS = [d for d in range(1, 100) if d != 42] + list(range(215, 233))
DOMAIN = _DOMAINS[(os.getpid() + 31) % len(_DOMAINS)]
SIM_TIME = [Parameter('use_sim_time', Parameter.Type.BOOL, True)]


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    yield context
    rclpy.try_shutdown(context=context)


def spin_until(executor, condition, what, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'{what} within {timeout} s'
        executor.spin_once(timeout_sec=0.01)


def test_one_clock_subscription_drives_every_node_on_sim_time(context):
    # The recorder comes first in the container and runs on wall time: it must neither own
    # the shared subscription nor keep the others on their own.
    wall = rclpy.create_node('wall_time_node', context=context)
    on_sim_time = [rclpy.create_node(f'sim_time_node_{i}', context=context,
                                     parameter_overrides=SIM_TIME) for i in range(3)]
    clock_node = rclpy.create_node('clock_publisher', context=context)
    nodes = [wall, *on_sim_time, clock_node]
    executor = EventsExecutor(context=context)
    try:
        for node in nodes:
            executor.add_node(node)
        publisher = clock_node.create_publisher(ClockMessage, '/clock', 10)
        spin_until(executor, lambda: publisher.get_subscription_count() == 3,
                   'three /clock subscriptions, one per node on sim time')

        assert share_sim_time([wall, *on_sim_time]) is not None
        spin_until(executor, lambda: publisher.get_subscription_count() == 1,
                   'one /clock subscription left')

        def all_follow(sec, nanosec):
            message = ClockMessage()
            message.clock.sec, message.clock.nanosec = sec, nanosec

            def following():
                publisher.publish(message)
                return all(node.get_clock().now().nanoseconds == sec * 10**9 + nanosec
                           for node in on_sim_time)
            return following
        spin_until(executor, all_follow(12, 345_000_000), 'every node at t = 12.345 s')
        # A malformed message is ignored (logged), the clocks keep their time and follow on.
        publisher.publish(b'\x00\x01\x00\x00' + bytes(3))
        for _ in range(20):
            executor.spin_once(timeout_sec=0.01)
        assert all(node.get_clock().now().nanoseconds == 12_345_000_000
                   for node in on_sim_time)
        spin_until(executor, all_follow(13, 0), 'every node at t = 13 s')
        # The wall-time node still reads the system clock (ns since 1970).
        assert wall.get_clock().now().nanoseconds > 1_000_000_000 * 1_000_000_000
    finally:
        for node in nodes:
            node.destroy_node()


def test_nothing_to_share_without_sim_time(context):
    nodes = [rclpy.create_node(f'wall_time_node_{i}', context=context) for i in range(2)]
    try:
        assert share_sim_time(nodes) is None
        assert all(not node._time_source.ros_time_is_active for node in nodes)
    finally:
        for node in nodes:
            node.destroy_node()
