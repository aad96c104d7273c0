#!/usr/bin/env python3
"""Benchmark of the report on a long run: a synthetic 60 s bag of the 14-joint dual arm.

Writes, with rosbags' Writer (rosbag2 version 9, MCAP storage, as the recorder does), a bag
of every topic the graph publishes for the dual arm at 1 kHz: /clock, /joint_states,
/motor_states, /disturbances/true, /disturbances/estimate, /reference,
/motor_voltage_controller/commands and /diagnostics (s1, s2, s3, delta3), plus the
end-effector poses and wrist wrenches, one message per topic and sample, logged at the
sample time. The signals are smooth sines with noise (the content does not matter for the
timing). Then it runs ``python -m absmc_analysis.report`` on the bag in a child process
and prints its wall time and peak resident memory (``resource.getrusage`` of the
children). This prints figures; it asserts nothing.

Usage::

    python scripts/bench_report.py [--duration 60] [--joints 14] [--keep DIR]
"""

import argparse
from pathlib import Path
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

SIDES = ('left', 'right')


def joint_names(count):
    """left_joint_1..7, right_joint_1..7 for 14, else joint_1..n."""
    if count == 14:
        return [f'{side}_joint_{k}' for side in SIDES for k in range(1, 8)]
    return [f'joint_{k + 1}' for k in range(count)]


class ArrayMessages:
    """Float64MultiArray messages of one layout: a fixed CDR prefix, then the data bytes."""

    def __init__(self, store, dims):
        shape = [size for _, size in dims]
        size = int(np.prod(shape))
        types = store.types
        stride = size
        dim_messages = []
        for label, count in dims:
            dim_messages.append(types['std_msgs/msg/MultiArrayDimension'](
                label=label, size=count, stride=stride))
            stride //= max(count, 1)
        message = types['std_msgs/msg/Float64MultiArray'](
            layout=types['std_msgs/msg/MultiArrayLayout'](dim=dim_messages, data_offset=0),
            data=np.zeros(size))
        raw = bytes(store.serialize_cdr(message, 'std_msgs/msg/Float64MultiArray'))
        self.prefix = raw[:len(raw) - 8 * size]
        self.size = size
        check = types['std_msgs/msg/Float64MultiArray'](
            layout=message.layout, data=np.arange(size, dtype=float))
        assert self.encode(np.arange(size, dtype=float)) == bytes(
            store.serialize_cdr(check, 'std_msgs/msg/Float64MultiArray'))

    def encode(self, values):
        return self.prefix + np.ascontiguousarray(values, '<f8').tobytes()


def write_bag(path, duration=60.0, joints=14, period_ns=1_000_000, seed=1):
    """Write the synthetic bag; return (message count, seconds taken)."""
    start = time.perf_counter()
    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    names = joint_names(joints)
    n = len(names)
    steps = int(round(duration * 1e9 / period_ns))
    rng = np.random.default_rng(seed)
    t = np.arange(steps) * (period_ns * 1e-9)
    phase = np.linspace(0.0, np.pi, n)
    ref = np.stack([np.sin(t[:, None] + phase + d * np.pi / 2) for d in range(4)], axis=1)
    error = 1e-3 * np.exp(-t)[:, None] + 1e-5 * rng.standard_normal((steps, n))
    position = ref[:, 0] + error
    velocity = ref[:, 1] + 1e-4 * rng.standard_normal((steps, n))
    current = 2.0 * np.cos(t[:, None] + phase)
    command = 3.0 * np.sin(t[:, None] + phase) + 1e-3 * rng.standard_normal((steps, n))
    truth = np.stack((np.zeros((steps, n)), 4000.0 * np.sin(t[:, None] + phase)), axis=1)
    estimate = truth + 5.0 * rng.standard_normal(truth.shape)
    diagnostics = np.stack((error, 10 * error, 100 * error, 6.0 + 0 * error), axis=1)
    motor = np.stack((current, np.vstack((np.zeros((1, n)), command[:-1]))), axis=1)

    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()

    def add(topic, msgtype):
        return writer.add_connection(topic, msgtype, typestore=store)

    clock = add('/clock', 'rosgraph_msgs/msg/Clock')
    joint_states = add('/joint_states', 'sensor_msgs/msg/JointState')
    arrays = [
        (add('/motor_states', 'std_msgs/msg/Float64MultiArray'),
         ArrayMessages(store, [('quantity', 2), ('joint', n)]), motor),
        (add('/disturbances/true', 'std_msgs/msg/Float64MultiArray'),
         ArrayMessages(store, [('channel', 2), ('joint', n)]), truth),
    ]
    poses = [add(f'/{side}_ee/pose', 'geometry_msgs/msg/PoseStamped') for side in SIDES]
    wrenches = [add(f'/{side}_wrist/wrench', 'geometry_msgs/msg/WrenchStamped')
                for side in SIDES]
    later = [
        (add('/disturbances/estimate', 'std_msgs/msg/Float64MultiArray'),
         ArrayMessages(store, [('channel', 2), ('joint', n)]), estimate),
        (add('/reference', 'std_msgs/msg/Float64MultiArray'),
         ArrayMessages(store, [('derivative', 4), ('joint', n)]), ref),
        (add('/motor_voltage_controller/commands', 'std_msgs/msg/Float64MultiArray'),
         ArrayMessages(store, [('joint', n)]), command),
        (add('/motor_voltage_controller/diagnostics', 'std_msgs/msg/Float64MultiArray'),
         ArrayMessages(store, [('s1,s2,s3,delta3', 4), ('joint', n)]), diagnostics),
    ]
    Time = types['builtin_interfaces/msg/Time']
    Header = types['std_msgs/msg/Header']
    JointState = types['sensor_msgs/msg/JointState']
    Pose = types['geometry_msgs/msg/Pose']
    Point = types['geometry_msgs/msg/Point']
    Quaternion = types['geometry_msgs/msg/Quaternion']
    Wrench = types['geometry_msgs/msg/Wrench']
    Vector3 = types['geometry_msgs/msg/Vector3']
    effort = np.zeros(n)
    count = 0
    write = writer.write
    serialize = store.serialize_cdr
    for k in range(steps):
        stamp_ns = k * period_ns
        stamp = Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
        write(clock, stamp_ns, bytes(serialize(types['rosgraph_msgs/msg/Clock'](clock=stamp),
                                               'rosgraph_msgs/msg/Clock')))
        message = JointState(header=Header(stamp=stamp, frame_id=''), name=names,
                             position=position[k], velocity=velocity[k], effort=effort)
        write(joint_states, stamp_ns, bytes(serialize(message, 'sensor_msgs/msg/JointState')))
        for connection, encoder, values in arrays:
            write(connection, stamp_ns, encoder.encode(values[k]))
        for row, side in enumerate(SIDES):
            pose = types['geometry_msgs/msg/PoseStamped'](
                header=Header(stamp=stamp, frame_id=f'{side}_base'),
                pose=Pose(position=Point(x=0.5, y=0.1 * row, z=float(np.sin(t[k]))),
                          orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)))
            write(poses[row], stamp_ns,
                  bytes(serialize(pose, 'geometry_msgs/msg/PoseStamped')))
            wrench = types['geometry_msgs/msg/WrenchStamped'](
                header=Header(stamp=stamp, frame_id=f'{side}_ee'),
                wrench=Wrench(force=Vector3(x=0.0, y=0.0, z=-9.81),
                              torque=Vector3(x=0.0, y=0.0, z=0.0)))
            write(wrenches[row], stamp_ns,
                  bytes(serialize(wrench, 'geometry_msgs/msg/WrenchStamped')))
        for connection, encoder, values in later:
            write(connection, stamp_ns, encoder.encode(values[k]))
        count += 12
    writer.close()
    return count, time.perf_counter() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=60.0, help='run length in s')
    parser.add_argument('--joints', type=int, default=14, help='number of joints')
    parser.add_argument('--keep', help='write the bag and the report under this directory')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as scratch:
        base = Path(args.keep) if args.keep else Path(scratch)
        base.mkdir(parents=True, exist_ok=True)
        bag = base / 'bench_bag'
        if bag.exists():
            sys.exit(f'bench_report: {bag} exists; remove it or choose another --keep')
        count, seconds = write_bag(bag, args.duration, args.joints)
        size = sum(p.stat().st_size for p in bag.iterdir()) / 2**20
        print(f'bench_report: wrote {bag}: {count} messages, {size:.1f} MiB, '
              f'{args.duration:g} s x {args.joints} joints at 1 kHz ({seconds:.1f} s)')
        start = time.perf_counter()
        result = subprocess.run(
            [sys.executable, '-m', 'absmc_analysis.report', str(bag), '--out',
             str(base / 'bench_report'), '--controller', 'absmc'],
            capture_output=True, text=True)
        wall = time.perf_counter() - start
        peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        sys.stdout.write(result.stdout)
        sys.stderr.write(result.stderr)
        print(f'bench_report: report exit code {result.returncode}, wall time {wall:.2f} s, '
              f'peak RSS {peak_mib:.0f} MiB (limits: 20 s, 1024 MiB)')
        return result.returncode


if __name__ == '__main__':
    sys.exit(main())
