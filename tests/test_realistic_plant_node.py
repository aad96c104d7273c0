"""arm_sim_node with a realistic plant: measurement on /joint_states, truth on its own topics.

A short lockstep graph of paper_sim with the realistic defaults (arm_sim.realism_defaults):
what /joint_states carried must be, bit for bit, the measurement of the same plant stepped
offline with the recorded commands, and the ground-truth topics its true state.
"""

import numpy as np
import pytest

from absmc_bringup.prepare import prepare
from graph_helpers import Collector, drain, in_process_domain, isolate_ros_domain

pytestmark = pytest.mark.slow

isolate_ros_domain()


def _run(params_file, timeout_s=120.0):
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from absmc_common import graph
    from absmc_controller.controller_node import ControllerNode
    from absmc_ros.ros_messages import GRAPH_QOS
    from arm_sim.arm_sim_node import ArmSimNode
    from ndo_observer.ndo_node import NdoNode
    from trajectory_gen.trajectory_node import TrajectoryNode

    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params_file)], context=context,
               domain_id=in_process_domain())
    try:
        nodes = [node_class(context=context)
                 for node_class in (NdoNode, TrajectoryNode, ControllerNode)]
        probe = rclpy.create_node('test_collector', context=context)
        collector = Collector(probe)
        truth = {'joints': [], 'motors': [], 'motors_measured': []}
        probe.create_subscription(
            JointState, graph.TOPIC_TRUE_JOINT_STATES,
            lambda m: truth['joints'].append((np.array(m.position), np.array(m.velocity))),
            GRAPH_QOS)
        probe.create_subscription(Float64MultiArray, graph.TOPIC_TRUE_MOTOR_STATES,
                                  lambda m: truth['motors'].append(np.array(m.data)),
                                  GRAPH_QOS)
        probe.create_subscription(Float64MultiArray, graph.TOPIC_MOTOR_STATES,
                                  lambda m: truth['motors_measured'].append(np.array(m.data)),
                                  GRAPH_QOS)
        arm = ArmSimNode(context=context)
        executor = EventsExecutor(context=context)
        for node in nodes + [probe, arm]:
            executor.add_node(node)
        executor.spin_until_future_complete(arm.finished, timeout_sec=timeout_s)
        code = arm.finished.result() if arm.finished.done() else None
        drain(executor)
        for node in nodes + [probe, arm]:
            node.destroy_node()
        return collector, truth, code
    finally:
        rclpy.try_shutdown(context=context)


def test_realistic_node_publishes_measurement_and_truth(tmp_path):
    from arm_sim.config import build_plant
    from arm_sim.realism_defaults import realistic_parameters

    scenario = prepare('paper_sim', tmp_path)
    values = scenario.nodes['arm_sim']
    overrides = dict(realistic_parameters(values, scenario.joint_names), seed=11,
                     duration=0.3)
    scenario = scenario.with_overrides({'arm_sim': overrides})
    params = scenario.write_parameter_file(tmp_path / 'realistic.yaml')
    collector, truth, code = _run(params)
    assert code == 0
    steps = len(collector.commands)
    assert steps == 300 and len(collector.positions) == 300 and len(truth['joints']) == 300

    plant = build_plant(scenario.nodes['arm_sim'], scenario.joint_names, scenario.period_ns)
    assert not plant.sensors_ideal
    applied = np.zeros(1)
    for k in range(steps):
        measured = plant.measured_state
        assert np.array_equal(collector.positions[k], measured[0])
        assert np.array_equal(truth['joints'][k][0], plant.state[0])
        assert np.array_equal(truth['joints'][k][1], plant.state[1])
        # /motor_states: [current, applied voltage]; measured current, true current.
        assert truth['motors_measured'][k].tolist() == [measured[2, 0], applied[0]]
        assert truth['motors'][k].tolist() == [plant.state[2, 0], applied[0]]
        applied = plant.step(collector.commands[k])
    # The encoder's steps show: the measurement is not the truth.
    positions = np.array(collector.positions)[:, 0]
    true_positions = np.array([q for q, _ in truth['joints']])[:, 0]
    assert np.any(positions != true_positions)
