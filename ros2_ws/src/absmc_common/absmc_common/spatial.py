"""Spatial helpers in double precision: quaternions, rotation matrices, frames (ROS-free).

The one set of rotation helpers of the project (numpy only): the dual-arm plant
(:mod:`arm_sim.dual_arm_plant`, :mod:`arm_sim.rigid_body`) composes frames of quaternions,
the hand kinematics (:mod:`trajectory_gen.kinematics`, :mod:`trajectory_gen.cartesian`)
works with rotation matrices. Quaternions are (x, y, z, w), unit; a frame is (position (3,)
in m, quaternion (4,)). The arithmetic is written out term by term on purpose: the shipped
figures depend on it to the last bit, so an expression is not to be regrouped.
"""

from collections import namedtuple
import math

import numpy as np

Pose = namedtuple('Pose', ('position', 'orientation'))
Pose.__doc__ = 'A frame: position (3,) in m and unit quaternion (x, y, z, w).'
Wrench = namedtuple('Wrench', ('force', 'torque'))
Wrench.__doc__ = 'A wrench: force (3,) in N and torque (3,) in N·m.'


def quaternion_multiply(a, b):
    """Hamilton product a*b of two quaternions.

    Parameters
    ----------
    a, b : array_like, shape (4,)
        Quaternions (x, y, z, w).

    Returns
    -------
    ndarray, shape (4,)
        a*b, (x, y, z, w): the rotation b followed by a.
    """
    ax, ay, az, aw = (float(v) for v in a)
    bx, by, bz, bw = (float(v) for v in b)
    return np.array((aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz))


def rotation_vector(quaternion):
    """Rotation vector of a unit quaternion, the shorter way round.

    Parameters
    ----------
    quaternion : array_like, shape (4,)
        Unit quaternion (x, y, z, w).

    Returns
    -------
    ndarray, shape (3,)
        Axis times angle in rad, the angle in [0, pi].
    """
    v = np.asarray(quaternion[:3], float)
    w = float(quaternion[3])
    if w < 0.0:
        v, w = -v, -w
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        return 2.0 * v
    return 2.0 * math.atan2(norm, w) / norm * v


def quaternion_conjugate(quaternion):
    """Conjugate (x, y, z, w) -> (-x, -y, -z, w): the inverse rotation of a unit quaternion.

    Parameters
    ----------
    quaternion : array_like, shape (4,)

    Returns
    -------
    ndarray, shape (4,)
    """
    x, y, z, w = quaternion
    return np.array((-x, -y, -z, w))


def rotate(quaternion, vector):
    """A vector rotated by a unit quaternion.

    Parameters
    ----------
    quaternion : array_like, shape (4,)
        Unit quaternion (x, y, z, w).
    vector : array_like, shape (3,)
        Any unit (m, N, ...).

    Returns
    -------
    ndarray, shape (3,)
        The rotated vector, same unit.
    """
    x, y, z, w = (float(v) for v in quaternion)
    vx, vy, vz = (float(v) for v in vector)
    # v + 2*u x (u x v + w*v), u = (x, y, z)
    cx, cy, cz = y * vz - z * vy + w * vx, z * vx - x * vz + w * vy, x * vy - y * vx + w * vz
    return np.array((vx + 2.0 * (y * cz - z * cy), vy + 2.0 * (z * cx - x * cz),
                     vz + 2.0 * (x * cy - y * cx)))


def rotation_matrix(quaternion):
    """Rotation matrix of a unit quaternion.

    Parameters
    ----------
    quaternion : array_like, shape (4,)
        Unit quaternion (x, y, z, w); not normalised here.

    Returns
    -------
    ndarray, shape (3, 3)
        R with ``R @ v`` the vector v rotated (columns: the rotated axes).
    """
    x, y, z, w = quaternion
    return np.array((
        (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)),
        (2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)),
        (2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y))))


def orientation_error(rotation, target):
    """Rotation vector approximately taking ``rotation`` to ``target``.

    ``0.5 * sum_i r_i x t_i`` over the columns r_i, t_i, i.e. the axial vector of the
    antisymmetric part of ``target @ rotation.T``: exact direction, magnitude sin(angle);
    zero exactly when the rotations agree.

    Parameters
    ----------
    rotation, target : ndarray, shape (3, 3)
        Rotation matrices in one frame.

    Returns
    -------
    ndarray, shape (3,)
        In rad (sin of the angle between the two, along its axis), in that frame.
    """
    m = target @ rotation.T
    return 0.5 * np.array((m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]))


def compose(a, b):
    """Frame a*b of two frames: b expressed in a's parent.

    Parameters
    ----------
    a, b : tuple
        Frames (position (3,) in m, quaternion (4,)).

    Returns
    -------
    tuple
        (position ndarray (3,) in m, quaternion ndarray (4,)).
    """
    return a[0] + rotate(a[1], b[0]), quaternion_multiply(a[1], b[1])


def invert(frame):
    """Inverse of a frame.

    Parameters
    ----------
    frame : tuple
        (position (3,) in m, unit quaternion (4,)).

    Returns
    -------
    tuple
        (position ndarray (3,) in m, quaternion ndarray (4,)), with ``compose(frame,
        invert(frame))`` the identity.
    """
    conjugate = quaternion_conjugate(frame[1])
    return -rotate(conjugate, frame[0]), conjugate


def link_frame(state):
    """A link's (URDF) frame from a PyBullet getLinkState result, in double precision.

    getLinkState reports the link frame (entries 4, 5) in single precision (steps of 3e-8 m)
    but the centre-of-mass frame (entries 0, 1) in double: compose the link frame from the
    latter and the local inertial frame (entries 2, 3, constant).

    Parameters
    ----------
    state : sequence
        getLinkState's result: (COM position (3,) m, COM quaternion (4,), local inertial
        position (3,) m, local inertial quaternion (4,), ...).

    Returns
    -------
    tuple
        (position ndarray (3,) in m, unit quaternion ndarray (4,)) of the link frame.
    """
    orientation = quaternion_multiply(state[1], quaternion_conjugate(state[3]))
    orientation /= math.sqrt(float(orientation @ orientation))
    return np.array(state[0], float) - rotate(orientation, state[2]), orientation


def link_frame_matrix(state):
    """A link's (URDF) frame from a PyBullet getLinkState result, as a rotation matrix.

    As :func:`link_frame` (the link frame composed in double precision from the
    centre-of-mass frame and the local inertial frame), in matrix form, for the hand
    kinematics.

    Parameters
    ----------
    state : sequence
        getLinkState's result, as for :func:`link_frame`.

    Returns
    -------
    origin : ndarray, shape (3,)
        In m.
    rotation : ndarray, shape (3, 3)
        The link's axes in world coordinates (columns).
    """
    r_com = rotation_matrix(state[1])
    r_inertial = rotation_matrix(state[3])
    rotation = r_com @ r_inertial.T
    origin = np.asarray(state[0]) - rotation @ np.asarray(state[2])
    return origin, rotation
