"""Controller input filters and the adaptive switching gain (issue 12), ROS-free.

data/filters_off_reference.npz: a noisy input sequence (2 joints, 400 samples) and the
outputs of every controller as committed before the filters existed (commit cc0cda8),
recorded with the same parameters as below.
"""

import pathlib

import numpy as np
import pytest

from absmc_common.estimators import FilteredDerivative, LowPass
from absmc_common.graph import COMMON_PARAMETERS
from absmc_common.motor_model import MotorJointModel, TABLE_I
from absmc_common.parameters import validate
from absmc_controller.backstepping import AdaptiveGain, BacksteppingSlidingMode
from absmc_controller.controllers import build_controller, PARAMETERS
from absmc_controller.errors import ControllerError
from arm_sim.disturbances import DisturbanceSet
from arm_sim.plant import AnalyticJointPlant
from trajectory_gen.trajectories import SineTrajectory

TS = 1e-3
MODEL = MotorJointModel.from_physical(**TABLE_I, joint_count=1)
RECORDED = np.load(pathlib.Path(__file__).parent / 'data' / 'filters_off_reference.npz')
CASES = {'absmc': {}, 'absmc_adaptive': {'absmc.adaptive': True}, 'absmc_no_ndo': {},
         'smc_sign': {}, 'pid_rc': {'pid_rc.period': 0.3}}
FILTER_KEYS = ('velocity_filter_hz', 'current_filter_hz', 'acceleration_filter_hz')


def replay(controller, dq=None, i=None):
    """u (K, n) and diagnostics (K, m, n) of the recorded input sequence."""
    dq = RECORDED['dq'] if dq is None else dq
    i = RECORDED['i'] if i is None else i
    u, diagnostics = [], []
    for k in range(RECORDED['q'].shape[0]):
        u.append(controller.step(RECORDED['q'][k], dq[k], i[k], RECORDED['reference'][k],
                                 RECORDED['estimate'][k]))
        diagnostics.append(controller.diagnostics.copy())
    return np.array(u), np.array(diagnostics)


def controller_for(case, **overrides):
    values = validate(COMMON_PARAMETERS + PARAMETERS, {**CASES[case], **overrides})
    return build_controller(values, 2, TS, case.replace('_adaptive', ''))


@pytest.mark.parametrize('case', sorted(CASES))
def test_filters_off_is_the_recorded_output_bit_for_bit(case):
    name = case.replace('_adaptive', '')
    keys = ('derivative_filter_hz',) if name == 'pid_rc' else FILTER_KEYS
    for overrides in ({}, {f'{name}.{key}': [0.0, 0.0] for key in keys}):
        u, diagnostics = replay(controller_for(case, **overrides))
        np.testing.assert_array_equal(u, RECORDED[f'{case}_u'])
        np.testing.assert_array_equal(diagnostics, RECORDED[f'{case}_diagnostics'])


def prefiltered(key, corner, order):
    low_pass = LowPass(corner, TS, (2,), order)
    return np.array([low_pass.update(x) for x in RECORDED[key]])


@pytest.mark.parametrize('case', ['absmc', 'smc_sign'])
@pytest.mark.parametrize('order', [1, 2])
def test_velocity_and_current_filters_act_before_every_use(case, order):
    # The filtered controller on raw inputs is the unfiltered one on low-passed inputs.
    filtered = controller_for(case, **{f'{case}.velocity_filter_hz': [80.0, 0.0],
                                       f'{case}.current_filter_hz': [150.0, 40.0],
                                       f'{case}.filter_order': order})
    u, _ = replay(filtered)
    dq = prefiltered('dq', [80.0, 0.0], order)
    i = prefiltered('i', [150.0, 40.0], order)
    expected, _ = replay(controller_for(case), dq=dq, i=i)
    np.testing.assert_array_equal(u, expected)
    assert np.abs(u - RECORDED[f'{case}_u']).max() > 1e-3


def test_pid_derivative_filter_acts_on_the_velocity():
    u, _ = replay(controller_for('pid_rc', **{'pid_rc.derivative_filter_hz': [30.0]}))
    expected, _ = replay(controller_for('pid_rc'), dq=prefiltered('dq', 30.0, 1))
    np.testing.assert_array_equal(u, expected)
    assert np.abs(u - RECORDED['pid_rc_u']).max() > 1e-4


def test_measured_acceleration_replaces_the_model_estimate():
    # u is affine in the x2' estimate, with slope (b - k1 - k2)/(a*g) when mu2 = 0
    # (alpha2_dot through s2_dot, alpha1_ddot and b*x2'): the difference between the
    # derivative-based and the model-based controller is that slope times the difference of
    # the two x2' estimates.
    k1, k2 = 50.0, 60.0
    measured = BacksteppingSlidingMode(MODEL, k1, k2, 150.0, 0.0, 0.5, 6.0, 0.05,
                                       acceleration_filter_hz=40.0, sample_period=TS)
    model_based = BacksteppingSlidingMode(MODEL, k1, k2, 150.0, 0.0, 0.5, 6.0, 0.05)
    derivative = FilteredDerivative(40.0, TS, (1,))
    m = MODEL
    slope = (m.b - k1 - k2) / (m.a * m.g)
    differences = []
    for k in range(200):
        q, dq, i = RECORDED['q'][k, :1], RECORDED['dq'][k, :1], RECORDED['i'][k, :1]
        reference, estimate = RECORDED['reference'][k, :, :1], RECORDED['estimate'][k, :, :1]
        u = measured.step(q, dq, i, reference, estimate)
        u_model = model_based.step(q, dq, i, reference, estimate)
        model_acceleration = m.a * i - m.b * dq + m.c * np.sin(q) + estimate[0]
        expected = slope * (derivative.update(dq) - model_acceleration)
        np.testing.assert_allclose(u - u_model, expected, rtol=1e-9, atol=1e-9)
        differences.append(abs(expected[0]))
    assert max(differences) > 1e-2


def test_filters_need_the_sample_period_and_refuse_bad_corners():
    with pytest.raises(ControllerError, match='sample period'):
        BacksteppingSlidingMode(MODEL, 1.0, 1.0, 1.0, 0.0, 0.5, 1.0, 0.05,
                                velocity_filter_hz=10.0)
    with pytest.raises(ControllerError, match='>= 0 Hz'):
        BacksteppingSlidingMode(MODEL, 1.0, 1.0, 1.0, 0.0, 0.5, 1.0, 0.05,
                                current_filter_hz=-5.0, sample_period=TS)


def closed_loop(controller, disturbance=(), duration=4.0, noise=None, seed=1):
    """Table I joint tracking sin t from q = 0.5; measured dq, i plus white noise of std
    ``noise`` = (rad/s, A). Returns max|e| over t >= 2 s (rad), TV(u)/s there (V/s) and
    the Delta3 diagnostic (K,)."""
    plant = AnalyticJointPlant(MODEL, DisturbanceSet(['joint_1'], disturbance),
                               ((0.5,), (0.0,), (0.0,)), 1_000_000, substeps=2,
                               inertia=[TABLE_I['Mt']])
    trajectory = SineTrajectory([1.0], [1.0], [0.0], [0.0])
    rng = np.random.default_rng(seed)
    errors, commands, gains = [], [], []
    for k in range(int(round(duration / TS))):
        q, dq, i = plant.state
        if noise is not None:
            dq = dq + rng.normal(0.0, noise[0], 1)
            i = i + rng.normal(0.0, noise[1], 1)
        reference = trajectory.sample(k * TS)
        u = controller.step(q, dq, i, reference, None)
        errors.append(q[0] - reference[0, 0])
        commands.append(u[0])
        gains.append(controller.diagnostics[3, 0])
        plant.step(u)
    window = slice(int(round(2.0 / TS)), None)
    errors, commands = np.array(errors)[window], np.array(commands)[window]
    return (np.abs(errors).max(), np.abs(np.diff(commands)).sum() / (duration - 2.0),
            np.array(gains))


def test_filters_cut_the_chattering_of_measurement_noise():
    """0.01 rad/s and 0.02 A of noise: order-2 filters at 100 Hz cut TV(u) by 3x or more,
    the error grows by less than 50 % (2026-12-16: 16.2 -> 3.1 V/s, 1.34e-4 -> 1.73e-4 rad).
    """
    raw = BacksteppingSlidingMode(MODEL, 50.0, 50.0, 150.0, 0.0, 0.5, 6.0, 0.05,
                                  use_observer=False)
    filtered = BacksteppingSlidingMode(MODEL, 50.0, 50.0, 150.0, 0.0, 0.5, 6.0, 0.05,
                                       use_observer=False, velocity_filter_hz=100.0,
                                       current_filter_hz=100.0, filter_order=2,
                                       sample_period=TS)
    error_raw, tv_raw, _ = closed_loop(raw, noise=(0.01, 0.02))
    error_filtered, tv_filtered, _ = closed_loop(filtered, noise=(0.01, 0.02))
    assert tv_filtered < tv_raw / 3.0
    assert error_filtered < 1.5 * error_raw


def switching_controller(adaptive):
    # ABSMC without observer, Delta3 = 6 A/s designed for |D3| <= 6 A/s (|d3| <= 6 mV);
    # the adaptive law with the absmc defaults (absmc.adaptive_* in controllers.PARAMETERS).
    gain = None
    if adaptive:
        gain = AdaptiveGain([6.0], [2000.0], [0.5], [0.005], [1.0], [100.0], TS)
    return BacksteppingSlidingMode(MODEL, 50.0, 50.0, 150.0, 0.0, 0.5, 6.0, 0.05,
                                   use_observer=False, adaptive_delta3=gain)


def test_adaptive_gain_bounds_the_error_of_a_disturbance_three_times_the_design():
    """d3 = A sin t. Fixed Delta3 with the design A = 6 mV gives the nominal max|e|; at
    3x A the fixed gain lets it grow 3.6x, the adaptive gain keeps it within 1.5x of the
    nominal case (2026-12-16: 1.74e-4, 6.35e-4, 1.60e-4 rad)."""
    nominal, _, fixed_gain = closed_loop(switching_controller(False),
                                         ('joint_1 d3 sine amplitude=0.006 omega=1',))
    fixed, _, _ = closed_loop(switching_controller(False),
                              ('joint_1 d3 sine amplitude=0.018 omega=1',))
    adapted, _, gain = closed_loop(switching_controller(True),
                                   ('joint_1 d3 sine amplitude=0.018 omega=1',))
    np.testing.assert_array_equal(fixed_gain, 6.0)
    assert fixed > 2.5 * nominal
    assert adapted < 1.5 * nominal
    window = slice(2000, None)
    assert gain[window].min() > 6.0 and gain.max() <= 100.0     # grew, within projection


def test_noise_winds_the_adaptive_gain_up_unless_filtered_and_dead_zoned_above_it():
    """docs/control_law.md section 3: eps must sit above the ripple of s3. With 0.02 A of
    current noise the default eps = 5 mA lets the noise drive Delta3 to its bound
    (2026-12-16: mean 100 A/s over t >= 2 s, TV(u) 128 V/s); order-2 filters at 100 Hz
    and eps = 50 mA keep it off the bound (mean 32 A/s, TV(u) 9 V/s)."""
    disturbance = ('joint_1 d3 sine amplitude=0.018 omega=1',)
    results = {}
    for eps, corner in ((0.005, 0.0), (0.05, 100.0)):
        gain = AdaptiveGain([6.0], [2000.0], [0.5], [eps], [1.0], [100.0], TS)
        controller = BacksteppingSlidingMode(
            MODEL, 50.0, 50.0, 150.0, 0.0, 0.5, 6.0, 0.05, use_observer=False,
            adaptive_delta3=gain, velocity_filter_hz=corner, current_filter_hz=corner,
            filter_order=2, sample_period=TS)
        _, tv, gains = closed_loop(controller, disturbance, noise=(0.01, 0.02))
        results[eps] = tv, gains[2000:].mean()
    assert results[0.005][1] > 95.0
    assert results[0.05][1] < 60.0
    assert results[0.05][0] < results[0.005][0] / 5.0


def test_current_limit_bounds_alpha2_and_zeroes_its_derivative_where_it_binds():
    limit = 1.0
    limited = BacksteppingSlidingMode(MODEL, 50.0, 50.0, 150.0, 0.0, 0.5, 6.0, 0.05,
                                      current_limit=limit)
    free = BacksteppingSlidingMode(MODEL, 50.0, 50.0, 150.0, 0.0, 0.5, 6.0, 0.05)
    m = MODEL
    bound_samples = 0
    for k in range(RECORDED['q'].shape[0]):
        q, dq, i = RECORDED['q'][k, :1], RECORDED['dq'][k, :1], RECORDED['i'][k, :1]
        reference, estimate = RECORDED['reference'][k, :, :1], RECORDED['estimate'][k, :, :1]
        u = limited.step(q, dq, i, reference, estimate)
        u_free = free.step(q, dq, i, reference, estimate)
        alpha2 = i - free.diagnostics[2]
        if abs(alpha2[0]) <= limit:
            np.testing.assert_array_equal(u, u_free)
            continue
        bound_samples += 1
        s2, s3 = limited.diagnostics[1], limited.diagnostics[2]
        np.testing.assert_allclose(s3, i - np.sign(alpha2) * limit, rtol=0.0, atol=1e-12)
        # alpha2_dot = 0 where the bound binds.
        expected = (-150.0 * s3 - m.a * s2 - m.f(dq, i) - estimate[1]
                    - 6.0 * s3 / np.sqrt(s3 * s3 + 0.05 ** 2)) / m.g
        np.testing.assert_allclose(u, expected, rtol=1e-12, atol=1e-9)
    assert 50 < bound_samples < RECORDED['q'].shape[0] - 50


def test_current_limit_is_a_parameter_and_refuses_a_negative_bound():
    controller = controller_for('absmc', **{'absmc.current_limit': [2.0, 0.0]})
    np.testing.assert_array_equal(controller.current_limit, [2.0, np.inf])
    with pytest.raises(ControllerError, match='current_limit'):
        BacksteppingSlidingMode(MODEL, 1.0, 1.0, 1.0, 0.0, 0.5, 1.0, 0.05, current_limit=-1.0)
