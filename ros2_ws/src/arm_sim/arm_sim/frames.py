"""Frames and quaternions in double precision, for the dual-arm plant (ROS-free).

Quaternions are (x, y, z, w), unit; a frame is (position (3,) in m, quaternion (4,)).
Used by :mod:`arm_sim.dual_arm_plant` and :mod:`arm_sim.rigid_body`.
"""

from collections import namedtuple
import math

import numpy as np

Pose = namedtuple('Pose', ('position', 'orientation'))
Pose.__doc__ = 'A frame: position (3,) in m and unit quaternion (x, y, z, w).'
Wrench = namedtuple('Wrench', ('force', 'torque'))
Wrench.__doc__ = 'A wrench: force (3,) in N and torque (3,) in N·m.'


def quaternion_multiply(a, b):
    """Hamilton product a*b of quaternions (x, y, z, w)."""
    ax, ay, az, aw = (float(v) for v in a)
    bx, by, bz, bw = (float(v) for v in b)
    return np.array((aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz))


def rotation_vector(quaternion):
    """Rotation vector (axis times angle, rad) of a unit quaternion (x, y, z, w)."""
    v = np.asarray(quaternion[:3], float)
    w = float(quaternion[3])
    if w < 0.0:
        v, w = -v, -w
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        return 2.0 * v
    return 2.0 * math.atan2(norm, w) / norm * v


def quaternion_conjugate(quaternion):
    x, y, z, w = quaternion
    return np.array((-x, -y, -z, w))


def rotate(quaternion, vector):
    """Vector (3,) rotated by a unit quaternion (x, y, z, w), double precision."""
    x, y, z, w = (float(v) for v in quaternion)
    vx, vy, vz = (float(v) for v in vector)
    # v + 2*u x (u x v + w*v), u = (x, y, z)
    cx, cy, cz = y * vz - z * vy + w * vx, z * vx - x * vz + w * vy, x * vy - y * vx + w * vz
    return np.array((vx + 2.0 * (y * cz - z * cy), vy + 2.0 * (z * cx - x * cz),
                     vz + 2.0 * (x * cy - y * cx)))


def compose(a, b):
    """Frame a*b of two frames (position (3,), quaternion (4,))."""
    return a[0] + rotate(a[1], b[0]), quaternion_multiply(a[1], b[1])


def invert(frame):
    """Inverse of a frame (position (3,), quaternion (4,))."""
    conjugate = quaternion_conjugate(frame[1])
    return -rotate(conjugate, frame[0]), conjugate


def link_frame(state):
    """A link's (URDF) frame from a getLinkState result, in double precision.

    getLinkState reports the link frame (entries 4, 5) in single precision (steps of 3e-8 m)
    but the centre-of-mass frame (entries 0, 1) in double: compose the link frame from the
    latter and the local inertial frame (entries 2, 3, constant).
    """
    orientation = quaternion_multiply(state[1], quaternion_conjugate(state[3]))
    orientation /= math.sqrt(float(orientation @ orientation))
    return np.array(state[0], float) - rotate(orientation, state[2]), orientation
