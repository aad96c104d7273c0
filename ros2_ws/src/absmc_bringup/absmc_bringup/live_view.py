"""What the Foxglove bridge needs that is not ROS (ROS-free): schemas and forwarding rates.

The bridge (:mod:`absmc_bringup.foxglove_bridge`) advertises each ROS topic as a Foxglove
channel with message encoding ``cdr`` and a ``ros2msg`` schema: the type's .msg text with
every type it uses appended, each after a line of 80 '=' and ``MSG: pkg/Name`` (the layout
of rosbag2's MCAP schemas, which the Foxglove app decodes).
"""

import math

from rosbags.typesys import get_typestore, Stores

from absmc_bringup.errors import BringupError

SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'

_TYPESTORE = []


def ros2msg_schema(msgtype, typestore=None):
    """The ros2msg schema of ``msgtype`` ('pkg/msg/Name'): (schema name, UTF-8 bytes).

    Raises
    ------
    BringupError
        When the type store does not know the type.
    """
    if typestore is None:
        if not _TYPESTORE:
            _TYPESTORE.append(get_typestore(Stores.ROS2_JAZZY))
        typestore = _TYPESTORE[0]
    try:
        text, _ = typestore.generate_msgdef(msgtype, ros_version=2)
    except Exception:  # rosbags raises its own types for an unknown name
        raise BringupError(f'no message definition known for {msgtype!r}') from None
    return msgtype, text.encode()


def topic_rates(entries, default_hz):
    """Per-topic forwarding rates from ``['TOPIC=HZ', ...]`` entries.

    Parameters
    ----------
    entries : list of str
        Each 'TOPIC=HZ': the topic's messages are forwarded at most HZ times per second of
        wall time (HZ > 0).
    default_hz : float
        The rate of every other topic, Hz.

    Returns
    -------
    dict
        Topic -> rate in Hz (the default is not included).

    Raises
    ------
    BringupError
        For an entry that is not 'TOPIC=HZ' with a positive finite HZ.
    """
    rates = {}
    for entry in entries:
        topic, _, value = entry.rpartition('=')
        try:
            rate = float(value)
        except ValueError:
            rate = math.nan
        if not topic.startswith('/') or not math.isfinite(rate) or rate <= 0:
            raise BringupError(f'topic_rates: expected /TOPIC=HZ with HZ > 0, got {entry!r}')
        rates[topic] = rate
    if not (math.isfinite(default_hz) and default_hz > 0):
        raise BringupError(f'max_rate: expected a rate > 0 Hz, got {default_hz!r}')
    return rates


class Throttle:
    """When a topic is next due: at most ``rate_hz`` forwards per second (integer ns).

    A topic that fell behind (a slow poll) is due again one period after it was served,
    not in a burst.
    """

    __slots__ = ('period_ns', 'next_ns')

    def __init__(self, rate_hz):
        self.period_ns = max(1, round(1e9 / rate_hz))
        self.next_ns = 0

    def due(self, now_ns):
        """Whether the topic is due at ``now_ns``; if so, the next time is scheduled."""
        if now_ns < self.next_ns:
            return False
        # On time, or late by less than a period: the schedule keeps its phase (a timer's
        # jitter does not lower the rate); later than that, it starts again from now.
        late = now_ns - self.next_ns >= self.period_ns
        self.next_ns = (now_ns if late else self.next_ns) + self.period_ns
        return True
