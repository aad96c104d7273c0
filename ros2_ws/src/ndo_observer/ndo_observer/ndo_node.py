"""The observer node: D_hat_k from x_k and the command applied over the last sample.

Subscribes /joint_states (q, dq at sample k) and /motor_states (current at sample k, the
voltage applied over [t_k-1, t_k]); publishes /disturbances/estimate.

Usage::

    ros2 run ndo_observer ndo_node --ros-args --params-file SCENARIO.yaml
"""

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from absmc_common import graph
from absmc_common.cdr import JointStateDecoder, MultiArrayDecoder, MultiArrayEncoder
from absmc_common.errors import AbsmcError
from absmc_common.parameters import ParameterError, per_joint
from absmc_common.sync import SampleAligner
from absmc_common.timing import period_to_ns
from absmc_ros.ros_messages import GRAPH_QOS
from absmc_ros.ros_node import run_node
from absmc_ros.ros_parameters import accept_updates, declare_parameters, ParameterChanges
from ndo_observer.observer import build_observer, PARAMETERS
from ndo_observer.registry import parameter_prefix, REGISTRY


class NdoNode(Node):
    """Nonlinear disturbance observer on channels 2 and 3 of every joint."""

    def __init__(self, **kwargs):
        super().__init__('ndo_observer', **kwargs)
        values = declare_parameters(self, graph.COMMON_PARAMETERS + PARAMETERS)
        self.joint_names = tuple(values['joint_names'])
        n = len(self.joint_names)
        self.period_ns = period_to_ns(values['sample_period'])
        self.observer = build_observer(values, n)
        self.observer_type = values.get('observer_type', 'ndo')
        self._prefix = parameter_prefix(self.observer_type, REGISTRY.get(self.observer_type))
        specs = graph.COMMON_PARAMETERS + PARAMETERS
        self._kinds = {param.name: param.kind for param in specs}
        self._changes = ParameterChanges(
            self, specs, values, lambda name: name.rpartition('.')[0] == self._prefix)
        accept_updates(self, specs, values, self._apply_gain, self._changes)
        self.rejected = 0
        # Every sample in order, in both modes: the observer's recursion steps one sample at
        # a time (x_k with u_k-1), so it must not skip one, even when it falls behind.
        self._aligner = SampleAligner(('joints', 'motors'), policy='exact')
        self._estimate_pub = self.create_publisher(
            Float64MultiArray, graph.TOPIC_ESTIMATED_DISTURBANCES, GRAPH_QOS)
        # CDR bytes in and out (absmc_common.cdr), not rclpy message objects: cheaper.
        self._estimate_encoder = MultiArrayEncoder((('channel', 2), ('joint', n)))
        self._joint_decoder = JointStateDecoder()
        self._motor_decoder = MultiArrayDecoder()
        self.create_subscription(JointState, graph.TOPIC_JOINT_STATES,
                                 lambda m: self._on_input('joints', m), GRAPH_QOS, raw=True)
        self.create_subscription(Float64MultiArray, graph.TOPIC_MOTOR_STATES,
                                 lambda m: self._on_input('motors', m), GRAPH_QOS, raw=True)

    def _apply_gain(self, name, value):
        """``ros2 param set`` of a dynamic gain (validated): used from the next sample on."""
        prefix, _, key = name.rpartition('.')
        if prefix != self._prefix:
            raise ParameterError(f'{self.get_name()}: {name}: not a gain of the running '
                                 f'observer {self.observer_type}')
        if self._kinds[name].endswith('_array'):
            value = per_joint(value, name, len(self.joint_names))
        setter = getattr(self.observer, 'set_parameter', None)
        if setter is None:
            raise ParameterError(f'{self.get_name()}: {name}: observer {self.observer_type} '
                                 'takes no change on the running node')
        try:
            setter(key, value)
        except AbsmcError as error:
            raise ParameterError(f'{self.get_name()}: {name}: {error}') from None

    def _on_input(self, stream, message):
        sample = self._aligner.push(stream, message)
        if sample is not None:
            self._step(sample['joints'], sample['motors'])

    def _step(self, joints, motors):
        n = len(self.joint_names)
        try:
            motor = self._motor_decoder.decode_shaped(motors, (2, n))
            joints = self._joint_decoder.decode(joints)
            if joints.names != self.joint_names:
                raise AbsmcError(f'joint names {list(joints.names)}, expected '
                                 f'{list(self.joint_names)}')
        except AbsmcError as error:
            self.rejected += 1
            self.get_logger().warning(f'input ignored: {error}', throttle_duration_sec=1.0)
            return
        q, dq = joints.position, joints.velocity
        k = round(joints.stamp_ns / self.period_ns)
        if k == 0 or not self.observer.initialized:
            # Realtime runs may skip sample 0: the observer starts where it joins.
            self.observer.reset(q, dq, motor[0])
            estimate = self.observer.estimate(dq, motor[0])
        else:
            estimate = self.observer.update(q, dq, motor[0], motor[1])
        self._estimate_pub.publish(self._estimate_encoder.encode(estimate))
        if self._changes.pending:
            self._changes.publish(k, joints.stamp_ns)


def main(args=None):
    return run_node(NdoNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
