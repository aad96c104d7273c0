"""The node graph in one process: all nodes in one EventsExecutor, spun by the test.

Lockstep runs must track paper_sim as the offline runner does, and equal it sample by
sample; bad commands sent to a running plant are rejected, counted and never applied.
"""

import numpy as np
import pytest

from absmc_bringup import offline
from absmc_bringup.prepare import prepare
from absmc_controller.controllers import CONTROLLER_TYPES
from graph_helpers import in_process_domain, isolate_ros_domain, run_in_process

# Runs node graphs: the full tier only (scripts/test.sh --quick leaves it out).
pytestmark = pytest.mark.slow

isolate_ros_domain()


def _graph_run(tmp_path, controller, duration):
    scenario = prepare('paper_sim', tmp_path, controller=controller)
    scenario = scenario.with_overrides({'arm_sim': {'duration': duration}})
    params = scenario.write_parameter_file(tmp_path / 'params.yaml')
    collector, arm, node, code = run_in_process(params)
    assert code == 0, 'arm_sim did not finish the run'
    return scenario, collector, arm, node


def test_lockstep_graph_tracks_paper_sim(tmp_path):
    scenario, collector, arm, _ = _graph_run(tmp_path, 'absmc', 20.0)
    stamps = np.array(collector.stamps)
    assert stamps.size == 20000
    assert np.all(np.diff(stamps) == 1_000_000), 'stamps must advance by exactly 1 ms'
    t = stamps * 1e-9
    q = np.array(collector.positions)[:, 0]
    error = q - np.sin(t)
    window = t >= 5.0
    assert np.max(np.abs(error[window])) <= 5e-4
    assert len(collector.commands) == 20000
    assert arm.rejected_commands == 0


@pytest.mark.parametrize('controller', CONTROLLER_TYPES)
def test_lockstep_graph_equals_offline_runner(tmp_path, controller):
    scenario, collector, _, _ = _graph_run(tmp_path, controller, 3.0)
    trace = offline.run(scenario)
    graph_q = np.array(collector.positions)[:, 0]
    graph_u = np.array(collector.commands)[:, 0]
    assert graph_q.shape == trace.position[:, 0].shape
    np.testing.assert_allclose(graph_q, trace.position[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(graph_u, trace.command[:, 0], rtol=0, atol=1e-9)


def test_running_plant_rejects_bad_commands(tmp_path):
    import rclpy
    from rclpy.experimental import EventsExecutor
    from std_msgs.msg import Float64MultiArray

    from absmc_common import graph
    from absmc_common.cdr import CommandEncoder
    from absmc_ros.ros_messages import GRAPH_QOS
    from arm_sim.arm_sim_node import ArmSimNode

    scenario = prepare('paper_sim', tmp_path)
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(tmp_path / 'params.yaml')],
               context=context, domain_id=in_process_domain())
    created = []
    try:
        arm = ArmSimNode(context=context)
        # The plant waits for the controller's command publisher, and applies stamped commands.
        sender = rclpy.create_node(graph.NODE_CONTROLLER, context=context)
        created = [arm, sender]
        publisher = sender.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS, GRAPH_QOS)
        executor = EventsExecutor(context=context)
        executor.add_node(arm)
        executor.add_node(sender)

        def spin_until(condition, timeout=10.0):
            import time
            deadline = time.monotonic() + timeout
            while not condition() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            return condition()

        assert spin_until(lambda: arm._started and publisher.get_subscription_count() > 0)
        state_before = arm.plant.state.copy()
        bad = [[1.0, 2.0], [], [float('nan')], [float('inf')], [-float('inf')]]
        for data in bad:
            publisher.publish(Float64MultiArray(data=data))
        assert spin_until(lambda: arm.rejected_commands == len(bad))
        assert arm.plant.step_index == 0, 'a rejected command must not advance the plant'
        np.testing.assert_array_equal(arm.plant.state, state_before)
        publisher.publish(CommandEncoder(1).encode(0, [0.5]))
        assert spin_until(lambda: arm.plant.step_index == 1)
        np.testing.assert_array_equal(arm.applied, [0.5])
        assert arm.rejected_commands == len(bad)
        assert scenario.joint_names == ['joint_1']
    finally:
        # Destroyed explicitly: a node left to the garbage collector keeps its DDS writers,
        # and their transient-local history, alive for the tests that follow.
        for node in created:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_realtime_watchdog_applies_zero_volts_and_releases(tmp_path):
    import time

    import rclpy
    from rclpy.experimental import EventsExecutor
    from std_msgs.msg import Float64MultiArray

    from absmc_common import graph
    from absmc_common.cdr import CommandEncoder
    from absmc_ros.ros_messages import GRAPH_QOS
    from arm_sim.arm_sim_node import ArmSimNode

    scenario = prepare('paper_sim', tmp_path, mode='realtime')
    # Longer than the test: the runners refuse duration 0 ('until stopped').
    scenario = scenario.with_overrides({'arm_sim': {'duration': 3600.0,
                                                    'command_timeout': 0.05}})
    params = scenario.write_parameter_file(tmp_path / 'params.yaml')
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params)], context=context,
               domain_id=in_process_domain())
    created = []
    try:
        arm = ArmSimNode(context=context)
        # The plant waits for the controller's command publisher, and applies stamped commands.
        sender = rclpy.create_node(graph.NODE_CONTROLLER, context=context)
        created = [arm, sender]
        publisher = sender.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS, GRAPH_QOS)
        executor = EventsExecutor(context=context)
        executor.add_node(arm)
        executor.add_node(sender)

        encoder = CommandEncoder(1)

        def spin_until(condition, what, command=None, timeout=20.0):
            # Conditions, not durations: a slow or loaded machine steps fewer samples per s.
            deadline = time.monotonic() + timeout
            while not condition():
                assert time.monotonic() < deadline, f'{what} within {timeout} s'
                if command is not None:
                    publisher.publish(encoder.encode(arm.plant.step_index, [command]))
                executor.spin_once(timeout_sec=0.002)

        spin_until(lambda: arm.plant.step_index > 50, 'the realtime plant steps', 0.25)
        np.testing.assert_array_equal(arm.applied, [0.25])
        assert not arm.supervisor.watchdog_active
        # Commands stop: after command_timeout (50 ms) the watchdog holds 0 V.
        spin_until(lambda: arm.supervisor.watchdog_active, 'the watchdog engages')
        assert arm.supervisor.age_at_last_tick_ns > 0.05e9, 'engaged before command_timeout'
        spin_until(lambda: arm.applied[0] == 0.0, 'the plant applies 0 V')
        engaged = arm.supervisor.watchdog_samples
        assert engaged > 0
        spin_until(lambda: not arm.supervisor.watchdog_active, 'commands return: released', -0.5)
        spin_until(lambda: arm.applied[0] == -0.5, 'the plant applies the new command', -0.5)
        assert arm.loop_statistics()['watchdog_samples'] >= engaged
    finally:
        # Destroyed explicitly: a node left to the garbage collector keeps its DDS writers,
        # and their transient-local history, alive for the tests that follow.
        for node in created:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
