"""Plant faults of issue 13, reproduced as they were found (defects 2, 3, 4; 1's plant side).

- A stray publisher's valid-looking command in the middle of a lockstep run (defect 3) must
  not desynchronise it: refused, counted in the plant status, the trace still the offline
  runner's.
- A 1e12 V command (defect 2) is clamped to the drive's supply voltage in realtime mode and
  counted; with the limit out of the way, the plant leaving its physical range is flagged.
- A trajectory node that joins late in a realtime run (defect 4: the controller then never
  published a command) must not start the clock: the run waits, then tracks.
"""

import time

import numpy as np
import pytest

from absmc_bringup import offline
from absmc_bringup.prepare import prepare
from graph_helpers import Collector, drain, in_process_domain, isolate_ros_domain

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

isolate_ros_domain()


class StatusCollector:
    """Keeps the decoded plant status messages (graph.TOPIC_PLANT_STATUS)."""

    def __init__(self, node):
        from std_msgs.msg import Float64MultiArray

        from absmc_common import graph
        from absmc_ros.ros_messages import GRAPH_QOS

        self.messages = []
        labels = graph.PLANT_STATUS_LABELS
        node.create_subscription(
            Float64MultiArray, graph.TOPIC_PLANT_STATUS,
            lambda m: self.messages.append(dict(zip(labels, m.data))), GRAPH_QOS)


def _run_graph(params, extra=None, late=(), timeout_s=180.0):
    """Spin the graph (and ``extra(context, arm)`` nodes) until arm_sim finishes.

    ``late``: node classes created only once arm_sim has waited 1 s of wall time.
    Returns (collector, status collector, arm_sim node, exit code).
    """
    import rclpy
    from rclpy.experimental import EventsExecutor

    from absmc_controller.controller_node import ControllerNode
    from arm_sim.arm_sim_node import ArmSimNode
    from ndo_observer.ndo_node import NdoNode
    from trajectory_gen.trajectory_node import TrajectoryNode

    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params)], context=context,
               domain_id=in_process_domain())
    nodes = []
    try:
        for node_class in (NdoNode, TrajectoryNode, ControllerNode):
            if node_class not in late:
                nodes.append(node_class(context=context))
        probe = rclpy.create_node('test_collector', context=context)
        nodes.append(probe)
        collector, status = Collector(probe), StatusCollector(probe)
        arm = ArmSimNode(context=context)
        nodes.append(arm)
        executor = EventsExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        if extra is not None:
            for node in extra(context, arm):
                nodes.append(node)
                executor.add_node(node)
        deadline = time.monotonic() + timeout_s
        if late:
            joined = time.monotonic() + 1.0
            while time.monotonic() < joined:
                executor.spin_once(timeout_sec=0.01)
            assert not arm._clock_started, 'the clock started without the late node'
            for node_class in late:
                nodes.append(node_class(context=context))
                executor.add_node(nodes[-1])
        executor.spin_until_future_complete(arm.finished,
                                            timeout_sec=deadline - time.monotonic())
        code = arm.finished.result() if arm.finished.done() else None
        drain(executor)
        return collector, status, arm, code
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_stray_command_mid_lockstep_run_is_refused(tmp_path):
    from std_msgs.msg import Float64MultiArray

    from absmc_common import graph
    from absmc_ros.ros_messages import GRAPH_QOS

    scenario = prepare('paper_sim', tmp_path).with_overrides({'arm_sim': {'duration': 2.0}})
    params = scenario.write_parameter_file(tmp_path / 'params.yaml')
    sent = []

    def stray(context, arm):
        import rclpy
        node = rclpy.create_node('stray_probe', context=context)
        publisher = node.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS, GRAPH_QOS)

        def maybe_publish():
            # One valid-looking command, mid-run, as the probe of the issue sent it.
            if not sent and arm.plant.step_index >= 700:
                publisher.publish(Float64MultiArray(data=[0.3]))
                sent.append(arm.plant.step_index)
        node.create_timer(0.001, maybe_publish)
        return [node]

    collector, status, arm, code = _run_graph(params, extra=stray)
    assert code == 0, f'arm_sim exit {code}: {arm.pairing_error}'
    assert sent, 'the stray probe never published'
    trace = offline.run(scenario)
    positions = np.array(collector.positions)[:, 0]
    assert positions.shape == trace.position[:, 0].shape
    np.testing.assert_allclose(positions, trace.position[:, 0], rtol=0, atol=1e-9)
    assert arm.stray_commands == 1
    final = status.messages[-1]
    assert final['complete'] == 1.0 and final['stray_commands'] == 1.0
    assert final['samples'] == 2000.0 and final['rejected_commands'] == 0.0


def _commander(period_ns, command, stamped=True):
    """A node answering every /joint_states sample with ``command`` V (stamped or not)."""

    def make(context, arm):
        import rclpy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from absmc_common import graph
        from absmc_common.cdr import CommandEncoder, JointStateDecoder
        from absmc_ros.ros_messages import GRAPH_QOS

        name = graph.NODE_CONTROLLER if stamped else 'voltage_probe'
        node = rclpy.create_node(name, context=context)
        publisher = node.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS, GRAPH_QOS)
        encoder, decoder = CommandEncoder(1), JointStateDecoder()

        def answer(raw):
            k = round(decoder.decode(raw).stamp_ns / period_ns)
            publisher.publish(encoder.encode(k, [command]) if stamped
                              else Float64MultiArray(data=[command]))
        node.create_subscription(JointState, graph.TOPIC_JOINT_STATES, answer, GRAPH_QOS,
                                 raw=True)
        return [node]
    return make


def _late_commander(period_ns, silent_until):
    """A controller that answers sample 0, then nothing before sample silent_until, then all."""

    def make(context, arm):
        import rclpy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from absmc_common import graph
        from absmc_common.cdr import CommandEncoder, JointStateDecoder
        from absmc_ros.ros_messages import GRAPH_QOS

        node = rclpy.create_node(graph.NODE_CONTROLLER, context=context)
        publisher = node.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS, GRAPH_QOS)
        encoder, decoder = CommandEncoder(1), JointStateDecoder()

        def answer(raw):
            k = round(decoder.decode(raw).stamp_ns / period_ns)
            if k == 0 or k >= silent_until:
                publisher.publish(encoder.encode(k, [0.5]))
        node.create_subscription(JointState, graph.TOPIC_JOINT_STATES, answer, GRAPH_QOS,
                                 raw=True)
        return [node]
    return make


def _plant_only(tmp_path, arm_overrides, extra):
    """A realtime run of arm_sim alone with ``extra`` nodes; (status, arm, code)."""
    import rclpy
    from rclpy.experimental import EventsExecutor

    from arm_sim.arm_sim_node import ArmSimNode

    scenario = prepare('paper_sim', tmp_path, mode='realtime')
    scenario = scenario.with_overrides({'arm_sim': arm_overrides})
    params = scenario.write_parameter_file(tmp_path / 'params.yaml')
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params)], context=context,
               domain_id=in_process_domain())
    nodes = []
    try:
        probe = rclpy.create_node('test_collector', context=context)
        nodes.append(probe)
        status = StatusCollector(probe)
        arm = ArmSimNode(context=context)
        nodes.append(arm)
        nodes += extra(context, arm)
        executor = EventsExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        executor.spin_until_future_complete(arm.finished, timeout_sec=120.0)
        code = arm.finished.result() if arm.finished.done() else None
        drain(executor)
        return status, arm, code
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_a_late_second_command_is_not_a_watchdog_from_the_start(tmp_path):
    # As found across two hosts under load: the controller's second command came later than
    # command_timeout; the run was then reported as 'the watchdog held 0 V from the start
    # (no command ever arrived)' although commands followed
    from absmc_experiment.document import run_validity

    status, arm, code = _plant_only(tmp_path, {'duration': 0.6, 'command_timeout': 0.05},
                                    _late_commander(1_000_000, 200))
    assert code == 0
    final = status.messages[-1]
    assert final['watchdog_samples'] >= 50       # it held, and counts it
    assert final['watchdog_from_start'] == 0.0   # but not for good
    assert not any('from the start' in reason for reason in run_validity(final))


def test_huge_realtime_command_is_clamped_to_the_supply(tmp_path):
    from absmc_experiment.document import plant_status_document

    status, arm, code = _plant_only(tmp_path, {'duration': 0.5},
                                    _commander(1_000_000, 1e12))
    assert code == 0
    final = status.messages[-1]
    assert final['complete'] == 1.0
    assert final['limited_commands'] > 0 and final['out_of_range_samples'] == 0.0
    np.testing.assert_array_equal(arm.applied, [48.0])
    # The paper's motor: 48 V over 0.075 ohm is 640 A at most, never 1e12 A.
    assert np.all(np.abs(arm.plant.state[2]) <= 48.0 / 0.075)
    assert plant_status_document(final)['physical_range']['ok'] is True


def test_plant_out_of_its_physical_range_is_flagged(tmp_path):
    from absmc_experiment.document import plant_status_document, plant_status_warnings

    # The limit moved out of the way (a user's choice): the plant leaves its range, here
    # a current bound of 1 kA (the default bound scales with the limit).
    overrides = {'duration': 0.3, 'command_limit': [1e13], 'current_limit': [1000.0]}
    status, arm, code = _plant_only(tmp_path, overrides, _commander(1_000_000, 1e12))
    assert code == 0
    final = status.messages[-1]
    assert final['out_of_range_samples'] > 0
    document = plant_status_document(final)
    assert document['physical_range']['ok'] is False
    assert any('physical range' in line for line in plant_status_warnings(document))


def test_unstamped_huge_command_is_a_refused_stray_in_realtime(tmp_path):
    def both(context, arm):
        return (_commander(1_000_000, 1.0)(context, arm)
                + _commander(1_000_000, 1e12, stamped=False)(context, arm))

    status, arm, code = _plant_only(tmp_path, {'duration': 0.3}, both)
    assert code == 0
    final = status.messages[-1]
    assert final['stray_commands'] > 0 and final['limited_commands'] == 0.0
    np.testing.assert_array_equal(arm.applied, [1.0])


def test_late_trajectory_node_does_not_start_a_realtime_run_without_commands(tmp_path):
    from trajectory_gen.trajectory_node import TrajectoryNode

    scenario = prepare('paper_sim', tmp_path, mode='realtime')
    scenario = scenario.with_overrides({'arm_sim': {'duration': 2.0,
                                                    'wait_for_subscribers': 2}})
    params = scenario.write_parameter_file(tmp_path / 'params.yaml')
    collector, status, arm, code = _run_graph(params, late=(TrajectoryNode,))
    assert code == 0
    final = status.messages[-1]
    assert final['watchdog_from_start'] == 0.0
    # The controller answered (the first reference was not lost): a command for most
    # samples, and the first one before the clock started.
    assert len(collector.commands) > 0.5 * final['samples']
    assert final['watchdog_samples'] < 0.5 * final['samples']
