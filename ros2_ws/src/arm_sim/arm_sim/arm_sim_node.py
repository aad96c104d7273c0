"""The plant node: publishes sample k, applies u_k over one sample, repeats.

Lockstep (default): sample k+1 is published only once a valid u_k has arrived, so the run
is deterministic and equals the offline runner. Realtime: a 1 kHz wall-clock timer steps the
plant with the latest valid command; a watchdog applies zero voltage when commands stop.

Start-up: sample 0 is published once the graph is connected (the /joint_states subscribers,
the controller's command publisher, every input of the controller, observer and trajectory
nodes published, every subscriber of arm_sim's topics matched); realtime mode then holds
sample 0 until the controller's command for it has arrived (startup_timeout bounds both).

Sensors: /joint_states and /motor_states carry what the plant's sensors report
(plant.measured_state); when they are not ideal the true state goes on
graph.TOPIC_TRUE_JOINT_STATES and graph.TOPIC_TRUE_MOTOR_STATES, published with the
evaluation topics (same stamps and layouts).

Commands carry the sample they answer (absmc_common.graph.command_label): a valid command
without that stamp (another publisher's) is refused as a stray, counted and logged; in
lockstep, a command for another sample than the current one means that the pairing of
commands and samples is lost, and the run fails (exit code 4). Counters: the plant status
topic (graph.TOPIC_PLANT_STATUS), recorded with the run.

Usage::

    ros2 run arm_sim arm_sim_node --ros-args --params-file SCENARIO.yaml
"""

import time

from geometry_msgs.msg import PoseStamped, WrenchStamped
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from absmc_common import graph
from absmc_common.cdr import ClockEncoder, CommandDecoder, JointStateEncoder
from absmc_common.cdr import MultiArrayEncoder, PoseStampedEncoder, WrenchStampedEncoder
from absmc_common.errors import AbsmcError
from absmc_common.timing import period_to_ns
from absmc_ros.ros_messages import GRAPH_QOS
from absmc_ros.ros_node import run_node
from absmc_ros.ros_parameters import declare_parameters
from arm_sim.config import build_plant, PARAMETERS
from arm_sim.supervisor import ENGAGED, ENGAGED_FROM_START, RealtimeSupervisor, RELEASED

TOPIC_LOOP_STATISTICS = '/arm_sim/loop_statistics'
# Lockstep: every ACK_EVERY samples the plant waits until every reliable reader of its state
# topics (the recorder above all) has acknowledged what it published, at most ACK_TIMEOUT_S.
# A recorder starved of CPU then slows the run instead of losing samples once the writers'
# 100-sample history moved past them (the fault suite's fault-free baseline, 2026-12-17:
# 20 samples of every topic lost at a real-time factor of 0.29).
# The first wait is at sample GRAPH_QOS.depth: Fast DDS puts a heartbeat on every sample only
# once a writer's KEEP_LAST history is full (StatefulWriter::send_heartbeat_piggyback_nts_);
# before that only its periodic one (every 3 s by default) asks the readers to
# acknowledge, and an earlier wait timed out. No sample is overwritten before that anyway.
# ACK_TIMEOUT_S exceeds that periodic heartbeat: a reader descheduled long enough for its
# transport queue to overflow can lose the last piggybacked heartbeat and then acknowledges
# only at the next periodic one (a recorder frozen 1 s at sample 0: the run's waits
# took 3.4-3.5 s in 4 of 4 runs; with 2 s the one at sample 99 timed out in 5 of 6).
ACK_EVERY = 25
ACK_FROM = GRAPH_QOS.depth
ACK_TIMEOUT_S = 6.0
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
        self.stray_commands = 0
        self._stray_publishers = set()
        self.pairing_error = None
        self.supervisor = None
        self._reported = {'limited': 0, 'out_of_range': 0}
        self._startup_timeout = values['startup_timeout']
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
        # A realistic plant's sensors: /joint_states and /motor_states carry the measurement,
        # the ground-truth topics the true state (same stamps and layouts).
        self._true_pubs = None
        if not self.plant.sensors_ideal:
            self._true_pubs = (
                self.create_publisher(JointState, graph.TOPIC_TRUE_JOINT_STATES, GRAPH_QOS),
                self.create_publisher(Float64MultiArray, graph.TOPIC_TRUE_MOTOR_STATES,
                                      GRAPH_QOS))
            self._true_motor_values = np.zeros((2, n))
        self._command_decoder = CommandDecoder(n)
        self._command_sub = self.create_subscription(
            Float64MultiArray, graph.TOPIC_COMMANDS, self._on_command, GRAPH_QOS, raw=True)
        self._status_pub = self.create_publisher(Float64MultiArray, graph.TOPIC_PLANT_STATUS,
                                                 GRAPH_QOS)
        self._status_encoder = MultiArrayEncoder(
            (('statistic', len(graph.PLANT_STATUS_LABELS)),))
        # The topics each sample's analysis needs (ACK_EVERY); realtime never waits.
        self._paced = ((self._clock_pub, self._joint_pub, self._motor_pub, self._truth_pub)
                       + (self._true_pubs or ()) if self.mode == 'lockstep' else ())
        self._ack_timeout = Duration(seconds=ACK_TIMEOUT_S)
        self._ack_waits = 0
        self._ack_wait_ns = 0
        self._stats_period_steps = max(1, int(values['statistics_period'] * 1e9
                                              / self.period_ns))
        # Dual arm: each end effector's pose in its arm's base frame and each wrist's wrench
        # in its sensor frame, {side: (publisher, encoder)}; empty for the other plants.
        self._ee_pose_pubs = {}
        self._wrist_wrench_pubs = {}
        if self.plant.has_end_effectors:
            for side, topic in graph.TOPIC_EE_POSES.items():
                self._ee_pose_pubs[side] = (
                    self.create_publisher(PoseStamped, topic, GRAPH_QOS),
                    PoseStampedEncoder(f'{side}_base'))
        if self.plant.has_end_effectors:
            for side, topic in graph.TOPIC_WRIST_WRENCHES.items():
                self._wrist_wrench_pubs[side] = (
                    self.create_publisher(WrenchStamped, topic, GRAPH_QOS),
                    WrenchStampedEncoder(f'{side}_ee'))

        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._started = False
        self._clock_started = False
        self._start_timer = self.create_timer(0.01, self._try_start, clock=self._steady)
        if self.mode == 'realtime':
            self.supervisor = RealtimeSupervisor(
                self.period_ns, int(values['command_timeout'] * 1e9), n)
            self._stats_pub = self.create_publisher(Float64MultiArray, TOPIC_LOOP_STATISTICS,
                                                    10)
            self._stats_encoder = MultiArrayEncoder(
                (('statistic', len(LOOP_STATISTICS_LABELS)),))
        self.get_logger().info(
            f'{self.mode} plant of {n} joints, Ts = {self.period_ns * 1e-9} s, '
            f'duration {duration} s')

    # --- start-up ----------------------------------------------------------------------
    def _graph_waiting(self):
        """What the start still waits for (one line), or None once the graph is connected."""
        count = self._joint_pub.get_subscription_count()
        if count < self._wait_for_subscribers:
            return (f'only {count} of {self._wait_for_subscribers} /joint_states subscribers '
                    'appeared')
        if not any(info.node_name == graph.NODE_CONTROLLER
                   for info in self.get_publishers_info_by_topic(graph.TOPIC_COMMANDS)):
            return f'no {graph.NODE_CONTROLLER} publisher on {graph.TOPIC_COMMANDS} appeared'
        if self._command_sub.get_publisher_count() < 1:
            return f'the {graph.TOPIC_COMMANDS} publisher did not match'
        for publisher in (self._clock_pub, self._joint_pub, self._motor_pub, self._truth_pub,
                          *(self._true_pubs or ())):
            known = len(self.get_subscriptions_info_by_topic(publisher.topic_name))
            if publisher.get_subscription_count() < known:
                return (f'{publisher.get_subscription_count()} of the {known} subscribers of '
                        f'{publisher.topic_name} matched')
        # The other nodes: each of their inputs has a publisher (the controller's /reference
        # from the trajectory, for example), or they would miss the first samples.
        nodes = dict(self.get_node_names_and_namespaces())
        for name in (graph.NODE_CONTROLLER, graph.NODE_OBSERVER, graph.NODE_TRAJECTORY):
            if name not in nodes:
                continue
            try:
                topics = self.get_subscriber_names_and_types_by_node(name, nodes[name])
            except Exception:  # the node left the graph between the two queries
                return f'{name} is not in the graph'
            for topic, _ in topics:
                if topic != '/parameter_events' and not self.count_publishers(topic):
                    return f'{name} subscribes to {topic}, which has no publisher yet'
        return None

    def _try_start(self):
        if self._clock_started or self.finished.done():
            return
        if self._started:
            # Realtime: sample 0 is out, its command is awaited (_on_command starts the clock).
            if time.monotonic() > self._startup_deadline:
                self._fail_start(f'no command for sample 0 from {graph.NODE_CONTROLLER} '
                                 f'within startup_timeout ({self._startup_timeout} s)')
            return
        waiting = self._graph_waiting()
        if waiting is not None:
            if time.monotonic() > self._startup_deadline:
                self._fail_start(f'{waiting} within startup_timeout '
                                 f'({self._startup_timeout} s)')
            return
        self._started = True
        self._run_start_ns = time.monotonic_ns()
        self.get_logger().info('graph connected, starting at sample 0')
        self._publish_sample()
        if self.mode == 'realtime':
            self.supervisor.published(time.monotonic_ns())
        else:
            self._clock_started = True
            self._start_timer.cancel()

    def _fail_start(self, reason):
        self.get_logger().error(f'start-up failed: {reason}')
        self._start_timer.cancel()
        self.finished.set_result(3)

    def _start_clock(self):
        """Realtime: the command for sample 0 is in; the wall-clock loop starts."""
        self._clock_started = True
        self._start_timer.cancel()
        self._run_start_ns = time.monotonic_ns()
        self.get_logger().info(f'first command from {graph.NODE_CONTROLLER} received; '
                               'realtime loop started')
        self._tick_timer = self.create_timer(self.period_ns * 1e-9, self._on_tick,
                                             clock=self._steady)

    # --- the sample ----------------------------------------------------------------------
    def _publish_sample(self):
        """What the loop needs of sample k: /clock, /joint_states, /motor_states."""
        plant = self.plant
        t_ns = plant.time_ns
        self._clock_pub.publish(self._clock_encoder.encode(t_ns))
        q, dq, i = plant.measured_state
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
        if self._true_pubs is not None:
            q, dq, i = plant.state
            joint_pub, motor_pub = self._true_pubs
            joint_pub.publish(
                self._joint_encoder.encode(t_ns, q, dq, plant.model.torque_per_amp * i))
            self._true_motor_values[0] = i
            self._true_motor_values[1] = self.applied
            motor_pub.publish(self._motor_encoder.encode(self._true_motor_values))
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
        self.applied = self.plant.step(command)
        drive = self.plant.drive
        if drive is not None:
            self._report_drive(drive)
        if self.total_steps is not None and self.plant.step_index >= self.total_steps:
            wall = (time.monotonic_ns() - self._run_start_ns) * 1e-9
            simulated = self.plant.time_ns * 1e-9
            status = self.plant_status(complete=True)
            self._publish_status(status)
            self.get_logger().info(
                f'run complete: {self.plant.step_index} samples, {simulated:.3f} s simulated '
                f'in {wall:.3f} s wall (real-time factor {simulated / wall:.3f}), '
                f'{self.rejected_commands} commands rejected, '
                f'{status["limited_commands"]:.0f} limited, {self.stray_commands} stray, '
                f'{status["out_of_range_samples"]:.0f} samples out of the physical range'
                + (f'; {self._ack_waits} waits for the readers to acknowledge, '
                   f'{self._ack_wait_ns * 1e-9:.3f} s' if self._ack_waits else ''))
            if not self.finished.done():
                self.finished.set_result(0)
            return False
        if self.plant.step_index % self._stats_period_steps == 0:
            self._publish_status(self.plant_status())
        step = self.plant.step_index
        if self._paced and step >= ACK_FROM and step % ACK_EVERY == 0:
            self._wait_for_readers()
        self._publish_sample()
        return True

    def _wait_for_readers(self):
        """Lockstep: block until every reader acknowledged the samples published so far.

        A reader that has not within ACK_TIMEOUT_S (stopped, or gone without its lease
        expiring yet) is waited for no more: the run goes on, and what that reader missed
        shows in its own results (a bag's lost samples are reported).
        """
        self._ack_waits += 1
        start_ns = time.monotonic_ns()
        for publisher in self._paced:
            if not publisher.wait_for_all_acked(self._ack_timeout):
                self.get_logger().warning(
                    f'a reader of {publisher.topic_name} did not acknowledge sample '
                    f'{self.plant.step_index - 1} within {ACK_TIMEOUT_S} s: no longer '
                    'waiting for the readers (what it misses is its own loss)')
                self._paced = ()
                break
        self._ack_wait_ns += time.monotonic_ns() - start_ns

    def _report_drive(self, drive):
        """Log (throttled) the commands the drive limited and the samples out of range."""
        reported = self._reported
        if drive.limited_commands > reported['limited']:
            reported['limited'] = drive.limited_commands
            action = ('clamped' if drive.action == 'clamp' else 'refused, 0 V applied')
            self.get_logger().warning(
                f'command {drive.last_limited.tolist()} V beyond command_limit '
                f'{drive.command_limit.tolist()} V: {action} '
                f'({drive.limited_commands} so far)', throttle_duration_sec=1.0)
        if drive.out_of_range_samples > reported['out_of_range']:
            reported['out_of_range'] = drive.out_of_range_samples
            self.get_logger().error(
                f'the plant left its physical range: {drive.first_out_of_range} '
                f'({drive.out_of_range_samples} samples so far)', throttle_duration_sec=1.0)

    def plant_status(self, complete=False):
        """The plant's counters since the start, keyed by graph.PLANT_STATUS_LABELS."""
        drive, supervisor = self.plant.drive, self.supervisor
        return {
            'samples': float(self.plant.step_index),
            'rejected_commands': float(self.rejected_commands),
            'limited_commands': float(drive.limited_commands if drive else 0),
            'stray_commands': float(self.stray_commands),
            'watchdog_samples': float(supervisor.watchdog_samples if supervisor else 0),
            'out_of_range_samples': float(drive.out_of_range_samples if drive else 0),
            'watchdog_from_start': float(supervisor.watchdog_from_start if supervisor
                                         else False),
            'complete': float(complete),
        }

    def _publish_status(self, status):
        self._status_pub.publish(
            self._status_encoder.encode([status[k] for k in graph.PLANT_STATUS_LABELS]))

    def _validated(self, raw):
        """(sample, command) of a valid command message, else None (counted and logged)."""
        try:
            sample, command = self._command_decoder.decode_command(raw)
        except AbsmcError as error:
            reason = str(error)
        else:
            if np.isfinite(command).all():
                return sample, command.astype(float)
            reason = f'non-finite value in {command.tolist()}'
        self.rejected_commands += 1
        self.get_logger().warning(f'command rejected ({reason}); not applied',
                                  throttle_duration_sec=1.0)
        return None

    def _refuse_stray(self, command, why):
        """Count and log (once per publisher seen) a command that is not the controller's."""
        self.stray_commands += 1
        others = sorted({info.node_name for info in
                         self.get_publishers_info_by_topic(graph.TOPIC_COMMANDS)}
                        - {graph.NODE_CONTROLLER})
        new = [name for name in others if name not in self._stray_publishers]
        self._stray_publishers.update(others)
        if new or self.stray_commands == 1:
            self.get_logger().error(
                f'stray command {command.tolist()} refused at sample {self.plant.step_index} '
                f'({why}); publishers on {graph.TOPIC_COMMANDS} other than '
                f'{graph.NODE_CONTROLLER}: {", ".join(others) or "none left"}')

    def _on_command(self, message):
        validated = self._validated(message)
        if validated is None or self.finished.done() or not self._started:
            return
        sample, command = validated
        k = self.plant.step_index
        if sample is None:
            self._refuse_stray(command, f'no sample stamp, not from {graph.NODE_CONTROLLER}')
            return
        if self.mode == 'lockstep':
            if sample != k:
                self._lose_pairing(sample)
                return
            self._publish_evaluation()
            self._advance(command)
            return
        if sample > k:
            self._refuse_stray(command, f'stamped for sample {sample}, not yet published')
            return
        supervisor = self.supervisor
        started = supervisor.started
        if supervisor.command(sample, k, command, time.monotonic_ns()):
            self._publish_evaluation()
        if not started and supervisor.started:
            self._start_clock()

    def _lose_pairing(self, sample):
        """Lockstep: a command for another sample; the run cannot stay paired, it fails."""
        k = self.plant.step_index
        what = 'a duplicated or late command' if sample < k else 'a command was lost'
        self.pairing_error = (f'lockstep pairing lost at sample {k}: the command received '
                              f'answers sample {sample} ({what}); the run is stopped')
        self.get_logger().error(self.pairing_error)
        self._publish_status(self.plant_status())
        self.finished.set_result(4)

    # --- realtime ------------------------------------------------------------------------
    def _on_tick(self):
        if self.finished.done():
            return
        command, event = self.supervisor.tick(time.monotonic_ns())
        if event == RELEASED:
            self.get_logger().info('commands are back; watchdog released')
        elif event == ENGAGED_FROM_START:
            # The controller answered sample 0 and never again: say so, loudly.
            self.get_logger().error(
                f'no command from {graph.NODE_CONTROLLER} after the one for sample 0:'
                ' the watchdog holds 0 V from the start of the run')
        elif event == ENGAGED:
            self.get_logger().warning(
                'no valid command for longer than command_timeout: applying 0 V')
        self._publish_evaluation()
        running = self._advance(command)
        self.supervisor.published(time.monotonic_ns())
        if not running or self.plant.step_index % self._stats_period_steps == 0:
            self._publish_statistics()
        if not running:
            stats = self.loop_statistics()
            self.get_logger().info('loop statistics: ' + ', '.join(
                f'{key} {value:.6g}' for key, value in stats.items()))

    def loop_statistics(self):
        """Realtime loop figures since the start, keyed by LOOP_STATISTICS_LABELS."""
        wall = (time.monotonic_ns() - self._run_start_ns) * 1e-9
        return self.supervisor.statistics(self.plant.step_index, wall, self.rejected_commands)

    def _publish_statistics(self):
        stats = self.loop_statistics()
        self._stats_pub.publish(
            self._stats_encoder.encode([stats[k] for k in LOOP_STATISTICS_LABELS]))


def main(args=None):
    return run_node(ArmSimNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
