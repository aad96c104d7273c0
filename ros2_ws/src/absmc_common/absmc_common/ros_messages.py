"""Message helpers shared by the nodes (ROS side): the graph's QoS and stamps.

The nodes write and read their messages as CDR bytes (absmc_common.cdr).
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Reliable and transient-local, for publishers and subscribers alike: a node that matches
# late still receives the samples it missed (a lockstep run cannot advance without it).
# The depth is what a reliable writer keeps for a reader that lags: the recorder is not
# part of the lockstep, and with 100 samples (0.1 s) a loaded machine saw it lose 36
# consecutive samples of a lockstep run (2026-12-17, load 10 on 2 cores); 1000 covers a
# one-second stall, at a few MB per process.
GRAPH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)


def stamp_to_ns(stamp):
    """builtin_interfaces/Time as integer ns."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec
