"""The dual arm's Cartesian tasks ``circle`` and ``box_carry`` from parameters (ROS-free).

:data:`PARAMETERS` and the builders: hand paths (:mod:`trajectory_gen.paths`) in the arm
base frames, turned into joint references by
:class:`trajectory_gen.cartesian.CartesianTrajectory`. PyBullet is imported only when a
task is built (:func:`build_cartesian`).
"""

import math

import numpy as np

from absmc_common.parameters import Param
from dual_arm_description import robot_model
from trajectory_gen.cartesian import CartesianTrajectory, format_vector, JOINTS, PER_ARM
from trajectory_gen.errors import TrajectoryError
from trajectory_gen.kinematics import DualArmKinematics
from trajectory_gen.paths import CirclePath, WaypointPath

SIDES = robot_model.SIDES
MIRROR = np.array((1.0, -1.0, 1.0))     # (x, y, z) left base <-> (x, -y, z) right base
PLANES = ('xy', 'yz', 'xz', 'normal')
# In-plane axes (e1, e2) of the named planes, e1 x e2 = the plane normal (counter-clockwise
# about it for increasing angle): xy about +z, yz about +x, xz about +y.
PLANE_AXES = {'xy': ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
              'yz': ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
              'xz': ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0))}

PARAMETERS = [
    Param('initial_posture', 'ready', 'posture of both arms at t = 0, where the Cartesian '
          'references start (must match the plant initial_position)',
          choices=tuple(robot_model.POSTURES)),
    Param('ik.hold_orientation', True, 'Cartesian tasks: keep the orientation of each hand at '
          'its start value (6-D task, 1 redundant joint); false: position only (3-D task, '
          'orientation free)'),
    Param('ik.knot_spacing', 0.01, 'Cartesian tasks: time between the inverse-kinematics '
          'knots of the joint reference', 's', low=0.001, high=0.1),
    Param('circle.radius', 0.08, 'circle radius', 'm', low=1e-4, high=2.0),
    Param('circle.center_left', [0.44, 0.40, 0.10], 'circle centre of the left hand in '
          'left_base (3 values; default the ready hand position); empty: r from the start '
          'hand position, so that the start posture is on the circle', 'm',
          kind='double_array'),
    Param('circle.center_right', [], 'circle centre of the right hand in right_base '
          '(3 values); empty: the mirror image (x, -y, z) of the left centre', 'm',
          kind='double_array'),
    Param('circle.plane', 'yz', 'plane of the left circle in left_base: xy (about +z), '
          'yz (about +x), xz (about +y), or normal (circle.normal); the right circle is '
          'its mirror image', choices=PLANES),
    Param('circle.normal', [0.0, 0.0, 1.0], 'left circle plane normal in left_base when '
          'circle.plane is normal (3 values, any length > 0; the angle turns about it)'),
    Param('circle.period', 12.0, 'time of one revolution at the nominal rate', 's',
          low=0.1, high=1e4),
    Param('circle.turns', 1.0, 'revolutions from start to stop (including the blends)',
          low=0.01, high=1e3),
    Param('circle.blend_time', 2.0, 'duration of the ramp of the angular rate from rest to '
          '2*pi/period (and back to rest at the end); at most turns*period', 's', low=0.01,
          high=1e4),
    Param('circle.start_angle', 0.0, 'angle of the first circle point: centre + r*(cos(a)*e1 '
          '+ sin(a)*e2), (e1, e2) = (x, y), (y, z), (z, x) for xy, yz, xz', 'rad'),
    Param('circle.approach_time', 2.0, 'duration of the approach from the start hand '
          'position to the first circle point, when it is not on the circle', 's',
          low=0.01, high=1e4),
    Param('box.waypoints', [0.44, 0.46, 0.10, 0.44, 0.40, 0.10, 0.44, 0.46, 0.10],
          'box carry: left hand stops in left_base (x forward, y down, z outward), x1, y1, '
          'z1, x2, ...; the right hand mirrored, (x, -y, z) in right_base. Default the '
          'paper path: 0.06 m down from the ready position, back up, down again', 'm'),
    Param('box.hold_time', [1.0], 'hold at each waypoint (1 value or one per waypoint)', 's',
          low=0.0, high=1e4),
    Param('box.segment_time', 2.0, 'duration of each move between stops', 's', low=0.01,
          high=1e4),
    Param('box.start_hold', 1.0, 'hold at the start posture before the first move', 's',
          low=0.0, high=1e4),
    Param('box.lift_height', 0.05, 'lift (world +z) after waypoint box.lift_after, then hold '
          'box.carry_time and lower back; 0: no lift', 'm', low=0.0, high=0.5),
    Param('box.lift_after', 1, 'index (from 0) of the waypoint after which the hands lift '
          '(default: the top of the paper path, the ready position)', low=0),
    Param('box.carry_time', 2.0, 'hold at the lifted position', 's', low=0.0, high=1e4),
]


def _vector3(values, name):
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.size != 3:
        raise TrajectoryError(f'{name}: expected 3 values (x, y, z), got {array.size}')
    return array


def _plane_axes(values):
    """In-plane axes (e1, e2) of the left circle, shape (2, 3)."""
    plane = values['circle.plane']
    if plane != 'normal':
        return np.array(PLANE_AXES[plane])
    normal = _vector3(values['circle.normal'], 'circle.normal')
    length = np.linalg.norm(normal)
    if not length > 1e-12:
        raise TrajectoryError('circle.normal must not be zero')
    normal = normal / length
    # e1: the base x axis projected into the plane (the y axis if x is the normal)
    for axis in np.eye(3):
        e1 = axis - normal * (axis @ normal)
        if np.linalg.norm(e1) > 0.1:
            break
    e1 /= np.linalg.norm(e1)
    return np.array((e1, np.cross(normal, e1)))


def _start_state(values, kinematics):
    name = values['initial_posture']
    if name not in robot_model.POSTURES:
        raise TrajectoryError(f'unknown initial_posture {name!r}; expected one of: '
                              + ', '.join(robot_model.POSTURES))
    q0 = robot_model.posture(name)
    starts = np.array([kinematics.forward(side, q0[a * PER_ARM:(a + 1) * PER_ARM])[0]
                       for a, side in enumerate(SIDES)])
    return q0, starts


def build_circle(values, kinematics):
    """The ``circle`` trajectory from validated parameters (see :data:`PARAMETERS`)."""
    q0, starts = _start_state(values, kinematics)
    radius = values['circle.radius']
    angle = values['circle.start_angle']
    left_axes = _plane_axes(values)
    axes = np.array((left_axes, left_axes * MIRROR))
    direction = math.cos(angle) * left_axes[0] + math.sin(angle) * left_axes[1]
    if len(values['circle.center_left']) == 0:
        center_left = starts[0] - radius * direction
    else:
        center_left = _vector3(values['circle.center_left'], 'circle.center_left')
    if len(values['circle.center_right']) == 0:
        center_right = center_left * MIRROR
    else:
        center_right = _vector3(values['circle.center_right'], 'circle.center_right')
    path = CirclePath(starts, (center_left, center_right), axes, radius,
                      values['circle.period'], values['circle.turns'],
                      values['circle.blend_time'], angle, values['circle.approach_time'])
    hint = (f' (circle.radius = {radius!r} m, centres {format_vector(center_left)} m left, '
            f'{format_vector(center_right)} m right, plane {values["circle.plane"]})')
    return CartesianTrajectory(path, q0, kinematics, values['ik.hold_orientation'],
                               values['ik.knot_spacing'], 'circle', hint)


def world_up(kinematics, side):
    """The world's +z axis in the arm's base frame, shape (3,)."""
    return kinematics.base_pose(side)[1].T @ np.array((0.0, 0.0, 1.0))


def build_box_carry(values, kinematics):
    """The ``box_carry`` trajectory from validated parameters (see :data:`PARAMETERS`)."""
    q0, starts = _start_state(values, kinematics)
    flat = np.asarray(values['box.waypoints'], dtype=float).reshape(-1)
    if flat.size == 0 or flat.size % 3:
        raise TrajectoryError(f'box.waypoints: expected x, y, z per waypoint (a multiple of '
                              f'3 values), got {flat.size}')
    waypoints = flat.reshape(-1, 3)
    count = len(waypoints)
    holds = np.asarray(values['box.hold_time'], dtype=float).reshape(-1)
    if holds.size == 1:
        holds = np.full(count, holds[0])
    if holds.size != count:
        raise TrajectoryError(f'box.hold_time: expected 1 or {count} values (one per '
                              f'waypoint), got {holds.size}')
    stops = [starts]
    stop_holds = [values['box.start_hold']]
    lift = values['box.lift_height']
    lift_after = values['box.lift_after']
    if lift > 0.0 and not 0 <= lift_after < count:
        raise TrajectoryError(f'box.lift_after = {lift_after} is not a waypoint index '
                              f'(0 .. {count - 1})')
    up = np.array([world_up(kinematics, side) for side in SIDES])
    for index, (point, hold) in enumerate(zip(waypoints, holds)):
        both = np.array((point, point * MIRROR))
        stops.append(both)
        stop_holds.append(hold)
        if lift > 0.0 and index == lift_after:
            stops.append(both + lift * up)
            stop_holds.append(values['box.carry_time'])
            stops.append(both)
            stop_holds.append(hold)
    path = WaypointPath(stops, stop_holds, values['box.segment_time'])
    hint = ' (box.waypoints, box.lift_height)'
    return CartesianTrajectory(path, q0, kinematics, values['ik.hold_orientation'],
                               values['ik.knot_spacing'], 'box_carry', hint)


BUILDERS = {'circle': build_circle, 'box_carry': build_box_carry}


def build_cartesian(kind, values, joint_count):
    """Build the Cartesian trajectory ``kind`` (``circle`` or ``box_carry``).

    Raises
    ------
    TrajectoryError
        When joint_count is not 14, for inconsistent parameters, or when a target is out of
        reach (naming the arm, the time and the target).
    """
    if joint_count != JOINTS:
        raise TrajectoryError(
            f'trajectory_type {kind!r} drives the dual arm: it needs the {JOINTS} joints '
            f'{", ".join(robot_model.JOINT_NAMES)}, got joint_count = {joint_count}')
    names = values.get('joint_names')
    if names is not None and tuple(names) != robot_model.JOINT_NAMES:
        raise TrajectoryError(
            f'trajectory_type {kind!r}: joint_names must be the dual arm joints in plant '
            f'order, {", ".join(robot_model.JOINT_NAMES)}; got {", ".join(names)}')
    with DualArmKinematics() as kinematics:   # imports PyBullet
        return BUILDERS[kind](values, kinematics)
