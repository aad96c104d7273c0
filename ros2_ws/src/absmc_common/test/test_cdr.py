"""The CDR codecs against rclpy's serializer (the reference) and rosbags' big-endian one."""

from geometry_msgs.msg import PoseStamped, WrenchStamped
import numpy as np
import pytest
from rclpy import serialization
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from absmc_common.cdr import ClockDecoder, ClockEncoder, JointStateDecoder, JointStateEncoder
from absmc_common.cdr import MultiArrayDecoder, MultiArrayEncoder, PoseStampedEncoder
from absmc_common.cdr import WrenchStampedEncoder
from absmc_common.errors import AbsmcError

NAMES = tuple(f'{side}_joint_{i}' for side in ('left', 'right') for i in range(1, 8))
T_NS = 12_345_678_901


def rclpy_joint_state(names, position, velocity, effort, t_ns=T_NS, frame_id=''):
    message = JointState(name=list(names), position=list(position), velocity=list(velocity),
                         effort=list(effort))
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    message.header.frame_id = frame_id
    return serialization.serialize_message(message)


def rclpy_multiarray(dims, values):
    message = Float64MultiArray(data=list(np.ravel(values)))
    stride = int(np.prod([size for _, size in dims]))
    for label, size in dims:
        message.layout.dim.append(MultiArrayDimension(label=label, size=size, stride=stride))
        stride //= max(size, 1)
    return serialization.serialize_message(message)


@pytest.mark.parametrize('names', [NAMES, ('joint_1',), ()])
def test_joint_state_encoder_is_read_back_by_rclpy(names):
    rng = np.random.default_rng(1)
    q, dq, effort = rng.normal(size=(3, len(names)))
    raw = JointStateEncoder(names).encode(T_NS, q, dq, effort)
    message = serialization.deserialize_message(raw, JointState)
    assert tuple(message.name) == names
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (12, 345_678_901)
    np.testing.assert_array_equal(message.position, q)
    np.testing.assert_array_equal(message.velocity, dq)
    np.testing.assert_array_equal(message.effort, effort)
    # Our decoder reads rclpy's message identically (rclpy leaves padding uninitialised and,
    # for empty arrays, adds unwritten bytes at the end).
    reference = rclpy_joint_state(names, q, dq, effort)
    assert len(raw) == len(reference) or not names
    ours, theirs = JointStateDecoder().decode(raw), JointStateDecoder().decode(reference)
    assert ours.names == theirs.names == names and ours.stamp_ns == theirs.stamp_ns
    np.testing.assert_array_equal(ours.effort, theirs.effort)


@pytest.mark.parametrize('dims', [(('joint', 1),), (('channel', 2), ('joint', 14)),
                                  (('s1,s2,s3,delta3', 4), ('joint', 7)), (('empty', 0),)])
def test_multiarray_encoder_is_read_back_by_rclpy(dims):
    shape = tuple(size for _, size in dims)
    values = np.arange(np.prod(shape), dtype=float).reshape(shape) * 0.25 - 1.0
    raw = MultiArrayEncoder(dims).encode(values)
    message = serialization.deserialize_message(raw, Float64MultiArray)
    assert [(d.label, d.size) for d in message.layout.dim] == list(dims)
    assert [d.stride for d in message.layout.dim] == [
        int(np.prod(shape[i:])) for i in range(len(shape))]
    np.testing.assert_array_equal(message.data, values.ravel())


def test_clock_pose_and_wrench_encoders_are_read_back_by_rclpy():
    clock = serialization.deserialize_message(ClockEncoder().encode(T_NS), Clock)
    assert (clock.clock.sec, clock.clock.nanosec) == (12, 345_678_901)
    pose = serialization.deserialize_message(
        PoseStampedEncoder('left_base').encode(T_NS, [0.4, -0.2, 0.1], [0, 0, 0.6, 0.8]),
        PoseStamped)
    assert pose.header.frame_id == 'left_base'
    assert (pose.pose.position.x, pose.pose.position.y, pose.pose.position.z) == (0.4, -0.2, 0.1)
    assert (pose.pose.orientation.z, pose.pose.orientation.w) == (0.6, 0.8)
    wrench = serialization.deserialize_message(
        WrenchStampedEncoder('right_ee').encode(T_NS, [1, 2, 3], [4, 5, 6]), WrenchStamped)
    assert wrench.header.frame_id == 'right_ee'
    assert (wrench.wrench.force.z, wrench.wrench.torque.x) == (3.0, 4.0)


def test_encoder_refuses_the_wrong_number_of_values():
    with pytest.raises(AbsmcError, match='position: expected 14 values, got 13'):
        JointStateEncoder(NAMES).encode(0, np.zeros(13), np.zeros(14), np.zeros(14))
    with pytest.raises(AbsmcError, match='data: expected 2 values, got 3'):
        MultiArrayEncoder((('joint', 2),)).encode([1.0, 2.0, 3.0])


def test_joint_state_decoder_reads_rclpy_messages_walked_and_cached():
    decoder = JointStateDecoder()
    for k in range(3):
        values = np.random.default_rng(k).normal(size=(3, 14))
        sample = decoder.decode(rclpy_joint_state(NAMES, *values, t_ns=T_NS + k))
        assert sample.stamp_ns == T_NS + k and sample.names == NAMES
        np.testing.assert_array_equal(
            np.vstack((sample.position, sample.velocity, sample.effort)), values)
    # Our own encoder's messages hit the cached layout (zero padding, fixed lengths).
    encoder = JointStateEncoder(NAMES)
    for k in range(3):
        sample = decoder.decode(encoder.encode(k, np.full(14, k), np.zeros(14), np.ones(14)))
        assert sample.stamp_ns == k and sample.position[0] == k and sample.effort[13] == 1.0
    assert decoder._hit(encoder.encode(5, np.zeros(14), np.zeros(14), np.zeros(14)))
    # A message of another layout after the cached one is walked again, not misread.
    other = decoder.decode(rclpy_joint_state(('a', 'b'), [1, 2], [3, 4], [5, 6]))
    assert other.names == ('a', 'b') and list(other.effort) == [5.0, 6.0]


def test_multiarray_decoder_reads_rclpy_messages_and_checks_the_shape():
    decoder = MultiArrayDecoder()
    values = np.arange(28.0).reshape(2, 14)
    dims, data = decoder.decode(rclpy_multiarray((('channel', 2), ('joint', 14)), values))
    assert dims == (('channel', 2), ('joint', 14))
    np.testing.assert_array_equal(data, values.ravel())
    np.testing.assert_array_equal(
        decoder.decode_shaped(MultiArrayEncoder(dims).encode(values), (2, 14)), values)
    with pytest.raises(AbsmcError, match=r'28 values, expected 14 \(shape \(14,\)\)'):
        decoder.decode_shaped(MultiArrayEncoder(dims).encode(values), (14,))
    # Another length right after a cached layout.
    assert decoder.decode_shaped(rclpy_multiarray((('joint', 3),), [1, 2, 3]), (3,))[2] == 3


def test_decoders_read_big_endian_messages():
    store = get_typestore(Stores.ROS2_JAZZY)
    names = store.types
    time = names['builtin_interfaces/msg/Time'](sec=3, nanosec=7)
    header = names['std_msgs/msg/Header'](stamp=time, frame_id='base')
    joint_state = names['sensor_msgs/msg/JointState'](
        header=header, name=['j1', 'j2'], position=np.array([1.0, 2.0]),
        velocity=np.array([3.0, 4.0]), effort=np.array([5.0, 6.0]))
    raw = store.serialize_cdr(joint_state, 'sensor_msgs/msg/JointState', little_endian=False)
    sample = JointStateDecoder().decode(raw)
    assert sample.stamp_ns == 3_000_000_007 and sample.names == ('j1', 'j2')
    np.testing.assert_array_equal(sample.velocity, [3.0, 4.0])
    layout = names['std_msgs/msg/MultiArrayLayout'](
        dim=[names['std_msgs/msg/MultiArrayDimension'](label='joint', size=2, stride=2)],
        data_offset=0)
    array = names['std_msgs/msg/Float64MultiArray'](layout=layout, data=np.array([1.5, -2.5]))
    raw = store.serialize_cdr(array, 'std_msgs/msg/Float64MultiArray', little_endian=False)
    np.testing.assert_array_equal(MultiArrayDecoder().decode_shaped(raw, (2,)), [1.5, -2.5])
    clock = names['rosgraph_msgs/msg/Clock'](clock=time)
    raw = store.serialize_cdr(clock, 'rosgraph_msgs/msg/Clock', little_endian=False)
    assert ClockDecoder().decode(raw) == 3_000_000_007


@pytest.mark.parametrize('cut', [0, 3, 11, 20, 100, -1])
def test_truncated_joint_state_is_an_error_naming_the_field(cut):
    raw = JointStateEncoder(NAMES).encode(T_NS, np.zeros(14), np.zeros(14), np.zeros(14))
    with pytest.raises(AbsmcError, match='JointState: '):
        JointStateDecoder().decode(raw[:cut])


def test_malformed_messages_are_errors_that_say_what_is_wrong():
    raw = MultiArrayEncoder((('joint', 2),)).encode([1.0, 2.0])
    with pytest.raises(AbsmcError, match='not a plain CDR message'):
        MultiArrayDecoder().decode(b'\x00\x07\x00\x00' + raw[4:])
    assert MultiArrayDecoder().decode(raw + bytes(8))[1][1] == 2.0     # trailing padding
    with pytest.raises(AbsmcError, match='9 bytes after data, the last field'):
        MultiArrayDecoder().decode(raw + bytes(9))
    with pytest.raises(AbsmcError, match=r'data runs past the end of the message'):
        MultiArrayDecoder().decode(raw[:-4])
    unterminated = bytearray(raw)
    unterminated[17] = ord('x')                 # the NUL of the label 'joint'
    with pytest.raises(AbsmcError, match='not a terminated string'):
        MultiArrayDecoder().decode(bytes(unterminated))
    with pytest.raises(AbsmcError, match='Clock: header.stamp runs past the end'):
        ClockDecoder().decode(ClockEncoder().encode(1)[:8])
