"""Read recorded runs: rosbag2 bags (MCAP storage) or bare .mcap files (ROS-free).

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

A truncated or corrupt MCAP file (a recorder killed before closing) is read up to the last
complete chunk, with a :class:`BagWarning`; every other problem is an
:class:`~absmc_analysis.errors.AnalysisError` with a one-line message.

Alignment of a run into a :class:`~absmc_analysis.metrics.Trace` (:func:`read_trace`):
/joint_states carries the sample time t_k in its header stamp; the Float64MultiArray topics
carry no stamp. In a lockstep run every node publishes exactly one message per sample, in
sample order, on reliable topics, so **the i-th message of each topic belongs to the i-th
/joint_states sample**. This is checked: the /joint_states stamps must advance by one sample
period each (a gap means a lost message), and every per-sample topic must hold as many
messages as /joint_states, except for at most ``max_tail`` samples at the end of the run (a
run stopped mid-sample); all topics are then cut to the shortest. A larger difference is an
error (a lost message or a realtime run, where nodes may skip samples): never a silent
misalignment. Log times are not used for alignment.

The command of sample k is the voltage the plant applied over [t_k, t_k+1], which it
reports bit for bit in row 1 of /motor_states at sample k+1 (the last sample's, never
applied, is the newest recorded command). Recorded commands the plant rejects (another
length than one value per joint, a non-finite value, undecodable: a stray publisher's) are
left out with a warning, and a stray command cannot shift the others. In a realtime run
(alignment by log time) /joint_states and /motor_states must agree but for a run cut inside
its last sample (trimmed, with a warning); an error after a warning carries the warning.

A realistic plant (its sensors not ideal) also publishes its true state on
graph.TOPIC_TRUE_JOINT_STATES and TOPIC_TRUE_MOTOR_STATES: when the bag has them, the
trace's position, velocity and current are the truth (matched to the samples by stamp),
which the metrics evaluate, and what the sensors reported is kept as ``measured_*``. The
command is then the controller's (aligned by order; a realtime run keeps the applied
voltage) and the voltage the drive applied is ``applied_voltage``.
"""

import dataclasses
from dataclasses import dataclass, field
import json
from pathlib import Path
import struct
import warnings

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
import numpy as np
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
import yaml

from absmc_analysis.errors import AnalysisError
from absmc_analysis.metrics import Trace
from absmc_common import graph
from absmc_common.cdr import JointStateDecoder, MultiArrayDecoder
from absmc_common.errors import AbsmcError

# The recorder's custom-data key (absmc_bringup.bag_writer.RECORDER_INFO_KEY).
RECORDER_INFO_KEY = 'absmc.recorder'

# The graph's topics (absmc_common.graph: ROS-free).
TOPIC_CLOCK = graph.TOPIC_CLOCK
TOPIC_JOINT_STATES = graph.TOPIC_JOINT_STATES
TOPIC_MOTOR_STATES = graph.TOPIC_MOTOR_STATES
TOPIC_TRUE_DISTURBANCES = graph.TOPIC_TRUE_DISTURBANCES
TOPIC_ESTIMATED_DISTURBANCES = graph.TOPIC_ESTIMATED_DISTURBANCES
TOPIC_REFERENCE = graph.TOPIC_REFERENCE
TOPIC_COMMANDS = graph.TOPIC_COMMANDS
TOPIC_CONTROLLER_DIAGNOSTICS = graph.TOPIC_CONTROLLER_DIAGNOSTICS
TOPIC_LEFT_EE_POSE = graph.TOPIC_LEFT_EE_POSE
TOPIC_RIGHT_EE_POSE = graph.TOPIC_RIGHT_EE_POSE
TOPIC_EE_REFERENCE = graph.TOPIC_EE_REFERENCE
TOPIC_TRUE_JOINT_STATES = graph.TOPIC_TRUE_JOINT_STATES
TOPIC_TRUE_MOTOR_STATES = graph.TOPIC_TRUE_MOTOR_STATES

# What read_trace needs, and what it uses when present.
TRACE_REQUIRED_TOPICS = (TOPIC_JOINT_STATES, TOPIC_MOTOR_STATES, TOPIC_REFERENCE,
                         TOPIC_COMMANDS, TOPIC_TRUE_DISTURBANCES)
TRACE_OPTIONAL_TOPICS = (TOPIC_ESTIMATED_DISTURBANCES, TOPIC_CONTROLLER_DIAGNOSTICS,
                         TOPIC_LEFT_EE_POSE, TOPIC_RIGHT_EE_POSE, TOPIC_EE_REFERENCE,
                         TOPIC_TRUE_JOINT_STATES, TOPIC_TRUE_MOTOR_STATES)

_MCAP_MAGIC = b'\x89MCAP0\r\n'
_NS_PER_S = 1_000_000_000
_READ_ERRORS = (McapError, struct.error, EOFError, ValueError, RuntimeError, OSError,
                KeyError)
_TYPESTORE = None


class BagWarning(UserWarning):
    """The bag is readable but incomplete (truncated MCAP, no metadata.yaml, ...)."""


def _warn(warning_list, text):
    warning_list.append(text)
    warnings.warn(text, BagWarning, stacklevel=3)


def _typestore():
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


# --- locating the files ------------------------------------------------------------------
@dataclass
class BagSource:
    """Where a bag's messages are and what its metadata says.

    Attributes
    ----------
    path : Path
        The bag directory, or the .mcap file given.
    mcap_paths : list of Path
        The storage files, in order.
    metadata : dict or None
        ``rosbag2_bagfile_information`` of metadata.yaml, None for a bare .mcap file or a
        bag that was never closed.
    message_counts : dict
        Topic -> message count from metadata.yaml (empty without it).
    recorder : dict or None
        The recorder's account (custom data ``absmc.recorder``), when present.
    """

    path: Path
    mcap_paths: list
    metadata: dict = None
    message_counts: dict = field(default_factory=dict)
    recorder: dict = None


def _check_mcap(path):
    try:
        with open(path, 'rb') as stream:
            magic = stream.read(len(_MCAP_MAGIC))
    except OSError as error:
        raise AnalysisError(f'cannot read {str(path)!r}: {error.strerror}') from None
    if len(magic) < len(_MCAP_MAGIC) and _MCAP_MAGIC.startswith(magic):
        raise AnalysisError(f'{str(path)!r} is empty: the recorder wrote nothing to it (killed '
                            'before its first chunk?)')
    if magic != _MCAP_MAGIC:
        raise AnalysisError(f'{str(path)!r} is not an MCAP file (bad magic bytes)')


def _read_metadata(directory, warning_list):
    meta_path = directory / 'metadata.yaml'
    try:
        with open(meta_path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        reason = str(error).splitlines()[0]
        raise AnalysisError(f'bag {str(directory)!r}: unreadable metadata.yaml: {reason}') \
            from None
    info = document.get('rosbag2_bagfile_information') if isinstance(document, dict) else None
    if not isinstance(info, dict):
        raise AnalysisError(
            f'bag {str(directory)!r}: metadata.yaml has no rosbag2_bagfile_information')
    storage = info.get('storage_identifier')
    if storage != 'mcap':
        raise AnalysisError(
            f'bag {str(directory)!r}: storage {storage!r} is not supported, only mcap')
    files = info.get('relative_file_paths') or []
    if not files:
        raise AnalysisError(f'bag {str(directory)!r}: metadata.yaml lists no storage files')
    if info.get('compression_mode'):
        raise AnalysisError(
            f'bag {str(directory)!r}: compression mode {info["compression_mode"]!r} is not '
            'supported (record without file/message compression)')
    paths = [directory / name for name in files]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise AnalysisError(f'bag {str(directory)!r}: storage file {missing[0]!r} is missing')
    counts = {}
    for entry in info.get('topics_with_message_count') or []:
        try:
            counts[entry['topic_metadata']['name']] = int(entry['message_count'])
        except (KeyError, TypeError, ValueError):
            continue
    recorder = None
    custom = info.get('custom_data') or {}
    if isinstance(custom, dict) and RECORDER_INFO_KEY in custom:
        try:
            recorder = json.loads(custom[RECORDER_INFO_KEY])
        except (TypeError, ValueError):
            _warn(warning_list, f'bag {str(directory)!r}: unreadable {RECORDER_INFO_KEY} '
                  'custom data, ignored')
    return BagSource(directory, paths, info, counts, recorder)


def open_bag(path, warning_list=None):
    """Locate a bag's MCAP file(s) and read its metadata.

    Parameters
    ----------
    path : str or Path
        A rosbag2 directory (metadata.yaml and .mcap), its metadata.yaml, or a .mcap file.
    warning_list : list, optional
        Receives the text of every warning issued.

    Returns
    -------
    BagSource

    Raises
    ------
    AnalysisError
        Missing path; a directory that is not a bag; storage other than mcap; a storage
        file that is missing or not MCAP.
    """
    warning_list = [] if warning_list is None else warning_list
    path = Path(path)
    if not path.exists():
        raise AnalysisError(f'bag {str(path)!r} does not exist')
    if path.is_file() and path.name == 'metadata.yaml':
        path = path.parent
    if path.is_file():
        _check_mcap(path)
        return BagSource(path, [path])
    if (path / 'metadata.yaml').is_file():
        source = _read_metadata(path, warning_list)
    else:
        mcaps = sorted(p for p in path.glob('*.mcap') if p.is_file())
        if not mcaps:
            raise AnalysisError(
                f'{str(path)!r} is not a rosbag2 bag: no metadata.yaml and no .mcap file')
        _warn(warning_list, f'bag {str(path)!r} has no metadata.yaml (the recording was not '
              f'closed); reading {", ".join(p.name for p in mcaps)}')
        source = BagSource(path, mcaps)
    for mcap_path in source.mcap_paths:
        _check_mcap(mcap_path)
    return source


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
RAGGED_TOPICS = (TOPIC_COMMANDS,)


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


class MessageStream:
    """A bag's messages in file order, ending at the first damage (one linear pass).

    Iterating yields ``(schema, channel, message)`` (mcap records) of every MCAP file in
    turn. A file that is truncated or corrupt ends the stream where it stops making sense:
    :attr:`complete` is then False and :meth:`warning` says what was read (the reader of
    :func:`read_bag` and of the player, so both say the same).

    Parameters
    ----------
    source : BagSource
    topics : sequence of str, optional
        Topics to yield (default: all).

    Attributes
    ----------
    complete : bool
        False once a file ended early or was corrupt.
    failure : str or None
        The read error and where it happened.
    failed_file : Path or None
    read : int
        Messages yielded so far.
    """

    def __init__(self, source, topics=None):
        self.source = source
        self.topics = None if topics is None else list(topics)
        self.complete = True
        self.failure = None
        self.failed_file = None
        self.read = 0

    def __iter__(self):
        for mcap_path in self.source.mcap_paths:
            with open(mcap_path, 'rb') as stream:
                reader = NonSeekingReader(stream, validate_crcs=True,
                                          record_size_limit=1 << 32)
                iterator = reader.iter_messages(topics=self.topics, log_time_order=False)
                while True:
                    try:
                        record = next(iterator)
                    except StopIteration:
                        break
                    except _READ_ERRORS as error:
                        reason = str(error).splitlines()[0] if str(error) else ''
                        self.complete = False
                        self.failure = f'{reason or type(error).__name__} near byte ' \
                            f'{stream.tell()}'
                        self.failed_file = mcap_path
                        return
                    self.read += 1
                    yield record

    def warning(self, what='messages', used='using'):
        """The text of the warning for an incomplete stream (None when complete)."""
        if self.complete:
            return None
        return (f'bag {str(self.source.path)!r}: {self.failed_file.name} is truncated or '
                f'corrupt ({self.failure}); {used} the {self.read} {what} read before it')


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


# --- a run as a Trace ----------------------------------------------------------------------
def _per_sample(data, topic, shape, what):
    """The values of a Float64MultiArray topic as (K, *shape), or an AnalysisError."""
    values = data[topic].fields['data']
    rows = values.shape[0]
    size = int(np.prod(shape))
    flat = values.reshape(rows, -1)
    if flat.shape[1] != size:
        dims = ' x '.join(f'{label} {size}' for label, size in data[topic].dims) or 'none'
        raise AnalysisError(
            f'{topic}: expected {" x ".join(map(str, shape))} values per message ({what}), '
            f'got {flat.shape[1]} (layout: {dims})')
    return flat.reshape((rows,) + tuple(shape))


def accepted_commands(data, n):
    """The recorded commands the plant accepts: n finite values each (arm_sim's check).

    When the controller stamps its commands with their sample (graph.command_label), an
    unstamped one is another publisher's, which the plant refuses: left out too.

    Returns
    -------
    tuple
        (values (K, n) V, log times (K,) ns, how many recorded commands were left out as
        malformed (wrong length, non-finite, undecodable), how many as strays).
    """
    series = data[TOPIC_COMMANDS]
    strays = 0
    if series.ragged is None:
        values, log_times, rejected = (_per_sample(data, TOPIC_COMMANDS, (n,), 'joint'),
                                       series.log_time_ns, 0)
    else:
        groups = series.ragged
        if n not in groups:
            raise AnalysisError(
                f'{TOPIC_COMMANDS}: no message holds {n} values (one per joint); lengths '
                + ', '.join(f'{length} ({len(groups[length][0])} messages)'
                            for length in sorted(groups)) + f', {series.undecodable} '
                'undecodable')
        values, log_times, _, stamped = groups[n]
        rejected = series.undecodable + sum(len(group[0]) for length, group in
                                            groups.items() if length != n)
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        rejected += int(values.shape[0] - np.count_nonzero(finite))
        values, log_times = values[finite], log_times[finite]
        if series.ragged is not None:
            stamped = stamped[finite]
    # The plant checks the values first, then the stamp.
    if series.ragged is not None and stamped.any() and not stamped.all():
        strays = int(stamped.size - np.count_nonzero(stamped))
        values, log_times = values[stamped], log_times[stamped]
    if values.shape[0] == 0:
        raise AnalysisError(f'{TOPIC_COMMANDS}: no command the plant accepts ({n} finite '
                            f'values); {rejected} malformed, {strays} stray')
    return values, log_times, rejected, strays


def with_warnings(error, warning_list):
    """An AnalysisError carrying the bag's warnings: a cut bag explains a failure after it."""
    if not warning_list:
        return error
    return AnalysisError(f'{error} (the bag: ' + '; '.join(warning_list) + ')')


def _check_stamps(stamps, topic, gaps=False):
    """The sample period in ns and the samples missing between uniform stamps.

    Parameters
    ----------
    stamps : ndarray, shape (K,)
        Sample stamps in ns.
    topic : str
        For messages.
    gaps : bool
        Admit missing samples (steps that are whole multiples of the period): a realtime
        recording that lost messages. Otherwise any step but one period is an error.

    Returns
    -------
    tuple of (int, int)
        The sample period in ns, and the number of samples missing between the stamps.

    Raises
    ------
    AnalysisError
        Fewer than two stamps, stamps that do not increase, a repeated or off-grid stamp,
        or (without ``gaps``) a missing sample.
    """
    if stamps.size < 2:
        raise AnalysisError(f'{topic}: {stamps.size} message(s), a run needs at least two')
    steps = np.diff(stamps)
    period = int(np.median(steps))
    if period <= 0:
        raise AnalysisError(f'{topic}: stamps do not increase (median step {period} ns)')
    bad = np.flatnonzero((steps != period) if not gaps else
                         ((steps <= 0) | (steps % period != 0)))
    if bad.size:
        i = int(bad[0])
        raise AnalysisError(
            f'{topic}: stamp steps from {stamps[i] * 1e-9:.9f} s to '
            f'{stamps[i + 1] * 1e-9:.9f} s at message {i + 1} (sample period {period} ns): '
            + ('a sample is repeated or off the sample grid' if gaps else
               'a sample is missing or repeated, so messages cannot be aligned by order'))
    return period, int(np.sum(steps // period - 1))


def align_counts(counts, reference_topic, max_tail):
    """The number of aligned samples, after checking the per-topic counts.

    Parameters
    ----------
    counts : dict of str to int
        Messages per per-sample topic, including reference_topic.
    reference_topic : str
        The topic defining the samples (/joint_states).
    max_tail : int
        Largest admissible difference from the reference count.

    Returns
    -------
    int
        The smallest count: every topic is cut to it.

    Raises
    ------
    AnalysisError
        When a count differs from the reference by more than max_tail.
    """
    reference = counts[reference_topic]
    for topic, count in counts.items():
        if abs(count - reference) > max_tail:
            raise AnalysisError(
                f'{topic} has {count} messages but {reference_topic} has {reference}: more '
                f'than {max_tail} apart, so messages cannot be aligned by order (a message '
                'was lost, the recorder started late, or the run was not lockstep)')
    return min(counts.values())


def read_trace(path, scenario='', controller='', max_tail=2, data=None, alignment='auto'):
    """Read a run from a bag as a Trace (alignment rule: module docstring).

    Parameters
    ----------
    path : str or Path
        The bag.
    scenario, controller : str
        Stored in the Trace.
    max_tail : int
        Samples by which a topic may fall short of, or exceed, /joint_states at the end.
    data : BagData, optional
        Already read bag (path is then only used in messages).
    alignment : {'auto', 'order', 'time'}
        ``order``: the i-th message of every topic is sample i (lockstep runs). ``time``
        (realtime runs, where a node may skip or repeat samples): each sample takes the
        newest message of each topic logged at or before its stamp, and the command is the
        voltage the plant reports having applied (/motor_states, one sample later).
        ``auto``: order when the counts allow it, else time.

    Returns
    -------
    Trace
        time (s) from the /joint_states stamps; position, velocity from /joint_states;
        current from /motor_states [0] (from the ground-truth topics when recorded, the
        measurement then in ``measured_*``); reference, command, true disturbance; the estimated
        disturbance and the diagnostics when recorded (else None), diagnostic labels from
        the first layout label (comma-separated, as the controller node writes it).

    Raises
    ------
    AnalysisError
        As :func:`read_bag`; wrong array sizes; a gap in the sample stamps; counts that
        disagree by more than max_tail.
    """
    if data is None:
        data = read_bag(path, TRACE_REQUIRED_TOPICS + TRACE_OPTIONAL_TOPICS,
                        required=TRACE_REQUIRED_TOPICS)
    try:
        return _with_truth(data, _read_trace(path, scenario, controller, max_tail, data,
                                             alignment))
    except AnalysisError as error:
        raise with_warnings(error, data.warnings) from None


def _with_truth(data, trace):
    """The trace with the true state of the ground-truth topics, when the bag has them.

    The sensors' values move to ``measured_*``. The true joint states are matched to the
    trace's samples by stamp; the true motor states pair with them by order, as arm_sim
    publishes the two together (as /joint_states and /motor_states).
    """
    present = [t for t in (TOPIC_TRUE_JOINT_STATES, TOPIC_TRUE_MOTOR_STATES) if t in data]
    if not present:
        return trace
    if len(present) == 1:
        other = ({TOPIC_TRUE_JOINT_STATES, TOPIC_TRUE_MOTOR_STATES} - set(present)).pop()
        raise AnalysisError(f'the bag has {present[0]} but not {other}: the true state needs '
                            'both')
    truth = data[TOPIC_TRUE_JOINT_STATES]
    names = list(trace.joint_names)
    if list(truth.names) != names:
        raise AnalysisError(f'{TOPIC_TRUE_JOINT_STATES} names the joints {list(truth.names)}, '
                            f'{TOPIC_JOINT_STATES} {names}: expected the same joints')
    k = trace.time.size
    stamps = data[TOPIC_JOINT_STATES].fields['stamp_ns'][:k]
    motors = _per_sample(data, TOPIC_TRUE_MOTOR_STATES, (2, len(names)), 'quantity 2 x joint')
    paired = min(len(truth), motors.shape[0])
    true_stamps = truth.fields['stamp_ns'][:paired]
    index = np.minimum(np.searchsorted(true_stamps, stamps), max(paired - 1, 0))
    found = true_stamps[index] == stamps if paired else np.zeros(k, bool)
    if not found.all():
        i = int(np.argmin(found))
        raise AnalysisError(
            f'{TOPIC_TRUE_JOINT_STATES} (with {TOPIC_TRUE_MOTOR_STATES}) has no message for '
            f'the sample at {stamps[i] * 1e-9:.9f} s (message {i} of {TOPIC_JOINT_STATES}): '
            'the true state cannot be evaluated')
    trace.measured_position, trace.measured_velocity, trace.measured_current = (
        trace.position, trace.velocity, trace.current)
    trace.position = truth.fields['position'][index]
    trace.velocity = truth.fields['velocity'][index]
    trace.current = motors[index, 0, :].copy()
    return trace


def _read_trace(path, scenario, controller, max_tail, data, alignment):
    missing = [t for t in TRACE_REQUIRED_TOPICS if t not in data]
    if missing:
        raise AnalysisError(f'bag {str(path)!r} has no messages on {missing[0]} (needed)')
    joints = data[TOPIC_JOINT_STATES]
    names = joints.names
    n = len(names)
    if n == 0:
        raise AnalysisError(f'{TOPIC_JOINT_STATES}: messages name no joints')
    # A realtime recording may have lost samples mid-run (the recorder outrun): aligned by
    # log time, and the run is marked not valid (document.run_validity).
    _, lost = _check_stamps(joints.fields['stamp_ns'], TOPIC_JOINT_STATES,
                            gaps=alignment != 'order')

    arrays = {
        TOPIC_MOTOR_STATES: _per_sample(data, TOPIC_MOTOR_STATES, (2, n),
                                        'quantity 2 x joint'),
        TOPIC_REFERENCE: _per_sample(data, TOPIC_REFERENCE, (4, n), 'derivative 4 x joint'),
        TOPIC_TRUE_DISTURBANCES: _per_sample(data, TOPIC_TRUE_DISTURBANCES, (2, n),
                                             'channel 2 x joint'),
    }
    if TOPIC_ESTIMATED_DISTURBANCES in data:
        arrays[TOPIC_ESTIMATED_DISTURBANCES] = _per_sample(
            data, TOPIC_ESTIMATED_DISTURBANCES, (2, n), 'channel 2 x joint')
    labels = []
    if TOPIC_CONTROLLER_DIAGNOSTICS in data:
        diagnostics = data[TOPIC_CONTROLLER_DIAGNOSTICS]
        values = diagnostics.fields['data']
        total = values.reshape(values.shape[0], -1).shape[1]
        if total % n:
            raise AnalysisError(f'{TOPIC_CONTROLLER_DIAGNOSTICS}: {total} values per message '
                                f'is not a multiple of {n} joints')
        m = total // n
        arrays[TOPIC_CONTROLLER_DIAGNOSTICS] = _per_sample(
            data, TOPIC_CONTROLLER_DIAGNOSTICS, (m, n), 'signal x joint')
        first_label = diagnostics.dims[0][0] if diagnostics.dims else ''
        candidates = first_label.split(',') if first_label else []
        labels = candidates if len(candidates) == m else []

    # A command from another publisher, of a length or with values the plant rejects, was
    # never applied: left out (issue 13, defect 1). What was applied is /motor_states row 1.
    commands, command_log_ns, rejected, strays = accepted_commands(data, n)
    if rejected:
        _warn(data.warnings, f'bag {str(data.source.path)!r}: {rejected} commands the plant '
              'rejected (wrong length / non-finite) were left out')
    if strays:
        _warn(data.warnings, f'bag {str(data.source.path)!r}: {strays} stray commands (no '
              "sample stamp: another publisher's, refused by the plant) were left out")
    data.rejected_commands = rejected + strays
    arrays[TOPIC_COMMANDS] = commands
    log_times = {topic: data[topic].log_time_ns for topic in arrays}
    log_times[TOPIC_COMMANDS] = command_log_ns

    counts = {TOPIC_JOINT_STATES: len(joints)}
    counts.update({topic: values.shape[0] for topic, values in arrays.items()})
    # Commands beyond one per sample (a stray publisher's) are no sign of a realtime run.
    counts[TOPIC_COMMANDS] = min(counts[TOPIC_COMMANDS], len(joints))
    if alignment not in ('auto', 'order', 'time'):
        raise AnalysisError(f'alignment: expected auto, order or time, got {alignment!r}')
    if lost:
        data.lost_samples = lost
        _warn(data.warnings, f'bag {str(data.source.path)!r}: the recording lost {lost} '
              f'samples mid-run (gaps in the {TOPIC_JOINT_STATES} stamps); the metrics cover '
              f'the {len(joints)} recorded ones')
    if alignment == 'time' or lost or (alignment == 'auto' and any(
            abs(count - counts[TOPIC_JOINT_STATES]) > max_tail for count in counts.values())):
        return _time_aligned_trace(data, joints, arrays, log_times, labels, scenario,
                                   controller, max_tail)
    k = align_counts(counts, TOPIC_JOINT_STATES, max_tail)
    cut = {topic: count - k for topic, count in counts.items() if count != k}
    if cut:
        _warn(data.warnings, f'bag {str(data.source.path)!r}: run cut to {k} samples; '
              'dropped the last ' + ', '.join(f'{c} of {t}' for t, c in sorted(cut.items())))

    # The command of sample k is the voltage applied over [t_k, t_k+1] (row 1 of sample k+1,
    # bit for bit what the plant took); the last sample's, never applied, is the newest
    # command. So a stray command, even one the plant took, cannot shift the others.
    motors = arrays[TOPIC_MOTOR_STATES]
    command = np.empty((k, n))
    applied = motors[1:k + 1, 1, :]
    command[:applied.shape[0]] = applied
    command[applied.shape[0]:] = commands[-1]
    applied_voltage = None
    if TOPIC_TRUE_JOINT_STATES in data:
        # A realistic plant's drive applies what its supply, current limit and slew rate
        # allow: the command is the controller's (one per sample, in order), the applied
        # voltage is kept beside it (the last sample's was never applied), as offline.
        applied_voltage = command
        applied_voltage[applied.shape[0]:] = np.nan
        command = commands[:k].copy()
    stamps = joints.fields['stamp_ns'][:k]
    ee_position, ee_reference = _end_effector_arrays(data, k)
    estimate = arrays.get(TOPIC_ESTIMATED_DISTURBANCES)
    diagnostics = arrays.get(TOPIC_CONTROLLER_DIAGNOSTICS)
    return Trace(
        time=stamps * 1e-9, joint_names=list(names),
        position=joints.fields['position'][:k], velocity=joints.fields['velocity'][:k],
        current=arrays[TOPIC_MOTOR_STATES][:k, 0, :].copy(),
        reference=arrays[TOPIC_REFERENCE][:k], command=command,
        true_disturbance=arrays[TOPIC_TRUE_DISTURBANCES][:k],
        estimated_disturbance=None if estimate is None else estimate[:k],
        diagnostics=None if diagnostics is None else diagnostics[:k],
        diagnostic_labels=labels, scenario=scenario, controller=controller,
        ee_position=ee_position, ee_reference=ee_reference, applied_voltage=applied_voltage)


def _end_effector_arrays(data, k, stamps=None):
    """(ee_position, ee_reference), (k, 2, 3) m each, when the bag has all three topics.

    The poses come from arm_sim with every sample, so they align by order; the reference
    comes from trajectory_gen with every /reference: by order too, or, given the samples'
    ``stamps`` (ns, a realtime run), the newest one logged at or before each stamp.
    """
    topics = (TOPIC_LEFT_EE_POSE, TOPIC_RIGHT_EE_POSE, TOPIC_EE_REFERENCE)
    if not all(topic in data for topic in topics):
        return None, None
    counts = [len(data[topic]) for topic in (topics if stamps is None else topics[:2])]
    if min(counts) < k:
        _warn(data.warnings, f'end-effector topics hold {min(counts)} of {k} samples: '
              'end-effector metrics left out')
        return None, None
    position = np.empty((k, 2, 3))
    for row, topic in enumerate(topics[:2]):
        for i, message in enumerate(data[topic].messages[:k]):
            point = message.pose.position
            position[i, row] = (point.x, point.y, point.z)
    reference = _per_sample(data, TOPIC_EE_REFERENCE, (2, 3), 'arm 2 x axis 3')
    if stamps is None:
        return position, reference[:k]
    return position, _newest_logged(data[TOPIC_EE_REFERENCE].log_time_ns, reference, stamps)


def _newest_logged(log_time_ns, values, stamps):
    """values[i] of the newest message logged at or before each stamp (the first, before)."""
    index = np.clip(np.searchsorted(log_time_ns, stamps, side='right') - 1, 0,
                    log_time_ns.size - 1)
    return values[index]


def _time_aligned_trace(data, joints, arrays, log_times, labels, scenario, controller,
                        max_tail):
    """A Trace whose samples take each topic's newest message logged by their stamp."""
    stamps = joints.fields['stamp_ns']
    # Motor states are published with the sample, so they align exactly: row 1 of sample
    # k + 1 is the voltage applied over [t_k, t_k+1]; the last sample keeps the command held.
    motors = arrays[TOPIC_MOTOR_STATES]
    k = min(motors.shape[0], stamps.size)
    if max(motors.shape[0], stamps.size) - k > max_tail:
        raise AnalysisError(f'{TOPIC_MOTOR_STATES} has {motors.shape[0]} messages but '
                            f'{TOPIC_JOINT_STATES} has {stamps.size}: both come from arm_sim '
                            'with every sample, so the bag lost messages')
    if k != stamps.size or k != motors.shape[0]:
        # The plant (or the recorder) stopped between the two messages of its last sample,
        # unless the motor states were lost mid-run: those after the loss then belong to
        # the next sample, and are logged one sample later than before it.
        period = int(np.median(np.diff(stamps)))
        late = log_times[TOPIC_MOTOR_STATES][:k] - stamps[:k]
        if k >= 4 and np.median(late[k // 2:]) - np.median(late[:k // 2]) >= period / 2:
            raise AnalysisError(
                f'{TOPIC_MOTOR_STATES} has {motors.shape[0]} messages but '
                f'{TOPIC_JOINT_STATES} has {stamps.size}, and the later ones are logged a '
                'sample late: the bag lost messages mid-run, not at its end')
        longer = TOPIC_JOINT_STATES if stamps.size > k else TOPIC_MOTOR_STATES
        _warn(data.warnings, f'bag {str(data.source.path)!r}: run cut to {k} samples, the '
              f'last complete one; dropped the last {abs(stamps.size - motors.shape[0])} of '
              f'{longer}')
        stamps, motors = stamps[:k], motors[:k]
        joints = dataclasses.replace(joints, log_time_ns=joints.log_time_ns[:k], fields={
            key: values[:k] for key, values in joints.fields.items()})
    if data.lost_samples:
        # Paired by order only if both topics lost the same samples: the plant publishes a
        # sample's two messages together, so each pair is logged within a sample period.
        period = int(np.median(np.diff(stamps)))
        apart = np.abs(log_times[TOPIC_MOTOR_STATES][:k] - joints.log_time_ns[:k])
        if apart.size and int(apart.max()) >= period:
            i = int(np.argmax(apart >= period))
            raise AnalysisError(
                f'the recording lost samples of {TOPIC_JOINT_STATES} and {TOPIC_MOTOR_STATES} '
                f'apart (message {i} of each logged {apart[i] * 1e-9:.6f} s apart): the '
                'states cannot be paired')
    aligned = {topic: _newest_logged(log_times[topic], values, stamps)
               for topic, values in arrays.items()}
    command = np.vstack((motors[1:, 1, :], aligned[TOPIC_COMMANDS][-1:]))
    _warn(data.warnings, f'bag {str(data.source.path)!r}: topics have different counts '
          '(a realtime run): samples aligned by log time, command = the applied voltage')
    estimate = aligned.get(TOPIC_ESTIMATED_DISTURBANCES)
    diagnostics = aligned.get(TOPIC_CONTROLLER_DIAGNOSTICS)
    ee_position, ee_reference = _end_effector_arrays(data, stamps.size, stamps)
    return Trace(
        time=stamps * 1e-9, joint_names=list(joints.names), position=joints.fields['position'],
        velocity=joints.fields['velocity'], current=motors[:, 0, :].copy(),
        reference=aligned[TOPIC_REFERENCE], command=command,
        true_disturbance=aligned[TOPIC_TRUE_DISTURBANCES], estimated_disturbance=estimate,
        diagnostics=diagnostics, diagnostic_labels=labels, scenario=scenario,
        controller=controller, ee_position=ee_position, ee_reference=ee_reference)


def sample_period_of(data):
    """The sample period in s: the step of the /joint_states stamps (on a uniform grid)."""
    period_ns, _ = _check_stamps(data[TOPIC_JOINT_STATES].fields['stamp_ns'],
                                 TOPIC_JOINT_STATES, gaps=True)
    return period_ns * 1e-9
