"""Message helpers shared by the nodes (ROS side): the graph's QoS and stamps.

The nodes write and read their messages as CDR bytes (absmc_common.cdr).
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Reliable and transient-local, for publishers and subscribers alike: a node that matches
# late still receives the samples it missed (a lockstep run cannot advance without it),
# and the depth covers a recorder that starts a little after the others. The depth is also
# how far back a reliable writer resends to a reader that lagged: 1000 let a recorder frozen
# for 0.5 s of a realtime run lose nothing, but a loop node that fell behind under load then
# worked through up to 1 s of stale samples, and the controller stopped ('input stream ...
# is 1001 messages ahead', 2026-12-17); with 100 a lagging node catches up, and a recorder
# outrun by more than 0.1 s loses samples, which the analysis reports (not valid, exit 3).
GRAPH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)


def stamp_to_ns(stamp):
    """builtin_interfaces/Time as integer ns."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec
