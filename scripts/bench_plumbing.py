"""The graph's ROS plumbing alone: what the container layout costs before any arithmetic.

Builds, in one process on the EventsExecutor (as graph_container does), nodes with the same
names, topics, QoS, message sizes (paper_sim, one joint), sim-time clock subscriptions and
pairing as arm_sim, ndo_observer, trajectory_gen, absmc_controller and the recorder, but whose
callbacks only count and publish pre-encoded bytes: no plant, observer, control law or bag.
It then runs the loop in lockstep (a sample is published once the previous command is in)
and in realtime (a 1 kHz steady-clock timer, as arm_sim's), with and without the recorder's
eight subscriptions, with the container's one shared /clock subscription and with rclpy's
one per node, and prints steps per second (for realtime, the mean rate), CPU per step, and
for realtime the share of samples whose command arrived before the next tick::

    source scripts/env.sh && python scripts/bench_plumbing.py [--steps 5000] [--duration 5]

What the real graph reaches (scripts/bench_loop.sh) can only be lower: this is its floor on
this machine, set by rclpy and Fast DDS.
"""

import argparse
import os
import resource
import sys
import time

import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from absmc_common import graph
from absmc_common.cdr import ClockEncoder, JointStateEncoder, MultiArrayEncoder
from absmc_ros.ros_messages import GRAPH_QOS
from absmc_ros.sim_time import share_sim_time

PERIOD_NS = 1_000_000
ONE_JOINT = (('joint', 1),)
SIM_TIME = [Parameter('use_sim_time', Parameter.Type.BOOL, True)]


def cpu_s():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


class Pairing:
    """Fires once every stream has delivered its n-th message (the graph's `exact` policy)."""

    def __init__(self, streams, action):
        self.counts = dict.fromkeys(streams, 0)
        self.done = 0
        self.action = action

    def push(self, stream):
        self.counts[stream] += 1
        if min(self.counts.values()) > self.done:
            self.done += 1
            self.action()


class Plant(Node):
    """arm_sim's publications and its command subscription, without a plant."""

    def __init__(self, mode, steps, duration_s):
        super().__init__('arm_sim', parameter_overrides=SIM_TIME)
        self.mode = mode
        self.steps = steps if mode == 'lockstep' else int(duration_s * 1e9 / PERIOD_NS)
        self.finished = Future()
        self.step_index = 0
        self.answered = False
        self.in_time = 0
        self.clock_encoder = ClockEncoder()
        self.joint_encoder = JointStateEncoder(['joint_1'])
        self.motor_bytes = MultiArrayEncoder((('quantity', 2),) + ONE_JOINT).encode(
            np.zeros((2, 1)))
        self.truth_bytes = MultiArrayEncoder((('channel', 2),) + ONE_JOINT).encode(
            np.zeros((2, 1)))
        self.zero = np.zeros(1)
        self.clock_pub = self.create_publisher(ClockMessage, graph.TOPIC_CLOCK, GRAPH_QOS)
        self.joint_pub = self.create_publisher(JointState, graph.TOPIC_JOINT_STATES, GRAPH_QOS)
        self.motor_pub = self.create_publisher(Float64MultiArray, graph.TOPIC_MOTOR_STATES,
                                               GRAPH_QOS)
        self.truth_pub = self.create_publisher(Float64MultiArray, graph.TOPIC_TRUE_DISTURBANCES,
                                               GRAPH_QOS)
        self.create_subscription(Float64MultiArray, graph.TOPIC_COMMANDS, self.on_command,
                                 GRAPH_QOS, raw=True)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)

    def start(self):
        self.start_ns = time.monotonic_ns()
        self.start_cpu = cpu_s()
        self.publish_sample()
        if self.mode == 'realtime':
            self.create_timer(PERIOD_NS * 1e-9, self.on_tick, clock=self.steady)

    def publish_sample(self):
        t_ns = self.step_index * PERIOD_NS
        self.clock_pub.publish(self.clock_encoder.encode(t_ns))
        self.joint_pub.publish(self.joint_encoder.encode(t_ns, self.zero, self.zero, self.zero))
        self.motor_pub.publish(self.motor_bytes)

    def advance(self):
        self.truth_pub.publish(self.truth_bytes)
        self.step_index += 1
        if self.step_index >= self.steps:
            self.wall_s = (time.monotonic_ns() - self.start_ns) * 1e-9
            self.cpu_s = cpu_s() - self.start_cpu
            if not self.finished.done():
                self.finished.set_result(0)
            return
        self.publish_sample()

    def on_command(self, _raw):
        if self.finished.done():
            return
        if self.mode == 'lockstep':
            self.advance()
        elif not self.answered:
            self.answered = True

    def on_tick(self):
        if self.finished.done():
            return
        self.in_time += self.answered
        self.answered = False
        self.advance()


class Trajectory(Node):
    def __init__(self):
        super().__init__('trajectory_gen', parameter_overrides=SIM_TIME)
        self.data = MultiArrayEncoder((('quantity', 3),) + ONE_JOINT).encode(np.zeros((3, 1)))
        self.pub = self.create_publisher(Float64MultiArray, graph.TOPIC_REFERENCE, GRAPH_QOS)
        self.create_subscription(ClockMessage, graph.TOPIC_CLOCK,
                                 lambda _: self.pub.publish(self.data), GRAPH_QOS, raw=True)


class Observer(Node):
    def __init__(self):
        super().__init__('ndo_observer', parameter_overrides=SIM_TIME)
        self.data = MultiArrayEncoder((('quantity', 2),) + ONE_JOINT).encode(np.zeros((2, 1)))
        self.pub = self.create_publisher(Float64MultiArray, graph.TOPIC_ESTIMATED_DISTURBANCES,
                                         GRAPH_QOS)
        pairing = Pairing(('joints', 'motors'), lambda: self.pub.publish(self.data))
        self.create_subscription(JointState, graph.TOPIC_JOINT_STATES,
                                 lambda _: pairing.push('joints'), GRAPH_QOS, raw=True)
        self.create_subscription(Float64MultiArray, graph.TOPIC_MOTOR_STATES,
                                 lambda _: pairing.push('motors'), GRAPH_QOS, raw=True)


class Controller(Node):
    def __init__(self):
        super().__init__('absmc_controller', parameter_overrides=SIM_TIME)
        self.command = MultiArrayEncoder(ONE_JOINT).encode(np.zeros(1))
        self.diagnostics = MultiArrayEncoder((('s1,s2,alpha', 3),) + ONE_JOINT).encode(
            np.zeros((3, 1)))
        self.command_pub = self.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS,
                                                 GRAPH_QOS)
        self.diagnostics_pub = self.create_publisher(
            Float64MultiArray, graph.TOPIC_CONTROLLER_DIAGNOSTICS, GRAPH_QOS)
        pairing = Pairing(('joints', 'motors', 'reference', 'estimate'), self.step)
        for message_type, topic, stream in (
                (JointState, graph.TOPIC_JOINT_STATES, 'joints'),
                (Float64MultiArray, graph.TOPIC_MOTOR_STATES, 'motors'),
                (Float64MultiArray, graph.TOPIC_REFERENCE, 'reference'),
                (Float64MultiArray, graph.TOPIC_ESTIMATED_DISTURBANCES, 'estimate')):
            self.create_subscription(message_type, topic,
                                     lambda _, s=stream: pairing.push(s), GRAPH_QOS, raw=True)

    def step(self):
        self.command_pub.publish(self.command)
        self.diagnostics_pub.publish(self.diagnostics)


class Recorder(Node):
    """The recorder's subscriptions (raw, the graph's QoS); keeps the bytes, writes nothing."""

    TOPICS = ((ClockMessage, graph.TOPIC_CLOCK), (JointState, graph.TOPIC_JOINT_STATES),
              (Float64MultiArray, graph.TOPIC_MOTOR_STATES),
              (Float64MultiArray, graph.TOPIC_TRUE_DISTURBANCES),
              (Float64MultiArray, graph.TOPIC_ESTIMATED_DISTURBANCES),
              (Float64MultiArray, graph.TOPIC_REFERENCE),
              (Float64MultiArray, graph.TOPIC_COMMANDS),
              (Float64MultiArray, graph.TOPIC_CONTROLLER_DIAGNOSTICS))

    def __init__(self):
        super().__init__('recorder')
        self.messages = []
        for message_type, topic in self.TOPICS:
            self.create_subscription(message_type, topic, self.messages.append, GRAPH_QOS,
                                     raw=True)


def run(mode, record, steps, duration_s, shared_clock=True):
    """One run in a fresh context; returns (samples, wall s, CPU s, in-time share)."""
    rclpy.init()
    nodes = ([Recorder()] if record else []) + [Observer(), Trajectory(), Controller()]
    plant = Plant(mode, steps, duration_s)
    nodes.append(plant)
    if shared_clock:
        share_sim_time(nodes)
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    subscribers = 2 + record  # observer, controller (and recorder) read /joint_states
    deadline = time.monotonic() + 10.0
    while plant.joint_pub.get_subscription_count() < subscribers:
        if time.monotonic() > deadline:
            raise SystemExit('bench_plumbing: the nodes did not connect within 10 s')
        executor.spin_until_future_complete(Future(), timeout_sec=0.01)
    plant.start()
    while rclpy.ok() and not plant.finished.done():
        executor.spin_until_future_complete(plant.finished, timeout_sec=0.2)
    result = (plant.step_index, plant.wall_s, plant.cpu_s, plant.in_time / plant.step_index)
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()
    return result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=5000, help='lockstep samples per run')
    parser.add_argument('--duration', type=float, default=5.0, help='realtime s per run')
    options = parser.parse_args(argv)
    # A domain of its own: a graph running beside it on the shared one would mix in.
    os.environ['ROS_DOMAIN_ID'] = str(60 + os.getpid() % 40)
    print('| mode | recorder subscriptions | /clock subscriptions | steps/s | CPU per step (us) '
          '| command in time |')
    print('|---|---|---|---|---|---|')
    # The container's configuration (one raw /clock subscription, absmc_ros.sim_time)
    # with and without the recorder, then rclpy's default of one per node on sim time.
    for mode in ('lockstep', 'realtime'):
        for record, shared in ((False, True), (True, True), (True, False)):
            samples, wall, cpu, in_time = run(mode, record, options.steps, options.duration,
                                              shared)
            in_time = f'{100 * in_time:.1f} %' if mode == 'realtime' else ''
            print(f'| {mode} | {"yes" if record else "no"} | '
                  f'{"one, shared" if shared else "one per node"} | {samples / wall:.1f} | '
                  f'{1e6 * cpu / samples:.0f} | {in_time} |')
            sys.stdout.flush()
    return 0


if __name__ == '__main__':
    sys.exit(main())
