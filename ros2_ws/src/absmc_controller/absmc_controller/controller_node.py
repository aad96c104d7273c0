"""The controller node: u_k from x_k, the reference for t_k and D_hat_k.

Subscribes /joint_states, /motor_states, /reference and (for controllers that use it)
/disturbances/estimate; publishes the motor voltages on
/motor_voltage_controller/commands and its internal signals on .../diagnostics.
The controller is chosen by the ``controller_type`` parameter.

Usage::

    ros2 run absmc_controller controller_node --ros-args --params-file SCENARIO.yaml \\
        -p controller_type:=pid_rc
"""

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from absmc_common import graph
from absmc_common.cdr import CommandEncoder, JointStateDecoder, MultiArrayDecoder
from absmc_common.cdr import MultiArrayEncoder
from absmc_common.errors import AbsmcError
from absmc_common.parameters import ParameterError, per_joint
from absmc_common.sync import SampleAligner
from absmc_common.timing import period_to_ns
from absmc_controller.controllers import build_controller, PARAMETERS
from absmc_ros.ros_messages import GRAPH_QOS
from absmc_ros.ros_node import run_node
from absmc_ros.ros_parameters import accept_updates, declare_parameters, ParameterChanges


class ControllerNode(Node):
    """One controller for all joints, stepped once per sample."""

    def __init__(self, **kwargs):
        super().__init__('absmc_controller', **kwargs)
        values = declare_parameters(self, graph.COMMON_PARAMETERS + PARAMETERS)
        self.joint_names = tuple(values['joint_names'])
        n = self.joint_count = len(self.joint_names)
        self.controller = build_controller(values, n, values['sample_period'])
        self.controller_type = values['controller_type']
        specs = graph.COMMON_PARAMETERS + PARAMETERS
        self._changes = ParameterChanges(
            self, specs, values, lambda name: name.startswith(self.controller_type + '.'))
        self._kinds = {param.name: param.kind for param in specs}
        accept_updates(self, specs, values, self._apply_gain, self._changes)
        self.period_ns = period_to_ns(values['sample_period'])
        self.invalid_commands = 0
        self.rejected_inputs = 0
        streams = ['joints', 'motors', 'reference']
        if self.controller.uses_observer:
            streams.append('estimate')
        # u_k from x_k, the reference for t_k and D_hat_k, paired by order (the arrays carry
        # no stamp). Realtime: a sample completed after the plant has published a newer
        # state is dropped, not computed: the plant has moved on.
        self._aligner = SampleAligner(
            streams, policy='exact' if values['mode'] == 'lockstep' else 'newest',
            lead='joints')
        self._command_pub = self.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS,
                                                  GRAPH_QOS)
        self._diagnostics_pub = self.create_publisher(
            Float64MultiArray, graph.TOPIC_CONTROLLER_DIAGNOSTICS, GRAPH_QOS)
        # CDR bytes in and out (absmc_common.cdr), not rclpy message objects: cheaper.
        # Stamped with the sample each command answers: the plant pairs them by it.
        self._command_encoder = CommandEncoder(n)
        labels = self.controller.DIAGNOSTIC_LABELS
        self._diagnostics_encoder = MultiArrayEncoder(
            ((','.join(labels), len(labels)), ('joint', n)))
        self._joint_decoder = JointStateDecoder()
        self._array_decoders = {stream: MultiArrayDecoder()
                                for stream in ('motors', 'reference', 'estimate')}
        self._zero = np.zeros(n)
        subscriptions = [(JointState, graph.TOPIC_JOINT_STATES, 'joints'),
                         (Float64MultiArray, graph.TOPIC_MOTOR_STATES, 'motors'),
                         (Float64MultiArray, graph.TOPIC_REFERENCE, 'reference')]
        if self.controller.uses_observer:
            subscriptions.append(
                (Float64MultiArray, graph.TOPIC_ESTIMATED_DISTURBANCES, 'estimate'))
        for message_type, topic, stream in subscriptions:
            self.create_subscription(
                message_type, topic, lambda m, s=stream: self._on_input(s, m), GRAPH_QOS,
                raw=True)
        self.get_logger().info(f'controller {values["controller_type"]} on {n} joints')

    def _apply_gain(self, name, value):
        """``ros2 param set`` of a dynamic gain (validated): used from the next sample on.

        The controller's ``set_parameter(key, value)`` applies it (per-joint arrays as
        ndarray (n,)) or refuses it with a ControllerError; a plugin without that method
        gets the attribute ``key`` set (absmc_controller.registry).
        """
        prefix, _, gain = name.rpartition('.')
        if prefix != self.controller_type:
            raise ParameterError(f'{self.get_name()}: {name}: not a gain of the running '
                                 f'controller {self.controller_type}')
        if self._kinds[name].endswith('_array'):
            value = per_joint(value, name, self.joint_count)
        setter = getattr(self.controller, 'set_parameter', None)
        if setter is None:
            setattr(self.controller, gain, value)
            return
        try:
            setter(gain, value)
        except AbsmcError as error:
            raise ParameterError(f'{self.get_name()}: {name}: {error}') from None

    def _on_input(self, stream, message):
        sample = self._aligner.push(stream, message)
        if sample is not None:
            self._step(sample)

    def _step(self, sample):
        n = self.joint_count
        decoders = self._array_decoders
        try:
            joints = self._joint_decoder.decode(sample['joints'])
            if joints.names != self.joint_names:
                raise AbsmcError(f'joint names {list(joints.names)}, expected '
                                 f'{list(self.joint_names)}')
            motors = decoders['motors'].decode_shaped(sample['motors'], (2, n))
            reference = decoders['reference'].decode_shaped(sample['reference'], (4, n))
            estimate = None
            if 'estimate' in sample:
                estimate = decoders['estimate'].decode_shaped(sample['estimate'], (2, n))
        except AbsmcError as error:
            # The plant waits for a command each sample: answer with the safe output.
            self.rejected_inputs += 1
            self.get_logger().error(f'bad input ({error}): publishing 0 V',
                                    throttle_duration_sec=1.0)
            # The sample by count when its stamp is unreadable (lockstep drops none).
            k = max(self._aligner.released + self._aligner.dropped - 1, 0)
            self._command_pub.publish(self._command_encoder.encode(k, self._zero))
            return
        k = max(round(joints.stamp_ns / self.period_ns), 0)
        command = self.controller.step(joints.position, joints.velocity, motors[0], reference,
                                       estimate)
        if not np.isfinite(command).all():
            self.invalid_commands += 1
            self.get_logger().error(f'non-finite command {command.tolist()}: publishing 0 V',
                                    throttle_duration_sec=1.0)
            command = self._zero
        self._command_pub.publish(self._command_encoder.encode(k, command))
        self._diagnostics_pub.publish(
            self._diagnostics_encoder.encode(self.controller.diagnostics))
        if self._changes.pending:
            self._changes.publish(k, joints.stamp_ns)


def main(args=None):
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
