"""Decode a recorded run's messages into numpy arrays (ROS-free).

Only ``mcap`` and ``rosbags`` are used (no rclpy). A bag is read in one linear pass over
its MCAP file(s), in file order, which is the order the recorder received the messages
per topic; each message is decoded into growing numpy arrays:

- ``std_msgs/msg/Float64MultiArray``: ``fields['data']`` of shape (K, *layout sizes) (the
  layout's dimension sizes when their product is the data length, else (K, length)) and
  ``dims`` = [(label, size), ...] from the first message. The layout of the first message
  is decoded with rosbags and cross-checked; every later message with the same layout bytes
  is read with ``np.frombuffer`` at the same offset, without a per-message parse.
- ``sensor_msgs/msg/JointState``: ``stamp_ns``, ``position``, ``velocity``, ``effort``
  (K, n); ``names`` from the first message (they must not change).
- ``rosgraph_msgs/msg/Clock``: ``clock_ns``.
- anything else: the rosbags-decoded ``messages`` (and ``stamp_ns`` if it has a Header).

A damaged MCAP file ends the stream (absmc_analysis.bag_files, with a
:class:`~absmc_analysis.bag_files.BagWarning`); every other problem is an
:class:`~absmc_analysis.errors.AnalysisError` with a one-line message.
"""

from dataclasses import dataclass, field
import struct

import numpy as np
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

from absmc_analysis.bag_files import add_warning as _warn, BagSource, MessageStream, open_bag
from absmc_analysis.errors import AnalysisError
from absmc_common import graph
from absmc_common.cdr import JointStateDecoder, MultiArrayDecoder
from absmc_common.errors import AbsmcError
from absmc_common.timing import NS_PER_S as _NS_PER_S

_TYPESTORE = None


def _typestore():
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


# --- decoding ------------------------------------------------------------------------------
class _Growing:
    """Rows of a fixed shape appended to a numpy buffer that doubles when full."""

    def __init__(self, row_shape, dtype, capacity):
        self._buffer = np.empty((max(int(capacity), 16),) + tuple(row_shape), dtype=dtype)
        self.size = 0

    def append(self, row):
        if self.size == self._buffer.shape[0]:
            grown = np.empty((2 * self.size,) + self._buffer.shape[1:], self._buffer.dtype)
            grown[:self.size] = self._buffer
            self._buffer = grown
        self._buffer[self.size] = row
        self.size += 1

    def array(self):
        return self._buffer[:self.size].copy()


class _Scalars:
    """int64 values appended to a list, converted once."""

    def __init__(self):
        self.values = []
        self.append = self.values.append

    def array(self):
        return np.array(self.values, dtype=np.int64)


class _Series:
    """Accumulates one topic's messages; subclasses decode."""

    def __init__(self, topic, msgtype, capacity):
        self.topic = topic
        self.msgtype = msgtype
        self.capacity = capacity
        self.log_time = _Scalars()

    def add(self, log_time, raw):
        self.decode(raw)
        self.log_time.append(log_time)

    def result(self):
        series = TopicSeries(self.topic, self.msgtype, self.log_time.array(), {})
        self.finish(series)
        return series

    def error(self, text):
        return AnalysisError(f'{self.topic} message {len(self.log_time.values)}: {text}')


class _MultiArraySeries(_Series):

    def __init__(self, topic, msgtype, capacity):
        super().__init__(topic, msgtype, capacity)
        self._decoder = MultiArrayDecoder()
        self._rows = None

    def decode(self, raw):
        try:
            dims, values = self._decoder.decode(raw)
        except AbsmcError as error:
            raise self.error(f'undecodable ({error})') from None
        if self._rows is None:
            message = _typestore().deserialize_cdr(bytes(raw), self.msgtype)
            decoded = tuple((d.label, int(d.size)) for d in message.layout.dim)
            if decoded != dims or not np.array_equal(np.asarray(message.data), values,
                                                     equal_nan=True):
                raise self.error('the fast decoder disagrees with rosbags')
            self.dims = dims
            self._length = values.size
            self._rows = _Growing((values.size,), np.float64, self.capacity)
        elif values.size != self._length:
            raise self.error(f'{values.size} values, the earlier messages have {self._length}')
        self._rows.append(values)

    def finish(self, series):
        if self._rows is None:
            series.fields['data'] = np.empty((0, 0))
            return
        data = self._rows.array()
        shape = tuple(size for _, size in self.dims)
        if shape and int(np.prod(shape)) == self._length:
            data = data.reshape((data.shape[0],) + shape)
        series.fields['data'] = data
        series.dims = list(self.dims)


class _CommandSeries(_MultiArraySeries):
    """A Float64MultiArray topic that other publishers may write to (the commands).

    A message the plant would reject for its length or for not being CDR is no error of
    the bag: the messages are grouped by length (``TopicSeries.ragged``), the most frequent
    length gives ``fields['data']``, and undecodable messages are counted
    (``TopicSeries.undecodable``). :func:`read_trace` keeps what the plant accepts.
    """

    def __init__(self, topic, msgtype, capacity):
        super().__init__(topic, msgtype, capacity)
        self._groups = {}           # length -> (dims, rows, log times)
        self._undecodable = 0

    def add(self, log_time, raw):
        try:
            dims, values = self._decoder.decode(raw)
        except AbsmcError:
            self._undecodable += 1
            self.log_time.append(log_time)
            return
        group = self._groups.get(values.size)
        if group is None:
            message = _typestore().deserialize_cdr(bytes(raw), self.msgtype)
            decoded = tuple((d.label, int(d.size)) for d in message.layout.dim)
            if decoded != dims or not np.array_equal(np.asarray(message.data), values,
                                                     equal_nan=True):
                raise self.error('the fast decoder disagrees with rosbags')
            group = (dims, _Growing((values.size,), np.float64, self.capacity), _Scalars(),
                     [])
            self._groups[values.size] = group
        group[1].append(values)
        group[2].append(log_time)
        # The controller stamps each command with its sample (graph.command_label).
        group[3].append(bool(dims) and graph.command_sample(dims[0][0]) is not None)
        self.log_time.append(log_time)

    def finish(self, series):
        series.undecodable = self._undecodable
        series.ragged = {length: (rows.array(), times.array(), list(dims),
                                  np.array(stamped, dtype=bool))
                         for length, (dims, rows, times, stamped) in self._groups.items()}
        if not self._groups:
            series.fields['data'] = np.empty((0, 0))
            return
        length = max(self._groups, key=lambda size: len(self._groups[size][2].values))
        data, log_times, dims, _ = series.ragged[length]
        shape = tuple(size for _, size in dims)
        if shape and int(np.prod(shape)) == length:
            data = data.reshape((data.shape[0],) + shape)
        series.fields['data'] = data
        series.dims = dims
        series.log_time_ns = log_times


class _JointStateSeries(_Series):

    def __init__(self, topic, msgtype, capacity):
        super().__init__(topic, msgtype, capacity)
        self.names = None
        self.stamp = _Scalars()
        self._decoder = JointStateDecoder()

    def decode(self, raw):
        try:
            sample = self._decoder.decode(raw)
        except AbsmcError as error:
            raise self.error(f'undecodable ({error})') from None
        names = list(sample.names)
        if self.names is None:
            message = _typestore().deserialize_cdr(bytes(raw), self.msgtype)
            if list(message.name) != names or not all(
                    np.array_equal(np.asarray(getattr(message, label)), values, equal_nan=True)
                    for label, values in (('position', sample.position),
                                          ('velocity', sample.velocity),
                                          ('effort', sample.effort))):
                raise self.error('the fast decoder disagrees with rosbags')
            self.names = names
            n = len(names)
            self._arrays = [_Growing((n,), np.float64, self.capacity) for _ in range(3)]
        elif names != self.names:
            raise self.error(f'joint names {names} differ from those of the first message, '
                             f'{self.names}')
        n = len(self.names)
        for rows, values, label in zip(self._arrays, (sample.position, sample.velocity,
                                                      sample.effort),
                                       ('position', 'velocity', 'effort')):
            if len(values) == 0 and label == 'effort':
                values = np.full(n, np.nan)
            elif len(values) != n:
                raise self.error(f'{len(values)} {label} values for {n} joints')
            rows.append(values)
        self.stamp.append(sample.stamp_ns)

    def finish(self, series):
        series.names = list(self.names or [])
        series.fields['stamp_ns'] = self.stamp.array()
        for label, index in (('position', 0), ('velocity', 1), ('effort', 2)):
            series.fields[label] = (self._arrays[index].array() if self.names is not None
                                    else np.empty((0, 0)))


class _ClockSeries(_Series):

    def __init__(self, topic, msgtype, capacity):
        super().__init__(topic, msgtype, capacity)
        self.clock = _Scalars()

    def decode(self, raw):
        if len(raw) < 12 or raw[1] not in (0, 1):
            raise self.error('undecodable Clock')
        sec, nanosec = struct.unpack_from('<iI' if raw[1] == 1 else '>iI', raw, 4)
        self.clock.append(sec * _NS_PER_S + nanosec)

    def finish(self, series):
        series.fields['clock_ns'] = self.clock.array()


class _GenericSeries(_Series):

    def __init__(self, topic, msgtype, capacity):
        super().__init__(topic, msgtype, capacity)
        self.messages = []
        self.stamp = _Scalars()

    def decode(self, raw):
        try:
            message = _typestore().deserialize_cdr(bytes(raw), self.msgtype)
        except Exception as error:  # rosbags raises several types on bad CDR
            raise self.error(f'undecodable {self.msgtype} ({error})') from None
        self.messages.append(message)
        header = getattr(message, 'header', None)
        if header is not None and hasattr(header, 'stamp'):
            self.stamp.append(header.stamp.sec * _NS_PER_S + header.stamp.nanosec)

    def finish(self, series):
        series.messages = self.messages
        if self.stamp.values:
            series.fields['stamp_ns'] = self.stamp.array()


_DECODERS = {
    'std_msgs/msg/Float64MultiArray': _MultiArraySeries,
    'sensor_msgs/msg/JointState': _JointStateSeries,
    'rosgraph_msgs/msg/Clock': _ClockSeries,
}
# Topics that publishers outside the graph may write to: a message of another length than
# the rest (or undecodable) is set aside for read_trace, not an error (issue 13, defect 1).
RAGGED_TOPICS = (graph.TOPIC_COMMANDS,)


def _register_schema(schema, topic):
    """Make a type from a bag's ros2msg schema known to the typestore."""
    store = _typestore()
    if schema is None or schema.name in store.fielddefs:
        return
    if schema.encoding != 'ros2msg':
        raise AnalysisError(f'{topic}: schema encoding {schema.encoding!r} of {schema.name} '
                            'is not supported (ros2msg only)')
    try:
        text = schema.data.decode('utf-8')
    except UnicodeDecodeError as error:
        raise AnalysisError(f'{topic}: the schema of {schema.name!r} is not UTF-8 text '
                            f'({error.reason} at byte {error.start}): a damaged bag') from None
    types = {}
    sections = text.split('=' * 80 + '\n')
    try:
        types.update(get_types_from_msg(sections[0], schema.name))
        for section in sections[1:]:
            head, _, body = section.partition('\n')
            if head.startswith('MSG: '):
                package, _, name = head[5:].strip().partition('/')
                types.update(get_types_from_msg(body, f'{package}/msg/{name}'))
        store.register(types)
    except Exception as error:  # rosbags raises its own parse errors, over several lines
        first = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise AnalysisError(f'{topic}: cannot parse the schema of {schema.name!r}: {first}') \
            from None


# --- reading -------------------------------------------------------------------------------
@dataclass
class TopicSeries:
    """One topic's messages, decoded into arrays with the message index first.

    Attributes
    ----------
    topic, msgtype : str
    log_time_ns : ndarray of int64, shape (K,)
        The bag's log times (see absmc_bringup.bag_writer for how the recorder sets them).
    fields : dict of str to ndarray
        Decoded fields, per message type (module docstring).
    dims : list of (str, int)
        Float64MultiArray layout of the first message.
    names : list of str
        JointState names.
    messages : list or None
        Decoded messages of types without an array decoder.
    ragged : dict or None
        For :data:`RAGGED_TOPICS`: message length -> (data (K_l, length), log times (K_l,)
        ns, layout dims, stamped (K_l,) bool: the label names a sample, as the controller's
        do) of the messages of that length; ``fields['data']`` and ``log_time_ns`` are those
        of the most frequent length.
    undecodable : int
        For :data:`RAGGED_TOPICS`: messages that are not a Float64MultiArray (left out).
    """

    topic: str
    msgtype: str
    log_time_ns: np.ndarray
    fields: dict
    dims: list = field(default_factory=list)
    names: list = field(default_factory=list)
    messages: list = None
    ragged: dict = None
    undecodable: int = 0

    def __len__(self):
        return int(self.log_time_ns.size)


@dataclass
class BagData:
    """What :func:`read_bag` read.

    Attributes
    ----------
    source : BagSource
    series : dict of str to TopicSeries
        The requested topics present in the bag.
    topics : dict of str to str
        Every topic found in the bag (the part read) -> type.
    complete : bool
        False when an MCAP file ended early or was corrupt.
    warnings : list of str
    rejected_commands : int
        Set by :func:`read_trace`: recorded commands the plant refused (left out).
    lost_samples : int
        Set by :func:`read_trace`: samples missing from the recording mid-run (gaps in the
        /joint_states stamps of a realtime run); the metrics cover the others.
    """

    source: BagSource
    series: dict
    topics: dict
    complete: bool = True
    warnings: list = field(default_factory=list)
    rejected_commands: int = 0
    lost_samples: int = 0

    def __getitem__(self, topic):
        return self.series[topic]

    def __contains__(self, topic):
        return topic in self.series


def _read_messages(stream, accumulators, topics, counts):
    """Decode a MessageStream into the topics' accumulators."""
    for schema, channel, message in stream:
        series = accumulators.get(channel.topic)
        if series is None:
            msgtype = schema.name if schema is not None else ''
            if channel.message_encoding != 'cdr':
                raise AnalysisError(f'{channel.topic}: message encoding '
                                    f'{channel.message_encoding!r} is not cdr')
            _register_schema(schema, channel.topic)
            decoder = _DECODERS.get(msgtype, _GenericSeries)
            if channel.topic in RAGGED_TOPICS and decoder is _MultiArraySeries:
                decoder = _CommandSeries
            series = decoder(channel.topic, msgtype, counts.get(channel.topic, 1024))
            accumulators[channel.topic] = series
            topics[channel.topic] = msgtype
        series.add(message.log_time, message.data)


def read_bag(path, topics=None, required=()):
    """Read topics of a bag into arrays, in one pass.

    Parameters
    ----------
    path : str or Path
        A rosbag2 directory, its metadata.yaml, or a .mcap file.
    topics : sequence of str, optional
        Topics to decode (default: all).
    required : sequence of str
        Topics that must hold at least one message.

    Returns
    -------
    BagData

    Raises
    ------
    AnalysisError
        As :func:`open_bag`; a bag without a readable message; a required topic missing;
        an undecodable message.

    Warns
    -----
    BagWarning
        An MCAP file truncated or corrupt (the messages before the damage are returned), no
        metadata.yaml, or counts that disagree with metadata.yaml.
    """
    warning_list = []
    source = open_bag(path, warning_list)
    wanted = None if topics is None else list(dict.fromkeys(list(topics) + list(required)))
    accumulators = {}
    found = {}
    stream = MessageStream(source, wanted)
    _read_messages(stream, accumulators, found, source.message_counts)
    complete = stream.complete
    if not complete:
        _warn(warning_list, stream.warning())
    series = {topic: acc.result() for topic, acc in accumulators.items()}
    if not series:
        what = 'no messages' if wanted is None else 'no messages on ' + ', '.join(wanted)
        raise AnalysisError(f'bag {str(source.path)!r} holds {what}'
                            + ('' if complete else ' that could be read'))
    missing = [topic for topic in required if topic not in series]
    if missing:
        raise AnalysisError(
            f'bag {str(source.path)!r} has no messages on {missing[0]} (needed); it has: '
            + ', '.join(sorted(series)))
    if complete and source.message_counts:
        for topic, data in series.items():
            expected = source.message_counts.get(topic)
            read = len(accumulators[topic].log_time.values)     # with any set aside
            if expected is not None and expected != read:
                _warn(warning_list, f'bag {str(source.path)!r}: {topic} has {read} '
                      f'messages, metadata.yaml says {expected}')
    return BagData(source, series, found, complete, warning_list)
