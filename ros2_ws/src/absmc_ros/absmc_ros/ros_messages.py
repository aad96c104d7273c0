"""Message helpers shared by the nodes (ROS side): the graph's QoS, stamps, message classes.

The nodes write and read their messages as CDR bytes (absmc_common.cdr).
"""

import importlib

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from absmc_ros.errors import RosHelperError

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


def message_class(msgtype, error=RosHelperError):
    """The Python class of a ROS type name such as 'std_msgs/msg/Float64MultiArray'.

    Parameters
    ----------
    msgtype : str
        The type name, as the graph or a bag's schema gives it.
    error : type, optional
        The AbsmcError subclass to raise (the caller's, so its messages stay its own).

    Raises
    ------
    error
        When the type's Python package is not importable, or has no such message.
    """
    package, _, name = msgtype.rpartition('/')
    try:
        return getattr(importlib.import_module(package.replace('/', '.')), name)
    except (ImportError, AttributeError, ValueError, TypeError):  # TypeError: '/msg/X'
        raise error(f'message type {msgtype!r} is not importable in Python') from None
