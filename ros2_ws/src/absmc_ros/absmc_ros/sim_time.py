"""One /clock subscription per process for every node on sim time (ROS side).

rclpy gives each node on ``use_sim_time`` a TimeSource of its own, which subscribes to
/clock and turns every message into Python objects (message, two Time objects) before it
sets the node's clock. At 1 kHz with four nodes in one process that was a fifth to a third
of the container's ROS plumbing (scripts/bench_plumbing.py). Here one raw subscription reads
the 12-byte Clock message (absmc_common.cdr) and sets the clock of every node on sim time,
exactly as their TimeSources would have.
"""

from rclpy.clock_type import ClockType
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMessage

from absmc_common.cdr import ClockDecoder
from absmc_common.errors import AbsmcError
from absmc_ros.errors import RosHelperError

CLOCK_TOPIC = '/clock'
# rclpy's TimeSource subscribes with this profile; the same keeps the same matching.
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)


# The rclpy whose private TimeSource API time_source() relies on (requirements.txt).
PINNED_RCLPY = '7.1.6'
_TIME_SOURCE_API = ('ros_time_is_active', 'detach_node')


def time_source(node):
    """The node's TimeSource: rclpy's private ``Node._time_source``, checked.

    Node has no public accessor for it (rclpy 7.1.6, pinned); a change of that private API
    fails here with a message naming the pinned version, not later in an obscure way.

    Raises
    ------
    RosHelperError
        When the node has no TimeSource with ``ros_time_is_active`` and ``detach_node``.
    """
    source = getattr(node, '_time_source', None)
    missing = [name for name in _TIME_SOURCE_API if not hasattr(source, name)]
    if source is None or missing:
        from importlib.metadata import version
        raise RosHelperError(
            f'rclpy {version("ros-jazzy-rclpy")}: Node._time_source '
            + ('is gone' if source is None else 'lacks ' + ', '.join(missing))
            + f'; absmc_ros.sim_time is written for rclpy {PINNED_RCLPY} (requirements.txt)')
    return source


def share_sim_time(nodes):
    """Drive the clocks of all nodes on sim time from one raw /clock subscription.

    The nodes' own TimeSources are detached (no subscription of theirs is left); their
    clocks stay on ROS time and follow /clock. Nodes on wall time (the recorder, by default)
    are left alone. A malformed /clock message is logged (throttled) and ignored.

    Parameters
    ----------
    nodes : sequence of rclpy.node.Node
        The process's nodes, in creation order; the first on sim time owns the subscription.

    Returns
    -------
    rclpy.subscription.Subscription or None
        The shared subscription, or None when no node is on sim time.
    """
    sources = [time_source(node) for node in nodes]
    on_sim_time = [node for node, source in zip(nodes, sources) if source.ros_time_is_active]
    if not on_sim_time:
        return None
    clocks = [node.get_clock() for node in on_sim_time]
    for source in sources:
        if source.ros_time_is_active:
            source.detach_node()
    owner = on_sim_time[0]
    decoder = ClockDecoder()

    def on_clock(raw):
        try:
            now = Time(nanoseconds=decoder.decode(raw), clock_type=ClockType.ROS_TIME)
        except (AbsmcError, ValueError) as error:
            owner.get_logger().warning(f'/clock message ignored: {error}',
                                       throttle_duration_sec=1.0)
            return
        for clock in clocks:
            clock.set_ros_time_override(now)

    return owner.create_subscription(ClockMessage, CLOCK_TOPIC, on_clock, CLOCK_QOS, raw=True)
