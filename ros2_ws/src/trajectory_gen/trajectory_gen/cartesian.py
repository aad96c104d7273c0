"""Cartesian hand references of the dual arm and their joint references (ROS-free).

The paper's two Cartesian tasks for the 14-joint humanoid (docs/robot.md), as trajectories
with the interface of :class:`trajectory_gen.trajectories.SineTrajectory`: ``sample(t)``
gives the joint reference y_d and its first three derivatives, shape (4, 14), in rad ..
rad/s³, continuous up to the third derivative (back-stepping needs y_d'''), plus
``cartesian_sample(t)``, the hand reference positions, shape (2, 3) in m (row 0 the left
hand in ``left_base``, row 1 the right hand in ``right_base``), against which the analysis
computes end-effector errors.

Paths (:mod:`trajectory_gen.paths`): ``circle`` and ``box_carry``, built from
parameters by :mod:`trajectory_gen.cartesian_tasks`.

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

import math
import time

import numpy as np

from absmc_common.spatial import orientation_error
from dual_arm_description import robot_model
from trajectory_gen import interpolation
from trajectory_gen.errors import TrajectoryError
from trajectory_gen.kinematics import SINGULAR

SIDES = robot_model.SIDES
JOINTS = len(robot_model.JOINT_NAMES)   # 14
PER_ARM = robot_model.JOINTS_PER_ARM    # 7

MIN_INTERVALS = 8           # knot intervals of the shortest motion (>= interpolation.STENCIL - 1)
FK_TOLERANCE = 1e-4         # m: largest admissible hand error of the joint reference
SINGULAR_VALUE_MIN = SINGULAR  # m/rad: smallest admissible singular value of a task Jacobian


class CartesianTrajectory:
    """Joint reference (4, 14) of a Cartesian hand path by inverse kinematics.

    Parameters
    ----------
    path : trajectory_gen.paths.CartesianPath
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
                    f'{name}: the {side} path starts at {format_vector(start)} m, not at the hand '
                    f'position {format_vector(position)} m of the initial posture')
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
            values[1:, nodes] = interpolation.derivatives(values[0, nodes], spacing)
        self._set_coefficients(values)
        self._knot_values = values
        stats.update(self._check(kin))
        self.diagnostics = {key: float(value) for key, value in stats.items()}
        self.diagnostics['knots'] = knots
        self.diagnostics['construction_time'] = time.perf_counter() - started

    # -- construction -----------------------------------------------------------------
    def _target_error(self, side, t, target, message):
        return TrajectoryError(f'{self.name}: {side} arm, t = {t:.4f} s, target '
                               f'{format_vector(target)} m in {side}_base: {message}{self._hint}')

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
        self._coefficients = np.einsum('kj,njq->nkq', interpolation.HERMITE_INVERSE, ends)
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
            out[m] = (interpolation.FALLING[m, m:] * powers[:8 - m]) @ coefficients[m:] / span ** m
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


def format_vector(vector):
    return '(' + ', '.join(f'{v:.4f}' for v in np.asarray(vector).reshape(-1)) + ')'
