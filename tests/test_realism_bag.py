"""bag_reader with the ground-truth topics of a realistic plant: the truth is evaluated.

Synthetic bags (rosbags, no ROS): the measured and the true states differ everywhere, so
each assertion tells which one the trace took.
"""

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from absmc_analysis.bag_reader import read_trace
from absmc_analysis.errors import AnalysisError
from absmc_common import graph

STORE = get_typestore(Stores.ROS2_JAZZY)
TYPES = STORE.types
K, N, PERIOD_NS = 40, 2, 1_000_000
JOINT_STATE = 'sensor_msgs/msg/JointState'
ARRAY = 'std_msgs/msg/Float64MultiArray'


def array(dims, values):
    dimensions, stride = [], int(np.prod([size for _, size in dims]))
    for label, size in dims:
        dimensions.append(TYPES['std_msgs/msg/MultiArrayDimension'](
            label=label, size=size, stride=stride))
        stride //= size
    layout = TYPES['std_msgs/msg/MultiArrayLayout'](dim=dimensions, data_offset=0)
    return TYPES[ARRAY](layout=layout, data=np.ascontiguousarray(values, float).ravel())


def joint_state(k, position, velocity):
    sec, nanosec = divmod(k * PERIOD_NS, 1_000_000_000)
    header = TYPES['std_msgs/msg/Header'](
        stamp=TYPES['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec), frame_id='')
    return TYPES[JOINT_STATE](header=header, name=['joint_1', 'joint_2'], position=position,
                              velocity=velocity, effort=np.zeros(N))


def synthetic_run(seed=0):
    rng = np.random.default_rng(seed)
    run = {key: rng.normal(size=(K, N)) for key in (
        'position', 'velocity', 'current', 'true_position', 'true_velocity', 'true_current',
        'command', 'applied')}
    run['reference'] = rng.normal(size=(K, 4, N))
    run['disturbance'] = rng.normal(size=(K, 2, N))
    return run


def write_bag(path, run, truth=(graph.TOPIC_TRUE_JOINT_STATES, graph.TOPIC_TRUE_MOTOR_STATES),
              skip=()):
    """The graph's topics of ``run``; ``truth``: the ground-truth topics written; ``skip``:
    (topic, sample) pairs left out."""
    topics = {graph.TOPIC_JOINT_STATES: JOINT_STATE, graph.TOPIC_MOTOR_STATES: ARRAY,
              graph.TOPIC_TRUE_DISTURBANCES: ARRAY, graph.TOPIC_REFERENCE: ARRAY,
              graph.TOPIC_COMMANDS: ARRAY}
    topics.update({topic: JOINT_STATE if 'joint' in topic else ARRAY for topic in truth})
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {t: writer.add_connection(t, m, typestore=STORE) for t, m in topics.items()}
        for k in range(K):
            # row 1 of sample k: the voltage applied over the sample before
            applied = run['applied'][k - 1] if k else np.zeros(N)
            messages = {
                graph.TOPIC_JOINT_STATES: joint_state(k, run['position'][k],
                                                      run['velocity'][k]),
                graph.TOPIC_MOTOR_STATES: array((('quantity', 2), ('joint', N)),
                                                np.vstack((run['current'][k], applied))),
                graph.TOPIC_TRUE_JOINT_STATES: joint_state(k, run['true_position'][k],
                                                           run['true_velocity'][k]),
                graph.TOPIC_TRUE_MOTOR_STATES: array((('quantity', 2), ('joint', N)),
                                                     np.vstack((run['true_current'][k],
                                                                applied))),
                graph.TOPIC_TRUE_DISTURBANCES: array((('channel', 2), ('joint', N)),
                                                     run['disturbance'][k]),
                graph.TOPIC_REFERENCE: array((('derivative', 4), ('joint', N)),
                                             run['reference'][k]),
                graph.TOPIC_COMMANDS: array(((graph.command_label(k), N),), run['command'][k]),
            }
            for topic, message in messages.items():
                if topic in connections and (topic, k) not in skip:
                    writer.write(connections[topic], k * PERIOD_NS,
                                 STORE.serialize_cdr(message, topics[topic]))
    return path


def test_the_truth_is_evaluated_and_the_measurement_kept(tmp_path):
    run = synthetic_run()
    trace = read_trace(write_bag(tmp_path / 'bag', run))
    np.testing.assert_array_equal(trace.position, run['true_position'])
    np.testing.assert_array_equal(trace.velocity, run['true_velocity'])
    np.testing.assert_array_equal(trace.current, run['true_current'])
    np.testing.assert_array_equal(trace.measured_position, run['position'])
    np.testing.assert_array_equal(trace.measured_velocity, run['velocity'])
    np.testing.assert_array_equal(trace.measured_current, run['current'])
    # the controller's command, and the drive's voltage beside it (never applied: the last)
    np.testing.assert_array_equal(trace.command, run['command'])
    np.testing.assert_array_equal(trace.applied_voltage[:-1], run['applied'][:-1])
    assert np.isnan(trace.applied_voltage[-1]).all()


def test_without_the_truth_the_measurement_is_evaluated(tmp_path):
    run = synthetic_run()
    trace = read_trace(write_bag(tmp_path / 'bag', run, truth=()))
    np.testing.assert_array_equal(trace.position, run['position'])
    np.testing.assert_array_equal(trace.current, run['current'])
    assert trace.measured_position is None and trace.applied_voltage is None
    np.testing.assert_array_equal(trace.command[:-1], run['applied'][:-1])


def test_half_of_the_truth_is_refused(tmp_path):
    bag = write_bag(tmp_path / 'bag', synthetic_run(), truth=(graph.TOPIC_TRUE_JOINT_STATES,))
    with pytest.raises(AnalysisError, match='ground_truth/joint_states but not '
                       '/arm_sim/ground_truth/motor_states') as caught:
        read_trace(bag)
    assert '\n' not in str(caught.value)


def test_a_sample_missing_from_the_truth_is_refused(tmp_path):
    bag = write_bag(tmp_path / 'bag', synthetic_run(),
                    skip={(graph.TOPIC_TRUE_JOINT_STATES, 7), (graph.TOPIC_TRUE_MOTOR_STATES, 7)})
    with pytest.raises(AnalysisError, match=r'no message for the sample at 0\.007000000 s'):
        read_trace(bag)
