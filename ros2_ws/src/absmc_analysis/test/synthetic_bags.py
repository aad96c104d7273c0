"""Synthetic rosbag2 bags of the graph's topics, written with rosbags (no ROS needed).

Shared by the tests of this package (conftest.py puts this folder on sys.path).
"""

import json
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from absmc_analysis import bag_files

STORE = get_typestore(Stores.ROS2_JAZZY)
Time = STORE.types['builtin_interfaces/msg/Time']
Header = STORE.types['std_msgs/msg/Header']
JointState = STORE.types['sensor_msgs/msg/JointState']
Clock = STORE.types['rosgraph_msgs/msg/Clock']
Float64MultiArray = STORE.types['std_msgs/msg/Float64MultiArray']
MultiArrayLayout = STORE.types['std_msgs/msg/MultiArrayLayout']
MultiArrayDimension = STORE.types['std_msgs/msg/MultiArrayDimension']
PoseStamped = STORE.types['geometry_msgs/msg/PoseStamped']
Pose = STORE.types['geometry_msgs/msg/Pose']
Point = STORE.types['geometry_msgs/msg/Point']
Quaternion = STORE.types['geometry_msgs/msg/Quaternion']

PERIOD_NS = 1_000_000
NAMES = ['joint_1', 'joint_2']


def labelled(dims, values):
    """A Float64MultiArray with layout.dim filled, as the graph's nodes publish it."""
    stride = int(np.prod([size for _, size in dims])) if dims else 0
    dimensions = []
    for label, size in dims:
        dimensions.append(MultiArrayDimension(label=label, size=size, stride=stride))
        stride //= max(size, 1)
    layout = MultiArrayLayout(dim=dimensions, data_offset=0)
    return Float64MultiArray(layout=layout, data=np.ascontiguousarray(values, float).ravel())


def synthetic_run(k, n=2, seed=0):
    """Arrays of a K-sample run of n joints (not physical, but distinct everywhere)."""
    rng = np.random.default_rng(seed)
    t = np.arange(k) * PERIOD_NS * 1e-9
    run = {
        'stamp_ns': np.arange(k, dtype=np.int64) * PERIOD_NS,
        'position': np.sin(t)[:, None] + rng.normal(0, 1e-3, (k, n)),
        'velocity': rng.normal(size=(k, n)),
        'effort': rng.normal(size=(k, n)),
        'motor': rng.normal(size=(k, 2, n)),
        'reference': np.stack([np.sin(t), np.cos(t), -np.sin(t), -np.cos(t)], 1)[:, :, None]
        * np.ones(n),
        'command': rng.normal(size=(k, n)),
        'truth': rng.normal(size=(k, 2, n)),
        'estimate': rng.normal(size=(k, 2, n)),
        'diagnostics': rng.normal(size=(k, 4, n)),
        'ee_position': rng.normal(size=(k, 2, 3)),
        'ee_reference': rng.normal(size=(k, 2, 3)),
    }
    # As arm_sim reports it: row 1 of sample k + 1 is the command applied over [t_k, t_k+1].
    run['motor'][0, 1] = 0.0
    run['motor'][1:, 1] = run['command'][:-1]
    return run


TOPICS = {
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/motor_states': 'std_msgs/msg/Float64MultiArray',
    '/disturbances/true': 'std_msgs/msg/Float64MultiArray',
    '/disturbances/estimate': 'std_msgs/msg/Float64MultiArray',
    '/reference': 'std_msgs/msg/Float64MultiArray',
    '/motor_voltage_controller/commands': 'std_msgs/msg/Float64MultiArray',
    '/motor_voltage_controller/diagnostics': 'std_msgs/msg/Float64MultiArray',
}
DUAL_ARM_TOPICS = dict(TOPICS, **{
    '/left_ee/pose': 'geometry_msgs/msg/PoseStamped',
    '/right_ee/pose': 'geometry_msgs/msg/PoseStamped',
    '/end_effector/reference': 'std_msgs/msg/Float64MultiArray',
})


def pose(stamp, frame, position):
    return PoseStamped(header=Header(stamp=stamp, frame_id=frame),
                       pose=Pose(position=Point(x=position[0], y=position[1], z=position[2]),
                                 orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)))


def sample_messages(run, i):
    """The messages of sample i, topic -> message, in the graph's publishing order."""
    n = run['position'].shape[1]
    sec, nanosec = divmod(int(run['stamp_ns'][i]), 1_000_000_000)
    stamp = Time(sec=sec, nanosec=nanosec)
    return {
        '/clock': Clock(clock=stamp),
        '/joint_states': JointState(
            header=Header(stamp=stamp, frame_id=''), name=list(NAMES[:n]),
            position=run['position'][i], velocity=run['velocity'][i], effort=run['effort'][i]),
        '/motor_states': labelled((('quantity', 2), ('joint', n)), run['motor'][i]),
        '/disturbances/true': labelled((('channel', 2), ('joint', n)), run['truth'][i]),
        '/disturbances/estimate': labelled((('channel', 2), ('joint', n)), run['estimate'][i]),
        '/reference': labelled((('derivative', 4), ('joint', n)), run['reference'][i]),
        '/motor_voltage_controller/commands': labelled((('joint', n),), run['command'][i]),
        '/motor_voltage_controller/diagnostics': labelled(
            (('s1,s2,s3,delta3', 4), ('joint', n)), run['diagnostics'][i]),
        '/left_ee/pose': pose(stamp, 'left_base', run['ee_position'][i, 0]),
        '/right_ee/pose': pose(stamp, 'right_base', run['ee_position'][i, 1]),
        '/end_effector/reference': labelled((('arm', 2), ('axis', 3)), run['ee_reference'][i]),
    }


def write_bag(path, run, counts=None, skip=None, topics=TOPICS, recorder=None):
    """Write run as a rosbag2 bag; counts: topic -> messages to keep, skip: (topic, i).

    skip may also be a set of (topic, i) pairs.
    """
    counts = counts or {}
    skipped = {skip} if isinstance(skip, tuple) else set(skip or ())
    k = run['stamp_ns'].size
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {topic: writer.add_connection(topic, msgtype, typestore=STORE)
                       for topic, msgtype in topics.items()}
        if recorder is not None:
            writer.set_custom_data(bag_files.RECORDER_INFO_KEY, json.dumps(recorder))
        for i in range(k):
            for topic, message in sample_messages(run, i).items():
                if topic not in connections or i >= counts.get(topic, k) \
                        or (topic, i) in skipped:
                    continue
                data = STORE.serialize_cdr(message, topics[topic])
                writer.write(connections[topic], int(run['stamp_ns'][i]), data)
    return Path(path)
