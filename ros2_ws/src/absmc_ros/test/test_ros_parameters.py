"""absmc_ros.ros_parameters: set on a running node, checked, and published with its sample."""

import os
import time

import pytest
from rcl_interfaces.msg import ParameterEvent
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from absmc_common import graph
from absmc_common.parameters import Param, ParameterError
from absmc_ros.ros_parameters import accept_updates, declare_parameters, ParameterChanges

# Apart from test_sim_time's and test_recorder's choices and env.sh's 42.
_DOMAINS = [d for d in range(1, 100) if d != 42] + list(range(215, 233))
DOMAIN = _DOMAINS[(os.getpid() + 57) % len(_DOMAINS)]
SPECS = [Param('gain', [1.0], 'a gain', '1/s', low=0.0, dynamic=True),
         Param('other', [2.0], 'another gain', '1/s', low=0.0, dynamic=True),
         Param('shape', 1, 'structural', low=1, high=2)]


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


def test_changes_are_checked_applied_rolled_back_and_published_with_their_sample(context):
    node = rclpy.create_node('settable', context=context,
                             automatically_declare_parameters_from_overrides=False)
    values = declare_parameters(node, SPECS)
    applied = []

    def apply(name, value):
        if value == [13.0]:
            raise ParameterError(f'{name}: 13 is refused by the node')
        applied.append((name, value))
    changes = ParameterChanges(node, SPECS, values, lambda name: name != 'other')
    accept_updates(node, SPECS, values, apply, changes)
    listener = rclpy.create_node('listener', context=context)
    events = []
    listener.create_subscription(
        ParameterEvent, graph.TOPIC_PARAMETER_CHANGES, events.append,
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL))
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    executor.add_node(listener)
    # the start-up values, received late (transient local), of the settable specs only
    spin_until(executor, lambda: events, 'the start-up message')
    assert events[0].node == '/settable' and events[0].stamp.sec == 0
    assert [(p.name, list(p.value.double_array_value)) for p in events[0].new_parameters] \
        == [('gain', [1.0])]

    refused = node.set_parameters([Parameter('gain', value=[-1.0])])[0]
    assert not refused.successful and refused.reason == \
        'settable: gain = [-1.0] is out of range [0.0, inf] 1/s'
    fixed = node.set_parameters([Parameter('shape', value=2)])[0]
    assert fixed.reason == 'Trying to set a read-only parameter: shape.'
    # atomic: the second is refused by the node, so the first is undone
    both = node.set_parameters_atomically([Parameter('gain', value=[5.0]),
                                           Parameter('other', value=[13.0])])
    assert not both.successful and both.reason == 'other: 13 is refused by the node'
    assert applied == [('gain', [5.0]), ('gain', [1.0])]
    assert values['gain'] == [1.0] and not changes.pending

    assert node.set_parameters([Parameter('gain', value=[4.0])])[0].successful
    assert node.set_parameters([Parameter('gain', value=[3.0])])[0].successful
    assert changes.pending == {'gain': ([1.0], [3.0])}   # the first old, the last new
    changes.publish(1234, 1_234_000_000)
    spin_until(executor, lambda: len(events) == 2, 'the change')
    change = events[1]
    assert (change.stamp.sec, change.stamp.nanosec) == (1, 234_000_000)
    assert [(p.name, list(p.value.double_array_value)) for p in change.changed_parameters] \
        == [('gain', [3.0])]
    assert not changes.pending and values['gain'] == [3.0]
    # a set to the value it has is no change, nor a set and a set back before a sample
    assert node.set_parameters([Parameter('gain', value=[3.0])])[0].successful
    assert not changes.pending
    assert node.set_parameters([Parameter('gain', value=[7.0])])[0].successful
    assert node.set_parameters([Parameter('gain', value=[3.0])])[0].successful
    changes.publish(1300, 1_300_000_000)
    assert not changes.pending
    # the next message is the next real change's (one publisher, reliable: in order)
    assert node.set_parameters([Parameter('gain', value=[8.0])])[0].successful
    changes.publish(1400, 1_400_000_000)
    spin_until(executor, lambda: len(events) == 3, 'the next change')
    assert events[2].stamp.nanosec == 400_000_000
    assert list(events[2].changed_parameters[0].value.double_array_value) == [8.0]
    executor.shutdown()
    node.destroy_node()
    listener.destroy_node()
