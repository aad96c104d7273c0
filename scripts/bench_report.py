#!/usr/bin/env python3
"""Benchmark of the report on a long run: a synthetic 60 s bag of the 14-joint dual arm.

Writes, with rosbags' Writer (rosbag2 version 9, MCAP storage, as the recorder does) and the
nodes' own CDR encoders (absmc_common.cdr), a bag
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

from absmc_common.cdr import ClockEncoder, JointStateEncoder, MultiArrayEncoder
from absmc_common.cdr import PoseStampedEncoder, WrenchStampedEncoder

SIDES = ('left', 'right')


def joint_names(count):
    """left_joint_1..7, right_joint_1..7 for 14, else joint_1..n."""
    if count == 14:
        return [f'{side}_joint_{k}' for side in SIDES for k in range(1, 8)]
    return [f'joint_{k + 1}' for k in range(count)]


def write_bag(path, duration=60.0, joints=14, period_ns=1_000_000, seed=1):
    """Write the synthetic bag; return (message count, seconds taken)."""
    start = time.perf_counter()
    store = get_typestore(Stores.ROS2_JAZZY)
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
         MultiArrayEncoder([('quantity', 2), ('joint', n)]), motor),
        (add('/disturbances/true', 'std_msgs/msg/Float64MultiArray'),
         MultiArrayEncoder([('channel', 2), ('joint', n)]), truth),
    ]
    poses = [add(f'/{side}_ee/pose', 'geometry_msgs/msg/PoseStamped') for side in SIDES]
    wrenches = [add(f'/{side}_wrist/wrench', 'geometry_msgs/msg/WrenchStamped')
                for side in SIDES]
    later = [
        (add('/disturbances/estimate', 'std_msgs/msg/Float64MultiArray'),
         MultiArrayEncoder([('channel', 2), ('joint', n)]), estimate),
        (add('/reference', 'std_msgs/msg/Float64MultiArray'),
         MultiArrayEncoder([('derivative', 4), ('joint', n)]), ref),
        (add('/motor_voltage_controller/commands', 'std_msgs/msg/Float64MultiArray'),
         MultiArrayEncoder([('joint', n)]), command),
        (add('/motor_voltage_controller/diagnostics', 'std_msgs/msg/Float64MultiArray'),
         MultiArrayEncoder([('s1,s2,s3,delta3', 4), ('joint', n)]), diagnostics),
    ]
    clock_encoder = ClockEncoder()
    joint_encoder = JointStateEncoder(names)
    pose_encoders = [PoseStampedEncoder(f'{side}_base') for side in SIDES]
    wrench_encoders = [WrenchStampedEncoder(f'{side}_ee') for side in SIDES]
    orientation = np.array([0.0, 0.0, 0.0, 1.0])
    force, torque = np.array([0.0, 0.0, -9.81]), np.zeros(3)
    effort = np.zeros(n)
    count = 0
    write = writer.write
    for k in range(steps):
        stamp_ns = k * period_ns
        write(clock, stamp_ns, clock_encoder.encode(stamp_ns))
        write(joint_states, stamp_ns,
              joint_encoder.encode(stamp_ns, position[k], velocity[k], effort))
        for connection, encoder, values in arrays:
            write(connection, stamp_ns, encoder.encode(values[k]))
        for row in range(len(SIDES)):
            write(poses[row], stamp_ns, pose_encoders[row].encode(
                stamp_ns, [0.5, 0.1 * row, float(np.sin(t[k]))], orientation))
            write(wrenches[row], stamp_ns, wrench_encoders[row].encode(stamp_ns, force, torque))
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
