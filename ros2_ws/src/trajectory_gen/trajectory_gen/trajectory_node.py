"""The reference node: y_d and three derivatives for every /clock sample.

Usage::

    ros2 run trajectory_gen trajectory_node --ros-args --params-file SCENARIO.yaml
"""

from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMessage
from std_msgs.msg import Float64MultiArray

from absmc_common import graph
from absmc_common.cdr import ClockDecoder, MultiArrayEncoder
from absmc_common.errors import AbsmcError
from absmc_common.timing import ns_to_s
from absmc_ros.ros_messages import GRAPH_QOS
from absmc_ros.ros_node import run_node
from absmc_ros.ros_parameters import declare_parameters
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
        # CDR bytes in and out (absmc_common.cdr), not rclpy message objects: cheaper.
        self._reference_encoder = MultiArrayEncoder((('derivative', 4), ('joint', n)))
        self._cartesian_pub = None
        if self.trajectory.is_cartesian:
            self._cartesian_pub = self.create_publisher(
                Float64MultiArray, graph.TOPIC_EE_REFERENCE, GRAPH_QOS)
            self._cartesian_encoder = MultiArrayEncoder((('arm', 2), ('axis', 3)))
        self._clock_decoder = ClockDecoder()
        self.create_subscription(ClockMessage, graph.TOPIC_CLOCK, self._on_clock, GRAPH_QOS,
                                 raw=True)

    def _on_clock(self, raw):
        try:
            t = ns_to_s(self._clock_decoder.decode(raw))
        except AbsmcError as error:
            self.get_logger().warning(f'/clock message ignored: {error}',
                                      throttle_duration_sec=1.0)
            return
        self._reference_pub.publish(self._reference_encoder.encode(self.trajectory.sample(t)))
        if self._cartesian_pub is not None:
            self._cartesian_pub.publish(
                self._cartesian_encoder.encode(self.trajectory.cartesian_sample(t)))


def main(args=None):
    return run_node(TrajectoryNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
