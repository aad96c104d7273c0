"""Message helpers shared by the nodes (ROS side): the graph's QoS and stamps.

The nodes write and read their messages as CDR bytes (absmc_common.cdr).
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Reliable and transient-local, for publishers and subscribers alike: a node that matches
# late still receives the samples it missed (a lockstep run cannot advance without it),
# and the depth covers a recorder that starts a little after the others.
GRAPH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)

# The graph's publishers keep more than its nodes' readers: the depth a writer keeps is what
# a reader that lags (the recorder, KEEP_ALL, descheduled under load in a realtime run) can
# still fetch, 1 s at 1 kHz; a node's own reader stays at 100, so that a node stopped for a
# while wakes to at most 100 stale samples per input (absmc_common.sync.SampleAligner holds
# at most 1000).
GRAPH_PUBLISHER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                                 reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)


def stamp_to_ns(stamp):
    """builtin_interfaces/Time as integer ns."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec
