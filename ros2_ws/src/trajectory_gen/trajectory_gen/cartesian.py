"""Cartesian hand references of the dual arm and their joint references (ROS-free).

The paper's two Cartesian tasks for the 14-joint humanoid (docs/robot.md), as trajectories
with the interface of :class:`trajectory_gen.trajectories.SineTrajectory`: ``sample(t)``
gives the joint reference y_d and its first three derivatives, shape (4, 14), in rad ..
rad/s³, continuous up to the third derivative (back-stepping needs y_d'''), plus
``cartesian_sample(t)``, the hand reference positions, shape (2, 3) in m (row 0 the left
hand in ``left_base``, row 1 the right hand in ``right_base``), against which the analysis
computes end-effector errors.

Paths (arm base frames: left x forward, y down, z left; right x forward, y up, z right; a
point (x, y, z) of the left frame mirrors to (x, -y, z) of the right frame):

- :class:`CirclePath` (``circle``, the paper's experiment 1; docs/control_law.md, correction
  7): each hand runs round a circle of radius r in a plane of its base frame. The angle
  starts from rest and reaches the nominal rate 2*pi/period with a septic smoothstep ramp
  of the rate over ``blend_time`` (the rate's first three derivatives are zero at both
  ends of the ramp, so the hand position is C4), runs at the nominal rate, and ramps down
  symmetrically to rest after ``turns`` revolutions in all: the circle takes
  turns*period + blend_time. With an explicit centre (the default) an approach segment
  (septic, rest to rest, ``approach_time``) first leads from the start hand position to
  the circle's first point; with ``center_left`` empty the centre is placed r away from
  the start hand position, which then lies on the circle (no approach). The right circle
  mirrors the left one (its centre too, unless ``center_right`` is given).

  Chosen size (defaults): the paper's 1 m radius is beyond a 7-DOF arm's reach and its
  x_r = cos(0.02*pi*t)*u(t - 2) has a step and a 100 s period. Here r = 0.08 m in the
  left base's yz plane (the frontal plane: down and outward), centred on the ready hand
  position (0.44, 0.40, 0.10) m, 2 s approach, 2 s blends, one revolution with a 12 s
  period (the paper's 12 s task): 16 s of motion, hand speed 0.042 m/s on the circle
  (0.088 m/s peak in the approach), joint speeds up to 0.23 rad/s. Along it
  the joints stay at least 0.40 rad from their limits (the ready posture: 0.58), the
  smallest singular value of the 6-D hand Jacobian is 0.20 (0.23 at ready) and the joint
  speeds at most 18 % of their limits. Of the planes and radii tried (xy, yz, xz;
  0.05 to 0.1 m; centred on the ready position or through it) the centred yz and xz
  circles keep the largest margins (the elbow, joint 4, is always the closest to its
  limit); r = 0.1 m still keeps 0.37 rad, 0.3 m comes within 0.02 of a singularity and
  0.5 m is out of reach (TrajectoryError).
- :class:`WaypointPath` (``box_carry``): the hands move between stops along straight
  septic segments (zero velocity, acceleration and jerk at both ends, so C3) and hold at
  each stop; the right hand mirrors the left. The paper's right-hand path (440, 460, 100)
  -> (440, 400, 100) -> (440, 460, 100) mm is read in this robot's base frames, where the
  ready posture is the paper's (440, 400, 100) point (docs/robot.md): y is the distance
  below the shoulder, so the path lowers the hands by 0.06 m, raises them back and lowers
  them again; the left hand's stops are (0.44, 0.46, 0.10) etc. in left_base and the right
  hand's (0.44, -0.46, 0.10) etc. in right_base (the sign convention of y). After the
  middle stop the hands lift a further ``box.lift_height`` (world +z: -y in left_base, +y
  in right_base), hold, and lower back. Every move is a translation of both hands in the
  sagittal (x, world z) plane, mirrored, with the orientations held: the hands' relative
  pose never changes, so a box held rigidly between them (arm_sim's welded box) is carried,
  neither squeezed nor pulled. (Moving the hands apart or together, along the base z
  axes, would not be compatible with a welded box.)

Joint references (:class:`CartesianTrajectory`): inverse kinematics on the shipped URDF
(:mod:`trajectory_gen.kinematics`), solved at construction on a grid of knots (spacing
``ik.knot_spacing``) and warm-started from the previous knot. The solution nearest the
start posture (exact null-space term, see the kinematics module) is a smooth function of
the target, so its time derivatives at the knots are taken by 9-point finite differences
within each motion between two rests (the rests themselves have zero derivatives
exactly). A piecewise septic Hermite interpolant through q, q', q'', q''' at the knots is
C3 by construction and its derivatives are exactly those of y_d. After construction the
joint reference is checked against the Cartesian one at every knot and interval midpoint
(forward kinematics), against the joint position and speed limits and against
singularities; a target out of reach raises :class:`TrajectoryError` before any run starts.
"""

import functools
import math
import time

import numpy as np

from absmc_common.parameters import Param
from dual_arm_description import robot_model
from trajectory_gen.errors import TrajectoryError
from trajectory_gen.kinematics import DualArmKinematics, orientation_error, SINGULAR

SIDES = robot_model.SIDES
JOINTS = len(robot_model.JOINT_NAMES)   # 14
PER_ARM = robot_model.JOINTS_PER_ARM    # 7
MIRROR = np.array((1.0, -1.0, 1.0))     # (x, y, z) left base <-> (x, -y, z) right base
PLANES = ('xy', 'yz', 'xz', 'normal')
# In-plane axes (e1, e2) of the named planes, e1 x e2 = the plane normal (counter-clockwise
# about it for increasing angle): xy about +z, yz about +x, xz about +y.
PLANE_AXES = {'xy': ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
              'yz': ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
              'xz': ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0))}

STENCIL = 9                 # points of the finite-difference stencils for q', q'', q'''
MIN_INTERVALS = 8           # knot intervals of the shortest motion (>= STENCIL - 1)
FK_TOLERANCE = 1e-4         # m: largest admissible hand error of the joint reference
SINGULAR_VALUE_MIN = SINGULAR  # m/rad: smallest admissible singular value of a task Jacobian
ON_PATH = 1e-9              # m: a start hand position this close to the path needs no approach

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


# --- smooth profiles ---------------------------------------------------------------------
# Septic smoothstep s(x) = 35x^4 - 84x^5 + 70x^6 - 20x^7 on [0, 1]: s(0) = 0, s(1) = 1,
# s', s'', s''' zero at both ends. Its integral, for the angle of a rate ramp.
_STEP = np.polynomial.Polynomial((0, 0, 0, 0, 35, -84, 70, -20))
_STEP_DERIVATIVES = [_STEP.deriv(m) for m in range(4)]
_STEP_INTEGRAL = _STEP.integ()
_RAMP_DERIVATIVES = [_STEP_INTEGRAL] + _STEP_DERIVATIVES[:3]


def septic_step(x):
    """Septic smoothstep and its derivatives at x (clipped to [0, 1]), shape (4,).

    s = 35x⁴ - 84x⁵ + 70x⁶ - 20x⁷ goes from 0 to 1 with zero first, second and third
    derivatives at both ends: a rest-to-rest motion with continuous jerk.
    """
    x = min(max(x, 0.0), 1.0)
    return np.array([p(x) for p in _STEP_DERIVATIVES])


def ramp_integral(x):
    """Integral of the septic smoothstep from 0 to x, and its derivatives, shape (4,).

    For x >= 1 it continues as x - 1/2 (the ramp reached 1), for x <= 0 it is 0.
    """
    if x <= 0.0:
        return np.zeros(4)
    if x >= 1.0:
        return np.array((x - 0.5, 1.0, 0.0, 0.0))
    return np.array([p(x) for p in _RAMP_DERIVATIVES])


# --- Cartesian paths ---------------------------------------------------------------------
class CartesianPath:
    """Hand positions of both arms over time, with three derivatives.

    Subclasses define :meth:`evaluate` and the timeline: ``motions``, a list of
    (t_start, t_end) intervals in s during which the hands move (at rest, with zero
    velocity, acceleration and jerk, at both ends of each) and ``duration`` (s), after
    which the hands stay still. Before t = 0 the hands are at their start positions.
    """

    motions = ()
    duration = 0.0

    def evaluate(self, t):
        """Positions and derivatives at time t (s), shape (4, 2, 3): m, m/s, m/s², m/s³.

        Index [derivative, arm (0 left, 1 right), axis] in each arm's base frame.
        """
        raise NotImplementedError

    def positions(self, t):
        """Hand positions (2, 3) in m at time t (s)."""
        return self.evaluate(t)[0]


class CirclePath(CartesianPath):
    """Circles of both hands with a blended start and stop (see the module docstring).

    Parameters
    ----------
    starts : array_like, shape (2, 3)
        Hand positions at t = 0 in m, each in its base frame.
    centers : array_like, shape (2, 3)
        Circle centres in m.
    axes : array_like, shape (2, 2, 3)
        Per arm the orthonormal in-plane axes (e1, e2); the point at angle a is
        centre + r*(cos(a)*e1 + sin(a)*e2).
    radius, period, turns, blend_time, start_angle, approach_time : float
        In m, s, revolutions, s, rad, s. The approach is used only when a start position
        is not the first circle point.
    """

    def __init__(self, starts, centers, axes, radius, period, turns, blend_time,
                 start_angle=0.0, approach_time=2.0):
        self.starts = np.asarray(starts, dtype=float).reshape(2, 3)
        self.centers = np.asarray(centers, dtype=float).reshape(2, 3)
        self.axes = np.asarray(axes, dtype=float).reshape(2, 2, 3)
        self.radius = float(radius)
        self.period = float(period)
        self.turns = float(turns)
        self.blend_time = float(blend_time)
        self.start_angle = float(start_angle)
        if self.radius <= 0.0 or self.period <= 0.0 or self.turns <= 0.0 \
                or self.blend_time <= 0.0:
            raise TrajectoryError('circle: radius, period, turns and blend_time must be > 0')
        self.cruise_time = self.turns * self.period - self.blend_time
        if self.cruise_time < 0.0:
            raise TrajectoryError(
                f'circle.blend_time = {self.blend_time!r} s exceeds circle.turns * '
                f'circle.period = {self.turns * self.period!r} s: the rate cannot reach '
                '2*pi/period and come back to rest')
        self.omega = 2.0 * math.pi / self.period
        first = self._circle_point(start_angle)
        gap = np.linalg.norm(first - self.starts, axis=1)
        self.approach_time = float(approach_time) if np.max(gap) > ON_PATH else 0.0
        circle_time = self.turns * self.period + self.blend_time
        self.circle_start = self.approach_time
        self.duration = self.approach_time + circle_time
        self.motions = ([(0.0, self.approach_time)] if self.approach_time > 0.0 else []) + [
            (self.circle_start, self.duration)]

    def _circle_point(self, angle):
        c, s = math.cos(angle), math.sin(angle)
        return self.centers + self.radius * (c * self.axes[:, 0] + s * self.axes[:, 1])

    def angle(self, t):
        """Circle angle and its first three time derivatives at time t (s), shape (4,)."""
        tb, w = self.blend_time, self.omega
        local = t - self.circle_start
        # angle = a0 + w*tb*(R(x) - R(x - 1 - cruise/tb)): R the ramp integral, x = local/tb
        x = local / tb
        up = ramp_integral(x)
        down = ramp_integral(x - 1.0 - self.cruise_time / tb)
        scale = np.array((w * tb, w, w / tb, w / tb ** 2))
        result = scale * (up - down)
        result[0] += self.start_angle
        return result

    def evaluate(self, t):
        out = np.zeros((4, 2, 3))
        if t < self.circle_start:
            # approach (or, before t = 0, the start)
            first = self._circle_point(self.start_angle)
            if self.approach_time > 0.0:
                step = septic_step(t / self.approach_time)
                step[1:] /= self.approach_time ** np.arange(1, 4)
            else:
                step = np.zeros(4)
            out[:] = step[:, None, None] * (first - self.starts)
            out[0] += self.starts
            return out
        a, a1, a2, a3 = self.angle(t)
        c, s = math.cos(a), math.sin(a)
        r = self.radius
        radial = c * self.axes[:, 0] + s * self.axes[:, 1]        # d(a)
        tangent = -s * self.axes[:, 0] + c * self.axes[:, 1]      # d'(a)
        out[0] = self.centers + r * radial
        out[1] = r * a1 * tangent
        out[2] = r * (a2 * tangent - a1 * a1 * radial)
        out[3] = r * ((a3 - a1 ** 3) * tangent - 3.0 * a1 * a2 * radial)
        return out


class WaypointPath(CartesianPath):
    """Rest-to-rest straight septic segments between stops, with holds.

    Parameters
    ----------
    stops : array_like, shape (k, 2, 3)
        Hand positions of both arms at each stop, in m; stop 0 is the start.
    holds : array_like, shape (k,)
        Hold at each stop in s (the last one is followed by a hold without end).
    segment_time : float
        Duration of each move in s.
    """

    def __init__(self, stops, holds, segment_time):
        self.stops = np.asarray(stops, dtype=float).reshape(-1, 2, 3)
        self.holds = np.asarray(holds, dtype=float).reshape(-1)
        if self.holds.size != len(self.stops) or np.any(self.holds < 0.0):
            raise TrajectoryError('waypoints: one hold time >= 0 s per stop expected')
        self.segment_time = float(segment_time)
        if self.segment_time <= 0.0:
            raise TrajectoryError('box.segment_time must be > 0 s')
        # arrival[i]: the time the hands reach stop i; they leave after holds[i]
        self.arrivals = np.zeros(len(self.stops))
        for i in range(1, len(self.stops)):
            self.arrivals[i] = self.arrivals[i - 1] + self.holds[i - 1] + self.segment_time
        self.departures = self.arrivals + self.holds
        self.motions = [(self.departures[i], self.arrivals[i + 1])
                        for i in range(len(self.stops) - 1)]
        self.duration = float(self.departures[-1])

    def evaluate(self, t):
        out = np.zeros((4, 2, 3))
        i = int(np.searchsorted(self.arrivals, t, side='right')) - 1
        i = max(i, 0)
        out[0] = self.stops[i]
        if i + 1 < len(self.stops) and t > self.departures[i]:
            step = septic_step((t - self.departures[i]) / self.segment_time)
            step[1:] /= self.segment_time ** np.arange(1, 4)
            out += step[:, None, None] * (self.stops[i + 1] - self.stops[i])
        return out


# --- joint references by inverse kinematics ----------------------------------------------
@functools.lru_cache(maxsize=None)
def _difference_weights(offsets, order):
    """Weights w, sum_i w_i f(x + offsets_i*h) = h^order f^(order)(x) + O(h^len(offsets)).

    Exact for polynomials of degree len(offsets) - 1; offsets a tuple of integers.
    """
    offsets = np.asarray(offsets, dtype=float)
    n = offsets.size
    vandermonde = offsets[None, :] ** np.arange(n)[:, None]
    rhs = np.zeros(n)
    rhs[order] = math.factorial(order)
    return np.linalg.solve(vandermonde, rhs)


def _derivatives(values, spacing):
    """First three derivatives at every node of a uniformly sampled motion.

    Parameters
    ----------
    values : ndarray, shape (m + 1, k)
        Samples at t_0 + j*spacing; the motion is at rest at both ends.
    spacing : float
        In s.

    Returns
    -------
    ndarray, shape (3, m + 1, k)
        Central (near the ends: one-sided) 9-point differences inside, exact zeros at the
        end nodes.
    """
    m = len(values) - 1
    width = min(STENCIL, m + 1)
    out = np.zeros((3,) + values.shape)
    for j in range(1, m):
        start = min(max(j - width // 2, 0), m + 1 - width)
        window = values[start:start + width]
        offsets = tuple(range(start - j, start + width - j))
        for order in (1, 2, 3):
            out[order - 1, j] = (_difference_weights(offsets, order) @ window
                                 / spacing ** order)
    return out


# Septic Hermite basis: coefficients c (u^0..u^7) on [0, 1] from the scaled end values
# (f, f', f'', f''') at u = 0 and u = 1.
def _hermite_matrix():
    matrix = np.zeros((8, 8))
    for end, u in ((0, 0.0), (1, 1.0)):
        for m in range(4):
            for k in range(m, 8):
                matrix[4 * end + m, k] = (math.factorial(k) / math.factorial(k - m)
                                          * u ** (k - m))
    return np.linalg.inv(matrix)


_HERMITE_INVERSE = _hermite_matrix()
# derivative m of u^k is FALLING[m, k] * u^(k - m)
_FALLING = np.array([[math.factorial(k) / math.factorial(k - m) if k >= m else 0.0
                      for k in range(8)] for m in range(4)])


class CartesianTrajectory:
    """Joint reference (4, 14) of a Cartesian hand path by inverse kinematics.

    Parameters
    ----------
    path : CartesianPath
        The hand references (both arms, base frames).
    initial_posture : array_like, shape (14,)
        Joint positions at t = 0 in rad (the posture the robot starts in; the path must start
        at its hand positions). Also the rest posture of the redundancy resolution.
    kinematics : trajectory_gen.kinematics.DualArmKinematics
        Forward and inverse kinematics.
    hold_orientation : bool
        Keep each hand's start orientation (6-D task) or only its position (3-D).
    knot_spacing : float
        Largest time between knots in s.
    name : str
        Task name for messages.
    hint : str
        Appended to error messages about targets (for example the parameters that set
        them).

    Attributes
    ----------
    knot_times : ndarray, shape (N,)
        In s.
    diagnostics : dict
        Accuracy and margins found at construction: ``fk_error_max`` (m, over knots and
        interval midpoints), ``orientation_error_max`` (rad), ``ik_residual_max`` (m),
        ``joint_limit_margin_min`` (rad), ``speed_ratio_max`` (largest |q'| / speed
        limit), ``singular_value_min`` (m/rad), ``construction_time`` (s), ``knots``.
    """

    # Has cartesian_sample(t): the hand references beside the joint reference.
    is_cartesian = True

    def __init__(self, path, initial_posture, kinematics, hold_orientation=True,
                 knot_spacing=0.01, name='cartesian', hint=''):
        started = time.perf_counter()
        self.path = path
        self.name = name
        self._hint = hint
        self.hold_orientation = bool(hold_orientation)
        q0 = np.asarray(initial_posture, dtype=float).reshape(-1)
        if q0.size != JOINTS:
            raise TrajectoryError(f'{name}: initial posture needs {JOINTS} joint positions, '
                                  f'got {q0.size}')
        self.initial_posture = q0
        kin = kinematics
        rotations = []
        for a, side in enumerate(SIDES):
            position, rotation = kin.forward(side, q0[a * PER_ARM:(a + 1) * PER_ARM])
            start = path.positions(0.0)[a]
            if np.linalg.norm(position - start) > FK_TOLERANCE:
                raise TrajectoryError(
                    f'{name}: the {side} path starts at {_fmt(start)} m, not at the hand '
                    f'position {_fmt(position)} m of the initial posture')
            rotations.append(rotation if self.hold_orientation else None)
        self._rotations = rotations
        # knot grid: the ends of every motion, uniform inside it; holds have no inner knots
        times, motion_of = [0.0], [None]
        for index, (t0, t1) in enumerate(path.motions):
            m = max(MIN_INTERVALS, int(math.ceil((t1 - t0) / knot_spacing - 1e-9)))
            grid = t0 + (t1 - t0) * np.arange(m + 1) / m
            if abs(grid[0] - times[-1]) > 1e-12:
                times.append(grid[0])
                motion_of.append(None)
            times.extend(grid[1:])
            motion_of.extend([index] * m)
        if path.duration > times[-1] + 1e-12:
            times.append(path.duration)
            motion_of.append(None)
        self.knot_times = np.array(times)
        knots = len(times)
        values = np.zeros((4, knots, JOINTS))
        stats = {'ik_residual_max': 0.0, 'orientation_residual_max': 0.0,
                 'singular_value_min': math.inf}
        for a, side in enumerate(SIDES):
            columns = slice(a * PER_ARM, (a + 1) * PER_ARM)
            values[0, :, columns] = self._solve_arm(kin, a, side, q0[columns], motion_of,
                                                    stats)
        # derivatives inside each motion (zero at its ends and during holds)
        motion_index = np.array([-1 if m is None else m for m in motion_of])
        for index, (t0, t1) in enumerate(path.motions):
            inside = np.flatnonzero(motion_index == index)
            nodes = np.concatenate(([inside[0] - 1], inside))
            spacing = (t1 - t0) / (len(nodes) - 1)
            values[1:, nodes] = _derivatives(values[0, nodes], spacing)
        self._set_coefficients(values)
        self._knot_values = values
        stats.update(self._check(kin))
        self.diagnostics = {key: float(value) for key, value in stats.items()}
        self.diagnostics['knots'] = knots
        self.diagnostics['construction_time'] = time.perf_counter() - started

    # -- construction -----------------------------------------------------------------
    def _target_error(self, side, t, target, message):
        return TrajectoryError(f'{self.name}: {side} arm, t = {t:.4f} s, target '
                               f'{_fmt(target)} m in {side}_base: {message}{self._hint}')

    def _solve_arm(self, kin, a, side, q_start, motion_of, stats):
        """IK at every knot of one arm, warm-started (with extrapolation) from the last."""
        solutions = np.empty((len(self.knot_times), PER_ARM))
        solutions[0] = q_start
        history = [q_start]
        lower, upper = np.array(robot_model.JOINT_LOWER), np.array(robot_model.JOINT_UPPER)
        for j in range(1, len(self.knot_times)):
            t = self.knot_times[j]
            if motion_of[j] is None:
                # end of a hold: same target as the knot before
                solutions[j] = solutions[j - 1]
                history = [solutions[j]]
                continue
            if len(history) >= 3:
                seed = 3.0 * history[-1] - 3.0 * history[-2] + history[-3]
            else:
                seed = history[-1]
            target = self.path.positions(t)[a]
            q, position_error, angle_error, jac = kin.solve(
                side, target, self._rotations[a], seed, q_start)
            if position_error > FK_TOLERANCE or angle_error > FK_TOLERANCE \
                    or not np.all(np.isfinite(q)):
                raise self._target_error(
                    side, t, target, f'out of reach (inverse-kinematics residual '
                    f'{position_error:.3g} m, {angle_error:.3g} rad)')
            outside = np.flatnonzero((q < lower) | (q > upper))
            if outside.size:
                k = outside[0]
                raise self._target_error(
                    side, t, target, f'{side}_joint_{k + 1} = {q[k]:.4f} rad is outside its '
                    f'limits [{lower[k]:.4f}, {upper[k]:.4f}] rad')
            sigma = np.linalg.svd(jac, compute_uv=False)[-1]
            if sigma < SINGULAR_VALUE_MIN:
                raise self._target_error(
                    side, t, target, f'too close to a singularity (smallest singular value '
                    f'{sigma:.4f} < {SINGULAR_VALUE_MIN} m/rad)')
            stats['ik_residual_max'] = max(stats['ik_residual_max'], position_error)
            stats['orientation_residual_max'] = max(stats['orientation_residual_max'],
                                                    angle_error)
            stats['singular_value_min'] = min(stats['singular_value_min'], sigma)
            solutions[j] = q
            history = (history + [q])[-3:]
            if j + 1 < len(motion_of) and motion_of[j + 1] != motion_of[j]:
                history = [q]
        return solutions

    def _set_coefficients(self, values):
        """Septic Hermite coefficients (N - 1, 8, 14) from the knot values (4, N, 14).

        Built from the increments q1 - q0 (q0 added to the constant term afterwards): with
        q0 and q1 themselves (about 1.5 rad) the rounding of the cancelling terms, divided
        by span³, would put jumps of 1e-6 rad/s³ into the third derivative at the knots.
        """
        spans = np.diff(self.knot_times)
        scale = spans[:, None, None] ** np.arange(4)[None, :, None]     # (N-1, 4, 1)
        left = np.transpose(values[:, :-1], (1, 0, 2)) * scale          # (N-1, 4, 14)
        right = np.transpose(values[:, 1:], (1, 0, 2)) * scale
        left[:, 0] = 0.0
        right[:, 0] = values[0, 1:] - values[0, :-1]
        ends = np.concatenate((left, right), axis=1)                    # (N-1, 8, 14)
        self._coefficients = np.einsum('kj,njq->nkq', _HERMITE_INVERSE, ends)
        self._coefficients[:, 0] += values[0, :-1]
        self._spans = spans

    def _check(self, kin):
        """Forward kinematics of y_d against the path; limits; speeds."""
        times = np.concatenate((self.knot_times,
                                0.5 * (self.knot_times[1:] + self.knot_times[:-1])))
        fk_error, angle_error, margin, speed = 0.0, 0.0, math.inf, 0.0
        lower, upper = np.array(robot_model.JOINT_LOWER), np.array(robot_model.JOINT_UPPER)
        limit = np.array(robot_model.JOINT_VELOCITY)
        for t in times:
            reference = self.sample(t)
            targets = self.path.positions(t)
            for a, side in enumerate(SIDES):
                q = reference[0, a * PER_ARM:(a + 1) * PER_ARM]
                dq = reference[1, a * PER_ARM:(a + 1) * PER_ARM]
                position, rotation = kin.forward(side, q)
                error = np.linalg.norm(position - targets[a])
                fk_error = max(fk_error, error)
                if self._rotations[a] is not None:
                    angle_error = max(angle_error, np.linalg.norm(
                        orientation_error(rotation, self._rotations[a])))
                margin = min(margin, np.min(q - lower), np.min(upper - q))
                speed = max(speed, np.max(np.abs(dq) / limit))
                if error > FK_TOLERANCE or angle_error > FK_TOLERANCE:
                    raise self._target_error(
                        side, t, targets[a], f'the interpolated joint reference misses the '
                        f'hand target by {error:.3g} m, {angle_error:.3g} rad (knot spacing '
                        'too coarse?)')
                if margin < 0.0:
                    raise self._target_error(side, t, targets[a],
                                             'the joint reference leaves the joint limits')
                if speed > 1.0:
                    raise self._target_error(
                        side, t, targets[a], f'a joint speed {speed:.3g} times its limit '
                        '(docs/robot.md) is needed: slow the task down')
        return {'fk_error_max': fk_error, 'orientation_error_max': angle_error,
                'joint_limit_margin_min': margin, 'speed_ratio_max': speed}

    # -- interface --------------------------------------------------------------------
    @property
    def joint_count(self):
        """Number of joints n (14)."""
        return JOINTS

    @property
    def duration(self):
        """Time in s after which the reference is constant (it is constant before 0 too)."""
        return self.path.duration

    def sample(self, t):
        """Joint reference and derivatives at time t (s), shape (4, 14): rad .. rad/s³."""
        times = self.knot_times
        t = float(t)
        if t <= times[0]:
            return self._knot_values[:, 0].copy()
        if t >= times[-1]:
            return self._knot_values[:, -1].copy()
        i = min(int(np.searchsorted(times, t, side='right')) - 1, len(self._spans) - 1)
        span = self._spans[i]
        u = (t - times[i]) / span
        powers = u ** np.arange(8)
        out = np.empty((4, JOINTS))
        coefficients = self._coefficients[i]
        out[0] = powers @ coefficients
        for m in (1, 2, 3):
            out[m] = (_FALLING[m, m:] * powers[:8 - m]) @ coefficients[m:] / span ** m
        return out

    def cartesian_sample(self, t):
        """Hand reference positions at time t (s), shape (2, 3) in m.

        Row 0: the left hand (``left_ee`` origin) in ``left_base``; row 1: the right hand
        in ``right_base``.
        """
        return self.path.positions(t)

    def cartesian_reference(self, t):
        """Hand references with derivatives at time t (s), shape (4, 2, 3): m .. m/s³."""
        return self.path.evaluate(t)


def _fmt(vector):
    return '(' + ', '.join(f'{v:.4f}' for v in np.asarray(vector).reshape(-1)) + ')'


# --- builders from parameters ------------------------------------------------------------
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
    hint = (f' (circle.radius = {radius!r} m, centres {_fmt(center_left)} m left, '
            f'{_fmt(center_right)} m right, plane {values["circle.plane"]})')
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
