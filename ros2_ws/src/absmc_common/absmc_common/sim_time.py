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

CLOCK_TOPIC = '/clock'
# rclpy's TimeSource subscribes with this profile; the same keeps the same matching.
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)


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
    # Node has no public accessor for its TimeSource (rclpy 7.1.6, pinned).
    on_sim_time = [node for node in nodes if node._time_source.ros_time_is_active]
    if not on_sim_time:
        return None
    clocks = [node.get_clock() for node in on_sim_time]
    for node in on_sim_time:
        node._time_source.detach_node()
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
