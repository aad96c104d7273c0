"""Cartesian references of the dual arm: smoothness, kinematics, symmetry, waypoints, errors."""

import functools
import math
import subprocess
import sys

import numpy as np
import pytest

from absmc_common.parameters import validate
from dual_arm_description import robot_model
from trajectory_gen import cartesian_tasks, paths
from trajectory_gen.errors import TrajectoryError
from trajectory_gen.kinematics import DualArmKinematics
from trajectory_gen.trajectories import build_trajectory, PARAMETERS, SineTrajectory

N = 14
READY = robot_model.posture('ready')
MIRROR = np.array((1.0, -1.0, 1.0))
COARSE = 0.02       # s: knot spacing of the shared fixtures (the default is 0.01 s)


def values(**overrides):
    return validate(PARAMETERS, {key.replace('__', '.'): value
                                 for key, value in overrides.items()})


@functools.lru_cache(maxsize=None)
def circle():
    return build_trajectory(values(trajectory_type='circle', ik__knot_spacing=COARSE), N)


@functools.lru_cache(maxsize=None)
def box():
    return build_trajectory(values(trajectory_type='box_carry'), N)   # default knot spacing


@pytest.fixture(scope='module')
def kinematics():
    with DualArmKinematics() as kin:
        yield kin


def both():
    return [('circle', circle()), ('box_carry', box())]


def boundaries(trajectory):
    """Times where the smoothness could break: motion ends, blend ends, holds."""
    path = trajectory.path
    times = {t for motion in path.motions for t in motion} | {0.0, path.duration}
    if isinstance(path, paths.CirclePath):
        start = path.circle_start
        times |= {start + path.blend_time, start + path.blend_time + path.cruise_time}
    return sorted(times)


# --- the joint-space sine for the dual arm -----------------------------------------------
def test_sine_drives_14_joints_about_a_posture():
    amplitude = np.linspace(0.05, 0.2, N)
    trajectory = SineTrajectory(amplitude, [0.5], [0.0], READY)
    assert trajectory.joint_count == N
    np.testing.assert_allclose(trajectory.sample(0.0)[0], READY)
    built = build_trajectory(values(sine__amplitude=amplitude.tolist(), sine__omega=[0.5],
                                    sine__offset=READY.tolist()), N)
    for t in (0.0, 1.3, 7.7):
        sample = built.sample(t)
        assert sample.shape == (4, N)
        np.testing.assert_allclose(sample, trajectory.sample(t))
        step = 1e-6
        numeric = (built.sample(t + step) - built.sample(t - step)) / (2.0 * step)
        np.testing.assert_allclose(numeric[:3], sample[1:], atol=1e-7)


def test_sine_does_not_import_pybullet():
    code = ('import sys\n'
            'from absmc_common.parameters import validate\n'
            'from trajectory_gen.trajectories import build_trajectory, PARAMETERS\n'
            'build_trajectory(validate(PARAMETERS, {}), 14).sample(0.5)\n'
            'import trajectory_gen.trajectory_node\n'
            "assert 'pybullet' not in sys.modules, 'pybullet was imported'\n")
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr


# --- kinematics --------------------------------------------------------------------------
def test_jacobian_matches_forward_kinematics(kinematics):
    q = READY[:7] + np.linspace(-0.2, 0.2, 7)
    for side in robot_model.SIDES:
        position, rotation = kinematics.forward(side, q)
        numeric = np.empty((6, 7))
        step = 1e-6
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = step
            p_plus, r_plus = kinematics.forward(side, q + dq)
            p_minus, r_minus = kinematics.forward(side, q - dq)
            numeric[:3, j] = (p_plus - p_minus) / (2.0 * step)
            w = (r_plus - r_minus) / (2.0 * step) @ rotation.T
            numeric[3:, j] = (w[2, 1], w[0, 2], w[1, 0])
        np.testing.assert_allclose(kinematics.jacobian(side, q), numeric, atol=1e-8)


def test_ready_hands_and_double_precision(kinematics):
    for side, sign in zip(robot_model.SIDES, (1.0, -1.0)):
        position, rotation = kinematics.forward(side, READY[:7])
        np.testing.assert_allclose(position, (0.44, sign * 0.4, 0.1), atol=1e-6)
        # palm inward: the hand frame is the base frame turned by pi about x
        np.testing.assert_allclose(rotation, np.diag((1.0, -1.0, -1.0)), atol=1e-5)
    # steps of 1e-10 rad move the hand smoothly (no single-precision quantisation)
    steps = np.array([kinematics.forward('left', READY[:7] + k * 1e-10)[0]
                      for k in range(4)])
    differences = np.diff(steps, axis=0)
    np.testing.assert_allclose(differences, differences[:1].repeat(3, axis=0), atol=1e-15)


def test_ik_solution_does_not_depend_on_the_seed(kinematics):
    position, rotation = kinematics.forward('left', READY[:7])
    target = position + np.array((0.03, -0.02, 0.04))
    seeds = (READY[:7], READY[:7] + 0.1, READY[:7] - np.linspace(0.0, 0.1, 7))
    solutions = [kinematics.solve('left', target, rotation, seed, READY[:7])
                 for seed in seeds]
    for q, position_error, angle_error, _ in solutions:
        assert position_error < 1e-12 and angle_error < 1e-12
        np.testing.assert_allclose(q, solutions[0][0], atol=1e-10)


# --- smoothness --------------------------------------------------------------------------
@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
@pytest.mark.parametrize('name', ['circle', 'box_carry'])
def test_starts_at_the_initial_posture_and_rests_outside(name):
    trajectory = dict(both())[name]
    assert trajectory.joint_count == N
    for t in (-1.0, 0.0):
        sample = trajectory.sample(t)
        np.testing.assert_allclose(sample[0], READY, atol=1e-12)
        np.testing.assert_allclose(sample[1:], 0.0, atol=1e-12)
    end = trajectory.sample(trajectory.duration)
    later = trajectory.sample(trajectory.duration + 5.0)
    np.testing.assert_allclose(later, end, atol=1e-12)
    np.testing.assert_allclose(end[1:], 0.0, atol=1e-12)


@pytest.mark.parametrize('name', ['circle', 'box_carry'])
def test_derivatives_are_consistent(name):
    trajectory = dict(both())[name]
    rng = np.random.default_rng(1)
    times = np.concatenate((rng.uniform(0.0, trajectory.duration, 200),
                            boundaries(trajectory)))
    step = 1e-6
    scale = np.max(np.abs([trajectory.sample(t) for t in times]), axis=(0, 2))
    for t in times:
        numeric = (trajectory.sample(t + step) - trajectory.sample(t - step)) / (2.0 * step)
        sample = trajectory.sample(t)
        for m in range(3):
            # at a C3 boundary the snap jumps (septic ends, about 10 rad/s^4): the central
            # difference of y_d'' is then off by step/4 times the jump
            assert np.max(np.abs(numeric[m] - sample[m + 1])) < 1e-5 * max(scale[m + 1], 1.0), \
                (name, t, m)


@pytest.mark.parametrize('name', ['circle', 'box_carry'])
def test_no_jumps_at_boundaries_and_knots(name):
    trajectory = dict(both())[name]
    epsilon = 1e-9
    times = np.concatenate((boundaries(trajectory), trajectory.knot_times[::7]))
    for t in times:
        jump = np.abs(trajectory.sample(t + epsilon) - trajectory.sample(t - epsilon))
        # a C3 function moves by about 2*epsilon*|next derivative| over 2*epsilon
        assert np.max(jump) < 1e-6, (name, t, np.max(jump, axis=1))
    # and the Cartesian reference itself
    for t in boundaries(trajectory):
        jump = np.abs(trajectory.cartesian_reference(t + epsilon)
                      - trajectory.cartesian_reference(t - epsilon))
        assert np.max(jump) < 1e-6, (name, t)


@pytest.mark.parametrize('name', ['circle', 'box_carry'])
def test_cartesian_derivatives_are_consistent(name):
    trajectory = dict(both())[name]
    step = 1e-6
    for t in np.linspace(-0.5, trajectory.duration + 0.5, 301):
        numeric = (trajectory.cartesian_reference(t + step)
                   - trajectory.cartesian_reference(t - step)) / (2.0 * step)
        np.testing.assert_allclose(numeric[:3], trajectory.cartesian_reference(t)[1:],
                                   atol=1e-6)


def test_septic_step_profile():
    np.testing.assert_allclose(paths.septic_step(0.0), (0, 0, 0, 0), atol=1e-15)
    np.testing.assert_allclose(paths.septic_step(1.0), (1, 0, 0, 0), atol=1e-12)
    np.testing.assert_allclose(paths.septic_step(0.5)[0], 0.5)
    np.testing.assert_allclose(paths.ramp_integral(1.0), (0.5, 1, 0, 0), atol=1e-12)


# --- kinematics of the reference ---------------------------------------------------------
@pytest.mark.parametrize('name', ['circle', 'box_carry'])
def test_forward_kinematics_reproduces_the_cartesian_reference(name, kinematics):
    trajectory = dict(both())[name]
    rng = np.random.default_rng(2)
    worst_position = worst_velocity = 0.0
    for t in rng.uniform(0.0, trajectory.duration, 60):
        sample = trajectory.sample(t)
        reference = trajectory.cartesian_reference(t)
        assert reference.shape == (4, 2, 3)
        np.testing.assert_array_equal(trajectory.cartesian_sample(t), reference[0])
        for a, side in enumerate(robot_model.SIDES):
            q = sample[0, 7 * a:7 * a + 7]
            position, _ = kinematics.forward(side, q)
            velocity = kinematics.jacobian(side, q)[:3] @ sample[1, 7 * a:7 * a + 7]
            worst_position = max(worst_position, np.linalg.norm(position - reference[0, a]))
            worst_velocity = max(worst_velocity, np.linalg.norm(velocity - reference[1, a]))
    assert worst_position < 1e-8       # requirement 1e-4 m
    assert worst_velocity < 1e-6       # m/s
    assert trajectory.diagnostics['fk_error_max'] < 1e-8
    assert trajectory.diagnostics['joint_limit_margin_min'] > 0.3
    assert trajectory.diagnostics['speed_ratio_max'] < 0.5


@pytest.mark.parametrize('name', ['circle', 'box_carry'])
def test_left_right_mirror_symmetry(name, kinematics):
    trajectory = dict(both())[name]
    for t in np.linspace(0.0, trajectory.duration, 41):
        hands = trajectory.cartesian_sample(t)
        np.testing.assert_allclose(hands[1], hands[0] * MIRROR, atol=1e-12)
        sample = trajectory.sample(t)
        # equal joint angles on both arms are mirror-image postures (the arms' IK solutions
        # agree to 1e-14 rad, their third derivatives to 1e-8 rad/s^3)
        np.testing.assert_allclose(sample[:, 7:], sample[:, :7], atol=1e-7)
        right, _ = kinematics.forward('right', sample[0, 7:])
        np.testing.assert_allclose(right, hands[1], atol=1e-8)


def test_orientation_is_held(kinematics):
    trajectory = circle()
    start = [kinematics.forward(side, READY[7 * a:7 * a + 7])[1]
             for a, side in enumerate(robot_model.SIDES)]
    for t in np.linspace(0.0, trajectory.duration, 23):
        q = trajectory.sample(t)[0]
        for a, side in enumerate(robot_model.SIDES):
            np.testing.assert_allclose(kinematics.forward(side, q[7 * a:7 * a + 7])[1],
                                       start[a], atol=1e-9)


# --- the circle --------------------------------------------------------------------------
def test_circle_geometry_and_timing():
    trajectory = circle()
    path = trajectory.path
    centre = np.array((0.44, 0.40, 0.10))
    radius, period = 0.08, 12.0
    assert path.radius == radius and path.period == period
    # approach from the ready hand position (the centre) to the first point, then the circle
    assert path.approach_time == 2.0
    assert path.duration == pytest.approx(2.0 + 12.0 + 2.0)
    np.testing.assert_allclose(trajectory.cartesian_sample(2.0)[0], centre + (0, radius, 0),
                               atol=1e-12)
    for t in np.linspace(2.0, path.duration, 57):
        left = trajectory.cartesian_sample(t)[0]
        assert np.linalg.norm(left - centre) == pytest.approx(radius, abs=1e-12)
        assert left[0] == pytest.approx(centre[0], abs=1e-12)     # the yz plane
    # the nominal rate after the blend, one revolution in all, back at the first point
    cruise = 2.0 + path.blend_time + 1.0
    assert path.angle(cruise)[1] == pytest.approx(2.0 * math.pi / period)
    assert path.angle(path.duration)[0] == pytest.approx(2.0 * math.pi)
    np.testing.assert_allclose(trajectory.cartesian_sample(path.duration),
                               trajectory.cartesian_sample(2.0), atol=1e-12)
    # blended: the rate ramps from rest, no step at the start (erratum 7)
    assert path.angle(2.0 + 1e-3)[1] < 1e-9


def test_circle_through_the_start_needs_no_approach():
    path_values = values(trajectory_type='circle', circle__center_left=[],
                         circle__plane='xz', circle__radius=0.05, ik__knot_spacing=0.05)
    trajectory = build_trajectory(path_values, N)
    path = trajectory.path
    assert path.approach_time == 0.0 and path.motions == [(0.0, 14.0)]
    start = trajectory.cartesian_sample(0.0)
    np.testing.assert_allclose(path.centers[0], start[0] - (0.0, 0.0, 0.05), atol=1e-12)
    np.testing.assert_allclose(path.centers[1], path.centers[0] * MIRROR, atol=1e-12)


@pytest.mark.slow  # quick tier: under 3 minutes (pytest.ini)
def test_circle_plane_normal_and_position_only(kinematics):
    axes = cartesian_tasks._plane_axes(values(circle__plane='normal', circle__normal=[0, 0, 2.0]))
    np.testing.assert_allclose(axes, cartesian_tasks.PLANE_AXES['xy'], atol=1e-15)
    axes = cartesian_tasks._plane_axes(values(circle__plane='normal', circle__normal=[1, 1, 1]))
    np.testing.assert_allclose(np.cross(axes[0], axes[1]), np.ones(3) / math.sqrt(3.0))
    trajectory = build_trajectory(values(trajectory_type='circle', circle__plane='xy',
                                         circle__radius=0.05, ik__hold_orientation=False,
                                         ik__knot_spacing=0.05), N)
    assert trajectory.diagnostics['fk_error_max'] < 1e-8
    q = trajectory.sample(7.0)[0]
    position, _ = kinematics.forward('left', q[:7])
    np.testing.assert_allclose(position, trajectory.cartesian_sample(7.0)[0], atol=1e-8)


def test_unreachable_radius_is_refused_naming_it():
    with pytest.raises(TrajectoryError) as error:
        build_trajectory(values(trajectory_type='circle', circle__radius=0.5,
                                ik__knot_spacing=0.05), N)
    text = str(error.value)
    for word in ('circle.radius = 0.5', 'left arm', 't = ', 'target ('):
        assert word in text, text


def test_circle_parameter_errors():
    with pytest.raises(TrajectoryError, match='blend_time'):
        build_trajectory(values(trajectory_type='circle', circle__blend_time=20.0), N)
    with pytest.raises(TrajectoryError, match='circle.center_left'):
        build_trajectory(values(trajectory_type='circle', circle__center_left=[0.4, 0.4]), N)
    with pytest.raises(TrajectoryError, match='normal'):
        build_trajectory(values(trajectory_type='circle', circle__plane='normal',
                                circle__normal=[0.0, 0.0, 0.0]), N)


# --- the box carry -----------------------------------------------------------------------
def test_box_carry_waypoints_and_holds():
    trajectory = box()
    path = trajectory.path
    start = trajectory.cartesian_sample(0.0)[0]
    np.testing.assert_allclose(start, (0.44, 0.40, 0.10), atol=1e-6)
    expected = [start, (0.44, 0.46, 0.10), (0.44, 0.40, 0.10), (0.44, 0.35, 0.10),
                (0.44, 0.40, 0.10), (0.44, 0.46, 0.10)]
    holds = [1.0, 1.0, 1.0, 2.0, 1.0, 1.0]
    np.testing.assert_allclose(path.stops[:, 0], expected, atol=1e-12)
    np.testing.assert_allclose(path.stops[:, 1], np.array(expected) * MIRROR, atol=1e-12)
    np.testing.assert_allclose(path.holds, holds)
    np.testing.assert_allclose(path.arrivals, (0.0, 3.0, 6.0, 9.0, 13.0, 16.0))
    assert trajectory.duration == 17.0
    for stop, arrival, hold in zip(expected, path.arrivals, holds):
        joints = trajectory.sample(arrival)[0]
        for t in np.linspace(arrival, arrival + hold, 5):
            np.testing.assert_allclose(trajectory.cartesian_sample(t)[0], stop, atol=1e-12)
            sample = trajectory.sample(t)
            np.testing.assert_allclose(sample[0], joints, atol=1e-12)
            np.testing.assert_allclose(sample[1:], 0.0, atol=1e-12)
    # moving between the holds: the hands pass the midpoint halfway through the segment
    np.testing.assert_allclose(trajectory.cartesian_sample(2.0)[0], (0.44, 0.43, 0.10),
                               atol=1e-6)


def test_box_carry_keeps_the_hands_relative_pose(kinematics):
    """A box held rigidly between the hands is carried, not squeezed or pulled."""
    trajectory = box()
    frames = {side: kinematics.base_pose(side) for side in robot_model.SIDES}

    def relative(t):
        q = trajectory.sample(t)[0]
        world = []
        for a, side in enumerate(robot_model.SIDES):
            position, rotation = kinematics.forward(side, q[7 * a:7 * a + 7])
            origin, base = frames[side]
            world.append((origin + base @ position, base @ rotation))
        (p_left, r_left), (p_right, r_right) = world
        return r_left.T @ (p_right - p_left), r_left.T @ r_right

    start_position, start_rotation = relative(0.0)
    np.testing.assert_allclose(start_position, (0.0, 0.0, 0.6), atol=1e-6)   # palm to palm
    for t in np.linspace(0.0, trajectory.duration, 35):
        position, rotation = relative(t)
        # the ready posture puts the hands at (0.44, +-0.4, 0.1) m within 1.5e-7 m, the
        # waypoints are exact: the hands' distance changes by 7e-8 m once
        np.testing.assert_allclose(position, start_position, atol=1e-7)
        np.testing.assert_allclose(rotation, start_rotation, atol=1e-9)


def test_box_parameter_errors():
    with pytest.raises(TrajectoryError, match='multiple of 3'):
        build_trajectory(values(trajectory_type='box_carry', box__waypoints=[0.44, 0.4]), N)
    with pytest.raises(TrajectoryError, match='box.hold_time'):
        build_trajectory(values(trajectory_type='box_carry', box__hold_time=[1.0, 2.0]), N)
    with pytest.raises(TrajectoryError, match='box.lift_after'):
        build_trajectory(values(trajectory_type='box_carry', box__lift_after=5), N)
    with pytest.raises(TrajectoryError, match='right arm|left arm'):
        build_trajectory(values(trajectory_type='box_carry',
                                box__waypoints=[0.44, 0.40, 0.10, 1.5, 0.40, 0.10]), N)


# --- configuration -----------------------------------------------------------------------
@pytest.mark.parametrize('kind', ['circle', 'box_carry'])
def test_joint_count_must_be_14(kind):
    with pytest.raises(TrajectoryError, match='14 joints'):
        build_trajectory(values(trajectory_type=kind), 7)
    names = list(robot_model.JOINT_NAMES[7:] + robot_model.JOINT_NAMES[:7])
    with pytest.raises(TrajectoryError, match='joint_names'):
        build_trajectory(dict(values(trajectory_type=kind), joint_names=names), N)


def test_parameters_are_documented():
    names = {param.name for param in PARAMETERS}
    for name in ('trajectory_type', 'initial_posture', 'circle.radius', 'circle.center_left',
                 'circle.period', 'circle.blend_time', 'circle.plane', 'box.waypoints',
                 'box.hold_time', 'box.segment_time', 'box.lift_height'):
        assert name in names
    for param in PARAMETERS:
        assert param.description
    choices = {param.name: param.choices for param in PARAMETERS}
    assert set(choices['trajectory_type']) == {'sine', 'circle', 'box_carry'}
