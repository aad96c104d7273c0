"""The reference node: y_d and three derivatives for every /clock sample.

Usage::

    ros2 run trajectory_gen trajectory_node --ros-args --params-file SCENARIO.yaml
"""

from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMessage
from std_msgs.msg import Float64MultiArray

from absmc_common import graph
from absmc_common.ros_messages import GRAPH_QOS, LabelledArray, stamp_to_ns
from absmc_common.ros_node import run_node
from absmc_common.ros_parameters import declare_parameters
from absmc_common.timing import ns_to_s
from trajectory_gen.trajectories import build_trajectory, PARAMETERS


class TrajectoryNode(Node):
    """Publishes /reference (derivative x 4, joint x n) at each sample time."""

    def __init__(self, **kwargs):
        super().__init__('trajectory_gen', **kwargs)
        values = declare_parameters(self, graph.COMMON_PARAMETERS + PARAMETERS)
        n = len(values['joint_names'])
        self.trajectory = build_trajectory(values, n)
        self._reference_pub = self.create_publisher(Float64MultiArray, graph.TOPIC_REFERENCE,
                                                    GRAPH_QOS)
        self._reference_msg = LabelledArray((('derivative', 4), ('joint', n)))
        self._cartesian_pub = None
        if hasattr(self.trajectory, 'cartesian_sample'):
            self._cartesian_pub = self.create_publisher(
                Float64MultiArray, graph.TOPIC_EE_REFERENCE, GRAPH_QOS)
            self._cartesian_msg = LabelledArray((('arm', 2), ('axis', 3)))
        self.create_subscription(ClockMessage, graph.TOPIC_CLOCK, self._on_clock, GRAPH_QOS)

    def _on_clock(self, message):
        t = ns_to_s(stamp_to_ns(message.clock))
        self._reference_pub.publish(self._reference_msg.fill(self.trajectory.sample(t)))
        if self._cartesian_pub is not None:
            self._cartesian_pub.publish(
                self._cartesian_msg.fill(self.trajectory.cartesian_sample(t)))


def main(args=None):
    return run_node(TrajectoryNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
