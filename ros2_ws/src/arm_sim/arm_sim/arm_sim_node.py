"""The plant node: publishes sample k, applies u_k over one sample, repeats.

Lockstep (default): sample k+1 is published only once a valid u_k has arrived, so the run
is deterministic and equals the offline runner. Realtime: a 1 kHz wall-clock timer steps the
plant with the latest valid command; a watchdog applies zero voltage when commands stop.

Usage::

    ros2 run arm_sim arm_sim_node --ros-args --params-file SCENARIO.yaml
"""

import time

from geometry_msgs.msg import PoseStamped, WrenchStamped
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from absmc_common import graph
from absmc_common.cdr import ClockEncoder, JointStateEncoder, MultiArrayDecoder
from absmc_common.cdr import MultiArrayEncoder, PoseStampedEncoder, WrenchStampedEncoder
from absmc_common.errors import AbsmcError
from absmc_common.ros_messages import GRAPH_QOS
from absmc_common.ros_node import run_node
from absmc_common.ros_parameters import declare_parameters
from absmc_common.timing import period_to_ns
from arm_sim.config import build_plant, PARAMETERS
from arm_sim.loop_statistics import LatencyHistogram

TOPIC_LOOP_STATISTICS = '/arm_sim/loop_statistics'
LOOP_STATISTICS_LABELS = (
    'samples', 'mean_rate_hz', 'periods_missed', 'command_in_time_ratio', 'latency_p50_s',
    'latency_p99_s', 'latency_max_s', 'command_age_max_s', 'watchdog_samples', 'rejected_commands')


class ArmSimNode(Node):
    """The simulated arm: joint states, motor states, true disturbances and /clock."""

    def __init__(self, **kwargs):
        super().__init__('arm_sim', **kwargs)
        values = declare_parameters(self, graph.COMMON_PARAMETERS + PARAMETERS)
        self.joint_names = values['joint_names']
        self.joint_count = len(self.joint_names)
        self.period_ns = period_to_ns(values['sample_period'])
        self.plant = build_plant(values, self.joint_names, self.period_ns)
        self.mode = values['mode']
        duration = values['duration']
        self.total_steps = int(round(duration * 1e9 / self.period_ns)) if duration else None
        self.finished = Future()
        self.applied = np.zeros(self.joint_count)
        self._evaluation_pending = False
        self.rejected_commands = 0
        self._startup_deadline = time.monotonic() + values['startup_timeout']
        self._wait_for_subscribers = values['wait_for_subscribers']

        n = self.joint_count
        self._clock_pub = self.create_publisher(ClockMessage, graph.TOPIC_CLOCK, GRAPH_QOS)
        self._joint_pub = self.create_publisher(JointState, graph.TOPIC_JOINT_STATES,
                                                GRAPH_QOS)
        self._motor_pub = self.create_publisher(Float64MultiArray, graph.TOPIC_MOTOR_STATES,
                                                GRAPH_QOS)
        self._truth_pub = self.create_publisher(
            Float64MultiArray, graph.TOPIC_TRUE_DISTURBANCES, GRAPH_QOS)
        # Messages are written and read as CDR bytes (absmc_common.cdr): rclpy's conversion
        # to and from Python objects cost more CPU per sample than the plant.
        self._clock_encoder = ClockEncoder()
        self._joint_encoder = JointStateEncoder(self.joint_names)
        self._motor_encoder = MultiArrayEncoder((('quantity', 2), ('joint', n)))
        self._truth_encoder = MultiArrayEncoder((('channel', 2), ('joint', n)))
        self._motor_values = np.zeros((2, n))
        self._command_decoder = MultiArrayDecoder()
        self.create_subscription(Float64MultiArray, graph.TOPIC_COMMANDS, self._on_command,
                                 GRAPH_QOS, raw=True)
        # Dual arm: each end effector's pose in its arm's base frame and each wrist's wrench
        # in its sensor frame, {side: (publisher, encoder)}; empty for the other plants.
        self._ee_pose_pubs = {}
        self._wrist_wrench_pubs = {}
        if hasattr(self.plant, 'end_effector_poses'):
            for side, topic in graph.TOPIC_EE_POSES.items():
                self._ee_pose_pubs[side] = (
                    self.create_publisher(PoseStamped, topic, GRAPH_QOS),
                    PoseStampedEncoder(f'{side}_base'))
        if hasattr(self.plant, 'wrist_wrenches'):
            for side, topic in graph.TOPIC_WRIST_WRENCHES.items():
                self._wrist_wrench_pubs[side] = (
                    self.create_publisher(WrenchStamped, topic, GRAPH_QOS),
                    WrenchStampedEncoder(f'{side}_ee'))

        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._started = False
        self._start_timer = self.create_timer(0.01, self._try_start, clock=self._steady)
        if self.mode == 'realtime':
            self._latest = None
            self._latest_ns = 0
            self._command_timeout_ns = int(values['command_timeout'] * 1e9)
            self._watchdog_active = False
            self._published_ns = 0
            self._answered = False
            # Constant time and memory per sample, quantiles to 1 us (loop_statistics).
            self._latencies = LatencyHistogram(resolution_ns=1000)
            self._in_time_count = 0
            self._watchdog_samples = 0
            self._periods_missed = 0
            self._last_tick_ns = None
            self._age_max_ns = 0
            self._stats_pub = self.create_publisher(Float64MultiArray, TOPIC_LOOP_STATISTICS,
                                                    10)
            self._stats_encoder = MultiArrayEncoder(
                (('statistic', len(LOOP_STATISTICS_LABELS)),))
            self._stats_period_steps = max(1, int(values['statistics_period'] * 1e9
                                                  / self.period_ns))
        self.get_logger().info(
            f'{self.mode} plant of {n} joints, Ts = {self.period_ns * 1e-9} s, '
            f'duration {duration} s')

    # --- start-up ----------------------------------------------------------------------
    def _try_start(self):
        if self._started:
            return
        if self._joint_pub.get_subscription_count() < self._wait_for_subscribers:
            if time.monotonic() > self._startup_deadline:
                self.get_logger().error(
                    f'only {self._joint_pub.get_subscription_count()} of '
                    f'{self._wait_for_subscribers} /joint_states subscribers appeared in time')
                self.finished.set_result(3)
            return
        self._started = True
        self._run_start_ns = time.monotonic_ns()
        self._start_timer.cancel()
        self.get_logger().info('graph connected, starting at sample 0')
        self._publish_sample()
        if self.mode == 'realtime':
            self._published_ns = time.monotonic_ns()
            self._tick_timer = self.create_timer(self.period_ns * 1e-9, self._on_tick,
                                                 clock=self._steady)

    # --- the sample ----------------------------------------------------------------------
    def _publish_sample(self):
        """What the loop needs of sample k: /clock, /joint_states, /motor_states."""
        plant = self.plant
        t_ns = plant.time_ns
        self._clock_pub.publish(self._clock_encoder.encode(t_ns))
        q, dq, i = plant.state
        self._joint_pub.publish(
            self._joint_encoder.encode(t_ns, q, dq, plant.model.torque_per_amp * i))
        self._motor_values[0] = i
        self._motor_values[1] = self.applied
        self._motor_pub.publish(self._motor_encoder.encode(self._motor_values))
        self._evaluation_pending = True

    def _publish_evaluation(self):
        """What only evaluation needs of sample k (true disturbances, poses, wrenches).

        Published once the command for k is in (or at the next tick without one), before the
        plant steps: off the state-to-command path, which in one process would otherwise
        wait behind these messages and their deliveries.
        """
        if not self._evaluation_pending:
            return
        self._evaluation_pending = False
        plant = self.plant
        t_ns = plant.time_ns
        self._truth_pub.publish(self._truth_encoder.encode(plant.true_disturbance()))
        if self._ee_pose_pubs:
            poses = plant.end_effector_poses()
            for side, (publisher, encoder) in self._ee_pose_pubs.items():
                pose = poses[side]['base']
                publisher.publish(encoder.encode(t_ns, pose.position, pose.orientation))
        if self._wrist_wrench_pubs:
            wrenches = plant.wrist_wrenches()
            for side, (publisher, encoder) in self._wrist_wrench_pubs.items():
                wrench = wrenches[side]
                publisher.publish(encoder.encode(t_ns, wrench.force, wrench.torque))

    def _advance(self, command):
        self.plant.step(command)
        self.applied = command
        if self.total_steps is not None and self.plant.step_index >= self.total_steps:
            wall = (time.monotonic_ns() - self._run_start_ns) * 1e-9
            simulated = self.plant.time_ns * 1e-9
            self.get_logger().info(
                f'run complete: {self.plant.step_index} samples, {simulated:.3f} s simulated '
                f'in {wall:.3f} s wall (real-time factor {simulated / wall:.3f}), '
                f'{self.rejected_commands} commands rejected')
            if not self.finished.done():
                self.finished.set_result(0)
            return False
        self._publish_sample()
        return True

    def _validated(self, raw):
        try:
            command = self._command_decoder.decode_shaped(raw, (self.joint_count,))
        except AbsmcError as error:
            reason = str(error)
        else:
            if np.isfinite(command).all():
                return command.astype(float)
            reason = f'non-finite value in {command.tolist()}'
        self.rejected_commands += 1
        self.get_logger().warning(f'command rejected ({reason}); not applied',
                                  throttle_duration_sec=1.0)
        return None

    def _on_command(self, message):
        command = self._validated(message)
        if command is None or self.finished.done() or not self._started:
            return
        if self.mode == 'lockstep':
            self._publish_evaluation()
            self._advance(command)
            return
        now = time.monotonic_ns()
        self._latest = command
        self._latest_ns = now
        if not self._answered:
            self._answered = True
            self._latencies.add(now - self._published_ns)
            self._publish_evaluation()

    # --- realtime ------------------------------------------------------------------------
    def _on_tick(self):
        if self.finished.done():
            return
        now = time.monotonic_ns()
        if self._last_tick_ns is not None:
            late = (now - self._last_tick_ns) / self.period_ns
            if late >= 1.5:
                self._periods_missed += int(round(late)) - 1
        self._last_tick_ns = now
        if self._latest is not None and now - self._latest_ns <= self._command_timeout_ns:
            if self._watchdog_active:
                self._watchdog_active = False
                self.get_logger().info('commands are back; watchdog released')
            command = self._latest
            self._in_time_count += self._answered
            self._age_max_ns = max(self._age_max_ns, now - self._latest_ns)
        else:
            if not self._watchdog_active and self._latest is not None:
                self.get_logger().warning(
                    'no valid command for longer than command_timeout: applying 0 V')
            self._watchdog_active = self._latest is not None
            self._watchdog_samples += 1
            command = np.zeros(self.joint_count)
        self._answered = False
        self._publish_evaluation()
        running = self._advance(command)
        self._published_ns = time.monotonic_ns()
        if not running or self.plant.step_index % self._stats_period_steps == 0:
            self._publish_statistics()
        if not running:
            stats = self.loop_statistics()
            self.get_logger().info('loop statistics: ' + ', '.join(
                f'{key} {value:.6g}' for key, value in stats.items()))

    def loop_statistics(self):
        """Realtime loop figures since the start, keyed by LOOP_STATISTICS_LABELS."""
        samples = self.plant.step_index
        latencies = self._latencies
        wall = (time.monotonic_ns() - self._run_start_ns) * 1e-9
        return {
            'samples': float(samples),
            'mean_rate_hz': samples / wall if wall > 0 else 0.0,
            'periods_missed': float(self._periods_missed),
            'command_in_time_ratio': self._in_time_count / samples if samples else 0.0,
            'latency_p50_s': latencies.quantile(0.5) * 1e-9,
            'latency_p99_s': latencies.quantile(0.99) * 1e-9,
            'latency_max_s': (latencies.max_ns * 1e-9 if latencies.count
                              else float('nan')),
            'command_age_max_s': self._age_max_ns * 1e-9,
            'watchdog_samples': float(self._watchdog_samples),
            'rejected_commands': float(self.rejected_commands),
        }

    def _publish_statistics(self):
        stats = self.loop_statistics()
        self._stats_pub.publish(
            self._stats_encoder.encode([stats[k] for k in LOOP_STATISTICS_LABELS]))


def main(args=None):
    return run_node(ArmSimNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
