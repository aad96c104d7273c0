"""The player node: a recorded bag published again, with its recorded timing.

Usage::

    ros2 run absmc_bringup player BAG [--topics T ...] [--rate R | --as-fast-as-possible]
        [--loop] [--delay S] [--max-gap S]

BAG is a rosbag2 directory (MCAP storage, as the recorder writes it), its metadata.yaml or
a bare .mcap file; it is read without ROS (:func:`absmc_analysis.bag_files.open_bag`
locates the files, the ``mcap`` library streams them). Every message is published again as
the CDR bytes recorded (rclpy publishers accept serialized bytes), so nothing is decoded:

- publishers are created with the recorded message types and the QoS the recorded
  publishers offered (the channel's ``offered_qos_profiles``): RELIABLE and
  TRANSIENT_LOCAL when every recorded publisher offered them (else BEST_EFFORT,
  VOLATILE), their history depth (100 when none was recorded, the graph's depth), the
  recorded deadline, lifespan and liveliness when finite;
- messages go out in file order (the order the recorder received them, which keeps every
  topic's order) at their recorded log times: message m is due ``(log_m - log_0) / rate``
  after the start of playback (immediately with ``--as-fast-as-possible``; a message
  whose log time lies before an earlier one's is published at once). A jump in the log
  times, more than 1 s back or more than ``--max-gap`` (60 s) ahead of the previous
  message's, starts a new timeline at that message instead of being waited for; a later
  message that fits the timeline before the jump returns to it. So an isolated outlier
  (the recorder logs a message that arrives before the first sample stamp at its receive
  time, decades after the sim-time stamps) does not disturb the timing;
- /clock is just one of the recorded topics: the recorded clock is republished as it was,
  so nodes on ``use_sim_time`` follow the recording's sim time.

``--delay`` waits before the first message (for subscribers to match), ``--loop`` starts
again at the end (the log-time base restarts). The node finishes after the last message
(exit code 0, 1 when publishing failed) and prints what it published; SIGINT or SIGTERM
stops it cleanly (exit code 0, nothing printed); a bad bag or option is one line
``player: error: ...`` with exit code 2. The node runs through
absmc_ros.ros_node.run_nodes, as every node does (its ``finished`` and ``finish``).

A damaged bag is read as ``report`` reads it (:class:`absmc_analysis.bag_files.
MessageStream`): a file cut or corrupt after some messages plays the messages before the
damage, then prints ``player: warning: ...`` with the messages played (and the count
metadata.yaml lists, when there is one) and exits 0, as report analyses such a bag with a
warning; a bag of which not one message can be read is an error (exit code 2). So a
partial playback is never silent.
"""

import argparse
import sys
import threading
import time

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rclpy.task import Future

from absmc_bringup.errors import BringupError
from absmc_bringup.playback import PlaybackSchedule
from absmc_common.errors import AbsmcError
from absmc_common.timing import NS_PER_S
from absmc_ros.ros_messages import message_class
from absmc_ros.ros_node import run_nodes

PROG = 'player'
DEFAULT_DEPTH = 100
DEFAULT_MAX_GAP = 60.0              # s of log time: a longer gap between messages is skipped
_INFINITE_NS = 2**63 - 1


class PlayerError(BringupError):
    """The bag cannot be played: unreadable, no such topic, a type not importable."""


# --- the bag (ROS-free) --------------------------------------------------------------------
class RecordedTopic:
    """A topic of the bag: its type and the QoS profiles its publishers offered."""

    __slots__ = ('topic', 'msgtype', 'offered', 'count')

    def __init__(self, topic, msgtype, offered):
        self.topic = topic
        self.msgtype = msgtype
        self.offered = offered
        self.count = 0


def _parse_offered(text):
    from rosbags.rosbag2.metadata import parse_qos
    try:
        return parse_qos(text or [])
    except Exception:  # rosbags raises its own errors for malformed YAML
        return []


def _channels(path):
    """topic -> (msgtype, offered QoS text) from an MCAP file's summary, or None."""
    from mcap.reader import make_reader
    with open(path, 'rb') as stream:
        try:
            summary = make_reader(stream).get_summary()
        except Exception:  # mcap raises several types for a file without a summary
            return None
    if summary is None:
        return None
    result = {}
    for channel in summary.channels.values():
        schema = summary.schemas.get(channel.schema_id)
        result[channel.topic] = (schema.name if schema else '',
                                 channel.metadata.get('offered_qos_profiles', ''),
                                 channel.message_encoding)
    return result


def _scan_channels(source):
    """The channels of a bag without a summary (a recorder killed): a full pass."""
    from absmc_analysis.bag_files import MessageStream
    result = {}
    for schema, channel, _ in MessageStream(source):   # ends at the damage, if any
        if channel.topic not in result:
            result[channel.topic] = (schema.name if schema else '',
                                     channel.metadata.get('offered_qos_profiles', ''),
                                     channel.message_encoding)
    return result


class RecordedBag:
    """The topics of a bag and a stream of its messages, in file order.

    Parameters
    ----------
    path : str or Path
        rosbag2 directory, its metadata.yaml or a .mcap file.
    topics : sequence of str, optional
        Topics to play (default: every topic of the bag).

    Raises
    ------
    PlayerError
        When the bag cannot be read, holds no topic, or a requested topic is not in it.
    """

    def __init__(self, path, topics=None):
        from absmc_analysis.bag_files import open_bag
        try:
            self.source = open_bag(path)
        except AbsmcError as error:
            raise PlayerError(str(error)) from None
        self.path = self.source.path
        found = {}
        for mcap_path in self.source.mcap_paths:
            channels = _channels(mcap_path)
            if channels is None:
                channels = _scan_channels(self.source)
            for topic, value in channels.items():
                found.setdefault(topic, value)
        if not found:
            raise PlayerError(f'bag {str(self.path)!r} holds no topics')
        for topic, (msgtype, _, encoding) in found.items():
            if encoding != 'cdr':
                raise PlayerError(f'{topic}: message encoding {encoding!r} is not cdr')
        if topics:
            missing = [t for t in topics if t not in found]
            if missing:
                raise PlayerError(f'bag {str(self.path)!r} has no topic {missing[0]}; it has: '
                                  + ', '.join(sorted(found)))
            found = {t: found[t] for t in dict.fromkeys(topics)}
        self.topics = {topic: RecordedTopic(topic, msgtype, _parse_offered(offered))
                       for topic, (msgtype, offered, _) in found.items()}
        self.stream = None

    def messages(self):
        """Yield (topic, log time in ns, CDR bytes) of the selected topics, in file order.

        A truncated or corrupt file ends the stream at the damage (what was read is
        played); :meth:`account` then says so. Read by bag_reader's
        :class:`~absmc_analysis.bag_files.MessageStream`, as report reads a bag.
        """
        from absmc_analysis.bag_files import MessageStream
        self.stream = MessageStream(self.source, list(self.topics))
        for _, channel, message in self.stream:
            yield channel.topic, message.log_time, bytes(message.data)

    def expected(self):
        """Messages of the selected topics that metadata.yaml lists, or None without it."""
        counts = self.source.message_counts
        if not counts:
            return None
        return sum(counts.get(topic, 0) for topic in self.topics)

    def account(self):
        """(error, warning) about the last pass over the messages, each a line or None.

        error: not one message could be read. warning: the bag ended early or was corrupt
        (what was read was played), or fewer messages were read than metadata.yaml lists.
        """
        stream = self.stream
        if stream is None:
            return None, None
        expected = self.expected()
        of = '' if expected is None else f' of the {expected} that metadata.yaml lists'
        if not stream.complete:
            if stream.read == 0:
                return (f'bag {str(self.path)!r} is unreadable: {stream.failed_file.name} '
                        f'({stream.failure}); no message could be read'), None
            return None, stream.warning('messages' + of, 'played')
        if expected is not None and stream.read != expected:
            return None, (f'bag {str(self.path)!r}: read {stream.read} messages, '
                          f'metadata.yaml lists {expected}')
        return None, None


def _code(policy):
    """The rmw value of a rosbags QoS policy (an Enum, or already an int)."""
    return int(getattr(policy, 'value', policy))


def playback_qos(offered):
    """The QoS to publish with, adapted from the recorded publishers' offers.

    Parameters
    ----------
    offered : sequence of rosbags.interfaces.Qos
        One profile per recorded publisher (may be empty).

    Returns
    -------
    rclpy.qos.QoSProfile
    """
    if not offered:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEFAULT_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    reliable = all(_code(q.reliability) == ReliabilityPolicy.RELIABLE.value for q in offered)
    transient = all(_code(q.durability) == DurabilityPolicy.TRANSIENT_LOCAL.value
                    for q in offered)
    first = offered[0]
    keep_all = _code(first.history) == HistoryPolicy.KEEP_ALL.value
    depth = max(int(q.depth) for q in offered)
    profile = QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        depth=depth if depth > 0 else DEFAULT_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE))
    for name in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        value = getattr(first, name)
        ns = int(value.sec) * NS_PER_S + int(value.nsec)
        if 0 < ns < _INFINITE_NS:
            setattr(profile, name, Duration(nanoseconds=ns))
    if _code(first.liveliness) == LivelinessPolicy.MANUAL_BY_TOPIC.value:
        profile.liveliness = LivelinessPolicy.MANUAL_BY_TOPIC
    elif _code(first.liveliness) == LivelinessPolicy.AUTOMATIC.value:
        profile.liveliness = LivelinessPolicy.AUTOMATIC
    return profile


# --- the node ------------------------------------------------------------------------------
class PlayerNode(Node):
    """Publish a bag's messages with their recorded timing; see the module docstring.

    Parameters
    ----------
    bag : str or Path
        The bag.
    topics : sequence of str, optional
        Topics to play (default: all).
    rate : float or None
        Playback speed factor (> 0); None plays as fast as possible.
    loop : bool
        Start again at the end.
    delay : float
        Wait before the first message, in s (wall clock).
    max_gap : float
        Longest wait between two messages, in s of log time; a longer gap (or a log time
        more than 1 s before the previous one) starts a new timeline (module docstring).
    **kwargs
        For rclpy.node.Node (context, ...).

    Attributes
    ----------
    finished : rclpy.task.Future
        Done with the exit code (0) after the last message, or 1 when publishing failed.
    elapsed : float or None
        Wall time from the start to the end of the playback (s), once finished.
    published : dict
        Topic -> messages published.
    rebased : int
        How many new timelines jumps in the log times started.
    """

    def __init__(self, bag, topics=None, rate=1.0, loop=False, delay=0.0,
                 max_gap=DEFAULT_MAX_GAP, **kwargs):
        super().__init__(PROG, **kwargs)
        if not max_gap > 0.0:
            raise PlayerError(f'max_gap must be > 0 s, got {max_gap!r}')
        if rate is not None and not rate > 0.0:
            raise PlayerError(f'rate must be > 0, got {rate!r}')
        if not delay >= 0.0:
            raise PlayerError(f'delay must be >= 0 s, got {delay!r}')
        self.bag = RecordedBag(bag, topics)
        self.rate = rate
        self.loop = loop
        self.delay = delay
        self.max_gap = max_gap
        self.rebased = 0
        self.finished = Future()
        self.elapsed = None
        self.published = {topic: 0 for topic in self.bag.topics}
        self.failed = None
        self._stop = threading.Event()
        self._playback_publishers = {}
        for topic, recorded in self.bag.topics.items():
            self._playback_publishers[topic] = self.create_publisher(
                message_class(recorded.msgtype, PlayerError), topic,
                playback_qos(recorded.offered))
        how = 'as fast as possible' if rate is None else f'at rate {rate:g}'
        self.get_logger().info(
            f'playing {len(self._playback_publishers)} topics of {self.bag.path} {how}'
            + (', looping' if loop else ''))
        self._start = time.monotonic()
        self._thread = threading.Thread(target=self._play, name='player', daemon=True)
        self._thread.start()

    def _play(self):
        code = 0
        try:
            if self.delay and self._stop.wait(self.delay):
                return
            while not self._stop.is_set():
                self._play_once()
                if not self.loop:
                    break
        except Exception as error:  # a publisher failing after shutdown, a broken bag
            if not self._stop.is_set():
                self.failed = f'playback stopped: {error}'
                code = 1
        finally:
            if not self.finished.done():
                self.elapsed = time.monotonic() - self._start
                self.finished.set_result(code)

    def _play_once(self):
        publishers = self._playback_publishers
        published = self.published
        stop = self._stop
        schedule = PlaybackSchedule(self.rate, int(self.max_gap * NS_PER_S))
        try:
            for topic, log_ns, data in self.bag.messages():
                if stop.is_set():
                    return
                wait = schedule.due(log_ns, time.monotonic()) - time.monotonic()
                if wait > 0.0 and stop.wait(wait):
                    return
                publishers[topic].publish(data)
                published[topic] += 1
        finally:
            self.rebased += schedule.rebased

    def finish(self, code):
        """After a playback to its end, print its account; the exit code (run_nodes hook).

        The account: the playback's failure and the bag's error or warning
        (:meth:`RecordedBag.account`; an error makes the code 2), then what was published.
        After a stop request nothing is printed and ``code`` is returned unchanged.
        """
        if not self.finished.done():
            return code
        if self.failed:
            print(f'{PROG}: error: {self.failed}', file=sys.stderr)
        error, warning = self.bag.account()
        if error:
            print(f'{PROG}: error: {error}', file=sys.stderr)
            code = 2
        elif warning:
            print(f'{PROG}: warning: {warning}', file=sys.stderr)
        total = sum(self.published.values())
        jumps = (f' ({self.rebased} jumps in the log times started new timelines)'
                 if self.rebased else '')
        print(f'{PROG}: published {total} messages on {len(self.published)} topics in '
              f'{self.elapsed:.2f} s{jumps}', flush=True)
        return code

    def stop(self):
        """Stop publishing (the thread ends after the message in flight)."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)

    def destroy_node(self):
        """Stop playback, then destroy the node."""
        self.stop()
        return super().destroy_node()


def parse_arguments(argv):
    parser = argparse.ArgumentParser(
        prog=PROG, description='Publish a recorded bag again with its recorded timing.')
    parser.add_argument('bag', help='rosbag2 directory, its metadata.yaml or a .mcap file')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='topics to play (default: all)')
    speed = parser.add_mutually_exclusive_group()
    speed.add_argument('--rate', type=float, default=1.0, metavar='R',
                       help='playback speed factor (default 1)')
    speed.add_argument('--as-fast-as-possible', action='store_true',
                       help='ignore the recorded timing')
    parser.add_argument('--loop', action='store_true', help='start again at the end')
    parser.add_argument('--delay', type=float, default=0.0, metavar='S',
                        help='wait S seconds before the first message (subscribers match)')
    parser.add_argument('--max-gap', type=float, default=DEFAULT_MAX_GAP, metavar='S',
                        help='longest wait between messages in s of log time; longer gaps '
                        'are skipped (default %(default)g)')
    args = parser.parse_args(argv)
    if not args.max_gap > 0.0:
        parser.error(f'--max-gap must be > 0, got {args.max_gap:g}')
    if not args.rate > 0.0:
        parser.error(f'--rate must be > 0, got {args.rate:g}')
    if not args.delay >= 0.0:
        parser.error(f'--delay must be >= 0, got {args.delay:g}')
    return args


def main(args=None):
    """Play a bag until its end (or forever with --loop); return the exit code."""
    from rclpy.utilities import remove_ros_args
    args = sys.argv if args is None else args
    options = parse_arguments(remove_ros_args(args=args)[1:])

    def player():
        return PlayerNode(options.bag, options.topics,
                          None if options.as_fast_as_possible else options.rate,
                          options.loop, options.delay, options.max_gap)
    return run_nodes([player], args, label=PROG)


if __name__ == '__main__':
    sys.exit(main())
