"""Message helpers shared by the nodes (ROS side): labelled arrays, stamps, QoS."""

from array import array

import numpy as np
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

# Reliable and transient-local, for publishers and subscribers alike: a node that matches
# late still receives the samples it missed (a lockstep run cannot advance without it),
# and the depth covers a recorder that starts a little after the others.
GRAPH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)


class LabelledArray:
    """A Float64MultiArray whose layout.dim is filled once, reused for every sample.

    Parameters
    ----------
    dims : sequence of (str, int)
        Label and size of every dimension, outermost first (row-major data).
    """

    def __init__(self, dims):
        self.shape = tuple(size for _, size in dims)
        self.size = int(np.prod(self.shape))
        self.message = Float64MultiArray()
        stride = self.size
        for label, size in dims:
            self.message.layout.dim.append(
                MultiArrayDimension(label=label, size=size, stride=stride))
            stride //= max(size, 1)

    def fill(self, values):
        """Set the data from an array of this shape; return the message."""
        data = array('d')
        data.frombytes(np.ascontiguousarray(values, dtype=float).tobytes())
        self.message.data = data
        return self.message


def read_array(message, shape):
    """Data of a Float64MultiArray as an array of shape, or None when the size differs."""
    data = np.frombuffer(message.data, dtype=float) if len(message.data) else np.empty(0)
    if data.size != int(np.prod(shape)):
        return None
    return data.reshape(shape)


def stamp_to_ns(stamp):
    """builtin_interfaces/Time as integer ns."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def set_stamp(stamp, t_ns):
    """Write integer ns into a builtin_interfaces/Time."""
    stamp.sec, stamp.nanosec = divmod(int(t_ns), 1_000_000_000)


def as_array(values):
    """A float64 array.array for a sequence field, the fast way to fill a message."""
    data = array('d')
    data.frombytes(np.ascontiguousarray(values, dtype=float).tobytes())
    return data
