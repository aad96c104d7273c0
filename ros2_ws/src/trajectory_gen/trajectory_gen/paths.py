"""Cartesian hand paths of the dual arm and their smooth profiles (ROS-free).

Hand positions of both arms over time with three derivatives, used by
:class:`trajectory_gen.cartesian.CartesianTrajectory` (which turns them into joint
references) and built from parameters by :mod:`trajectory_gen.cartesian_tasks`.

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
"""

import math

import numpy as np

from trajectory_gen.errors import TrajectoryError

ON_PATH = 1e-9              # m: a start hand position this close to the path needs no approach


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
