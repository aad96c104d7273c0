"""CDR encoders and decoders for the graph's fixed-layout messages (ROS-free, numpy only).

The nodes exchange std_msgs/Float64MultiArray, sensor_msgs/JointState, rosgraph_msgs/Clock,
geometry_msgs/PoseStamped and geometry_msgs/WrenchStamped a thousand times a second. rclpy
turns every message into Python objects and back (``convert_from_py``/``convert_to_py``),
which costs more CPU per sample than the control law. These classes write and read the same
bytes directly: XCDR1 (plain CDR), as rmw_fastrtps and rosbag2 use, with a 4-byte
encapsulation header and every primitive aligned to its size relative to the end of that
header. Up to 8 bytes after the last field are accepted: rclpy's serializer sizes a message
by an estimate that counts alignment before empty sequences, and leaves the rest unwritten.
rclpy publishes ``bytes`` as they are (``Publisher.publish`` takes them) and hands raw
subscriptions ``bytes``, so the wire format, the topic types and the recorded bags are
unchanged.

Encoders hold one buffer laid out once for a fixed shape; ``encode`` writes the changing
fields in place and returns a copy. Decoders walk any valid message (either byte order) and
remember the layout of the last one: the next message of the same length whose constant
bytes (labels, names, sizes) are equal is read at the remembered offsets. A malformed
message raises :class:`~absmc_common.errors.AbsmcError`, naming what is wrong.
"""

from dataclasses import dataclass
import math
import struct

import numpy as np

from absmc_common.errors import AbsmcError
from absmc_common.graph import COMMAND_DIM_LABEL, command_label, COMMAND_SAMPLE_DIGITS

_HEADER = b'\x00\x01\x00\x00'            # CDR_LE, no options
_BODY = 4                               # alignment is relative to the end of the header


def _pad(position, size):
    """Bytes of padding before a primitive of ``size`` bytes at ``position``."""
    return (-(position - _BODY)) % size


class _Writer:
    """Builds a message template: appends fields and records where the variable ones go."""

    def __init__(self):
        self.buffer = bytearray(_HEADER)

    def align(self, size):
        self.buffer += bytes(_pad(len(self.buffer), size))

    def uint32(self, value):
        self.align(4)
        self.buffer += struct.pack('<I', value)

    def string(self, text):
        encoded = text.encode('utf-8') + b'\0'
        self.uint32(len(encoded))
        self.buffer += encoded

    def stamp(self):
        """Room for a builtin_interfaces/Time; returns its offset."""
        self.align(4)
        offset = len(self.buffer)
        self.buffer += bytes(8)
        return offset

    def doubles(self, count, sequence=True):
        """Room for ``count`` float64 (a sequence when ``sequence``); returns the offset."""
        if sequence:
            self.uint32(count)
        if count or not sequence:
            self.align(8)
        offset = len(self.buffer)
        self.buffer += bytes(8 * count)
        return offset


class _Template:
    """A laid-out message: ``fields`` are float64 views into the buffer, by name."""

    def __init__(self, writer, stamp_offset, fields):
        self._buffer = writer.buffer
        self._stamp_offset = stamp_offset
        self.fields = {name: np.frombuffer(self._buffer, '<f8', count, offset)
                       for name, (offset, count) in fields.items()}

    def _set_stamp(self, t_ns):
        sec, nanosec = divmod(int(t_ns), 1_000_000_000)
        struct.pack_into('<iI', self._buffer, self._stamp_offset, sec, nanosec)

    def _write(self, name, values):
        view = self.fields[name]
        values = np.asarray(values, dtype=float)
        if values.size != view.size:
            raise AbsmcError(f'{name}: expected {view.size} values, got {values.size}')
        view[:] = values.reshape(-1)

    def _bytes(self):
        return bytes(self._buffer)


class MultiArrayEncoder(_Template):
    """std_msgs/Float64MultiArray with a fixed labelled layout.

    Parameters
    ----------
    dims : sequence of (str, int)
        Label and size of every dimension, outermost first (row-major data); strides as
        the MultiArrayLayout documentation defines them.
    """

    def __init__(self, dims):
        self.shape = tuple(int(size) for _, size in dims)
        size = int(np.prod(self.shape)) if self.shape else 0
        writer = _Writer()
        writer.uint32(len(dims))
        stride = size
        for label, dim_size in dims:
            writer.string(label)
            writer.uint32(int(dim_size))
            writer.uint32(stride)
            stride //= max(int(dim_size), 1)
        writer.uint32(0)                                 # data_offset
        data = writer.doubles(size)
        super().__init__(writer, None, {'data': (data, size)})

    def encode(self, values):
        """Serialized message with ``values`` (array of this shape) as data."""
        self._write('data', values)
        return self._bytes()


# Where a command's sample stamp lies: after the header, the dimension count and the
# label's length, behind 'joint@' (absmc_common.graph.command_label).
_COMMAND_DIGITS = slice(_BODY + 8 + len(COMMAND_DIM_LABEL) + 1,
                        _BODY + 8 + len(COMMAND_DIM_LABEL) + 1 + COMMAND_SAMPLE_DIGITS)


class CommandEncoder(MultiArrayEncoder):
    """The controller's command: ``joint`` x n voltages, stamped with the sample they answer.

    Parameters
    ----------
    joint_count : int
        Number of joints n.
    """

    def __init__(self, joint_count):
        super().__init__(((command_label(0), joint_count),))

    def encode(self, sample, values):
        """Serialized command for sample ``sample`` (int >= 0): ``values`` (n,) in V."""
        digits = b'%0*d' % (COMMAND_SAMPLE_DIGITS, sample)
        if sample < 0 or len(digits) != COMMAND_SAMPLE_DIGITS:
            raise AbsmcError(f'command sample {sample}: expected 0 to '
                             f'{10 ** COMMAND_SAMPLE_DIGITS - 1}')
        self._buffer[_COMMAND_DIGITS] = digits
        return super().encode(values)


class JointStateEncoder(_Template):
    """sensor_msgs/JointState for fixed joint names, with position, velocity and effort.

    Parameters
    ----------
    names : sequence of str
        Joint names, in the order of the arrays.
    frame_id : str
        header.frame_id ('' as joint_state_broadcaster writes).
    """

    def __init__(self, names, frame_id=''):
        n = len(names)
        writer = _Writer()
        stamp = writer.stamp()
        writer.string(frame_id)
        writer.uint32(n)
        for name in names:
            writer.string(name)
        fields = {field: (writer.doubles(n), n) for field in ('position', 'velocity', 'effort')}
        super().__init__(writer, stamp, fields)

    def encode(self, t_ns, position, velocity, effort):
        """Serialized message stamped ``t_ns`` (int ns); arrays of shape (n,), SI units."""
        self._set_stamp(t_ns)
        self._write('position', position)
        self._write('velocity', velocity)
        self._write('effort', effort)
        return self._bytes()


class ClockEncoder(_Template):
    """rosgraph_msgs/Clock."""

    def __init__(self):
        writer = _Writer()
        super().__init__(writer, writer.stamp(), {})

    def encode(self, t_ns):
        """Serialized /clock message for ``t_ns`` (int ns)."""
        self._set_stamp(t_ns)
        return self._bytes()


class PoseStampedEncoder(_Template):
    """geometry_msgs/PoseStamped in a fixed frame."""

    def __init__(self, frame_id):
        writer = _Writer()
        stamp = writer.stamp()
        writer.string(frame_id)
        position = writer.doubles(3, sequence=False)
        orientation = writer.doubles(4, sequence=False)
        super().__init__(writer, stamp, {'position': (position, 3),
                                         'orientation': (orientation, 4)})

    def encode(self, t_ns, position, orientation):
        """Serialized pose: position (3,) in m, orientation (4,) quaternion x, y, z, w."""
        self._set_stamp(t_ns)
        self._write('position', position)
        self._write('orientation', orientation)
        return self._bytes()


class WrenchStampedEncoder(_Template):
    """geometry_msgs/WrenchStamped in a fixed frame."""

    def __init__(self, frame_id):
        writer = _Writer()
        stamp = writer.stamp()
        writer.string(frame_id)
        force = writer.doubles(3, sequence=False)
        torque = writer.doubles(3, sequence=False)
        super().__init__(writer, stamp, {'force': (force, 3), 'torque': (torque, 3)})

    def encode(self, t_ns, force, torque):
        """Serialized wrench: force (3,) in N, torque (3,) in N·m."""
        self._set_stamp(t_ns)
        self._write('force', force)
        self._write('torque', torque)
        return self._bytes()


# --- decoding -------------------------------------------------------------------------------

class _Reader:
    """Walks a CDR message, checking every read against the message's length."""

    def __init__(self, raw, what):
        self.raw = raw
        self.what = what
        if len(raw) < 4 or raw[0] != 0 or raw[1] not in (0, 1):
            raise AbsmcError(f'{what}: not a plain CDR message (header {bytes(raw[:4])!r}, '
                             'expected CDR_BE or CDR_LE)')
        self.little = raw[1] == 1
        self.float64 = np.dtype('<f8' if self.little else '>f8')
        self._u32 = struct.Struct('<I' if self.little else '>I')
        self.time_struct = struct.Struct('<iI' if self.little else '>iI')
        self.position = _BODY

    def _need(self, size, field):
        if self.position + size > len(self.raw):
            raise AbsmcError(f'{self.what}: {field} runs past the end of the message '
                             f'({len(self.raw)} bytes, needs {self.position + size})')

    def align(self, size):
        self.position += _pad(self.position, size)

    def uint32(self, field):
        self.align(4)
        self._need(4, field)
        (value,) = self._u32.unpack_from(self.raw, self.position)
        self.position += 4
        return value

    def string(self, field):
        length = self.uint32(field)
        self._need(length, field)
        if length == 0 or self.raw[self.position + length - 1] != 0:
            raise AbsmcError(f'{self.what}: {field} is not a terminated string')
        data = bytes(self.raw[self.position:self.position + length - 1])
        self.position += length
        try:
            return data.decode('utf-8')
        except UnicodeDecodeError:
            raise AbsmcError(f'{self.what}: {field} is not UTF-8 ({data!r})') from None

    def stamp_ns(self):
        self.align(4)
        self._need(8, 'header.stamp')
        sec, nanosec = self.time_struct.unpack_from(self.raw, self.position)
        self.position += 8
        return sec * 1_000_000_000 + nanosec

    def check_end(self, field):
        """Refuse more than one alignment unit of bytes after the last field."""
        trailing = len(self.raw) - self.position
        if trailing > 8:
            raise AbsmcError(f'{self.what}: {trailing} bytes after {field}, the last field')

    def doubles(self, field, count=None):
        """(offset, count) of a float64 sequence (or a fixed array of ``count``)."""
        if count is None:
            count = self.uint32(f'{field} length')
        if count:
            self.align(8)
        self._need(8 * count, field)
        offset = self.position
        self.position += 8 * count
        return offset, count


class _Cached:
    """Remembers the layout of the last message walked: its length and its constant bytes."""

    def __init__(self):
        self._length = None
        self._constant = ()

    def _hit(self, raw):
        if len(raw) != self._length:
            return False
        return all(raw[start:end] == expected for start, end, expected in self._constant)

    def _remember(self, raw, constant_ranges):
        self._length = len(raw)
        self._constant = tuple((start, end, bytes(raw[start:end]))
                               for start, end in constant_ranges if end > start)


class MultiArrayDecoder(_Cached):
    """Reads std_msgs/Float64MultiArray messages.

    ``decode`` returns ``(dims, data)``: the (label, size) pairs and the data as a read-only
    float64 array of the message's length (native byte order).
    """

    def __init__(self):
        super().__init__()
        self._dims = None

    def decode(self, raw):
        if self._hit(raw):
            return self._dims, np.frombuffer(raw, self._dtype, self._count, self._offset)
        reader = _Reader(raw, 'Float64MultiArray')
        dims = []
        for index in range(reader.uint32('layout.dim length')):
            label = reader.string(f'layout.dim[{index}].label')
            size = reader.uint32(f'layout.dim[{index}].size')
            reader.uint32(f'layout.dim[{index}].stride')
            dims.append((label, size))
        reader.uint32('layout.data_offset')
        offset, count = reader.doubles('data')
        reader.check_end('data')
        self._dims, self._offset, self._count, self._dtype = (
            tuple(dims), offset, count, reader.float64)
        self._remember(raw, [(0, offset)])
        return self._dims, np.frombuffer(raw, reader.float64, count, offset)

    def decode_shaped(self, raw, shape):
        """The data reshaped to ``shape``; AbsmcError when the message holds another size."""
        _, data = self.decode(raw)
        size = math.prod(shape)
        if data.size != size:
            raise AbsmcError(f'{data.size} values, expected {size} (shape {tuple(shape)})')
        return data.reshape(shape)


class CommandDecoder(MultiArrayDecoder):
    """Reads commands: ``decode_command(raw)`` returns ``(sample, data)``.

    ``sample`` is the sample stamped by :class:`CommandEncoder` (None for a message without
    a stamp: another publisher's), ``data`` the (n,) voltages; AbsmcError for a message
    that is not n values. The stamp's digits are left out of the remembered constant
    bytes, so consecutive commands are read without a parse.
    """

    def __init__(self, joint_count):
        super().__init__()
        self.shape = (int(joint_count),)
        label = command_label(0).encode('utf-8')
        # Bytes from the dimension count to the digits: count 1, label length, 'joint@'.
        self._prefix = (struct.pack('<II', 1, len(label) + 1)
                        + label[:_COMMAND_DIGITS.start - _BODY - 8])

    def _stamped(self, raw):
        return raw[:4] == _HEADER and raw[_BODY:_COMMAND_DIGITS.start] == self._prefix

    def _remember(self, raw, constant_ranges):
        if self._stamped(raw):
            ((start, end),) = constant_ranges
            constant_ranges = [(start, _COMMAND_DIGITS.start), (_COMMAND_DIGITS.stop, end)]
        super()._remember(raw, constant_ranges)

    def decode_command(self, raw):
        """(sample or None, data (n,) float64) of a command message."""
        data = self.decode_shaped(raw, self.shape)
        digits = bytes(raw[_COMMAND_DIGITS]) if self._stamped(raw) else b''
        return (int(digits) if digits.isdigit() else None), data


@dataclass(frozen=True)
class JointStateSample:
    """A decoded sensor_msgs/JointState: stamp in int ns, names, arrays of shape (n,)."""

    stamp_ns: int
    names: tuple
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class JointStateDecoder(_Cached):
    """Reads sensor_msgs/JointState messages; ``decode(raw)`` returns a JointStateSample."""

    _FIELDS = ('position', 'velocity', 'effort')

    def decode(self, raw):
        if self._hit(raw):
            sec, nanosec = self._time.unpack_from(raw, _BODY)
            return JointStateSample(sec * 1_000_000_000 + nanosec, self._names, *(
                np.frombuffer(raw, self._dtype, count, offset) for offset, count in self._arrays))
        reader = _Reader(raw, 'JointState')
        stamp_ns = reader.stamp_ns()
        reader.string('header.frame_id')
        names = tuple(reader.string(f'name[{index}]')
                      for index in range(reader.uint32('name length')))
        # The stamp changes every sample; the header, frame id, names and lengths do not.
        constant, start, arrays = [(0, _BODY)], _BODY + 8, []
        for field in self._FIELDS:
            offset, count = reader.doubles(field)
            constant.append((start, offset))
            start = offset + 8 * count
            arrays.append((offset, count))
        reader.check_end('effort')
        self._names, self._arrays, self._dtype = names, arrays, reader.float64
        self._time = reader.time_struct
        self._remember(raw, constant)
        return JointStateSample(stamp_ns, names, *(
            np.frombuffer(raw, reader.float64, count, offset) for offset, count in arrays))


class ClockDecoder:
    """Reads rosgraph_msgs/Clock; ``decode(raw)`` returns the time in int ns."""

    def decode(self, raw):
        if len(raw) == 12 and raw[:4] == _HEADER:
            sec, nanosec = struct.unpack_from('<iI', raw, 4)
            return sec * 1_000_000_000 + nanosec
        reader = _Reader(raw, 'Clock')
        return reader.stamp_ns()
